//! `granular transient`'s outputs, and the transient's part of `granular reproduce`:
//! `transient.csv` (one row per window), `transient.json` (the whole analysis), the figures 4b
//! and 4c, and a short table for the terminal.

use crate::report::plot::{Axes, Mark, Series, plot};
use granular_sim::SimError;
use std::fmt::Write as _;
use std::path::Path;
use verification::transient::{TransientReport, Window};

/// Write `transient.csv`, `transient.json`, `fig4b.png` and `fig4c.png` into `out`; returns a
/// short table for the terminal.
pub fn write(report: &TransientReport, out: &Path) -> Result<String, SimError> {
    let output = |path: &Path, message: String| SimError::output(path, message);
    std::fs::create_dir_all(out).map_err(|e| output(out, e.to_string()))?;
    let csv_path = out.join("transient.csv");
    let mut writer =
        csv::Writer::from_path(&csv_path).map_err(|e| output(&csv_path, e.to_string()))?;
    for w in &report.windows {
        writer
            .serialize(w)
            .map_err(|e| output(&csv_path, e.to_string()))?;
    }
    writer
        .flush()
        .map_err(|e| output(&csv_path, e.to_string()))?;
    let json_path = out.join("transient.json");
    let json =
        serde_json::to_string_pretty(report).map_err(|e| output(&json_path, e.to_string()))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| output(&json_path, e.to_string()))?;
    let series = |label: &str, mark: Mark, value: fn(&Window) -> f64| Series {
        label: label.into(),
        points: report.windows.iter().map(|w| (w.time, value(w))).collect(),
        mark,
    };
    let axes = |title: &str, y: &str| Axes {
        title: title.into(),
        x_label: "time since the step".into(),
        y_label: y.into(),
        log_x: false,
        log_y: false,
    };
    plot(
        &out.join("fig4b.png"),
        &axes("Transient friction in the middle layer (Fig. 4b)", "mu"),
        &[
            series("Eq. 6", Mark::Line, |w| w.mu_eq6),
            series("Eq. 7 (total stress)", Mark::Dashed, |w| w.mu_eq7_total),
        ],
    )?;
    plot(
        &out.join("fig4c.png"),
        &axes("The three terms of Eq. 6 (Fig. 4c)", "term"),
        &[
            series("mu_ss", Mark::Line, |w| w.mu_ss),
            series("beta (Eq. 10 fit)", Mark::Dashed, |w| w.beta_fit),
            series("beta (measured)", Mark::Points, |w| w.beta),
            series("mu_t (Eq. 11 fit, derivative)", Mark::Line, |w| w.mu_t),
        ],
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
