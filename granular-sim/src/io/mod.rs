//! Files: checkpoints written whole or not at all, LAMMPS text dumps, TOML scenes (with their
//! `[protocol]` table), a scene's experiment as a LAMMPS input and its outputs read back.

pub mod dump;
pub mod files;
pub mod lammps;
pub mod lammps_outputs;
pub mod protocol;
pub mod scene;
