//! granular-sim's integration tests, one binary: every module below was a test file of its
//! own, each of which compiled and linked the engine's generic step for its laws again; as one
//! crate they are monomorphised and optimised once (the suite's build time, README).

mod accuracy;
mod compression;
mod constant_volume;
mod fuzz;
mod golden;
mod lammps_export;
mod pressure_work;
mod resume;
mod scene_laws;
mod scenes;
mod shear;
mod simulation;
mod sorting;
mod sweep;
mod walls;

/// DS1's contact law, as its runs' checkpoints are read.
fn ds1_law() -> granular_sim::simulation::Law {
    granular_sim::presets::Preset::named("ds1")
        .unwrap()
        .contact_law()
        .unwrap()
}
