//! Steady Lees-Edwards shear at constant normal stress, reduced size (300 DS1 grains).

use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;
use granular_sim::protocol::shear::{ShearRun, ShearState, Stage};

/// One run at I = 0.1 over a strain of 2 after a transient of 1 (about 10 s on one core):
/// - Eq. 5 agrees with Eq. 7 (total stress) within three combined block standard errors;
/// - the pressure holds its target within three standard errors, I its target within 2%;
/// - the velocity profile is the imposed one: the slope of v_x against y, averaged over the
///   samples, is gammadot within three block standard errors;
/// - both pressure conventions describe one stress: in every block `mu` times the confining
///   stress is the same shear stress whether that stress is `sigma_yy` or `tr(sigma) / 3`, and
///   `I^2` times it the same `(gammadot d)^2 rho` (to rounding: a few operations, 1e-12).
#[test]
fn steady_shear_eq5_matches_eq7_and_the_profile_is_linear() {
    let preset = Preset::named("ds1").unwrap();
    let mut sim = prepare(&preset, 300, 1, 0.02).unwrap();
    let run = ShearRun {
        particles: 300,
        inertial: 0.1,
        transient_strain: 1.0,
        strain: 2.0,
        blocks: 5,
        seed: 1,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let mut state = ShearState::begin(&mut sim, &run, &preset).unwrap();
    while state.stage != Stage::Done {
        state.advance(&mut sim).unwrap();
    }
    let s = state.summary(&sim).unwrap();
    assert_eq!(s.particles, 300);
    for b in state.blocks() {
        let shear_stress = b.mu_eq7_total * b.pressure;
        let same = b.mu_eq7_mean_stress * b.mean_stress;
        assert!(
            (same - shear_stress).abs() <= 1e-12 * shear_stress.abs(),
            "{b:?}"
        );
        let rate = b.inertial_number.powi(2) * b.pressure;
        let again = b.inertial_number_mean_stress.powi(2) * b.mean_stress;
        assert!((again - rate).abs() <= 1e-12 * rate, "{b:?}");
    }
    println!(
        "mean stress {:.4} +- {:.4}; mu with it {:.4} +- {:.4}; I with it {:.4}",
        s.mean_stress.mean,
        s.mean_stress.error,
        s.mu_eq7_mean_stress.mean,
        s.mu_eq7_mean_stress.error,
        s.inertial_number_mean_stress.mean
    );
    let combined = (s.mu_eq5.error.powi(2) + s.mu_eq7_total.error.powi(2)).sqrt();
    println!(
        "mu Eq. 5 {:.4} +- {:.4}, Eq. 7 total {:.4} +- {:.4}, contact {:.4}; P {:.4} +- {:.4}; I {:.4}; Z {:.3}; phi {:.4}; residual {:.2e}",
        s.mu_eq5.mean,
        s.mu_eq5.error,
        s.mu_eq7_total.mean,
        s.mu_eq7_total.error,
        s.mu_eq7_contact.mean,
        s.pressure.mean,
        s.pressure.error,
        s.inertial_number.mean,
        s.coordination.mean,
        s.solid_fraction.mean,
        s.energy_residual_fraction
    );
    assert!(
        (s.mu_eq5.mean - s.mu_eq7_total.mean).abs() < 3.0 * combined,
        "Eq. 5 {:?} against Eq. 7 {:?}",
        s.mu_eq5,
        s.mu_eq7_total
    );
    assert!(
        (s.pressure.mean - 1.0).abs() < 3.0 * s.pressure.error,
        "{:?}",
        s.pressure
    );
    assert!(
        (s.inertial_number.mean / 0.1 - 1.0).abs() < 0.02,
        "{:?}",
        s.inertial_number
    );
    let slope = &s.velocity_profile_slope;
    println!(
        "profile slope {} +- {} (gammadot {})",
        slope.mean, slope.error, s.shear_rate
    );
    assert!(
        (slope.mean - s.shear_rate).abs() < 3.0 * slope.error,
        "{slope:?} against {}",
        s.shear_rate
    );
}
