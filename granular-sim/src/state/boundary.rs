//! What bounds the cell in y (docs/physics.md §3): Lees-Edwards images sliding at the shear
//! rate, or rough walls. Periodic in x and z either way.

use crate::state::cell::ShearCell;
use crate::state::walls::Walls;
use granular_core::Vector;

/// Which boundary a scene asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum BoundaryKind {
    /// Lees-Edwards images at constant `sigma_yy` (the cell height follows the pressure).
    LeesEdwards,
    /// Lees-Edwards images at constant volume (the scene's `cell.solid_fraction`, or the
    /// prepared packing's): the pressure measured, not imposed.
    LeesEdwardsConstantVolume,
    /// Rough walls, the top one free in y under the pressure; measured in the middle layer.
    Walls,
}

crate::named!(
    BoundaryKind,
    "boundary",
    LeesEdwards => "lees-edwards",
    LeesEdwardsConstantVolume => "lees-edwards-constant-volume",
    Walls => "walls"
);

/// The boundary in y. It serializes as the optional walls of earlier checkpoints (`null` for
/// Lees-Edwards images), so those still load.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "Option<Walls>", into = "Option<Walls>")]
pub enum Boundary {
    /// Lees-Edwards images: the y images slide at the cell's shear rate.
    #[default]
    LeesEdwards,
    /// Rough walls of glued grains ([`crate::simulation::Simulation::attach_walls`]).
    Walls(Walls),
}

impl From<Option<Walls>> for Boundary {
    fn from(walls: Option<Walls>) -> Self {
        walls.map_or(Self::LeesEdwards, Self::Walls)
    }
}

impl From<Boundary> for Option<Walls> {
    fn from(boundary: Boundary) -> Self {
        boundary.walls()
    }
}

impl Boundary {
    /// The walls, if the boundary is walls.
    pub fn walls(&self) -> Option<Walls> {
        match self {
            Self::Walls(walls) => Some(*walls),
            Self::LeesEdwards => None,
        }
    }

    /// The mean flow at height `y`: the Lees-Edwards streaming velocity, or the linear profile
    /// between the walls.
    pub fn mean_flow(&self, cell: &ShearCell, y: f64) -> Vector {
        match self {
            Self::Walls(walls) => walls.mean_flow(y),
            Self::LeesEdwards => cell.streaming_velocity(y),
        }
    }

    /// Nominal shear rate: the cell's, or `V / H` between walls.
    pub fn shear_rate(&self, cell: &ShearCell) -> f64 {
        match self {
            Self::Walls(walls) => walls.shear_rate(),
            Self::LeesEdwards => cell.shear_rate,
        }
    }

    /// Volume of the flowing region: the cell, or `Lx Lz H` between walls.
    pub fn volume(&self, cell: &ShearCell) -> f64 {
        match self {
            Self::Walls(walls) => cell.length.x * cell.length.z * walls.gap(),
            Self::LeesEdwards => cell.volume(),
        }
    }

    /// The frame of the ledger's kinetic energy: the streaming velocity with Lees-Edwards
    /// images (SLLOD), the laboratory between walls (whose work is booked).
    pub fn ledger_flow(&self, cell: &ShearCell, y: f64) -> Vector {
        match self {
            Self::Walls(_) => Vector::zeros(),
            Self::LeesEdwards => cell.streaming_velocity(y),
        }
    }
}
