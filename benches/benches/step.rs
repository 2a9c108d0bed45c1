//! The simulator per grain: one neighbour-list build and one velocity-Verlet step of a sheared
//! DS1 packing at N = 1e3, 1e4, 1e5 (a prepared 1000-grain packing at P = 1 tiled, in
//! homogeneous shear at the rate of I = 0.1). Criterion's throughput is in grains, so its
//! "elements per second" is particle-steps per second: flat in N when the cost is linear.
//! N = 1e6 is `granular scaling --sizes 1000000` (a command, not a benchmark: ~1 GB).
//! `step_by_model/<model>` takes the N = 1e4 state through one step with only what a scene
//! needs: the presets' law with and without the ledger, and the same normal law frictionless
//! (no tangential force, an empty history), with and without the ledger.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use granular_sim::neighbors::NeighborList;
use granular_sim::presets::Preset;
use granular_sim::protocol::bench::{SKIN, copies_for, tiled_shear};
use granular_sim::protocol::prepare::prepare;
use std::hint::black_box;

fn simulator(c: &mut Criterion) {
    let preset = Preset::named("ds1").unwrap();
    let base = prepare(&preset, 1000, 1, 0.02).unwrap();
    let mut build = c.benchmark_group("neighbour_build");
    build.sample_size(10);
    let sizes = [1_000usize, 10_000, 100_000];
    let states: Vec<_> = sizes
        .iter()
        .map(|&n| tiled_shear(&preset, &base, copies_for(n, 1000), 0.1).unwrap())
        .collect();
    for sim in &states {
        let n = sim.grains().len();
        build.throughput(Throughput::Elements(n as u64));
        build.bench_with_input(BenchmarkId::from_parameter(n), sim, |b, sim| {
            b.iter(|| {
                black_box(NeighborList::build(
                    sim.cell(),
                    sim.grains(),
                    SKIN * preset.small_diameter,
                ))
            })
        });
    }
    build.finish();
    let mut step = c.benchmark_group("step");
    step.sample_size(10);
    for mut sim in states {
        let n = sim.grains().len();
        step.throughput(Throughput::Elements(n as u64));
        step.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| sim.step().unwrap())
        });
    }
    step.finish();
    // The step under pressure control of sigma_yy (the sweeps' boundary) at N = 1e4, ledger on,
    // what the control's booking costs beside the constant-volume step above.
    let mut controlled = c.benchmark_group("step_under_pressure_control");
    controlled.sample_size(10);
    let mut sim = tiled_shear(&preset, &base, copies_for(10_000, 1000), 0.1).unwrap();
    sim.set_pressure_control(Some(granular_sim::simulation::PressureControl {
        target: 1.0,
        rate: sim.cell().shear_rate.max(0.05),
        confinement: granular_sim::simulation::Confinement::Normal,
        max_strain: 1e-4,
    }))
    .unwrap();
    let n = sim.grains().len();
    controlled.throughput(Throughput::Elements(n as u64));
    controlled.bench_function(BenchmarkId::from_parameter(n), |b| {
        b.iter(|| sim.step().unwrap())
    });
    controlled.finish();
    by_model(c, &preset, &base);
}

/// What each part of the model costs a step, on one state (N = 1e4, sheared at I = 0.1).
fn by_model(c: &mut Criterion, preset: &Preset, base: &granular_sim::simulation::Simulation) {
    use granular_core::{ContactLaw, Frictionless, Hertz, HistorySpring, Viscoelastic};
    use granular_sim::simulation::Simulation;
    let full = tiled_shear(preset, base, copies_for(10_000, 1000), 0.1).unwrap();
    let law = full
        .law()
        .typed::<Hertz, Viscoelastic, HistorySpring>()
        .expect("the presets' law");
    let frictionless = Simulation::new(
        ContactLaw::new(law.normal, law.damping, Frictionless).with_attraction(law.attraction),
        *full.cell(),
        full.grains().clone(),
        full.dt(),
        SKIN * preset.small_diameter,
    )
    .unwrap();
    let mut group = c.benchmark_group("step_by_model");
    group.sample_size(10);
    group.throughput(Throughput::Elements(full.grains().len() as u64));
    for ledger in [true, false] {
        let suffix = if ledger { "" } else { "_without_ledger" };
        let mut sim = full.clone();
        sim.set_ledger(ledger);
        group.bench_function(format!("hertz_viscoelastic_history{suffix}"), |b| {
            b.iter(|| sim.step().unwrap())
        });
        let mut sim = frictionless.clone();
        sim.set_ledger(ledger);
        group.bench_function(format!("hertz_viscoelastic_frictionless{suffix}"), |b| {
            b.iter(|| sim.step().unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, simulator);
criterion_main!(benches);
