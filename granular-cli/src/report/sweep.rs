//! `granular sweep`'s outputs and the sweep table of `granular reproduce`: one row per point
//! (the flat summary of `granular shear --json` and the derived columns), as CSV and JSON, a
//! table for the terminal, and PNG plots.

use crate::error::Error;
use crate::error::invalid;
use crate::report::plot::{Axes, Mark, Marker, Series, plot};
use granular_sim::SimError;
use granular_sim::measure::summary::{Estimate, ShearSummary, flat_json};
use granular_sim::presets::Preset;
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::sweep::{points, replicated_points};
use granular_sim::simulation::Law;
use std::fmt::Write as _;
use std::path::Path;
use verification::findings::f3::z_phi_over_i;
use verification::findings::f4::{gamma_n_ratio, gamma_s_ratio};

/// How a point gives one column of the sweep table.
#[derive(Clone, Copy)]
enum Column {
    /// A block-averaged measurement, with its standard error.
    Estimate(fn(&ShearSummary) -> Estimate),
    /// A derived or whole-run value, without one.
    Value(fn(&ShearSummary) -> f64),
}

/// The sweep's columns, in the names of `granular shear --json`.
const COLUMNS: [(&str, Column); 20] = [
    ("particles", Column::Value(|s| s.particles as f64)),
    ("inertial_number", Column::Estimate(|s| s.inertial_number)),
    (
        "inertial_number_mean_stress",
        Column::Estimate(|s| s.inertial_number_mean_stress),
    ),
    ("mu_eq5", Column::Estimate(|s| s.mu_eq5)),
    ("mu_eq7_total", Column::Estimate(|s| s.mu_eq7_total)),
    (
        "mu_eq7_mean_stress",
        Column::Estimate(|s| s.mu_eq7_mean_stress),
    ),
    ("mu_eq7_contact", Column::Estimate(|s| s.mu_eq7_contact)),
    ("mu_n", Column::Estimate(|s| s.mu_n)),
    ("mu_s", Column::Estimate(|s| s.mu_s)),
    ("coordination", Column::Estimate(|s| s.coordination)),
    (
        "coordination_nonrattler",
        Column::Estimate(|s| s.coordination_nonrattler),
    ),
    ("solid_fraction", Column::Estimate(|s| s.solid_fraction)),
    ("pressure", Column::Estimate(|s| s.pressure)),
    ("mean_stress", Column::Estimate(|s| s.mean_stress)),
    ("z_phi_over_i", Column::Value(z_phi_over_i)),
    ("gamma_n_over_gamma_tilde", Column::Value(gamma_n_ratio)),
    ("gamma_s_over_gamma_tilde", Column::Value(gamma_s_ratio)),
    (
        "kinetic_per_grain",
        Column::Estimate(|s| s.kinetic_per_grain),
    ),
    (
        "elastic_per_contact",
        Column::Estimate(|s| s.elastic_per_contact),
    ),
    (
        "energy_residual_fraction",
        Column::Value(|s| s.energy_residual_fraction),
    ),
];

/// One point of the sweep, as the flat JSON of `granular shear` plus the derived columns.
pub fn row(summary: &ShearSummary) -> serde_json::Value {
    let mut value = flat_json(summary);
    if let Some(object) = value.as_object_mut() {
        for (name, column) in COLUMNS {
            if let Column::Value(get) = column
                && !object.contains_key(name)
            {
                object.insert(name.into(), get(summary).into());
            }
        }
    }
    value
}

/// One point of a sweep table: its summary with the block errors and, where the point has
/// replicas, the same means with the errors across them.
#[derive(Clone, Copy)]
pub struct SweepRow<'a> {
    /// The preset's name.
    pub preset: &'a str,
    /// The identity of the sweep's resolved scene ([`granular_sim::io::scene::Scene::identity`]).
    pub scene: &'a str,
    /// Means with their block errors.
    pub block: &'a ShearSummary,
    /// With replicas, the means with the standard errors across them.
    pub across: Option<&'a ShearSummary>,
    /// Independent runs the point combines.
    pub replicas: usize,
}

/// [`row`], and with replicas each `KEY_err` with its `KEY_replica_err` twin and `replicas`.
pub fn replicated_row(
    block: &ShearSummary,
    across: Option<&ShearSummary>,
    replicas: usize,
) -> serde_json::Value {
    let mut value = row(block);
    if let (Some(object), Some(across)) = (value.as_object_mut(), across) {
        granular_sim::measure::replicas::add_replica_errors(object, across, replicas);
    }
    value
}

/// The sweep table as CSV: `preset`, `replicas`, then each column with its `_err` (the block
/// error) and `_replica_err` (the error across replicas) twins, empty where a column has no
/// error or the point no replicas; one line per point.
pub fn csv<'a>(points: impl IntoIterator<Item = SweepRow<'a>>) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["preset".to_string(), "replicas".to_string()];
    for (name, _) in COLUMNS {
        header.push(name.to_string());
        header.push(format!("{name}_err"));
        header.push(format!("{name}_replica_err"));
    }
    header.push("scene".to_string());
    writer.write_record(&header)?;
    for row in points {
        let mut record = vec![row.preset.to_string(), row.replicas.to_string()];
        for (_, column) in COLUMNS {
            let (mean, error, spread) = match column {
                Column::Estimate(get) => (
                    get(row.block).mean,
                    get(row.block).error.to_string(),
                    row.across
                        .map_or_else(String::new, |a| get(a).error.to_string()),
                ),
                Column::Value(get) => (get(row.block), String::new(), String::new()),
            };
            record.push(mean.to_string());
            record.push(error);
            record.push(spread);
        }
        record.push(row.scene.to_string());
        writer.write_record(&record)?;
    }
    let bytes = writer.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// What the report does with each point: its block summary, and with replicas the errors
/// across them.
type Record<'a> = dyn FnMut(&ShearSummary, Option<&ShearSummary>) -> Result<(), SimError> + 'a;

/// Run the sweep and write `sweep.csv`, `sweep.json`, `run.json` and the plots into `out`.
/// Returns the table to print.
pub fn sweep(
    law: Law,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    replicas: usize,
    scene: &str,
    out: &Path,
) -> Result<String, Error> {
    let run = |record: &mut Record| -> Result<(), SimError> {
        if replicas == 1 {
            points(law.clone(), preset, inertial, template, |s| record(s, None))?;
        } else {
            let combined = replicated_points(
                law.clone(),
                preset,
                inertial,
                template,
                replicas,
                |_| None,
                |_, _| {},
            )?;
            for point in &combined {
                record(&point.block, Some(&point.across))?;
            }
        }
        Ok(())
    };
    report(preset, inertial, template, replicas, (scene, out), &run)
}

/// [`sweep`]'s report around `run`, which hands each point to the record it is given.
fn report(
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    replicas: usize,
    (scene, out): (&str, &Path),
    run: &dyn Fn(&mut Record) -> Result<(), SimError>,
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
        "scene": scene, "preset": preset.name, "law": preset.law_name(),
        "kn": preset.law.kn, "kt": preset.law.kt, "damping_parameter": preset.law.damping_parameter,
        "gamma_t": preset.law.gamma_t, "mu_p": preset.law.friction,
        "diameters": [preset.small_diameter, preset.large_diameter], "density": preset.density, "pressure": preset.pressure,
        "particles": template.particles, "inertial": inertial, "transient_strain": template.transient_strain,
        "strain": template.strain, "blocks": template.blocks, "seed": template.seed, "replicas": replicas, "dt_fraction": template.dt_fraction,
        "boundary": "lees-edwards", "ledger": template.ledger,
        "units": granular_sim::measure::summary::units_json(),
    });
    write("run.json", &format!("{configuration:#}\n"))?;
    let mut summaries: Vec<ShearSummary> = Vec::new();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "# granular sweep: preset {}, {} grains, strain {} per point (results in {})",
        preset.label(),
        template.particles,
        template.strain,
        out.display()
    );
    if replicas > 1 {
        let _ = writeln!(
            table,
            "# {replicas} replicas a point (seeds {} to {}): means, +- the block error, ~ the \
             error across replicas",
            template.seed,
            template.seed.saturating_add(replicas as u64 - 1)
        );
    }
    let _ = writeln!(
        table,
        "{:>9} {:>w$} {:>w$} {:>8} {:>8} {:>7} {:>7} {:>9} {:>10}",
        "I",
        "mu_eq5",
        "mu_eq7_total",
        "mu_n",
        "mu_s",
        "Z",
        "phi",
        "Z phi/I",
        "residual",
        // A value is `mean+-block`, and `~replica` with replicas.
        w = if replicas > 1 { 23 } else { 16 }
    );
    let mut spreads: Vec<ShearSummary> = Vec::new();
    // Each point as it comes: its line of the table, and the files written anew, so that what
    // was written before an error stays consistent.
    let mut record = |s: &ShearSummary, across: Option<&ShearSummary>| -> Result<(), SimError> {
        let spread = |e: fn(&ShearSummary) -> Estimate| {
            across.map_or_else(String::new, |a| format!("~{:<6.4}", e(a).error))
        };
        let _ = writeln!(
            table,
            "{:>9.4} {:>8.4}+-{:<6.4}{} {:>8.4}+-{:<6.4}{} {:>8.4} {:>8.4} {:>7.3} {:>7.4} {:>9.3} {:>10.2e}",
            s.inertial_number.mean,
            s.mu_eq5.mean,
            s.mu_eq5.error,
            spread(|s| s.mu_eq5),
            s.mu_eq7_total.mean,
            s.mu_eq7_total.error,
            spread(|s| s.mu_eq7_total),
            s.mu_n.mean,
            s.mu_s.mean,
            s.coordination.mean,
            s.solid_fraction.mean,
            z_phi_over_i(s),
            s.energy_residual_fraction
        );
        summaries.push(s.clone());
        spreads.extend(across.cloned());
        let rows = summaries.iter().enumerate().map(|(k, block)| SweepRow {
            preset: preset.label(),
            scene,
            block,
            across: spreads.get(k),
            replicas,
        });
        let text = csv(rows).map_err(|e| SimError::output(&out.join("sweep.csv"), e))?;
        write("sweep.csv", &text)?;
        let rows: Vec<serde_json::Value> = summaries
            .iter()
            .enumerate()
            .map(|(k, s)| replicated_row(s, spreads.get(k), replicas))
            .collect();
        write(
            "sweep.json",
            &format!("{:#}\n", serde_json::Value::Array(rows)),
        )
    };
    run(&mut record)?;
    let column = |value: fn(&ShearSummary) -> f64| -> Vec<(f64, f64)> {
        summaries
            .iter()
            .map(|s| (s.inertial_number.mean, value(s)))
            .collect()
    };
    let axes = |title: &str, y: &str, log_y: bool| Axes {
        title: title.into(),
        x_label: "I".into(),
        y_label: y.into(),
        log_x: true,
        log_y,
    };
    let series =
        |label: &str, value: fn(&ShearSummary) -> f64, mark: Mark, marker: Marker| Series {
            label: label.into(),
            points: column(value),
            mark,
            marker,
            ..Series::default()
        };
    // A measured quantity with error bars: the errors across replicas where there are
    // several, the block errors otherwise (the title says which).
    let measured = |label: &str, estimate: fn(&ShearSummary) -> Estimate, marker: Marker| {
        let errors = if spreads.len() == summaries.len() {
            &spreads
        } else {
            &summaries
        };
        Series {
            label: label.into(),
            points: summaries
                .iter()
                .map(|s| (s.inertial_number.mean, estimate(s).mean))
                .collect(),
            errors: errors.iter().map(|s| estimate(s).error).collect(),
            mark: Mark::Points,
            marker,
            ..Series::default()
        }
    };
    let bars = if replicas > 1 {
        format!("bars: error across {replicas} replicas")
    } else {
        "bars: block standard error".to_string()
    };
    plot(
        &out.join("mu.png"),
        &axes(&format!("μ(I), Eq. 7 and Eq. 5 ({bars})"), "μ", false),
        &[
            measured("Eq. 7, total stress", |s| s.mu_eq7_total, Marker::Circle),
            measured(
                "Eq. 7, contact stress",
                |s| s.mu_eq7_contact,
                Marker::Square,
            ),
            measured("Eq. 5, energy", |s| s.mu_eq5, Marker::Triangle),
        ],
    )?;
    plot(
        &out.join("mu_parts.png"),
        &axes(
            &format!("Eq. 8: μ_n (viscous) and μ_s (sliding) ({bars})"),
            "μ",
            false,
        ),
        &[
            measured("μ_n", |s| s.mu_n, Marker::Circle),
            measured("μ_s", |s| s.mu_s, Marker::Square),
            measured("μ (Eq. 7)", |s| s.mu_eq7_total, Marker::Triangle),
        ],
    )?;
    plot(
        &out.join("z_phi_over_i.png"),
        &axes("Z φ / I", "Z φ / I", true),
        &[series(
            "Z φ / I",
            z_phi_over_i,
            Mark::Points,
            Marker::Circle,
        )],
    )?;
    plot(
        &out.join("gamma.png"),
        &axes(
            "dissipation per contact over Γ~ (positive values)",
            "Γ / Γ~",
            true,
        ),
        &[
            series("Γ_n / Γ~", gamma_n_ratio, Mark::Points, Marker::Circle),
            series("Γ_s / Γ~", gamma_s_ratio, Mark::Points, Marker::Square),
        ],
    )?;
    Ok(table)
}
