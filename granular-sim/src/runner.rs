//! Driving a shear run: progress on stderr, dumps, and checkpoints that `--resume` continues
//! from bit for bit (a checkpoint holds the whole simulation and the run's running sums; saving
//! one does not touch the state).

use crate::SimError;
use crate::dump::Dump;
use crate::files::{load_json, save_json};
use crate::shear::{ShearState, ShearSummary, Stage};
use crate::simulation::Simulation;
use granular_core::{Hertz, HistorySpring, Viscoelastic};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The simulation the presets describe.
pub type PresetSimulation = Simulation<Hertz, Viscoelastic, HistorySpring>;

/// A checkpoint of a shear run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ShearCheckpoint {
    /// The simulation, whole.
    pub sim: PresetSimulation,
    /// Where the run stands.
    pub state: ShearState,
}

/// A checkpoint borrowed from the running state (serializes as [`ShearCheckpoint`]).
#[derive(serde::Serialize)]
struct CheckpointRef<'a> {
    sim: &'a PresetSimulation,
    state: &'a ShearState,
}

/// Read a checkpoint of a shear run.
pub fn load_checkpoint(path: &Path) -> Result<ShearCheckpoint, SimError> {
    load_json(path, "a shear checkpoint")
}

/// What watches a run.
#[derive(Debug)]
pub struct Monitor {
    /// Checkpoint file, if any.
    pub checkpoint: Option<PathBuf>,
    /// Wall time between checkpoints.
    pub checkpoint_every: Duration,
    /// Stop (as if interrupted) after this many checkpoints: how resuming is tested.
    pub halt_after: Option<usize>,
    /// Dump file, if any.
    pub dump: Option<Dump>,
    /// Progress bar (hidden with `--quiet` or when stderr is not a terminal).
    pub progress: ProgressBar,
}

impl Monitor {
    /// No checkpoints, no dump, no progress bar.
    pub fn quiet() -> Self {
        Self {
            checkpoint: None,
            checkpoint_every: Duration::from_secs(60),
            halt_after: None,
            dump: None,
            progress: ProgressBar::hidden(),
        }
    }

    /// A progress bar with the elapsed time and ETA on stderr, labelled `label`.
    pub fn bar(label: &str) -> ProgressBar {
        let bar = ProgressBar::new(1000);
        if let Ok(style) = ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {wide_bar} {percent:>3}% ETA {eta}",
        ) {
            bar.set_style(style);
        }
        bar.set_message(label.to_string());
        bar
    }
}

/// How a driven run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Finished, with its summary.
    Finished(Box<ShearSummary>),
    /// Stopped after the requested number of checkpoints.
    Halted,
}

/// Drive `state` on `sim` to the end (or to the requested halt), with dumps, progress and
/// checkpoints.
pub fn drive(
    sim: &mut PresetSimulation,
    state: &mut ShearState,
    monitor: &mut Monitor,
) -> Result<Outcome, SimError> {
    let mut last_checkpoint = Instant::now();
    let mut written = 0;
    // The first frame where a run starts (a resumed run's dump already has it).
    if let Some(dump) = &mut monitor.dump
        && state.stage == Stage::Transient
        && state.progress() == 0.0
    {
        dump.write(sim)?;
    }
    while state.stage != Stage::Done {
        let (steps, measuring) = (sim.steps, state.stage == Stage::Measuring);
        let started = Instant::now();
        state.advance(sim)?;
        if measuring {
            state.measuring_seconds += started.elapsed().as_secs_f64();
        }
        if sim.steps != steps {
            if let Some(dump) = &mut monitor.dump {
                dump.maybe_write(sim)?;
            }
            if sim.steps % 500 == 0 {
                monitor
                    .progress
                    .set_position((1000.0 * state.progress()) as u64);
            }
        }
        if let Some(path) = &monitor.checkpoint
            && last_checkpoint.elapsed() >= monitor.checkpoint_every
        {
            save_json(path, &CheckpointRef { sim, state })?;
            last_checkpoint = Instant::now();
            written += 1;
            if monitor.halt_after.is_some_and(|k| written >= k) {
                return Ok(Outcome::Halted);
            }
        }
    }
    monitor.progress.finish_and_clear();
    Ok(Outcome::Finished(Box::new(state.summary(sim)?)))
}
