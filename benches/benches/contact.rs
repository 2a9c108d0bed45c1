//! ns per contact evaluation, for every combination of normal law (Hooke, Hertz), damping
//! (undamped, viscoelastic, Tsuji, linear dashpot) and tangential model (frictionless, history
//! spring, Mindlin): what "model only what a scene needs" saves, measured. One contact in
//! overlap, sliding obliquely and spinning, as in a sheared packing: `<law>` evaluates that one
//! contact over and over (each evaluation waits for the last one's history: latency), and
//! `batch/<law>` evaluates 1024 different contacts, each with its own history, one after the
//! other as the pair loop does (independent evaluations overlap in the core: throughput);
//! `batch/<law>_unbooked` the same through `ContactLaw::forces`, which books no ledger;
//! `batch/<law>_lanes` the same four contacts at a time through `ContactLaw::forces_lanes`
//! (the transposition into lanes from the contacts as the pair loop holds them included).
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use granular_core::{
    Body, ContactKinematics, ContactLaw, DampingModel, Frictionless, Hertz, HistorySpring, Hooke,
    KinematicsLanes, LANES, LinearDashpot, Mindlin, NormalModel, TangentialModel, Tsuji, Undamped,
    Vector, Viscoelastic,
};
use std::hint::black_box;

fn kinematics() -> ContactKinematics {
    let j = Body::sphere(Vector::zeros(), 0.5, 0.52).unwrap();
    let i = Body::sphere(Vector::new(0.999, 0.01, 0.0), 0.5, 0.52)
        .unwrap()
        .with_velocity(Vector::new(-0.1, 0.05, 0.01))
        .with_angular_velocity(Vector::new(0.0, 0.0, 0.3));
    ContactKinematics::between(&i, &j, 1e-4).unwrap()
}

fn bench_law<N: NormalModel, D: DampingModel, T: TangentialModel>(
    c: &mut Criterion,
    name: &str,
    law: ContactLaw<N, D, T>,
) {
    let k = kinematics();
    let mut history = T::History::default();
    c.bench_function(name, |b| {
        b.iter(|| black_box(law.evaluate(black_box(&k), &mut history)))
    });
}

fn with_tangential<N: NormalModel, D: DampingModel>(
    c: &mut Criterion,
    prefix: &str,
    normal: N,
    damping: D,
    stiffness: f64,
) {
    bench_law(
        c,
        &format!("{prefix}_frictionless"),
        ContactLaw::new(normal, damping, Frictionless),
    );
    bench_law(
        c,
        &format!("{prefix}_history"),
        ContactLaw::new(
            normal,
            damping,
            HistorySpring::new(stiffness, 1000.0, 0.4).unwrap(),
        ),
    );
    bench_law(
        c,
        &format!("{prefix}_mindlin"),
        ContactLaw::new(
            normal,
            damping,
            Mindlin::new(stiffness, 1000.0, 0.4).unwrap(),
        ),
    );
}

fn with_damping<N: NormalModel>(c: &mut Criterion, prefix: &str, normal: N, stiffness: f64) {
    with_tangential(
        c,
        &format!("{prefix}_undamped"),
        normal,
        Undamped,
        stiffness,
    );
    with_tangential(
        c,
        &format!("{prefix}_viscoelastic"),
        normal,
        Viscoelastic::new(2000.0).unwrap(),
        stiffness,
    );
    with_tangential(
        c,
        &format!("{prefix}_tsuji"),
        normal,
        Tsuji::new(0.3).unwrap(),
        stiffness,
    );
    with_tangential(
        c,
        &format!("{prefix}_linear"),
        normal,
        LinearDashpot::new(300.0).unwrap(),
        stiffness,
    );
}

/// Contacts of a batch: overlaps from 1e-4 to 1e-2 of the radius, oblique approach and
/// sliding, spinning, all different (a fixed sequence).
fn batch_kinematics(count: usize) -> Vec<ContactKinematics> {
    (0..count)
        .map(|k| {
            let a = k as f64 / count as f64;
            let angle = std::f64::consts::TAU * a;
            let gap = 1.0 - 1e-4 - 1e-2 * a;
            let j = Body::sphere(Vector::zeros(), 0.5, 0.52).unwrap();
            let i = Body::sphere(
                Vector::new(
                    gap * angle.cos(),
                    gap * angle.sin() * 0.8,
                    gap * angle.sin() * 0.6,
                ),
                0.5,
                0.52,
            )
            .unwrap()
            .with_velocity(Vector::new(-0.1 + 0.2 * a, 0.05, 0.01 - 0.02 * a))
            .with_angular_velocity(Vector::new(0.1 * a, 0.0, 0.3));
            ContactKinematics::between(&i, &j, 1e-4).unwrap()
        })
        .collect()
}

/// How a batch is evaluated.
const BOOKED: u8 = 0;
const UNBOOKED: u8 = 1;
const IN_LANES: u8 = 2;

/// The summed force of one pass over the contacts: with the ledger booked, without it
/// (`ContactLaw::forces`), or without it in lanes (`ContactLaw::forces_lanes`).
#[inline(always)]
fn pass<const MODE: u8, N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: &ContactLaw<N, D, T>,
    contacts: &[ContactKinematics],
    histories: &mut [T::History],
) -> Vector {
    let mut total = Vector::zeros();
    if MODE == IN_LANES {
        for (k, h) in contacts
            .chunks_exact(LANES)
            .zip(histories.chunks_exact_mut(LANES))
        {
            let h: &mut [T::History; LANES] = h.try_into().unwrap();
            let out = law.forces_lanes(&KinematicsLanes::from_fn(|l| &k[l]), h);
            for l in 0..LANES {
                total += out.force.lane(l);
            }
        }
        return total;
    }
    for (k, h) in contacts.iter().zip(histories.iter_mut()) {
        total += if MODE == BOOKED {
            law.evaluate(k, h).force
        } else {
            law.forces(k, h).force
        };
    }
    total
}

fn bench_batch<const MODE: u8, N: NormalModel, D: DampingModel, T: TangentialModel>(
    c: &mut Criterion,
    name: &str,
    law: ContactLaw<N, D, T>,
) {
    const COUNT: usize = 1024;
    let contacts = batch_kinematics(COUNT);
    let mut histories = [T::History::default(); COUNT];
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(COUNT as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            black_box(pass::<MODE, _, _, _>(
                &law,
                black_box(&contacts),
                &mut histories,
            ))
        })
    });
    group.finish();
}

/// `batch/<law>_stuck`: the same contacts with a hundredth of the tangential velocity, and the
/// step's tangential displacement reversed every other pass, so that every spring stays below
/// the Coulomb limit: the branch a stuck contact takes (no square root, no division), against
/// the sliding branch that `batch/<law>` settles into as its springs grow.
fn bench_batch_stuck<const MODE: u8, N: NormalModel, D: DampingModel, T: TangentialModel>(
    c: &mut Criterion,
    name: &str,
    law: ContactLaw<N, D, T>,
) {
    const COUNT: usize = 1024;
    let forward: Vec<ContactKinematics> = batch_kinematics(COUNT)
        .into_iter()
        .map(|k| ContactKinematics {
            tangential_velocity: k.tangential_velocity * 0.01,
            tangential_increment: k.tangential_increment * 0.01,
            ..k
        })
        .collect();
    let backward: Vec<ContactKinematics> = forward
        .iter()
        .map(|k| ContactKinematics {
            tangential_increment: -k.tangential_increment,
            ..*k
        })
        .collect();
    let mut histories = [T::History::default(); COUNT];
    for pass in [&forward, &backward, &forward] {
        for (k, h) in pass.iter().zip(histories.iter_mut()) {
            let out = law.evaluate(k, h);
            let limit = law.tangential.friction() * out.normal_force.abs();
            assert!(
                out.tangential_force.norm() < limit,
                "a contact of the stuck batch slides"
            );
        }
    }
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(COUNT as u64));
    let mut reversed = false;
    group.bench_function(name, |b| {
        b.iter(|| {
            let contacts = if reversed { &backward } else { &forward };
            reversed = !reversed;
            black_box(pass::<MODE, _, _, _>(
                &law,
                black_box(contacts),
                &mut histories,
            ))
        })
    });
    group.finish();
}

fn contact(c: &mut Criterion) {
    with_damping(c, "hooke", Hooke::new(2000.0).unwrap(), 571.4);
    with_damping(c, "hertz", Hertz::new(1e5).unwrap(), 2.857e4);
    let hooke = Hooke::new(2000.0).unwrap();
    let hertz = Hertz::new(1e5).unwrap();
    let damping = Viscoelastic::new(2000.0).unwrap();
    bench_batch::<BOOKED, _, _, _>(
        c,
        "hooke_undamped_frictionless",
        ContactLaw::new(hooke, Undamped, Frictionless),
    );
    bench_batch::<BOOKED, _, _, _>(
        c,
        "hooke_linear_frictionless",
        ContactLaw::new(hooke, LinearDashpot::new(300.0).unwrap(), Frictionless),
    );
    bench_batch::<BOOKED, _, _, _>(
        c,
        "hertz_viscoelastic_frictionless",
        ContactLaw::new(hertz, damping, Frictionless),
    );
    bench_batch::<BOOKED, _, _, _>(
        c,
        "hertz_viscoelastic_history",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    bench_batch_stuck::<BOOKED, _, _, _>(
        c,
        "hertz_viscoelastic_history_stuck",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    // The same two without the ledger (`ContactLaw::forces`): what booking energy costs.
    bench_batch::<UNBOOKED, _, _, _>(
        c,
        "hertz_viscoelastic_history_unbooked",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    bench_batch_stuck::<UNBOOKED, _, _, _>(
        c,
        "hertz_viscoelastic_history_stuck_unbooked",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    // The same two in lanes (`ContactLaw::forces_lanes`), and a frictionless law in lanes.
    bench_batch::<IN_LANES, _, _, _>(
        c,
        "hertz_viscoelastic_history_lanes",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    bench_batch_stuck::<IN_LANES, _, _, _>(
        c,
        "hertz_viscoelastic_history_stuck_lanes",
        ContactLaw::new(
            hertz,
            damping,
            HistorySpring::new(2.857e4, 1000.0, 0.4).unwrap(),
        ),
    );
    bench_batch::<IN_LANES, _, _, _>(
        c,
        "hertz_viscoelastic_frictionless_lanes",
        ContactLaw::new(hertz, damping, Frictionless),
    );
}

criterion_group!(benches, contact);
criterion_main!(benches);
