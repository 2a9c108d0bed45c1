//! The golden digests of the step's arithmetic, bit for bit, after a fixed number of steps of
//! three scenes, on one and on two threads: one of the trajectory (every grain's position,
//! velocity and spin), one of every ledger channel. The trajectories' digests were recorded
//! before the workspace was reorganised (issue 15); the ledgers' when the spring's and the
//! pressure control's work were booked anew (issues 18 and 19). Neither may change unless a
//! commit says it changes the rounding on purpose and records them anew.
//!
//! The scenes start from one 150-grain DS1 packing, prepared (isotropic pressure control with
//! global damping) on the thread count under test:
//! - Lees-Edwards at constant volume, sheared at gammadot = 0.5;
//! - Lees-Edwards under pressure control of sigma_yy (the cell height strained);
//! - rough walls moving at V = 2, with global damping 0.5 and wall drag 1.

use granular_core::{EnergyLedger, Vector};
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;
use granular_sim::simulation::{Confinement, PressureControl, Simulation, Velocities};

type Sim = Simulation;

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

/// The digests of a simulation: its trajectory (every grain's position, velocity and spin,
/// and the step count), then its ledger (every channel).
fn digest(sim: &Sim) -> [u64; 2] {
    let mut state = Digest::new();
    state.vectors(&sim.grains().position);
    state.vectors(&sim.grains().velocity);
    state.vectors(&sim.grains().angular_velocity);
    state.word(sim.steps());
    let mut ledger = Digest::new();
    ledger.ledger(sim.ledger());
    [state.0, ledger.0]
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
        max_strain: 1e-4,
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

/// `work` run in a pool of `threads` threads.
fn on_threads<R: Send>(threads: usize, work: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(work)
}

/// The digests on `threads` threads: the packing, then the three scenes.
fn digests(threads: usize) -> [[u64; 2]; 4] {
    on_threads(threads, || {
        let start = packing();
        [
            digest(&start),
            digest(&lees_edwards(start.clone())),
            digest(&pressure_controlled(start.clone())),
            digest(&walls(start)),
        ]
    })
}

/// The trajectories' digests, by scene. First recorded at 6543955 (before issue 15 moved
/// anything) together with the ledger, and met bit for bit through the change of the spring's
/// booking (issue 18); recorded anew when the pressure control's strain was split in halves
/// about the drift (issue 19), which changes every scene: each starts from a packing prepared
/// under the control; and once more when the pair loop took each pair's image fixed at the
/// neighbour build and the contact stress was formed by grains (issue 42: the contacts of the
/// grains wrapped since a build, and every pressure the control reads, round differently).
const GOLDEN_TRAJECTORY: [u64; 4] = [
    0xd983_7279_6b28_50f8,
    0x1a43_bd8b_1d34_513e,
    0xc61c_73ee_1d14_80f0,
    0xb513_e830_5ee6_962c,
];

/// The ledgers' digests, by scene: recorded anew when the spring's work was booked as the
/// trapezoid Verlet applies (issue 18), and again when the pressure control's work was booked as
/// the trapezoid of the elastic normal virials over its split strain (issue 19), and with the
/// trajectories when the pairs' images were fixed at the build (issue 42).
const GOLDEN_LEDGER: [u64; 4] = [
    0x4bee_e5c5_671e_3b6d,
    0xa6bf_3c94_e7bb_22ab,
    0x27d4_e89b_8636_9c92,
    0xd3f0_204d_1ccc_7bd8,
];

#[test]
fn step_arithmetic_is_unchanged_on_one_and_two_threads() {
    for threads in [1, 2] {
        let got = digests(threads);
        println!("{threads} thread(s): {got:#018x?}");
        assert_eq!(
            got.map(|d| d[0]),
            GOLDEN_TRAJECTORY,
            "trajectories on {threads} thread(s)"
        );
        assert_eq!(
            got.map(|d| d[1]),
            GOLDEN_LEDGER,
            "ledgers on {threads} thread(s)"
        );
    }
}

/// The pair loop's two builds (`simulation/wide.rs`): the portable one steps the three scenes to
/// the golden digests too, so that on a CPU with the wide build (where the test above runs it)
/// both are pinned to the same bits.
#[test]
fn the_pair_loop_in_its_portable_build_gives_the_golden_digests() {
    let mut start = packing();
    println!("default build here: {}", start.pair_loop_build());
    start.set_wide_registers(false);
    assert_eq!(start.pair_loop_build(), "portable");
    let got = [
        lees_edwards(start.clone()),
        pressure_controlled(start.clone()),
        walls(start),
    ]
    .map(|sim| digest(&sim));
    assert_eq!(got.map(|d| d[0]), GOLDEN_TRAJECTORY[1..], "trajectories");
    assert_eq!(got.map(|d| d[1]), GOLDEN_LEDGER[1..], "ledgers");
}

/// Checkpoints written before the move (by `write_checkpoint_fixtures`, at the commit that
/// recorded [`GOLDEN`]): a bare simulation halfway through the Lees-Edwards scene, and a shear
/// run's checkpoint (simulation and run state) in its transient stage (`*-0.1.0.json`, formats
/// 1 and 2), and the same converted to format 3 (`*-format-3.json`), which the writer now writes.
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
        ledger: true,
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
    sim.save(&fixture("simulation-format-3.json")).unwrap();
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
        fixture("shear-checkpoint-format-3.json"),
        serde_json::to_string(&checkpoint).unwrap(),
    )
    .unwrap();
}

/// The bare simulation's checkpoint continues to the Lees-Edwards scene's digest: as written by
/// 0.1.0 (its law saved without its models, format 1), read as the run's law
/// (`Simulation::load_as`), and in format 3 (converted from it by moving its law, histories and
/// material table under `law` with the models named, nothing else touched), read by itself.
#[test]
fn a_simulation_saved_before_the_move_loads_and_continues_bit_for_bit() {
    let old = Sim::load_as(&fixture("simulation-0.1.0.json"), &crate::ds1_law()).unwrap();
    let new = Sim::load(&fixture("simulation-format-3.json")).unwrap();
    for mut sim in [old, new] {
        for _ in 0..STEPS / 2 {
            sim.step().unwrap();
        }
        let got = digest(&sim);
        println!("{got:#018x?}");
        assert_eq!(got, [FIXTURE_TRAJECTORY, FIXTURE_LEDGER]);
    }
}

/// A simulation saved without its law's models is refused, naming its format, where no law is
/// expected; read as another law's (Hooke's spring of twice the stiffness in Hertz's place), it
/// is refused. (With the same numbers it would be read as that law: the models were not saved,
/// and the versions that wrote it read it as the run's law's type, as this one does.)
#[test]
fn a_simulation_without_its_law_models_is_refused_where_no_law_is_expected() {
    let bare = Sim::load(&fixture("simulation-0.1.0.json"))
        .unwrap_err()
        .to_string();
    assert!(bare.contains("format 1 or 2"), "{bare}");
    let ds1 = Preset::named("ds1").unwrap().law().unwrap();
    let hooke = granular_core::ContactLaw::new(
        granular_core::Hooke::new(2e5).unwrap(),
        ds1.damping,
        ds1.tangential,
    )
    .with_attraction(ds1.attraction);
    let other = Sim::load_as(&fixture("simulation-0.1.0.json"), &hooke.into())
        .unwrap_err()
        .to_string();
    assert!(other.contains("is not the run's"), "{other}");
}

/// The bare simulation's trajectory 200 steps after its fixture (constant volume: no step of
/// it is under the control): the Lees-Edwards scene's digest as first recorded, at 6543955,
/// and anew when the pairs' images were fixed at the build (issue 42; the fixture's pairs take
/// their images from its positions as read).
const FIXTURE_TRAJECTORY: u64 = 0xfed1_5cff_5333_2a86;

/// The bare simulation's ledger 200 steps after its fixture: the first half booked by the old
/// spring booking, the second by the trapezoid (recorded at the change, issue 18, and anew with
/// the trajectory, issue 42).
const FIXTURE_LEDGER: u64 = 0x25ea_2507_89e2_086e;

/// The shear run's digests 200 steps after its checkpoint (a run under pressure control):
/// recorded with the fixture, and anew, trajectory and ledger, when the control's strain was
/// split about the drift and its work booked by the virials (issue 19).
const SHEAR_RESUMED: [u64; 2] = [0xcb9a_4d93_3d1a_a0b8, 0xd228_f468_9173_e155];

/// The shear run's checkpoint, as written by 0.1.0 (format 1) and converted to format 3 as the
/// bare simulation's, loads as the run's law's, and its run continues to the recorded digest.
#[test]
fn a_shear_checkpoint_written_before_the_move_loads_and_continues() {
    for name in [
        "shear-checkpoint-0.1.0.json",
        "shear-checkpoint-format-3.json",
    ] {
        let mut checkpoint =
            granular_sim::protocol::runner::load_checkpoint(&fixture(name), &crate::ds1_law())
                .unwrap();
        for _ in 0..STEPS / 2 {
            checkpoint.state.advance(&mut checkpoint.sim).unwrap();
        }
        let got = digest(&checkpoint.sim);
        println!("{name}: {got:#018x?}");
        assert_eq!(got, SHEAR_RESUMED);
    }
}

/// 2400 DS1 grains at solid fraction 0.3, random velocities of order 1 about a shear flow at
/// gammadot = 0.5, in the order of their insertion (random in space), 20 steps in: large enough
/// that the pair loop's two parts run in parallel (more than 1024 pairs) and the grains span
/// five chunks of the passes.
fn gas() -> Sim {
    use granular_sim::state::packing::{Random, bidisperse, random_loose};
    let (mut cell, mut grains) = random_loose(&bidisperse(2400, 1.0, 1.2), 1.0, 0.3, 5).unwrap();
    cell.shear_rate = 0.5;
    crate::sorting::stir(&cell, &mut grains, &mut Random::new(8));
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let mut sim = Simulation::new(law, cell, grains, 2e-3, 0.2).unwrap();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    // What the digests are for: more pairs than the loop runs on the calling thread
    // (`SERIAL_PAIRS`, 1024), more grains than one chunk of the passes (512).
    assert!(
        sim.neighbor_pairs() > 1024,
        "{} pairs",
        sim.neighbor_pairs()
    );
    assert!(sim.grains().len() > 4 * 512);
    sim
}

/// The gas's digests on `threads` threads after 150 more steps: in its insertion order with the
/// ledger, renumbered in space order with the ledger, in its insertion order without the ledger
/// (forces only: no kinetic sums in the kick).
fn gas_digests(threads: usize) -> [[u64; 2]; 3] {
    let steps = |mut sim: Sim| {
        for _ in 0..150 {
            sim.step().unwrap();
        }
        digest(&sim)
    };
    on_threads(threads, || {
        let start = gas();
        let mut sorted = start.clone();
        sorted.sort_grains();
        let mut unbooked = start.clone();
        unbooked.set_ledger(false);
        [steps(start), steps(sorted), steps(unbooked)]
    })
}

/// The gas's digests (trajectory, ledger) by scene, recorded at 334a76e and anew with the
/// pairs' images fixed at the build (issue 42): the 150-grain scenes
/// above run on the calling thread, this one the pair loop's two parts in parallel, the passes'
/// chunks and the sums' order across them (met bit for bit by 2453e3c's kick by each part's
/// thread, measured and reverted: `benches/RESULTS.md`).
const GOLDEN_GAS: [[u64; 2]; 3] = [
    [0x4556_c8ff_480d_2fde, 0x3164_723e_5f79_b1a4],
    [0x4750_8a85_c03f_f5a5, 0xdbf7_a24e_23ee_9224],
    [0x4556_c8ff_480d_2fde, 0x3af5_d94a_f474_fbad],
];

#[test]
fn a_gas_in_two_parallel_parts_keeps_its_arithmetic_on_one_and_two_threads() {
    for threads in [1, 2] {
        let got = gas_digests(threads);
        println!("{threads} thread(s): {got:#018x?}");
        assert_eq!(got, GOLDEN_GAS, "the gas on {threads} thread(s)");
    }
}
