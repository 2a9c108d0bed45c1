//! Files: checkpoints written whole or not at all, LAMMPS text dumps, and TOML scenes (with
//! their `[protocol]` table).

pub mod dump;
pub mod files;
pub mod protocol;
pub mod scene;
