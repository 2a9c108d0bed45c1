//! The long runs resume bit for bit: a transient between rough walls, checkpointed in its
//! pre-shear and again in its record, and a steady shear between walls, checkpointed in its
//! settling and its measurement, read back (validated) and continued, give the results of the
//! uninterrupted runs to the last bit.

use granular_sim::presets::Preset;
use granular_sim::protocol::runner::{
    CHECKPOINT_FORMAT, Checkpoint, Monitor, TransientCheckpoint, Unitwise, drive_transient,
    drive_units, load_transient_checkpoint, load_unit_checkpoint,
};
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::transient::{TransientRun, TransientState};
use granular_sim::protocol::walls_shear::WallShearState;

fn small() -> TransientRun {
    TransientRun {
        from: 0.1,
        to: 0.5,
        preshear_strain: 0.5,
        strain: 0.5,
        windows: 8,
        ..TransientRun::paper(200)
    }
}

#[test]
fn a_transient_resumed_in_its_preshear_or_its_record_is_bit_identical() {
    let preset = Preset::named("ds1").unwrap();
    let dir = std::env::temp_dir().join(format!("granular-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut sim, mut state) = TransientState::begin(&preset, &small()).unwrap();
    // Checkpoints written as the driver writes them: one in the pre-shear (after its first
    // chunk), one in the record (after its second window).
    let mut saved = Vec::new();
    let mut units = 0;
    while !TransientState::finished(&state) {
        let recording = TransientState::progress(&state) >= 0.5;
        TransientState::advance(&mut state, &mut sim).unwrap();
        units += 1;
        let windows =
            ((TransientState::progress(&state) - 0.5) * 2.0 * small().windows as f64).round();
        if units == 1 || (recording && windows == 2.0 && saved.len() == 1) {
            let path = dir.join(format!("checkpoint-{units}.json"));
            let checkpoint = TransientCheckpoint {
                format: CHECKPOINT_FORMAT,
                sim: sim.clone(),
                state: state.clone(),
            };
            std::fs::write(&path, serde_json::to_string(&checkpoint).unwrap()).unwrap();
            saved.push(path);
        }
    }
    let whole = state.record(&sim).unwrap();
    assert_eq!(saved.len(), 2, "{saved:?}");
    for path in saved {
        let TransientCheckpoint {
            mut sim, mut state, ..
        } = load_transient_checkpoint(&path, &crate::ds1_law()).unwrap();
        let resumed = drive_transient(&mut sim, &mut state, &mut Monitor::quiet())
            .unwrap()
            .unwrap();
        assert_eq!(resumed, whole, "resumed from {}", path.display());
    }
}

#[test]
fn a_shear_between_walls_resumed_in_its_settling_or_its_blocks_is_bit_identical() {
    let preset = Preset::named("ds1").unwrap();
    let run = ShearRun {
        particles: 200,
        inertial: 0.1,
        transient_strain: 0.5,
        strain: 0.4,
        blocks: 2,
        seed: 2,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let dir = std::env::temp_dir().join(format!("granular-resume-walls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut sim, mut state) = WallShearState::begin(&preset, &run, 0.3, 3.0).unwrap();
    let mut saved = Vec::new();
    let mut units = 0;
    while !state.finished() {
        let measuring =
            state.progress() >= run.transient_strain / (run.transient_strain + run.strain);
        state.advance(&mut sim).unwrap();
        units += 1;
        if units == 1 || (measuring && saved.len() == 1) {
            let path = dir.join(format!("checkpoint-{units}.json"));
            let checkpoint = Checkpoint {
                format: CHECKPOINT_FORMAT,
                sim: sim.clone(),
                state: state.clone(),
            };
            std::fs::write(&path, serde_json::to_string(&checkpoint).unwrap()).unwrap();
            saved.push(path);
        }
    }
    let (mut whole, profile) = state.summary(&sim).unwrap();
    assert_eq!(saved.len(), 2, "{saved:?}");
    for path in saved {
        let Checkpoint {
            mut sim, mut state, ..
        } = load_unit_checkpoint::<WallShearState>(&path, &crate::ds1_law()).unwrap();
        assert!(drive_units(&mut sim, &mut state, &mut Monitor::quiet()).unwrap());
        let (mut resumed, resumed_profile) = state.summary(&sim).unwrap();
        // The throughput is wall-clock time; everything else to the bit.
        resumed.particle_steps_per_second = 0.0;
        whole.particle_steps_per_second = 0.0;
        assert_eq!(
            serde_json::to_string(&resumed).unwrap(),
            serde_json::to_string(&whole).unwrap(),
            "resumed from {}",
            path.display()
        );
        assert_eq!(resumed_profile, profile);
    }
}

/// The reproduction's transient (`resumable_transient`): stopped after its second checkpoint
/// (one after every unit) and called again, it finishes with the uninterrupted record to the
/// bit; called once more, it reads that record back from the finished run's checkpoint; a
/// checkpoint of another transient (another run, or other walls) is refused naming the file.
#[test]
fn a_transient_resumes_from_its_file() {
    use granular_sim::protocol::runner::resumable_transient;
    let preset = Preset::named("ds1").unwrap();
    let dir = std::env::temp_dir().join(format!("granular-resumable-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("transient.json");
    let _ = std::fs::remove_file(&file);
    let (mut sim, mut state) = TransientState::begin(&preset, &small()).unwrap();
    let whole = drive_transient(&mut sim, &mut state, &mut Monitor::quiet())
        .unwrap()
        .unwrap();
    let monitor = |halt_after| Monitor {
        checkpoint: Some(file.clone()),
        checkpoint_every: std::time::Duration::ZERO,
        halt_after,
        ..Monitor::quiet()
    };
    let halted = resumable_transient(&preset, &small(), &mut monitor(Some(2))).unwrap();
    assert!(halted.is_none(), "the transient did not halt");
    let resumed = resumable_transient(&preset, &small(), &mut monitor(None)).unwrap();
    assert_eq!(resumed.as_ref(), Some(&whole));
    let written = std::fs::metadata(&file).unwrap().modified().unwrap();
    let read_back = resumable_transient(&preset, &small(), &mut monitor(None)).unwrap();
    assert_eq!(read_back.as_ref(), Some(&whole));
    assert_eq!(
        std::fs::metadata(&file).unwrap().modified().unwrap(),
        written,
        "the finished transient ran again"
    );
    let other = TransientRun { to: 0.4, ..small() };
    let error = resumable_transient(&preset, &other, &mut monitor(None)).unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("transient.json") && message.contains("another transient"),
        "{message}"
    );
    // The same run between thicker walls is another transient too.
    let thicker = Preset {
        wall_thickness: 1.3,
        ..preset.clone()
    };
    let error = resumable_transient(&thicker, &small(), &mut monitor(None)).unwrap_err();
    assert!(error.to_string().contains("another transient"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}
