//! Binary collisions against closed forms and published results (issue: core contact laws).

use granular_core::restitution::{linear_dashpot, viscoelastic_beta, viscoelastic_pade};
use granular_core::{
    Attraction, ContactLaw, Frictionless, Hertz, Hooke, LinearDashpot, RestitutionTarget, Tsuji,
    Undamped, restitution::normal_impact,
};
use granular_sim::presets::Preset;
use granular_sim::protocol::collide::{Collision, Partner, TimeStep};
use verification::collisions::{UNIT_MASS, impact, run};

const M_EFF: f64 = 0.5 * UNIT_MASS;

/// Linear dashpot: e and duration against the closed form for both ending rules, to 1e-9
/// relative. Velocity Verlet is second order, so e(dt) = e + c dt^2 + O(dt^3); Richardson
/// extrapolation from dt = t_c/2000 and t_c/4000 leaves O(dt^3) ~ (pi/2000)^3 ~ 4e-9 times a
/// coefficient below 1, measured below.
#[test]
fn linear_dashpot_restitution_and_duration_match_closed_form() {
    let (k, gamma) = (1e5, 300.0);
    for attraction in [Attraction::Allow, Attraction::Clamp] {
        let law = ContactLaw::new(
            Hooke::new(k).unwrap(),
            LinearDashpot::new(gamma).unwrap(),
            Frictionless,
        )
        .with_attraction(attraction);
        let exact = linear_dashpot(k, gamma, M_EFF, attraction).unwrap();
        let coarse = run(law, &impact(0.1, 0.0, 1.0 / 2000.0));
        let fine = run(law, &impact(0.1, 0.0, 1.0 / 4000.0));
        let e = (4.0 * fine.e_n - coarse.e_n) / 3.0;
        let duration = (4.0 * fine.contact_duration - coarse.contact_duration) / 3.0;
        let e_error = (e / exact.restitution - 1.0).abs();
        let t_error = (duration / exact.duration - 1.0).abs();
        println!(
            "{attraction:?}: e {e:.12} exact {:.12} rel {e_error:.2e} (unextrapolated {:.2e}); t_c rel {t_error:.2e}",
            exact.restitution,
            (fine.e_n / exact.restitution - 1.0).abs()
        );
        assert!(
            e_error < 1e-9,
            "{attraction:?}: e relative error {e_error:.3e}"
        );
        assert!(
            t_error < 1e-9,
            "{attraction:?}: duration relative error {t_error:.3e}"
        );
        // Dissipation equals the kinetic energy lost, (1/2) m_eff v^2 (1 - e^2), to the ledger's
        // residual (second order: below 1e-6 of the dissipation at t_c/4000).
        let lost = 0.5 * M_EFF * 0.01 * (1.0 - fine.e_n * fine.e_n);
        let dashpot = fine.normal_viscous;
        assert!(
            (dashpot / lost - 1.0).abs() < 1e-6,
            "dashpot {dashpot} against (1/2) m v^2 (1 - e^2) = {lost}"
        );
    }
}

/// Elastic Hertz: duration 3.21807 (m/K)^(2/5) v^(-1/5), maximum overlap (5 m v^2 / (4K))^(2/5),
/// e = 1. At dt = t_c/1000 the second-order error is ~ (pi/1000)^2 ~ 1e-5; tolerances 1e-5.
#[test]
fn elastic_hertz_duration_overlap_and_restitution() {
    let kn = 1e5;
    let law = ContactLaw::new(Hertz::new(kn).unwrap(), Undamped, Frictionless);
    let stiffness = kn * 0.25_f64.sqrt();
    for v in [0.01_f64, 0.1, 1.0] {
        let report = run(law, &impact(v, 0.0, 1e-3));
        let duration = 3.21807 * (M_EFF / stiffness).powf(0.4) * v.powf(-0.2);
        let overlap = (5.0 * M_EFF * v * v / (4.0 * stiffness)).powf(0.4);
        println!(
            "v {v}: t_c {} ({duration}), max overlap {} ({overlap}), e {}",
            report.contact_duration, report.max_overlap, report.e_n
        );
        assert!((report.contact_duration / duration - 1.0).abs() < 1e-5);
        assert!((report.max_overlap / overlap - 1.0).abs() < 1e-5);
        assert!((report.e_n - 1.0).abs() < 1e-5);
    }
}

/// Viscoelastic Hertz (the presets' law): e(v) against the series for viscoelastic spheres
/// (Schwager and Poeschel 2008), in the [3/6] Pade form of Mueller and Poeschel 2011, over
/// x = beta^(1/2) v^(1/10) < 1, within 1e-3. The Pade form itself departs from an RK45
/// integration of the same equation by at most 1e-4 on x < 1 (checked when this was written).
#[test]
fn viscoelastic_restitution_follows_the_published_series() {
    let preset = Preset::named("ds1").unwrap();
    let law = preset.law().unwrap();
    let beta = viscoelastic_beta(preset.law.kn, preset.law.damping_parameter, M_EFF, 0.25);
    println!("beta = {beta:.5}");
    println!(
        "{:>8} {:>8} {:>10} {:>10} {:>10}",
        "v", "x", "e_sim", "e_series", "diff"
    );
    for v in [1e-4_f64, 1e-3, 0.01, 0.03, 0.1, 0.3, 1.0] {
        let x = beta.sqrt() * v.powf(0.1);
        assert!(x < 1.0);
        let report = run(law, &impact(v, 0.0, 0.005));
        let series = viscoelastic_pade(x);
        let difference = report.e_n - series;
        println!(
            "{v:>8} {x:>8.4} {:>10.6} {series:>10.6} {difference:>10.2e}",
            report.e_n
        );
        assert!(
            difference.abs() < 1e-3,
            "v = {v}: e {} against series {series}",
            report.e_n
        );
    }
}

/// Tsuji damping keeps e constant for Hertz: the target within 1e-3 over three decades.
#[test]
fn tsuji_restitution_is_constant_over_three_decades() {
    let target = RestitutionTarget {
        restitution: 0.8,
        impact_speed: 0.1,
        effective_mass: M_EFF,
        effective_radius: 0.25,
    };
    let law = ContactLaw::new(
        Hertz::new(1e5).unwrap(),
        Tsuji::new(0.0).unwrap(),
        Frictionless,
    )
    .with_restitution(target)
    .unwrap();
    for v in [0.001, 0.01, 0.1, 1.0] {
        let report = run(law, &impact(v, 0.0, 0.005));
        println!("v {v}: e {}", report.e_n);
        assert!(
            (report.e_n - 0.8).abs() < 1e-3,
            "v = {v}: e = {}",
            report.e_n
        );
    }
}

/// The calibration integrator (RK4) reaches its target, and agrees with velocity Verlet.
#[test]
fn calibration_reaches_its_target() {
    let target = RestitutionTarget {
        restitution: 0.7,
        impact_speed: 0.1,
        effective_mass: M_EFF,
        effective_radius: 0.25,
    };
    let preset = Preset::named("ds1").unwrap();
    let law = preset.law().unwrap().with_restitution(target).unwrap();
    let reference = normal_impact(&law, M_EFF, 0.25, 0.1).unwrap();
    assert!((reference.restitution - 0.7).abs() < 1e-9);
    // Velocity Verlet at t_c/200 differs from its dt -> 0 limit by ~ (pi/200)^2 ~ 2.5e-4 times
    // a coefficient below 1 (measured: Tsuji 2.1e-4).
    let report = run(law, &impact(0.1, 0.0, 0.005));
    assert!(
        (report.e_n - 0.7).abs() < 1e-4,
        "velocity Verlet gives {}",
        report.e_n
    );
}

/// Hard cases: 100 times the reference speed, size ratio 10, a wall.
#[test]
fn hard_cases_run_and_stay_physical() {
    let preset = Preset::named("ds1").unwrap();
    let law = preset.law().unwrap();
    // 100 x the reference speed 0.1: overlap about 0.1 of the radius, still under the limit.
    // x = 1.04 is just past the series' stated range; its Pade form stays within 2.1e-4 of an
    // RK45 integration up to x = 1.2 (checked when this was written), so 1e-3 still holds.
    let fast = run(law, &impact(10.0, 0.0, 0.005));
    let beta = viscoelastic_beta(1e5, 2000.0, M_EFF, 0.25);
    let x = beta.sqrt() * 10f64.powf(0.1);
    let series = viscoelastic_pade(x);
    println!(
        "v = 10: x {x:.4}, e {} series {series}, max overlap / R = {}",
        fast.e_n,
        fast.max_overlap / 0.5
    );
    assert!(
        (fast.e_n - series).abs() < 1e-3,
        "e at v = 10: {} against {series}",
        fast.e_n
    );
    // Size ratio 10 and a wall: e against the series with that pair's m_eff and R_eff.
    let mass = |d: f64| std::f64::consts::PI * d * d * d / 6.0;
    let cases = [
        (
            Partner::Sphere,
            1.0,
            10.0,
            mass(1.0) * mass(10.0) / (mass(1.0) + mass(10.0)),
            10.0 / 22.0,
        ),
        (Partner::Wall, 1.0, 1.0, mass(1.0), 0.5),
    ];
    for (partner, d1, d2, m, r) in cases {
        let collision = Collision {
            diameter_1: d1,
            diameter_2: d2,
            density: 1.0,
            density_2: None,
            partner,
            normal_speed: 0.1,
            tangential_speed: 0.0,
            time_step: TimeStep::FractionOfContact(0.005),
        };
        let report = run(law, &collision);
        let beta = viscoelastic_beta(1e5, 2000.0, m, r);
        let series = viscoelastic_pade(beta.sqrt() * 0.1_f64.powf(0.1));
        println!("{partner:?} d2 {d2}: e {} series {series}", report.e_n);
        assert!((report.e_n - series).abs() < 1e-3);
    }
}
