//! Lees-Edwards shear at constant volume: the cell held at a solid fraction instead of at a
//! normal stress, the pressure measured instead of imposed.

use granular_sim::io::scene::Scene;
use granular_sim::law_choice::{Damping, LawVisitor, Normal, Tangential};
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::{bring_to_solid_fraction, prepare, prepare_with};
use granular_sim::protocol::shear::{Hold, ShearRun, ShearState, Stage, shear_held};

/// A shear run of a scene's own law (compiled for it by [`Preset::visit_law`]).
struct Sheared<'a> {
    preset: &'a Preset,
    run: ShearRun,
    hold: Hold,
}

impl LawVisitor for Sheared<'_> {
    type Output = ShearSummary;
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: granular_core::ContactLaw<N, D, T>,
    ) -> Result<ShearSummary, granular_sim::SimError> {
        let mut sim = prepare_with(law, self.preset, self.run.particles, self.run.seed, 0.02)?;
        shear_held(&mut sim, &self.run, self.preset, self.hold)
    }
}

fn run(particles: usize, inertial: f64, strain: f64) -> ShearRun {
    ShearRun {
        particles,
        inertial,
        transient_strain: 1.0,
        strain,
        blocks: 5,
        seed: 1,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    }
}

/// A strain to a solid fraction that would take more steps than the budget is refused before
/// it starts. Without a target the volume held is the prepared packing's: every length of the cell is the
/// prepared one to the bit through the whole run (nothing strains it), the strain rate of the
/// height (`beta`) and the pressure control's share are zero in every block, and the solid
/// fraction reported is the prepared one (it cannot change: a sum of the same volumes over the
/// same cell, to rounding of the mean of equal samples, 1e-14).
#[test]
fn the_prepared_volume_is_held_to_the_bit() {
    let preset = Preset::named("ds1").unwrap();
    let mut sim = prepare(&preset, 120, 3, 0.02).unwrap();
    let lengths = sim.cell().length;
    let phi = sim.grains().solid_volume() / sim.cell().volume();
    // A strain that needs more steps than the budget is refused before any step is taken.
    let prepared_steps = sim.steps();
    let refused = bring_to_solid_fraction(&mut sim, &preset, 0.01, 10).unwrap_err();
    let refused = refused.to_string();
    assert!(
        refused.contains("cell.solid_fraction = 0.01") && refused.contains("max_steps = 10"),
        "{refused}"
    );
    assert_eq!((sim.cell().length, sim.steps()), (lengths, prepared_steps));
    let run = run(120, 0.1, 0.5);
    let mut state = ShearState::begin_held(
        &mut sim,
        &run,
        &preset,
        Hold::Volume {
            solid_fraction: None,
        },
    )
    .unwrap();
    assert!(sim.pressure_control().is_none());
    while state.stage != Stage::Done {
        state.advance(&mut sim).unwrap();
        assert_eq!(sim.cell().length, lengths, "step {}", sim.steps());
    }
    for b in state.blocks() {
        assert_eq!(b.beta, 0.0, "{b:?}");
        assert_eq!(b.mu_pressure_control, 0.0, "{b:?}");
        assert!(
            (b.solid_fraction - phi).abs() <= 1e-14,
            "{b:?} against {phi}"
        );
    }
    let summary = state.summary(&sim).unwrap();
    assert!(
        (summary.solid_fraction.mean - phi).abs() <= 1e-14,
        "{:?}",
        summary.solid_fraction
    );
}

/// Bagnold's scaling at a fixed solid fraction below jamming: for grains rigid enough and a
/// restitution that does not depend on the impact speed (Hertz with Tsuji's damping), the only
/// time scale is `1 / gammadot`, so the stress is `rho d^2 gammadot^2 f(phi)`: doubling the
/// shear rate multiplies the pressure by 4 and leaves `mu` as it is. The grains' softness
/// enters as their relative overlap at the measured pressure (below 1e-3 here), far under the
/// statistics. Tolerance: 3 combined block standard errors, each block error scaled by 2.4,
/// the largest factor by which block errors understated the scatter across replicas in
/// benches/RESULTS.md "Errors from independent replicas" (the solid fraction's at I = 0.5;
/// at constant volume nothing pulls the pressure back as the control does). The solid fraction reached is the target to rounding (1e-12), and
/// the measured pressure is not the scene's: the volume, not the stress, is imposed.
#[test]
fn at_constant_volume_the_pressure_scales_as_the_shear_rate_squared() {
    let scene = Scene::parse(
        r#"
particles = 300
boundary = "lees-edwards-constant-volume"
[material]
normal = "hertz"
damping = "tsuji"
tangential = "history"
kn = 1e5
restitution = 0.7
mu_p = 0.4
density = 1.0
[cell]
pressure = 1.0
solid_fraction = 0.5
"#,
        "test scene",
    )
    .unwrap();
    scene.validate().unwrap();
    let preset = scene.setup().unwrap();
    let hold = Hold::Volume {
        solid_fraction: Some(0.5),
    };
    let measure = |inertial: f64| {
        preset
            .visit_law(Sheared {
                preset: &preset,
                run: run(300, inertial, 2.0),
                hold,
            })
            .unwrap()
    };
    let slow = measure(0.1);
    let fast = measure(0.2);
    for s in [&slow, &fast] {
        println!(
            "P {:.5} +- {:.5}, mu {:.4} +- {:.4}, I {:.4}, phi {:.6}, Z {:.3}",
            s.pressure.mean,
            s.pressure.error,
            s.mu_eq7_total.mean,
            s.mu_eq7_total.error,
            s.inertial_number.mean,
            s.solid_fraction.mean,
            s.coordination.mean
        );
        assert!(
            (s.solid_fraction.mean - 0.5).abs() <= 1e-12,
            "{:?}",
            s.solid_fraction
        );
        assert!(
            (s.pressure.mean - 1.0).abs() > 10.0 * s.pressure.error,
            "the pressure is the scene's: {:?}",
            s.pressure
        );
    }
    let understated = 2.4;
    let ratio = fast.pressure.mean / slow.pressure.mean;
    let ratio_error = ratio
        * understated
        * ((fast.pressure.error / fast.pressure.mean).powi(2)
            + (slow.pressure.error / slow.pressure.mean).powi(2))
        .sqrt();
    println!("P ratio {ratio:.4} +- {ratio_error:.4} (Bagnold: 4)");
    assert!(
        (ratio - 4.0).abs() <= 3.0 * ratio_error,
        "P(2 gammadot) / P(gammadot) = {ratio} +- {ratio_error}, not 4"
    );
    let mu_error =
        understated * (fast.mu_eq7_total.error.powi(2) + slow.mu_eq7_total.error.powi(2)).sqrt();
    assert!(
        (fast.mu_eq7_total.mean - slow.mu_eq7_total.mean).abs() <= 3.0 * mu_error,
        "mu {:?} at gammadot, {:?} at 2 gammadot",
        slow.mu_eq7_total,
        fast.mu_eq7_total
    );
}
