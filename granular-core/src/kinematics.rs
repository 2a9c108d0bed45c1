//! Contact kinematics of two spheres, or of a sphere and a flat wall.
//!
//! Conventions (docs/physics.md §4): `r_ij = x_i - x_j` with the periodic image already
//! applied by the caller, `n = r_ij / |r_ij|` points from j to i, the overlap is
//! `R_i + R_j - |r_ij|`, and the relative velocity is that of i with respect to j.

use crate::{ParameterError, Vector, finite_vector, positive};

/// Deepest overlap accepted, as a fraction of the smaller radius of the pair.
///
/// Stiff grains at the confining pressure overlap by about 1e-3 of a diameter; a Hertz impact
/// at 100 times the presets' reference speed (v = 10) reaches 0.073 of the radius. Beyond 0.2 the
/// contact laws are far outside their validity and the step has almost surely gone wrong.
pub const MAX_OVERLAP_FRACTION: f64 = 0.2;

/// The state of one sphere as the contact law sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Body {
    /// Centre position.
    pub position: Vector,
    /// Translational velocity.
    pub velocity: Vector,
    /// Angular velocity.
    pub angular_velocity: Vector,
    /// Radius (> 0).
    pub radius: f64,
    /// Mass (> 0; `f64::INFINITY` for a grain glued into a wall).
    pub mass: f64,
}

impl Body {
    /// A sphere at rest. Errors when the radius or mass is not positive and finite, or the
    /// position is not finite.
    pub fn sphere(position: Vector, radius: f64, mass: f64) -> Result<Self, ParameterError> {
        finite_vector("position", &position)?;
        Ok(Self {
            position,
            velocity: Vector::zeros(),
            angular_velocity: Vector::zeros(),
            radius: positive("radius", radius)?,
            mass: positive("mass", mass)?,
        })
    }

    /// A sphere of infinite mass (a wall grain): its motion is imposed, never integrated.
    pub fn fixed(position: Vector, radius: f64) -> Result<Self, ParameterError> {
        finite_vector("position", &position)?;
        Ok(Self {
            position,
            velocity: Vector::zeros(),
            angular_velocity: Vector::zeros(),
            radius: positive("radius", radius)?,
            mass: f64::INFINITY,
        })
    }

    /// The same body with a translational velocity.
    pub fn with_velocity(mut self, velocity: Vector) -> Self {
        self.velocity = velocity;
        self
    }

    /// The same body with an angular velocity.
    pub fn with_angular_velocity(mut self, angular_velocity: Vector) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }

    /// Velocity of the material point at `lever` from the centre: `v + omega x lever`.
    #[inline(always)]
    pub fn point_velocity(&self, lever: &Vector) -> Vector {
        self.velocity + self.angular_velocity.cross(lever)
    }
}

/// A flat, rigid wall of infinite mass: a point on it, its outward unit normal, its velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Wall {
    /// A point of the wall's surface.
    pub point: Vector,
    /// Unit normal pointing into the half space the grains occupy.
    pub normal: Vector,
    /// Translational velocity of the wall.
    pub velocity: Vector,
}

impl Wall {
    /// A wall through `point` with normal `normal` (normalised here), at rest.
    pub fn new(point: Vector, normal: Vector) -> Result<Self, ParameterError> {
        finite_vector("wall point", &point)?;
        finite_vector("wall normal", &normal)?;
        let length = positive("wall normal length", normal.norm())?;
        Ok(Self {
            point,
            normal: normal / length,
            velocity: Vector::zeros(),
        })
    }
}

/// Everything a contact law needs about one contact at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactKinematics {
    /// Unit normal from j to i.
    pub normal: Vector,
    /// Branch vector `l = x_i - x_j` of Eq. 7 (for a wall: from the contact point to x_i, scaled
    /// so that `|l|` is the distance to the wall).
    pub branch: Vector,
    /// Overlap `R_i + R_j - |r_ij|` (> 0 in contact).
    pub overlap: f64,
    /// `R_eff = R_i R_j / (R_i + R_j)` (`R_i` against a wall).
    pub effective_radius: f64,
    /// `m_eff = m_i m_j / (m_i + m_j)` (`m_i` against a wall or an infinite mass).
    pub effective_mass: f64,
    /// Lever arm of i, `R_i` (LAMMPS classic styles).
    pub lever_i: f64,
    /// Lever arm of j, `R_j` (0 for a wall).
    pub lever_j: f64,
    /// Normal relative velocity `v_n = (v_i - v_j) . n`: negative while approaching, so the
    /// overlap rate is `-v_n`.
    pub normal_velocity: f64,
    /// Tangential relative velocity at the contact point, rotations included:
    /// `v_t = (v_i - v_j) - v_n n - (R_i w_i + R_j w_j) x n`.
    pub tangential_velocity: Vector,
    /// Tangential relative displacement over this step, added to the spring history.
    /// [`ContactKinematics::between`] sets `v_t dt` (as LAMMPS); an integrator that evaluates
    /// forces at predicted full-step velocities sets it from half-step velocities with
    /// [`ContactKinematics::with_step_velocities`], which makes the history update a midpoint
    /// rule (second order).
    pub tangential_increment: Vector,
    /// Time step.
    pub dt: f64,
}

impl ContactKinematics {
    /// Kinematics of sphere i against sphere j. Errors on NaN, coincident centres, an overlap
    /// deeper than [`MAX_OVERLAP_FRACTION`] of the smaller radius, two bodies of infinite mass,
    /// or a non-positive `dt`.
    pub fn between(i: &Body, j: &Body, dt: f64) -> Result<Self, ParameterError> {
        positive("dt", dt)?;
        if i.mass.is_infinite() && j.mass.is_infinite() {
            return Err(ParameterError::BothFixed);
        }
        for body in [i, j] {
            finite_vector("position", &body.position)?;
            finite_vector("velocity", &body.velocity)?;
            finite_vector("angular velocity", &body.angular_velocity)?;
        }
        Self::between_finite(i, j, dt)
    }

    /// [`ContactKinematics::between`] for a caller that has already checked `dt > 0` and the
    /// bodies' positions and velocities finite (granular-sim checks every grain once a step, not
    /// once a contact). Coincident centres and too deep an overlap are still errors; a non-finite
    /// state it was not told about gives a non-finite overlap, also an error. Always inlined:
    /// a pair loop compiled for many laws in one crate otherwise calls it out of line.
    #[inline(always)]
    pub fn between_finite(i: &Body, j: &Body, dt: f64) -> Result<Self, ParameterError> {
        let (kinematics, admissible) = Self::between_known(i, j, dt, &PairConstants::of(i, j));
        if !admissible {
            Self::check(i, j, &kinematics)?;
        }
        Ok(kinematics)
    }

    /// [`ContactKinematics::between_finite`] with the pair's constants computed beforehand
    /// (`constants`, [`PairConstants::of`] the same bodies' masses and radii: the same bits),
    /// and without its checks: the flag says whether the contact is admissible (centres apart,
    /// the overlap finite and within [`MAX_OVERLAP_FRACTION`] of the smaller radius), so that a
    /// caller can check a block of contacts at once and name the one refused with
    /// [`ContactKinematics::check`]. Where the flag is false the kinematics are meaningless.
    #[inline(always)]
    pub fn between_known(i: &Body, j: &Body, dt: f64, constants: &PairConstants) -> (Self, bool) {
        let branch = i.position - j.position;
        let distance = branch.norm();
        // One division for the normal, none for the effective mass and radius.
        let normal = branch * (1.0 / distance);
        let overlap = i.radius + j.radius - distance;
        // A NaN distance or overlap fails the comparisons; an infinite distance gives an
        // overlap of minus infinity, refused as not finite (`check`).
        let admissible = (distance > 0.0)
            & (overlap > f64::NEG_INFINITY)
            & (overlap <= MAX_OVERLAP_FRACTION * i.radius.min(j.radius));
        let mut kinematics = Self {
            normal,
            branch,
            overlap,
            effective_radius: constants.effective_radius,
            effective_mass: constants.effective_mass,
            lever_i: i.radius,
            lever_j: j.radius,
            normal_velocity: 0.0,
            tangential_velocity: Vector::zeros(),
            tangential_increment: Vector::zeros(),
            dt,
        };
        let (normal_velocity, tangential) = kinematics.relative_velocity(i, j);
        kinematics.normal_velocity = normal_velocity;
        kinematics.tangential_velocity = tangential;
        kinematics.tangential_increment = tangential * dt;
        (kinematics, admissible)
    }

    /// The error [`ContactKinematics::between_finite`] gives for the contact of `i` and `j`
    /// whose unchecked kinematics ([`ContactKinematics::between_known`]) are `kinematics`:
    /// coincident centres, a non-finite overlap or one too deep; `Ok` for an admissible one.
    pub fn check(i: &Body, j: &Body, kinematics: &Self) -> Result<(), ParameterError> {
        let distance = kinematics.branch.norm();
        if distance.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(ParameterError::CoincidentCentres { distance });
        }
        check_depth(kinematics.overlap, i.radius.min(j.radius))
    }

    /// Kinematics of sphere i against a flat wall.
    pub fn against_wall(i: &Body, wall: &Wall, dt: f64) -> Result<Self, ParameterError> {
        positive("dt", dt)?;
        finite_vector("position", &i.position)?;
        finite_vector("velocity", &i.velocity)?;
        finite_vector("angular velocity", &i.angular_velocity)?;
        let distance = (i.position - wall.point).dot(&wall.normal);
        let overlap = i.radius - distance;
        check_depth(overlap, i.radius)?;
        let normal = wall.normal;
        let wall_body = Body {
            position: i.position - normal * distance,
            velocity: wall.velocity,
            angular_velocity: Vector::zeros(),
            radius: i.radius,
            mass: f64::INFINITY,
        };
        let mut kinematics = Self {
            normal,
            branch: normal * distance,
            overlap,
            effective_radius: i.radius,
            effective_mass: i.mass,
            lever_i: i.radius,
            lever_j: 0.0,
            normal_velocity: 0.0,
            tangential_velocity: Vector::zeros(),
            tangential_increment: Vector::zeros(),
            dt,
        };
        let (normal_velocity, tangential) = kinematics.relative_velocity(i, &wall_body);
        kinematics.normal_velocity = normal_velocity;
        kinematics.tangential_velocity = tangential;
        kinematics.tangential_increment = tangential * dt;
        Ok(kinematics)
    }

    /// Replace the history increment by `v_t dt` computed from other (half-step) velocities of
    /// the same pair, at this contact's geometry.
    pub fn with_step_velocities(mut self, i: &Body, j: &Body) -> Self {
        let (_, tangential) = self.relative_velocity(i, j);
        self.tangential_increment = tangential * self.dt;
        self
    }

    /// Same as [`ContactKinematics::with_step_velocities`] against a wall.
    pub fn with_step_velocities_wall(mut self, i: &Body, wall: &Wall) -> Self {
        let wall_body = Body {
            position: i.position - self.branch,
            velocity: wall.velocity,
            angular_velocity: Vector::zeros(),
            radius: i.radius,
            mass: f64::INFINITY,
        };
        let (_, tangential) = self.relative_velocity(i, &wall_body);
        self.tangential_increment = tangential * self.dt;
        self
    }

    /// Normal and tangential relative velocity of the contact points of i and j.
    #[inline(always)]
    fn relative_velocity(&self, i: &Body, j: &Body) -> (f64, Vector) {
        let n = self.normal;
        let at_i = i.point_velocity(&(-n * self.lever_i));
        let at_j = j.point_velocity(&(n * self.lever_j));
        let centre_relative = i.velocity - j.velocity;
        let normal_velocity = centre_relative.dot(&n);
        let contact_relative = at_i - at_j;
        let tangential = contact_relative - n * contact_relative.dot(&n);
        (normal_velocity, tangential)
    }

    /// A frictionless head-on contact along x with the given overlap and normal velocity, no
    /// rotation: what the restitution integrator and the stability estimate probe the law with.
    pub fn head_on(
        overlap: f64,
        normal_velocity: f64,
        effective_mass: f64,
        effective_radius: f64,
        dt: f64,
    ) -> Self {
        Self {
            normal: Vector::x(),
            branch: Vector::x(),
            overlap,
            effective_radius,
            effective_mass,
            lever_i: 0.0,
            lever_j: 0.0,
            normal_velocity,
            tangential_velocity: Vector::zeros(),
            tangential_increment: Vector::zeros(),
            dt,
        }
    }

    /// Overlap rate `d overlap / dt = -v_n`.
    pub fn overlap_rate(&self) -> f64 {
        -self.normal_velocity
    }
}

/// What a pair's kinematics take from its bodies' masses and radii alone, which do not change
/// while the pair is in a neighbour list: computed once per pair at the list's build, so that a
/// contact costs no division for them ([`ContactKinematics::between_known`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairConstants {
    /// `m_eff = m_i m_j / (m_i + m_j)` (the finite mass against an infinite one).
    pub effective_mass: f64,
    /// `R_eff = R_i R_j / (R_i + R_j)`.
    pub effective_radius: f64,
}

impl PairConstants {
    /// The constants of `i` against `j`: `(m_i m_j (R_i + R_j), R_i R_j (m_i + m_j))` over
    /// `(m_i + m_j)(R_i + R_j)`, one division, when both masses are finite.
    #[inline]
    pub fn of(i: &Body, j: &Body) -> Self {
        let radius_sum = i.radius + j.radius;
        let (effective_mass, effective_radius) = if i.mass.is_finite() && j.mass.is_finite() {
            let mass_sum = i.mass + j.mass;
            let inverse = 1.0 / (mass_sum * radius_sum);
            (
                i.mass * j.mass * radius_sum * inverse,
                i.radius * j.radius * mass_sum * inverse,
            )
        } else {
            (effective(i.mass, j.mass), i.radius * j.radius / radius_sum)
        };
        Self {
            effective_mass,
            effective_radius,
        }
    }
}

/// `m_i m_j / (m_i + m_j)`, with an infinite partner giving the finite mass.
fn effective(mass_i: f64, mass_j: f64) -> f64 {
    if mass_j.is_infinite() {
        mass_i
    } else if mass_i.is_infinite() {
        mass_j
    } else {
        mass_i * mass_j / (mass_i + mass_j)
    }
}

fn check_depth(overlap: f64, radius: f64) -> Result<(), ParameterError> {
    let limit = MAX_OVERLAP_FRACTION * radius;
    if !overlap.is_finite() {
        return Err(ParameterError::NotFinite {
            name: "overlap",
            value: overlap,
        });
    }
    if overlap > limit {
        return Err(ParameterError::OverlapTooDeep {
            overlap,
            radius,
            fraction: MAX_OVERLAP_FRACTION,
            limit,
        });
    }
    Ok(())
}
