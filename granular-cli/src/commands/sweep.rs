//! `granular sweep`: a sweep in I from one preparation.

use crate::args::*;
use crate::error::Error;
use crate::with_threads;
use granular_sim::presets::{Preset, PresetName};

#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: PresetName,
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
    #[arg(long, default_value_t = 1)]
    pub(crate) replicas: usize,
    #[command(flatten)]
    pub(crate) common: RunArgs,
}

pub(crate) fn run_sweep(args: &SweepArgs) -> Result<(), Error> {
    use granular_sim::protocol::shear::ShearRun;
    let preset = Preset::new(args.preset)?;
    if args.replicas == 0 {
        return Err(crate::error::invalid(
            "--replicas 0: at least one replica is needed",
        ));
    }
    let inertial = args.inertial.clone().unwrap_or_else(|| {
        if args.quick {
            vec![0.01, 0.03, 0.1, 0.3, 1.0]
        } else {
            (0..9)
                .map(|k| 10f64.powf(-2.0 + 0.25 * f64::from(k)))
                .collect()
        }
    });
    let template = ShearRun {
        particles: args
            .particles
            .unwrap_or(if args.quick { 300 } else { 1000 }),
        inertial: 0.0,
        transient_strain: 1.0,
        strain: args.strain.unwrap_or(if args.quick { 2.0 } else { 5.0 }),
        blocks: 5,
        seed: args.common.seed,
        dt_fraction: 0.02,
        max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let out = args.common.folder("sweep", preset.label());
    refuse_a_run_folder(&out, args.common.overwrite)?;
    granular_sim::io::files::check_writable_folder(&out)?;
    let table = with_threads(args.common.threads, || {
        preset.visit_law(crate::commands::run::Sweep {
            preset: &preset,
            inertial: &inertial,
            template: &template,
            replicas: args.replicas,
            out: &out,
        })?
    })?;
    print!("{table}");
    Ok(())
}
