//! The golden digest of the step's arithmetic: every grain's position, velocity and spin and
//! every ledger channel, bit for bit, after a fixed number of steps of three scenes, on one and
//! on two threads. The digests were recorded before the workspace was reorganised (issue 15)
//! and must not change unless a commit says it changes the rounding on purpose and records
//! them anew.
//!
//! The scenes start from one 150-grain DS1 packing, prepared (isotropic pressure control with
//! global damping) on the thread count under test:
//! - Lees-Edwards at constant volume, sheared at gammadot = 0.5;
//! - Lees-Edwards under pressure control of sigma_yy (the cell height strained);
//! - rough walls moving at V = 2, with global damping 0.5 and wall drag 1.

use granular_core::{EnergyLedger, Hertz, HistorySpring, Vector, Viscoelastic};
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;
use granular_sim::simulation::{Confinement, PressureControl, Simulation, Velocities};

type Sim = Simulation<Hertz, Viscoelastic, HistorySpring>;

const STEPS: usize = 400;

/// FNV-1a over 64-bit words.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, bits: u64) {
        for byte in bits.to_le_bytes() {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn value(&mut self, x: f64) {
        self.word(x.to_bits());
    }
    fn vectors(&mut self, v: &[Vector]) {
        for x in v {
            self.value(x.x);
            self.value(x.y);
            self.value(x.z);
        }
    }
    fn ledger(&mut self, l: &EnergyLedger) {
        for x in [
            l.initial,
            l.kinetic_translation,
            l.kinetic_rotation,
            l.normal_elastic,
            l.tangential_elastic,
            l.normal_viscous,
            l.tangential_viscous,
            l.coulomb_sliding,
            l.history_projection,
            l.stiffness_change,
            l.history_discarded,
            l.boundary_work,
            l.global_damping,
        ] {
            self.value(x);
        }
    }
}

fn digest(sim: &Sim) -> u64 {
    let mut d = Digest::new();
    d.vectors(&sim.grains().position);
    d.vectors(&sim.grains().velocity);
    d.vectors(&sim.grains().angular_velocity);
    d.ledger(sim.ledger());
    d.word(sim.steps());
    d.0
}

fn packing() -> Sim {
    let preset = Preset::named("ds1").unwrap();
    prepare(&preset, 150, 3, 0.02).unwrap()
}

fn run(mut sim: Sim) -> Sim {
    for _ in 0..STEPS {
        sim.step().unwrap();
    }
    sim
}

fn lees_edwards(mut sim: Sim) -> Sim {
    sim.set_shear_rate(0.5, Velocities::AsTheyAre).unwrap();
    run(sim)
}

fn pressure_controlled(mut sim: Sim) -> Sim {
    sim.set_shear_rate(0.5, Velocities::AsTheyAre).unwrap();
    sim.set_pressure_control(Some(PressureControl {
        target: 1.0,
        rate: 0.5,
        confinement: Confinement::Normal,
    }))
    .unwrap();
    run(sim)
}

fn walls(mut sim: Sim) -> Sim {
    sim.attach_walls(1.2, 2.0, 1.0).unwrap();
    sim.set_global_damping(0.5).unwrap();
    sim.set_wall_drag(1.0).unwrap();
    run(sim)
}

/// The digests on `threads` threads: the packing, then the three scenes.
fn digests(threads: usize) -> [u64; 4] {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            let start = packing();
            [
                digest(&start),
                digest(&lees_edwards(start.clone())),
                digest(&pressure_controlled(start.clone())),
                digest(&walls(start)),
            ]
        })
}

/// Recorded at 6543955 + this test (before issue 15 moved anything).
const GOLDEN: [u64; 4] = [
    0x4260_5d72_80eb_86ac,
    0x436d_dfee_8da5_3178,
    0x8296_6d1e_4c9f_adfb,
    0x152c_0bef_a3c3_5759,
];

#[test]
fn step_arithmetic_is_unchanged_on_one_and_two_threads() {
    for threads in [1, 2] {
        let got = digests(threads);
        println!("{threads} thread(s): {got:#018x?}");
        assert_eq!(got, GOLDEN, "digests on {threads} thread(s)");
    }
}

/// Checkpoints written before the move (by `write_checkpoint_fixtures`, at the commit that
/// recorded [`GOLDEN`]): a bare simulation halfway through the Lees-Edwards scene, and a shear
/// run's checkpoint (simulation and run state) in its transient stage.
fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

const SHEAR_RUN: granular_sim::protocol::shear::ShearRun =
    granular_sim::protocol::shear::ShearRun {
        particles: 150,
        inertial: 0.2,
        transient_strain: 0.5,
        strain: 1.0,
        blocks: 4,
        seed: 3,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
    };

/// Writes the fixtures; run once, by hand, on the code whose format they pin.
#[test]
#[ignore = "writes the checkpoint fixtures"]
fn write_checkpoint_fixtures() {
    let start = packing();
    let mut sim = start.clone();
    sim.set_shear_rate(0.5, Velocities::AsTheyAre).unwrap();
    for _ in 0..STEPS / 2 {
        sim.step().unwrap();
    }
    std::fs::create_dir_all(fixture("")).unwrap();
    sim.save(&fixture("simulation-0.1.0.json")).unwrap();
    let preset = Preset::named("ds1").unwrap();
    let mut sim = start;
    let mut state =
        granular_sim::protocol::shear::ShearState::begin(&mut sim, &SHEAR_RUN, &preset).unwrap();
    for _ in 0..STEPS / 2 {
        state.advance(&mut sim).unwrap();
    }
    let checkpoint = granular_sim::protocol::runner::ShearCheckpoint {
        format: granular_sim::protocol::runner::CHECKPOINT_FORMAT,
        sim,
        state,
    };
    std::fs::write(
        fixture("shear-checkpoint-0.1.0.json"),
        serde_json::to_string(&checkpoint).unwrap(),
    )
    .unwrap();
}

/// The bare simulation's checkpoint loads and continues to the Lees-Edwards scene's digest.
#[test]
fn a_simulation_saved_before_the_move_loads_and_continues_bit_for_bit() {
    let mut sim = Sim::load(&fixture("simulation-0.1.0.json")).unwrap();
    for _ in 0..STEPS / 2 {
        sim.step().unwrap();
    }
    assert_eq!(digest(&sim), GOLDEN[1]);
}

/// Recorded with the fixture: the shear run's digest 200 steps after its checkpoint.
const SHEAR_RESUMED: u64 = 0x3214_d13c_d731_d7b5;

/// The shear run's checkpoint loads, and its run continues to the recorded digest.
#[test]
fn a_shear_checkpoint_written_before_the_move_loads_and_continues() {
    let mut checkpoint =
        granular_sim::protocol::runner::load_checkpoint(&fixture("shear-checkpoint-0.1.0.json"))
            .unwrap();
    for _ in 0..STEPS / 2 {
        checkpoint.state.advance(&mut checkpoint.sim).unwrap();
    }
    let got = digest(&checkpoint.sim);
    println!("{got:#018x}");
    assert_eq!(got, SHEAR_RESUMED);
}
