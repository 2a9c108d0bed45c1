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

/// `[cell] wall_thickness` and `wall_mass_ratio` make the walls: grains within the thickness of
/// the bottom and top glued into them, the top wall that many times its grains' mass. The
/// defaults are one largest diameter and ten.
#[test]
fn the_cell_table_makes_the_walls() {
    use granular_sim::protocol::walls_shear::WallShearState;
    let run = ShearRun {
        particles: 150,
        ..RUN
    };
    let walls = |cell: &str| {
        let text = format!("preset = \"ds1\"\n[cell]\npressure = 1\n{cell}");
        let preset = Scene::parse(&text, "walls.toml").unwrap().setup().unwrap();
        let (sim, _) = WallShearState::begin(&preset, &run, 0.3, 3.0).unwrap();
        let w = sim.boundary().walls().unwrap();
        let top: f64 = sim.grains().mass[w.top_start..].iter().sum();
        (w.bottom_surface, w.top_mass / top, w.top_start - w.free)
    };
    let (thickness, ratio, bottom) = walls("");
    assert_eq!(thickness, 1.2);
    // top_mass = ratio * sum, divided by the same sum: the ratio to within two roundings.
    assert!((ratio / 10.0 - 1.0).abs() < 4.0 * f64::EPSILON, "{ratio}");
    // 150 grains make a cell 5.7 high: a wall layer under a quarter of it.
    let (thickness, ratio, thick_bottom) = walls("wall_thickness = 1.4\nwall_mass_ratio = 20\n");
    assert_eq!(thickness, 1.4);
    assert!((ratio / 20.0 - 1.0).abs() < 4.0 * f64::EPSILON, "{ratio}");
    // The thicker layer holds more grains.
    assert!(thick_bottom > bottom, "{thick_bottom} against {bottom}");
    // One too thick for the cell is refused naming the key.
    let text = "preset = \"ds1\"\n[cell]\npressure = 1\nwall_thickness = 2.4\n";
    let preset = Scene::parse(text, "walls.toml").unwrap().setup().unwrap();
    let Err(e) = WallShearState::begin(&preset, &run, 0.3, 3.0) else {
        panic!("a wall layer of 2.4 in a cell 5.7 high was accepted")
    };
    let e = e.to_string();
    assert!(
        e.contains("cell.wall_thickness = 2.4")
            && e.contains("under a quarter of the prepared cell's height"),
        "{e}"
    );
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
    for (key, value, limit) in [
        (
            "wall_thickness",
            "0.6",
            "at least the largest grain diameter, 1.2",
        ),
        ("wall_thickness", "inf", "finite"),
        ("wall_mass_ratio", "0", "finite and positive"),
        ("wall_mass_ratio", "-2", "finite and positive"),
    ] {
        refused(
            &format!("[cell]\npressure = 1\n{key} = {value}\n"),
            &[&format!("cell.{key} = {value}"), limit],
        );
    }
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
