//! # granular-sim
//!
//! The DEM engine around [`granular_core`] and its run protocols: grains and the sheared cell,
//! neighbour lists, the velocity-Verlet step with Lees-Edwards images or rough walls,
//! pressure control and global damping, measurements (Eq. 7 stress, layers, block averages),
//! and the protocols built on them (prepare, shear, sweep, the transient's record, binary
//! collisions, benchmarks, speed against error), checkpoints and dumps. No command line, plots
//! or fits: progress reaches the caller through [`runner::Progress`].

#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod accuracy;
pub mod bench;
pub mod boundary;
pub mod cell;
pub mod collide;
pub mod dump;
pub mod error;
pub mod files;
pub mod grains;
pub mod law_choice;
pub mod layers;
pub mod names;
pub mod neighbors;
pub mod packing;
pub mod presets;
pub mod runner;
pub mod scene;
pub mod shear;
pub mod simulation;
pub mod sweep;
pub mod transient;
pub mod walls;

pub use error::SimError;
