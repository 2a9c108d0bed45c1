//! The grains, as a structure of arrays.

use granular_core::Vector;

/// State of every grain (structure of arrays: the force loop streams what it needs).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Grains {
    /// Centres, inside the cell.
    pub position: Vec<Vector>,
    /// Velocities (total, not relative to the mean flow).
    pub velocity: Vec<Vector>,
    /// Angular velocities.
    pub angular_velocity: Vec<Vector>,
    /// Radii.
    pub radius: Vec<f64>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Each grain's material, an index into the scene's materials; empty where every grain is
    /// of one material (as checkpoints of one material keep it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub material: Vec<u16>,
    /// Each grain's identifier, which stays with it when a simulation renumbers its grains in
    /// spatial order ([`crate::simulation::Simulation::sort_grains`]): what dumps and exports
    /// write. Empty while every grain's identifier is its index (as until the first sort).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub id: Vec<u32>,
}

impl Grains {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The material of grain `i` (0 where the grains are of one material).
    #[inline]
    pub fn material_of(&self, i: usize) -> usize {
        self.material.get(i).map_or(0, |&m| usize::from(m))
    }

    /// The identifier of grain `i` (its index until the grains are renumbered).
    #[inline]
    pub fn id_of(&self, i: usize) -> usize {
        self.id.get(i).map_or(i, |&id| id as usize)
    }

    /// The index of the grain identified as `id`, if there is one (a search over the grains
    /// once they are renumbered).
    pub fn index_of(&self, id: usize) -> Option<usize> {
        if self.id.is_empty() {
            (id < self.len()).then_some(id)
        } else {
            self.id.iter().position(|&k| k as usize == id)
        }
    }

    /// The grains in the order `order` (a permutation of their indices). Identifiers go with
    /// their grains where they are kept; where they are not, the new indices are the
    /// identifiers (a new numbering, as a packing's).
    pub fn permuted(&self, order: &[usize]) -> Self {
        Self {
            position: order.iter().map(|&i| self.position[i]).collect(),
            velocity: order.iter().map(|&i| self.velocity[i]).collect(),
            angular_velocity: order.iter().map(|&i| self.angular_velocity[i]).collect(),
            radius: order.iter().map(|&i| self.radius[i]).collect(),
            mass: order.iter().map(|&i| self.mass[i]).collect(),
            material: if self.material.is_empty() {
                Vec::new()
            } else {
                order.iter().map(|&i| self.material[i]).collect()
            },
            id: if self.id.is_empty() {
                Vec::new()
            } else {
                order.iter().map(|&i| self.id[i]).collect()
            },
        }
    }

    /// Moment of inertia of grain `i`, `(2/5) m R^2` (solid sphere).
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    /// Add a grain of `radius` and `density` at rest.
    pub fn push(&mut self, position: Vector, radius: f64, density: f64) {
        self.position.push(position);
        self.velocity.push(Vector::zeros());
        self.angular_velocity.push(Vector::zeros());
        self.radius.push(radius);
        self.mass
            .push(density * 4.0 / 3.0 * core::f64::consts::PI * radius * radius * radius);
    }

    /// Total volume of the grains.
    pub fn solid_volume(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| 4.0 / 3.0 * core::f64::consts::PI * r * r * r)
            .sum()
    }

    /// Total momentum.
    pub fn momentum(&self) -> Vector {
        self.velocity
            .iter()
            .zip(&self.mass)
            .map(|(v, m)| v * *m)
            .sum()
    }
}
