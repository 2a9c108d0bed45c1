//! # granular-core
//!
//! Contact laws for dry, spherical grains in the family of LAMMPS `pair gran/hooke/history`
//! and `pair gran/hertz/history` (Silbert et al. 2001), with an energy ledger whose channels
//! close to the integrator's error (docs/physics.md §4 and §5).
//!
//! `#![no_std]`, no allocation, no `unsafe`: the crate can be embedded in other DEM codes.
//!
//! A law is composed by type, [`ContactLaw<Normal, Damping, Tangential>`](ContactLaw):
//! - normal: [`Hooke`], [`Hertz`];
//! - damping: [`Viscoelastic`] (LAMMPS), [`Tsuji`] (constant e for Hertz), [`LinearDashpot`],
//!   [`Undamped`];
//! - tangential: [`Frictionless`] (stores nothing), [`HistorySpring`] (LAMMPS classic),
//!   [`Mindlin`] (incremental, rescaled when the contact radius shrinks).
//!
//! Data in: [`ContactKinematics`] built from two [`Body`]s (or a body and a [`Wall`]).
//! Data out: [`ContactOutcome`] with force, torques and a [`ContactLedger`].
//!
//! ```
//! use granular_core::{Body, ContactKinematics, LammpsParameters, Vector};
//! let law = LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4)?.hertz_history()?;
//! let a = Body::sphere(Vector::new(0.0, 0.0, 0.0), 0.5, 0.5236)?;
//! let b = Body::sphere(Vector::new(0.999, 0.0, 0.0), 0.5, 0.5236)?;
//! let kinematics = ContactKinematics::between(&a, &b, 1e-4)?;
//! let mut history = Default::default();
//! let outcome = law.evaluate(&kinematics, &mut history);
//! assert!(outcome.force.x < 0.0); // a is pushed away from b
//! # Ok::<(), granular_core::ParameterError>(())
//! ```
//! and bad input is an error, never a panic:
//! ```
//! use granular_core::{Body, Vector};
//! let err = Body::sphere(Vector::zeros(), -1.0, 1.0).unwrap_err();
//! assert!(err.to_string().contains("radius"));
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
#![warn(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

#[cfg(feature = "std")]
extern crate std;

mod damping;
mod error;
mod kinematics;
pub mod lanes;
mod law;
mod ledger;
mod normal;
mod parameters;
pub mod restitution;
mod stress;
mod tangential;

pub use damping::{DampingModel, LinearDashpot, Tsuji, Undamped, Viscoelastic};
pub use error::ParameterError;
pub use kinematics::{Body, ContactKinematics, MAX_OVERLAP_FRACTION, PairConstants, Wall};
pub use lanes::{BodyLanes, ForcesLanes, KinematicsLanes, LANES, Lane, LaneVector, LedgerLanes};
pub use law::{Attraction, ContactForces, ContactLaw, ContactOutcome};
pub use ledger::{Bookkeeping, ContactLedger, EnergyLedger, Unbooked, sliding_power};
pub use normal::{Hertz, Hooke, NormalModel};
pub use parameters::{LammpsParameters, MaterialParameters, RestitutionTarget};
pub use stress::stress_contribution;
pub use tangential::{
    Frictionless, HistoryFrame, HistorySpring, Mindlin, MindlinHistory, SpringHistory,
    TangentialModel,
};

/// The vector type: nalgebra's `Vector3<f64>` (no_std through its `libm` feature).
pub type Vector = nalgebra::Vector3<f64>;
/// A 3x3 tensor (stress contributions).
pub type Tensor = nalgebra::Matrix3<f64>;

/// `Ok(value)` only when `value` is finite and strictly positive, and not subnormal (below
/// `f64::MIN_POSITIVE` its reciprocal overflows); the error names `name`.
pub fn positive(name: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= f64::MIN_POSITIVE {
        Ok(value)
    } else {
        Err(ParameterError::NotPositive { name, value })
    }
}

/// `Ok(value)` only when `value` is finite and not negative; the error names `name`.
pub fn non_negative(name: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::Negative { name, value })
    }
}

/// `x` where it is positive, else `+0.0` (NaN and `-0.0` included): `max(x, 0)` with its
/// signed zero and NaN defined, so that the lanes' select gives the same bits (crate::lanes).
#[inline(always)]
pub(crate) fn positive_part(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

/// `Ok` only when every component is finite.
pub(crate) fn finite_vector(name: &'static str, value: &Vector) -> Result<(), ParameterError> {
    for component in value.iter() {
        if !component.is_finite() {
            return Err(ParameterError::NotFinite {
                name,
                value: *component,
            });
        }
    }
    Ok(())
}
