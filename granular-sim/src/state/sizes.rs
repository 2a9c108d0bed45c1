//! Grain size distributions of a scene: one size, a discrete mixture, uniform in a range, or
//! log-normal with a cut-off, each by number or by solid volume; drawn reproducibly from a seed,
//! largest first (random sequential addition places the large grains while there is room).

use crate::SimError;
use crate::state::packing::Random;
use serde::{Deserialize, Serialize};

/// What the fractions of a distribution count.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Basis {
    /// Fractions of the number of grains.
    #[default]
    Number,
    /// Fractions of the solid volume.
    Volume,
}

/// The largest ratio of the largest to the smallest diameter: the neighbour search bins space
/// by the largest diameter, so a bin holds up to about the cube of the ratio small grains, and
/// the search's cost per grain grows with it.
pub const MAX_SIZE_RATIO: f64 = 4.0;

/// A grain size distribution (the `[grains]` table's `distribution` and its keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Sizes {
    /// Every grain of one `diameter`.
    One {
        /// The diameter.
        diameter: f64,
    },
    /// Classes of `diameters` in `fractions` (summing to 1), by number or volume: the class
    /// counts are the fractions of the grain count rounded down, largest class first, the
    /// smallest taking what is left.
    Mixture {
        /// The classes' diameters.
        diameters: Vec<f64>,
        /// Their fractions.
        fractions: Vec<f64>,
        /// What the fractions count (default by number).
        #[serde(default)]
        by: Basis,
        /// The material of each class, by the names of the scene's `[[material]]` tables; left
        /// out, every class is of the first.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        materials: Option<Vec<String>>,
    },
    /// Diameters uniform in `[min, max]`, by number (density flat in d) or by volume (the solid
    /// volume flat in d, so the number density goes as `d^-3`).
    Uniform {
        /// Smallest diameter.
        min: f64,
        /// Largest diameter.
        max: f64,
        /// What is uniform (default by number).
        #[serde(default)]
        by: Basis,
    },
    /// `ln d` normal about `ln median` with standard deviation `sigma`, cut to `[min, max]`; by
    /// volume the median is the volume-weighted one (the number median is
    /// `median exp(-3 sigma^2)`, Hatch and Choate).
    LogNormal {
        /// The median diameter.
        median: f64,
        /// Standard deviation of `ln d`.
        sigma: f64,
        /// Smallest diameter kept.
        min: f64,
        /// Largest diameter kept.
        max: f64,
        /// What the median weighs (default by number).
        #[serde(default)]
        by: Basis,
    },
}

impl Sizes {
    /// The presets' mixture: half `small`, half `large` by number.
    pub fn bidisperse(small: f64, large: f64) -> Self {
        Sizes::Mixture {
            diameters: vec![small, large],
            fractions: vec![0.5, 0.5],
            by: Basis::Number,
            materials: None,
        }
    }

    /// Check every key against its limit; errors name the key (`grains.KEY`), its value and
    /// the limit.
    pub fn validate(&self) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(message));
        let diameter = |key: &str, d: f64| {
            if d.is_finite() && d > 0.0 {
                Ok(())
            } else {
                invalid(format!(
                    "grains.{key} = {d}: a diameter must be positive and finite"
                ))
            }
        };
        match self {
            Sizes::One { diameter: d } => diameter("diameter", *d)?,
            Sizes::Mixture {
                diameters,
                fractions,
                materials,
                ..
            } => {
                if let Some(m) = materials
                    && m.len() != diameters.len()
                {
                    return invalid(format!(
                        "grains.materials names {} materials for {} classes: one a class",
                        m.len(),
                        diameters.len()
                    ));
                }
                if diameters.is_empty() || diameters.len() != fractions.len() {
                    return invalid(format!(
                        "grains.diameters has {} classes and grains.fractions {}: one fraction \
                         a class, at least one class",
                        diameters.len(),
                        fractions.len()
                    ));
                }
                for &d in diameters {
                    diameter("diameters", d)?;
                }
                if let Some(f) = fractions.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
                    return invalid(format!(
                        "grains.fractions holds {f}: every fraction must be positive"
                    ));
                }
                let sum: f64 = fractions.iter().sum();
                if (sum - 1.0).abs() > 1e-9 {
                    return invalid(format!(
                        "grains.fractions sum to {sum}: they must sum to 1 (within 1e-9)"
                    ));
                }
            }
            Sizes::Uniform { min, max, .. } => {
                diameter("min", *min)?;
                diameter("max", *max)?;
            }
            Sizes::LogNormal {
                median,
                sigma,
                min,
                max,
                ..
            } => {
                diameter("median", *median)?;
                diameter("min", *min)?;
                diameter("max", *max)?;
                if !(sigma.is_finite() && *sigma > 0.0 && *sigma <= 1.0) {
                    return invalid(format!(
                        "grains.sigma = {sigma}: the log-normal's width must lie in (0, 1]"
                    ));
                }
                if !(min < median && median < max) {
                    return invalid(format!(
                        "grains.median = {median} must lie between grains.min = {min} and \
                         grains.max = {max}"
                    ));
                }
                // The draws are kept by rejection: a cut that keeps almost none would not end.
                let kept = self.kept_fraction();
                if kept < MIN_KEPT {
                    return invalid(format!(
                        "grains: the log-normal cut to [{min}, {max}] keeps {kept} of its \
                         draws (by {by:?}, sigma {sigma}), fewer than {MIN_KEPT}: widen the \
                         cut or narrow sigma",
                        by = self.basis()
                    ));
                }
            }
        }
        if let Sizes::Uniform { min, max, .. } | Sizes::LogNormal { min, max, .. } = self
            && min >= max
        {
            return invalid(format!(
                "grains.min = {min} must be below grains.max = {max}"
            ));
        }
        let ratio = self.largest() / self.smallest();
        if ratio > MAX_SIZE_RATIO {
            return invalid(format!(
                "grains: the largest diameter {} is {ratio} times the smallest {}, more than \
                 the {MAX_SIZE_RATIO} the neighbour search allows",
                self.largest(),
                self.smallest()
            ));
        }
        Ok(())
    }

    /// What the fractions count.
    fn basis(&self) -> Basis {
        match self {
            Sizes::One { .. } => Basis::Number,
            Sizes::Mixture { by, .. } | Sizes::Uniform { by, .. } | Sizes::LogNormal { by, .. } => {
                *by
            }
        }
    }

    /// The fraction of a log-normal's draws its cut keeps, estimated from 10 000 draws (1 for
    /// the other distributions).
    fn kept_fraction(&self) -> f64 {
        let Sizes::LogNormal { min, max, .. } = self else {
            return 1.0;
        };
        let mut random = Random::new(SIZE_STREAM);
        let trials = 10_000;
        let kept = (0..trials)
            .filter(|_| (*min..=*max).contains(&self.log_normal_draw(&mut random)))
            .count();
        kept as f64 / trials as f64
    }

    /// One draw of the uncut log-normal (by volume, about the number median).
    fn log_normal_draw(&self, random: &mut Random) -> f64 {
        let Sizes::LogNormal {
            median, sigma, by, ..
        } = self
        else {
            return f64::NAN;
        };
        let number_median = match by {
            Basis::Number => *median,
            Basis::Volume => median * (-3.0 * sigma * sigma).exp(),
        };
        let (u, v) = (random.uniform(), random.uniform());
        let z = (-2.0 * (1.0 - u).ln()).sqrt() * (core::f64::consts::TAU * v).cos();
        number_median * (sigma * z).exp()
    }

    /// The smallest diameter a grain can have.
    pub fn smallest(&self) -> f64 {
        match self {
            Sizes::One { diameter } => *diameter,
            Sizes::Mixture { diameters, .. } => diameters.iter().copied().fold(f64::MAX, f64::min),
            Sizes::Uniform { min, .. } | Sizes::LogNormal { min, .. } => *min,
        }
    }

    /// The largest diameter a grain can have.
    pub fn largest(&self) -> f64 {
        match self {
            Sizes::One { diameter } => *diameter,
            Sizes::Mixture { diameters, .. } => diameters.iter().copied().fold(0.0, f64::max),
            Sizes::Uniform { max, .. } | Sizes::LogNormal { max, .. } => *max,
        }
    }

    /// Whether the diameters depend on the seed (the continuous distributions).
    pub fn is_random(&self) -> bool {
        matches!(self, Sizes::Uniform { .. } | Sizes::LogNormal { .. })
    }

    /// The diameters of `count` grains, largest first; drawn with `seed` for the continuous
    /// distributions (from their own stream: the packing's draws with the same seed are not
    /// shifted). Validate first: an invalid distribution gives what it gives.
    pub fn diameters(&self, count: usize, seed: u64) -> Vec<f64> {
        self.classes(count, seed)
            .into_iter()
            .map(|(d, _)| d)
            .collect()
    }

    /// [`Sizes::diameters`], each with its class: the index of its diameter in a mixture's
    /// `diameters` (0 for the other distributions).
    pub fn classes(&self, count: usize, seed: u64) -> Vec<(f64, usize)> {
        let mut random = Random::new(seed ^ SIZE_STREAM);
        let mut d: Vec<(f64, usize)> = match self {
            Sizes::One { diameter } => vec![(*diameter, 0); count],
            Sizes::Mixture {
                diameters,
                fractions,
                by,
                ..
            } => {
                // Number fractions, classes largest first (classes of one diameter in their
                // order).
                let mut classes: Vec<(f64, f64, usize)> = diameters
                    .iter()
                    .zip(fractions)
                    .enumerate()
                    .map(|(c, (&d, &f))| match by {
                        Basis::Number => (d, f, c),
                        Basis::Volume => (d, f / (d * d * d), c),
                    })
                    .collect();
                let total: f64 = classes.iter().map(|c| c.1).sum();
                classes.sort_by(|a, b| b.0.total_cmp(&a.0));
                let mut out = Vec::with_capacity(count);
                for (k, &(d, f, c)) in classes.iter().enumerate() {
                    let n = if k + 1 == classes.len() {
                        count - out.len()
                    } else {
                        (((f / total) * count as f64).floor() as usize).min(count - out.len())
                    };
                    out.extend(std::iter::repeat_n((d, c), n));
                }
                out
            }
            Sizes::Uniform { min, max, by } => (0..count)
                .map(|_| {
                    let u = random.uniform();
                    let d = match by {
                        Basis::Number => min + u * (max - min),
                        Basis::Volume => {
                            let (a, b) = (min.powi(-2), max.powi(-2));
                            (a - u * (a - b)).powf(-0.5)
                        }
                    };
                    (d, 0)
                })
                .collect(),
            Sizes::LogNormal { min, max, .. } => {
                let mut out = Vec::with_capacity(count);
                // Rejection outside [min, max]: validation refuses a cut that keeps fewer
                // than MIN_KEPT of the draws.
                while out.len() < count {
                    let d = self.log_normal_draw(&mut random);
                    if (*min..=*max).contains(&d) {
                        out.push((d, 0));
                    }
                }
                out
            }
        };
        d.sort_by(|a, b| b.0.total_cmp(&a.0));
        d
    }
}

/// The least fraction of a log-normal's draws its cut must keep.
pub const MIN_KEPT: f64 = 1e-3;

/// Mixed into the seed of the size draws, so that they do not repeat the packing's.
const SIZE_STREAM: u64 = 0x5eed_0f51_2e5d_1a3e;

#[cfg(test)]
mod tests {
    use super::*;

    /// The presets' mixture gives what the bidisperse packing always had: half large (first),
    /// half small, the odd grain small.
    #[test]
    fn the_bidisperse_mixture_is_the_presets() {
        for n in [10, 11, 300, 1001] {
            assert_eq!(
                Sizes::bidisperse(1.0, 1.2).diameters(n, 3),
                crate::state::packing::bidisperse(n, 1.0, 1.2)
            );
        }
    }

    /// By volume, a 50/50 mixture of d and 2d has 8 small grains per large one.
    #[test]
    fn a_mixture_by_volume_weighs_the_classes_by_their_volume() {
        let sizes = Sizes::Mixture {
            diameters: vec![1.0, 2.0],
            fractions: vec![0.5, 0.5],
            by: Basis::Volume,
            materials: None,
        };
        let d = sizes.diameters(900, 1);
        assert_eq!(d.iter().filter(|&&x| x == 2.0).count(), 100);
        assert_eq!(d.len(), 900);
    }

    /// The continuous distributions' means against their closed forms, within five standard
    /// errors of 20 000 draws: uniform by number, mean d = (a + b)/2; uniform by volume (number
    /// density `c d^-3` on [a, b]), mean d = `c (1/a - 1/b)`; log-normal cut far out (at
    /// 13 sigma), mean ln d = ln median by number and `ln median - 3 sigma^2` by volume.
    #[test]
    fn continuous_draws_follow_their_distributions() {
        let n = 20_000;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let error = |v: &[f64]| {
            let m = mean(v);
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
                / (v.len() as f64).sqrt()
        };
        let check = |what: &str, v: &[f64], expected: f64| {
            let (m, e) = (mean(v), error(v));
            println!("{what}: {m:.5} +- {e:.5}, expected {expected:.5}");
            assert!(
                (m - expected).abs() < 5.0 * e,
                "{what}: {m} +- {e} against {expected}"
            );
        };
        let (a, b) = (1.0, 2.0);
        let uniform = Sizes::Uniform {
            min: a,
            max: b,
            by: Basis::Number,
        }
        .diameters(n, 5);
        check("uniform by number, mean d", &uniform, 0.5 * (a + b));
        // By volume the number density is c d^-3 with c = 2 / (a^-2 - b^-2): mean d =
        // c (1/a - 1/b).
        let by_volume = Sizes::Uniform {
            min: a,
            max: b,
            by: Basis::Volume,
        }
        .diameters(n, 5);
        let c = 2.0 / (a.powi(-2) - b.powi(-2));
        check(
            "uniform by volume, mean d",
            &by_volume,
            c * (1.0 / a - 1.0 / b),
        );
        let (median, sigma) = (1.0, 0.1);
        let wide = |by| Sizes::LogNormal {
            median,
            sigma,
            min: 0.26,
            max: 3.9,
            by,
        };
        let logs: Vec<f64> = wide(Basis::Number)
            .diameters(n, 7)
            .iter()
            .map(|d| d.ln())
            .collect();
        check("log-normal by number, mean ln d", &logs, median.ln());
        let logs: Vec<f64> = wide(Basis::Volume)
            .diameters(n, 7)
            .iter()
            .map(|d| d.ln())
            .collect();
        check(
            "log-normal by volume, mean ln d",
            &logs,
            -3.0 * sigma * sigma,
        );
        for d in wide(Basis::Number).diameters(n, 7) {
            assert!((0.26..=3.9).contains(&d));
        }
    }

    /// Refusals name the key, the value and the limit.
    #[test]
    fn invalid_distributions_are_refused_by_key() {
        let refused = |s: Sizes, words: &[&str]| {
            let e = s.validate().unwrap_err().to_string();
            for w in words {
                assert!(e.contains(w), "{e:?} lacks {w:?}");
            }
        };
        refused(Sizes::One { diameter: -1.0 }, &["grains.diameter", "-1"]);
        refused(
            Sizes::Mixture {
                diameters: vec![1.0, 1.2],
                fractions: vec![0.5, 0.6],
                by: Basis::Number,
                materials: None,
            },
            &["grains.fractions", "1.1", "sum to 1"],
        );
        refused(
            Sizes::Mixture {
                diameters: vec![1.0],
                fractions: vec![0.5, 0.5],
                by: Basis::Number,
                materials: None,
            },
            &["grains.diameters", "1 classes", "grains.fractions 2"],
        );
        refused(
            Sizes::Uniform {
                min: 1.0,
                max: 5.0,
                by: Basis::Number,
            },
            &["5 times", "4"],
        );
        refused(
            Sizes::Uniform {
                min: 2.0,
                max: 1.0,
                by: Basis::Number,
            },
            &["grains.min = 2"],
        );
        refused(
            Sizes::LogNormal {
                median: 1.0,
                sigma: 0.0,
                min: 0.5,
                max: 1.5,
                by: Basis::Number,
            },
            &["grains.sigma = 0"],
        );
        refused(
            Sizes::LogNormal {
                median: 2.0,
                sigma: 0.1,
                min: 0.5,
                max: 1.5,
                by: Basis::Number,
            },
            &["grains.median = 2"],
        );
        // By volume with sigma 1 the number median is e^-3 of the median: the cut about the
        // median keeps almost nothing.
        refused(
            Sizes::LogNormal {
                median: 1.0,
                sigma: 1.0,
                min: 0.99,
                max: 1.01,
                by: Basis::Volume,
            },
            &["keeps 0", "fewer than 0.001"],
        );
        assert!(Sizes::bidisperse(1.0, 1.2).validate().is_ok());
    }
}
