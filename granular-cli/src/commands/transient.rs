//! `granular transient`: the step between rough walls, Eq. 6 against Eq. 7.

use crate::args::*;
use crate::error::Error;
use crate::with_threads;
use granular_sim::presets::{Preset, PresetName};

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
    #[command(flatten)]
    pub(crate) common: RunArgs,
}

pub(crate) fn run_transient(args: &TransientArgs) -> Result<(), Error> {
    use granular_sim::protocol::transient::TransientRun;
    use verification::transient::transient;
    let preset = Preset::new(args.preset)?;
    let mut run =
        TransientRun::paper(
            args.particles
                .unwrap_or(if args.quick { 1000 } else { 4000 }),
        );
    run.from = args.from.unwrap_or(if args.quick { 0.01 } else { 0.001 });
    run.to = args.to;
    run.strain = args.strain;
    run.seed = args.common.seed;
    run.global_damping = args.damping;
    run.wall_drag = args.wall_drag;
    let out = args.common.folder("transient", preset.name);
    granular_sim::io::files::check_writable_folder(&out)?;
    let report = with_threads(args.common.threads, || transient(&preset, &run))?;
    print!("{}", crate::report::transient::write(&report, &out)?);
    Ok(())
}
