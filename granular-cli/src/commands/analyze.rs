//! `granular analyze DIR`: the outputs of an experiment `granular export-lammps SCENE` wrote
//! and LAMMPS ran, as `granular shear` reports its run (summary.json written into DIR).

use crate::commands::shear::{label_with_scene, print_table, write_file};
use crate::error::Error;
use granular_sim::io::scene::Scene;
use granular_sim::measure::summary::flat_json;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct AnalyzeArgs {
    /// The folder export-lammps wrote and LAMMPS ran in (lammps.json, scene.toml, the
    /// blocks-K, samples-K and ends-K files).
    dir: PathBuf,
    /// One JSON summary object a point, one a line.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run_analyze(args: &AnalyzeArgs) -> Result<(), Error> {
    let scene = Scene::read(&args.dir.join("scene.toml"))?;
    let (manifest, points) = granular_sim::io::lammps_outputs::analyze(&args.dir)?;
    let values = points
        .iter()
        .map(|p| {
            let mut value = flat_json(&p.summary);
            label_with_scene(&mut value, &scene)?;
            if let Some(object) = value.as_object_mut() {
                object.insert("engine".into(), "lammps".into());
            }
            Ok(value)
        })
        .collect::<Result<Vec<_>, Error>>()?;
    if let Some(value) = values.first() {
        write_file(&args.dir, "summary.json", &format!("{value:#}\n"))?;
    }
    for value in &values {
        if args.json {
            println!("{value}");
        } else if let Some(object) = value.as_object() {
            println!(
                "# granular analyze: scene {}, {} grains on LAMMPS, I = {} ({})",
                manifest.scene,
                manifest.grains,
                manifest.points.first().map_or(f64::NAN, |p| p.inertial),
                args.dir.display()
            );
            print_table(object);
        }
    }
    Ok(())
}
