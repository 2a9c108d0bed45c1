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
        } = load_transient_checkpoint(&path).unwrap();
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
        } = load_unit_checkpoint::<
            WallShearState,
            granular_core::Hertz,
            granular_core::Viscoelastic,
            granular_core::HistorySpring,
        >(&path)
        .unwrap();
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
