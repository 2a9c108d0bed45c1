//! # granular-sim
//!
//! The simulator around [`granular_core`]. This first part holds the binary-collision runner
//! behind `granular collide` ([`collide`]), the presets of PHYSICS.md section 6
//! ([`presets`]), the run-time choice of a contact law ([`law_choice`]), `granular fit`
//! ([`fit_command`]) and PNG plots drawn from crates alone ([`plot`]).

#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod accuracy;
pub mod bench;
pub mod cell;
pub mod collide;
pub mod dump;
pub mod error;
pub mod files;
pub mod fit_command;
pub mod grains;
pub mod law_choice;
pub mod layers;
pub mod neighbors;
pub mod packing;
pub mod plot;
pub mod presets;
pub mod reproduce;
pub mod reproduce_report;
pub mod runner;
pub mod scene;
pub mod shear;
pub mod simulation;
pub mod sweep;
pub mod transient;
pub mod walls;

pub use error::SimError;
