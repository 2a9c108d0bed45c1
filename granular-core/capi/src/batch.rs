//! Many contacts in one call (the Rust side of `granular_contacts_evaluate`): the inputs
//! validated in one pass before anything is evaluated, then the contacts in overlap evaluated
//! [`LANES`] at a time by the lane kernel when the ledger is not booked
//! ([`ContactLaw::forces_lanes`], bit for bit the scalar law), one at a time otherwise. Each
//! contact's outcome and history are those [`crate::evaluate`] gives it alone.

use crate::{
    GRANULAR_INVALID_STATE, GranularBody, GranularLaw, GranularOutcome, HISTORY_DOUBLES, Ledger,
    body, check_bodies, check_dt, evaluate_checked, in_contact, spring,
};
use granular_core::{
    BodyLanes, ContactLaw, ContactLedger, HistorySpring, KinematicsLanes, LANES, Lane, LaneVector,
    NormalModel, SpringHistory, Viscoelastic,
};

/// Evaluate contact `k` between `i[k]` and `j[k]` with the spring `histories[k]` for every `k`,
/// writing `out[k]` and the advanced (or zeroed) spring back to `histories[k]`.
///
/// The slices must have one length. The bodies, histories and `dt` are checked first: a
/// refusal names the contact, and nothing is evaluated or written. A contact refused in its
/// evaluation (coincident centres, too deep an overlap, a force out of f64's range) keeps its
/// history, and its outcome is zero; every other contact is still evaluated, and the error
/// returned is that of the first contact refused.
pub fn evaluate_many(
    law: &GranularLaw,
    i: &[GranularBody],
    j: &[GranularBody],
    dt: f64,
    histories: &mut [[f64; HISTORY_DOUBLES]],
    out: &mut [GranularOutcome],
    ledger: Ledger,
) -> Result<(), (i32, String)> {
    let n = i.len();
    if j.len() != n || histories.len() != n || out.len() != n {
        return Err((
            GRANULAR_INVALID_STATE,
            format!(
                "{n} bodies i, {} bodies j, {} histories and {} outcomes: one length for all",
                j.len(),
                histories.len(),
                out.len()
            ),
        ));
    }
    check_dt(dt)?;
    for k in 0..n {
        check_bodies(&i[k], &j[k])
            .and_then(|()| spring(&histories[k]).map(|_| ()))
            .map_err(|(code, message)| (code, format!("contact {k}: {message}")))?;
    }
    let contacts = Contacts { i, j, dt, ledger };
    let mut first = Refusal::None;
    match law {
        GranularLaw::Hooke(l) => contacts.run(l, histories, out, &mut first),
        GranularLaw::Hertz(l) => contacts.run(l, histories, out, &mut first),
    }
    match first {
        Refusal::None => Ok(()),
        Refusal::At(k, code, message) => Err((code, format!("contact {k}: {message}"))),
    }
}

/// The first contact refused in evaluation.
enum Refusal {
    None,
    At(usize, i32, String),
}

impl Refusal {
    /// Keep the refusal of contact `k` if it comes before the one held.
    fn note(&mut self, k: usize, (code, message): (i32, String)) {
        let earlier = match self {
            Refusal::None => true,
            Refusal::At(held, ..) => k < *held,
        };
        if earlier {
            *self = Refusal::At(k, code, message);
        }
    }
}

/// The checked inputs of one call.
struct Contacts<'a> {
    i: &'a [GranularBody],
    j: &'a [GranularBody],
    dt: f64,
    ledger: Ledger,
}

impl Contacts<'_> {
    fn run<N: NormalModel>(
        &self,
        law: &ContactLaw<N, Viscoelastic, HistorySpring>,
        histories: &mut [[f64; HISTORY_DOUBLES]],
        out: &mut [GranularOutcome],
        first: &mut Refusal,
    ) {
        let lanes = self.ledger == Ledger::Unbooked
            && ContactLaw::<N, Viscoelastic, HistorySpring>::LANE_KERNEL;
        let mut group = [0usize; LANES];
        let mut filled = 0;
        for k in 0..self.i.len() {
            let (bi, bj) = (body(&self.i[k]), body(&self.j[k]));
            if lanes && (bi.position - bj.position).norm() < bi.radius + bj.radius {
                group[filled] = k;
                filled += 1;
                if filled == LANES {
                    self.lanes(law, &group, filled, histories, out, first);
                    filled = 0;
                }
            } else {
                self.one(law, k, histories, out, first);
            }
        }
        if filled > 0 {
            // The spare lanes repeat the first contact; what they give is not written.
            let repeated = group[0];
            for spare in &mut group[filled..] {
                *spare = repeated;
            }
            self.lanes(law, &group, filled, histories, out, first);
        }
    }

    /// Contact `k` alone.
    fn one<N: NormalModel>(
        &self,
        law: &ContactLaw<N, Viscoelastic, HistorySpring>,
        k: usize,
        histories: &mut [[f64; HISTORY_DOUBLES]],
        out: &mut [GranularOutcome],
        first: &mut Refusal,
    ) {
        let (bi, bj) = (body(&self.i[k]), body(&self.j[k]));
        match evaluate_checked(
            law,
            &bi,
            &bj,
            self.dt,
            &mut histories[k],
            self.ledger,
            &mut out[k],
        ) {
            Ok(()) => {}
            Err(refusal) => {
                out[k] = GranularOutcome::default();
                first.note(k, refusal);
            }
        }
    }

    /// The contacts `group[..filled]`, all in overlap, in lanes, forces only.
    fn lanes<N: NormalModel>(
        &self,
        law: &ContactLaw<N, Viscoelastic, HistorySpring>,
        group: &[usize; LANES],
        filled: usize,
        histories: &mut [[f64; HISTORY_DOUBLES]],
        out: &mut [GranularOutcome],
        first: &mut Refusal,
    ) {
        let bi = lanes_of(self.i, group);
        let bj = lanes_of(self.j, group);
        let setup = self.dt == 0.0;
        let Some(mut kinematics) =
            KinematicsLanes::between_finite(&bi, &bj, if setup { 1.0 } else { self.dt })
        else {
            // A lane the kinematics refuse: each contact alone says which, and why.
            for &k in &group[..filled] {
                self.one(law, k, histories, out, first);
            }
            return;
        };
        if setup {
            kinematics.tangential_increment = LaneVector::ZERO;
            kinematics.dt = Lane::ZERO;
        }
        let mut springs = group.map(|k| held(&histories[k]));
        let forces = law.forces_lanes(&kinematics, &mut springs);
        for (l, &k) in group[..filled].iter().enumerate() {
            match in_contact(
                &forces.lane(l),
                ContactLedger::default(),
                0.0,
                &springs[l],
                &mut histories[k],
                &mut out[k],
            ) {
                Ok(()) => {}
                Err(refusal) => {
                    out[k] = GranularOutcome::default();
                    first.note(k, refusal);
                }
            }
        }
    }
}

/// The bodies `bodies[group[l]]` in lane `l`.
#[inline(always)]
fn lanes_of(bodies: &[GranularBody], group: &[usize; LANES]) -> BodyLanes {
    let b = group.map(|k| &bodies[k]);
    let vector = |field: fn(&GranularBody) -> &[f64; 3]| LaneVector {
        x: Lane::from_array(b.map(|b| field(b)[0])),
        y: Lane::from_array(b.map(|b| field(b)[1])),
        z: Lane::from_array(b.map(|b| field(b)[2])),
    };
    BodyLanes {
        position: vector(|b| &b.position),
        velocity: vector(|b| &b.velocity),
        angular_velocity: vector(|b| &b.angular_velocity),
        radius: Lane::from_array(b.map(|b| b.radius)),
        mass: Lane::from_array(b.map(|b| b.mass)),
    }
}

/// The spring of a checked history slot.
fn held(history: &[f64; HISTORY_DOUBLES]) -> SpringHistory {
    spring(history).unwrap_or_default()
}
