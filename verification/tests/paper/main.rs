//! The verification suite, one binary: each module below was a test file of its own, each of
//! which compiled and linked the engine's generic step again; as one crate it is optimised once
//! (the suite's build time, README).

mod energy_closure;
mod findings;
mod lammps_experiment;
mod lammps_forces;
mod lammps_plugin;
mod oblique_and_limits;
mod paper_scale;
mod restitution;
mod series;
