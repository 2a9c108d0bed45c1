//! A sweep interrupted between points resumes from its checkpoint with the same results; a
//! checkpoint made for other runs is refused with a message naming the file.

use granular_sim::presets::Preset;
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::sweep::resumable_points;

#[test]
fn a_sweep_resumes_from_its_checkpoint() {
    let preset = Preset::named("ds1").unwrap();
    let template = ShearRun {
        particles: 80,
        inertial: 0.0,
        transient_strain: 0.25,
        strain: 0.3,
        blocks: 2,
        seed: 4,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
    };
    let path = std::env::temp_dir().join(format!(
        "granular-sweep-checkpoint-{}.json",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&path);
    // The whole sweep, then the first point alone into the checkpoint and the rest resumed.
    let whole = resumable_points(&preset, &[0.3, 0.6], &template, None, |_| Ok(())).unwrap();
    let mut first = resumable_points(&preset, &[0.3], &template, Some(&path), |_| Ok(())).unwrap();
    // Everything but the throughput is the same.
    first[0].particle_steps_per_second = whole[0].particle_steps_per_second;
    assert_eq!(first[0], whole[0]);
    // A checkpoint for other inertial numbers is refused...
    let error =
        resumable_points(&preset, &[0.3, 0.6], &template, Some(&path), |_| Ok(())).unwrap_err();
    assert!(error.to_string().contains("made for other runs"), "{error}");
    // ...so extend it by hand: a checkpoint of [0.3] read as the start of [0.3, 0.6].
    let mut saved: granular_sim::protocol::sweep::SweepCheckpoint =
        granular_sim::io::files::load_json(&path, "a sweep checkpoint").unwrap();
    saved.inertial = vec![0.3, 0.6];
    granular_sim::io::files::save_json(&path, &saved).unwrap();
    let mut seen = 0;
    let resumed = resumable_points(&preset, &[0.3, 0.6], &template, Some(&path), |_| {
        seen += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!(seen, 2);
    for (a, b) in whole.iter().zip(&resumed) {
        let mut b = b.clone();
        b.particle_steps_per_second = a.particle_steps_per_second;
        assert_eq!(*a, b, "the resumed sweep differs");
    }
}
