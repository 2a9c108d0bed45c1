//! Eq. 8's sliding power against its closed forms: a contact that slides with its spring
//! saturated along its slip dissipates `mu_p |F_n| |v_t|` through friction (the whole tangential
//! force is Coulomb's), one that sticks nothing, and a frictionless law nothing.

use granular_core::{
    Body, ContactKinematics, LammpsParameters, SpringHistory, TangentialModel, Vector,
    sliding_power,
};

const MU_P: f64 = 0.4;

/// Grain i (radius 0.5, unit density) against j at rest, overlap 1e-3 along x, sliding at `u`
/// along y.
fn kinematics(u: f64) -> ContactKinematics {
    let mass = 4.0 / 3.0 * std::f64::consts::PI * 0.125;
    let j = Body::sphere(Vector::zeros(), 0.5, mass).unwrap();
    let i = Body::sphere(Vector::new(0.999, 0.0, 0.0), 0.5, mass)
        .unwrap()
        .with_velocity(Vector::new(0.0, u, 0.0));
    ContactKinematics::between(&i, &j, 1e-4).unwrap()
}

#[test]
fn a_sliding_contact_loses_the_coulomb_force_times_its_slip_speed() {
    let law = LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, MU_P)
        .unwrap()
        .hertz_history()
        .unwrap();
    let k = kinematics(0.3);
    // A spring stretched far past the Coulomb limit along the slip: the force is at the limit,
    // opposite the slip.
    let mut held = SpringHistory {
        displacement: Vector::new(0.0, 0.05, 0.0),
        scale: 1.0,
    };
    let out = law.evaluate(&k, &mut held);
    let power = sliding_power(
        law.tangential.friction(),
        out.normal_force,
        &out.tangential_force,
        &k.tangential_velocity,
    );
    let expected = MU_P * out.normal_force.abs() * k.tangential_velocity.norm();
    // A handful of roundings in the rescale and the dot product: 1e-14 relative.
    assert!(
        (power - expected).abs() <= 1e-14 * expected,
        "sliding power {power} against mu_p |F_n| |v_t| = {expected}"
    );
    assert!(power > 0.0);
}

#[test]
fn a_sticking_contact_and_a_frictionless_one_lose_nothing_by_sliding() {
    let law = LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, MU_P)
        .unwrap()
        .hertz_history()
        .unwrap();
    // Fresh spring, slow slip: |F_t| = kt s |v_t dt| + gamma_t m v_t, far below mu_p |F_n|.
    let k = kinematics(1e-4);
    let mut held = SpringHistory::default();
    let out = law.evaluate(&k, &mut held);
    assert!(out.tangential_force.norm() < 0.1 * MU_P * out.normal_force.abs());
    let stuck = sliding_power(
        law.tangential.friction(),
        out.normal_force,
        &out.tangential_force,
        &k.tangential_velocity,
    );
    assert_eq!(stuck, 0.0);
    // No tangential force at all: nothing, whatever the friction coefficient says.
    assert_eq!(
        sliding_power(
            MU_P,
            out.normal_force,
            &Vector::zeros(),
            &k.tangential_velocity
        ),
        0.0
    );
}

#[test]
fn sliding_power_in_lanes_is_the_scalar_bits_lane_by_lane() {
    use granular_core::lanes::{LANES, Lane, LaneVector, lane, sliding_power_lanes};
    // At the limit, below it, past it, no force, a negative normal force, signed zeros.
    let cases = [
        (1.0, Vector::new(0.4, 0.0, 0.0), Vector::new(-0.3, 0.1, 0.0)),
        (1.0, Vector::new(0.1, 0.1, 0.0), Vector::new(-0.3, 0.1, 0.2)),
        (
            2.0,
            Vector::new(0.0, -0.9, 0.1),
            Vector::new(0.0, 0.5, -0.2),
        ),
        (1.0, Vector::zeros(), Vector::new(1.0, 0.0, 0.0)),
        (
            -1.5,
            Vector::new(0.0, 0.0, 0.6),
            Vector::new(0.0, 0.0, -0.0),
        ),
        (
            0.0,
            Vector::new(-0.0, 0.0, 0.0),
            Vector::new(0.0, -0.0, 0.0),
        ),
    ];
    for group in cases.chunks(LANES) {
        let at = |l: usize| group[l.min(group.len() - 1)];
        let force = LaneVector::from_array(core::array::from_fn(|l| at(l).1));
        let velocity = LaneVector::from_array(core::array::from_fn(|l| at(l).2));
        let normal = Lane::from_array(core::array::from_fn(|l| at(l).0));
        let lanes = sliding_power_lanes(MU_P, normal, &force, &velocity);
        for (l, &(n, f, v)) in group.iter().enumerate() {
            assert_eq!(
                lane(lanes, l).to_bits(),
                sliding_power(MU_P, n, &f, &v).to_bits(),
                "case {l} of its group"
            );
        }
    }
}
