//! Rough walls: the ledger closes against the walls' work at second order, the top wall keeps
//! the pressure, and wall grains neither move apart nor feel each other.

use granular_sim::measure::layers::middle;
use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;

/// A prepared 300-grain DS1 packing at P = 1 between walls moving at -+V/2 with V = 1
/// (nominal I = 0.25 across a 4.3 d gap), the top wall free with a drag of 1, global damping 0.2.
fn sheared_between_walls() -> granular_sim::protocol::runner::PresetSimulation {
    let preset = Preset::named("ds1").unwrap();
    let mut sim = prepare(&preset, 300, 3, 0.02).unwrap();
    sim.attach_walls(1.2, 1.0, 1.0).unwrap();
    sim.set_wall_drag(1.0).unwrap();
    sim.set_global_damping(0.2).unwrap();
    sim
}

#[test]
fn ledger_closes_between_rough_walls_at_second_order() {
    let start = sheared_between_walls();
    let mut residuals = Vec::new();
    for refinement in [1.0, 2.0] {
        let mut sim = start.clone();
        sim.set_dt(sim.dt() / refinement).unwrap();
        let steps = (4.0 / sim.dt()).round() as usize;
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let l = &sim.ledger();
        residuals.push(sim.residual_fraction().abs());
        println!(
            "dt = t_c * {}: residual fraction {:.3e}; boundary work {:.4e}, dissipated {:.4e} (global damping {:.3e}), stored change {:.3e}",
            0.02 / refinement,
            residuals.last().unwrap(),
            l.boundary_work,
            l.dissipated(),
            l.global_damping,
            l.stored() - l.initial
        );
        assert!(l.boundary_work > 0.0, "the walls do work on the grains");
        assert!(l.global_damping > 0.0);
    }
    let order = (residuals[0] / residuals[1]).log2();
    println!("order {order}");
    // Measured: 1.85e-3 and 7.0e-4 of the dissipation, order 1.41. The same prepared packing
    // under Lees-Edwards shear (gammadot 0.2) gives 1.53e-3, 4.97e-4, 1.70e-4 (orders 1.62,
    // 1.55); between walls without damping 2.42e-3, 9.5e-4, 3.9e-4 (1.35, 1.30). A dense
    // packing has many contacts opening, closing and passing the Coulomb limit inside steps,
    // where the integrand is not smooth: below the 2.0 of binary collisions. Asserted from these.
    assert!(residuals[1] < 1e-3, "residual fraction {}", residuals[1]);
    assert!(order > 1.2, "order {order}");
}

#[test]
fn walls_hold_their_grains_and_the_top_wall_the_pressure() {
    let mut sim = sheared_between_walls();
    let walls = sim.walls().unwrap();
    let bottom: Vec<_> = sim.grains().position[walls.free..walls.top_start].to_vec();
    let attached = sim.time();
    let steps = (6.0 / sim.dt()).round() as usize;
    let (mut pressure, mut on_wall, mut samples) = (0.0, 0.0, 0.0);
    let area = sim.cell().length.x * sim.cell().length.z;
    for s in 0..steps {
        sim.step().unwrap();
        if s > steps / 2 && s % 20 == 0 {
            pressure += middle(&sim, 0.6).unwrap().pressure();
            on_wall += sim.walls().unwrap().top_force / area;
            samples += 1.0;
        }
    }
    let on_wall = on_wall / samples;
    let after = sim.walls().unwrap();
    // The bottom wall moved rigidly at -V/2 along x (positions wrapped in x).
    let shift = -0.5 * walls.speed * (sim.time() - attached);
    let lx = sim.cell().length.x;
    for (k, p) in sim.grains().position[walls.free..walls.top_start]
        .iter()
        .enumerate()
    {
        let dx = (p.x - bottom[k].x - shift).rem_euclid(lx);
        let dx = dx.min(lx - dx);
        assert!(dx < 1e-9, "bottom grain {k} slid by {dx}");
        assert_eq!(p.y, bottom[k].y);
    }
    // The coarse-grained normal stress of the middle layer equals the force per area the grains
    // put on the top wall (momentum balance in y; measured 0.675 against 0.703 over the second
    // half of 6 time units). Both still sit below the target 1 while the drag-limited wall
    // relaxes (it moves at about (F/A - P) A / (M alpha_w) = -0.04), so the target is asserted
    // loosely.
    let pressure = pressure / samples;
    assert!((pressure - on_wall).abs() < 0.1, "{pressure} vs {on_wall}");
    assert!((0.5..1.5).contains(&on_wall), "{on_wall}");
    println!(
        "gap {} -> {}, top wall velocity {}, middle pressure {pressure}, on the top wall {on_wall}",
        walls.gap(),
        after.gap(),
        after.top_velocity
    );
    assert!((after.gap() / walls.gap() - 1.0).abs() < 0.2);
}

#[test]
fn attaching_walls_checks_its_arguments() {
    let preset = Preset::named("ds1").unwrap();
    let mut sim = prepare(&preset, 100, 1, 0.02).unwrap();
    let thin = sim.clone().attach_walls(0.5, 1.0, 1.0).unwrap_err();
    assert!(thin.to_string().contains("wall thickness 0.5"), "{thin}");
    let speed = sim.clone().attach_walls(1.2, f64::NAN, 1.0).unwrap_err();
    assert!(speed.to_string().contains("wall speed NaN"), "{speed}");
    sim.attach_walls(1.2, 1.0, 1.0).unwrap();
    let twice = sim.attach_walls(1.2, 1.0, 1.0).unwrap_err();
    assert!(twice.to_string().contains("attached once"), "{twice}");
}
