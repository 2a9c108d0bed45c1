//! Forces and torques against LAMMPS itself: `pair gran/hertz/history` and
//! `gran/hooke/history` (LAMMPS 29 Sep 2021 update 2, Debian's `lammps`) on six overlapping
//! pairs, at step 0 (empty history: the tangential force is the dashpot alone, zeroed by
//! LAMMPS's rule when it exceeds the Coulomb limit with no spring) and at step 1 of
//! `fix nve/sphere` (the history holds one increment `v_t dt`; pair 6 slides, so the Coulomb
//! rescaling of the spring is exercised). Golden file: tests/data/lammps_forces.txt, regenerated
//! by verification/lammps/golden_forces.sh.

use granular_core::{
    Body, ContactKinematics, ContactLaw, DampingModel, LammpsParameters, NormalModel,
    TangentialModel, Vector,
};

struct Atom {
    body: Body,
    force: Vector,
    torque: Vector,
}

/// LAMMPS's time step in the golden run.
const DT: f64 = 1e-4;

/// One atom of the dump. At step 1 LAMMPS computed the force with the half-step velocities
/// `v - (dt/2) F / m` and `w - (dt/2) T / (0.4 m r^2)` before its final kick, so those are
/// reconstructed.
fn parse(line: &str, step: u32) -> Atom {
    let v: Vec<f64> = line
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let (d, rho) = (v[1], v[2]);
    let mass = rho * std::f64::consts::PI * d * d * d / 6.0;
    let (force, torque) = (
        Vector::new(v[12], v[13], v[14]),
        Vector::new(v[15], v[16], v[17]),
    );
    let back = if step == 1 { 0.5 * DT } else { 0.0 };
    let inertia = 0.4 * mass * 0.25 * d * d;
    let body = Body::sphere(Vector::new(v[3], v[4], v[5]), 0.5 * d, mass)
        .unwrap()
        .with_velocity(Vector::new(v[6], v[7], v[8]) - force * (back / mass))
        .with_angular_velocity(Vector::new(v[9], v[10], v[11]) - torque * (back / inertia));
    Atom {
        body,
        force,
        torque,
    }
}

/// Largest difference, relative to the largest force (torque) of the pair.
fn compare<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    pair: &[Atom],
    step: u32,
) -> (f64, f64) {
    let (i, j) = (&pair[0], &pair[1]);
    let mut k = ContactKinematics::between(&i.body, &j.body, DT).unwrap();
    if step == 0 {
        k.tangential_increment = Vector::zeros(); // LAMMPS does not update the history in setup
    }
    let out = law.evaluate(&k, &mut T::History::default());
    let force_scale = i.force.norm().max(1e-300);
    let torque_scale = i.torque.norm().max(j.torque.norm()).max(force_scale * 1e-3);
    let force = (out.force - i.force)
        .norm()
        .max((-out.force - j.force).norm())
        / force_scale;
    let torque = (out.torque_i - i.torque)
        .norm()
        .max((out.torque_j - j.torque).norm())
        / torque_scale;
    (force, torque)
}

/// Agreement to 1e-14 relative: LAMMPS prints 17 digits and both codes do the same few dozen
/// floating-point operations in a different order (measured: at most 7e-16, step 1 included).
#[test]
fn forces_and_torques_match_lammps() {
    let text = include_str!("../data/lammps_forces.txt");
    let mut blocks: Vec<(Vec<f64>, bool, u32, Vec<Atom>)> = Vec::new();
    let mut style = (Vec::new(), false);
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        if let Some(rest) = line.strip_prefix("style ") {
            let fields: Vec<&str> = rest.split_whitespace().collect();
            style = (
                fields[1..].iter().map(|t| t.parse().unwrap()).collect(),
                fields[0] == "gran/hertz/history",
            );
        } else if let Some(step) = line.strip_prefix("step ") {
            blocks.push((
                style.0.clone(),
                style.1,
                step.trim().parse().unwrap(),
                Vec::new(),
            ));
        } else {
            let block = blocks.last_mut().unwrap();
            block.3.push(parse(line, block.2));
        }
    }
    assert_eq!(blocks.len(), 6);
    let mut torques_seen = 0;
    for (p, hertz, step, atoms) in &blocks {
        let parameters = LammpsParameters::new(p[0], p[1], p[2], p[3], p[4]).unwrap();
        assert_eq!(atoms.len(), 12);
        for pair in atoms.chunks(2) {
            let (force, torque) = if *hertz {
                compare(parameters.hertz_history().unwrap(), pair, *step)
            } else {
                compare(parameters.hooke_history().unwrap(), pair, *step)
            };
            torques_seen += usize::from(pair[0].torque.norm() > 0.0);
            println!(
                "hertz {hertz} gamma_t {} step {step}: force {force:.2e} torque {torque:.2e}",
                p[3]
            );
            assert!(
                force < 1e-14 && torque < 1e-14,
                "force {force:e}, torque {torque:e}"
            );
        }
    }
    // The file exercises both LAMMPS's zeroing rule (the six DS1-like pairs at step 0, whose
    // dashpot alone exceeds the Coulomb limit with no spring) and non-zero tangential forces.
    assert_eq!(torques_seen, 30);
}
