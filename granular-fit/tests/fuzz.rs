//! Fuzzing the fits with data a user's CSV could hold: any length, repeated x, signs, zeros,
//! huge and tiny values, NaN and infinities. Asserted for every model and loss: no panic; an
//! answer has at least one degree of freedom and finite values; otherwise an error with a
//! message.

use granular_fit::models::{Eq10, Eq11, MuJop, MuLinear, Power, Power2, StartingValues};
use granular_fit::{FitError, FitReport, Loss, Model, fit_auto};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases from a fixed seed, so that a CI run is the same run every time (set
/// `GRANULAR_FUZZ_SEED` to explore others).
fn config(cases: u32) -> Config {
    let seed = std::env::var("GRANULAR_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0xf17);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => prop_oneof![
            Just(0.0),
            Just(-1.0),
            Just(1e300),
            Just(1e-300),
            Just(5e-324),
            Just(f64::NAN),
            Just(f64::INFINITY),
        ],
        3 => 1e-3..2.0f64,
        1 => -2.0..2.0f64,
    ]
}

fn check<M: Model + StartingValues + Clone>(
    model: M,
    x: &[f64],
    y: &[f64],
    loss: Loss,
) -> Result<(), TestCaseError> {
    let result: Result<FitReport, FitError> = fit_auto(model, x, y, loss);
    match result {
        Ok(report) => {
            prop_assert!(report.degrees_of_freedom >= 1, "{report:?}");
            prop_assert!(report.values().iter().all(|v| v.is_finite()), "{report:?}");
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(300))]

    /// 300 random data sets, each through the six models under the three losses: 5,400 fits.
    #[test]
    fn random_data_give_a_fit_with_a_degree_of_freedom_or_an_error(
        rows in proptest::collection::vec((number(), number()), 0..12),
    ) {
        let (x, y): (Vec<f64>, Vec<f64>) = rows.into_iter().unzip();
        for loss in [Loss::Squares, Loss::Huber, Loss::Cauchy] {
            check(Eq10, &x, &y, loss)?;
            check(Eq11, &x, &y, loss)?;
            check(MuLinear, &x, &y, loss)?;
            check(MuJop, &x, &y, loss)?;
            check(Power { log_space: true }, &x, &y, loss)?;
            check(Power2 { smoothness: 0.0 }, &x, &y, loss)?;
        }
    }
}

/// The case users found: three points for a three-parameter model left no degree of freedom
/// and gave NaN errors; it is refused.
#[test]
fn as_many_points_as_parameters_are_refused() {
    let (x, y) = ([0.01, 0.1, 1.0], [0.3, 0.4, 0.6]);
    for error in [
        fit_auto(MuJop, &x, &y, Loss::Squares).unwrap_err(),
        fit_auto(Eq11, &x, &y, Loss::Squares).unwrap_err(),
    ] {
        assert_eq!(
            error,
            FitError::TooFewPoints {
                points: 3,
                parameters: 3
            }
        );
    }
}
