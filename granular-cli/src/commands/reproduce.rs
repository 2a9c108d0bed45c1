//! `granular reproduce`: the paper's findings, quick or at the paper's size.

use crate::error::Error;
use crate::with_threads;

#[derive(clap::Args)]
pub(crate) struct ReproduceArgs {
    /// Quick (the default): 500 grains a sweep and 1000 in the transient, I from 0.01 to 1.
    #[arg(long, conflicts_with = "paper")]
    pub(crate) quick: bool,
    /// The paper's size: 10,000 grains in every sweep and in the transient, the quick plan
    /// otherwise; hours on 2 cores (docs/usage.md). Resumes from the run folder's checkpoints.
    #[arg(long)]
    pub(crate) paper: bool,
    /// Grains of every sweep and of the transient, the plan otherwise unchanged (a size
    /// series).
    #[arg(long)]
    pub(crate) particles: Option<usize>,
    /// Run folder (default runs/reproduce-quick or runs/reproduce-paper, with -nN after it
    /// when --particles N is given).
    #[arg(long)]
    pub(crate) out: Option<std::path::PathBuf>,
    /// Threads (the presets and the transient run side by side on them).
    #[arg(long, default_value_t = 2)]
    pub(crate) threads: usize,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Say how far the run folder's checkpoints are, with the series table of the finished
    /// series sweeps, and run nothing.
    #[arg(long)]
    pub(crate) status: bool,
    /// Independent sweeps of each preset (packings from seeds 1, 2, ...), combined point by
    /// point: the findings then judge by the error across the replicas.
    #[arg(long, default_value_t = 1)]
    pub(crate) replicas: usize,
}

pub(crate) fn run_reproduce(args: &ReproduceArgs) -> Result<(), Error> {
    use verification::{Plan, collect};
    let (mut plan, mut name) = if args.paper {
        (Plan::paper(), "paper".to_string())
    } else {
        (Plan::quick(), "quick".to_string())
    };
    if let Some(particles) = args.particles {
        plan = plan.with_particles(particles);
        name = format!("{name}-n{particles}");
    }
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
    if args.status {
        let status = verification::status::status(&plan, &out.join("checkpoints"))?;
        print!("{}", status.markdown());
        return Ok(());
    }
    granular_sim::io::files::check_writable_folder(&out)?;
    let bar = crate::progress::bar(
        "reproduce",
        ((plan.presets.len() * plan.replicas + plan.series.len()) * plan.inertial.len() + 1) as u64,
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
