//! A sweep in inertial number between rough walls, as the paper ran its steady states: each
//! point its own preparation and run ([`WallShearState`], the scene's walls, drag and measured
//! layer), resumable from a file of the finished points and from a checkpoint of the running
//! one.

use crate::SimError;
use crate::measure::summary::ShearSummary;
use crate::presets::Preset;
use crate::protocol::runner::{Monitor, WallShearCheckpoint, drive_units, load_unit_checkpoint};
use crate::protocol::shear::ShearRun;
use crate::protocol::sweep::{PointCheckpoints, point_checkpoint};
use crate::protocol::walls_shear::WallShearState;
use crate::simulation::Law;
use std::path::Path;

/// The finished points of a sweep between walls (each point starts from its own preparation,
/// so nothing else is needed to go on).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WallsSweepCheckpoint {
    /// The runs it was made for.
    pub template: ShearRun,
    /// The inertial numbers it was made for.
    pub inertial: Vec<f64>,
    /// The finished points.
    pub summaries: Vec<ShearSummary>,
}

/// Steady shear between walls at each I of `inertial`, each point from its own preparation of
/// `template`'s grains (seed and all) made of `law`, measured in `preset`'s middle layer with
/// its wall drag. With `checkpoint`, the finished points are saved there after each point and
/// read back at the start, and the running point is checkpointed beside it
/// ([`point_checkpoint`]) as `points` says; a file made for other runs is an error naming it,
/// a point checkpoint of another point is ignored. The summaries, or `None` where it halted as
/// asked.
pub fn walls_points(
    law: impl Into<Law>,
    preset: &Preset,
    inertial: &[f64],
    template: &ShearRun,
    checkpoint: Option<&Path>,
    points: PointCheckpoints,
    mut each: impl FnMut(&ShearSummary) -> Result<(), SimError>,
) -> Result<Option<Vec<ShearSummary>>, SimError> {
    let law: Law = law.into();
    crate::protocol::sweep::check_inertial(inertial)?;
    let mut summaries = match checkpoint {
        Some(path) if path.exists() => {
            let saved: WallsSweepCheckpoint =
                crate::io::files::load_json(path, "a sweep checkpoint between walls")?;
            if saved.template != *template || saved.inertial != inertial {
                return Err(SimError::input(
                    path,
                    "the checkpoint was made for other runs (grains, strain or I); remove it or \
                     choose another folder",
                ));
            }
            saved.summaries
        }
        _ => Vec::with_capacity(inertial.len()),
    };
    for summary in &summaries {
        each(summary)?;
    }
    for (index, &target) in inertial.iter().enumerate().skip(summaries.len()) {
        let run = ShearRun {
            inertial: target,
            ..*template
        };
        let file = checkpoint.map(point_checkpoint);
        let resumed = match &file {
            Some(f) if f.exists() => {
                let saved: WallShearCheckpoint = load_unit_checkpoint(f, &law)?;
                (saved.state.run == run && saved.sim.law() == law)
                    .then_some((saved.sim, saved.state))
            }
            _ => None,
        };
        let (mut sim, mut state) = match resumed {
            Some(running) => running,
            None => WallShearState::begin_in_cell(law.clone(), preset, &run)?,
        };
        let mut monitor = Monitor {
            checkpoint: file.clone(),
            checkpoint_every: points.every,
            halt_after: points
                .halt_after
                .and_then(|(p, k)| (p == index).then_some(k)),
            ..Monitor::quiet()
        };
        if !drive_units(&mut sim, &mut state, &mut monitor)? {
            return Ok(None);
        }
        let (summary, _) = state.summary(&sim)?;
        each(&summary)?;
        summaries.push(summary);
        if let Some(path) = checkpoint {
            crate::io::files::save_json(
                path,
                &WallsSweepCheckpoint {
                    template: *template,
                    inertial: inertial.to_vec(),
                    summaries: summaries.clone(),
                },
            )?;
            if let Some(f) = &file
                && f.exists()
            {
                std::fs::remove_file(f).map_err(|e| SimError::output(f, e))?;
            }
        }
    }
    Ok(Some(summaries))
}
