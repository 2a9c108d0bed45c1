//! The size and parameter series of the paper-scale reproduction: a preset's sweep at another
//! number of grains, or with one parameter of its material changed (the normal damping
//! `gamma_n`, with `gamma_t` kept at half of it as in the presets, or the grain friction
//! `mu_p`), each judged on the findings one sweep can show (2 to 5), so that a finding the
//! paper's size does not reproduce can be traced to the size, the damping or the friction.

use crate::Error;
use crate::findings::{Exponent, f2, f3, f4, f5};
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::{Preset, PresetName};
use serde::Serialize;

/// One sweep of a series: `base`'s grains and material at `particles` grains, with `gamma_n`
/// (and `gamma_t = gamma_n / 2`) or `mu_p` replaced where given; the plan's sweep otherwise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesSweep {
    /// The preset it is made from.
    pub base: PresetName,
    /// Grains.
    pub particles: usize,
    /// `gamma_n` in place of the preset's (`gamma_t` then half of it).
    pub gamma_n: Option<f64>,
    /// `mu_p` in place of the preset's.
    pub mu_p: Option<f64>,
    /// Between rough walls with layers this thick, each point its own preparation, measured in
    /// the middle 30% of the gap ([`granular_sim::protocol::walls_sweep`]); Lees-Edwards
    /// where `None` (not written then).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walls: Option<f64>,
}

impl SeriesSweep {
    /// `base` at `particles` grains, its material unchanged.
    pub fn size(base: PresetName, particles: usize) -> Self {
        Self {
            base,
            particles,
            gamma_n: None,
            mu_p: None,
            walls: None,
        }
    }

    /// A name for files and tables: `ds1-n2000`, `ds1-n500-gamma_n1000`, `ds1-n500-mu_p0.6`,
    /// `ds1-n10000-walls`.
    pub fn label(&self) -> String {
        let mut label = format!("{}-n{}", self.base, self.particles);
        if let Some(g) = self.gamma_n {
            label += &format!("-gamma_n{g}");
        }
        if let Some(m) = self.mu_p {
            label += &format!("-mu_p{m}");
        }
        if self.walls.is_some() {
            label += "-walls";
        }
        label
    }

    /// The grains and material it runs: the base preset with the parameters replaced (then no
    /// longer a named preset).
    pub fn preset(&self) -> Result<Preset, Error> {
        let mut preset = Preset::new(self.base)?;
        if let Some(g) = self.gamma_n {
            preset.law.damping_parameter = g;
            preset.law.gamma_t = g / 2.0;
            preset.name = None;
        }
        if let Some(m) = self.mu_p {
            preset.law.friction = m;
            preset.name = None;
        }
        if let Some(thickness) = self.walls {
            preset.wall_thickness = thickness;
        }
        Ok(preset)
    }
}

/// The paper-scale plan's series: the three presets at 500 and 2000 grains (the quick plan's
/// size and four times it; the plan's own sweeps are the third size); DS1 at 500 grains with
/// `gamma_n` 500, 1000 and 4000 (DS1's is 2000, DS2's 250: DS2 is DS1 with that alone), and
/// with `mu_p` 0.2 and 0.6 (DS1's is 0.4, DS3's 0.8: DS3 is DS1 with that alone); and DS3 at
/// 500 grains with `gamma_n` 500.
pub fn paper_series() -> Vec<SeriesSweep> {
    let mut series = Vec::new();
    for base in [PresetName::Ds1, PresetName::Ds2, PresetName::Ds3] {
        for particles in [500, 2000] {
            series.push(SeriesSweep::size(base, particles));
        }
    }
    for gamma_n in [500.0, 1000.0, 4000.0] {
        series.push(SeriesSweep {
            gamma_n: Some(gamma_n),
            ..SeriesSweep::size(PresetName::Ds1, 500)
        });
    }
    for mu_p in [0.2, 0.6] {
        series.push(SeriesSweep {
            mu_p: Some(mu_p),
            ..SeriesSweep::size(PresetName::Ds1, 500)
        });
    }
    // DS3 at the damping with which DS1's crossover lies near the paper's 0.62.
    series.push(SeriesSweep {
        gamma_n: Some(500.0),
        ..SeriesSweep::size(PresetName::Ds3, 500)
    });
    // DS1 between rough walls at the paper's size, as the paper ran its steady states: the
    // boundary's part in the findings (walls two large grains thick, as the transient's).
    series.push(SeriesSweep {
        walls: Some(crate::plan::PAPER_WALL_THICKNESS),
        ..SeriesSweep::size(PresetName::Ds1, crate::plan::PAPER_PARTICLES)
    });
    series
}

/// What one sweep shows of findings 2 to 5.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesRow {
    /// Which sweep.
    pub label: String,
    /// Grains.
    pub particles: usize,
    /// `gamma_n` and `mu_p` of its material.
    pub gamma_n: f64,
    /// `mu_p`.
    pub mu_p: f64,
    /// Finding 2: `d mu / d ln I` (Eq. 7), with its 95% interval.
    pub slope: (f64, f64, f64),
    /// Finding 3: the exponents of `Z phi / I` below I = 0.055 and above 0.19, each `None`
    /// where its range holds fewer points than its fit needs.
    pub coordination: (Option<Exponent>, Option<Exponent>),
    /// Finding 4: the exponents of `<Gamma_s>/Gamma~` and `<Gamma_n>/Gamma~`.
    pub dissipation: (Exponent, Exponent),
    /// Finding 5: the viscous share `mu_n / (mu_n + mu_s)` at the lowest and the highest I.
    pub share: (f64, f64),
    /// Finding 5: where `mu_n` overtakes `mu_s`.
    pub crossover: Option<f5::Crossover>,
}

/// Judge one sweep of `preset`'s material on findings 2 to 5.
pub fn row(label: &str, preset: &Preset, points: &[ShearSummary]) -> Result<SeriesRow, Error> {
    let fits = f2::rate_strengthening(points)?;
    let b = crate::findings::parameter(&fits.log_linear, "b")
        .ok_or_else(|| Error::Invalid("the log-linear fit has no b".into()))?;
    let share = f5::viscous_share(points);
    Ok(SeriesRow {
        label: label.to_string(),
        particles: points.first().map_or(0, |s| s.particles),
        gamma_n: preset.law.damping_parameter,
        mu_p: preset.law.friction,
        slope: (b.value, b.lower, b.upper),
        coordination: f3::coordination_scaling_where_resolved(points)?,
        dissipation: f4::dissipation_scaling(points)?,
        share: (
            share.first().copied().unwrap_or(f64::NAN),
            share.last().copied().unwrap_or(f64::NAN),
        ),
        crossover: f5::crossover(points),
    })
}

/// The rows as a Markdown table, the paper's values in its header.
pub fn table(rows: &[SeriesRow]) -> String {
    let interval = |e: &Exponent| {
        format!(
            "{:.2} [{:.2}, {:.2}]",
            e.exponent.value, e.exponent.lower, e.exponent.upper
        )
    };
    let resolved = |e: &Option<Exponent>| match e {
        Some(e) => interval(e),
        None => format!(
            "not fitted (fewer than {} points)",
            crate::findings::FEWEST_POINTS
        ),
    };
    let mut text = String::from(
        "| sweep | N | gamma_n | mu_p | d mu / d ln I | Z phi / I, low I (paper -1) | high I (-2) \
         | Gamma_s (2) | Gamma_n (> 2) | viscous share, lowest / highest I | crossover I (DS1 \
         0.62, DS3 0.55) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let crossover = match &r.crossover {
            Some(c) => format!(
                "{:.3} [{:.3}, {:.3}]",
                c.inertial, c.interval.0, c.interval.1
            ),
            None => "none in range".into(),
        };
        text += &format!(
            "| {} | {} | {} | {} | {:.4} [{:.4}, {:.4}] | {} | {} | {} | {} | {:.2} / {:.2} | {} |\n",
            r.label,
            r.particles,
            r.gamma_n,
            r.mu_p,
            r.slope.0,
            r.slope.1,
            r.slope.2,
            resolved(&r.coordination.0),
            resolved(&r.coordination.1),
            interval(&r.dissipation.0),
            interval(&r.dissipation.1),
            r.share.0,
            r.share.1,
            crossover
        );
    }
    text
}

/// The table of `sweeps` (a label, the grains and material, the points), each judged by
/// [`row`]; a sweep that cannot be judged (a fit that fails) is named below the table with why.
pub fn judged_table<'a>(
    sweeps: impl IntoIterator<Item = (String, Result<Preset, Error>, &'a [ShearSummary])>,
) -> String {
    let mut rows = Vec::new();
    let mut failed = String::new();
    for (label, preset, points) in sweeps {
        match preset.and_then(|p| row(&label, &p, points)) {
            Ok(r) => rows.push(r),
            Err(e) => failed += &format!("\nNot judged: {label}: {e}.\n"),
        }
    }
    table(&rows) + &failed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A series sweep is its preset with exactly the named parameters replaced, and its label
    /// names them.
    #[test]
    fn a_series_sweep_changes_only_what_it_names() {
        let ds1 = Preset::new(PresetName::Ds1).unwrap();
        let same = SeriesSweep::size(PresetName::Ds1, 2000);
        assert_eq!(same.preset().unwrap(), ds1);
        assert_eq!(same.label(), "ds1-n2000");
        let damped = SeriesSweep {
            gamma_n: Some(1000.0),
            ..SeriesSweep::size(PresetName::Ds1, 500)
        };
        let preset = damped.preset().unwrap();
        assert_eq!(damped.label(), "ds1-n500-gamma_n1000");
        assert_eq!(preset.law.damping_parameter, 1000.0);
        assert_eq!(preset.law.gamma_t, 500.0);
        assert_eq!(preset.law.friction, ds1.law.friction);
        assert_eq!(preset.sizes, ds1.sizes);
        // DS2's gamma_n on DS1 is DS2's law: the presets differ in that alone.
        let ds2 = Preset::new(PresetName::Ds2).unwrap();
        let as_ds2 = SeriesSweep {
            gamma_n: Some(250.0),
            ..SeriesSweep::size(PresetName::Ds1, 500)
        };
        assert_eq!(as_ds2.preset().unwrap().law, ds2.law);
        let ds3 = Preset::new(PresetName::Ds3).unwrap();
        let as_ds3 = SeriesSweep {
            mu_p: Some(0.8),
            ..SeriesSweep::size(PresetName::Ds1, 500)
        };
        assert_eq!(as_ds3.preset().unwrap().law, ds3.law);
        assert_eq!(as_ds3.label(), "ds1-n500-mu_p0.8");
    }
}
