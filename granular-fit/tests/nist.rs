//! Certification on the 27 NIST StRD nonlinear regression problems, from both starts, beside
//! the MINPACK port on crates.io and argmin's Gauss-Newton (the crate README has the table).

mod common;

/// Named exceptions, each measured:
/// - BoxBOD from start 1 (b2 = 1): the first step takes b2 to ~111, where exp(-b2 x) is 0 to
///   double precision for every x >= 1, so the b2 column of the Jacobian vanishes: a plateau,
///   not the minimum. The MINPACK port stops there too (0 digits for both).
/// - Lanczos1, standard errors and RSS only: its data are exact to 13 digits, the certified RSS is
///   1.4e-25, below what double-precision residuals resolve; the parameters agree to 10.6 digits.
fn exception(name: &str, start: usize, quantity: &str) -> bool {
    (name == "BoxBOD" && start == 0) || (name == "Lanczos1" && quantity != "parameters")
}

/// At least 6 significant digits of the certified parameters, standard errors and residual sum
/// of squares on every problem from both starts, but the exceptions above; and wherever the
/// MINPACK port reaches 6 digits, so do we.
#[test]
fn nist_strd_certified_values_to_six_digits() {
    let dir = common::nist_dir();
    let mut failures = Vec::new();
    let (mut worst, mut gauss_newton_failures) = ([11.0_f64; 2], Vec::new());
    for problem in common::problems(&dir) {
        let name = problem.model.0;
        for (start, worst) in worst.iter_mut().enumerate() {
            let ours = problem.certify(start).unwrap();
            let port = common::minpack(&problem, start);
            let gn = common::gauss_newton(&problem, start);
            for (quantity, digits) in [
                ("parameters", ours.parameter_digits),
                ("errors", ours.error_digits),
                ("RSS", ours.rss_digits),
            ] {
                if digits < 6.0 && !exception(name, start, quantity) {
                    failures.push(format!(
                        "{name} start {}: {quantity} {digits:.1} digits",
                        start + 1
                    ));
                }
            }
            if !exception(name, start, "parameters") {
                *worst = worst.min(ours.parameter_digits);
            }
            if port.parameter_digits >= 6.0 && ours.parameter_digits < 6.0 {
                failures.push(format!(
                    "{name} start {}: the MINPACK port has {:.1} digits, we {:.1}",
                    start + 1,
                    port.parameter_digits,
                    ours.parameter_digits
                ));
            }
            if gn.parameter_digits < 6.0 && ours.parameter_digits >= 6.0 {
                gauss_newton_failures.push(format!("{name}/{}", start + 1));
            }
        }
    }
    println!(
        "worst parameter digits: start 1 {:.1}, start 2 {:.1}",
        worst[0], worst[1]
    );
    println!(
        "Gauss-Newton below 6 digits where Levenberg-Marquardt succeeds: {}",
        gauss_newton_failures.join(" ")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
