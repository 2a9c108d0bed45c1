//! Driving a shear run: progress reported to the caller, dumps, and checkpoints that a resumed
//! run continues from bit for bit (a checkpoint holds the whole simulation and the run's running
//! sums; saving one does not touch the state).

use crate::SimError;
use crate::io::dump::Dump;
use crate::io::files::save_json;
use crate::measure::summary::ShearSummary;
use crate::protocol::shear::{ShearState, Stage};
use crate::protocol::transient::{TransientRecord, TransientState};
use crate::protocol::walls_shear::WallShearState;
use crate::simulation::{Law, Simulation};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The checkpoint format this version writes: 3 saves the law's model names with it (the
/// simulation is not generic over its law: `law.models` names the kernel to rebuild); 2 added
/// the format, the run's preset and its step budget to format 1 (granular 0.1.0, which wrote no
/// number). All three are read: a checkpoint of formats 1 and 2 as a simulation of the law its
/// run expects, as those versions read it.
pub const CHECKPOINT_FORMAT: u32 = 3;

fn first_format() -> u32 {
    1
}

/// A checkpoint of a shear run of the law `ContactLaw` (the presets' by default).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ShearCheckpoint {
    /// The format ([`CHECKPOINT_FORMAT`]; 1 where a file has none).
    #[serde(default = "first_format")]
    pub format: u32,
    /// The simulation, whole.
    pub sim: Simulation,
    /// Where the run stands.
    pub state: ShearState,
}

/// A run that advances in units (a chunk of settling, a block, a window) and can be checkpointed
/// between them: the walls' shear and the transient.
pub trait Unitwise: serde::Serialize + serde::de::DeserializeOwned {
    /// One unit of the run.
    fn advance(&mut self, sim: &mut Simulation) -> Result<(), SimError>;
    /// Whether the run is over.
    fn finished(&self) -> bool;
    /// Fraction of the run done, 0 to 1.
    fn progress(&self) -> f64;
    /// Check a state read from a checkpoint against its simulation.
    fn validate(&self, sim: &Simulation) -> Result<(), SimError>;
}

/// A checkpoint of a [`Unitwise`] run of the law `ContactLaw` (the presets' by default).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "S: serde::Serialize",
    deserialize = "S: serde::de::DeserializeOwned"
))]
pub struct Checkpoint<S> {
    /// The format ([`CHECKPOINT_FORMAT`]).
    #[serde(default = "first_format")]
    pub format: u32,
    /// The simulation, whole.
    pub sim: Simulation,
    /// Where the run stands.
    pub state: S,
}

/// A checkpoint of a transient.
pub type TransientCheckpoint = Checkpoint<TransientState>;

/// A checkpoint of a shear run between walls.
pub type WallShearCheckpoint = Checkpoint<WallShearState>;

/// Read a checkpoint of a [`Unitwise`] run of `law` and check it whole, as [`load_checkpoint`]
/// does.
pub fn load_unit_checkpoint<S: Unitwise>(
    path: &Path,
    law: &Law,
) -> Result<Checkpoint<S>, SimError> {
    let value = read_checkpoint(path, law)?;
    let checkpoint: Checkpoint<S> = serde_json::from_value(value)
        .map_err(|e| SimError::input(path, format!("not a checkpoint of this run: {e}")))?;
    let refuse = |e: SimError| SimError::input(path, e);
    checkpoint.sim.validate().map_err(refuse)?;
    checkpoint.state.validate(&checkpoint.sim).map_err(refuse)?;
    Ok(checkpoint)
}

/// Read a checkpoint of a transient of `law` ([`load_unit_checkpoint`]).
pub fn load_transient_checkpoint(path: &Path, law: &Law) -> Result<TransientCheckpoint, SimError> {
    load_unit_checkpoint(path, law)
}

/// A checkpoint's JSON, its format checked, a simulation of an older format brought to the
/// current one as a simulation of `law` ([`Law::upgrade_saved`]).
fn read_checkpoint(path: &Path, law: &Law) -> Result<serde_json::Value, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
    parse_value(&text, path, law)
}

/// [`read_checkpoint`] of a checkpoint's text.
fn parse_value(text: &str, path: &Path, law: &Law) -> Result<serde_json::Value, SimError> {
    let mut value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| SimError::input(path, format!("not a checkpoint: {e}")))?;
    upgrade_checkpoint(&mut value, law).map_err(|e| SimError::input(path, e))?;
    Ok(value)
}

/// Check a checkpoint's stated format (1 where it states none) and bring an older one's
/// simulation to the current format as a simulation of `law`.
fn upgrade_checkpoint(value: &mut serde_json::Value, law: &Law) -> Result<(), SimError> {
    let format = match value.get("format") {
        None => first_format(),
        Some(f) => f
            .as_u64()
            .and_then(|f| u32::try_from(f).ok())
            .ok_or_else(|| SimError::Invalid(format!("format = {f}: not a format number")))?,
    };
    check_format(format)?;
    if format < CHECKPOINT_FORMAT {
        if let Some(sim) = value.get_mut("sim") {
            law.upgrade_saved(sim);
        }
        if let Some(fields) = value.as_object_mut() {
            fields.insert("format".into(), CHECKPOINT_FORMAT.into());
        }
    }
    Ok(())
}

fn check_format(format: u32) -> Result<(), SimError> {
    if (1..=CHECKPOINT_FORMAT).contains(&format) {
        Ok(())
    } else {
        Err(SimError::Invalid(format!(
            "checkpoint format {format} is not one this version reads (1 to {CHECKPOINT_FORMAT})"
        )))
    }
}

/// Drive a [`Unitwise`] run to its end (`true`) or to the requested halt (`false`), with
/// progress and a checkpoint after a unit once `checkpoint_every` has passed.
pub fn drive_units<S: Unitwise>(
    sim: &mut Simulation,
    state: &mut S,
    monitor: &mut Monitor,
) -> Result<bool, SimError> {
    let mut last_checkpoint = Instant::now();
    let mut written = 0;
    while !state.finished() {
        state.advance(sim)?;
        monitor.progress.update(state.progress());
        if let Some(path) = &monitor.checkpoint
            && last_checkpoint.elapsed() >= monitor.checkpoint_every
        {
            save_json(
                path,
                &UnitRef {
                    format: CHECKPOINT_FORMAT,
                    sim,
                    state: &*state,
                },
            )?;
            last_checkpoint = Instant::now();
            written += 1;
            if monitor.halt_after.is_some_and(|k| written >= k) {
                return Ok(false);
            }
        }
    }
    monitor.progress.finish();
    Ok(true)
}

/// Drive a transient ([`drive_units`]): its record, or `None` when halted.
pub fn drive_transient(
    sim: &mut Simulation,
    state: &mut TransientState,
    monitor: &mut Monitor,
) -> Result<Option<TransientRecord>, SimError> {
    if drive_units(sim, state, monitor)? {
        Ok(Some(state.record(sim)?))
    } else {
        Ok(None)
    }
}

/// The presets' transient with its checkpoint in `monitor.checkpoint` (required), resumed from
/// it where the file exists: its record, or `None` where it halted as `monitor` asks. A
/// checkpoint of another run is refused naming the file. The finished run is checkpointed too,
/// so that calling again reads the record back without running it.
pub fn resumable_transient(
    preset: &crate::presets::Preset,
    run: &crate::protocol::transient::TransientRun,
    monitor: &mut Monitor,
) -> Result<Option<TransientRecord>, SimError> {
    let file = monitor
        .checkpoint
        .clone()
        .ok_or_else(|| SimError::Invalid("a resumable transient needs a checkpoint file".into()))?;
    let (mut sim, mut state) = if file.exists() {
        let TransientCheckpoint { sim, state, .. } =
            load_transient_checkpoint(&file, &preset.contact_law()?)?;
        let walls = sim.walls().map(|w| w.bottom_surface);
        if state.run != *run || sim.law() != preset.law()? || walls != Some(preset.wall_thickness) {
            return Err(SimError::input(
                &file,
                "the checkpoint was made for another transient (grains, law, walls, rates or \
                 strains); remove it or choose another folder",
            ));
        }
        (sim, state)
    } else {
        TransientState::begin(preset, run)?
    };
    let begun_finished = state.finished();
    let Some(record) = drive_transient(&mut sim, &mut state, monitor)? else {
        return Ok(None);
    };
    if !begun_finished {
        save_json(
            &file,
            &UnitRef {
                format: CHECKPOINT_FORMAT,
                sim: &sim,
                state: &state,
            },
        )?;
    }
    Ok(Some(record))
}

#[derive(serde::Serialize)]
struct UnitRef<'a, S> {
    format: u32,
    sim: &'a Simulation,
    state: &'a S,
}

/// A checkpoint borrowed from the running state (serializes as [`ShearCheckpoint`]).
#[derive(serde::Serialize)]
struct CheckpointRef<'a> {
    format: u32,
    sim: &'a Simulation,
    state: &'a ShearState,
}

/// Read a checkpoint of a shear run of `law` and check it whole ([`Simulation::validate`],
/// [`ShearState::validate`], the format): a checkpoint that fails is refused with what failed.
/// One of an older format is read as a simulation of `law`'s models; the caller compares the
/// law read with its own.
pub fn load_checkpoint(path: &Path, law: &Law) -> Result<ShearCheckpoint, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
    parse_checkpoint(&text, path, law)
}

/// [`load_checkpoint`] of a checkpoint's text (`path` names it in errors).
pub fn parse_checkpoint(text: &str, path: &Path, law: &Law) -> Result<ShearCheckpoint, SimError> {
    let value = parse_value(text, path, law)?;
    let mut checkpoint: ShearCheckpoint = serde_json::from_value(value)
        .map_err(|e| SimError::input(path, format!("not a shear checkpoint: {e}")))?;
    let refuse = |e: SimError| SimError::input(path, e);
    checkpoint.sim.validate().map_err(refuse)?;
    checkpoint.state.validate(&checkpoint.sim).map_err(refuse)?;
    // Whether the contacts book the ledger is the run's (the simulation does not store it): a
    // run without it resumes without it.
    checkpoint.sim.set_ledger(checkpoint.state.run.ledger);
    Ok(checkpoint)
}

/// What a driven run tells its caller as it goes (a progress bar, a log line).
pub trait Progress: Send {
    /// The run is `fraction` (0 to 1) done.
    fn update(&mut self, fraction: f64);
    /// The run finished.
    fn finish(&mut self) {}
}

/// Progress nobody watches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn update(&mut self, _: f64) {}
}

/// What watches a run.
pub struct Monitor {
    /// Checkpoint file, if any.
    pub checkpoint: Option<PathBuf>,
    /// Wall time between checkpoints.
    pub checkpoint_every: Duration,
    /// Stop (as if interrupted) after this many checkpoints: how resuming is tested.
    pub halt_after: Option<usize>,
    /// Dump file, if any.
    pub dump: Option<Dump>,
    /// Told the run's progress every 500 steps.
    pub progress: Box<dyn Progress>,
}

impl std::fmt::Debug for Monitor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Monitor")
            .field("checkpoint", &self.checkpoint)
            .field("checkpoint_every", &self.checkpoint_every)
            .field("halt_after", &self.halt_after)
            .field("dump", &self.dump)
            .finish_non_exhaustive()
    }
}

impl Monitor {
    /// No checkpoints, no dump, no progress.
    pub fn quiet() -> Self {
        Self {
            checkpoint: None,
            checkpoint_every: Duration::from_secs(60),
            halt_after: None,
            dump: None,
            progress: Box::new(Silent),
        }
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
    sim: &mut Simulation,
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
        let (steps, measuring) = (sim.steps(), state.stage == Stage::Measuring);
        let started = Instant::now();
        state.advance(sim)?;
        if measuring {
            state.measuring_seconds += started.elapsed().as_secs_f64();
        }
        if sim.steps() != steps {
            if let Some(dump) = &mut monitor.dump {
                dump.maybe_write(sim)?;
            }
            if sim.steps() % 500 == 0 {
                monitor.progress.update(state.progress());
            }
        }
        if let Some(path) = &monitor.checkpoint
            && last_checkpoint.elapsed() >= monitor.checkpoint_every
        {
            save_json(
                path,
                &CheckpointRef {
                    format: CHECKPOINT_FORMAT,
                    sim,
                    state,
                },
            )?;
            last_checkpoint = Instant::now();
            written += 1;
            if monitor.halt_after.is_some_and(|k| written >= k) {
                return Ok(Outcome::Halted);
            }
        }
    }
    monitor.progress.finish();
    Ok(Outcome::Finished(Box::new(state.summary(sim)?)))
}
