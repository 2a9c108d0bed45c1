//! Run protocols on the engine: preparing a packing, steady shear with its block
//! measurements, sweeps in I, the transient's record, binary collisions, the benchmark and
//! speed-against-error runs, and driving a run with progress, dumps and checkpoints.

pub mod accuracy;
pub mod bench;
pub mod collide;
pub mod collision_table;
pub mod prepare;
pub mod runner;
pub mod shear;
pub mod sweep;
pub mod transient;
pub mod walls_shear;
pub mod walls_sweep;
