//! `granular sweep`'s outputs and the sweep table of `granular reproduce`: one row per point
//! (the flat summary of `granular shear --json` and the derived columns), as CSV and JSON, a
//! table for the terminal, and PNG plots.

use crate::Error;
use crate::error::invalid;
use crate::plot::{Axes, Mark, Series, plot};
use granular_sim::SimError;
use granular_sim::presets::Preset;
use granular_sim::shear::{ShearRun, ShearSummary, flat_json};
use granular_sim::sweep::points;
use std::fmt::Write as _;
use std::path::Path;

/// The sweep's columns, in the names of `granular shear --json`.
pub const COLUMNS: [&str; 16] = [
    "inertial_number",
    "mu_eq5",
    "mu_eq7_total",
    "mu_eq7_contact",
    "mu_n",
    "mu_s",
    "coordination",
    "coordination_nonrattler",
    "solid_fraction",
    "pressure",
    "z_phi_over_i",
    "gamma_n_over_gamma_tilde",
    "gamma_s_over_gamma_tilde",
    "kinetic_per_grain",
    "elastic_per_contact",
    "energy_residual_fraction",
];

/// One point of the sweep, as the flat JSON of `granular shear` plus the derived columns.
pub fn row(summary: &ShearSummary) -> serde_json::Value {
    let mut value = flat_json(summary);
    let z = summary.coordination.mean;
    let phi = summary.solid_fraction.mean;
    let i = summary.inertial_number.mean;
    if let Some(object) = value.as_object_mut() {
        object.insert("z_phi_over_i".into(), (z * phi / i).into());
        object.insert(
            "gamma_n_over_gamma_tilde".into(),
            (summary.gamma_n_per_contact.mean / summary.gamma_tilde.mean).into(),
        );
        object.insert(
            "gamma_s_over_gamma_tilde".into(),
            (summary.gamma_s_per_contact.mean / summary.gamma_tilde.mean).into(),
        );
    }
    value
}

/// The CSV header: `preset`, then each column and its `_err` twin.
pub fn csv_header() -> String {
    let mut csv = String::from("preset,");
    csv += &COLUMNS
        .iter()
        .flat_map(|c| [c.to_string(), format!("{c}_err")])
        .collect::<Vec<_>>()
        .join(",");
    csv.push('\n');
    csv
}

/// One CSV line of a [`row`] (errors empty where a column has none).
pub fn csv_line(preset: &str, value: &serde_json::Value) -> String {
    let get = |k: &str| value.get(k).and_then(serde_json::Value::as_f64);
    let mut line = preset.to_string();
    for c in COLUMNS {
        let _ = write!(
            line,
            ",{},{}",
            get(c).unwrap_or(f64::NAN),
            get(&format!("{c}_err")).map_or(String::new(), |e| e.to_string())
        );
    }
    line.push('\n');
    line
}

/// Run the sweep and write `sweep.csv`, `sweep.json`, `run.json` and the plots into `out`.
/// Returns the table to print.
pub fn sweep(
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    out: &Path,
) -> Result<String, Error> {
    if let Some(i) = inertial.iter().find(|i| !(i.is_finite() && **i > 0.0)) {
        return Err(invalid(format!(
            "--inertial {i}: an inertial number must be positive"
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| SimError::output(out, e))?;
    let write = |name: &str, text: &str| -> Result<(), SimError> {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| SimError::output(&path, e))
    };
    let configuration = serde_json::json!({
        "preset": preset.name,
        "kn": preset.parameters.kn, "kt": preset.parameters.kt, "gamma_n": preset.parameters.gamma_n,
        "gamma_t": preset.parameters.gamma_t, "mu_p": preset.parameters.xmu,
        "diameters": [preset.small_diameter, preset.large_diameter], "density": preset.density, "pressure": 1.0,
        "particles": template.particles, "inertial": inertial, "transient_strain": template.transient_strain,
        "strain": template.strain, "blocks": template.blocks, "seed": template.seed, "dt_fraction": template.dt_fraction,
        "boundary": "lees-edwards",
    });
    write("run.json", &format!("{configuration:#}\n"))?;
    let mut rows = Vec::new();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "# granular sweep: preset {}, {} grains, strain {} per point (results in {})",
        preset.name,
        template.particles,
        template.strain,
        out.display()
    );
    let _ = writeln!(
        table,
        "{:>9} {:>16} {:>16} {:>8} {:>8} {:>7} {:>7} {:>9} {:>10}",
        "I", "mu_eq5", "mu_eq7_total", "mu_n", "mu_s", "Z", "phi", "Z phi/I", "residual"
    );
    let mut csv = csv_header();
    points(preset, inertial, template, |summary| {
        let value = row(summary);
        let get = |k: &str| {
            value
                .get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        let _ = writeln!(
            table,
            "{:>9.4} {:>8.4}+-{:<6.4} {:>8.4}+-{:<6.4} {:>8.4} {:>8.4} {:>7.3} {:>7.4} {:>9.3} {:>10.2e}",
            get("inertial_number"),
            get("mu_eq5"),
            get("mu_eq5_err"),
            get("mu_eq7_total"),
            get("mu_eq7_total_err"),
            get("mu_n"),
            get("mu_s"),
            get("coordination"),
            get("solid_fraction"),
            get("z_phi_over_i"),
            get("energy_residual_fraction")
        );
        csv += &csv_line(preset.name, &value);
        rows.push(value);
        // Write as we go: what was written before an error stays consistent.
        write("sweep.csv", &csv)?;
        write(
            "sweep.json",
            &format!("{:#}\n", serde_json::Value::Array(rows.clone())),
        )
    })?;
    let column = |k: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| {
                (
                    r["inertial_number"].as_f64().unwrap_or(f64::NAN),
                    r[k].as_f64().unwrap_or(f64::NAN),
                )
            })
            .collect()
    };
    let axes = |title: &str, y: &str, log_y: bool| Axes {
        title: title.into(),
        x_label: "I".into(),
        y_label: y.into(),
        log_x: true,
        log_y,
    };
    let series = |label: &str, k: &str, mark: Mark| Series {
        label: label.into(),
        points: column(k),
        mark,
    };
    plot(
        &out.join("mu.png"),
        &axes("mu(I): Eq. 5 (dashed) against Eq. 7", "mu", false),
        &[
            series("Eq. 7, total stress", "mu_eq7_total", Mark::Points),
            series("Eq. 7, contact stress", "mu_eq7_contact", Mark::Points),
            series("Eq. 5, energy", "mu_eq5", Mark::Dashed),
        ],
    )?;
    plot(
        &out.join("mu_parts.png"),
        &axes("Eq. 8: mu_n (viscous) and mu_s (sliding)", "mu", false),
        &[
            series("mu_n", "mu_n", Mark::Line),
            series("mu_s", "mu_s", Mark::Line),
            series("mu (Eq. 7)", "mu_eq7_total", Mark::Points),
        ],
    )?;
    plot(
        &out.join("z_phi_over_i.png"),
        &axes("Z phi / I", "Z phi / I", true),
        &[series("Z phi / I", "z_phi_over_i", Mark::Points)],
    )?;
    plot(
        &out.join("gamma.png"),
        &axes(
            "dissipation per contact / Gamma~ (positive values)",
            "Gamma / Gamma~",
            true,
        ),
        &[
            series("Gamma_n / Gamma~", "gamma_n_over_gamma_tilde", Mark::Points),
            series("Gamma_s / Gamma~", "gamma_s_over_gamma_tilde", Mark::Points),
        ],
    )?;
    Ok(table)
}
