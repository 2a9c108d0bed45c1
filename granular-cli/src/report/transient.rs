//! `granular transient`'s outputs, and the transient's part of `granular reproduce`:
//! `transient.csv` (one row per window), `transient.json` (the whole analysis), the figures 4b
//! and 4c, and a short table for the terminal.

use crate::report::plot::{Axes, Mark, Marker, PALETTE, REFERENCE, Series, plot};
use granular_sim::SimError;
use std::fmt::Write as _;
use std::path::Path;
use verification::transient::{TransientReport, Window};

/// Write `transient.csv` (a last column `scene`, the run's scene identity, on every row),
/// `transient.json` (with `scene`), `fig4b.png` and `fig4c.png` into `out`; returns a short
/// table for the terminal.
pub fn write(report: &TransientReport, scene: &str, out: &Path) -> Result<String, SimError> {
    let output = |path: &Path, message: String| SimError::output(path, message);
    std::fs::create_dir_all(out).map_err(|e| output(out, e.to_string()))?;
    let csv_path = out.join("transient.csv");
    let mut writer = csv::Writer::from_writer(Vec::new());
    for w in &report.windows {
        writer
            .serialize(w)
            .map_err(|e| output(&csv_path, e.to_string()))?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| output(&csv_path, e.into_error().to_string()))?;
    let text = crate::report::with_scene_column(&String::from_utf8_lossy(&bytes), scene);
    std::fs::write(&csv_path, text).map_err(|e| output(&csv_path, e.to_string()))?;
    let json_path = out.join("transient.json");
    let mut value = serde_json::to_value(report).map_err(|e| output(&json_path, e.to_string()))?;
    if let Some(object) = value.as_object_mut() {
        object.insert("scene".into(), scene.into());
    }
    let json =
        serde_json::to_string_pretty(&value).map_err(|e| output(&json_path, e.to_string()))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| output(&json_path, e.to_string()))?;
    let series = |label: &str, mark: Mark, k: usize, value: fn(&Window) -> f64| Series {
        label: label.into(),
        points: report.windows.iter().map(|w| (w.time, value(w))).collect(),
        mark,
        color: PALETTE.get(k).copied(),
        marker: Marker::Cross,
        ..Series::default()
    };
    // The new steady state's friction: mu_ss over the last quarter of the windows, its mean
    // +- the standard deviation of one window (the scatter a window's value has about it).
    let last: Vec<f64> = report.windows[report.windows.len() * 3 / 4..]
        .iter()
        .map(|w| w.mu_ss)
        .collect();
    let band = if last.len() > 1 {
        let n = last.len() as f64;
        let mean = last.iter().sum::<f64>() / n;
        let sd = (last.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ends = [report.windows.first(), report.windows.last()];
        Some(Series {
            label: "μ_ss, last quarter ± s.d.".into(),
            points: ends.iter().flatten().map(|w| (w.time, mean)).collect(),
            errors: vec![sd; 2],
            mark: Mark::Band,
            color: Some(REFERENCE),
            ..Series::default()
        })
    } else {
        None
    };
    let axes = |title: &str, y: &str| Axes {
        title: title.into(),
        x_label: "t since the step, in units of d √(ρ/P)".into(),
        y_label: y.into(),
        log_x: false,
        log_y: false,
    };
    let mut friction: Vec<Series> = band.iter().cloned().collect();
    friction.extend([
        series("Eq. 6", Mark::Line, 0, |w| w.mu_eq6),
        series("Eq. 7 (total stress)", Mark::Dashed, 1, |w| w.mu_eq7_total),
    ]);
    plot(
        &out.join("fig4b.png"),
        &axes("Fig. 4b: transient friction in the middle layer", "μ"),
        &friction,
    )?;
    let mut terms: Vec<Series> = band.into_iter().collect();
    terms.extend([
        series("μ_ss", Mark::Line, 0, |w| w.mu_ss),
        series("β (Eq. 10 fit)", Mark::Dashed, 1, |w| w.beta_fit),
        series("β (measured)", Mark::Points, 1, |w| w.beta),
        series("μ_t (Eq. 11 fit, derivative)", Mark::Line, 2, |w| w.mu_t),
    ]);
    plot(
        &out.join("fig4c.png"),
        &axes("Fig. 4c: the three terms of Eq. 6", "term of μ"),
        &terms,
    )?;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "# granular transient: I {} -> {}, {} flowing + {} wall grains, pre-shear strain {}",
        report.run.from,
        report.run.to,
        report.flowing_grains,
        report.wall_grains,
        report.preshear_strain
    );
    let _ = writeln!(
        table,
        "{:>8} {:>7} {:>7} {:>8} {:>8} {:>8} {:>9} {:>8}",
        "t", "I", "P", "mu_eq7", "mu_eq6", "mu_ss", "mu_t", "beta"
    );
    let stride = (report.windows.len() / 16).max(1);
    for w in report.windows.iter().step_by(stride) {
        let _ = writeln!(
            table,
            "{:>8.3} {:>7.3} {:>7.3} {:>8.4} {:>8.4} {:>8.4} {:>9.2e} {:>8.4}",
            w.time,
            w.inertial_number,
            w.pressure,
            w.mu_eq7_total,
            w.mu_eq6,
            w.mu_ss,
            w.mu_t,
            w.beta_fit
        );
    }
    let _ = writeln!(
        table,
        "mean(mu_eq6 - mu_eq7) = {:.4} (scatter {:.4}; Eq. 7 scatter {:.4}); max |mu_t| = {:.2e}; \
         energy residual {:.2e}",
        report.mean_difference,
        report.difference_scatter,
        report.eq7_scatter,
        report.largest_mu_t,
        report.energy_residual_fraction
    );
    for e in &report.fit_errors {
        let _ = writeln!(table, "fit failed: {e}");
    }
    Ok(table)
}
