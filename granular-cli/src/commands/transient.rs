//! `granular transient`: the step between rough walls, Eq. 6 against Eq. 7; checkpointed into
//! its run folder and resumable bit for bit.

use crate::args::*;
use crate::error::{Error, invalid};
use crate::with_threads;
use granular_sim::SimError;
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::runner::{
    Monitor, TransientCheckpoint, drive_transient, load_unit_checkpoint,
};
use granular_sim::protocol::transient::{TransientRecord, TransientRun, TransientState};
use granular_sim::simulation::Law;
use std::path::Path;

#[derive(clap::Args)]
pub(crate) struct TransientArgs {
    /// A scene file (TOML): its grains, material and run keys, and its transient where its
    /// [protocol] is one (kind = "transient"); the flags given override it.
    #[arg(long, conflicts_with_all = ["preset", "quick"])]
    pub(crate) scene: Option<std::path::PathBuf>,
    /// Preset (ds1, ds2, ds3; default ds1, the paper's).
    #[arg(long, value_parser = named::<PresetName>())]
    pub(crate) preset: Option<PresetName>,
    /// Inertial number of the pre-shear (default 0.001; 0.01 with --quick).
    #[arg(long)]
    pub(crate) from: Option<f64>,
    /// Inertial number after the step (default 0.5).
    #[arg(long)]
    pub(crate) to: Option<f64>,
    /// Quick: 1000 grains, from I = 0.01.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Number of grains, walls included (default 1000 quick, 4000 otherwise).
    #[arg(long)]
    pub(crate) particles: Option<usize>,
    /// Strain recorded after the step (default 4).
    #[arg(long)]
    pub(crate) strain: Option<f64>,
    /// Global damping rate on the grains and the top wall, in units of the inverse time scale
    /// (default 0.05).
    #[arg(long)]
    pub(crate) damping: Option<f64>,
    /// Drag rate on the top wall's vertical motion, in units of the inverse time scale
    /// (default 1).
    #[arg(long)]
    pub(crate) wall_drag: Option<f64>,
    /// The most steps the run may take; a run that could take more is refused before it starts
    /// (default 1e8).
    #[arg(long)]
    pub(crate) max_steps: Option<u64>,
    /// Continue the run in the run folder from its checkpoint (give the flags that started
    /// it: flags that contradict the checkpoint are refused).
    #[arg(long)]
    pub(crate) resume: bool,
    /// Seconds of wall time between checkpoints (checkpoint.json in the run folder; default
    /// the scene's output.checkpoint_every, else 60).
    #[arg(long)]
    pub(crate) checkpoint_every: Option<f64>,
    /// Stop after writing this many checkpoints, as if interrupted (to test --resume).
    #[arg(long, hide = true)]
    pub(crate) halt_after: Option<usize>,
    #[command(flatten)]
    pub(crate) common: RunArgs,
}

impl TransientArgs {
    /// The run without a scene: the paper's at 4000 grains from I = 0.001 (1000 grains from
    /// 0.01 with --quick).
    fn default_run(&self) -> TransientRun {
        let mut run = TransientRun::paper(if self.quick { 1000 } else { 4000 });
        if self.quick {
            run.from = 0.01;
        }
        run
    }

    /// `base` with the flags given put over it.
    fn run(&self, base: TransientRun) -> TransientRun {
        TransientRun {
            particles: self.particles.unwrap_or(base.particles),
            from: self.from.unwrap_or(base.from),
            to: self.to.unwrap_or(base.to),
            strain: self.strain.unwrap_or(base.strain),
            seed: self.common.seed.unwrap_or(base.seed),
            global_damping: self.damping.unwrap_or(base.global_damping),
            wall_drag: self.wall_drag.unwrap_or(base.wall_drag),
            max_steps: self.max_steps.unwrap_or(base.max_steps),
            ..base
        }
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
    use granular_sim::io::scene::Scene;
    let scene = args.scene.as_deref().map(Scene::read).transpose()?;
    let (preset, base, scene) = match scene {
        Some(scene) => {
            // The scene's transient, or its run keys with the transient's defaults.
            let base = match scene.transient()? {
                Some(run) => run,
                None => TransientRun {
                    seed: scene.seed,
                    dt_fraction: scene.dt_fraction,
                    max_steps: scene.max_steps,
                    ..TransientRun::paper(scene.particles)
                },
            };
            (scene.setup()?, base, scene)
        }
        None => {
            let name = args.preset.unwrap_or(PresetName::Ds1);
            let scene = Scene {
                preset: name,
                ..Default::default()
            };
            (Preset::new(name)?, args.default_run(), scene)
        }
    };
    let run = args.run(base);
    // The run as a scene, flags included, checked whole (a scene without the ledger is refused).
    let scene = scene.as_transient(&run);
    scene.validate()?;
    // The hidden --halt-after, which tests resuming, may checkpoint after every window.
    let seconds = args
        .checkpoint_every
        .unwrap_or(scene.output.checkpoint_seconds());
    if args.halt_after.is_none() || seconds != 0.0 {
        granular_sim::limits::check_checkpoint_every(seconds)?;
    }
    let out = args.common.folder("transient", preset.label());
    if !args.resume {
        refuse_a_run_folder(&out, args.common.overwrite)?;
    }
    let mut monitor = Monitor::quiet();
    monitor.checkpoint_every = std::time::Duration::from_secs_f64(seconds);
    monitor.halt_after = args.halt_after;
    let threads = args.common.threads.unwrap_or(scene.threads);
    let done = transient(&preset, &run, &scene, &out, args.resume, threads, monitor)?;
    if !done {
        eprintln!(
            "granular transient: halted after {} checkpoint(s); continue with the same flags and --resume",
            args.halt_after.unwrap_or(0)
        );
    }
    Ok(())
}

/// The transient `run` of `preset`'s grains and law on `threads`, checkpointed into `out` (and
/// continued from its checkpoint with `resume`), its report written there and printed: `false`
/// when it halted after the monitor's checkpoints.
pub(crate) fn transient(
    preset: &Preset,
    run: &TransientRun,
    scene: &granular_sim::io::scene::Scene,
    out: &Path,
    resume: bool,
    threads: usize,
    mut monitor: Monitor,
) -> Result<bool, Error> {
    run.validate()?;
    run.check_steps(preset)?;
    granular_sim::io::files::check_writable_folder(out)?;
    // The folder's scene.toml, written once the run is known to be valid, by the invocation
    // that begins it (a resumption's flags must be the checkpoint's).
    if !resume {
        crate::commands::shear::write_file(out, "scene.toml", &scene.to_toml()?)?;
    }
    monitor.checkpoint = Some(out.join("checkpoint.json"));
    let record = with_threads(threads, || {
        (Transient {
            preset,
            run,
            resume,
            monitor: &mut monitor,
        })
        .run(preset.contact_law()?)?
    })?;
    let Some(record) = record else {
        return Ok(false);
    };
    let report = verification::transient::analyse(&record)?;
    print!(
        "{}",
        crate::report::transient::write(&report, &scene.identity()?, out)?
    );
    Ok(true)
}

/// The transient with the scene's law compiled: its record, or `None` when halted.
struct Transient<'a> {
    preset: &'a Preset,
    run: &'a TransientRun,
    resume: bool,
    monitor: &'a mut Monitor,
}

impl Transient<'_> {
    /// Run it with the scene's law.
    pub(crate) fn run(self, law: Law) -> Result<Result<Option<TransientRecord>, Error>, SimError> {
        let begun = match (self.resume, &self.monitor.checkpoint) {
            (true, Some(path)) => load_unit_checkpoint::<TransientState>(path, &law).and_then(
                |TransientCheckpoint { sim, state, .. }| {
                    if sim.law() != law {
                        return Err(SimError::input(
                            path,
                            "the checkpoint's contact law is not the run's",
                        ));
                    }
                    Ok((sim, state))
                },
            ),
            _ => TransientState::begin_with(law, self.preset, self.run),
        };
        let (mut sim, mut state) = match begun {
            Ok(begun) => begun,
            Err(e) => return Ok(Err(e.into())),
        };
        if self.resume
            && let Err(e) = check_resumes(self.run, &state.run)
        {
            return Ok(Err(e));
        }
        Ok(drive_transient(&mut sim, &mut state, self.monitor).map_err(Error::from))
    }
}
