//! Fuzzing the C ABI's Rust side with what a caller could pass: random laws and bodies, NaN,
//! infinities, signs, subnormals and huge values among them. Asserted: no panic; a refusal
//! carries a status code and a message; an accepted contact gives finite forces, torques and
//! history.

use granular_capi::{
    GRANULAR_INVALID_PARAMETER, GRANULAR_INVALID_STATE, GranularBody, HISTORY_DOUBLES, evaluate,
    law,
};
use proptest::prelude::*;
use proptest::test_runner::Config;

const SEED: u64 = 0xca61;

/// The fuzzing's configuration: `cases` cases from a fixed seed, so that a CI run is the
/// same run every time (set `GRANULAR_FUZZ_SEED` to explore other cases).
fn config(cases: u32) -> Config {
    let seed = std::env::var("GRANULAR_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(-1.0),
            Just(5e-324),
            Just(1e300),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::NAN),
        ],
        1 => -2.0..2.0f64,
    ]
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![8 => 1e-3..10.0f64, 1 => number()]
}

fn vector() -> impl Strategy<Value = [f64; 3]> {
    [number(), number(), number()]
}

fn body() -> impl Strategy<Value = GranularBody> {
    (
        vector(),
        vector(),
        vector(),
        positive(),
        prop_oneof![6 => 1e-3..10.0f64, 1 => Just(f64::INFINITY), 1 => number()],
    )
        .prop_map(
            |(position, velocity, angular_velocity, radius, mass)| GranularBody {
                position,
                velocity,
                angular_velocity,
                radius,
                mass,
            },
        )
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

proptest! {
    #![proptest_config(config(4000))]

    /// 4000 random laws and contacts.
    #[test]
    fn random_contacts_give_finite_forces_or_a_refusal(
        normal in 0i32..3,
        kn in positive(), kt in positive(), gamma_n in positive(), gamma_t in positive(),
        xmu in positive(), clamp in any::<bool>(),
        i in body(), j in body(), near in any::<bool>(),
        dt in prop_oneof![4 => 1e-6..1e-2f64, 1 => number()],
        history in (vector(), positive()),
    ) {
        let built = law(normal, kn, kt, gamma_n, gamma_t, xmu, clamp);
        let law = match built {
            Ok(law) => law,
            Err((code, message)) => {
                prop_assert_eq!(code, GRANULAR_INVALID_PARAMETER);
                prop_assert!(!message.is_empty());
                return Ok(());
            }
        };
        // Half the cases in touch: j placed just inside contact range of i.
        let mut j = j;
        if near && finite(&i.position) && i.radius.is_finite() && j.radius.is_finite() {
            let reach = 0.99 * (i.radius + j.radius);
            j.position = [i.position[0] + reach, i.position[1], i.position[2]];
        }
        let mut h: [f64; HISTORY_DOUBLES] = [history.0[0], history.0[1], history.0[2], history.1];
        match evaluate(&law, &i, &j, dt, &mut h) {
            Ok(out) => {
                prop_assert!(finite(&out.force) && finite(&out.torque_i) && finite(&out.torque_j));
                prop_assert!(out.normal_force.is_finite() && out.released.is_finite());
                prop_assert!(finite(&h));
            }
            Err((code, message)) => {
                prop_assert!(code == GRANULAR_INVALID_STATE || code == GRANULAR_INVALID_PARAMETER);
                prop_assert!(!message.is_empty());
            }
        }
    }
}

/// Two bodies of infinite mass (two wall grains) are refused: their effective mass would be
/// infinite.
#[test]
fn two_bodies_of_infinite_mass_are_refused() {
    let law = law(1, 1e5, 2e4, 10.0, 5.0, 0.5, true).unwrap();
    let i = GranularBody {
        position: [0.0; 3],
        velocity: [0.1, 0.0, 0.0],
        angular_velocity: [0.0; 3],
        radius: 0.5,
        mass: f64::INFINITY,
    };
    let j = GranularBody {
        position: [0.99, 0.0, 0.0],
        velocity: [0.0; 3],
        ..i
    };
    let (code, message) = evaluate(&law, &i, &j, 1e-4, &mut [0.0; HISTORY_DOUBLES]).unwrap_err();
    assert_eq!(code, GRANULAR_INVALID_STATE);
    assert!(
        message.contains("both bodies have infinite mass"),
        "{message}"
    );
}
