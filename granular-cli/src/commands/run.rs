//! `granular run SCENE`: whatever the scene's `[protocol]` says, with its grains, material and
//! run keys: one shear run (as `granular shear --scene SCENE`), a sweep in I, or the transient.

use crate::args::refuse_a_run_folder;
use crate::commands::shear::{ShearArgs, run_shear, write_file};
use crate::error::Error;
use crate::with_threads;
use granular_sim::SimError;
use granular_sim::io::protocol::Protocol;
use granular_sim::io::scene::Scene;
use granular_sim::presets::Preset;
use granular_sim::protocol::runner::Monitor;
use granular_sim::protocol::shear::ShearRun;
use granular_sim::simulation::Law;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct SceneRunArgs {
    /// The scene: a TOML file with the run's keys, its own [material], [grains] and [cell]
    /// tables where it does not take a preset's, and its [protocol] (docs/usage.md lists every
    /// key).
    scene: PathBuf,
    /// Run folder: the resolved scene, checkpoints, the summary and the other outputs (default
    /// runs/PROTOCOL-LABEL for a sweep or a transient).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write into an --out folder that already holds a run.
    #[arg(long)]
    overwrite: bool,
    /// Seconds of wall time between checkpoints (with --out; default the scene's
    /// output.checkpoint_every, else 60).
    #[arg(long)]
    checkpoint_every: Option<f64>,
    /// Write a LAMMPS-style dump (dump.lammpstrj in the run folder) every EVERY steps (shear).
    #[arg(long, value_name = "EVERY")]
    dump: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// One JSON summary object (shear), one JSON object an impact (collide).
    #[arg(long)]
    json: bool,
}

pub(crate) fn run_scene(args: &SceneRunArgs) -> Result<(), Error> {
    let scene = Scene::read(&args.scene)?;
    let refuse = |what: &str| {
        Err(crate::error::invalid(format!(
            "{what} with [protocol] kind = \"{}\": that option is for a shear run",
            scene.protocol.name()
        )))
    };
    match &scene.protocol {
        Protocol::Shear => run_shear(&ShearArgs {
            scene: Some(args.scene.clone()),
            preset: None,
            inertial: None,
            particles: None,
            strain: None,
            blocks: None,
            seed: None,
            dt_fraction: None,
            threads: None,
            max_steps: None,
            overwrite: args.overwrite,
            boundary: None,
            out: args.out.clone(),
            resume: None,
            checkpoint_every: args.checkpoint_every,
            halt_after: None,
            dump: args.dump,
            quiet: args.quiet,
            json: args.json,
            replicas: 1,
        }),
        _ if args.dump.is_some() => refuse("--dump"),
        Protocol::Collide { .. } => {
            let preset = scene.setup()?;
            let spec = scene.protocol.collision_table(&preset).ok_or_else(|| {
                crate::error::invalid("[protocol] kind = \"collide\" gave no collision table")
            })?;
            let out = folder(args, &scene, &preset);
            refuse_a_run_folder(&out, args.overwrite)?;
            write_file(&out, "scene.toml", &scene.to_toml()?)?;
            crate::commands::collide::scene_table(&scene, &spec, &out, args.json)
        }
        _ if args.json => refuse("--json"),
        Protocol::Sweep { inertial, replicas } => {
            let preset = scene.setup()?;
            let out = folder(args, &scene, &preset);
            refuse_a_run_folder(&out, args.overwrite)?;
            write_file(&out, "scene.toml", &scene.to_toml()?)?;
            let template = ShearRun {
                inertial: 0.0,
                ..scene.run()
            };
            let table = with_threads(scene.threads, || {
                (Sweep {
                    preset: &preset,
                    inertial,
                    template: &template,
                    replicas: *replicas,
                    scene: &scene.identity()?,
                    out: &out,
                })
                .run(preset.contact_law()?)?
            })?;
            print!("{table}");
            Ok(())
        }
        Protocol::Transient { .. } => {
            let preset = scene.setup()?;
            let run = scene.transient()?.ok_or_else(|| {
                crate::error::invalid("[protocol] kind = \"transient\" gave no transient run")
            })?;
            let out = folder(args, &scene, &preset);
            refuse_a_run_folder(&out, args.overwrite)?;
            let seconds = args
                .checkpoint_every
                .unwrap_or(scene.output.checkpoint_seconds());
            granular_sim::limits::check_checkpoint_every(seconds)?;
            // Labelled as `granular transient` labels it: the scene resolved as its run.
            let scene = scene.as_transient(&run);
            let mut monitor = Monitor::quiet();
            monitor.checkpoint_every = std::time::Duration::from_secs_f64(seconds);
            crate::commands::transient::transient(
                &preset,
                &run,
                &scene,
                &out,
                false,
                scene.threads,
                monitor,
            )?;
            Ok(())
        }
    }
}

/// The run folder: `--out`, or `runs/PROTOCOL-LABEL`.
fn folder(args: &SceneRunArgs, scene: &Scene, preset: &Preset) -> PathBuf {
    args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!("runs/{}-{}", scene.protocol.name(), preset.label()))
    })
}

/// [`crate::report::sweep::sweep`] with the scene's law compiled.
pub(crate) struct Sweep<'a> {
    pub(crate) preset: &'a Preset,
    pub(crate) inertial: &'a [f64],
    pub(crate) template: &'a ShearRun,
    pub(crate) replicas: usize,
    /// The sweep's scene identity.
    pub(crate) scene: &'a str,
    pub(crate) out: &'a std::path::Path,
}

impl Sweep<'_> {
    /// Run it with the scene's law.
    pub(crate) fn run(self, law: Law) -> Result<Result<String, Error>, SimError> {
        Ok(crate::report::sweep::sweep(
            law,
            self.preset,
            self.inertial,
            self.template,
            self.replicas,
            self.scene,
            self.out,
        ))
    }
}
