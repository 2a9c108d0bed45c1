//! Normal damping models: the dashpot coefficient `eta` of `F_damp = -eta v_n` along n.

use crate::lanes::{KinematicsLanes, Lane, lane, per_lane};
use crate::{ContactKinematics, NormalModel, ParameterError, non_negative};

/// A normal damping model.
pub trait DampingModel: Copy + core::fmt::Debug + Send + Sync {
    /// Name used in reports.
    const NAME: &'static str;
    /// Dashpot coefficient `eta` (force per velocity) at this contact, given the normal
    /// model's force scale `s`.
    fn coefficient<N: NormalModel>(
        &self,
        normal: &N,
        kinematics: &ContactKinematics,
        scale: f64,
    ) -> f64;
    /// Whether [`DampingModel::coefficient_lanes`] computes in lanes (crate::lanes).
    const LANE_KERNEL: bool = false;
    /// [`DampingModel::coefficient`] of each lane, to the bit; by default the scalar code once
    /// a lane.
    #[inline]
    fn coefficient_lanes<N: NormalModel>(
        &self,
        normal: &N,
        kinematics: &KinematicsLanes,
        scale: Lane,
    ) -> Lane {
        per_lane(|l| self.coefficient(normal, &kinematics.lane(l), lane(scale, l)))
    }
    /// The raw parameter (`gamma_n` or `alpha`) that restitution calibration adjusts.
    fn parameter(&self) -> f64;
    /// The same model with another raw parameter.
    fn with_parameter(self, parameter: f64) -> Result<Self, ParameterError>;
}

/// No normal damping: elastic impacts (e = 1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Undamped;

impl DampingModel for Undamped {
    const NAME: &'static str = "none";
    fn coefficient<N: NormalModel>(&self, _: &N, _: &ContactKinematics, _: f64) -> f64 {
        0.0
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn coefficient_lanes<N: NormalModel>(&self, _: &N, _: &KinematicsLanes, _: Lane) -> Lane {
        Lane::ZERO
    }
    fn parameter(&self) -> f64 {
        0.0
    }
    fn with_parameter(self, _parameter: f64) -> Result<Self, ParameterError> {
        Ok(self)
    }
}

/// LAMMPS `gran/*/history` damping: `eta = s m_eff gamma_n`.
///
/// With Hertz, `s = sqrt(overlap R_eff)` is the contact radius, and the damping grows with it:
/// the restitution falls with impact speed as for viscoelastic spheres (Kuwabara and Kono 1987;
/// Brilliantov et al. 1996), `e = 1 + sum h_k beta^(k/2) v^(k/10)` with
/// `beta = (m_eff gamma_n / k_n) (k_n sqrt(R_eff) / m_eff)^(2/5)`
/// ([`crate::restitution::viscoelastic_beta`]). With Hooke it is a linear dashpot.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Viscoelastic {
    gamma_n: f64,
}

impl Viscoelastic {
    /// Damping rate `gamma_n` (1/time for Hooke, 1/(time length) for Hertz), as LAMMPS.
    pub fn new(gamma_n: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            gamma_n: non_negative("gamma_n", gamma_n)?,
        })
    }
}

impl DampingModel for Viscoelastic {
    const NAME: &'static str = "viscoelastic";
    #[inline]
    fn coefficient<N: NormalModel>(&self, _: &N, k: &ContactKinematics, scale: f64) -> f64 {
        scale * k.effective_mass * self.gamma_n
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn coefficient_lanes<N: NormalModel>(&self, _: &N, k: &KinematicsLanes, scale: Lane) -> Lane {
        scale * k.effective_mass * Lane::splat(self.gamma_n)
    }
    fn parameter(&self) -> f64 {
        self.gamma_n
    }
    fn with_parameter(self, parameter: f64) -> Result<Self, ParameterError> {
        Self::new(parameter)
    }
}

/// Tsuji et al. (1992) damping: `eta = alpha sqrt(m_eff k_n s)`.
///
/// With Hertz this is `alpha sqrt(m_eff k_n sqrt(R_eff)) overlap^(1/4)`: the equation of motion is
/// then scale free and the restitution is the same at every impact speed. `alpha` comes from e
/// by [`crate::ContactLaw::with_restitution`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Tsuji {
    alpha: f64,
}

impl Tsuji {
    /// Dimensionless damping `alpha`.
    pub fn new(alpha: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            alpha: non_negative("alpha", alpha)?,
        })
    }
}

impl DampingModel for Tsuji {
    const NAME: &'static str = "tsuji";
    #[inline]
    fn coefficient<N: NormalModel>(&self, normal: &N, k: &ContactKinematics, scale: f64) -> f64 {
        self.alpha * libm::sqrt(k.effective_mass * normal.stiffness() * scale)
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn coefficient_lanes<N: NormalModel>(
        &self,
        normal: &N,
        k: &KinematicsLanes,
        scale: Lane,
    ) -> Lane {
        Lane::splat(self.alpha)
            * (k.effective_mass * Lane::splat(normal.stiffness()) * scale).sqrt()
    }
    fn parameter(&self) -> f64 {
        self.alpha
    }
    fn with_parameter(self, parameter: f64) -> Result<Self, ParameterError> {
        Self::new(parameter)
    }
}

/// Linear dashpot: `eta = m_eff gamma_n`, whatever the normal model.
///
/// With Hooke, the closed forms of [`crate::restitution::linear_dashpot`] hold.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearDashpot {
    gamma_n: f64,
}

impl LinearDashpot {
    /// Damping rate `gamma_n` (1/time).
    pub fn new(gamma_n: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            gamma_n: non_negative("gamma_n", gamma_n)?,
        })
    }
}

impl DampingModel for LinearDashpot {
    const NAME: &'static str = "linear";
    #[inline]
    fn coefficient<N: NormalModel>(&self, _: &N, k: &ContactKinematics, _scale: f64) -> f64 {
        k.effective_mass * self.gamma_n
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn coefficient_lanes<N: NormalModel>(&self, _: &N, k: &KinematicsLanes, _: Lane) -> Lane {
        k.effective_mass * Lane::splat(self.gamma_n)
    }
    fn parameter(&self) -> f64 {
        self.gamma_n
    }
    fn with_parameter(self, parameter: f64) -> Result<Self, ParameterError> {
        Self::new(parameter)
    }
}
