//! `granular reproduce`: the paper's findings, quick or at the paper's size.

use crate::error::Error;
use crate::with_threads;

#[derive(clap::Args)]
pub(crate) struct ReproduceArgs {
    /// Quick (the default): 500 grains, I from 0.01 to 1, about 6 minutes on 2 cores.
    #[arg(long, conflicts_with = "full")]
    pub(crate) quick: bool,
    /// Full: 10,000 grains, I from 0.001 to 1; a day or more on 2 cores (README); resumes
    /// from the checkpoints in the run folder.
    #[arg(long)]
    pub(crate) full: bool,
    /// Run folder (default runs/reproduce-quick or runs/reproduce-full).
    #[arg(long)]
    pub(crate) out: Option<std::path::PathBuf>,
    /// Threads (the presets and the transient run side by side on them).
    #[arg(long, default_value_t = 2)]
    pub(crate) threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Independent sweeps of each preset (packings from seeds 1, 2, ...), combined point by
    /// point: the findings then judge by the error across the replicas.
    #[arg(long, default_value_t = 1)]
    pub(crate) replicas: usize,
}

pub(crate) fn run_reproduce(args: &ReproduceArgs) -> Result<(), Error> {
    use verification::{Plan, collect};
    let (mut plan, name) = if args.full {
        (Plan::full(), "full")
    } else {
        (Plan::quick(), "quick")
    };
    if args.replicas == 0 {
        return Err(crate::error::invalid(
            "--replicas 0: at least one replica is needed",
        ));
    }
    plan.replicas = args.replicas;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from(format!("runs/reproduce-{name}")));
    granular_sim::io::files::check_writable_folder(&out)?;
    let bar = crate::progress::bar(
        "reproduce",
        (plan.presets.len() * plan.replicas * plan.inertial.len() + 1) as u64,
        args.quiet,
    );
    let started = std::time::Instant::now();
    let checkpoints = out.join("checkpoints");
    let data = with_threads(args.threads, || {
        collect(&plan, Some(&checkpoints), &|message| {
            bar.inc(1);
            bar.println(message);
        })
    })?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let report = crate::report::reproduce::write(&out, &data, seconds)?;
    println!("{report}");
    println!("(written to {})", out.display());
    Ok(())
}
