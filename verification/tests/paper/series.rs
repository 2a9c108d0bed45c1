//! The paper-scale plan's series run beside its sweeps: each series sweep is the sweep of its
//! changed preset at its size, checkpointed under its label and read back from there.

use granular_sim::presets::PresetName;
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::sweep::resumable_points;
use granular_sim::protocol::transient::TransientRun;
use verification::series::SeriesSweep;
use verification::{Plan, collect};

/// A plan of no preset sweeps, a small transient and three series sweeps (DS1 at 80 grains, DS1
/// at 60 with mu_p 0.6, DS1 at 150 between walls): each series sweep's points are those of
/// `resumable_points` (`walls_points` between walls) on its preset and size to the bit (but the throughput, a wall-clock figure), each has its
/// checkpoint `series-LABEL.json`, and a second collection reads them back unchanged, as
/// the folder's status does.
#[test]
fn series_sweeps_are_their_presets_sweeps_and_resume() {
    let mut plan = Plan::quick();
    plan.presets = Vec::new();
    plan.inertial = vec![0.3, 0.6];
    plan.template.particles = 60;
    plan.template.transient_strain = 0.25;
    plan.template.strain = 0.3;
    plan.template.blocks = 2;
    plan.transient = TransientRun {
        from: 0.1,
        to: 0.5,
        preshear_strain: 0.5,
        strain: 0.5,
        windows: 8,
        ..TransientRun::paper(200)
    };
    plan.series = vec![
        SeriesSweep::size(PresetName::Ds1, 80),
        SeriesSweep {
            mu_p: Some(0.6),
            ..SeriesSweep::size(PresetName::Ds1, 60)
        },
        SeriesSweep {
            walls: Some(1.2),
            ..SeriesSweep::size(PresetName::Ds1, 150)
        },
    ];
    let dir = std::env::temp_dir().join(format!("granular-series-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let data = collect(&plan, Some(&dir), &|_| {}).unwrap();
    assert_eq!(data.series.len(), 3);
    let same = |a: &[granular_sim::measure::summary::ShearSummary],
                b: &[granular_sim::measure::summary::ShearSummary]| {
        // Compared as JSON, where NaN (a walls run's unmeasured balance residual) is null.
        assert_eq!(a.len(), b.len());
        for (a, b) in a.iter().zip(b) {
            let mut b = b.clone();
            b.particle_steps_per_second = a.particle_steps_per_second;
            assert_eq!(
                serde_json::to_string(a).unwrap(),
                serde_json::to_string(&b).unwrap()
            );
        }
    };
    for ((sweep, points), planned) in data.series.iter().zip(&plan.series) {
        assert_eq!(sweep, planned);
        let preset = sweep.preset().unwrap();
        let template = ShearRun {
            particles: sweep.particles,
            ..plan.template
        };
        let direct = if sweep.walls.is_some() {
            granular_sim::protocol::walls_sweep::walls_points(
                preset.law().unwrap(),
                &preset,
                &plan.inertial,
                &template,
                None,
                Default::default(),
                |_| Ok(()),
            )
            .unwrap()
            .unwrap()
        } else {
            resumable_points(
                preset.law().unwrap(),
                &preset,
                &plan.inertial,
                &template,
                None,
                |_| Ok(()),
            )
            .unwrap()
        };
        same(points, &direct);
        if sweep.walls.is_some() {
            // The flowing grains: the walls' glued ones are not counted.
            assert!(points[0].particles < sweep.particles);
        } else {
            assert_eq!(points[0].particles, sweep.particles);
        }
        let file = dir.join(format!("series-{}.json", sweep.label()));
        assert!(file.exists(), "{}", file.display());
    }
    assert_eq!(data.series[1].0.label(), "ds1-n60-mu_p0.6");
    assert_eq!(data.series[2].0.label(), "ds1-n150-walls");
    let again = collect(&plan, Some(&dir), &|_| {}).unwrap();
    for ((_, a), (_, b)) in data.series.iter().zip(&again.series) {
        same(a, b);
    }
    // The transient read back from its checkpoint (compared as printed: its unfitted terms
    // are NaN, which equals nothing).
    assert_eq!(
        format!("{:?}", again.transient),
        format!("{:?}", data.transient)
    );
    // The folder's status, read without running: both series sweeps done with the points
    // collected, the transient finished.
    let status = verification::status::status(&plan, &dir).unwrap();
    assert_eq!(status.transient, Some(1.0));
    assert!(status.complete());
    let empty = dir.join("empty");
    let none = verification::status::status(&plan, &empty).unwrap();
    assert!(!none.complete());
    for ((_, s), (_, points)) in status.series.iter().zip(&data.series) {
        assert_eq!(s.points, 2);
        assert_eq!(s.running, None);
        same(&s.done, points);
    }
    let text = status.markdown();
    assert!(
        text.contains("series-ds1-n60-mu_p0.6.json: 2 of 2 points"),
        "{text}"
    );
    // Two points fit no exponent: each sweep named with why, the status still given.
    assert!(text.contains("Not judged: ds1-n60-mu_p0.6:"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}
