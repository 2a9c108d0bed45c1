//! Oblique impacts (sliding and sticking) and the stability limit of the time step.

use granular_core::{DampingModel, NormalModel, TangentialModel};
use granular_sim::presets::Preset;
use granular_sim::protocol::collide::{TimeStep, collide, contact_time};
use verification::collisions::{UNIT_MASS, impact, run};

/// Gross sliding (v_t = 10 v_n): the tangential impulse is mu_p times the normal impulse, and
/// each grain spins up by R |J_t| / I, I = (2/5) m R^2 (impulses integrated along the turning
/// contact frame). Sliding holds at every step, so both identities hold to the quadrature of
/// the impulse against the kicks, O(dt^2) ~ 1e-4 at t_c/100: tolerance 1e-3 relative.
#[test]
fn gross_sliding_impulse_is_mu_times_normal_impulse() {
    let preset = Preset::named("ds1").unwrap();
    let law = preset.law().unwrap();
    let report = run(law, &impact(0.1, 1.0, 0.01));
    let ratio = report.tangential_impulse / report.normal_impulse;
    println!(
        "J_t / J_n = {ratio} (mu_p = 0.4), omega1 = {:?}",
        report.omega1
    );
    assert!((ratio / 0.4 - 1.0).abs() < 1e-3, "J_t / J_n = {ratio}");
    let spin = 0.5 * report.tangential_impulse.abs() / (0.4 * UNIT_MASS * 0.25);
    for omega in [report.omega1, report.omega2] {
        assert!(
            (omega[2] / spin - 1.0).abs() < 1e-3,
            "omega_z {} against {spin}",
            omega[2]
        );
    }
    // In ds1 the tangential dashpot alone (s m_eff gamma_t v_t) exceeds mu_p |F_n| at this
    // speed, so LAMMPS's rescaling holds the full dashpot force and sets the spring backwards:
    // the Coulomb channel is negative and the viscous one exceeds their sum. The sum is the
    // tangential dissipation and must be positive.
    let tangential = report.coulomb_sliding + report.tangential_viscous;
    println!(
        "coulomb {} + tangential viscous {} = {tangential}",
        report.coulomb_sliding, report.tangential_viscous
    );
    assert!(tangential > 0.0);
}

/// At small tangential speed the contact sticks: Coulomb sliding is a negligible part of the
/// dissipation (< 1%) and the spring reverses the contact velocity (e_t > 0).
#[test]
fn small_tangential_speed_sticks() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let report = run(law, &impact(0.1, 0.005, 0.01));
    println!(
        "sliding {} of {} dissipated, e_t {:?}",
        report.coulomb_sliding, report.dissipated, report.e_t
    );
    assert!(report.coulomb_sliding.abs() < 0.01 * report.dissipated);
    assert!(report.e_t.unwrap() > 0.0);
}

fn limit_for<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: &granular_core::ContactLaw<N, D, T>,
    vn: f64,
) -> f64 {
    let i = contact_time(law, &impact(vn, 0.0, 0.01)).unwrap();
    law.stability_limit(i.effective_mass, i.effective_radius, i.max_overlap)
}

/// A step just under the stability limit integrates without blowing up, but its rebound is
/// faster than the approach (e = 1.107 for ds1 at v = 0.1 at 0.99 of the limit, so the limit
/// is one of stability, not of accuracy): a failed integration, refused as one with e_n named;
/// just over the limit, a clear error that names the step and the limit.
#[test]
fn time_step_at_the_stability_limit() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let limit = limit_for(&law, 0.1);
    let under = collide(
        law,
        &granular_sim::protocol::collide::Collision {
            time_step: TimeStep::Absolute(0.99 * limit),
            ..impact(0.1, 0.0, 0.01)
        },
    );
    let message = under.unwrap_err().to_string();
    println!("limit {limit:.4e}: at 0.99 limit: {message}");
    assert!(
        message.starts_with("failed integration: e_n = 1.1") && message.contains("> 1"),
        "{message}"
    );
    let over = collide(
        law,
        &granular_sim::protocol::collide::Collision {
            time_step: TimeStep::Absolute(1.01 * limit),
            ..impact(0.1, 0.0, 0.01)
        },
    );
    let message = over.unwrap_err().to_string();
    assert!(
        message.contains("stability limit") && message.contains(&format!("{limit}")),
        "{message}"
    );
}

/// Grazing impacts on a wall, flat or a wall grain (a sphere of infinite mass), with friction
/// never gain energy. LAMMPS's `fix wall/gran hooke/history` did (its PR #5007: up to +34% at
/// mu = 0.5 about 76 degrees from the normal, the rebound's tangential speed above the incoming
/// one). Here, for Hooke and Hertz with history at mu_p = 0.5, from 10 to 88 degrees: the
/// kinetic energy after is below the one before (a frictional, damped impact dissipates far more
/// than the integrator's 3e-4 at t_c/100), and the contact point's tangential speed after is at
/// most the incoming one.
#[test]
fn grazing_impacts_on_a_wall_do_not_gain_energy() {
    let parameters =
        granular_core::LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 50.0, 25.0, 0.5).unwrap();
    let hooke = parameters.hooke_history().unwrap();
    let hertz = parameters.hertz_history().unwrap();
    use granular_sim::protocol::collide::Partner;
    for (degrees, partner) in (10..=85)
        .step_by(5)
        .chain([88])
        .flat_map(|d| [(d, Partner::Wall), (d, Partner::WallGrain)])
    {
        let angle = (degrees as f64).to_radians();
        let collision = granular_sim::protocol::collide::Collision {
            partner,
            ..impact(angle.cos(), angle.sin(), 0.01)
        };
        for (name, report) in [
            ("hooke", run(hooke, &collision)),
            ("hertz", run(hertz, &collision)),
        ] {
            let gain = report.kinetic_after / report.kinetic_before - 1.0;
            let e_t = report.e_t.unwrap();
            if degrees % 20 == 10 {
                println!(
                    "{name} {partner:?} {degrees} deg: e_n {:.4} e_t {e_t:.4} gain {gain:.4}",
                    report.e_n
                );
            }
            assert!(
                gain < 0.0,
                "{name} {partner:?} {degrees} deg: gained {gain}"
            );
            assert!(
                e_t.abs() <= 1.0,
                "{name} {partner:?} {degrees} deg: e_t = {e_t}"
            );
        }
    }
}
