//! Where a reproduction stands, read from its run folder's checkpoints without running anything
//! (`granular reproduce --status`): the points each sweep has finished, how far its running
//! point and the transient are, and the series table of the series sweeps that are done.

use crate::series::{SeriesSweep, judged_table};
use crate::{Error, Plan};
use granular_sim::measure::summary::ShearSummary;
use granular_sim::protocol::shear::{ShearRun, ShearState};
use granular_sim::protocol::transient::TransientState;
use std::path::Path;

/// One sweep's checkpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepStatus {
    /// The sweep's checkpoint file name (`sweep-ds1.json`, `series-ds1-n2000.json`).
    pub file: String,
    /// The finished points.
    pub done: Vec<ShearSummary>,
    /// Points in the plan.
    pub points: usize,
    /// How far the running point is (0 to 1), where it has a checkpoint.
    pub running: Option<f64>,
}

/// A run folder's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The plan's sweeps (each preset and replica).
    pub sweeps: Vec<SweepStatus>,
    /// The series' sweeps.
    pub series: Vec<(SeriesSweep, SweepStatus)>,
    /// How far the transient is (0 to 1), where it has a checkpoint.
    pub transient: Option<f64>,
}

/// What a sweep checkpoint says of its points (its simulation is not read).
#[derive(serde::Deserialize)]
struct SavedPoints {
    template: ShearRun,
    inertial: Vec<f64>,
    summaries: Vec<ShearSummary>,
}

/// What a running point's checkpoint says of its progress.
#[derive(serde::Deserialize)]
struct SavedState<S> {
    state: S,
}

/// The checkpoint `file` of a sweep of `template` over the plan's I (between rough walls
/// where `walls`), if any; one made for other runs is an error naming the file.
fn sweep_status(
    dir: &Path,
    file: String,
    template: &ShearRun,
    inertial: &[f64],
    walls: bool,
) -> Result<SweepStatus, Error> {
    let path = dir.join(&file);
    let done = if path.exists() {
        let saved: SavedPoints = granular_sim::io::files::load_json(&path, "a sweep checkpoint")?;
        if saved.template != *template || saved.inertial != inertial {
            return Err(Error::Invalid(format!(
                "{}: the checkpoint was made for other runs",
                path.display()
            )));
        }
        saved.summaries
    } else {
        Vec::new()
    };
    let point = granular_sim::protocol::sweep::point_checkpoint(&path);
    let running = match (point.exists(), walls) {
        (false, _) => None,
        (true, false) => {
            let saved: SavedState<ShearState> =
                granular_sim::io::files::load_json(&point, "a point checkpoint")?;
            Some(saved.state.progress())
        }
        (true, true) => {
            use granular_sim::protocol::runner::Unitwise;
            let saved: SavedState<granular_sim::protocol::walls_shear::WallShearState> =
                granular_sim::io::files::load_json(&point, "a point checkpoint")?;
            Some(saved.state.progress())
        }
    };
    Ok(SweepStatus {
        file,
        done,
        points: inertial.len(),
        running,
    })
}

/// Read the plan's checkpoints in `dir` (the names [`crate::collect`] writes).
pub fn status(plan: &Plan, dir: &Path) -> Result<Status, Error> {
    let mut sweeps = Vec::new();
    for name in &plan.presets {
        for k in 0..plan.replicas as u64 {
            let seed = plan.template.seed.checked_add(k).ok_or_else(|| {
                Error::Invalid(format!(
                    "seed = {} with replicas = {}: the replicas' seeds pass 2^64",
                    plan.template.seed, plan.replicas
                ))
            })?;
            let file = crate::plan::sweep_file(*name, seed, plan.template.seed);
            let template = ShearRun {
                seed,
                ..plan.template
            };
            sweeps.push(sweep_status(dir, file, &template, &plan.inertial, false)?);
        }
    }
    let mut series = Vec::new();
    for sweep in &plan.series {
        let template = ShearRun {
            particles: sweep.particles,
            ..plan.template
        };
        let file = crate::plan::series_file(sweep);
        series.push((
            sweep.clone(),
            sweep_status(dir, file, &template, &plan.inertial, sweep.walls.is_some())?,
        ));
    }
    let transient_file = dir.join("transient.json");
    let transient = if transient_file.exists() {
        let saved: SavedState<TransientState> =
            granular_sim::io::files::load_json(&transient_file, "a transient checkpoint")?;
        Some(saved.state.progress())
    } else {
        None
    };
    Ok(Status {
        sweeps,
        series,
        transient,
    })
}

impl Status {
    /// Every sweep and series sweep has all its points and the transient is finished: the
    /// folder's [`crate::collect`] then runs nothing and only reads.
    pub fn complete(&self) -> bool {
        self.sweeps
            .iter()
            .chain(self.series.iter().map(|(_, s)| s))
            .all(|s| s.done.len() == s.points)
            && self.transient.is_some_and(|f| f >= 1.0)
    }

    /// Every sweep's line (points done of the plan's, the running point's progress), the
    /// transient's, and the series table of the finished series sweeps (a sweep whose fits
    /// fail is named below it with why).
    pub fn markdown(&self) -> String {
        let line = |s: &SweepStatus| {
            let running = s.running.map_or(String::new(), |f| {
                format!(", the next {:.0}% done", 100.0 * f)
            });
            format!(
                "- {}: {} of {} points{running}\n",
                s.file,
                s.done.len(),
                s.points
            )
        };
        let mut text = String::from("## Sweeps\n\n");
        for s in self.sweeps.iter().chain(self.series.iter().map(|(_, s)| s)) {
            text += &line(s);
        }
        text += &format!(
            "\n## Transient\n\n{}\n",
            self.transient.map_or("not begun".to_string(), |f| format!(
                "{:.0}% done",
                100.0 * f
            ))
        );
        let finished: Vec<_> = self
            .series
            .iter()
            .filter(|(_, s)| s.done.len() == s.points)
            .map(|(sweep, s)| (sweep.label(), sweep.preset(), s.done.as_slice()))
            .collect();
        if !finished.is_empty() {
            text += "\n## The finished series sweeps (findings 2 to 5; block errors, 95% intervals)\n\n";
            text += &judged_table(finished);
        }
        text
    }
}
