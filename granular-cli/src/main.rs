//! `granular`: the command line of the granular shear-flow simulator. Argument parsing here;
//! the runs are `granular_sim`'s, the reproduction's analysis `verification`'s, and the report
//! writers (Markdown, CSV, JSON, PNG) this crate's own modules.

mod args;
mod commands;
mod error;
mod progress;
mod report;

use clap::{Parser, Subcommand};
use commands::analyze::{AnalyzeArgs, run_analyze};
use commands::bench::{
    AccuracyArgs, BenchArgs, ExportArgs, ScalingArgs, run_accuracy, run_bench, run_export,
    run_scaling,
};
use commands::collide::{CollideArgs, run_collide};
use commands::fit::{FitArgs, run_fit};
use commands::reproduce::{ReproduceArgs, run_reproduce};
use commands::run::{SceneRunArgs, run_scene};
use commands::shear::{ShearArgs, run_shear};
use commands::sweep::{SweepArgs, run_sweep};
use commands::transient::{TransientArgs, run_transient};
use granular_sim::SimError;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "granular",
    version,
    about = "DEM of granular friction in rapid shear"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Binary collisions: restitution, duration, spin and the energy ledger of each impact.
    Collide(CollideArgs),
    /// Fit a model (eq10, eq11, mu-linear, mu-jop, power, power2) to two columns of a CSV file.
    Fit(FitArgs),
    /// Run a scene file: its grains and material (a preset's or its own), sheared as its
    /// [protocol] says (one shear run, a sweep in I, or the transient).
    Run(SceneRunArgs),
    /// Prepare a packing at the confining pressure, shear it at constant normal stress
    /// (Lees-Edwards or rough walls), measure.
    Shear(ShearArgs),
    /// A sweep in I, each point started from the previous state: table, CSV, JSON and plots.
    Sweep(SweepArgs),
    /// Rough walls: pre-shear at a slow rate, step to a fast one, Eq. 6 against Eq. 7 in the
    /// middle layer (the paper's Fig. 4b and 4c).
    Transient(TransientArgs),
    /// The paper's findings: sweeps of DS1, DS2, DS3, the transient and the fits; figures like
    /// the paper's, CSV, JSON and REPRODUCTION.md in one folder.
    Reproduce(ReproduceArgs),
    /// Time S steps of steady Lees-Edwards shear at constant volume (the state export-lammps
    /// writes): particle-steps per second, contacts per grain, mu, P, Z.
    Bench(BenchArgs),
    /// Write a scene's experiment for LAMMPS on granular's pair styles (then `analyze`), or
    /// data.lammps and in.lammps for LAMMPS to run the same S steps `bench` times.
    ExportLammps(ExportArgs),
    /// Read the outputs of an exported experiment LAMMPS ran: the summary `shear` gives, or a
    /// sweep's table, CSV, JSON and plots.
    Analyze(AnalyzeArgs),
    /// Speed against error: dt from t_c/10 to t_c/200 and skins from 0.025 d to 0.4 d on a
    /// sheared DS1 packing, and binary collisions; tables, JSON and Pareto plots.
    Accuracy(AccuracyArgs),
    /// Cost of a neighbour build and of a step per grain against N (a prepared 1000-grain
    /// packing tiled to each size, sheared at I = 0.1).
    Scaling(ScalingArgs),
}

/// Run `work` on a pool of `threads` threads.
fn with_threads<R: Send, E: From<SimError> + Send>(
    threads: usize,
    work: impl FnOnce() -> Result<R, E> + Send,
) -> Result<R, E> {
    if threads == 0 {
        return Err(SimError::Invalid("--threads 0: at least one thread is needed".into()).into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Invalid(format!("--threads {threads}: {e}")))?;
    pool.install(work)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Collide(args) => run_collide(args),
        Command::Run(args) => run_scene(args),
        Command::Shear(args) => run_shear(args),
        Command::Sweep(args) => run_sweep(args),
        Command::Transient(args) => run_transient(args),
        Command::Reproduce(args) => run_reproduce(args),
        Command::Bench(args) => run_bench(args),
        Command::ExportLammps(args) => run_export(args),
        Command::Analyze(args) => run_analyze(args),
        Command::Accuracy(args) => run_accuracy(args),
        Command::Scaling(args) => run_scaling(args),
        Command::Fit(args) => run_fit(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("granular: error: {error}");
            ExitCode::FAILURE
        }
    }
}
