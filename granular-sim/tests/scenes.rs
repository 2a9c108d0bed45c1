//! Scenes with their own material, grains and pressure (issue 17).
//!
//! Units: a scene may use any consistent set. The claim tested is dimensional: a scene whose
//! pressure is 4 times DS1's, with the stiffnesses 4 times and the dashpots 2 times DS1's (the
//! time scale `d sqrt(rho / P)` halved), is DS1 in other units; so is one whose density is 4
//! times DS1's with the dashpots halved (the time scale doubled). Scaling by powers of two is
//! exact in floating point, so the claim holds bit for bit: the same positions, velocities in
//! the ratio of the velocity scales, stresses in the ratio of the pressures, the same mu and I.
//! A constant fixed in reduced units anywhere on the way (a rate, an energy threshold) breaks
//! it.

use granular_sim::io::scene::Scene;
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;
use granular_sim::protocol::shear::{ShearRun, ShearState};

fn scene(kn: f64, gamma_n: f64, density: f64, pressure: f64) -> Preset {
    let text = format!(
        "particles = 60\n\
         [material]\nkn = {kn:e}\ngamma_n = {gamma_n:e}\nmu_p = 0.4\ndensity = {density:e}\n\
         [grains]\ndistribution = \"mixture\"\ndiameters = [1.0, 1.2]\nfractions = [0.5, 0.5]\n\
         [cell]\npressure = {pressure:e}\n"
    );
    Scene::parse(&text, "test scene").unwrap().setup().unwrap()
}

const RUN: ShearRun = ShearRun {
    particles: 60,
    inertial: 0.02,
    transient_strain: 0.5,
    strain: 1.0,
    blocks: 4,
    seed: 3,
    dt_fraction: 0.02,
    max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
    ledger: true,
};

/// `(positions, velocities, stress, dt)` of a 60-grain packing of `preset` prepared and
/// sheared 300 steps at I = 0.02 (its shear rate is below the control's least rate of 0.05 in
/// reduced units, so that this rate is exercised too).
fn run(preset: &Preset) -> Run {
    let mut sim = prepare(preset, RUN.particles, RUN.seed, RUN.dt_fraction).unwrap();
    let mut state = ShearState::begin(&mut sim, &RUN, preset).unwrap();
    for _ in 0..300 {
        state.advance(&mut sim).unwrap();
    }
    let g = sim.grains();
    let s = sim.stress();
    (
        g.position.iter().map(|p| [p.x, p.y, p.z]).collect(),
        g.velocity.iter().map(|v| [v.x, v.y, v.z]).collect(),
        std::array::from_fn(|k| s[(k / 3, k % 3)]),
        sim.dt(),
    )
}

type Run = (Vec<[f64; 3]>, Vec<[f64; 3]>, [f64; 9], f64);

/// DS1's run, made once for the tests that compare with it.
fn ds1() -> &'static Run {
    static DS1: std::sync::OnceLock<Run> = std::sync::OnceLock::new();
    DS1.get_or_init(|| run(&Preset::named("ds1").unwrap()))
}

fn check_scaled(preset: &Preset, velocity: f64, stress: f64, time: f64) {
    let (p0, v0, s0, dt0) = ds1().clone();
    let (p, v, s, dt) = run(preset);
    assert_eq!(p, p0, "positions");
    let scaled: Vec<[f64; 3]> = v0.iter().map(|w| w.map(|c| c * velocity)).collect();
    assert_eq!(v, scaled, "velocities");
    assert_eq!(s, s0.map(|c| c * stress), "stress");
    assert_eq!(dt, dt0 * time, "dt");
}

/// The preset read from its file and the same tables written in a scene are one setup.
#[test]
fn a_scene_with_the_presets_tables_is_the_preset() {
    let mut from_scene = scene(1e5, 2000.0, 1.0, 1.0);
    assert_eq!(from_scene.name, None);
    from_scene.name = Preset::named("ds1").unwrap().name;
    assert_eq!(from_scene, Preset::named("ds1").unwrap());
}

#[test]
fn four_times_the_pressure_is_ds1_in_other_units() {
    // Time scale halved: velocities x2, stresses x4, dt /2.
    check_scaled(&scene(4e5, 4000.0, 1.0, 4.0), 2.0, 4.0, 0.5);
}

#[test]
fn four_times_the_density_is_ds1_in_other_units() {
    // Time scale doubled: velocities /2, stresses as they were, dt x2.
    check_scaled(&scene(1e5, 1000.0, 4.0, 1.0), 0.5, 1.0, 2.0);
}

/// Scene errors name the file, the key and the line; values out of their limits name the key.
#[test]
fn scene_tables_are_checked_by_key() {
    let refused = |text: &str, words: &[&str]| {
        let e = match Scene::parse(text, "s.toml").and_then(|s| s.setup()) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        };
        for w in words {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    };
    refused(
        "[material]\nkn = 1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1\nyoung = 3\n",
        &["s.toml", "young", "line 6"],
    );
    refused(
        "[material]\nkn = -1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1\n",
        &["material.kn = -100000", "positive"],
    );
    refused(
        "[material]\nkn = 1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 0\n",
        &["material.density = 0"],
    );
    refused(
        "[cell]\npressure = -3\n",
        &["cell.pressure = -3", "positive"],
    );
    refused(
        "[grains]\ndistribution = \"gaussian\"\n",
        &[
            "s.toml",
            "gaussian",
            "one",
            "mixture",
            "uniform",
            "log-normal",
        ],
    );
    refused(
        "[grains]\ndistribution = \"uniform\"\nmin = 1\nmax = 9\n",
        &["9 times", "the 4"],
    );
}
