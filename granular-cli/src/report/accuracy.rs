//! `granular accuracy`'s outputs: the Markdown tables, `accuracy.json`, and the Pareto plots
//! of wall time per strain against the ledger residual and against the change of mu.

use crate::report::plot::{Axes, Mark, Series, plot};
use granular_sim::SimError;
use granular_sim::protocol::accuracy::{
    CollisionAccuracy, DEFAULT_DT_FRACTION, DEFAULT_SKIN, ShearAccuracy, pareto_front,
};
use serde::Serialize;

/// The Markdown tables of both parts.
pub fn markdown(collisions: &[CollisionAccuracy], shear: &[ShearAccuracy]) -> String {
    use std::fmt::Write as _;
    let mut text = String::from(
        "| dt | head-on e | RK4 reference | e error | oblique ledger residual | steps |\n\
         |---|---|---|---|---|---|\n",
    );
    for c in collisions {
        let _ = writeln!(
            text,
            "| t_c/{:.0} | {:.6} | {:.6} | {:+.2e} | {:.2e} | {} |",
            1.0 / c.dt_fraction,
            c.restitution,
            c.reference,
            c.restitution_error,
            c.oblique_residual_fraction,
            c.steps
        );
    }
    text.push_str(
        "\n| dt | skin | s per unit strain | particle-steps/s | builds per strain | ledger residual | mu | mu change | Z | Z change |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in shear {
        let _ = writeln!(
            text,
            "| t_c/{:.0} | {} d | {:.2} | {:.3e} | {:.0} | {:.2e} | {:.4} +- {:.4} | {:+.4} | {:.3} +- {:.3} | {:+.3} |",
            1.0 / r.dt_fraction,
            r.skin,
            r.seconds_per_strain,
            r.particle_steps_per_second,
            r.builds_per_strain,
            r.energy_residual_fraction,
            r.mu,
            r.mu_err,
            r.mu_change,
            r.coordination,
            r.coordination_err,
            r.coordination_change
        );
    }
    text
}

/// Write `accuracy.json`, `accuracy.md` and the Pareto plots `accuracy_energy.png` (wall time
/// per strain against the ledger residual) and `accuracy_mu.png` (against |mu change|) into
/// `dir`.
pub fn write(
    dir: &std::path::Path,
    collisions: &[CollisionAccuracy],
    shear: &[ShearAccuracy],
) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::output(dir, e))?;
    #[derive(Serialize)]
    struct Report<'a> {
        collisions: &'a [CollisionAccuracy],
        shear: &'a [ShearAccuracy],
    }
    granular_sim::io::files::save_json(&dir.join("accuracy.json"), &Report { collisions, shear })?;
    let path = dir.join("accuracy.md");
    std::fs::write(&path, markdown(collisions, shear)).map_err(|e| SimError::output(&path, e))?;
    let by = |skin: bool| -> Vec<&ShearAccuracy> {
        shear
            .iter()
            .filter(|r| {
                if skin {
                    r.dt_fraction == DEFAULT_DT_FRACTION
                } else {
                    r.skin == DEFAULT_SKIN
                }
            })
            .collect()
    };
    for (name, label, error) in [
        (
            "accuracy_energy.png",
            "ledger residual / dissipation",
            (|r: &ShearAccuracy| r.energy_residual_fraction) as fn(&ShearAccuracy) -> f64,
        ),
        (
            "accuracy_mu.png",
            "|mu - mu(t_c/200)|",
            |r: &ShearAccuracy| r.mu_change.abs().max(1e-5),
        ),
    ] {
        let front = pareto_front(shear, error);
        let series = vec![
            Series {
                label: "dt = t_c/10 ... t_c/200, skin 0.1 d".into(),
                points: by(false)
                    .iter()
                    .map(|r| (r.seconds_per_strain, error(r)))
                    .collect(),
                mark: Mark::Points,
                ..Series::default()
            },
            Series {
                label: "skin 0.025 ... 0.4 d, dt = t_c/50".into(),
                points: by(true)
                    .iter()
                    .map(|r| (r.seconds_per_strain, error(r)))
                    .collect(),
                mark: Mark::Points,
                ..Series::default()
            },
            Series {
                label: "Pareto front".into(),
                points: front
                    .iter()
                    .map(|&i| (shear[i].seconds_per_strain, error(&shear[i])))
                    .collect(),
                mark: Mark::Dashed,
                ..Series::default()
            },
        ];
        plot(
            &dir.join(name),
            &Axes {
                title: "Sheared DS1, I = 0.1: speed against error".into(),
                x_label: "wall seconds per unit strain".into(),
                y_label: label.into(),
                log_x: true,
                log_y: true,
            },
            &series,
        )?;
    }
    Ok(())
}
