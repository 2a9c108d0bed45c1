//! `granular accuracy` and `granular scaling` measure what they say.

use granular_sim::presets::Preset;
use granular_sim::protocol::accuracy::{self, DEFAULT_DT_FRACTION, DEFAULT_SKIN};

/// Restitution and the oblique ledger against dt. The ledger residual of an impact falls as
/// dt^2 (velocity Verlet with the dashpot at the predicted velocity): measured orders 2.1, 2.0,
/// 1.9, 1.8 from t_c/10 to t_c/200; asserted >= 1.5 for each halving-or-more. The restitution
/// error at the default t_c/50 is 2.8e-4 of e; asserted under 1e-3, and smaller at t_c/200
/// than at t_c/10.
#[test]
fn collision_errors_fall_with_dt() {
    let preset = Preset::named("ds1").unwrap();
    let rows = accuracy::collisions(&preset, &accuracy::DT_FRACTIONS).unwrap();
    for pair in rows.windows(2) {
        let order = (pair[0].oblique_residual_fraction / pair[1].oblique_residual_fraction).ln()
            / (pair[0].dt_fraction / pair[1].dt_fraction).ln();
        assert!(
            order >= 1.5,
            "ledger residual order {order:.2} from t_c/{:.0} to t_c/{:.0}",
            1.0 / pair[0].dt_fraction,
            1.0 / pair[1].dt_fraction
        );
    }
    let at = |f: f64| rows.iter().find(|r| r.dt_fraction == f).unwrap();
    assert!(at(DEFAULT_DT_FRACTION).restitution_error.abs() < 1e-3);
    assert!(at(0.005).restitution_error.abs() < at(0.1).restitution_error.abs());
}

/// The shear part on 300 grains over strain 0.1 at t_c/25, t_c/50, t_c/100 and skins 0.1, 0.2:
/// the ledger residual at constant volume falls with dt (measured order 1.6 at 300 grains;
/// asserted >= 1.2), the runs from one state keep mu within 0.01 of the finest (measured
/// 3e-4), and a larger skin rebuilds less often.
#[test]
fn shear_residual_falls_with_dt() {
    let preset = Preset::named("ds1").unwrap();
    let fractions = [0.04, DEFAULT_DT_FRACTION, 0.01];
    let rows = accuracy::shear(&preset, 300, 0.1, &fractions, &[DEFAULT_SKIN, 0.2]).unwrap();
    assert_eq!(rows.len(), 4);
    for pair in rows[..3].windows(2) {
        let order = (pair[0].energy_residual_fraction / pair[1].energy_residual_fraction).log2();
        assert!(order >= 1.2, "residual order {order:.2}: {rows:?}");
    }
    for r in &rows {
        assert!(r.mu_change.abs() < 0.01, "{r:?}");
        assert!(r.seconds_per_strain > 0.0 && r.steps > 0);
    }
    assert!(rows[3].builds_per_strain < rows[1].builds_per_strain);
}

/// `granular scaling`'s tiling, from a 200-grain packing (its preparation is most of the test's
/// time; the command tiles 1000) to 200 and 1600 grains (2 x 2 x 2 tiles): the tiled packing
/// keeps its contacts per grain exactly, and the costs are positive and finite. Exactly: the
/// tiles are copies, and the three steps of one homogeneous shear keep them copies up to the
/// rounding of their shifted positions, which opens or closes no contact unless one lies within
/// rounding of touching (none does in this seeded packing: 2.275 contacts a grain in both).
/// Numbered at random, or so and then sorted, the same grains keep the same contacts (the
/// sums' order changes only their rounding).
#[test]
fn scaling_tiles_the_packing() {
    use granular_sim::protocol::bench::{ScalingOrder, scaling};
    let preset = Preset::named("ds1").unwrap();
    let rows = scaling(&preset, 200, &[200, 1600], 2, ScalingOrder::Tiled).unwrap();
    for order in [ScalingOrder::Mixed, ScalingOrder::Sorted] {
        let other = scaling(&preset, 200, &[1600], 2, order).unwrap();
        assert_eq!(other[0].order, order);
        assert_eq!(other[0].contacts_per_grain, rows[1].contacts_per_grain);
    }
    assert_eq!(rows[0].particles, 200);
    assert_eq!(rows[1].particles, 1600);
    for r in &rows {
        assert!(r.step_ns_per_grain.is_finite() && r.step_ns_per_grain > 0.0);
        assert!(r.build_ns_per_grain.is_finite() && r.build_ns_per_grain > 0.0);
    }
    println!(
        "contacts per grain: {} and {}",
        rows[0].contacts_per_grain, rows[1].contacts_per_grain
    );
    assert_eq!(rows[0].contacts_per_grain, rows[1].contacts_per_grain);
}
