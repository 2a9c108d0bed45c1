//! A scene's material (the `[material]` table): the contact law's parameters in LAMMPS's
//! numbers and the grain density, and the cell's confining pressure (the `[cell]` table).

use crate::SimError;
use granular_core::LammpsParameters;
use serde::{Deserialize, Serialize};

/// The law the shear, sweep and transient protocols run: LAMMPS `gran/hertz/history` with the
/// normal force clamped at zero (`limit_damping`).
pub const SHEAR_LAW: &str = "hertz + viscoelastic + history, clamped";

/// The `[material]` table. Unknown keys are refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// LAMMPS `Kn` (force per area for Hertz). Required, positive.
    pub kn: f64,
    /// LAMMPS `Kt`; left out, LAMMPS's `NULL`, `2/7 Kn`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kt: Option<f64>,
    /// LAMMPS `gamma_n`, 1 / (time length) for Hertz (the dashpot is
    /// `m_eff gamma_n v_n sqrt(delta R)`). Required, >= 0.
    pub gamma_n: f64,
    /// LAMMPS `gamma_t`; left out, LAMMPS's `NULL`, `gamma_n / 2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_t: Option<f64>,
    /// The grain friction `mu_p` (LAMMPS `xmu`). Required, >= 0.
    pub mu_p: f64,
    /// Grain density. Required, positive.
    pub density: f64,
}

impl Material {
    /// The five LAMMPS numbers, checked; errors name the key (`material.KEY`), the value and the
    /// limit.
    pub fn parameters(&self) -> Result<LammpsParameters, SimError> {
        let kt = self.kt.unwrap_or(LammpsParameters::default_kt(self.kn));
        let gamma_t = self.gamma_t.unwrap_or(0.5 * self.gamma_n);
        for (key, value, zero_allowed) in [
            ("kn", self.kn, false),
            ("kt", kt, false),
            ("gamma_n", self.gamma_n, true),
            ("gamma_t", gamma_t, true),
            ("mu_p", self.mu_p, true),
            ("density", self.density, false),
        ] {
            let fine = value.is_finite() && (value > 0.0 || (zero_allowed && value == 0.0));
            // A subnormal stiffness or density gives infinite times and forces.
            if !fine || (!zero_allowed && value < f64::MIN_POSITIVE) {
                let limit = if zero_allowed {
                    "finite and >= 0"
                } else {
                    "finite and positive (normal, not subnormal)"
                };
                return Err(SimError::Invalid(format!(
                    "material.{key} = {value}: must be {limit}"
                )));
            }
        }
        Ok(LammpsParameters::new(
            self.kn,
            kt,
            self.gamma_n,
            gamma_t,
            self.mu_p,
        )?)
    }
}

/// The `[cell]` table. Unknown keys are refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// The confining pressure (compression positive): the target of the pressure control, or
    /// the load on the top wall. Required, positive.
    pub pressure: f64,
}

impl CellSpec {
    /// Check the pressure: finite, positive, normal.
    pub fn validate(&self) -> Result<(), SimError> {
        let p = self.pressure;
        if p.is_finite() && p >= f64::MIN_POSITIVE {
            Ok(())
        } else {
            Err(SimError::Invalid(format!(
                "cell.pressure = {p}: the confining pressure must be finite and positive"
            )))
        }
    }
}
