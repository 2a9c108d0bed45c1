//! # granular-sim
//!
//! The DEM engine around [`granular_core`] and its run protocols: grains and the sheared cell,
//! neighbour lists, the velocity-Verlet step with Lees-Edwards images or rough walls,
//! pressure control and global damping, measurements (Eq. 7 stress, layers, block averages),
//! and the protocols built on them (prepare, shear, sweep, the transient's record, binary
//! collisions, benchmarks, speed against error), checkpoints and dumps. No command line, plots
//! or fits: progress reaches the caller through [`protocol::runner::Progress`].

#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod error;
pub mod io;
pub mod law_choice;
pub mod limits;
pub mod material;
pub mod measure;
pub mod names;
pub mod neighbors;
pub mod parallel;
pub mod presets;
pub mod protocol;
pub mod simulation;
pub mod state;

pub use error::SimError;
