//! Student's t for confidence intervals and significance, from `statrs` (its regularized
//! incomplete beta and its inverse) in place of an implementation of our own. Its nalgebra
//! feature stays off, so the graph keeps one nalgebra.
//!
//! `statrs`'s inverse CDF loses digits at very many degrees of freedom (its quantile drifts
//! from the tables' as the distribution nears the normal), so above [`NORMAL_LIMIT`] degrees of
//! freedom the quantile is the normal one with the first two terms of the Cornish-Fisher
//! expansion (Abramowitz and Stegun 26.7.5), whose truncation error falls as `dof^-3`.

use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// Degrees of freedom above which the quantile comes from the expansion about the normal.
pub const NORMAL_LIMIT: f64 = 1e4;

/// Student's t with `dof` degrees of freedom (finite, > 0), or `None`.
fn t(dof: f64) -> Option<StudentsT> {
    StudentsT::new(0.0, 1.0, dof).ok()
}

/// CDF of Student's t with `dof` degrees of freedom at `value`; NaN for a `dof` that is not
/// finite and positive.
pub fn student_t_cdf(value: f64, dof: f64) -> f64 {
    t(dof).map_or(f64::NAN, |d| d.cdf(value))
}

/// The `probability` quantile of Student's t (e.g. 0.975 for a two-sided 95% interval); NaN
/// for a `dof` that is not finite and positive.
pub fn student_t_quantile(probability: f64, dof: f64) -> f64 {
    if dof > NORMAL_LIMIT && dof.is_finite() {
        let Ok(normal) = Normal::new(0.0, 1.0) else {
            return f64::NAN;
        };
        let z = normal.inverse_cdf(probability);
        let g1 = (z.powi(3) + z) / 4.0;
        let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
        return z + g1 / dof + g2 / (dof * dof);
    }
    t(dof).map_or(f64::NAN, |d| d.inverse_cdf(probability))
}

/// The `probability` quantile of chi-squared with `dof` degrees of freedom (for the interval of
/// a variance ratio); NaN for a `dof` that is not finite and positive or a `probability`
/// outside (0, 1).
pub fn chi_squared_quantile(probability: f64, dof: f64) -> f64 {
    if !(probability > 0.0 && probability < 1.0) {
        return f64::NAN;
    }
    ChiSquared::new(dof).map_or(f64::NAN, |d| d.inverse_cdf(probability))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two degrees of freedom are the exponential distribution, `q = -2 ln(1 - p)`; eight from
    /// the tables (Abramowitz and Stegun 26.8, to their six digits); zero degrees of freedom and
    /// a probability of 1 are refused.
    #[test]
    fn chi_squared_quantiles() {
        for p in [0.025_f64, 0.5, 0.975] {
            let exact = -2.0 * (1.0 - p).ln();
            let q = chi_squared_quantile(p, 2.0);
            assert!((q - exact).abs() < 1e-9 * exact, "{p}: {q} vs {exact}");
        }
        for (p, expected) in [(0.025, 2.17973), (0.975, 17.5345)] {
            let q = chi_squared_quantile(p, 8.0);
            assert!((q - expected).abs() < 1e-5 * expected, "{p}: {q}");
        }
        assert!(chi_squared_quantile(0.5, 0.0).is_nan());
        assert!(chi_squared_quantile(1.0, 3.0).is_nan());
    }

    /// Quantiles from standard tables (Abramowitz and Stegun 26.10, to their 1e-9; the 1e6 row is
    /// the normal quantile 1.959964 plus `(z^3 + z) / (4 dof)`), across the switch to the
    /// expansion: every row to 1e-8 relative.
    #[test]
    fn t_quantiles_match_tables() {
        for (dof, expected) in [
            (1.0, 12.706_204_736),
            (2.0, 4.302_652_730),
            (10.0, 2.228_138_852),
            (30.0, 2.042_272_456),
            (1e6, 1.959_966_357),
        ] {
            let q = student_t_quantile(0.975, dof);
            assert!(
                (q - expected).abs() < 1e-8 * expected,
                "dof {dof}: {q} vs {expected}"
            );
        }
    }

    /// One degree of freedom is the Cauchy distribution, `q = tan(pi (p - 1/2))`, far into the
    /// tail too; the CDF inverts the quantile; a degree of freedom of 0 is refused. At the
    /// switch the two branches agree to the expansion's truncation, `z^7 / dof^3` in size
    /// (below 1e-9 at 1e4 degrees of freedom for z = 2.6).
    #[test]
    fn closed_forms_and_the_switch() {
        for p in [0.9, 0.999, 0.9999] {
            let exact = (core::f64::consts::PI * (p - 0.5)).tan();
            let q = student_t_quantile(p, 1.0);
            assert!((q - exact).abs() < 1e-10 * exact, "p {p}: {q} vs {exact}");
        }
        assert!((student_t_cdf(student_t_quantile(0.995, 7.0), 7.0) - 0.995).abs() < 1e-12);
        assert!(student_t_quantile(0.975, 0.0).is_nan());
        let below = t(NORMAL_LIMIT).map(|d| d.inverse_cdf(0.995)).unwrap();
        let above = student_t_quantile(0.995, NORMAL_LIMIT * (1.0 + 1e-12));
        assert!((below - above).abs() < 1e-9 * below, "{below} vs {above}");
    }
}
