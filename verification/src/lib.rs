//! # verification
//!
//! The paper's reproduction as a library, and `cargo test` as physics verification:
//! - [`plan`]: what to run (the quick, paper-sized and suite-sized plans) and the [`plan::Data`] it
//!   collects;
//! - [`series`]: the size and parameter series of the paper-scale reproduction;
//! - [`replicas`]: whether the block errors account for the scatter between replicas;
//! - [`schedule`]: how the plan's jobs share the threads, the longest first;
//! - [`status`]: where a reproduction stands, read from its checkpoints;
//! - [`transient`]: the transient's analysis (the fits of Eqs. 10 and 11, Eq. 6);
//! - [`findings`]: each of the paper's seven findings judged once, by one `check`;
//! - [`collisions`]: helpers the collision tests share.
//!
//! `granular reproduce` and `tests/paper/findings.rs` call the same checks. docs/physics.md states
//! the physics and how each finding is judged.

#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod collisions;
pub mod findings;
pub mod plan;
pub mod replicas;
pub mod schedule;
pub mod series;
pub mod status;
pub mod transient;

pub use plan::{Data, Plan, collect};

/// Why the reproduction or its analysis failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A run was refused or stopped.
    #[error(transparent)]
    Sim(#[from] granular_sim::SimError),
    /// A fit was refused or failed.
    #[error(transparent)]
    Fit(#[from] granular_fit::FitError),
    /// Data the analysis cannot use.
    #[error("{0}")]
    Invalid(String),
}
