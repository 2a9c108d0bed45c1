//! The presets DS1, DS2, DS3 of docs/physics.md §6, in reduced units: small diameter 1,
//! grain density 1, confining pressure 1.
//!
//! These are our choices (the paper's Fig. 1c is not in the text we have): they keep what
//! the text says (DS2 = DS1 with a higher restitution, DS3 = DS1 with a higher grain friction,
//! restitution falling with impact speed) and fix the rest.

use crate::SimError;
use granular_core::{Attraction, ContactLaw, Hertz, HistorySpring, LammpsParameters, Viscoelastic};

/// The presets' names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum PresetName {
    /// DS1: Hertz + viscoelastic + history, gamma_n 2000, mu_p 0.4.
    Ds1,
    /// DS2: DS1 with a higher restitution (gamma_n 250).
    Ds2,
    /// DS3: DS1 with a higher grain friction (mu_p 0.8).
    Ds3,
}

crate::named!(PresetName, "preset", Ds1 => "ds1", Ds2 => "ds2", Ds3 => "ds3");

/// A named data set: the contact law and the grains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    /// Its name.
    pub name: PresetName,
    /// LAMMPS `gran/hertz/history` parameters.
    pub parameters: LammpsParameters,
    /// Small diameter.
    pub small_diameter: f64,
    /// Large diameter (20% bidispersity).
    pub large_diameter: f64,
    /// Grain density.
    pub density: f64,
}

const KN: f64 = 1e5;

impl Preset {
    /// The preset called `name`, or an error listing the names.
    pub fn named(name: &str) -> Result<Self, SimError> {
        Self::new(name.parse().map_err(SimError::Invalid)?)
    }

    /// The preset `name`.
    pub fn new(name: PresetName) -> Result<Self, SimError> {
        let (gamma_n, gamma_t, friction) = match name {
            PresetName::Ds1 => (2000.0, 1000.0, 0.4),
            PresetName::Ds2 => (250.0, 125.0, 0.4),
            PresetName::Ds3 => (2000.0, 1000.0, 0.8),
        };
        Ok(Self {
            name,
            parameters: LammpsParameters::new(
                KN,
                LammpsParameters::default_kt(KN),
                gamma_n,
                gamma_t,
                friction,
            )?,
            small_diameter: 1.0,
            large_diameter: 1.2,
            density: 1.0,
        })
    }

    /// The contact law: Hertz + viscoelastic + history spring (LAMMPS `gran/hertz/history`),
    /// with the normal force clamped at zero (LAMMPS `limit_damping`), as the viscoelastic
    /// restitution series assumes.
    pub fn law(&self) -> Result<ContactLaw<Hertz, Viscoelastic, HistorySpring>, SimError> {
        Ok(self
            .parameters
            .hertz_history()?
            .with_attraction(Attraction::Clamp))
    }
}
