//! `dt = 0`, the pass in which no time passes (LAMMPS's setup pass): the held spring gives its
//! force and is not advanced; below the Coulomb limit the history comes back unchanged, above it
//! the spring is truncated exactly as in a step. A negative dt is an error naming it.

use granular_capi::{GRANULAR_HOOKE, GRANULAR_INVALID_STATE, GranularBody, evaluate, law};

fn pair(tangential_speed: f64) -> (GranularBody, GranularBody) {
    let i = GranularBody {
        position: [0.0, 0.0, 0.0],
        velocity: [0.0, tangential_speed, 0.0],
        angular_velocity: [0.0; 3],
        radius: 0.5,
        mass: 1.0,
    };
    let j = GranularBody {
        position: [0.99, 0.0, 0.0],
        ..i
    };
    (
        i,
        GranularBody {
            velocity: [0.0; 3],
            ..j
        },
    )
}

#[test]
fn held_spring_gives_its_force_and_is_not_advanced() {
    let (kn, kt, gamma_t) = (1.0e5, 2.0e4, 10.0);
    let law = law(GRANULAR_HOOKE, kn, kt, 50.0, gamma_t, 0.5, true).unwrap();
    let (i, j) = pair(0.01);
    let held = [0.0, 1.0e-5, 0.0, 1.0];
    let mut history = held;
    let out = evaluate(&law, &i, &j, 0.0, &mut history).unwrap();
    assert_eq!(history, held, "no time passed: the spring is not advanced");
    // Hooke: F_t = -(k_t xi + m_eff gamma_t v_t), m_eff = 1/2; the normal overlap is 0.01.
    let expected = -(kt * held[1] + 0.5 * gamma_t * 0.01);
    assert!((out.force[1] - expected).abs() < 1e-12 * expected.abs());
    assert!((out.normal_force - kn * 0.01).abs() < 1e-6);
    // A step of dt does advance it by v_t dt (to rounding).
    let mut stepped = held;
    evaluate(&law, &i, &j, 1e-4, &mut stepped).unwrap();
    assert!((stepped[1] - (held[1] + 0.01 * 1e-4)).abs() < 1e-18);
}

#[test]
fn coulomb_limit_truncates_in_the_setup_pass() {
    let law = law(GRANULAR_HOOKE, 1.0e5, 2.0e4, 0.0, 0.0, 0.5, true).unwrap();
    let (i, j) = pair(0.0);
    // Spring force 2e4 * 0.1 = 2000 > mu F_n = 0.5 * 1e5 * 0.01 = 500: truncated to mu F_n.
    let mut history = [0.0, 1.0e-1, 0.0, 1.0];
    let out = evaluate(&law, &i, &j, 0.0, &mut history).unwrap();
    let limit = 0.5 * out.normal_force;
    assert!((out.force[1].abs() - limit).abs() < 1e-12 * limit);
    assert!((history[1] - limit / 2.0e4).abs() < 1e-15);
    assert!(out.ledger.coulomb_sliding > 0.0);
}

#[test]
fn negative_step_is_an_error() {
    let law = law(GRANULAR_HOOKE, 1.0e5, 2.0e4, 0.0, 0.0, 0.5, true).unwrap();
    let (i, j) = pair(0.0);
    let mut history = [0.0; 4];
    let (code, message) = evaluate(&law, &i, &j, -1e-4, &mut history).unwrap_err();
    assert_eq!(code, GRANULAR_INVALID_STATE);
    assert!(message.contains("dt"), "{message}");
}
