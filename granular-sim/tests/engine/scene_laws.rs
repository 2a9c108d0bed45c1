//! The contact law a scene names (issue 17): its models by name, its stiffness from Young's
//! modulus and Poisson's ratio, its damping from a target restitution; run by the same protocols
//! as the presets' law, and resumed from checkpoints.

use granular_core::{ContactLaw, restitution};
use granular_sim::io::scene::Scene;
use granular_sim::law_choice::{Damping, LawVisitor, Normal, Tangential};
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::{contact_time, prepare_with};
use granular_sim::protocol::runner::{
    CHECKPOINT_FORMAT, Monitor, Outcome, ShearCheckpoint, drive, parse_checkpoint,
};
use granular_sim::protocol::shear::{ShearRun, ShearState, shear};
use std::path::Path;

fn setup(material: &str) -> Preset {
    let text = format!(
        "[material]\n{material}\n[grains]\ndistribution = \"mixture\"\n\
         diameters = [1.0, 1.2]\nfractions = [0.5, 0.5]\n[cell]\npressure = 1.0\n"
    );
    Scene::parse(&text, "test scene")
        .and_then(|s| s.setup())
        .unwrap()
}

/// DS1's numbers without grain friction.
const FRICTIONLESS: &str = "tangential = \"none\"\nkn = 1e5\ngamma_n = 2000\ndensity = 1";

/// The stiffnesses from `E` and `nu` are LAMMPS's `pair gran` formulas for Hertz: with
/// `G = E / (2 (1 + nu))`, `Kn = 4 G / (3 (1 - nu))` and `Kt = 4 G / (2 - nu)`; the same
/// numbers written as `E* = E / (2 (1 - nu^2))`, `Kn = 4/3 E*` (Hertz's sphere) and
/// `Kt = 8 G*`, `G* = G / (2 (2 - nu))` (Mindlin's). Agreement to a few ulps: the two forms
/// round differently.
#[test]
fn youngs_modulus_and_poisson_ratio_give_hertz_and_mindlin_stiffnesses() {
    let (e, nu) = (63e6, 0.23);
    let preset = setup(&format!(
        "youngs_modulus = {e:e}\npoisson_ratio = {nu}\ngamma_n = 0\nmu_p = 0.1\ndensity = 2500"
    ));
    let e_star = e / (2.0 * (1.0 - nu * nu));
    let g_star = e / (2.0 * (1.0 + nu)) / (2.0 * (2.0 - nu));
    approx::assert_relative_eq!(preset.law.kn, 4.0 / 3.0 * e_star, max_relative = 4e-16);
    approx::assert_relative_eq!(preset.law.kt, 8.0 * g_star, max_relative = 4e-16);
    // Hooke has no Young's modulus.
    let hooke = Scene::parse(
        &format!(
            "[material]\nnormal = \"hooke\"\nyoungs_modulus = {e:e}\npoisson_ratio = {nu}\n\
             gamma_n = 0\nmu_p = 0.1\ndensity = 2500\n"
        ),
        "s.toml",
    )
    .and_then(|s| s.setup())
    .unwrap_err()
    .to_string();
    assert!(hooke.contains("material.youngs_modulus"), "{hooke}");
}

/// Hertz with Tsuji's damping restitutes one `e` at every impact speed (the equations of a
/// head-on impact are then invariant under a change of the speed scale), so a target
/// restitution met at the reference speed is met at a hundred times less and ten times more.
/// The impact integrator steps a fixed fraction of the contact time, so the invariance holds in
/// it too, up to rounding: 1e-9 allows for that and the calibration's own 1e-10 in `e`.
#[test]
fn a_tsuji_restitution_target_holds_at_every_impact_speed() {
    let preset = setup(
        "damping = \"tsuji\"\nrestitution = 0.7\nkn = 1e5\nmu_p = 0.5\ndensity = 1\n\
         restitution_speed = 1.0",
    );
    assert!(preset.law.damping_parameter > 0.0);
    assert_eq!(
        preset.law.restitution, None,
        "calibrated once, when the scene is read"
    );
    struct Impacts;
    impl LawVisitor for Impacts {
        type Output = Vec<f64>;
        fn visit<N: Normal, D: Damping, T: Tangential>(
            self,
            law: ContactLaw<N, D, T>,
        ) -> Result<Vec<f64>, granular_sim::SimError> {
            // Two grains of diameter 1, density 1: m_eff = pi / 12, R_eff = 1 / 4.
            let m = std::f64::consts::PI / 12.0;
            [0.01, 1.0, 10.0]
                .iter()
                .map(|&v| Ok(restitution::normal_impact(&law, m, 0.25, v)?.restitution))
                .collect()
        }
    }
    for e in preset.visit_law(Impacts).unwrap() {
        approx::assert_abs_diff_eq!(e, 0.7, epsilon = 1e-9);
    }
}

/// The contact time of a Hooke contact is `pi sqrt(m_eff / k_n)` whatever the pressure (the
/// preparation's time step is a fraction of it).
#[test]
fn a_hooke_contact_time_is_independent_of_the_pressure() {
    let preset = setup("normal = \"hooke\"\nkn = 2e4\ngamma_n = 10\nmu_p = 0.4\ndensity = 1");
    let m_eff = std::f64::consts::PI / 12.0;
    let expected = std::f64::consts::PI * (m_eff / 2e4).sqrt();
    approx::assert_relative_eq!(contact_time(&preset, 1.0), expected, max_relative = 1e-15);
    approx::assert_relative_eq!(contact_time(&preset, 7.0), expected, max_relative = 1e-15);
}

/// A law's errors name its key, the value and the limit.
#[test]
fn law_keys_are_checked_by_name() {
    let refused = |material: &str, words: &[&str]| {
        let text = format!("[material]\n{material}\n");
        let e = match Scene::parse(&text, "s.toml").and_then(|s| s.setup()) {
            Ok(_) => panic!("accepted: {material}"),
            Err(e) => e.to_string(),
        };
        for w in words {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    };
    refused(
        "damping = \"stokes\"\nkn = 1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1",
        &["stokes", "viscoelastic", "tsuji", "linear", "none"],
    );
    refused(
        "tangential = \"none\"\nkn = 1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1",
        &["material.mu_p = 0.4", "frictionless"],
    );
    refused(
        "kn = 1e5\ngamma_n = 1\ndensity = 1",
        &["material.mu_p", "required"],
    );
    refused(
        "damping = \"tsuji\"\nkn = 1e5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1",
        &["material.gamma_n = 1", "alpha"],
    );
    refused(
        "kn = 1e5\nrestitution = 1.5\nmu_p = 0.4\ndensity = 1",
        &["material.restitution = 1.5", "(0, 1]"],
    );
    refused(
        "kn = 1e5\ngamma_n = 1\nrestitution = 0.5\nmu_p = 0.4\ndensity = 1",
        &[
            "material.gamma_n = 1",
            "material.restitution = 0.5",
            "one way",
        ],
    );
    refused(
        "youngs_modulus = 1e6\npoisson_ratio = 0.5\ngamma_n = 1\nmu_p = 0.4\ndensity = 1",
        &["material.poisson_ratio = 0.5", "[0, 0.5)"],
    );
    refused(
        "kn = 1e5\nyoungs_modulus = 1e6\npoisson_ratio = 0.2\ngamma_n = 1\nmu_p = 0.4\ndensity = 1",
        &["material.kn", "one way"],
    );
}

const RUN: ShearRun = ShearRun {
    particles: 100,
    inertial: 0.1,
    transient_strain: 1.0,
    strain: 2.0,
    blocks: 4,
    seed: 5,
    dt_fraction: 0.02,
    max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
    ledger: true,
};

/// A steady shear of `preset`'s grains made of its own law.
struct Sheared<'a>(&'a Preset);

impl LawVisitor for Sheared<'_> {
    type Output = ShearSummary;
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<ShearSummary, granular_sim::SimError> {
        let mut sim = prepare_with(law, self.0, RUN.particles, RUN.seed, RUN.dt_fraction)?;
        shear(&mut sim, &RUN, self.0)
    }
}

/// Frictionless grains, the law's only change from DS1: no tangential force, so Eq. 8's
/// sliding part is exactly zero; Eq. 5 still equals Eq. 7 (the energy balance holds for any
/// law: within 3 standard errors of their block-by-block difference); and, as simulations of
/// frictionless spheres find (Peyneau and Roux 2008: mu about 0.1 and phi about 0.64 as
/// I -> 0), the flow is weaker and denser than DS1's at the same I: both differences more than
/// 3 combined standard errors.
#[test]
fn frictionless_grains_flow_weaker_and_denser_than_ds1() {
    let frictionless = setup(FRICTIONLESS);
    let ds1 = Preset::named("ds1").unwrap();
    let smooth = frictionless.visit_law(Sheared(&frictionless)).unwrap();
    let rough = ds1.visit_law(Sheared(&ds1)).unwrap();
    println!(
        "frictionless mu {:?} phi {:?}; ds1 mu {:?} phi {:?}",
        smooth.mu_eq7_total, smooth.solid_fraction, rough.mu_eq7_total, rough.solid_fraction
    );
    assert_eq!(smooth.mu_s.mean, 0.0, "no sliding work without friction");
    let d = smooth.mu_eq5_minus_eq7;
    assert!(d.mean.abs() < 3.0 * d.error, "Eq. 5 - Eq. 7 = {d:?}");
    let apart = |a: granular_sim::measure::summary::Estimate,
                 b: granular_sim::measure::summary::Estimate| {
        (a.mean - b.mean) / (a.error.hypot(b.error))
    };
    let weaker = apart(rough.mu_eq7_total, smooth.mu_eq7_total);
    let denser = apart(smooth.solid_fraction, rough.solid_fraction);
    assert!(
        weaker > 3.0,
        "mu: DS1 above frictionless by {weaker} errors"
    );
    assert!(
        denser > 3.0,
        "phi: frictionless above DS1 by {denser} errors"
    );
}

/// A run of a scene's own law checkpointed halfway and continued from the file gives the
/// uninterrupted run's summary to the last bit (the checkpoint holds the law's own history
/// type: none for frictionless grains).
#[test]
fn a_frictionless_run_resumes_bit_for_bit() {
    let preset = setup(FRICTIONLESS);
    struct Resumed<'a>(&'a Preset);
    impl LawVisitor for Resumed<'_> {
        type Output = ();
        fn visit<N: Normal, D: Damping, T: Tangential>(
            self,
            law: ContactLaw<N, D, T>,
        ) -> Result<(), granular_sim::SimError> {
            let run = ShearRun {
                particles: 40,
                strain: 0.5,
                transient_strain: 0.3,
                ..RUN
            };
            let mut sim = prepare_with(law, self.0, run.particles, run.seed, run.dt_fraction)?;
            let mut state = ShearState::begin(&mut sim, &run, self.0)?;
            while state.progress() < 0.5 {
                state.advance(&mut sim)?;
            }
            let text = serde_json::to_string(&ShearCheckpoint {
                format: CHECKPOINT_FORMAT,
                sim: sim.clone(),
                state: state.clone(),
            })
            .unwrap();
            let whole = drive(&mut sim, &mut state, &mut Monitor::quiet())?;
            let ShearCheckpoint {
                mut sim, mut state, ..
            } = parse_checkpoint(&text, Path::new("checkpoint.json"), &law.into())?;
            assert!(sim.law() == law);
            let resumed = drive(&mut sim, &mut state, &mut Monitor::quiet())?;
            let (Outcome::Finished(a), Outcome::Finished(b)) = (whole, resumed) else {
                panic!("halted");
            };
            assert_eq!(a.mu_eq7_total, b.mu_eq7_total);
            assert_eq!(a.solid_fraction, b.solid_fraction);
            assert_eq!(a.mu_eq5, b.mu_eq5);
            Ok(())
        }
    }
    preset.visit_law(Resumed(&preset)).unwrap();
}

/// The scene the README shows, read and checked as `granular run` reads it.
#[test]
fn the_scenes_in_the_readme_read() {
    let readme = include_str!("../../../README.md");
    let block = readme
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap();
    let scene = Scene::parse(block, "README.md").unwrap();
    scene.validate().unwrap();
    assert_eq!(
        scene.setup().unwrap().law.tangential,
        granular_sim::law_choice::TangentialChoice::None
    );
}

/// Two materials mix as LAMMPS's `pair granular` mixes them: LAMMPS's own example (its issue
/// 4141), E = 400 and 600 with nu = 0.2 for both, has the effective modulus 250, so
/// `Kn = 4/3 E* = 1000/3` between them; each with itself keeps its own `Kn`; the friction and the
/// damping are geometric means. To a few ulps: the harmonic mean rounds differently from E*.
#[test]
fn two_materials_mix_as_lammps_pair_granular() {
    let text = "[[material]]\nname = \"a\"\nyoungs_modulus = 400\npoisson_ratio = 0.2\n\
                gamma_n = 4\nmu_p = 0.4\ndensity = 1\n\
                [[material]]\nname = \"b\"\nyoungs_modulus = 600\npoisson_ratio = 0.2\n\
                gamma_n = 9\nmu_p = 0.9\ndensity = 3\n\
                [grains]\ndistribution = \"mixture\"\ndiameters = [1.0, 1.0]\n\
                fractions = [0.5, 0.5]\nmaterials = [\"a\", \"b\"]\n[cell]\npressure = 1.0\n";
    let preset = Scene::parse(text, "two.toml")
        .and_then(|s| s.setup())
        .unwrap();
    let [aa, ab, ba, bb] = preset.material_laws[..] else {
        panic!("{:?}", preset.material_laws)
    };
    assert_eq!(ab, ba);
    approx::assert_relative_eq!(ab.kn, 1000.0 / 3.0, max_relative = 4e-16);
    approx::assert_relative_eq!(
        aa.kn,
        4.0 / 3.0 * 400.0 / (2.0 * 0.96),
        max_relative = 4e-16
    );
    approx::assert_relative_eq!(
        bb.kn,
        4.0 / 3.0 * 600.0 / (2.0 * 0.96),
        max_relative = 4e-16
    );
    approx::assert_relative_eq!(ab.damping_parameter, 6.0, max_relative = 4e-16);
    approx::assert_relative_eq!(ab.friction, 0.6, max_relative = 4e-16);
    assert_eq!(preset.law, aa);
    // Half the solid volume of each: the mean density 2.
    assert_eq!(preset.density, 2.0);
    assert_eq!(preset.class_materials, [0, 1]);
    let refused = |text: &str, words: &[&str]| {
        let e = Scene::parse(text, "s.toml")
            .and_then(|s| s.setup())
            .unwrap_err()
            .to_string();
        for w in words {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    };
    refused(
        &text.replace("materials = [\"a\", \"b\"]", "materials = [\"a\", \"c\"]"),
        &["grains.materials", "\"c\"", "a, b"],
    );
    refused(
        &text
            .replace("name = \"b\"\n", "name = \"b\"\ntangential = \"none\"\n")
            .replace("mu_p = 0.9\n", ""),
        &["\"b\"", "other models"],
    );
    refused(
        &text.replace("materials = [\"a\", \"b\"]\n", ""),
        &["grains.materials"],
    );
    refused("material = []\n", &["material = []", "at least one"]);
}

/// Grains of two materials that are one material under two names run the one-material run to
/// the bit: the pair-law table gives every pair the same law, the masses the same density.
#[test]
fn two_names_for_one_material_run_the_one_material_run() {
    let material = "kn = 1e5\ngamma_n = 2000\nmu_p = 0.4\ndensity = 1\n";
    let one = setup(material);
    let two = Scene::parse(
        &format!(
            "[[material]]\nname = \"a\"\n{material}[[material]]\nname = \"b\"\n{material}\
             [grains]\ndistribution = \"mixture\"\ndiameters = [1.0, 1.2]\n\
             fractions = [0.5, 0.5]\nmaterials = [\"b\", \"a\"]\n[cell]\npressure = 1.0\n"
        ),
        "two.toml",
    )
    .and_then(|s| s.setup())
    .unwrap();
    assert_eq!(two.material_laws.len(), 4);
    struct Positions<'a>(&'a Preset);
    impl LawVisitor for Positions<'_> {
        type Output = (Vec<granular_core::Vector>, Vec<u16>);
        fn visit<N: Normal, D: Damping, T: Tangential>(
            self,
            law: ContactLaw<N, D, T>,
        ) -> Result<Self::Output, granular_sim::SimError> {
            let run = ShearRun {
                particles: 60,
                ..RUN
            };
            let mut sim = prepare_with(law, self.0, run.particles, run.seed, run.dt_fraction)?;
            let mut state = ShearState::begin(&mut sim, &run, self.0)?;
            for _ in 0..200 {
                state.advance(&mut sim)?;
            }
            Ok((sim.grains().position.clone(), sim.grains().material.clone()))
        }
    }
    let (a, _) = one.visit_law(Positions(&one)).unwrap();
    let (b, materials) = two.visit_law(Positions(&two)).unwrap();
    assert_eq!(a, b);
    // Both materials are there: the large class is "b" (1), the small "a" (0).
    assert!(
        materials.contains(&0) && materials.contains(&1),
        "{materials:?}"
    );
}

/// `[output] ledger = false` evaluates forces only: the same forces to the bit
/// (`ContactLaw::forces`), so the same run, with Eq. 7, phi and Z to the bit, and nothing the
/// ledger gives reported (NaN: Eq. 5, Eq. 8's parts, the residual). Runs between walls, which
/// measure their layer's dissipation, refuse it.
#[test]
fn a_run_without_the_ledger_is_the_same_run_reporting_no_eq5() {
    let ds1 = Preset::named("ds1").unwrap();
    let run = ShearRun {
        particles: 60,
        strain: 0.5,
        transient_strain: 0.3,
        ..RUN
    };
    let summary = |ledger: bool| {
        let mut sim =
            prepare_with(ds1.law().unwrap(), &ds1, run.particles, run.seed, 0.02).unwrap();
        shear(&mut sim, &ShearRun { ledger, ..run }, &ds1).unwrap()
    };
    let (on, off) = (summary(true), summary(false));
    assert_eq!(off.mu_eq7_total, on.mu_eq7_total);
    assert_eq!(off.solid_fraction, on.solid_fraction);
    assert_eq!(off.coordination, on.coordination);
    assert!(on.mu_eq5.mean.is_finite() && on.energy_residual_fraction.is_finite());
    for (what, e) in [
        ("mu_eq5", off.mu_eq5),
        ("mu_n", off.mu_n),
        ("mu_s", off.mu_s),
        ("mu_eq5_minus_eq7", off.mu_eq5_minus_eq7),
        ("mu_pressure_control", off.mu_pressure_control),
    ] {
        assert!(e.mean.is_nan(), "{what} = {e:?} without the ledger");
    }
    assert!(off.energy_residual_fraction.is_nan());
    let walls = Scene::parse("boundary = \"walls\"\n[output]\nledger = false\n", "s.toml")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        walls.contains("output.ledger = false") && walls.contains("walls"),
        "{walls}"
    );
}
