//! A scene's binary-collision table (`[protocol] kind = "collide"`): its grains' size classes
//! collided two by two, or each against a flat wall, with the law between their materials
//! (the law the step uses for that pair), at each impact speed asked for.

use crate::SimError;
use crate::law_choice::{Damping, LawSpec, LawVisitor, Normal, Tangential};
use crate::presets::Preset;
use crate::protocol::collide::{Collision, CollisionReport, Partner, TimeStep, collide};
use granular_core::ContactLaw;
use serde::Serialize;

/// What the table collides: the impact speeds and the partner.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSpec {
    /// Normal impact speeds, each positive.
    pub normal_speeds: Vec<f64>,
    /// Tangential speeds of the contact point, each at least zero.
    pub tangential_speeds: Vec<f64>,
    /// Each class against a flat wall of infinite mass, instead of each pair of classes.
    pub wall: bool,
    /// The time step as a fraction of the elastic contact time of each impact.
    pub dt_fraction: f64,
}

/// One grain of the table: a size class's diameter, its material (the index into the scene's
/// materials) and that material's density.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableGrain {
    /// Diameter.
    pub diameter: f64,
    /// Material, the index of its `[[material]]` table (0 with one material).
    pub material: usize,
    /// The material's density.
    pub density: f64,
}

/// One impact of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableRow {
    /// The first grain.
    pub grain_1: TableGrain,
    /// The second grain; `None` against a wall.
    pub grain_2: Option<TableGrain>,
    /// What was measured.
    pub report: CollisionReport,
}

/// The grains a scene's table collides: each class of a mixture in its order (each of its
/// material), the one size of a monodisperse scene, the smallest and the largest diameter of a
/// continuous distribution (of the first material).
pub fn table_grains(preset: &Preset) -> Vec<TableGrain> {
    use crate::state::sizes::Sizes;
    let diameters: Vec<f64> = match &preset.sizes {
        Sizes::One { diameter } => vec![*diameter],
        Sizes::Mixture { diameters, .. } => diameters.clone(),
        Sizes::Uniform { .. } | Sizes::LogNormal { .. } => {
            vec![preset.sizes.smallest(), preset.sizes.largest()]
        }
    };
    diameters
        .iter()
        .enumerate()
        .map(|(class, &diameter)| {
            let material = preset.class_materials.get(class).copied().unwrap_or(0);
            TableGrain {
                diameter,
                material,
                density: preset
                    .material_densities
                    .get(material)
                    .copied()
                    .unwrap_or(preset.density),
            }
        })
        .collect()
}

/// The law between materials `a` and `b`: the scene's mixed law with several materials, its
/// one law otherwise.
fn pair_law(preset: &Preset, a: usize, b: usize) -> &LawSpec {
    let count = preset.material_densities.len();
    preset
        .material_laws
        .get(a * count + b)
        .unwrap_or(&preset.law)
}

/// The table: for each pair of [`table_grains`] `(k, l)` with `k <= l` (or each grain against a
/// wall), each normal speed, each tangential speed, in that order.
pub fn collision_table(preset: &Preset, spec: &TableSpec) -> Result<Vec<TableRow>, SimError> {
    let grains = table_grains(preset);
    let pairs: Vec<(TableGrain, Option<TableGrain>)> = if spec.wall {
        grains.iter().map(|g| (*g, None)).collect()
    } else {
        (0..grains.len())
            .flat_map(|k| (k..grains.len()).map(move |l| (k, l)))
            .map(|(k, l)| (grains[k], Some(grains[l])))
            .collect()
    };
    let mut rows = Vec::new();
    for (grain_1, grain_2) in pairs {
        let partner = grain_2.unwrap_or(grain_1);
        let law = pair_law(preset, grain_1.material, partner.material);
        for &normal_speed in &spec.normal_speeds {
            for &tangential_speed in &spec.tangential_speeds {
                let collision = Collision {
                    diameter_1: grain_1.diameter,
                    diameter_2: partner.diameter,
                    density: grain_1.density,
                    density_2: Some(partner.density),
                    partner: if grain_2.is_some() {
                        Partner::Sphere
                    } else {
                        Partner::Wall
                    },
                    normal_speed,
                    tangential_speed,
                    time_step: TimeStep::FractionOfContact(spec.dt_fraction),
                };
                let report = law.visit(Impact(&collision)).map_err(|e| {
                    SimError::Invalid(format!(
                        "[protocol] kind = \"collide\", d {} against {} at normal speed \
                         {normal_speed} and tangential speed {tangential_speed}: {e}",
                        grain_1.diameter,
                        match grain_2 {
                            Some(g) => format!("d {}", g.diameter),
                            None => "a wall".into(),
                        }
                    ))
                })?;
                rows.push(TableRow {
                    grain_1,
                    grain_2,
                    report,
                });
            }
        }
    }
    Ok(rows)
}

/// One collision with a law compiled.
struct Impact<'a>(&'a Collision);

impl LawVisitor for Impact<'_> {
    type Output = CollisionReport;
    fn visit<N: Normal, D: Damping, T: Tangential>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<CollisionReport, SimError> {
        collide(law, self.0)
    }
}
