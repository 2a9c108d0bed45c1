//! ns per contact evaluation, for every combination of normal law (Hooke, Hertz), damping
//! (undamped, viscoelastic, Tsuji, linear dashpot) and tangential model (frictionless, history
//! spring, Mindlin): what "model only what a scene needs" saves, measured. One contact in
//! overlap, sliding obliquely and spinning, as in a sheared packing.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use granular_core::{
    Body, ContactKinematics, ContactLaw, DampingModel, Frictionless, Hertz, HistorySpring, Hooke,
    LinearDashpot, Mindlin, NormalModel, TangentialModel, Tsuji, Undamped, Vector, Viscoelastic,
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

fn contact(c: &mut Criterion) {
    with_damping(c, "hooke", Hooke::new(2000.0).unwrap(), 571.4);
    with_damping(c, "hertz", Hertz::new(1e5).unwrap(), 2.857e4);
}

criterion_group!(benches, contact);
criterion_main!(benches);
