//! Arguments shared by several commands, and the parser of named choices.

use granular_sim::SimError;
use granular_sim::names::Named;
use granular_sim::presets::{Preset, PresetName};

/// A parser of a [`Named`] choice: its names in the help and in completions, and the choice's
/// own error (the value and the names) otherwise.
pub(crate) fn named<T: Named + Send + Sync + Clone>() -> NamedParser<T> {
    NamedParser(std::marker::PhantomData)
}

/// See [`named`].
#[derive(Clone)]
pub(crate) struct NamedParser<T>(std::marker::PhantomData<T>);

impl<T: Named + Send + Sync + Clone> clap::builder::TypedValueParser for NamedParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let flag = arg.map_or(String::new(), |a| format!("{a}: "));
        let parsed = value
            .to_str()
            .ok_or_else(|| format!("{value:?} is not UTF-8"))
            .and_then(T::parse);
        parsed.map_err(|message| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                format!("{flag}{message}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(
            T::NAMES
                .iter()
                .map(|n| clap::builder::PossibleValue::new(*n)),
        ))
    }
}

/// Seed, run folder and threads, shared by the long-running commands.
#[derive(clap::Args)]
pub(crate) struct RunArgs {
    /// Packing seed (default 1, or the scene's).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Run folder (default runs/COMMAND-PRESET).
    #[arg(long)]
    pub(crate) out: Option<std::path::PathBuf>,
    /// Threads for the force loop (default 1, or the scene's; results do not depend on it).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Write into a run folder that already holds another run (sweep, transient).
    #[arg(long)]
    pub(crate) overwrite: bool,
}

impl RunArgs {
    pub(crate) fn folder(&self, command: &str, preset: &str) -> std::path::PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| std::path::PathBuf::from(format!("runs/{command}-{preset}")))
    }
}

#[derive(clap::Args)]
pub(crate) struct StateArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: PresetName,
    /// Number of grains.
    #[arg(long, default_value_t = 1000)]
    pub(crate) particles: usize,
    /// Steps to time (or for LAMMPS to run).
    #[arg(long, default_value_t = 2000)]
    pub(crate) steps: u64,
    /// Inertial number of the steady shear.
    #[arg(long, default_value_t = 0.1)]
    pub(crate) inertial: f64,
    /// Packing seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Checkpoint of the steady state: read when the file exists (its grain count must match),
    /// written after preparing it otherwise, so that repeated runs skip the preparation.
    #[arg(long)]
    pub(crate) state: Option<std::path::PathBuf>,
}

impl StateArgs {
    /// The steady state, from the checkpoint when there is one.
    pub(crate) fn steady(
        &self,
        preset: &Preset,
    ) -> Result<granular_sim::simulation::Simulation, SimError> {
        let prepare = || {
            granular_sim::protocol::bench::steady_state(
                preset,
                self.particles,
                self.seed,
                self.inertial,
            )
        };
        let Some(path) = &self.state else {
            return prepare();
        };
        if path.exists() {
            let sim = granular_sim::simulation::Simulation::load_as(path, &preset.contact_law()?)?;
            if sim.grains().len() != self.particles || sim.law() != preset.law()? {
                return Err(SimError::Invalid(format!(
                    "state {} holds {} grains of another run; --particles {} --preset {} asked \
                     (delete the file to prepare it afresh)",
                    path.display(),
                    sim.grains().len(),
                    self.particles,
                    self.preset
                )));
            }
            return Ok(sim);
        }
        let sim = prepare()?;
        if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
            std::fs::create_dir_all(folder).map_err(|e| SimError::output(folder, e.to_string()))?;
        }
        sim.save(path)?;
        Ok(sim)
    }
}

/// Files that make a folder a run folder.
const RUN_FILES: [&str; 7] = [
    "scene.toml",
    "collisions.csv",
    "checkpoint.json",
    "summary.json",
    "run.json",
    "sweep.csv",
    "transient.json",
];

/// Refuse an `--out` folder that holds another run, unless asked to overwrite it.
pub(crate) fn refuse_a_run_folder(
    dir: &std::path::Path,
    overwrite: bool,
) -> Result<(), crate::error::Error> {
    if let Some(file) = RUN_FILES.iter().find(|f| dir.join(f).exists())
        && !overwrite
    {
        return Err(crate::error::invalid(format!(
            "{}: the run folder holds another run ({file}); choose another folder (--out), or \
             --overwrite",
            dir.display()
        )));
    }
    Ok(())
}
