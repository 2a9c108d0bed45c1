//! A sweep in inertial number: one preparation, then steady shear at each I in turn, each
//! started from the previous state, resumable from a checkpoint after each point and from one
//! of the running point.

use crate::SimError;
use crate::measure::replicas::{Replicated, replicated_sweeps};
use crate::measure::summary::ShearSummary;
use crate::presets::Preset;
use crate::protocol::prepare::prepare_with;
use crate::protocol::runner::{Monitor, Outcome, ShearCheckpoint, drive, load_checkpoint};
use crate::protocol::shear::{ShearRun, ShearState, shear};
use crate::simulation::Law;
use crate::simulation::Simulation;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// One preparation of `preset`'s grains made of `law`, then steady shear at each I of
/// `inertial` in turn, each started from the previous state; `each` sees every summary as it
/// comes.
pub fn points(
    law: impl Into<Law>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Vec<ShearSummary>, SimError> {
    let law: Law = law.into();
    resumable_points(law, preset, inertial, template, None, each)
}

/// A sweep's state between points: the simulation after the last finished point and the
/// summaries so far.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SweepCheckpoint {
    /// The runs it was made for.
    pub template: ShearRun,
    /// The inertial numbers it was made for.
    pub inertial: Vec<f64>,
    /// The simulation after the last finished point.
    pub sim: Simulation,
    /// The finished points.
    pub summaries: Vec<ShearSummary>,
}

/// Wall time between checkpoints of a sweep's running point ([`resumable_points`]).
pub const POINT_CHECKPOINT_EVERY: Duration = Duration::from_secs(300);

/// How a resumable sweep checkpoints its running point: every `every` of wall time, and, to
/// test resuming, a stop as if the run were interrupted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCheckpoints {
    /// Wall time between checkpoints of the running point.
    pub every: Duration,
    /// `(p, k)`: stop after the k-th checkpoint of point p (the index into the sweep's I) that
    /// this call runs (`None`: run to the end).
    pub halt_after: Option<(usize, usize)>,
}

impl Default for PointCheckpoints {
    fn default() -> Self {
        Self {
            every: POINT_CHECKPOINT_EVERY,
            halt_after: None,
        }
    }
}

/// The running point's checkpoint beside the sweep's `checkpoint`: `sweep-ds1.json` keeps
/// its running point in `sweep-ds1.point.json`.
pub fn point_checkpoint(checkpoint: &Path) -> PathBuf {
    checkpoint.with_extension("point.json")
}

/// [`points`], with a checkpoint written after each point to `checkpoint` (when given) and
/// read back at the start, and the running point checkpointed beside it every
/// [`POINT_CHECKPOINT_EVERY`] ([`point_checkpoint`]), so that an interrupted sweep loses at most
/// that much of the point it was on. A sweep checkpoint made for other runs is an error naming
/// the file; a point checkpoint of another point (left by an interruption between the two
/// writes) is ignored and overwritten.
pub fn resumable_points(
    law: impl Into<Law>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    checkpoint: Option<&Path>,
    each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Vec<ShearSummary>, SimError> {
    let law: Law = law.into();
    halting_points(
        law,
        preset,
        inertial,
        template,
        checkpoint,
        PointCheckpoints::default(),
        each,
    )?
    .ok_or_else(|| SimError::Invalid("the sweep halted without a halt asked for".into()))
}

/// [`resumable_points`] with the running point's checkpoints as `points` says: the summaries,
/// or `None` where it halted as asked.
pub fn halting_points(
    law: impl Into<Law>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    checkpoint: Option<&Path>,
    point_checkpoints: PointCheckpoints,
    mut each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Option<Vec<ShearSummary>>, SimError> {
    let law: Law = law.into();
    check_inertial(inertial)?;
    let saved: Option<SweepCheckpoint> = match checkpoint {
        Some(path) if path.exists() => {
            let mut value: serde_json::Value =
                crate::io::files::load_json(path, "a sweep checkpoint")?;
            // A sweep checkpoint states no format: its simulation says which it is.
            if let Some(sim) = value.get_mut("sim") {
                law.upgrade_saved(sim);
            }
            let saved: SweepCheckpoint = serde_json::from_value(value)
                .map_err(|e| SimError::input(path, format!("not a sweep checkpoint: {e}")))?;
            if saved.template != *template || saved.inertial != inertial || saved.sim.law() != law {
                return Err(SimError::input(
                    path,
                    "the checkpoint was made for other runs (grains, law, strain or I); \
                              remove it or choose another folder",
                ));
            }
            Some(saved)
        }
        _ => None,
    };
    let (mut sim, mut summaries) = match saved {
        Some(saved) => (saved.sim, saved.summaries),
        None => (
            prepare_with(
                law.clone(),
                preset,
                template.particles,
                template.seed,
                template.dt_fraction,
            )?,
            Vec::with_capacity(inertial.len()),
        ),
    };
    for summary in &summaries {
        each(summary)?;
    }
    for (index, &target) in inertial.iter().enumerate().skip(summaries.len()) {
        let run = ShearRun {
            inertial: target,
            ..*template
        };
        let summary = match checkpoint {
            None => shear(&mut sim, &run, preset)?,
            Some(path) => {
                let file = point_checkpoint(path);
                let mut state = match running_point(&file, &run, &law, sim.steps())? {
                    Some(resumed) => {
                        sim = resumed.sim;
                        resumed.state
                    }
                    None => ShearState::begin(&mut sim, &run, preset)?,
                };
                let mut monitor = Monitor {
                    checkpoint: Some(file.clone()),
                    checkpoint_every: point_checkpoints.every,
                    halt_after: point_checkpoints
                        .halt_after
                        .and_then(|(p, k)| (p == index).then_some(k)),
                    ..Monitor::quiet()
                };
                match drive(&mut sim, &mut state, &mut monitor)? {
                    Outcome::Finished(summary) => *summary,
                    Outcome::Halted => return Ok(None),
                }
            }
        };
        each(&summary)?;
        summaries.push(summary);
        if let Some(path) = checkpoint {
            crate::io::files::save_json(
                path,
                &SweepCheckpoint {
                    template: *template,
                    inertial: inertial.to_vec(),
                    sim: sim.clone(),
                    summaries: summaries.clone(),
                },
            )?;
            let file = point_checkpoint(path);
            if file.exists() {
                std::fs::remove_file(&file).map_err(|e| SimError::output(&file, e))?;
            }
        }
    }
    Ok(Some(summaries))
}

/// Refuse a sweep point whose inertial number is not finite and positive, naming it.
pub(crate) fn check_inertial(inertial: &[f64]) -> Result<(), SimError> {
    match inertial.iter().find(|i| !(i.is_finite() && **i > 0.0)) {
        Some(i) => Err(SimError::Invalid(format!(
            "inertial number I = {i} must be positive"
        ))),
        None => Ok(()),
    }
}

/// The running point's checkpoint in `file`, if there is one of the point `run` with `law`
/// written after `begun` (the step count the point starts from: a checkpoint from before it
/// is of an earlier point, though its run may be the same).
fn running_point(
    file: &Path,
    run: &ShearRun,
    law: &Law,
    begun: u64,
) -> Result<Option<ShearCheckpoint>, SimError> {
    if !file.exists() {
        return Ok(None);
    }
    let saved = load_checkpoint(file, law)?;
    let current = saved.state.run == *run && saved.sim.law() == *law && saved.sim.steps() >= begun;
    Ok(current.then_some(saved))
}

/// `replicas` independent sweeps of the same points (packings from the seeds `template.seed`,
/// `+ 1`, ..., everything else the same), in parallel on the threads (each one's force loop on
/// the same pool), each [`resumable_points`] with its own checkpoint, `checkpoint(k)` for the
/// k-th; then each point's summaries combined ([`crate::measure::replicas::replicated`]).
/// `each(k, summary)` sees every replica's summaries as they come. The result does not depend
/// on the number of threads.
pub fn replicated_points(
    law: impl Into<Law>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    replicas: usize,
    checkpoint: impl Fn(usize) -> Option<std::path::PathBuf> + Sync,
    each: impl Fn(usize, &ShearSummary) + Sync,
) -> Result<Vec<Replicated>, SimError> {
    let law: Law = law.into();
    if replicas == 0 {
        return Err(SimError::Invalid(
            "replicas = 0: at least one replica is needed".into(),
        ));
    }
    template
        .seed
        .checked_add(replicas as u64 - 1)
        .ok_or_else(|| {
            SimError::Invalid(format!(
                "seed = {} with replicas = {replicas}: the replicas' seeds pass 2^64",
                template.seed
            ))
        })?;
    let sweeps: Vec<Vec<ShearSummary>> = crate::parallel::map_indices(replicas, &|k| {
        let run = ShearRun {
            seed: template.seed + k as u64,
            ..*template
        };
        resumable_points(
            law.clone(),
            preset,
            inertial,
            &run,
            checkpoint(k).as_deref(),
            |s| {
                each(k, s);
                Ok(())
            },
        )
    })
    .into_iter()
    .collect::<Result<_, _>>()?;
    replicated_sweeps(&sweeps, inertial.len())
}
