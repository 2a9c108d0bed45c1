//! Rough walls: the paper's transient set-up (its section 3.3). Grains glued into a bottom and a
//! top wall, periodic in x and z; the walls move in x at `-V/2` and `+V/2`. The bottom wall is
//! fixed in y; the top wall is free in y, with ten times the mass of its grains, pushed down by
//! the target pressure:
//!
//! `M dv_y/dt = F_y - P A - M alpha_w v_y`,
//!
//! `F_y` the contact force of the flowing grains on the top wall's grains, `A = Lx Lz`, and
//! `alpha_w` a drag on the wall alone (the paper's damping "to prevent the boundary from
//! accelerating upward too quickly or oscillating"; it acts outside the grains' ledger). Wall grains
//! neither rotate nor feel each other; in a contact they count as infinitely massive (they belong
//! to a rigid wall). The power the walls put into the flowing grains, `-sum_w F_w . v_w` over the
//! wall grains (`F_w` the contact force on wall grain w), is the ledger's boundary work.
//!
//! The grains are ordered flowing first, then the bottom wall's, then the top wall's.

use granular_core::Vector;

/// The two walls and the top wall's vertical motion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Walls {
    /// Grains `[0, free)` flow.
    pub free: usize,
    /// Grains `[free, top_start)` are the bottom wall's, `[top_start, N)` the top wall's.
    pub top_start: usize,
    /// Relative wall speed `V`: the bottom moves at `-V/2`, the top at `+V/2` along x.
    pub speed: f64,
    /// Mass of the top wall (ten times that of its grains).
    pub top_mass: f64,
    /// Vertical velocity of the top wall.
    pub top_velocity: f64,
    /// Pressure pushing the top wall down.
    pub pressure: f64,
    /// Drag rate `alpha_w` on the top wall's vertical motion (1/time).
    #[serde(default)]
    pub drag: f64,
    /// y of the bottom wall's inner surface (fixed).
    pub bottom_surface: f64,
    /// y of the top wall's inner surface (moves with the wall).
    pub top_surface: f64,
    /// Contact force of the flowing grains on the top wall along y, at the last evaluation.
    pub top_force: f64,
}

impl Walls {
    /// Gap between the inner surfaces, `H`.
    pub fn gap(&self) -> f64 {
        self.top_surface - self.bottom_surface
    }

    /// Nominal shear rate `V / H`.
    pub fn shear_rate(&self) -> f64 {
        self.speed / self.gap()
    }

    /// Linear profile between the walls, `V (y - y_mid) / H` along x, held at `+-V/2` outside.
    pub fn mean_flow(&self, y: f64) -> Vector {
        let middle = 0.5 * (self.bottom_surface + self.top_surface);
        let v = (self.speed * (y - middle) / self.gap()).clamp(-0.5 * self.speed, 0.5 * self.speed);
        Vector::new(v, 0.0, 0.0)
    }

    /// Whether grain `i` belongs to a wall.
    pub fn is_wall(&self, i: usize) -> bool {
        i >= self.free
    }

    /// Velocity of wall grain `i` (`i >= free`).
    pub fn velocity(&self, i: usize) -> Vector {
        if i < self.top_start {
            Vector::new(-0.5 * self.speed, 0.0, 0.0)
        } else {
            Vector::new(0.5 * self.speed, self.top_velocity, 0.0)
        }
    }

    /// Acceleration of the top wall under the contact force `force`, the pressure and the drag.
    pub fn top_acceleration(&self, force: f64, area: f64) -> f64 {
        (force - self.pressure * area) / self.top_mass - self.drag * self.top_velocity
    }
}
