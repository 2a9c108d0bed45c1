//! The grains and material a run is made of ([`Preset`]): the presets DS1, DS2, DS3 of
//! docs/physics.md §6, read from the scene files in `scenes/` (built into the library), or a
//! scene's own `[material]`, `[grains]` and `[cell]` tables.
//!
//! The presets are our choices (the paper's Fig. 1c is not in the text we have): they keep what
//! the text says (DS2 = DS1 with a higher restitution, DS3 = DS1 with a higher grain friction,
//! restitution falling with impact speed) and fix the rest, in reduced units: small diameter 1,
//! grain density 1, confining pressure 1.

use crate::SimError;
use crate::io::scene::Scene;
use crate::law_choice::{
    AttractionChoice, DampingChoice, FrameChoice, LawSpec, LawVisitor, NormalChoice,
    TangentialChoice,
};
use crate::material::{CellSpec, Material, Materials};
use crate::simulation::Law;
use crate::state::sizes::Sizes;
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

impl PresetName {
    /// The preset's scene file, as shipped in `scenes/`.
    pub fn scene_file(self) -> &'static str {
        match self {
            PresetName::Ds1 => include_str!("../../scenes/ds1.toml"),
            PresetName::Ds2 => include_str!("../../scenes/ds2.toml"),
            PresetName::Ds3 => include_str!("../../scenes/ds3.toml"),
        }
    }
}

/// The grains and material of a run: a preset's, or a scene's own.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    /// The preset's name; `None` for a scene's own material or grains.
    pub name: Option<PresetName>,
    /// The contact law (its damping calibrated where the scene gave a restitution); with
    /// several materials, the first one's with itself.
    pub law: LawSpec,
    /// With several materials, the law between materials `a` and `b` at `a * count + b`
    /// ([`crate::material::mixed`]); empty with one.
    pub material_laws: Vec<LawSpec>,
    /// With several materials, each one's density, and the material of each size class of a
    /// mixture (`grains.materials`); empty with one.
    pub material_densities: Vec<f64>,
    /// The material of each class of the size distribution ([`Sizes::classes`]); empty where
    /// every grain is of the first material.
    pub class_materials: Vec<usize>,
    /// The size distribution.
    pub sizes: Sizes,
    /// Smallest diameter (the length the time step and the skin are scaled by).
    pub small_diameter: f64,
    /// Largest diameter (the neighbour bins).
    pub large_diameter: f64,
    /// Grain density.
    pub density: f64,
    /// Confining pressure.
    pub pressure: f64,
    /// Between rough walls: the thickness of each wall's layer of glued grains (`cell.wall_thickness`;
    /// the largest diameter by default).
    pub wall_thickness: f64,
    /// Between rough walls: the top wall's mass over its grains' (`cell.wall_mass_ratio`; 10 by
    /// default).
    pub wall_mass_ratio: f64,
    /// Between rough walls in steady shear: the top wall's drag in units of the inverse time
    /// scale (`cell.wall_drag`; [`crate::material::WALL_DRAG`] by default).
    pub wall_drag: f64,
    /// Between rough walls in steady shear: the measured middle layer's share of the gap
    /// (`cell.layer_fraction`; [`crate::material::WALL_LAYER_FRACTION`] by default).
    pub wall_layer_fraction: f64,
}

impl Preset {
    /// The preset called `name`, or an error listing the names.
    pub fn named(name: &str) -> Result<Self, SimError> {
        Self::new(name.parse().map_err(SimError::Invalid)?)
    }

    /// The preset `name`, read from its scene file.
    pub fn new(name: PresetName) -> Result<Self, SimError> {
        let (material, sizes, cell) = Self::tables(name)?;
        let mut preset = Self::from_tables(&material, &sizes, &cell)?;
        preset.name = Some(name);
        Ok(preset)
    }

    /// The `[material]`, `[grains]` and `[cell]` tables of the preset `name`'s scene file.
    pub fn tables(name: PresetName) -> Result<(Materials, Sizes, CellSpec), SimError> {
        let scene = Scene::parse(name.scene_file(), &format!("scenes/{name}.toml"))?;
        let (Some(material), Some(sizes), Some(cell)) = (scene.material, scene.grains, scene.cell)
        else {
            return Err(SimError::Invalid(format!(
                "scenes/{name}.toml lacks one of [material], [grains], [cell]"
            )));
        };
        Ok((material, sizes, cell))
    }

    /// A scene's own grains and materials, checked.
    pub fn from_tables(
        materials: &Materials,
        sizes: &Sizes,
        cell: &CellSpec,
    ) -> Result<Self, SimError> {
        sizes.validate()?;
        cell.validate(sizes.largest())?;
        let list = materials.list();
        if list.is_empty() {
            return Err(SimError::Invalid(
                "material = []: a scene needs at least one material".into(),
            ));
        }
        let laws = list
            .iter()
            .map(|m| m.law(sizes.smallest(), cell.pressure))
            .collect::<Result<Vec<_>, _>>()?;
        let densities = list
            .iter()
            .map(Material::density)
            .collect::<Result<Vec<_>, _>>()?;
        let class_materials = crate::material::class_materials(list, &laws, sizes)?;
        let several = list.len() > 1;
        Ok(Self {
            name: None,
            law: laws[0],
            material_laws: if several {
                laws.iter()
                    .flat_map(|a| laws.iter().map(|b| crate::material::mixed(a, b)))
                    .collect()
            } else {
                Vec::new()
            },
            density: crate::material::mean_density(sizes, &class_materials, &densities),
            material_densities: if several { densities } else { Vec::new() },
            class_materials,
            sizes: sizes.clone(),
            small_diameter: sizes.smallest(),
            large_diameter: sizes.largest(),
            pressure: cell.pressure,
            wall_thickness: cell.wall_thickness.unwrap_or(sizes.largest()),
            wall_mass_ratio: cell
                .wall_mass_ratio
                .unwrap_or(crate::material::WALL_MASS_RATIO),
            wall_drag: cell.wall_drag.unwrap_or(crate::material::WALL_DRAG),
            wall_layer_fraction: cell
                .layer_fraction
                .unwrap_or(crate::material::WALL_LAYER_FRACTION),
        })
    }

    /// The walls' layer thickness for a prepared cell `height` high: refused, naming the key,
    /// where it is not under a quarter of it.
    pub fn wall_layer(&self, height: f64) -> Result<f64, SimError> {
        let t = self.wall_thickness;
        if 4.0 * t < height {
            Ok(t)
        } else {
            Err(SimError::Invalid(format!(
                "cell.wall_thickness = {t}: the walls' layers must each be under a quarter of the \
                 prepared cell's height, {height} (more particles make the cell taller)"
            )))
        }
    }

    /// The laws between the materials (of the run's models, the first [`Preset::contact_law`]),
    /// `a * count + b`; empty with one material.
    pub fn material_laws(&self) -> Result<Vec<Law>, SimError> {
        self.material_laws.iter().map(LawSpec::law).collect()
    }

    /// The name reports and default folders use: the preset's, or `scene`.
    pub fn label(&self) -> &'static str {
        use crate::names::Named;
        self.name.map_or("scene", |n| n.name())
    }

    /// The time scale `d sqrt(rho / P)` (`d` the smallest diameter): rates the protocols fix in
    /// reduced units (the control's least rate, the walls' drag, the transient's damping) are
    /// in units of its inverse, so that a scene in any consistent units runs the same flow.
    pub fn time_scale(&self) -> f64 {
        self.small_diameter * (self.density / self.pressure).sqrt()
    }

    /// The most strain the pressure control may apply in a step: a fifth of the overlap of two
    /// small grains under the pressure, relative to their diameter (so that the control moves
    /// stiff grains as gently as soft ones), and at most 1e-4 (the limit the presets' runs were
    /// made with, which the fifth exceeds for them: 1.5e-4).
    pub fn control_strain_limit(&self) -> f64 {
        (0.2 * self.relative_overlap()).min(1e-4)
    }

    /// The pressure control's rate while a packing is compressed: `1 / (20 t_c)`, the relaxation
    /// over about 20 contact times, and at most `375 (delta / d) / t_c` with `delta / d` as in
    /// [`Preset::control_strain_limit`] (five times that limit): the pressure's response to a
    /// strain grows as `d / delta`, so stiffer grains need a gentler control to settle rather
    /// than overshoot. The presets' rate is the first (`375 delta / d` is 0.276 for them).
    pub fn compression_rate(&self) -> f64 {
        let t_c = crate::protocol::prepare::contact_time(self, self.pressure);
        (1.0 / (20.0 * t_c)).min(375.0 * self.relative_overlap() / t_c)
    }

    /// The overlap of two small grains under the pressure relative to their diameter:
    /// `(P d^2 / (k_n sqrt(d/4)))^(2/3) / d` for Hertz, `P d^2 / (k_n d)` for Hooke.
    fn relative_overlap(&self) -> f64 {
        let d = self.small_diameter;
        let force = self.pressure * d * d;
        match self.law.normal {
            NormalChoice::Hertz => (force / (self.law.kn * (0.25 * d).sqrt())).powf(2.0 / 3.0) / d,
            NormalChoice::Hooke => force / self.law.kn / d,
        }
    }

    /// Whether the contact law is the presets' (LAMMPS `gran/hertz/history`, clamped, the
    /// history projected).
    pub fn has_preset_law(&self) -> bool {
        let l = &self.law;
        (l.normal, l.damping, l.tangential, l.attraction, l.frame)
            == (
                NormalChoice::Hertz,
                DampingChoice::Viscoelastic,
                TangentialChoice::History,
                AttractionChoice::Clamp,
                FrameChoice::Project,
            )
    }

    /// The contact law as the presets run it: Hertz + viscoelastic + history spring (LAMMPS
    /// `gran/hertz/history`), with the normal force clamped at zero (LAMMPS `limit_damping`),
    /// as the viscoelastic restitution series assumes. An error for a scene of another law
    /// (which [`Preset::visit_law`] runs).
    pub fn law(&self) -> Result<ContactLaw<Hertz, Viscoelastic, HistorySpring>, SimError> {
        if !self.has_preset_law() {
            return Err(SimError::Invalid(format!(
                "this protocol runs the presets' law ({}) only; the scene's is {}",
                crate::material::SHEAR_LAW,
                self.law_name()
            )));
        }
        let l = &self.law;
        Ok(
            LammpsParameters::new(l.kn, l.kt, l.damping_parameter, l.gamma_t, l.friction)?
                .hertz_history()?
                .with_attraction(Attraction::Clamp),
        )
    }

    /// The scene's contact law, its type erased (the presets' is the law [`Preset::law`] gives).
    pub fn contact_law(&self) -> Result<Law, SimError> {
        if self.has_preset_law() {
            Ok(self.law()?.into())
        } else {
            self.law.law()
        }
    }

    /// Hand the scene's contact law, compiled, to `visitor` (the presets' law is the same law
    /// [`Preset::law`] gives).
    pub fn visit_law<V: LawVisitor>(&self, visitor: V) -> Result<V::Output, SimError> {
        if self.has_preset_law() {
            visitor.visit(self.law()?)
        } else {
            self.law.visit(visitor)
        }
    }

    /// The contact law in words (`hertz + viscoelastic + history, clamped`).
    pub fn law_name(&self) -> String {
        let l = &self.law;
        let attraction = match l.attraction {
            AttractionChoice::Clamp => "clamped",
            AttractionChoice::Allow => "attraction allowed",
        };
        let frame = match (l.tangential, l.frame) {
            (TangentialChoice::None, _) | (_, FrameChoice::Project) => "",
            (_, FrameChoice::Rotate) => ", history rotated",
        };
        format!(
            "{} + {} + {}, {attraction}{frame}",
            l.normal, l.damping, l.tangential
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scene files give the numbers the presets had in code before they became files.
    #[test]
    fn the_preset_files_hold_the_presets_numbers() {
        for (name, gamma_n, gamma_t, mu_p) in [
            (PresetName::Ds1, 2000.0, 1000.0, 0.4),
            (PresetName::Ds2, 250.0, 125.0, 0.4),
            (PresetName::Ds3, 2000.0, 1000.0, 0.8),
        ] {
            let p = Preset::new(name).unwrap();
            let kn = 1e5;
            assert_eq!(
                p.law().unwrap(),
                LammpsParameters::new(kn, LammpsParameters::default_kt(kn), gamma_n, gamma_t, mu_p)
                    .unwrap()
                    .hertz_history()
                    .unwrap()
                    .with_attraction(Attraction::Clamp)
            );
            assert!(p.has_preset_law());
            assert_eq!((p.small_diameter, p.large_diameter), (1.0, 1.2));
            assert_eq!((p.density, p.pressure), (1.0, 1.0));
            assert_eq!(p.sizes, Sizes::bidisperse(1.0, 1.2));
            assert_eq!(p.name, Some(name));
        }
    }
}
