//! The models of the paper: coverage of the intervals, scale covariance, robust losses, the
//! two-regime power law, and every bad input as an error.

use granular_fit::models::{Eq10, Eq11, MuJop, MuLinear, Power, Power2, StartingValues};
use granular_fit::{FitError, FitOptions, Loss, Model, StopReason, fit};
use proptest::prelude::*;

/// A small deterministic generator (xorshift64*) with Box-Muller normals.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * self.uniform()).cos()
    }
}

fn synthetic<M: Model>(
    model: &M,
    truth: &[f64],
    x: &[f64],
    sigma: f64,
    noise: &mut Noise,
) -> Vec<f64> {
    x.iter()
        .map(|&t| model.evaluate(&[t], truth) + sigma * noise.normal())
        .collect()
}

fn auto_fit<M: Model + StartingValues + Clone>(
    model: M,
    x: &[f64],
    y: &[f64],
) -> Result<granular_fit::FitReport, FitError> {
    let start = model.start(x, y)?;
    fit(
        model,
        x.to_vec(),
        1,
        y.to_vec(),
        &start,
        FitOptions::default(),
    )
}

/// Over 400 synthetic data sets (50 points, Gaussian noise, random true parameters), the true
/// values fall inside the 95% intervals in 95% of fits: the binomial standard error of the
/// fraction is sqrt(0.95 0.05 / 400) = 0.011, tolerance three of them (0.033).
#[test]
fn intervals_cover_the_truth_95_percent_of_the_time() {
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let t: Vec<f64> = (1..=50).map(|i| 0.2 * i as f64).collect();
    let trials = 400;
    let (mut eq10_hits, mut eq11_hits) = ([0usize; 2], [0usize; 3]);
    for _ in 0..trials {
        let truth10 = [0.02 + 0.08 * noise.uniform(), 1.0 + 3.0 * noise.uniform()];
        let y = synthetic(&Eq10, &truth10, &t, 0.004, &mut noise);
        let report = auto_fit(Eq10, &t, &y).unwrap();
        for (hit, (p, truth)) in eq10_hits
            .iter_mut()
            .zip(report.parameters.iter().zip(truth10))
        {
            *hit += usize::from(p.lower <= truth && truth <= p.upper);
        }
        let truth11 = [
            0.1 + 0.2 * noise.uniform(),
            0.4 + 0.3 * noise.uniform(),
            0.5 + 2.0 * noise.uniform(),
        ];
        let y = synthetic(&Eq11, &truth11, &t, 0.01, &mut noise);
        let report = auto_fit(Eq11, &t, &y).unwrap();
        for (hit, (p, truth)) in eq11_hits
            .iter_mut()
            .zip(report.parameters.iter().zip(truth11))
        {
            *hit += usize::from(p.lower <= truth && truth <= p.upper);
        }
    }
    let coverage: Vec<f64> = eq10_hits
        .iter()
        .chain(&eq11_hits)
        .map(|&h| h as f64 / trials as f64)
        .collect();
    println!("coverage (beta*, t*; a*, b*, t*): {coverage:?}");
    for c in coverage {
        assert!((c - 0.95).abs() < 0.033, "coverage {c}");
    }
}

proptest! {
    /// Rescaling t by lambda rescales t* by lambda and changes nothing else (relative 1e-6:
    /// both fits converge to 1e-10 of their own optimum; the scaling is exact in the model).
    #[test]
    fn rescaling_time_rescales_t_star_only(lambda in 0.01..100.0f64, seed in 1u64..u64::MAX) {
        let mut noise = Noise(seed);
        let t: Vec<f64> = (0..40).map(|i| 0.25 * i as f64).collect();
        let y = synthetic(&Eq11, &[0.2, 0.55, 1.5], &t, 0.01, &mut noise);
        let base = auto_fit(Eq11, &t, &y).unwrap().values();
        let scaled_t: Vec<f64> = t.iter().map(|v| v * lambda).collect();
        let scaled = auto_fit(Eq11, &scaled_t, &y).unwrap().values();
        prop_assert!((scaled[0] / base[0] - 1.0).abs() < 1e-6);
        prop_assert!((scaled[1] / base[1] - 1.0).abs() < 1e-6);
        prop_assert!((scaled[2] / (lambda * base[2]) - 1.0).abs() < 1e-6);
    }
}

/// Eq. 11 at t = 0 is valid and equals a*; its analytic rate matches a central difference.
#[test]
fn eq11_at_zero_and_its_rate() {
    assert_eq!(Eq11::value(0.0, 0.2, 0.5, 3.0), 0.2);
    for t in [0.1, 1.0, 10.0] {
        let h = 1e-6;
        let numeric =
            (Eq11::value(t + h, 0.2, 0.5, 3.0) - Eq11::value(t - h, 0.2, 0.5, 3.0)) / (2.0 * h);
        assert!((numeric / Eq11::rate(t, 0.2, 0.5, 3.0) - 1.0).abs() < 1e-8);
    }
    let t: Vec<f64> = (0..30).map(|i| 0.5 * i as f64).collect();
    let y: Vec<f64> = t.iter().map(|&v| Eq11::value(v, 0.2, 0.5, 3.0)).collect();
    let report = auto_fit(Eq11, &t, &y).unwrap();
    assert!(
        (report.values()[2] - 3.0).abs() < 1e-8,
        "{:?}",
        report.values()
    );
}

/// A Huber fit ignores gross outliers that pull least squares away.
#[test]
fn robust_losses_resist_outliers() {
    let mut noise = Noise(7);
    let i: Vec<f64> = (1..=40).map(|k| 0.01 * k as f64).collect();
    let mut y = synthetic(&MuLinear, &[0.3, 0.8], &i, 0.002, &mut noise);
    for k in [5, 17, 30] {
        y[k] += 0.2;
    }
    let start = MuLinear.start(&i, &y).unwrap();
    let squares = fit(
        MuLinear,
        i.clone(),
        1,
        y.clone(),
        &start,
        FitOptions::default(),
    )
    .unwrap();
    for loss in [Loss::Huber, Loss::Cauchy] {
        let robust = fit(
            MuLinear,
            i.clone(),
            1,
            y.clone(),
            &start,
            FitOptions {
                loss,
                ..FitOptions::default()
            },
        )
        .unwrap();
        let (rb, sb) = (robust.values()[1], squares.values()[1]);
        println!("{loss:?}: slope {rb} (least squares {sb}, truth 0.8)");
        assert!(
            (rb - 0.8).abs() < 0.5 * (sb - 0.8).abs(),
            "{loss:?} slope {rb}, least squares {sb}"
        );
    }
}

/// Z phi / I-like data with slopes -1 and -2 and a break at 0.1: the two-regime fit finds them
/// (noise 2% in y: tolerance on the slopes three standard errors).
#[test]
fn two_regime_power_law_finds_both_slopes() {
    let mut noise = Noise(11);
    let x: Vec<f64> = (0..30)
        .map(|k| 10f64.powf(-3.0 + 3.0 * k as f64 / 29.0))
        .collect();
    for smoothness in [0.0, 0.3] {
        let model = Power2 { smoothness };
        let truth = [30.0, -1.0, -2.0, 0.1];
        let y: Vec<f64> = x
            .iter()
            .map(|&v| model.evaluate(&[v], &truth) * (1.0 + 0.02 * noise.normal()))
            .collect();
        let report = auto_fit(model, &x, &y).unwrap();
        for (p, t) in report.parameters.iter().zip(truth).skip(1) {
            println!(
                "w {smoothness}: {} = {} +- {}",
                p.name, p.value, p.standard_error
            );
            assert!(
                (p.value - t).abs() < 3.0 * p.standard_error + 1e-3 * t.abs(),
                "{}: {} vs {t}",
                p.name,
                p.value
            );
        }
    }
    // The single power law, in log space and directly, both recover c and p.
    let y: Vec<f64> = x
        .iter()
        .map(|&v| 2.0 * v.powf(-1.5) * (1.0 + 0.01 * noise.normal()))
        .collect();
    for log_space in [true, false] {
        let report = auto_fit(Power { log_space }, &x, &y).unwrap();
        assert!(
            (report.values()[1] + 1.5).abs() < 0.01,
            "{:?}",
            report.values()
        );
    }
}

/// Jop et al.'s law keeps I_0 > 0 from any start.
#[test]
fn jop_law_keeps_i0_positive() {
    let i: Vec<f64> = (0..25)
        .map(|k| 10f64.powf(-3.0 + 3.0 * k as f64 / 24.0))
        .collect();
    let y: Vec<f64> = i
        .iter()
        .map(|&v| MuJop.evaluate(&[v], &[0.38, 0.64, 0.28]))
        .collect();
    let report = fit(
        MuJop,
        i.clone(),
        1,
        y.clone(),
        &[0.1, 1.0, 50.0],
        FitOptions::default(),
    )
    .unwrap();
    assert!(
        (report.values()[2] - 0.28).abs() < 1e-8,
        "{:?}",
        report.values()
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let t = vec![1.0, 2.0, 3.0];
    let err = |r: Result<granular_fit::FitReport, FitError>| r.unwrap_err().to_string();
    assert_eq!(
        err(fit(
            Eq11,
            vec![1.0, 2.0],
            1,
            vec![0.1, 0.2],
            &[0.1, 0.2, 1.0],
            FitOptions::default()
        )),
        "2 data points leave no degree of freedom for 3 parameters (the errors need more points than parameters)"
    );
    assert_eq!(
        err(fit(
            Eq11,
            t.clone(),
            1,
            vec![0.1, f64::NAN, 0.3],
            &[0.1, 0.2, 1.0],
            FitOptions::default()
        )),
        "y[1] = NaN is not finite"
    );
    assert_eq!(
        err(fit(
            Eq11,
            t.clone(),
            1,
            vec![0.1, 0.2],
            &[0.1, 0.2, 1.0],
            FitOptions::default()
        )),
        "x has 3 values but y has 2"
    );
    assert!(
        err(fit(
            Eq11,
            vec![1.0, 2.0, 3.0, 4.0],
            1,
            vec![0.5; 4],
            &[0.1, 0.2, 1.0],
            FitOptions::default()
        ))
        .contains("all 4 y values equal 0.5")
    );
    assert!(
        err(fit(
            Power { log_space: true },
            t.clone(),
            1,
            vec![1.0, -2.0, 3.0],
            &[1.0, 1.0],
            FitOptions::default()
        ))
        .contains("y[1] = -2")
    );
    assert_eq!(
        err(fit(
            Eq11,
            t.clone(),
            1,
            vec![0.1, 0.2, 0.3],
            &[0.1, 0.2],
            FitOptions::default()
        )),
        "2 starting values for a model of 3 parameters"
    );
    // All t equal: a*, b*, t* cannot be told apart.
    let message = err(fit(
        Eq11,
        vec![2.0; 6],
        1,
        vec![0.3, 0.31, 0.29, 0.3, 0.32, 0.28],
        &[0.1, 0.5, 1.0],
        FitOptions::default(),
    ));
    assert!(
        message.contains("singular Jacobian") && message.contains("t_star"),
        "{message}"
    );
}

/// No convergence within the budget: the best point so far, with the reason, not an error.
#[test]
fn exhausted_budget_returns_the_best_point_and_says_so() {
    let t: Vec<f64> = (1..=30).map(|i| 0.3 * i as f64).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&v| Eq11::value(v, 0.2, 0.5, 3.0) + 1e-3 * (v * 7.0).sin())
        .collect();
    let report = fit(
        Eq11,
        t,
        1,
        y,
        &[0.0, 2.0, 100.0],
        FitOptions {
            max_evaluations: 3,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(report.stop, StopReason::MaxEvaluations);
    assert!(report.evaluations <= 4);
}
