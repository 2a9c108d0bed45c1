//! The assembly integrator: momentum, the ledger's closure at second order with and without
//! Lees-Edwards shear, and histories that survive neighbour-list rebuilds.

use granular_core::{ContactLaw, Frictionless, Hertz, Undamped, Vector, Viscoelastic};
use granular_sim::presets::Preset;
use granular_sim::simulation::Simulation;
use granular_sim::state::cell::ShearCell;
use granular_sim::state::grains::Grains;
use granular_sim::state::packing::{Random, bidisperse, random_loose};

/// 300 DS1 grains at solid fraction 0.3 with random velocities of order 1 (a dense granular
/// gas), optionally sheared at `shear_rate`.
fn gas(shear_rate: f64) -> (ShearCell, Grains) {
    let (mut cell, mut grains) = random_loose(&bidisperse(300, 1.0, 1.2), 1.0, 0.3, 42).unwrap();
    let mut random = Random::new(5);
    cell.shear_rate = shear_rate;
    for i in 0..grains.len() {
        let v = Vector::new(
            random.uniform() - 0.5,
            random.uniform() - 0.5,
            random.uniform() - 0.5,
        ) * 2.0;
        grains.velocity[i] = v + cell.streaming_velocity(grains.position[i].y);
        grains.angular_velocity[i] = Vector::new(
            random.uniform() - 0.5,
            random.uniform() - 0.5,
            random.uniform() - 0.5,
        );
    }
    (cell, grains)
}

/// Contact time of DS1 at impact speed 2 (d = 1 pair): 3.21807 (m/K)^(2/5) v^(-1/5).
fn contact_time() -> f64 {
    let m = std::f64::consts::PI / 12.0;
    let k = 1e5 * 0.5;
    3.21807 * (m / k).powf(0.4) * 2f64.powf(-0.2)
}

#[test]
fn elastic_frictionless_gas_conserves_momentum_and_energy_at_second_order() {
    let law = ContactLaw::new(Hertz::new(1e5).unwrap(), Undamped, Frictionless);
    let mut residuals = Vec::new();
    for fraction in [0.02, 0.01] {
        let (cell, grains) = gas(0.0);
        let momentum = grains.momentum();
        let dt = fraction * contact_time();
        let mut sim = Simulation::new(law, cell, grains, dt, 0.2).unwrap();
        let steps = (0.5 / dt).round() as usize;
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let drift = (sim.grains().momentum() - momentum).norm();
        assert!(drift < 1e-12, "momentum drift {drift}");
        residuals.push(sim.residual_fraction().abs());
        println!(
            "dt = t_c * {fraction}: residual {:.3e} of the stored energy, {} collisions builds {}",
            residuals.last().unwrap(),
            sim.steps(),
            sim.neighbor_builds()
        );
    }
    let order = (residuals[0] / residuals[1]).log2();
    println!("order {order}");
    // Measured: 4.8e-6 and 1.5e-6 of the stored energy, order 1.64 (Hertz's overlap^(3/2) is
    // not smooth at first touch, as for single collisions).
    assert!(residuals[1] < 1e-5, "residual {}", residuals[1]);
    assert!(order > 1.5, "order {order}");
}

#[test]
fn ledger_closes_in_a_sheared_dissipative_gas() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    for shear_rate in [0.0, 0.5] {
        let mut residuals = Vec::new();
        for fraction in [0.02, 0.01] {
            let (cell, grains) = gas(shear_rate);
            let dt = fraction * contact_time();
            let mut sim = Simulation::new(law, cell, grains, dt, 0.2).unwrap();
            let steps = (0.5 / dt).round() as usize;
            for _ in 0..steps {
                sim.step().unwrap();
            }
            residuals.push(sim.residual_fraction().abs());
            let l = &sim.ledger();
            println!(
                "shear {shear_rate} dt t_c*{fraction}: residual fraction {:.3e}; dissipated {:.4e} (normal {:.3e}, tangential {:.3e}, sliding {:.3e}), boundary work {:.4e}",
                residuals.last().unwrap(),
                l.dissipated(),
                l.normal_viscous,
                l.tangential_viscous,
                l.coulomb_sliding,
                l.boundary_work
            );
            if shear_rate > 0.0 {
                assert!(l.boundary_work > 0.0);
            }
        }
        let order = (residuals[0] / residuals[1]).log2();
        println!("shear {shear_rate}: order {order}");
        // Measured: 4.3e-4 (at rest) and 4.5e-4 (sheared) of the dissipation at t_c/100, order
        // 1.77 for both. Not quite 2 (binary collisions reach 2.0 +- 0.07 with the same
        // integrator): here contacts begin and end inside a step, where the Hertz dashpot
        // switches on with a jump of order sqrt(v dt). Asserted: order > 1.7.
        assert!(residuals[1] < 1e-3, "residual fraction {}", residuals[1]);
        assert!(order > 1.7, "order {order}");
    }
}

/// A stuck contact across the Lees-Edwards boundary keeps its history through neighbour-list
/// rebuilds and image changes.
#[test]
fn history_survives_rebuilds_across_the_lees_edwards_image() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let mut cell = ShearCell::new(Vector::new(6.0, 6.0, 6.0));
    cell.shear_offset = 2.0;
    cell.shear_rate = 0.01;
    let mut grains = Grains::default();
    // i near the top, j near the bottom: they touch through the image above (offset 2).
    grains.push(Vector::new(1.0, 5.7, 3.0), 0.5, 1.0);
    grains.push(Vector::new(5.02, 0.6995, 3.0), 0.5, 1.0);
    for i in 0..2 {
        grains.velocity[i] = cell.streaming_velocity(grains.position[i].y);
    }
    let dt = 1e-4;
    let mut sim = Simulation::new(law, cell, grains, dt, 0.1).unwrap();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let before = sim.history::<granular_core::SpringHistory>(0, 1).unwrap();
    assert!(
        before.displacement.norm() > 0.0,
        "the contact has a spring: {before:?}"
    );
    sim.force_rebuild();
    assert_eq!(
        sim.history::<granular_core::SpringHistory>(0, 1),
        Some(before)
    );
    sim.step().unwrap();
    assert!(
        sim.history::<granular_core::SpringHistory>(0, 1)
            .unwrap()
            .displacement
            .norm()
            > 0.0
    );
}

/// The force loop runs on rayon with a reduction in pair order: 1 and 2 threads give
/// bit-identical trajectories.
#[test]
fn one_and_two_threads_give_identical_results() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (cell, grains) = gas(0.5);
            let mut sim = Simulation::new(law, cell, grains, 0.02 * contact_time(), 0.2).unwrap();
            for _ in 0..500 {
                sim.step().unwrap();
            }
            (sim.grains().clone(), *sim.ledger())
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0 == two.0, "the grains differ between 1 and 2 threads");
    assert_eq!(one.1, two.1);
}

/// A run resumed from a checkpoint continues bit for bit.
#[test]
fn restart_from_a_checkpoint_is_bit_identical() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let (cell, grains) = gas(0.5);
    let mut straight = Simulation::new(law, cell, grains, 0.02 * contact_time(), 0.2).unwrap();
    let mut resumed = straight.clone();
    for _ in 0..600 {
        straight.step().unwrap();
    }
    for _ in 0..300 {
        resumed.step().unwrap();
    }
    let path =
        std::env::temp_dir().join(format!("granular-checkpoint-{}.json", std::process::id()));
    resumed.save(&path).unwrap();
    let mut resumed: Simulation = Simulation::load(&path).unwrap();
    for _ in 0..300 {
        resumed.step().unwrap();
    }
    assert!(
        straight.grains() == resumed.grains(),
        "the grains differ after the restart"
    );
    assert!(
        straight.ledger() == resumed.ledger(),
        "the ledgers differ: {:?} vs {:?}",
        straight.ledger(),
        resumed.ledger()
    );
    assert_eq!(straight.time(), resumed.time());
    let garbage =
        std::env::temp_dir().join(format!("granular-garbage-{}.json", std::process::id()));
    std::fs::write(&garbage, "{not json").unwrap();
    let error = Simulation::load(&garbage).unwrap_err();
    assert!(error.to_string().contains("not a checkpoint"), "{error}");
}

/// The pair loop in its fixed parts and chunks (a list of several chunks whose length is not a
/// multiple of one, so that a chunk is cut by the part boundary): the contact sums equal those
/// formed directly from the per-contact records (the stress, formed by grains, and each
/// branch, found without a minimum image), 1 and 2 threads agree bit for bit, and a run that
/// keeps no records follows the same trajectory and refuses to report records it has not
/// kept.
#[test]
fn pair_loop_parts_and_chunks_sum_what_the_contacts_give() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let (mut cell, mut grains) = random_loose(&bidisperse(4000, 1.0, 1.2), 1.0, 0.3, 7).unwrap();
    let mut random = Random::new(11);
    cell.shear_rate = 0.5;
    for i in 0..grains.len() {
        let v = Vector::new(random.uniform() - 0.5, random.uniform() - 0.5, 0.0) * 4.0;
        grains.velocity[i] = v + cell.streaming_velocity(grains.position[i].y);
    }
    let run = |threads: usize, record: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim =
                Simulation::new(law, cell, grains.clone(), 0.02 * contact_time(), 0.5).unwrap();
            sim.set_record_contacts(record);
            for _ in 0..300 {
                sim.step().unwrap();
            }
            sim
        })
    };
    let one = run(1, true);
    let pairs = one.neighbor_pairs();
    assert!(
        pairs > 3 * 2048 && pairs % 2048 != 0,
        "{pairs} pairs: want several chunks"
    );
    let sums = one.contact_sums();
    let records: Vec<_> = one.contact_records().unwrap().collect();
    assert!(sums.contacts > 100, "{} contacts", sums.contacts);
    assert_eq!(records.len(), sums.contacts);
    let stress: granular_core::Tensor = records
        .iter()
        .map(|c| granular_core::stress_contribution(&c.branch, &c.force))
        .sum();
    // The same terms summed in another order: equal to a few ulps of the largest term times
    // the number of terms.
    let scale = records
        .iter()
        .map(|c| c.branch.norm() * c.force.norm())
        .fold(0.0, f64::max);
    let tolerance = 4.0 * f64::EPSILON * scale * records.len() as f64;
    assert!(
        (stress - sums.stress).amax() <= tolerance,
        "chunked stress {} against direct {} (tolerance {tolerance:e})",
        sums.stress,
        stress
    );
    // Each contact's branch is the minimum image of the wrapped positions (the pair loop takes
    // none: each pair's image is fixed at the build, and a grain wrapped since is tested where
    // it would be unwrapped): equal to the rounding of a few sums of coordinates below twice
    // the cell's largest length.
    let cell = *one.cell();
    let reach = 8.0 * f64::EPSILON * 2.0 * cell.length.amax();
    let mut across = 0;
    for c in &records {
        let (d, shift, _) =
            cell.minimum_image(&one.grains().position[c.i], &one.grains().position[c.j]);
        assert!(
            (c.branch - d).amax() <= reach,
            "pair ({}, {}): branch {} against the minimum image {d}",
            c.i,
            c.j,
            c.branch
        );
        across += usize::from(shift != Vector::zeros());
    }
    assert!(across > 10, "{across} contacts across a face");
    // The stored energy likewise: a few ulps of the largest term per term summed.
    let elastic: f64 = records.iter().map(|c| c.elastic).sum();
    let booked = sums.ledger.normal_elastic + sums.ledger.tangential_elastic;
    let largest = records.iter().map(|c| c.elastic.abs()).fold(0.0, f64::max);
    let bound = 4.0 * f64::EPSILON * largest * records.len() as f64;
    assert!(
        (elastic - booked).abs() <= bound,
        "chunked elastic energy {booked} against direct {elastic} (bound {bound:e})"
    );
    let two = run(2, true);
    assert!(one.grains() == two.grains(), "1 and 2 threads differ");
    assert_eq!(one.ledger(), two.ledger());
    assert_eq!(one.contact_sums(), two.contact_sums());
    let unrecorded = run(2, false);
    assert!(
        unrecorded.grains() == one.grains(),
        "records changed the run"
    );
    assert_eq!(unrecorded.contact_sums(), one.contact_sums());
    let refused = unrecorded.contact_records().err().unwrap().to_string();
    assert!(refused.contains("kept no contact records"), "{refused}");
}

/// Under Lees-Edwards the dump's box is LAMMPS's triclinic one: `xy` the image offset (taken
/// into [-Lx/2, Lx/2)), the x bounds its bounding box, so that a viewer draws the sheared images
/// where they are.
#[test]
fn the_dump_writes_the_sheared_box_as_a_triclinic_one() {
    let mut cell = ShearCell::new(Vector::new(8.0, 6.0, 5.0));
    let mut grains = Grains::default();
    grains.push(Vector::new(1.0, 1.0, 1.0), 0.5, 1.0);
    grains.push(Vector::new(5.0, 4.0, 3.0), 0.5, 1.0);
    let lx = cell.length.x;
    for (offset, tilt) in [(0.25 * lx, 0.25 * lx), (0.75 * lx, -0.25 * lx)] {
        cell.shear_offset = offset;
        let law = ContactLaw::new(Hertz::new(1e5).unwrap(), Undamped, Frictionless);
        let sim = Simulation::new(law, cell, grains.clone(), 1e-4, 0.1).unwrap();
        let path =
            std::env::temp_dir().join(format!("granular-dump-{}.lammpstrj", std::process::id()));
        let mut dump = granular_sim::io::dump::Dump::open(&path, 1, false).unwrap();
        dump.write(&sim).unwrap();
        drop(dump);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let at = lines
            .iter()
            .position(|l| l.starts_with("ITEM: BOX BOUNDS"))
            .unwrap();
        assert_eq!(lines[at], "ITEM: BOX BOUNDS xy xz yz pp pp pp");
        let x: Vec<f64> = lines[at + 1]
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(x, vec![tilt.min(0.0), lx + tilt.max(0.0), tilt]);
        assert_eq!(lines[at + 2], format!("0 {} 0", cell.length.y));
        assert_eq!(lines[at + 3], format!("0 {} 0", cell.length.z));
    }
}

/// A contact that opens and closes within one step: a grain grazing another at 30 d/t, so fast
/// that the overlap (at most 1e-4 d, a chord of 0.028 d) is seen by one force evaluation only.
/// Momentum is conserved to round-off whatever the step. The ledger closes to the energy the
/// grains actually exchanged (the change of their kinetic energy): no convergence order holds
/// for a contact one step long, so the bound is that energy itself, at the 5% of
/// `collide::RESIDUAL_LIMIT`.
///
/// The case is hard because at first touch the dashpot alone exceeds the Coulomb limit and
/// LAMMPS's rescaling loads the spring against the motion: spring and dashpot channels are each
/// about 2000 times the energy exchanged. It closes because the spring's work is booked as the
/// trapezoid Verlet applies, its last half in the step that finds the contact open
/// (`ContactLaw::release_over`).
#[test]
fn a_contact_open_for_one_step_conserves_momentum_and_closes_its_ledger() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let cell = ShearCell::new(Vector::new(10.0, 10.0, 10.0));
    let (dt, speed, offset) = (1e-3, 30.0, 0.9999);
    let mut grains = Grains::default();
    // At step 50 the centres are level in x: the overlap is 1 - offset = 1e-4.
    grains.push(Vector::new(5.0 - 50.0 * speed * dt, 5.0, 5.0), 0.5, 1.0);
    grains.push(Vector::new(5.0, 5.0 + offset, 5.0), 0.5, 1.0);
    grains.velocity[0] = Vector::new(speed, 0.0, 0.0);
    let momentum = grains.momentum();
    let mut sim = Simulation::new(law, cell, grains, dt, 0.2).unwrap();
    sim.open_ledger();
    let before = sim.ledger().kinetic_translation;
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let l = *sim.ledger();
    let (translation, rotation) = sim.kinetic_energy();
    let exchanged = (translation + rotation - before).abs();
    let drift = (sim.grains().momentum() - momentum).norm();
    println!(
        "{l:?}\nexchanged {exchanged:.3e}, residual {:.3e}",
        l.residual()
    );
    assert!(exchanged > 0.0, "the contact was not seen");
    assert!(drift < 1e-12 * momentum.norm(), "momentum drift {drift}");
    assert!(
        l.residual().abs() <= 0.05 * exchanged,
        "residual {} beyond 5% of the exchanged {exchanged}",
        l.residual()
    );
}

/// Model only what a run needs: a simulation that books no ledger (`set_ledger(false)`, what
/// `granular bench` runs by default, as LAMMPS computes none) steps the same trajectory bit for
/// bit, under Lees-Edwards shear and pressure control; a shear run books it or not as it says.
#[test]
fn a_simulation_without_its_ledger_steps_the_same_trajectory() {
    use granular_sim::simulation::{Confinement, PressureControl, Velocities};
    let preset = Preset::named("ds1").unwrap();
    let mut booked = granular_sim::protocol::prepare::prepare(&preset, 150, 3, 0.02).unwrap();
    booked.set_shear_rate(0.5, Velocities::AsTheyAre).unwrap();
    booked
        .set_pressure_control(Some(PressureControl {
            target: 1.0,
            rate: 0.5,
            confinement: Confinement::Normal,
            max_strain: 1e-4,
        }))
        .unwrap();
    // A control that could strain the cell by more than 1% a step is refused, named.
    let mut control = booked.pressure_control().unwrap();
    control.max_strain = 0.5;
    let refused = booked
        .clone()
        .set_pressure_control(Some(control))
        .unwrap_err();
    assert!(
        refused.to_string().contains("max_strain = 0.5"),
        "{refused}"
    );
    let mut bare = booked.clone();
    bare.set_ledger(false);
    assert!(booked.ledger_on() && !bare.ledger_on());
    for _ in 0..300 {
        booked.step().unwrap();
        bare.step().unwrap();
    }
    let g = (booked.grains(), bare.grains());
    assert_eq!(g.0.position, g.1.position);
    assert_eq!(g.0.velocity, g.1.velocity);
    assert_eq!(g.0.angular_velocity, g.1.angular_velocity);
    assert_eq!(booked.cell().length, bare.cell().length);
    // A shear run says whether it books the ledger (ShearRun::ledger): beginning one switches
    // the simulation to the run's choice.
    let run = granular_sim::protocol::shear::ShearRun {
        particles: bare.grains().len(),
        ..granular_sim::io::scene::Scene::default().run()
    };
    for ledger in [true, false] {
        let mut sim = bare.clone();
        let run = granular_sim::protocol::shear::ShearRun { ledger, ..run };
        granular_sim::protocol::shear::ShearState::begin(&mut sim, &run, &preset).unwrap();
        assert_eq!(sim.ledger_on(), ledger);
    }
}

/// Switched back on after steps without it, the ledger opens on booked contacts: at the end of
/// the next step it holds what a simulation booked throughout holds when opened then (its
/// stored elastic energies included; an unbooked evaluation has none to give), and it books
/// every later step as that one does, to the bit.
#[test]
fn a_ledger_switched_back_on_opens_on_booked_contacts() {
    use granular_sim::simulation::Velocities;
    let preset = Preset::named("ds1").unwrap();
    let mut booked = granular_sim::protocol::prepare::prepare(&preset, 150, 3, 0.02).unwrap();
    booked.set_shear_rate(0.5, Velocities::AsTheyAre).unwrap();
    let mut switched = booked.clone();
    switched.set_ledger(false);
    for _ in 0..50 {
        booked.step().unwrap();
        switched.step().unwrap();
    }
    switched.set_ledger(true);
    booked.step().unwrap();
    switched.step().unwrap();
    booked.open_ledger();
    booked.restart_sliding_dissipation();
    switched.restart_sliding_dissipation();
    let stored = switched.ledger();
    assert!(
        stored.normal_elastic > 0.0 && stored.tangential_elastic > 0.0,
        "{stored:?}"
    );
    assert_eq!(switched.ledger(), booked.ledger());
    for _ in 0..100 {
        booked.step().unwrap();
        switched.step().unwrap();
    }
    assert!(booked.ledger().dissipated() > 0.0);
    assert_eq!(switched.ledger(), booked.ledger());
    assert_eq!(
        switched.sliding_dissipation().to_bits(),
        booked.sliding_dissipation().to_bits()
    );
    assert_eq!(switched.grains().velocity, booked.grains().velocity);
}

/// Frictionless contacts exert no torque: through collisions, a dashpot and Lees-Edwards images,
/// every grain's spin stays what it was to the bit, and the translation does not depend on the
/// spins (the same gas with every spin zeroed moves the same to the bit). The step skips the
/// spins and the tangential increments for such a law; this is what that may not change.
#[test]
fn frictionless_grains_keep_their_spins_and_move_as_if_they_had_none() {
    let law = ContactLaw::new(
        Hertz::new(1e5).unwrap(),
        Viscoelastic::new(20.0).unwrap(),
        Frictionless,
    );
    let (cell, spinning) = gas(0.5);
    let mut still = spinning.clone();
    still.angular_velocity.fill(Vector::zeros());
    let dt = 0.02 * contact_time();
    let mut runs = [spinning.clone(), still]
        .map(|grains| Simulation::new(law, cell, grains, dt, 0.2).unwrap());
    let mut contacts = 0;
    for _ in 0..400 {
        for sim in &mut runs {
            sim.step().unwrap();
        }
        contacts += runs[0].contact_sums().contacts;
    }
    assert!(
        contacts > 1000,
        "{contacts} contact-steps: the gas hardly collided"
    );
    let bits = |v: &[Vector]| v.iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>();
    let [a, b] = &runs;
    assert_eq!(
        bits(&a.grains().angular_velocity),
        bits(&spinning.angular_velocity)
    );
    assert_eq!(bits(&a.grains().position), bits(&b.grains().position));
    assert_eq!(bits(&a.grains().velocity), bits(&b.grains().velocity));
}

/// A cell under twice the search distance wide, where a pair's nearest image can change between
/// builds: the list is built every step, and every contact's branch is the minimum image of the
/// wrapped positions (to 8 ulps of twice the largest cell length, as in
/// `pair_loop_parts_and_chunks_sum_what_the_contacts_give`) at every step of a sheared gas.
#[test]
fn a_cell_under_twice_the_search_distance_takes_the_nearest_image_every_step() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let (mut cell, mut grains) = random_loose(&bidisperse(6, 1.0, 1.2), 1.0, 0.3, 4).unwrap();
    let skin = 0.1;
    assert!(
        cell.length.min() < 2.0 * (1.2 + skin),
        "cell {}",
        cell.length
    );
    let mut random = Random::new(3);
    cell.shear_rate = 1.0;
    for i in 0..grains.len() {
        let v = Vector::new(
            random.uniform() - 0.5,
            random.uniform() - 0.5,
            random.uniform() - 0.5,
        );
        grains.velocity[i] = v * 4.0 + cell.streaming_velocity(grains.position[i].y);
    }
    let mut sim = Simulation::new(law, cell, grains, 0.02 * contact_time(), skin).unwrap();
    let (mut contacts, mut across) = (0, 0);
    for step in 0..400 {
        let builds = sim.neighbor_builds();
        sim.step().unwrap();
        assert_eq!(sim.neighbor_builds(), builds + 1, "step {step}");
        let cell = *sim.cell();
        let bound = 8.0 * f64::EPSILON * 2.0 * cell.length.amax();
        for c in sim.contact_records().unwrap() {
            let g = sim.grains();
            let (d, shift, _) = cell.minimum_image(&g.position[c.i], &g.position[c.j]);
            assert!(
                (c.branch - d).amax() <= bound,
                "step {step}: {} against {d}",
                c.branch
            );
            contacts += 1;
            across += usize::from(shift != Vector::zeros());
        }
    }
    assert!(
        contacts > 100 && across > 10,
        "{contacts} contacts, {across} across a face"
    );
}

/// A contact the core refuses (here an overlap of 1.6 radii, past
/// `granular_core::MAX_OVERLAP_FRACTION`) stops the step with an error that names the pair by its
/// grains' identifiers, the step and the core's reason: the contacts are checked by block, and the
/// refused block again contact by contact.
#[test]
fn a_contact_too_deep_is_refused_naming_its_grains() {
    let law = Preset::named("ds1").unwrap().law().unwrap();
    let cell = ShearCell::new(Vector::new(10.0, 10.0, 10.0));
    let mut grains = Grains::default();
    // Grain 0 and 1 touch gently; 2 flies at 3 at 1000 d/t and overlaps it by 0.8 d after one step.
    grains.push(Vector::new(2.0, 5.0, 5.0), 0.5, 1.0);
    grains.push(Vector::new(2.0, 5.0 + 0.9999, 5.0), 0.5, 1.0);
    grains.push(Vector::new(5.0, 5.0, 5.0), 0.5, 1.0);
    grains.push(Vector::new(6.2, 5.0, 5.0), 0.5, 1.0);
    grains.velocity[3] = Vector::new(-1000.0, 0.0, 0.0);
    let mut sim = Simulation::new(law, cell, grains, 1e-3, 0.2).unwrap();
    let error = sim.step().unwrap_err().to_string();
    println!("{error}");
    assert!(
        error.contains("grains 2 and 3") && error.contains("step 0") && error.contains("overlap"),
        "{error}"
    );
}
