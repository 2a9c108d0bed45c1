//! `granular sweep`: a sweep in I from one preparation.

use crate::args::*;
use crate::error::Error;
use crate::with_threads;
use granular_sim::presets::{Preset, PresetName};

#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// A TOML scene: its grains, material and run keys (and its [protocol]'s inertial numbers
    /// and replicas, where it is a sweep); the flags override them.
    #[arg(long, conflicts_with_all = ["preset", "quick"])]
    pub(crate) scene: Option<std::path::PathBuf>,
    /// Preset (ds1, ds2, ds3; default ds1).
    #[arg(long, value_parser = named::<PresetName>())]
    pub(crate) preset: Option<PresetName>,
    /// Inertial numbers (default log-spaced from 0.01 to 1).
    #[arg(long, value_delimiter = ',')]
    pub(crate) inertial: Option<Vec<f64>>,
    /// A quick sweep: 300 grains, I = 0.01, 0.03, 0.1, 0.3, 1, strain 2 per point.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Number of grains (default 300 quick, 1000 otherwise).
    #[arg(long)]
    pub(crate) particles: Option<usize>,
    /// Strain measured per point (default 2 quick, 5 otherwise).
    #[arg(long)]
    pub(crate) strain: Option<f64>,
    /// Independent sweeps from the packings of seeds SEED, SEED+1, ..., run in parallel on the
    /// threads and combined point by point: sweep.csv gives each mean's block error (`_err`)
    /// and the error across the replicas (`_replica_err`).
    /// Default 1 (or the scene's).
    #[arg(long)]
    pub(crate) replicas: Option<usize>,
    #[command(flatten)]
    pub(crate) common: RunArgs,
}

pub(crate) fn run_sweep(args: &SweepArgs) -> Result<(), Error> {
    use granular_sim::io::protocol::Protocol;
    use granular_sim::protocol::shear::ShearRun;
    let scene = args
        .scene
        .as_deref()
        .map(granular_sim::io::scene::Scene::read)
        .transpose()?;
    if let Some(scene) = &scene
        && scene.boundary != granular_sim::state::boundary::BoundaryKind::LeesEdwards
    {
        return Err(crate::error::invalid(format!(
            "a scene with boundary = \"{}\": sweeps run between Lees-Edwards images at constant \
             sigma_yy only (not yet between walls or at constant volume)",
            scene.boundary
        )));
    }
    let preset = match &scene {
        Some(scene) => scene.setup()?,
        None => Preset::new(args.preset.unwrap_or(PresetName::Ds1))?,
    };
    let (scene_inertial, scene_replicas) = match scene.as_ref().map(|s| &s.protocol) {
        Some(Protocol::Sweep { inertial, replicas }) => (Some(inertial.clone()), Some(*replicas)),
        _ => (None, None),
    };
    let replicas = args.replicas.or(scene_replicas).unwrap_or(1);
    if replicas == 0 {
        return Err(crate::error::invalid(
            "--replicas 0: at least one replica is needed",
        ));
    }
    let inertial = args.inertial.clone().or(scene_inertial).unwrap_or_else(|| {
        if args.quick {
            vec![0.01, 0.03, 0.1, 0.3, 1.0]
        } else {
            (0..9)
                .map(|k| 10f64.powf(-2.0 + 0.25 * f64::from(k)))
                .collect()
        }
    });
    let defaults = match &scene {
        Some(scene) => scene.run(),
        None => ShearRun {
            particles: if args.quick { 300 } else { 1000 },
            inertial: 0.0,
            transient_strain: 1.0,
            strain: if args.quick { 2.0 } else { 5.0 },
            blocks: 5,
            seed: 1,
            dt_fraction: 0.02,
            max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
            ledger: true,
        },
    };
    let template = ShearRun {
        particles: args.particles.unwrap_or(defaults.particles),
        inertial: 0.0,
        strain: args.strain.unwrap_or(defaults.strain),
        seed: args.common.seed.unwrap_or(defaults.seed),
        ..defaults
    };
    let threads = args
        .common
        .threads
        .or(scene.as_ref().map(|s| s.threads))
        .unwrap_or(1);
    let out = args.common.folder("sweep", preset.label());
    refuse_a_run_folder(&out, args.common.overwrite)?;
    granular_sim::io::files::check_writable_folder(&out)?;
    // The resolved scene, flags included: what the folder and every row are labelled with.
    let resolved = scene
        .clone()
        .unwrap_or_else(|| granular_sim::io::scene::Scene {
            preset: args.preset.unwrap_or(PresetName::Ds1),
            ..Default::default()
        })
        .as_sweep(&template, &inertial, replicas);
    crate::commands::shear::write_file(&out, "scene.toml", &resolved.to_toml()?)?;
    let table = with_threads(threads, || {
        (crate::commands::run::Sweep {
            preset: &preset,
            inertial: &inertial,
            template: &template,
            replicas,
            scene: &resolved.identity()?,
            out: &out,
        })
        .run(preset.contact_law()?)?
    })?;
    print!("{table}");
    Ok(())
}
