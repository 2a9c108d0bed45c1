//! `granular transient`: the step between rough walls, Eq. 6 against Eq. 7; checkpointed into
//! its run folder and resumable bit for bit.

use crate::args::*;
use crate::error::{Error, invalid};
use crate::with_threads;
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::runner::{
    Monitor, TransientCheckpoint, drive_transient, load_transient_checkpoint,
};
use granular_sim::protocol::transient::{TransientRun, TransientState};

#[derive(clap::Args)]
pub(crate) struct TransientArgs {
    /// Preset (ds1, ds2, ds3; the paper used ds1).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: PresetName,
    /// Inertial number of the pre-shear (default 0.001; 0.01 with --quick).
    #[arg(long)]
    pub(crate) from: Option<f64>,
    /// Inertial number after the step.
    #[arg(long, default_value_t = 0.5)]
    pub(crate) to: f64,
    /// Quick: 1000 grains, from I = 0.01.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Number of grains, walls included (default 1000 quick, 4000 otherwise).
    #[arg(long)]
    pub(crate) particles: Option<usize>,
    /// Strain recorded after the step.
    #[arg(long, default_value_t = 4.0)]
    pub(crate) strain: f64,
    /// Global damping rate (1/time) on the grains and the top wall.
    #[arg(long, default_value_t = 0.05)]
    pub(crate) damping: f64,
    /// Drag rate (1/time) on the top wall's vertical motion.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) wall_drag: f64,
    /// The most steps the run may take; a run that could take more is refused before it starts
    /// (default 1e8).
    #[arg(long)]
    pub(crate) max_steps: Option<u64>,
    /// Continue the run in the run folder from its checkpoint (give the flags that started
    /// it: flags that contradict the checkpoint are refused).
    #[arg(long)]
    pub(crate) resume: bool,
    /// Seconds of wall time between checkpoints (checkpoint.json in the run folder).
    #[arg(long, default_value_t = 60.0)]
    pub(crate) checkpoint_every: f64,
    /// Stop after writing this many checkpoints, as if interrupted (to test --resume).
    #[arg(long, hide = true)]
    pub(crate) halt_after: Option<usize>,
    #[command(flatten)]
    pub(crate) common: RunArgs,
}

impl TransientArgs {
    /// The run the flags describe.
    fn run(&self) -> TransientRun {
        let mut run =
            TransientRun::paper(
                self.particles
                    .unwrap_or(if self.quick { 1000 } else { 4000 }),
            );
        run.from = self.from.unwrap_or(if self.quick { 0.01 } else { 0.001 });
        run.to = self.to;
        run.strain = self.strain;
        run.seed = self.common.seed;
        run.global_damping = self.damping;
        run.wall_drag = self.wall_drag;
        run.max_steps = self.max_steps.unwrap_or(run.max_steps);
        run
    }
}

/// Refuse to continue a checkpoint whose run the flags contradict, naming each difference.
fn check_resumes(mine: &TransientRun, theirs: &TransientRun) -> Result<(), Error> {
    let (a, b) = (serde_json::to_value(mine), serde_json::to_value(theirs));
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) = (a, b) else {
        return Err(invalid("the transient's run cannot be compared"));
    };
    let differ: Vec<String> = a
        .iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| {
            let theirs = b.get(k).map_or("absent".to_string(), |t| t.to_string());
            format!("{k} = {v} (the checkpoint's: {theirs})")
        })
        .collect();
    if differ.is_empty() {
        Ok(())
    } else {
        Err(invalid(format!(
            "the flags contradict the checkpoint they would continue: {}",
            differ.join(", ")
        )))
    }
}

pub(crate) fn run_transient(args: &TransientArgs) -> Result<(), Error> {
    let preset = Preset::new(args.preset)?;
    let run = args.run();
    run.validate()?;
    run.check_steps(&preset)?;
    // The hidden --halt-after, which tests resuming, may checkpoint after every window.
    if args.halt_after.is_none() || args.checkpoint_every != 0.0 {
        granular_sim::limits::check_checkpoint_every(args.checkpoint_every)?;
    }
    let out = args.common.folder("transient", preset.label());
    granular_sim::io::files::check_writable_folder(&out)?;
    let checkpoint = out.join("checkpoint.json");
    let mut monitor = Monitor::quiet();
    monitor.checkpoint = Some(checkpoint.clone());
    monitor.checkpoint_every = std::time::Duration::from_secs_f64(args.checkpoint_every);
    monitor.halt_after = args.halt_after;
    let record = with_threads(args.common.threads, || {
        let (mut sim, mut state) = if args.resume {
            let TransientCheckpoint { sim, state, .. } = load_transient_checkpoint(&checkpoint)?;
            check_resumes(&run, &state.run)?;
            (sim, state)
        } else {
            TransientState::begin(&preset, &run)?
        };
        Ok::<_, Error>(drive_transient(&mut sim, &mut state, &mut monitor)?)
    })?;
    let Some(record) = record else {
        eprintln!(
            "granular transient: halted after {} checkpoint(s); continue with the same flags and --resume",
            args.halt_after.unwrap_or(0)
        );
        return Ok(());
    };
    let report = verification::transient::analyse(&record)?;
    print!("{}", crate::report::transient::write(&report, &out)?);
    Ok(())
}
