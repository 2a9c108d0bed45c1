//! Property tests of the contact laws (proptest) and their input validation.

use approx::assert_relative_eq;
use granular_core::{
    Attraction, Body, ContactKinematics, ContactLaw, Frictionless, Hertz, HistoryFrame,
    HistorySpring, Hooke, LammpsParameters, Mindlin, NormalModel, PairConstants, ParameterError,
    RestitutionTarget, TangentialModel, Undamped, Vector, Viscoelastic,
};
use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

fn ds1() -> ContactLaw<Hertz, Viscoelastic, HistorySpring> {
    LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4)
        .unwrap()
        .hertz_history()
        .unwrap()
}

fn vector(range: f64) -> impl Strategy<Value = Vector> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector::new(x, y, z))
}

/// A pair in contact: unit-density spheres of radii in [0.5, 0.6], overlap up to 2e-3,
/// random direction, velocities up to 1 and spins up to 2.
fn pair() -> impl Strategy<Value = (Body, Body)> {
    (
        0.5..0.6f64,
        0.5..0.6f64,
        1e-6..2e-3f64,
        vector(1.0),
        vector(1.0),
        vector(1.0),
        vector(2.0),
        vector(2.0),
    )
        .prop_filter("direction", |(_, _, _, d, ..)| d.norm() > 1e-3)
        .prop_map(|(ri, rj, overlap, direction, vi, vj, wi, wj)| {
            let n = direction.normalize();
            let mass = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            let j = Body::sphere(Vector::zeros(), rj, mass(rj))
                .unwrap()
                .with_velocity(vj)
                .with_angular_velocity(wj);
            let i = Body::sphere(n * (ri + rj - overlap), ri, mass(ri))
                .unwrap()
                .with_velocity(vi)
                .with_angular_velocity(wi);
            (i, j)
        })
}

fn history(xi: Vector, n: &Vector, scale: f64) -> granular_core::SpringHistory {
    granular_core::SpringHistory {
        displacement: xi - n * xi.dot(n),
        scale,
    }
}

proptest! {
    /// Newton's third law: j receives -F; the torques are those of -F_t at the contact points
    /// with lever arms R_i and R_j (LAMMPS classic), so T_i + T_j + l x F = -overlap (n x F_t):
    /// the classic lever arms leave a couple of order overlap, stated and pinned here.
    #[test]
    fn torques_balance_up_to_the_classic_lever_arm_couple((i, j) in pair(), xi in vector(1e-3)) {
        let law = ds1();
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let mut h = history(xi, &k.normal, 0.0);
        let out = law.evaluate(&k, &mut h);
        let total = out.torque_i + out.torque_j + k.branch.cross(&out.force);
        let couple = -k.normal.cross(&out.tangential_force) * k.overlap;
        prop_assert!((total - couple).norm() <= 1e-9 * (1.0 + out.force.norm()));
    }

    /// Rotating the whole pair (positions, velocities, spins, history) rotates the force.
    #[test]
    fn force_is_frame_invariant((i, j) in pair(), xi in vector(1e-3), axis in vector(1.0), angle in -3.0..3.0f64) {
        prop_assume!(axis.norm() > 1e-3);
        let q = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let law = ds1();
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let mut h = history(xi, &k.normal, 0.0);
        let out = law.evaluate(&k, &mut h);
        let turn = |b: &Body| Body { position: q * b.position, velocity: q * b.velocity, angular_velocity: q * b.angular_velocity, ..*b };
        let kq = ContactKinematics::between(&turn(&i), &turn(&j), 1e-4).unwrap();
        let mut hq = history(q * xi, &kq.normal, 0.0);
        let outq = law.evaluate(&kq, &mut hq);
        prop_assert!((outq.force - q * out.force).norm() <= 1e-9 * (1.0 + out.force.norm()));
        prop_assert!((outq.torque_i - q * out.torque_i).norm() <= 1e-9 * (1.0 + out.torque_i.norm()));
    }

    /// Swapping i and j negates the force (the history of j on i is minus that of i on j).
    #[test]
    fn swapping_the_pair_negates_the_force((i, j) in pair(), xi in vector(1e-3)) {
        let law = ds1();
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let mut h = history(xi, &k.normal, 0.0);
        let out = law.evaluate(&k, &mut h);
        let ks = ContactKinematics::between(&j, &i, 1e-4).unwrap();
        let mut hs = history(-xi, &ks.normal, 0.0);
        let outs = law.evaluate(&ks, &mut hs);
        prop_assert!((outs.force + out.force).norm() <= 1e-9 * (1.0 + out.force.norm()));
    }

    /// `TangentialModel::reversed` is the history seen from the other grain: the pair (j, i)
    /// evaluated with the reversed history gives minus the force of (i, j), and its history
    /// after the step is the reversed one of (i, j)'s, for the history spring and Mindlin,
    /// stuck and sliding. The same arithmetic with every vector's sign flipped, up to the
    /// order of a few sums: bounded at 1e-12 of the scales (rounding is 1e-16 relative).
    #[test]
    fn a_reversed_history_is_the_contact_seen_from_the_other_grain((i, j) in pair(), xi in vector(1e-2)) {
        fn check<T: TangentialModel>(
            law: ContactLaw<Hertz, Viscoelastic, T>,
            (i, j): (&Body, &Body),
            history: T::History,
            held: fn(&T::History) -> Vector,
        ) -> Result<(), TestCaseError> {
            let k = ContactKinematics::between(i, j, 1e-4).unwrap();
            let ks = ContactKinematics::between(j, i, 1e-4).unwrap();
            let (mut h, mut hs) = (history, T::reversed(&history));
            let out = law.evaluate(&k, &mut h);
            let outs = law.evaluate(&ks, &mut hs);
            let scale = 1.0 + out.force.norm();
            prop_assert!((outs.force + out.force).norm() <= 1e-12 * scale);
            let after = held(&T::reversed(&h)) - held(&hs);
            prop_assert!(after.norm() <= 1e-12 * (1e-3 + held(&h).norm()), "{after}");
            prop_assert_eq!(T::reversed(&T::reversed(&h)), h);
            Ok(())
        }
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        check(ds1(), (&i, &j), history(xi, &k.normal, 0.0), |h| h.displacement)?;
        let mindlin = ContactLaw::new(Hertz::new(1e5).unwrap(), Viscoelastic::new(2000.0).unwrap(), Mindlin::new(1e5, 1000.0, 0.4).unwrap());
        let held = (xi - k.normal * xi.dot(&k.normal)) * 1e2;
        let radius = (k.overlap * k.effective_radius).sqrt();
        check(mindlin, (&i, &j), granular_core::MindlinHistory { force: held, contact_radius: radius }, |h| h.force)?;
    }

    /// Coulomb: |F_t| <= mu_p |F_n| (to rounding), for the history spring and Mindlin.
    #[test]
    fn tangential_force_within_the_coulomb_cone((i, j) in pair(), xi in vector(1e-2)) {
        let law = ds1();
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let mut h = history(xi, &k.normal, 0.0);
        let out = law.evaluate(&k, &mut h);
        prop_assert!(out.tangential_force.norm() <= 0.4 * out.normal_force.abs() * (1.0 + 1e-12) + 1e-300);
        let mindlin = ContactLaw::new(Hertz::new(1e5).unwrap(), Viscoelastic::new(2000.0).unwrap(), Mindlin::new(1e5, 1000.0, 0.4).unwrap());
        let mut hm = granular_core::MindlinHistory { force: xi * 1e3, contact_radius: (k.overlap * k.effective_radius).sqrt() };
        let outm = mindlin.evaluate(&k, &mut hm);
        prop_assert!(outm.tangential_force.norm() <= 0.4 * outm.normal_force.abs() * (1.0 + 1e-12) + 1e-300);
    }

    /// Dissipation channels are never negative: the dashpots always; the projection always;
    /// Coulomb sliding whenever the tangential dashpot alone stays inside the Coulomb limit
    /// (LAMMPS's rescaling keeps the full dashpot force, see ContactLedger::coulomb_sliding).
    #[test]
    fn dissipation_channels_are_not_negative((i, j) in pair(), xi in vector(1e-2), scale in 0.0..0.05f64) {
        let law = ds1();
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let mut h = history(xi, &k.normal, scale);
        let out = law.evaluate(&k, &mut h);
        let l = out.ledger;
        prop_assert!(l.normal_viscous_power >= 0.0);
        prop_assert!(l.tangential_viscous_power >= 0.0);
        prop_assert!(l.history_projection >= -1e-12 * (1e-12 + 0.5 * scale * 1e5 * xi.norm_squared()));
        let s = (k.overlap * k.effective_radius).sqrt();
        let dashpot = s * k.effective_mass * 1000.0 * k.tangential_velocity.norm();
        if dashpot <= 0.4 * out.normal_force.abs() {
            prop_assert!(l.coulomb_sliding >= -1e-15 * (1.0 + l.tangential_elastic), "sliding {}", l.coulomb_sliding);
        }
    }

    /// Hertz's `elastic_energy_at` (what the law books, from the scale) against
    /// `elastic_energy` (the closed form with its own square roots): the same value, rounding
    /// apart (about six roundings on each side: 1e-14 relative bounds them).
    #[test]
    fn hertz_energy_from_the_scale_is_the_energy(overlap in 1e-8..1e-1f64, radius in 0.05..1.0f64) {
        let hertz = Hertz::new(1e5).unwrap();
        let scale = hertz.scale(overlap, radius);
        let booked = hertz.elastic_energy_at(overlap, radius, scale);
        let closed = hertz.elastic_energy(overlap, radius);
        prop_assert!((booked - closed).abs() <= 1e-14 * closed, "{booked} against {closed}");
    }

    /// dU_n / d overlap equals the elastic normal force (central difference, relative 1e-6).
    #[test]
    fn elastic_energy_derivative_is_the_force(overlap in 1e-6..1e-2f64, radius in 0.1..1.0f64) {
        let h = overlap * 1e-4;
        let hertz = |d: f64| Hertz::new(1e5).unwrap().elastic_energy(d, radius);
        let hooke = |d: f64| Hooke::new(1e5).unwrap().elastic_energy(d, radius);
        let cases: [(&dyn Fn(f64) -> f64, f64); 2] = [
            (&hertz, 1e5 * (overlap * radius).sqrt() * overlap),
            (&hooke, 1e5 * overlap),
        ];
        for (energy, force) in cases {
            let derivative = (energy(overlap + h) - energy(overlap - h)) / (2.0 * h);
            prop_assert!((derivative / force - 1.0).abs() < 1e-6);
        }
    }
}

#[test]
fn frictionless_parts_are_zero_sized() {
    assert_eq!(
        std::mem::size_of::<<Frictionless as TangentialModel>::History>(),
        0
    );
    assert_eq!(std::mem::size_of::<Frictionless>(), 0);
    assert_eq!(std::mem::size_of::<Undamped>(), 0);
    assert_eq!(Frictionless::HISTORY_LEN, 0);
}

#[test]
fn a_tiny_overlap_gives_a_tiny_finite_force() {
    let law = ds1();
    let j = Body::sphere(Vector::zeros(), 0.5, 0.5).unwrap();
    let i = Body::sphere(Vector::new(1.0 - 0.5e-15, 0.0, 0.0), 0.5, 0.5)
        .unwrap()
        .with_velocity(Vector::new(-0.1, 0.1, 0.0));
    let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
    let out = law.evaluate(&k, &mut Default::default());
    assert!(out.force.iter().all(|f| f.is_finite()));
    // F_n = s (k overlap + m gamma v): the dashpot dominates, s ~ 1e-8.
    let s = (k.overlap * k.effective_radius).sqrt();
    let bound = s * (1e5 * k.overlap + k.effective_mass * 2000.0 * 0.1);
    assert!(
        out.normal_force >= 0.0 && out.normal_force <= bound * (1.0 + 1e-12),
        "{} > {bound}",
        out.normal_force
    );
}

#[test]
fn bad_input_is_an_error_naming_the_value() {
    let messages = [
        Body::sphere(Vector::zeros(), -1.0, 1.0)
            .unwrap_err()
            .to_string(),
        Body::sphere(Vector::new(f64::NAN, 0.0, 0.0), 1.0, 1.0)
            .unwrap_err()
            .to_string(),
        Body::sphere(Vector::zeros(), 1.0, 0.0)
            .unwrap_err()
            .to_string(),
        Hertz::new(f64::INFINITY).unwrap_err().to_string(),
        Viscoelastic::new(-1.0).unwrap_err().to_string(),
        HistorySpring::new(1.0, 0.0, -0.1).unwrap_err().to_string(),
    ];
    let expected = [
        "radius = -1 must be finite and greater than 0 (and not subnormal)",
        "position is not finite (NaN)",
        "mass = 0 must be finite and greater than 0 (and not subnormal)",
        "Kn = inf must be finite and greater than 0 (and not subnormal)",
        "gamma_n = -1 must be finite and at least 0",
        "mu_p = -0.1 must be finite and at least 0",
    ];
    for (message, expected) in messages.iter().zip(expected) {
        assert_eq!(message, expected);
    }
    let law = ds1();
    let target = |e: f64| RestitutionTarget {
        restitution: e,
        impact_speed: 0.1,
        effective_mass: 0.26,
        effective_radius: 0.25,
    };
    for e in [0.0, 1.5, f64::NAN] {
        assert!(matches!(
            law.with_restitution(target(e)),
            Err(ParameterError::Restitution { .. })
        ));
    }
    let j = Body::sphere(Vector::zeros(), 0.5, 1.0).unwrap();
    let deep = Body::sphere(Vector::new(0.85, 0.0, 0.0), 0.5, 1.0).unwrap();
    let message = ContactKinematics::between(&deep, &j, 1e-4)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("overlap 0.15") && message.contains("limit 0.1"),
        "{message}"
    );
    let message = ContactKinematics::between(&j, &j, 1e-4)
        .unwrap_err()
        .to_string();
    assert!(message.contains("centres coincide"), "{message}");
    let message = law
        .check_time_step(1.0, 0.26, 0.25, 1e-3)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("dt = 1 exceeds the stability limit"),
        "{message}"
    );
}

#[test]
fn rotate_frame_keeps_the_spring_length() {
    let spring = HistorySpring::new(1e4, 0.0, 10.0)
        .unwrap()
        .with_frame(HistoryFrame::Rotate);
    let law = ContactLaw::new(Hooke::new(1e5).unwrap(), Undamped, spring)
        .with_attraction(Attraction::Clamp);
    let j = Body::sphere(Vector::zeros(), 0.5, 1.0).unwrap();
    let i = Body::sphere(Vector::new(0.999, 0.0, 0.0), 0.5, 1.0).unwrap();
    let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
    let mut h = granular_core::SpringHistory {
        displacement: Vector::new(1e-4, 1e-4, 0.0),
        scale: 1.0,
    };
    let out = law.evaluate(&k, &mut h);
    assert_relative_eq!(
        h.displacement.norm(),
        2f64.sqrt() * 1e-4,
        max_relative = 1e-12
    );
    assert_eq!(out.ledger.history_projection, 0.0);
}

proptest! {
    /// The history spring's channels close its energy balance in every step, stuck or sliding:
    /// `U - U_old = stiffness_change + W - coulomb_sliding - history_projection`, with `W` the
    /// trapezoid of the spring forces over the increment, `-(F_old + F) . increment / 2` and
    /// `F = s k_t xi` (what velocity Verlet gives the pair), whatever the old scale (0: first
    /// touch). Exact identity: rounding only, relative 1e-9 of the energies involved.
    #[test]
    fn spring_channels_close_the_spring_balance_with_the_verlet_trapezoid((i, j) in pair(), xi in vector(1e-2), old in 0.0..0.05f64) {
        let law = ds1();
        let kt = 1e5 * 2.0 / 7.0;
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let before = history(xi, &k.normal, old);
        let mut h = before;
        let out = law.evaluate(&k, &mut h);
        let l = out.ledger;
        let framed = before.displacement - k.normal * before.displacement.dot(&k.normal);
        let work = 0.5 * kt * (framed * before.scale + h.displacement * h.scale).dot(&k.tangential_increment);
        let u_old = 0.5 * before.scale * kt * before.displacement.norm_squared();
        let u = 0.5 * h.scale * kt * h.displacement.norm_squared();
        let balance = l.stiffness_change + work - l.coulomb_sliding - l.history_projection;
        let size = u + u_old + work.abs() + l.coulomb_sliding.abs() + 1e-300;
        prop_assert!((u - u_old - balance).abs() <= 1e-9 * size, "dU {} booked {balance}", u - u_old);
    }

    /// A contact found open: what the ledger loses is the stored energy less the last spring
    /// force's second half of the trapezoid, `-F_held . increment / 2` (history spring
    /// `F = s k_t xi`, Mindlin the held force), exactly.
    #[test]
    fn an_opened_contact_loses_its_energy_less_the_last_half_step_of_work(xi in vector(1e-2), scale in 0.0..0.05f64, increment in vector(1e-3)) {
        let law = ds1();
        let kt = 1e5 * 2.0 / 7.0;
        let h = granular_core::SpringHistory { displacement: xi, scale };
        let expected = 0.5 * scale * kt * xi.norm_squared() + 0.5 * scale * kt * xi.dot(&increment);
        prop_assert_eq!(law.release_over(&h, &increment), expected);
        prop_assert_eq!(law.release_over(&h, &Vector::zeros()), law.release(&h));
        let mindlin = ContactLaw::new(Hertz::new(1e5).unwrap(), Viscoelastic::new(2000.0).unwrap(), Mindlin::new(1e5, 1000.0, 0.4).unwrap());
        let hm = granular_core::MindlinHistory { force: xi * 1e3, contact_radius: scale };
        let lost = mindlin.release_over(&hm, &increment);
        let expected = mindlin.release(&hm) - 0.5 * (xi * 1e3).dot(&increment);
        prop_assert!((lost - expected).abs() <= 1e-12 * (mindlin.release(&hm) + expected.abs()));
    }
}

proptest! {
    /// Mindlin's stiffness-change channel, which the law takes from the exact energy identity,
    /// equals its explicit formula: the rescaling jump `c_old (|F_r|^2 - |F_held|^2) / 2`, the
    /// compliance change `(c - c_old)(|F|^2 + |F_r|^2) / 4` and the quadrature remainder
    /// `(c_bar - 1/(k_t a_bar)) F_bar . (F - F_r)`, with `c = 1/(k_t a)`.
    #[test]
    fn mindlin_stiffness_change_matches_its_formula((i, j) in pair(), force in vector(1e-2), shrink in 0.5..1.5f64) {
        let kt = 1e5;
        let law = ContactLaw::new(Hertz::new(1e5).unwrap(), Viscoelastic::new(2000.0).unwrap(), Mindlin::new(kt, 1000.0, 0.4).unwrap());
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        let radius = (k.overlap * k.effective_radius).sqrt();
        let old_radius = radius * shrink;
        let held = force - k.normal * force.dot(&k.normal);
        let mut h = granular_core::MindlinHistory { force: held, contact_radius: old_radius };
        let out = law.evaluate(&k, &mut h);
        let rescaled = if radius < old_radius { held * (radius / old_radius) } else { held };
        let (c_old, c) = (1.0 / (kt * old_radius), 1.0 / (kt * radius));
        let mean = (rescaled + h.force) * 0.5;
        let a_bar = 0.5 * (radius + old_radius);
        let formula = 0.5 * c_old * (rescaled.norm_squared() - held.norm_squared())
            + 0.25 * (c - c_old) * (h.force.norm_squared() + rescaled.norm_squared())
            + (0.5 * (c + c_old) - 1.0 / (kt * a_bar)) * mean.dot(&(h.force - rescaled));
        let scale = 0.5 * c_old * held.norm_squared() + 0.5 * c * h.force.norm_squared() + 1e-300;
        prop_assert!((out.ledger.stiffness_change - formula).abs() <= 1e-9 * scale,
            "law {} formula {formula}", out.ledger.stiffness_change);
    }
}

/// Material constants: `Kn = 4G / (3 (1 - nu)) = (4/3) E / (2 (1 - nu^2))` and
/// `Kt = 4G / (2 - nu)` (LAMMPS's `gran/hertz/history` documentation), and the Hertz-Mindlin
/// law built from them rebounds with its target restitution (RK4 reference, 1e-9).
#[test]
fn material_constants_give_lammps_stiffnesses_and_the_target_restitution() {
    let (e, nu) = (7e10, 0.3);
    let material = granular_core::MaterialParameters::new(e, nu, 0.5).unwrap();
    let g = e / (2.0 * (1.0 + nu));
    assert_relative_eq!(
        material.hertz_kn(),
        4.0 / 3.0 * e / (2.0 * (1.0 - nu * nu)),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        material.mindlin_kt(),
        4.0 * g / (2.0 - nu),
        max_relative = 1e-14
    );
    let (m, r) = (1e-3, 5e-3);
    let target = RestitutionTarget {
        restitution: 0.6,
        impact_speed: 1.0,
        effective_mass: m,
        effective_radius: r,
    };
    let law = material.hertz_mindlin(target).unwrap();
    let rebound = granular_core::restitution::normal_impact(&law, m, r, 1.0).unwrap();
    assert!(
        (rebound.restitution - 0.6).abs() < 1e-9,
        "e = {}",
        rebound.restitution
    );
    assert!(
        granular_core::MaterialParameters::new(e, 0.5, 0.5)
            .unwrap_err()
            .to_string()
            .contains("Poisson ratio = 0.5")
    );
}

proptest! {
    /// `ContactLaw::forces` (nothing booked) gives the forces, torques and history of
    /// `ContactLaw::evaluate` to the last bit, for each tangential model: dropping the ledger's
    /// arithmetic changes no other value.
    #[test]
    fn unbooked_forces_equal_the_booked_ones_bit_for_bit((i, j) in pair(), xi in vector(1e-2), old in 0.0..0.05f64) {
        let k = ContactKinematics::between(&i, &j, 1e-4).unwrap();
        fn same<N: NormalModel, D: granular_core::DampingModel, T: TangentialModel>(
            law: &ContactLaw<N, D, T>,
            k: &ContactKinematics,
            history: T::History,
        ) -> Result<(), TestCaseError> {
            let (mut booked, mut unbooked) = (history, history);
            let out = law.evaluate(k, &mut booked);
            let f = law.forces(k, &mut unbooked);
            prop_assert_eq!(out.force, f.force);
            prop_assert_eq!(out.torque_i, f.torque_i);
            prop_assert_eq!(out.torque_j, f.torque_j);
            prop_assert_eq!(out.normal_force.to_bits(), f.normal_force.to_bits());
            prop_assert_eq!(out.tangential_force, f.tangential_force);
            prop_assert_eq!(booked, unbooked);
            Ok(())
        }
        same(&ds1(), &k, history(xi, &k.normal, old))?;
        let mindlin = ContactLaw::new(Hertz::new(1e5).unwrap(), Viscoelastic::new(2000.0).unwrap(), Mindlin::new(1e5, 1000.0, 0.4).unwrap());
        same(&mindlin, &k, granular_core::MindlinHistory { force: xi * 10.0, contact_radius: old })?;
        same(&ContactLaw::new(Hooke::new(2000.0).unwrap(), Undamped, Frictionless), &k, ())?;
    }
}

/// A component for the rest test: zeros of either sign, NaN, infinities, the smallest subnormal
/// and ordinary values, so that each way a history can differ from the default is drawn.
fn component() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-f64::from_bits(1)),
        -1.0..1.0f64,
    ]
}

proptest! {
    /// `TangentialModel::at_rest` is `history == History::default()` for every history the
    /// spring can hold, NaN and signed zeros included: the pair loop asks it of every pair.
    #[test]
    fn a_spring_history_is_at_rest_exactly_where_it_equals_the_default(
        (x, y, z, scale) in (component(), component(), component(), component())
    ) {
        let history = granular_core::SpringHistory {
            displacement: Vector::new(x, y, z),
            scale,
        };
        let expected = history == granular_core::SpringHistory::default();
        prop_assert_eq!(HistorySpring::at_rest(&history), expected);
        // The default test (`==`) of the other histories, on the same components.
        let mindlin = granular_core::MindlinHistory {
            force: Vector::new(x, y, z),
            contact_radius: scale,
        };
        prop_assert_eq!(Mindlin::at_rest(&mindlin), expected);
    }
}

/// A body for the pair-constants test: finite or infinite mass (a wall grain), any of the
/// radii, at any position (coincident centres, deep overlaps and infinite or NaN coordinates,
/// which `between_finite` refuses, included).
fn any_body() -> impl Strategy<Value = Body> {
    (
        vector(1.5),
        prop_oneof![8 => 0.3..0.7f64, 1 => Just(0.0), 1 => Just(1.0), 1 => Just(f64::INFINITY)],
        0.3..0.7f64,
        prop_oneof![3 => 0.1..2.0f64, 1 => Just(f64::INFINITY)],
        vector(1.0),
        vector(2.0),
    )
        .prop_map(|(position, scale, radius, mass, v, w)| Body {
            position: position * scale,
            velocity: v,
            angular_velocity: w,
            radius,
            mass,
        })
}

proptest! {
    /// The pair's constants, computed once (`PairConstants::of`), give `between_finite`'s
    /// kinematics to the bit (`between_known`), and its admissibility flag is false exactly
    /// where `between_finite` refuses the contact (coincident centres, a non-finite or too deep
    /// an overlap, as its contract states them).
    #[test]
    fn the_kinematics_from_the_pair_constants_are_between_finite_to_the_bit(i in any_body(), j in any_body()) {
        prop_assume!(i.mass.is_finite() || j.mass.is_finite());
        let dt = 1e-4;
        let constants = PairConstants::of(&i, &j);
        let (known, admissible) = ContactKinematics::between_known(&i, &j, dt, &constants);
        // The refusal as `between_finite`'s contract states it, written apart from its code.
        let distance = (i.position - j.position).norm();
        let overlap = i.radius + j.radius - distance;
        let refused = distance.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            || !overlap.is_finite()
            || overlap > granular_core::MAX_OVERLAP_FRACTION * i.radius.min(j.radius);
        prop_assert_eq!(admissible, !refused, "distance {}, overlap {}", distance, overlap);
        match ContactKinematics::between_finite(&i, &j, dt) {
            Ok(k) => {
                prop_assert!(admissible);
                prop_assert_eq!(format!("{k:?}"), format!("{known:?}"));
                prop_assert_eq!(k.effective_mass.to_bits(), constants.effective_mass.to_bits());
                prop_assert_eq!(k.effective_radius.to_bits(), constants.effective_radius.to_bits());
            }
            Err(e) => {
                prop_assert!(!admissible, "{e} but admissible");
                // As text: a NaN distance compares unequal to itself.
                let recheck = ContactKinematics::check(&i, &j, &known);
                prop_assert_eq!(format!("{recheck:?}"), format!("{:?}", Err::<(), _>(e)));
            }
        }
    }
}
