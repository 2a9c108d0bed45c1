//! Files: checkpoints written whole or not at all, LAMMPS text dumps, and TOML scenes.

pub mod dump;
pub mod files;
pub mod scene;
