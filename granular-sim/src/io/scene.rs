//! Scenes as TOML: every option of a shear run with documented defaults. `granular shear
//! --scene FILE` reads one; every run writes the resolved scene next to its results.

use crate::SimError;
use crate::presets::PresetName;
use crate::state::boundary::BoundaryKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A shear run. Unknown keys are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Preset (`ds1`, `ds2`, `ds3`). Default `ds1`.
    pub preset: PresetName,
    /// Number of grains. Default 1000.
    pub particles: usize,
    /// Target inertial number. Default 0.1.
    pub inertial: f64,
    /// Strain before measuring. Default 1.
    pub transient_strain: f64,
    /// Strain measured over. Default 2.
    pub strain: f64,
    /// Blocks of the block averages. Default 5.
    pub blocks: usize,
    /// Packing seed. Default 1.
    pub seed: u64,
    /// Time step as a fraction of the contact time at the confining pressure. Default 0.02.
    pub dt_fraction: f64,
    /// Threads of the force loop (results do not depend on it). Default 1.
    pub threads: usize,
    /// Boundary: `lees-edwards` (periodic with sheared images, constant `sigma_yy` by the cell
    /// height) or `walls` (rough walls, the top one free in y under the pressure; measured in
    /// the middle 30% of the gap). Default `lees-edwards`.
    pub boundary: BoundaryKind,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            preset: PresetName::Ds1,
            particles: 1000,
            inertial: 0.1,
            transient_strain: 1.0,
            strain: 2.0,
            blocks: 5,
            seed: 1,
            dt_fraction: 0.02,
            threads: 1,
            boundary: BoundaryKind::LeesEdwards,
        }
    }
}

impl Scene {
    /// Read a TOML scene; errors name the file, the key and the line.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| SimError::input(path, e.to_string()))?;
        let scene: Self = toml::from_str(&text)
            .map_err(|e| SimError::input(path, e.to_string().trim_end().to_string()))?;
        scene.validate()?;
        Ok(scene)
    }

    /// Check every value against its limit.
    pub fn validate(&self) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(message));
        if !(self.inertial.is_finite() && self.inertial > 0.0) {
            return invalid(format!(
                "inertial number I = {} must be positive",
                self.inertial
            ));
        }
        if self.particles < 10 {
            return invalid(format!(
                "--particles {}: at least 10 grains are needed",
                self.particles
            ));
        }
        if !(self.strain.is_finite() && self.strain > 0.0) || self.blocks < 2 {
            return invalid(format!(
                "--strain {} must be positive and --blocks {} at least 2",
                self.strain, self.blocks
            ));
        }
        if !(self.transient_strain.is_finite() && self.transient_strain >= 0.0) {
            return invalid(format!(
                "transient_strain = {} must be finite and >= 0",
                self.transient_strain
            ));
        }
        if !(self.dt_fraction.is_finite() && self.dt_fraction > 0.0 && self.dt_fraction <= 0.1) {
            return invalid(format!(
                "--dt-fraction {} must lie in (0, 0.1]",
                self.dt_fraction
            ));
        }
        if self.threads == 0 {
            return invalid("--threads 0: at least one thread is needed".into());
        }
        Ok(())
    }

    /// The shear run this scene describes.
    pub fn run(&self) -> crate::protocol::shear::ShearRun {
        crate::protocol::shear::ShearRun {
            particles: self.particles,
            inertial: self.inertial,
            transient_strain: self.transient_strain,
            strain: self.strain,
            blocks: self.blocks,
            seed: self.seed,
            dt_fraction: self.dt_fraction,
        }
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Invalid(e.to_string()))
    }
}
