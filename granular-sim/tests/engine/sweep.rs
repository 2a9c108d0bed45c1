//! A sweep interrupted between points or within one resumes from its checkpoints with the same
//! results; a checkpoint made for other runs is refused with a message naming the file.

use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::Preset;
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::sweep::resumable_points;

/// Two short points of 80 grains from the packing of `seed`.
fn small(seed: u64) -> ShearRun {
    ShearRun {
        particles: 80,
        inertial: 0.0,
        transient_strain: 0.25,
        strain: 0.3,
        blocks: 2,
        seed,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    }
}

/// A DS1 sweep of `template` over `inertial` checkpointed into `name` in the temporary folder,
/// its running point after every unit of the run; the files start absent.
struct Checkpointed {
    preset: Preset,
    template: ShearRun,
    inertial: Vec<f64>,
    path: std::path::PathBuf,
    point: std::path::PathBuf,
}

impl Checkpointed {
    fn new(name: &str, template: ShearRun, inertial: &[f64]) -> Self {
        let path =
            std::env::temp_dir().join(format!("granular-{name}-{}.json", std::process::id()));
        let point = granular_sim::protocol::sweep::point_checkpoint(&path);
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_file(&point);
        Self {
            preset: Preset::named("ds1").unwrap(),
            template,
            inertial: inertial.to_vec(),
            path,
            point,
        }
    }

    /// The sweep from its files, halted as `halt_after` asks (`None` where it halted).
    fn sweep(&self, halt_after: Option<(usize, usize)>) -> Option<Vec<ShearSummary>> {
        use granular_sim::protocol::sweep::{PointCheckpoints, halting_points};
        halting_points(
            self.preset.law().unwrap(),
            &self.preset,
            &self.inertial,
            &self.template,
            Some(&self.path),
            PointCheckpoints {
                every: running_point_checkpoints(halt_after),
                halt_after,
            },
            |_| Ok(()),
        )
        .unwrap()
    }

    /// The same sweep uninterrupted, without checkpoints.
    fn whole(&self) -> Vec<ShearSummary> {
        resumable_points(
            self.preset.law().unwrap(),
            &self.preset,
            &self.inertial,
            &self.template,
            None,
            |_| Ok(()),
        )
        .unwrap()
    }
}

/// How often a test's sweep checkpoints its running point: after every unit where it is to halt
/// (so that it halts `k` units into the point), never where it runs to its end (a shear run's
/// unit is one step, and a checkpoint a step was half of the longest such test's time; a run
/// that is not to halt is judged by its summaries, and by the point files it reads and removes).
pub(crate) fn running_point_checkpoints(halt_after: Option<(usize, usize)>) -> std::time::Duration {
    match halt_after {
        Some(_) => std::time::Duration::ZERO,
        None => std::time::Duration::MAX,
    }
}

/// `resumed` is `whole` to the bit, but the throughput (a wall-clock figure).
fn same_points(whole: &[ShearSummary], resumed: &[ShearSummary], what: &str) {
    assert_eq!(resumed.len(), whole.len());
    for (a, b) in whole.iter().zip(resumed) {
        let mut b = b.clone();
        b.particle_steps_per_second = a.particle_steps_per_second;
        assert_eq!(*a, b, "{what}");
    }
}

#[test]
fn a_sweep_resumes_from_its_checkpoint() {
    let preset = Preset::named("ds1").unwrap();
    let template = small(4);
    let path = std::env::temp_dir().join(format!(
        "granular-sweep-checkpoint-{}.json",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&path);
    // The whole sweep, then the first point alone into the checkpoint and the rest resumed.
    let whole = resumable_points(
        preset.law().unwrap(),
        &preset,
        &[0.3, 0.6],
        &template,
        None,
        |_| Ok(()),
    )
    .unwrap();
    let mut first = resumable_points(
        preset.law().unwrap(),
        &preset,
        &[0.3],
        &template,
        Some(&path),
        |_| Ok(()),
    )
    .unwrap();
    // Everything but the throughput is the same.
    first[0].particle_steps_per_second = whole[0].particle_steps_per_second;
    assert_eq!(first[0], whole[0]);
    // A checkpoint for other inertial numbers is refused...
    let error = resumable_points(
        preset.law().unwrap(),
        &preset,
        &[0.3, 0.6],
        &template,
        Some(&path),
        |_| Ok(()),
    )
    .unwrap_err();
    assert!(error.to_string().contains("made for other runs"), "{error}");
    // ...so extend it by hand: a checkpoint of [0.3] read as the start of [0.3, 0.6].
    let mut saved: granular_sim::protocol::sweep::SweepCheckpoint =
        granular_sim::io::files::load_json(&path, "a sweep checkpoint").unwrap();
    saved.inertial = vec![0.3, 0.6];
    granular_sim::io::files::save_json(&path, &saved).unwrap();
    let mut seen = 0;
    let resumed = resumable_points(
        preset.law().unwrap(),
        &preset,
        &[0.3, 0.6],
        &template,
        Some(&path),
        |_| {
            seen += 1;
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(seen, 2);
    for (a, b) in whole.iter().zip(&resumed) {
        let mut b = b.clone();
        b.particle_steps_per_second = a.particle_steps_per_second;
        assert_eq!(*a, b, "the resumed sweep differs");
    }
}

/// A sweep stopped within its second point (after the running point's third checkpoint, one
/// after every unit of the run) and started again resumes that point from its checkpoint: the
/// summaries are the uninterrupted sweep's to the bit (but the throughput, a wall-clock figure),
/// the point's checkpoint is gone once the point is done, and a stale one (of the first point,
/// left as if the run had been stopped between its two writes) is ignored.
#[test]
fn a_sweep_resumes_within_a_point() {
    let run = Checkpointed::new("sweep-point-checkpoint", small(5), &[0.3, 0.6]);
    let (path, point) = (&run.path, &run.point);
    let whole = run.whole();
    // Stopped in the first point, its checkpoint kept aside as a stale one for later.
    assert!(run.sweep(Some((0, 2))).is_none());
    let stale = std::fs::read(point).unwrap();
    std::fs::remove_file(point).unwrap();
    assert!(run.sweep(Some((1, 3))).is_none(), "the sweep did not halt");
    assert!(point.exists(), "no checkpoint of the running point");
    let after_first = std::fs::read(path).unwrap();
    // The point resumes from its checkpoint, not from the start: a step count 1000 ahead in
    // the checkpoint comes out in the summary.
    let halted = std::fs::read(point).unwrap();
    let mut ahead: serde_json::Value = serde_json::from_slice(&halted).unwrap();
    let steps = ahead["sim"]["steps"].as_u64().unwrap();
    ahead["sim"]["steps"] = (steps + 1000).into();
    std::fs::write(point, serde_json::to_vec(&ahead).unwrap()).unwrap();
    let from_ahead = run.sweep(None).expect("the resumed sweep halted");
    assert_eq!(from_ahead[1].steps, whole[1].steps + 1000);
    std::fs::write(path, &after_first).unwrap();
    std::fs::write(point, halted).unwrap();
    let resumed = run.sweep(None).expect("the resumed sweep halted");
    same_points(&whole, &resumed, "the resumed sweep differs");
    assert!(!point.exists(), "the finished point's checkpoint is left");
    // The first point done and a stale checkpoint of it beside: point 1 runs from the start.
    std::fs::write(path, after_first).unwrap();
    std::fs::write(point, stale).unwrap();
    let resumed = run.sweep(None).expect("the sweep halted");
    same_points(
        &whole,
        &resumed,
        "the sweep beside a stale checkpoint differs",
    );
    std::fs::remove_file(path).unwrap();
}

/// Replicated sweeps are the single sweeps from consecutive seeds, combined point by point:
/// the means averaged (to the bit), the block errors `sqrt(sum e^2) / R` and the errors across
/// the replicas `s / sqrt(R)` (to 1e-12: the test forms the same few operations in another
/// order, a round-off of a few 1e-16), the same on 1 and 2 threads.
#[test]
fn replicated_sweeps_combine_the_single_sweeps_of_consecutive_seeds() {
    use granular_sim::protocol::sweep::replicated_points;
    let preset = Preset::named("ds1").unwrap();
    let template = ShearRun {
        particles: 60,
        inertial: 0.0,
        transient_strain: 0.2,
        strain: 0.2,
        blocks: 2,
        seed: 7,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let inertial = [0.3, 0.6];
    let single = |seed: u64| {
        let run = ShearRun { seed, ..template };
        resumable_points(
            preset.law().unwrap(),
            &preset,
            &inertial,
            &run,
            None,
            |_| Ok(()),
        )
        .unwrap()
    };
    let (a, b) = (single(7), single(8));
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let on = |threads: usize| {
        pool(threads).install(|| {
            replicated_points(
                preset.law().unwrap(),
                &preset,
                &inertial,
                &template,
                2,
                |_| None,
                |_, _| {},
            )
            .unwrap()
        })
    };
    let (one, two) = (on(1), on(2));
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs();
    for (p, point) in one.iter().enumerate() {
        assert_eq!(point.replicas, 2);
        let (x, y) = (&a[p].mu_eq7_total, &b[p].mu_eq7_total);
        assert_eq!(point.block.mu_eq7_total.mean, (x.mean + y.mean) / 2.0);
        assert_eq!(
            point.across.mu_eq7_total.mean,
            point.block.mu_eq7_total.mean
        );
        assert!(close(
            point.block.mu_eq7_total.error,
            (x.error * x.error + y.error * y.error).sqrt() / 2.0
        ));
        assert!(close(
            point.across.mu_eq7_total.error,
            (x.mean - y.mean).abs() / 2.0
        ));
        assert_eq!(point.block.steps, a[p].steps + b[p].steps);
        let mut other = two[p].clone();
        other.block.particle_steps_per_second = point.block.particle_steps_per_second;
        other.across.particle_steps_per_second = point.across.particle_steps_per_second;
        assert_eq!(other, *point, "2 threads differ from 1");
    }
    let refused = replicated_points(
        preset.law().unwrap(),
        &preset,
        &inertial,
        &template,
        0,
        |_| None,
        |_, _| {},
    );
    assert!(refused.unwrap_err().to_string().contains("replicas = 0"));
}

/// A sweep that visits one I twice: a stale checkpoint of its first point (left as if the run
/// had been stopped between the sweep's write and the point file's removal) has the second
/// point's run, and is still not taken for it (it is from before the second point began); the
/// resumed sweep is the uninterrupted one to the bit (but the throughput).
#[test]
fn a_stale_point_checkpoint_of_the_same_i_is_not_resumed() {
    let template = ShearRun {
        particles: 60,
        ..small(6)
    };
    let run = Checkpointed::new("sweep-same-i", template, &[0.3, 0.3]);
    let whole = run.whole();
    assert!(run.sweep(Some((0, 2))).is_none());
    let stale = std::fs::read(&run.point).unwrap();
    std::fs::remove_file(&run.point).unwrap();
    assert!(run.sweep(Some((1, 1))).is_none());
    std::fs::write(&run.point, stale).unwrap();
    let resumed = run.sweep(None).expect("the sweep halted");
    same_points(&whole, &resumed, "the stale checkpoint was resumed");
    std::fs::remove_file(&run.path).unwrap();
}

/// A sweep without the ledger (Eq. 5 and its parts NaN in every summary and block, written
/// `null`) stopped within its second point resumes from both checkpoints: they load back (null
/// as NaN) and the summaries are the uninterrupted sweep's to the bit (compared as JSON, where
/// NaN is `null`; the throughput aside). Loading either failed before `null` was read as NaN,
/// and the point resumed from its checkpoint booked the ledger before the checkpoint's run set
/// it.
#[test]
fn a_sweep_without_the_ledger_resumes() {
    let template = ShearRun {
        ledger: false,
        ..small(6)
    };
    let run = Checkpointed::new("sweep-ledger-free", template, &[0.3, 0.6]);
    let whole = run.whole();
    assert!(whole[0].mu_eq5.mean.is_nan());
    assert!(run.sweep(Some((1, 2))).is_none(), "the sweep did not halt");
    assert!(run.point.exists());
    let resumed = run.sweep(None).expect("the resumed sweep halted");
    let json = |points: &[ShearSummary]| -> Vec<String> {
        points
            .iter()
            .map(|p| {
                let mut p = p.clone();
                p.particle_steps_per_second = 0.0;
                serde_json::to_string(&p).unwrap()
            })
            .collect()
    };
    assert_eq!(json(&whole), json(&resumed));
    std::fs::remove_file(&run.path).unwrap();
}
