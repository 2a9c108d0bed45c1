//! Normal elastic models: the force scale `s` and the stored energy.
//!
//! The elastic normal force is `s k_n overlap` along n (docs/physics.md §4), with
//! `s = 1` (Hooke) or `s = sqrt(overlap R_eff)` (Hertz), as LAMMPS `gran/hooke/history` and
//! `gran/hertz/history`. The same `s` multiplies the damping and tangential forces of the
//! LAMMPS styles.

use crate::lanes::{Lane, lane, per_lane, select};
use crate::{ParameterError, positive, positive_part};

/// A normal elastic model.
pub trait NormalModel: Copy + core::fmt::Debug + Send + Sync {
    /// Name used in reports.
    const NAME: &'static str;
    /// The stiffness `k_n` (force/length for Hooke, force/area for Hertz).
    fn stiffness(&self) -> f64;
    /// Force scale `s(overlap, R_eff)`.
    fn scale(&self, overlap: f64, effective_radius: f64) -> f64;
    /// Whether [`NormalModel::scale_lanes`] computes in lanes (crate::lanes).
    const LANE_KERNEL: bool = false;
    /// [`NormalModel::scale`] of each lane, to the bit; by default the scalar code once a lane.
    #[inline]
    fn scale_lanes(&self, overlap: Lane, effective_radius: Lane) -> Lane {
        per_lane(|l| self.scale(lane(overlap, l), lane(effective_radius, l)))
    }
    /// Stored elastic energy `U_n = integral of s k_n overlap d(overlap)`.
    fn elastic_energy(&self, overlap: f64, effective_radius: f64) -> f64;
    /// [`NormalModel::elastic_energy`] given the scale `s` this contact was evaluated with
    /// (what the contact law has at hand: Hertz then needs no further square root).
    #[inline]
    fn elastic_energy_at(&self, overlap: f64, effective_radius: f64, _scale: f64) -> f64 {
        self.elastic_energy(overlap, effective_radius)
    }
    /// Contact stiffness `d F_n / d overlap` (for the stability limit).
    fn tangent_stiffness(&self, overlap: f64, effective_radius: f64) -> f64;
    /// Elastic contact duration and maximum overlap of an undamped head-on impact at `speed`.
    fn elastic_impact(&self, effective_mass: f64, effective_radius: f64, speed: f64) -> (f64, f64);
}

/// Linear spring: `F_n = k_n overlap`, `U_n = k_n overlap^2 / 2`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hooke {
    stiffness: f64,
}

impl Hooke {
    /// A Hooke spring of stiffness `k_n` (force per length).
    pub fn new(stiffness: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            stiffness: positive("Kn", stiffness)?,
        })
    }
}

impl NormalModel for Hooke {
    const NAME: &'static str = "hooke";
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
    #[inline]
    fn scale(&self, _overlap: f64, _effective_radius: f64) -> f64 {
        1.0
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn scale_lanes(&self, _overlap: Lane, _effective_radius: Lane) -> Lane {
        Lane::ONE
    }
    fn elastic_energy(&self, overlap: f64, _effective_radius: f64) -> f64 {
        0.5 * self.stiffness * overlap * overlap
    }
    fn tangent_stiffness(&self, _overlap: f64, _effective_radius: f64) -> f64 {
        self.stiffness
    }
    /// Duration `pi sqrt(m/k)`, maximum overlap `v sqrt(m/k)`.
    fn elastic_impact(&self, m: f64, _r: f64, speed: f64) -> (f64, f64) {
        let period = libm::sqrt(m / self.stiffness);
        (core::f64::consts::PI * period, speed * period)
    }
}

/// Hertz contact: `F_n = k_n sqrt(R_eff) overlap^(3/2)`, `U_n = (2/5) k_n sqrt(R_eff) overlap^(5/2)`.
///
/// With material constants, `k_n = 4 G / (3 (1 - nu))` = (4/3) E* (LAMMPS's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hertz {
    stiffness: f64,
}

impl Hertz {
    /// A Hertz contact of stiffness `k_n` (force per area).
    pub fn new(stiffness: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            stiffness: positive("Kn", stiffness)?,
        })
    }
}

impl NormalModel for Hertz {
    const NAME: &'static str = "hertz";
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
    #[inline]
    fn scale(&self, overlap: f64, effective_radius: f64) -> f64 {
        libm::sqrt(positive_part(overlap) * effective_radius)
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn scale_lanes(&self, overlap: Lane, effective_radius: Lane) -> Lane {
        let overlap = select(overlap.simd_gt(Lane::ZERO), overlap, Lane::ZERO);
        (overlap * effective_radius).sqrt()
    }
    fn elastic_energy(&self, overlap: f64, effective_radius: f64) -> f64 {
        let overlap = overlap.max(0.0);
        0.4 * self.stiffness
            * libm::sqrt(effective_radius)
            * overlap
            * overlap
            * libm::sqrt(overlap)
    }
    /// `U_n = (2/5) k_n s overlap^2` with `s = sqrt(overlap R_eff)`.
    #[inline]
    fn elastic_energy_at(&self, overlap: f64, _effective_radius: f64, scale: f64) -> f64 {
        let overlap = overlap.max(0.0);
        0.4 * self.stiffness * scale * overlap * overlap
    }
    fn tangent_stiffness(&self, overlap: f64, effective_radius: f64) -> f64 {
        1.5 * self.stiffness * libm::sqrt(effective_radius * overlap.max(0.0))
    }
    /// Duration `3.21807 (m/K)^(2/5) v^(-1/5)`, maximum overlap `(5 m v^2 / (4 K))^(2/5)`,
    /// `K = k_n sqrt(R_eff)` (Hertz 1882; the constant is `2 (5/4)^(2/5) B(2/5, 1/2) / (5/2)`).
    fn elastic_impact(&self, m: f64, r: f64, speed: f64) -> (f64, f64) {
        let k = self.stiffness * libm::sqrt(r);
        let duration = HERTZ_DURATION * libm::pow(m / k, 0.4) * libm::pow(speed, -0.2);
        let max_overlap = libm::pow(1.25 * m * speed * speed / k, 0.4);
        (duration, max_overlap)
    }
}

/// The dimensionless duration of an elastic Hertz impact, `2 (5/4)^(2/5) int_0^1 du / sqrt(1 - u^(5/2))`.
pub const HERTZ_DURATION: f64 = 3.218_071_8;
