//! The lane kernel against the scalar law: every lane of `ContactLaw::forces_lanes` gives the
//! bits `ContactLaw::forces` gives for its contact alone, and every lane of
//! `ContactLaw::evaluate_lanes` those of `ContactLaw::evaluate`, ledger and histories included, for every
//! law (2 normal models x 4 dampings x 4 tangential models x 2 attraction policies), stuck and
//! sliding, approaching and separating, with signed zeros (grains at rest, empty histories).
//! The tolerance is zero: IEEE 754 rounds each operation the same in any register width.

use granular_core::{
    Attraction, Body, BodyLanes, ContactForces, ContactKinematics, ContactLaw, ContactLedger,
    DampingModel, Frictionless, Hertz, HistoryFrame, HistorySpring, Hooke, KinematicsLanes, LANES,
    LinearDashpot, Mindlin, MindlinHistory, NormalModel, SpringHistory, TangentialModel, Tsuji,
    Undamped, Vector, Viscoelastic,
};
use proptest::prelude::*;

fn vector(range: f64) -> impl Strategy<Value = Vector> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector::new(x, y, z))
}

/// One contact and the state its history starts from: radii in [0.5, 0.6], overlaps up to
/// 2e-3, velocities up to 1, spins up to 2, a held displacement up to 1e-2 (far past the
/// Coulomb limit for the stiffer laws, below it for others) at an old force scale up to 0.05;
/// one contact in four at rest with an empty history (the signed zeros of a zero force).
#[derive(Debug, Clone)]
struct Contact {
    kinematics: ContactKinematics,
    held: Vector,
    old_scale: f64,
}

fn contact() -> impl Strategy<Value = Contact> {
    (
        (0.5..0.6f64, 0.5..0.6f64, 1e-6..2e-3f64, vector(1.0)),
        (vector(1.0), vector(1.0), vector(2.0), vector(2.0)),
        (vector(1e-2), 0.0..0.05f64, 0..4u8, 1e-5..1e-3f64),
    )
        .prop_filter("direction", |((_, _, _, d), ..)| d.norm() > 1e-3)
        .prop_map(
            |((ri, rj, overlap, direction), (vi, vj, wi, wj), (held, old_scale, kind, dt))| {
                let at_rest = kind == 0;
                let moving = |v: Vector| if at_rest { Vector::zeros() } else { v };
                let n = direction.normalize();
                let mass = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                let j = Body::sphere(Vector::zeros(), rj, mass(rj))
                    .unwrap()
                    .with_velocity(moving(vj))
                    .with_angular_velocity(moving(wj));
                let i = Body::sphere(n * (ri + rj - overlap), ri, mass(ri))
                    .unwrap()
                    .with_velocity(moving(vi))
                    .with_angular_velocity(moving(wi));
                Contact {
                    kinematics: ContactKinematics::between(&i, &j, dt).unwrap(),
                    held: moving(held),
                    old_scale: if at_rest { 0.0 } else { old_scale },
                }
            },
        )
}

/// A history of each model from a contact's held state.
trait FromHeld: Sized {
    fn from_held(c: &Contact) -> Self;
}

impl FromHeld for () {
    fn from_held(_: &Contact) -> Self {}
}

impl FromHeld for SpringHistory {
    fn from_held(c: &Contact) -> Self {
        SpringHistory {
            displacement: c.held,
            scale: c.old_scale,
        }
    }
}

impl FromHeld for MindlinHistory {
    fn from_held(c: &Contact) -> Self {
        MindlinHistory {
            force: c.held * 100.0,
            contact_radius: c.old_scale,
        }
    }
}

fn bits(v: &Vector) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn force_bits(f: &ContactForces) -> Vec<u64> {
    let mut all = Vec::new();
    for v in [&f.force, &f.torque_i, &f.torque_j, &f.tangential_force] {
        all.extend(bits(v));
    }
    all.extend([f.normal_force.to_bits(), f.elastic_normal_force.to_bits()]);
    all
}

/// Every lane of the lane kernel against the scalar law for these contacts, [`LANES`] at a
/// time.
fn lanes_match<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    contacts: &[Contact],
) -> Result<(), TestCaseError>
where
    T::History: FromHeld,
{
    for group in contacts.chunks_exact(LANES) {
        lanes_match_group(law, group.try_into().unwrap())?;
    }
    Ok(())
}

fn lanes_match_group<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    contacts: &[Contact; LANES],
) -> Result<(), TestCaseError>
where
    T::History: FromHeld,
{
    let mut scalar_histories = contacts.clone().map(|c| T::History::from_held(&c));
    let mut lane_histories = scalar_histories;
    let scalar: Vec<ContactForces> = contacts
        .iter()
        .zip(scalar_histories.iter_mut())
        .map(|(c, h)| law.forces(&c.kinematics, h))
        .collect();
    let lanes = law.forces_lanes(
        &KinematicsLanes::from_fn(|l| &contacts[l].kinematics),
        &mut lane_histories,
    );
    for l in 0..LANES {
        prop_assert_eq!(
            force_bits(&lanes.lane(l)),
            force_bits(&scalar[l]),
            "lane {} of {:?}: {:?} against {:?}",
            l,
            law,
            lanes.lane(l),
            scalar[l]
        );
        // Debug prints the shortest decimal that reads back to the same bits, sign of zero
        // included: equal strings are equal bits.
        prop_assert_eq!(
            format!("{:?}", lane_histories[l]),
            format!("{:?}", scalar_histories[l]),
            "history of lane {} of {:?}",
            l,
            law
        );
    }
    // Booked: every channel of the ledger too.
    let mut scalar_histories = contacts.clone().map(|c| T::History::from_held(&c));
    let mut lane_histories = scalar_histories;
    let scalar: Vec<_> = contacts
        .iter()
        .zip(scalar_histories.iter_mut())
        .map(|(c, h)| law.evaluate(&c.kinematics, h))
        .collect();
    let (forces, ledgers) = law.evaluate_lanes(
        &KinematicsLanes::from_fn(|l| &contacts[l].kinematics),
        &mut lane_histories,
    );
    for l in 0..LANES {
        prop_assert_eq!(
            force_bits(&forces.lane(l)),
            force_bits(&scalar[l].forces()),
            "booked lane {} of {:?}",
            l,
            law
        );
        prop_assert_eq!(
            ledger_bits(&ledgers.lane(l)),
            ledger_bits(&scalar[l].ledger),
            "ledger of lane {} of {:?}: {:?} against {:?}",
            l,
            law,
            ledgers.lane(l),
            scalar[l].ledger
        );
        prop_assert_eq!(
            format!("{:?}", lane_histories[l]),
            format!("{:?}", scalar_histories[l]),
            "booked history of lane {} of {:?}",
            l,
            law
        );
    }
    Ok(())
}

fn ledger_bits(l: &ContactLedger) -> [u64; 7] {
    [
        l.normal_elastic,
        l.tangential_elastic,
        l.normal_viscous_power,
        l.tangential_viscous_power,
        l.coulomb_sliding,
        l.stiffness_change,
        l.history_projection,
    ]
    .map(f64::to_bits)
}

fn with_attractions<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    contacts: &[Contact],
) -> Result<(), TestCaseError>
where
    T::History: FromHeld,
{
    lanes_match(law.with_attraction(Attraction::Allow), contacts)?;
    lanes_match(law.with_attraction(Attraction::Clamp), contacts)
}

fn with_tangentials<N: NormalModel, D: DampingModel>(
    normal: N,
    damping: D,
    kt: f64,
    contacts: &[Contact],
) -> Result<(), TestCaseError> {
    let spring = HistorySpring::new(kt, 1000.0, 0.4).unwrap();
    with_attractions(ContactLaw::new(normal, damping, Frictionless), contacts)?;
    with_attractions(ContactLaw::new(normal, damping, spring), contacts)?;
    with_attractions(
        ContactLaw::new(normal, damping, spring.with_frame(HistoryFrame::Rotate)),
        contacts,
    )?;
    with_attractions(
        ContactLaw::new(normal, damping, Mindlin::new(1e5, 1000.0, 0.4).unwrap()),
        contacts,
    )
}

fn with_dampings<N: NormalModel>(
    normal: N,
    kt: f64,
    contacts: &[Contact],
) -> Result<(), TestCaseError> {
    with_tangentials(normal, Undamped, kt, contacts)?;
    with_tangentials(normal, Viscoelastic::new(2000.0).unwrap(), kt, contacts)?;
    with_tangentials(normal, Tsuji::new(0.6).unwrap(), kt, contacts)?;
    with_tangentials(normal, LinearDashpot::new(300.0).unwrap(), kt, contacts)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_lane_is_the_scalar_law_to_the_bit(
        a in contact(), b in contact(), c in contact(), d in contact()
    ) {
        // Four contacts: one group of four lanes, or two of two.
        let contacts = [a, b, c, d];
        with_dampings(Hooke::new(2000.0).unwrap(), 571.4, &contacts)?;
        with_dampings(Hertz::new(1e5).unwrap(), 2.857e4, &contacts)?;
    }
}

/// Two grains as the pair loop sees them: radii in [0.5, 0.6] at a distance from 0.7 to 1.3
/// of the radius sum (some too deep, some apart: the loop asks only of those in overlap, but
/// the lanes must agree whatever they are given), one grain in eight glued into a wall
/// (infinite mass), one pair in sixteen at coincident centres; velocities of two sets (the
/// dashpots' and the history's).
#[derive(Debug, Clone)]
struct Pair {
    i: Body,
    j: Body,
    step_i: Body,
    step_j: Body,
}

fn grain_pair() -> impl Strategy<Value = Pair> {
    (
        (
            0.5..0.6f64,
            0.5..0.6f64,
            0.7..1.3f64,
            vector(1.0),
            0..16u8,
            0..16u8,
        ),
        (vector(1.0), vector(1.0), vector(2.0), vector(2.0)),
        (vector(1.0), vector(1.0), vector(2.0), vector(2.0)),
    )
        .prop_filter("direction", |((_, _, _, d, ..), ..)| d.norm() > 1e-3)
        .prop_map(|((ri, rj, reach, direction, kind_i, kind_j), rate, step)| {
            let n = direction.normalize();
            let mass = |r: f64, kind: u8| {
                if kind < 2 {
                    f64::INFINITY
                } else {
                    4.0 / 3.0 * std::f64::consts::PI * r * r * r
                }
            };
            let centre = if kind_i == 15 {
                Vector::zeros()
            } else {
                n * ((ri + rj) * reach)
            };
            let body = |x: Vector, r: f64, m: f64, (v, w): (Vector, Vector)| Body {
                position: x,
                velocity: v,
                angular_velocity: w,
                radius: r,
                mass: m,
            };
            let (mi, mj) = (mass(ri, kind_i), mass(rj, kind_j));
            Pair {
                i: body(centre, ri, mi, (rate.0, rate.2)),
                j: body(Vector::zeros(), rj, mj, (rate.1, rate.3)),
                step_i: body(centre, ri, mi, (step.0, step.2)),
                step_j: body(Vector::zeros(), rj, mj, (step.1, step.3)),
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    /// `KinematicsLanes::between_finite` and `with_step_velocities` give each lane the bits of
    /// the scalar functions, and refuse a group exactly when the scalar function refuses one
    /// of its pairs.
    #[test]
    fn kinematics_in_lanes_are_the_scalar_kinematics_to_the_bit(
        pairs in proptest::array::uniform4(grain_pair()), dt in 1e-5..1e-3f64
    ) {
        for group in pairs.chunks_exact(LANES) {
            let lanes_of = |body: fn(&Pair) -> Body| {
                BodyLanes::from_array(std::array::from_fn(|l| body(&group[l])))
            };
            let (i, j) = (lanes_of(|p| p.i), lanes_of(|p| p.j));
            let (si, sj) = (lanes_of(|p| p.step_i), lanes_of(|p| p.step_j));
            let scalar: Vec<_> = group
                .iter()
                .map(|p| {
                    ContactKinematics::between_finite(&p.i, &p.j, dt)
                        .map(|k| k.with_step_velocities(&p.step_i, &p.step_j))
                })
                .collect();
            let lanes = KinematicsLanes::between_finite(&i, &j, dt)
                .map(|k| k.with_step_velocities(&si, &sj));
            prop_assert_eq!(lanes.is_some(), scalar.iter().all(Result::is_ok), "{:?}", scalar);
            if let Some(lanes) = lanes {
                for (l, k) in scalar.iter().enumerate() {
                    prop_assert_eq!(
                        format!("{:?}", lanes.lane(l)),
                        format!("{:?}", k.as_ref().unwrap())
                    );
                }
            }
        }
    }
}

/// Both branches of the Coulomb truncation are exercised by the contacts above: of 4096
/// contacts drawn from the same strategy, the presets' law leaves some stuck and truncates
/// others (a test of the test: without it the property could pass on one branch only). The
/// bound of 100 each (2.4%) only says "many": each of the 512 groups of four then meets every
/// branch with near certainty, so a proptest run cannot miss one.
#[test]
fn the_contacts_cover_stuck_and_sliding() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let law = ContactLaw::new(
        Hertz::new(1e5).unwrap(),
        Viscoelastic::new(2000.0).unwrap(),
        HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
    );
    let mut runner = TestRunner::deterministic();
    let (mut stuck, mut sliding, mut clamped) = (0, 0, 0);
    for _ in 0..4096 {
        let c = contact().new_tree(&mut runner).unwrap().current();
        let mut h = SpringHistory::from_held(&c);
        let out = law.forces(&c.kinematics, &mut h);
        let limit = 0.4 * out.normal_force.abs();
        if out.tangential_force.norm() < limit * (1.0 - 1e-12) {
            stuck += 1;
        } else {
            sliding += 1;
        }
        if out.normal_force == 0.0 {
            clamped += 1;
        }
    }
    assert!(
        stuck > 100 && sliding > 100 && clamped > 100,
        "{stuck} {sliding} {clamped}"
    );
}

/// `ContactLaw::LANE_KERNEL` says which laws compute in lanes throughout: every submodel but
/// Mindlin has a lane path, and one submodel without one makes the whole law fall back.
#[test]
fn the_laws_say_whether_they_compute_in_lanes() {
    type Presets = ContactLaw<Hertz, Viscoelastic, HistorySpring>;
    type Frictionless = ContactLaw<Hooke, Tsuji, granular_core::Frictionless>;
    type WithMindlin = ContactLaw<Hertz, LinearDashpot, Mindlin>;
    const { assert!(Presets::LANE_KERNEL) };
    const { assert!(Frictionless::LANE_KERNEL) };
    const { assert!(!WithMindlin::LANE_KERNEL) };
    const { assert!(ContactLaw::<Hooke, Undamped, HistorySpring>::LANE_KERNEL) };
    // Booked: the history spring and the frictionless law in lanes, Mindlin lane by lane.
    const { assert!(Presets::BOOKED_LANE_KERNEL) };
    const { assert!(Frictionless::BOOKED_LANE_KERNEL) };
    const { assert!(!WithMindlin::BOOKED_LANE_KERNEL) };
}
