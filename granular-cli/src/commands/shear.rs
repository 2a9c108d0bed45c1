//! `granular shear`: one shear run from flags or a scene, with its run folder, checkpoints,
//! resumption and dump.

use crate::args::*;
use crate::error::{Error, invalid};
use crate::with_threads;
use granular_sim::SimError;
use granular_sim::io::dump::Dump;
use granular_sim::io::scene::Scene;
use granular_sim::measure::summary::{ProfileRow, ShearSummary, flat_json};
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::prepare::prepare_with;
use granular_sim::protocol::runner::{
    Monitor, Outcome, ShearCheckpoint, WallShearCheckpoint, drive, drive_units, load_checkpoint,
    load_unit_checkpoint,
};
use granular_sim::protocol::shear::{ShearRun, ShearState, shear_held};
use granular_sim::protocol::walls_shear::{WallShearState, shear_walls_with};
use granular_sim::simulation::Law;
use granular_sim::state::boundary::BoundaryKind;
use std::path::Path;

#[derive(clap::Args)]
pub(crate) struct ShearArgs {
    /// A TOML scene (see granular_sim::io::scene::Scene for keys and defaults); flags override it.
    #[arg(long)]
    pub(crate) scene: Option<std::path::PathBuf>,
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>())]
    pub(crate) preset: Option<PresetName>,
    /// Target inertial number.
    #[arg(long)]
    pub(crate) inertial: Option<f64>,
    /// Number of grains.
    #[arg(long)]
    pub(crate) particles: Option<usize>,
    /// Strain measured over (after the transient).
    #[arg(long)]
    pub(crate) strain: Option<f64>,
    /// Blocks of the block averages.
    #[arg(long)]
    pub(crate) blocks: Option<usize>,
    /// Packing seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Time step as a fraction of the contact time at the confining pressure.
    #[arg(long)]
    pub(crate) dt_fraction: Option<f64>,
    /// Threads for the force loop (results do not depend on it).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// The most steps the run may take; a run that could take more is refused before it
    /// starts (default 1e8).
    #[arg(long)]
    pub(crate) max_steps: Option<u64>,
    /// Write into an --out folder that already holds a run.
    #[arg(long)]
    pub(crate) overwrite: bool,
    /// Boundary: lees-edwards (periodic, sheared images) or walls (rough walls, measured in the
    /// middle layer).
    #[arg(long, value_parser = named::<BoundaryKind>())]
    pub(crate) boundary: Option<BoundaryKind>,
    /// Run folder: the resolved scene (scene.toml), checkpoints (checkpoint.json), the summary
    /// (summary.json) and the layer profiles (profile.csv) go there.
    #[arg(long)]
    pub(crate) out: Option<std::path::PathBuf>,
    /// Continue the run in DIR from its checkpoint (bit-identical to an uninterrupted run).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out"])]
    pub(crate) resume: Option<std::path::PathBuf>,
    /// Seconds of wall time between checkpoints (with --out or --resume; default the scene's
    /// output.checkpoint_every, else 60).
    #[arg(long)]
    pub(crate) checkpoint_every: Option<f64>,
    /// Stop after writing this many checkpoints, as if interrupted (to test --resume).
    #[arg(long, hide = true)]
    pub(crate) halt_after: Option<usize>,
    /// Write a LAMMPS-style dump (dump.lammpstrj in the run folder) every EVERY steps (default
    /// the scene's output.dump_every).
    #[arg(long, value_name = "EVERY")]
    pub(crate) dump: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// One JSON summary object.
    #[arg(long)]
    pub(crate) json: bool,
    /// Independent replicas: packings from seeds SEED, SEED+1, ..., run in parallel on the
    /// threads, combined into the mean, the error across replicas and the block error.
    #[arg(long, default_value_t = 1)]
    pub(crate) replicas: u64,
}

pub(crate) fn output_error(path: &std::path::Path, e: impl ToString) -> SimError {
    SimError::output(path, e.to_string())
}

pub(crate) fn write_file(dir: &std::path::Path, name: &str, text: &str) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| output_error(&path, e))?;
    Ok(())
}

/// Write `profile.csv`: one row a layer, and a last column `scene` with the run's scene
/// identity on every row.
pub(crate) fn write_profile(
    dir: &std::path::Path,
    profile: &[granular_sim::measure::summary::ProfileRow],
    scene: &str,
) -> Result<(), Error> {
    let path = dir.join("profile.csv");
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in profile {
        writer.serialize(row).map_err(|e| output_error(&path, e))?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| output_error(&path, e.into_error()))?;
    let text = crate::report::with_scene_column(&String::from_utf8_lossy(&bytes), scene);
    std::fs::write(&path, text).map_err(|e| output_error(&path, e))?;
    Ok(())
}

/// The scene of a run: the file's (or the resumed run's), the flags over it, validated.
fn resolve_scene(args: &ShearArgs) -> Result<Scene, Error> {
    let mut scene = match (&args.scene, &args.resume) {
        (Some(path), _) => Scene::read(path)?,
        (None, Some(dir)) => Scene::read(&dir.join("scene.toml"))?,
        (None, None) => Scene::default(),
    };
    if let Some(v) = args.preset {
        scene.preset = v;
    }
    if let Some(v) = args.boundary {
        scene.boundary = v;
    }
    scene.inertial = args.inertial.unwrap_or(scene.inertial);
    scene.particles = args.particles.unwrap_or(scene.particles);
    scene.strain = args.strain.unwrap_or(scene.strain);
    scene.blocks = args.blocks.unwrap_or(scene.blocks);
    scene.seed = args.seed.unwrap_or(scene.seed);
    scene.dt_fraction = args.dt_fraction.unwrap_or(scene.dt_fraction);
    scene.threads = args.threads.unwrap_or(scene.threads);
    scene.max_steps = args.max_steps.unwrap_or(scene.max_steps);
    if args.dump.is_some() {
        scene.output.dump_every = args.dump;
    }
    // The hidden --halt-after, which tests resuming, may checkpoint every step: its 0 s is kept
    // out of the scene, whose limit it is under.
    if args.halt_after.is_none() || args.checkpoint_every != Some(0.0) {
        if let Some(seconds) = args.checkpoint_every {
            scene.output.checkpoint_every = Some(seconds);
        }
    }
    if !scene.protocol.is_shear() {
        return Err(invalid(format!(
            "the scene's [protocol] is kind = \"{}\", not a shear run: run it with \
             `granular run SCENE`",
            scene.protocol.name()
        )));
    }
    scene.validate()?;
    Ok(scene)
}

/// Refuse to continue a checkpoint made of other grains or another material than the scene's:
/// its contact law (`law`, the scene's), its confining pressure (the control's target, or the
/// top wall's load), its grains' radii and masses (those the scene's size distribution and
/// density give with `seed`) and, between walls, their layer's thickness and the top wall's mass
/// ratio must be the scene's.
fn check_material(
    sim: &granular_sim::simulation::Simulation,
    law: &Law,
    preset: &Preset,
    seed: u64,
) -> Result<(), SimError> {
    let g = sim.grains();
    let mut expected = granular_sim::state::grains::Grains::default();
    for (d, class) in preset.sizes.classes(g.len(), seed) {
        let density = match preset.class_materials.get(class) {
            Some(&m) if !preset.material_densities.is_empty() => preset.material_densities[m],
            _ => preset.density,
        };
        expected.push(granular_core::Vector::zeros(), 0.5 * d, density);
    }
    let sorted = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v
    };
    if sorted(&g.radius) != sorted(&expected.radius) || sorted(&g.mass) != sorted(&expected.mass) {
        return Err(SimError::Invalid(format!(
            "the scene's [grains] or [material] density ({:?}, density {}) do not give the \
             checkpoint's grains (radii {} to {})",
            preset.sizes,
            preset.density,
            g.radius.iter().copied().fold(f64::MAX, f64::min),
            g.radius.iter().copied().fold(0.0, f64::max)
        )));
    }
    let theirs = sim
        .pressure_control()
        .map(|c| c.target)
        .or(sim.walls().map(|w| w.pressure));
    if sim.law() != *law || theirs.is_some_and(|p| p != preset.pressure) {
        return Err(SimError::Invalid(format!(
            "the scene's [material] or [cell] ({law:?}, pressure {}) is not the checkpoint's \
             (law {:?}, pressure {theirs:?})",
            preset.pressure,
            sim.law()
        )));
    }
    if let Some(w) = sim.walls() {
        let top_grains: f64 = g.mass[w.top_start..].iter().sum();
        if w.bottom_surface != preset.wall_thickness
            || w.top_mass != preset.wall_mass_ratio * top_grains
        {
            return Err(SimError::Invalid(format!(
                "the scene's [cell] walls (wall_thickness {}, wall_mass_ratio {}) are not the \
                 checkpoint's (thickness {}, mass ratio {})",
                preset.wall_thickness,
                preset.wall_mass_ratio,
                w.bottom_surface,
                w.top_mass / top_grains
            )));
        }
    }
    Ok(())
}

/// A Lees-Edwards run driven with progress, checkpoints in `out` and the dump; `None` when it
/// halted after the requested checkpoints.
fn shear_lees_edwards(
    law: Law,
    args: &ShearArgs,
    scene: &Scene,
    preset: &Preset,
    out: Option<&Path>,
) -> Result<Option<(ShearSummary, Vec<ProfileRow>)>, Error> {
    let run = scene.run();
    let mut monitor = monitor(args, scene, out);
    if let Some(dir) = out {
        if let Some(every) = scene.output.dump_every {
            monitor.dump = Some(Dump::open(
                &dir.join("dump.lammpstrj"),
                every,
                args.resume.is_some(),
            )?);
        }
    }
    let (outcome, profile) = with_threads(scene.threads, || {
        let (mut sim, mut state) = match &args.resume {
            Some(dir) => {
                let ShearCheckpoint { sim, state, .. } =
                    load_checkpoint(&dir.join("checkpoint.json"), &law)?;
                let kind = if state.hold.is_pressure() {
                    BoundaryKind::LeesEdwards
                } else {
                    BoundaryKind::LeesEdwardsConstantVolume
                };
                scene.check_resumes(&state.run, state.preset, kind)?;
                if state.hold != scene.hold() {
                    return Err(SimError::Invalid(format!(
                        "the scene's cell.solid_fraction ({:?}) is not the checkpoint's ({:?})",
                        scene.hold(),
                        state.hold
                    )));
                }
                check_material(&sim, &law, preset, state.run.seed)?;
                (sim, state)
            }
            None => {
                let mut sim = prepare_with(law, preset, run.particles, run.seed, run.dt_fraction)?;
                let state = ShearState::begin_held(&mut sim, &run, preset, scene.hold())?;
                (sim, state)
            }
        };
        let outcome = drive(&mut sim, &mut state, &mut monitor)?;
        Ok::<_, SimError>((outcome, state.profile()))
    })?;
    Ok(match outcome {
        Outcome::Finished(summary) => Some((*summary, profile)),
        Outcome::Halted => None,
    })
}

/// The shear run's monitor: the progress bar and checkpoints into `out` as often as the scene
/// says (every step for the hidden `--halt-after` with `--checkpoint-every 0`).
fn monitor(args: &ShearArgs, scene: &Scene, out: Option<&Path>) -> Monitor {
    let mut monitor = Monitor::quiet();
    monitor.progress = Box::new(crate::progress::Bar(crate::progress::bar(
        "shear", 1000, args.quiet,
    )));
    let seconds = match args.checkpoint_every {
        Some(0.0) if args.halt_after.is_some() => 0.0,
        _ => scene.output.checkpoint_seconds(),
    };
    monitor.checkpoint_every = std::time::Duration::from_secs_f64(seconds);
    monitor.halt_after = args.halt_after;
    monitor.checkpoint = out.map(|dir| dir.join("checkpoint.json"));
    monitor
}

/// A run between rough walls, measured in the scene's middle layer (`cell.layer_fraction`, 30%
/// of the gap by default) with its wall drag (`cell.wall_drag`, 3 by default), driven
/// with progress and checkpoints in `out`; `None` when it halted after the requested
/// checkpoints.
fn shear_between_walls(
    law: Law,
    args: &ShearArgs,
    scene: &Scene,
    preset: &Preset,
    out: Option<&Path>,
) -> Result<Option<(ShearSummary, Vec<ProfileRow>)>, Error> {
    let run = scene.run();
    let mut monitor = monitor(args, scene, out);
    with_threads(scene.threads, || {
        let (mut sim, mut state) = match &args.resume {
            Some(dir) => {
                let WallShearCheckpoint { sim, state, .. } =
                    load_unit_checkpoint::<WallShearState>(&dir.join("checkpoint.json"), &law)?;
                scene.check_resumes(&state.run, state.preset, BoundaryKind::Walls)?;
                check_material(&sim, &law, preset, state.run.seed)?;
                let drag = sim.walls().map(|w| w.drag * preset.time_scale());
                let scene_drag = preset.wall_drag / preset.time_scale();
                if state.layer_fraction() != preset.wall_layer_fraction
                    || sim.walls().is_some_and(|w| w.drag != scene_drag)
                {
                    return Err(invalid(format!(
                        "the scene's [cell] (layer_fraction {}, wall_drag {}) is not the \
                         checkpoint's (layer_fraction {}, wall drag {drag:?})",
                        preset.wall_layer_fraction,
                        preset.wall_drag,
                        state.layer_fraction()
                    )));
                }
                (sim, state)
            }
            None => WallShearState::begin_in_cell(law, preset, &run)?,
        };
        Ok(if drive_units(&mut sim, &mut state, &mut monitor)? {
            Some(state.summary(&sim)?)
        } else {
            None
        })
    })
}

/// `replicas` runs of the scene from consecutive seeds, in parallel on its threads (each
/// replica's force loop on the same pool): their summaries, in seed order.
fn shear_replicas(
    law: Law,
    scene: &Scene,
    preset: &Preset,
    replicas: u64,
) -> Result<Vec<ShearSummary>, Error> {
    let run = scene.run();
    run.seed.checked_add(replicas - 1).ok_or_else(|| {
        invalid(format!(
            "--seed {} with --replicas {replicas}: the replicas' seeds pass 2^64",
            run.seed
        ))
    })?;
    let count = replicas as usize;
    let summaries = with_threads(scene.threads, || {
        granular_sim::parallel::map_indices(count, &|k| {
            let run = ShearRun {
                seed: run.seed + k as u64,
                ..run
            };
            match scene.boundary {
                BoundaryKind::LeesEdwards | BoundaryKind::LeesEdwardsConstantVolume => {
                    let mut sim = prepare_with(
                        law.clone(),
                        preset,
                        run.particles,
                        run.seed,
                        run.dt_fraction,
                    )?;
                    shear_held(&mut sim, &run, preset, scene.hold())
                }
                BoundaryKind::Walls => shear_walls_with(
                    law.clone(),
                    preset,
                    &run,
                    preset.wall_layer_fraction,
                    preset.wall_drag,
                )
                .map(|(s, _)| s),
            }
        })
        .into_iter()
        .collect::<Result<Vec<_>, SimError>>()
    })?;
    Ok(summaries)
}

pub(crate) fn run_shear(args: &ShearArgs) -> Result<(), Error> {
    let scene = resolve_scene(args)?;
    let preset = scene.setup()?;
    if args.replicas == 0 {
        return Err(invalid("--replicas 0: at least one replica is needed"));
    }
    (Shear {
        args,
        scene: &scene,
        preset: &preset,
    })
    .run(preset.contact_law()?)?
}

/// The shear run of `scene` with its law compiled.
struct Shear<'a> {
    args: &'a ShearArgs,
    scene: &'a Scene,
    preset: &'a Preset,
}

impl Shear<'_> {
    /// Run it with the scene's law.
    pub(crate) fn run(self, law: Law) -> Result<Result<(), Error>, SimError> {
        Ok(if self.args.replicas > 1 {
            run_replicas(law, self.args, self.scene, self.preset)
        } else {
            shear_once(law, self.args, self.scene, self.preset)
        })
    }
}

/// One shear run of `scene` (`args.replicas` is 1).
fn shear_once(law: Law, args: &ShearArgs, scene: &Scene, preset: &Preset) -> Result<(), Error> {
    let (scene, preset) = (scene.clone(), preset);
    let out = args.resume.clone().or_else(|| args.out.clone());
    // The dump's and the checkpoints' frequencies were checked with the scene.
    if scene.output.dump_every.is_some() && out.is_none() {
        return Err(invalid(
            "--dump needs a run folder (--out DIR) to write dump.lammpstrj into (in a scene: \
             output.dump_every)",
        ));
    }
    if let Some(dir) = &out
        && args.resume.is_none()
    {
        refuse_a_run_folder(dir, args.overwrite)?;
        write_file(dir, "scene.toml", &scene.to_toml()?)?;
    }
    let driven = if scene.boundary == BoundaryKind::Walls {
        shear_between_walls(law, args, &scene, preset, out.as_deref())?
    } else {
        shear_lees_edwards(law, args, &scene, preset, out.as_deref())?
    };
    let (summary, profile) = {
        match driven {
            Some(finished) => finished,
            None => {
                eprintln!(
                    "granular shear: halted after {} checkpoint(s); continue with --resume {}",
                    args.halt_after.unwrap_or(0),
                    out.as_deref().unwrap_or(Path::new(".")).display()
                );
                return Ok(());
            }
        }
    };
    let mut value = flat_json(&summary);
    label_with_scene(&mut value, &scene)?;
    if let Some(dir) = &out {
        write_file(dir, "summary.json", &format!("{value:#}\n"))?;
        write_profile(dir, &profile, &scene.identity()?)?;
    }
    if args.json {
        println!("{value}");
    } else if let Some(object) = value.as_object() {
        println!("# granular shear: {}", describe(&scene, preset));
        print_table(object);
    }
    Ok(())
}

/// `granular shear --replicas R`: the replicas' combined summary (and each replica's in
/// `replicas.json` with `--out`). Replicas run to their end: no checkpoints, dumps or resume yet.
fn run_replicas(law: Law, args: &ShearArgs, scene: &Scene, preset: &Preset) -> Result<(), Error> {
    if args.resume.is_some() || scene.output.dump_every.is_some() || args.halt_after.is_some() {
        return Err(invalid(
            "--replicas with --resume, --dump or --halt-after: replicas run to their end, \
             without checkpoints or dumps (not yet implemented)",
        ));
    }
    if let Some(dir) = &args.out {
        refuse_a_run_folder(dir, args.overwrite)?;
        write_file(dir, "scene.toml", &scene.to_toml()?)?;
    }
    let summaries = shear_replicas(law, scene, preset, args.replicas)?;
    let mut combined = granular_sim::measure::replicas::combine(&summaries)?;
    label_with_scene(&mut combined, scene)?;
    if let Some(dir) = &args.out {
        let each: Vec<serde_json::Value> = summaries.iter().map(flat_json).collect();
        write_file(
            dir,
            "replicas.json",
            &format!("{:#}\n", serde_json::Value::from(each)),
        )?;
        write_file(dir, "summary.json", &format!("{combined:#}\n"))?;
    }
    if args.json {
        println!("{combined}");
    } else if let Some(object) = combined.as_object() {
        let seed = scene.run().seed;
        println!(
            "# granular shear: {} replicas (seeds {seed} to {}), {}; +- the block error, then \
             the error across replicas",
            args.replicas,
            seed + (args.replicas - 1),
            describe(scene, preset)
        );
        print_table(object);
    }
    Ok(())
}

/// A flat summary as a table: each value, `+-` its block error, and `+-` its error across
/// replicas where there is one.
pub(crate) fn print_table(object: &serde_json::Map<String, serde_json::Value>) {
    let units = object.get("units");
    for (key, v) in object
        .iter()
        .filter(|(k, _)| !k.ends_with("_err") && *k != "units")
    {
        let unit = units
            .and_then(|u| u.get(key))
            .and_then(|u| u.as_str())
            .map_or(String::new(), |u| format!("  [{u}]"));
        match (
            object.get(&format!("{key}_err")),
            object.get(&format!("{key}_replica_err")),
        ) {
            (Some(e), Some(r)) => println!("{key:<28} {v:<24} +- {e:<24} +- {r}{unit}"),
            (Some(e), None) => println!("{key:<28} {v:<24} +- {e}{unit}"),
            _ => println!("{key:<28} {v}{unit}"),
        }
    }
}

/// The run a summary is of, in words.
fn describe(scene: &Scene, preset: &Preset) -> String {
    let run = scene.run();
    format!(
        "preset {}, {} grains, I = {}, strain {}, boundary {}",
        preset.label(),
        run.particles,
        run.inertial,
        run.strain,
        scene.boundary
    )
}

/// The summary labelled with the scene it is of: `scene` (its identity, [`Scene::identity`]),
/// `preset` (the preset's name, or `scene` for a scene's own grains and material) and `law`
/// (the contact law in words, [`Preset::law_name`]) and `units` (the dimension of each
/// dimensional field in the scene's units, [`granular_sim::measure::summary::UNITS`]).
pub(crate) fn label_with_scene(
    summary: &mut serde_json::Value,
    scene: &Scene,
) -> Result<(), Error> {
    if let Some(object) = summary.as_object_mut() {
        object.insert("scene".into(), scene.identity()?.into());
        let setup = scene.setup()?;
        object.insert("preset".into(), setup.label().into());
        object.insert("law".into(), setup.law_name().into());
        object.insert("boundary".into(), scene.boundary.to_string().into());
        object.insert("units".into(), granular_sim::measure::summary::units_json());
    }
    Ok(())
}
