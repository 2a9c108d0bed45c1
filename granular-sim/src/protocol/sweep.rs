//! A sweep in inertial number: one preparation, then steady shear at each I in turn, each
//! started from the previous state, resumable from a checkpoint after each point.

use crate::SimError;
use crate::law_choice::{Damping, Normal, Tangential};
use crate::measure::replicas::{Replicated, replicated_sweeps};
use crate::measure::summary::ShearSummary;
use crate::presets::Preset;
use crate::protocol::prepare::prepare_with;
use crate::protocol::shear::{ShearRun, shear};
use crate::simulation::Simulation;
use granular_core::{ContactLaw, Hertz, HistorySpring, Viscoelastic};
use std::path::Path;

/// One preparation of `preset`'s grains made of `law`, then steady shear at each I of
/// `inertial` in turn, each started from the previous state; `each` sees every summary as it
/// comes.
pub fn points<N: Normal, D: Damping, T: Tangential>(
    law: ContactLaw<N, D, T>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Vec<ShearSummary>, SimError> {
    resumable_points(law, preset, inertial, template, None, each)
}

/// A sweep's state between points: the simulation after the last finished point and the
/// summaries so far.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(bound(serialize = "N: Normal, D: Damping, T: Tangential"))]
#[serde(bound(deserialize = "N: Normal, D: Damping, T: Tangential"))]
pub struct SweepCheckpoint<N = Hertz, D = Viscoelastic, T: Tangential = HistorySpring> {
    /// The runs it was made for.
    pub template: ShearRun,
    /// The inertial numbers it was made for.
    pub inertial: Vec<f64>,
    /// The simulation after the last finished point.
    pub sim: Simulation<N, D, T>,
    /// The finished points.
    pub summaries: Vec<ShearSummary>,
}

/// [`points`], with a checkpoint written after each point to `checkpoint` (when given) and
/// read back at the start, so that an interrupted sweep loses at most the point it was on.
/// A checkpoint made for other runs is an error naming the file.
pub fn resumable_points<N: Normal, D: Damping, T: Tangential>(
    law: ContactLaw<N, D, T>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    checkpoint: Option<&Path>,
    mut each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Vec<ShearSummary>, SimError> {
    if let Some(i) = inertial.iter().find(|i| !(i.is_finite() && **i > 0.0)) {
        return Err(SimError::Invalid(format!(
            "inertial number I = {i} must be positive"
        )));
    }
    let saved: Option<SweepCheckpoint<N, D, T>> = match checkpoint {
        Some(path) if path.exists() => {
            let saved: SweepCheckpoint<N, D, T> =
                crate::io::files::load_json(path, "a sweep checkpoint")?;
            if saved.template != *template || saved.inertial != inertial || *saved.sim.law() != law
            {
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
                law,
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
    for &target in &inertial[summaries.len()..] {
        let run = ShearRun {
            inertial: target,
            ..*template
        };
        let summary = shear(&mut sim, &run, preset)?;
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
        }
    }
    Ok(summaries)
}

/// `replicas` independent sweeps of the same points (packings from the seeds `template.seed`,
/// `+ 1`, ..., everything else the same), in parallel on the threads (each one's force loop on
/// the same pool), each [`resumable_points`] with its own checkpoint, `checkpoint(k)` for the
/// k-th; then each point's summaries combined ([`replicated`]). `each(k, summary)` sees every
/// replica's summaries as they come. The result does not depend on the number of threads.
pub fn replicated_points<N: Normal, D: Damping, T: Tangential>(
    law: ContactLaw<N, D, T>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    replicas: usize,
    checkpoint: impl Fn(usize) -> Option<std::path::PathBuf> + Sync,
    each: impl Fn(usize, &ShearSummary) + Sync,
) -> Result<Vec<Replicated>, SimError> {
    use rayon::prelude::*;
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
    let sweeps: Vec<Vec<ShearSummary>> = (0..replicas)
        .into_par_iter()
        .map(|k| {
            let run = ShearRun {
                seed: template.seed + k as u64,
                ..*template
            };
            resumable_points(law, preset, inertial, &run, checkpoint(k).as_deref(), |s| {
                each(k, s);
                Ok(())
            })
        })
        .collect::<Result<_, _>>()?;
    replicated_sweeps(&sweeps, inertial.len())
}
