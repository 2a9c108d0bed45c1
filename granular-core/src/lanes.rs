//! Four contacts at once: the contact law over SIMD lanes, bit for bit the scalar law.
//!
//! [`ContactLaw::forces_lanes`] evaluates [`LANES`] contacts held as a structure of arrays
//! ([`KinematicsLanes`], one [`Lane`] per field) and gives, lane for lane, the bits that
//! [`ContactLaw::forces`] gives for each contact alone. It can, because IEEE 754 rounds each of
//! `+ - * / sqrt` correctly whatever the register width: a lane runs the same operations in the
//! same order (no fused multiply-add; Rust never contracts `a * b + c`), and each branch of the
//! scalar law (the clamp of the normal force, the Coulomb truncation, the frame's rotation) is
//! a select between both sides computed in every lane, with the scalar law's own comparison,
//! so that NaN and signed zeros go the same way. `tests/lanes.rs` checks every law, both
//! branches, lane by lane.
//!
//! Each submodel says whether it has a lane path (`LANE_KERNEL` on [`NormalModel`],
//! [`DampingModel`], [`TangentialModel`]); one without runs its scalar code once per lane
//! behind the same interface, so every law can be called this way and gives the same result.
//! [`ContactLaw::LANE_KERNEL`] tells a caller whether the whole law computes in lanes.
//!
//! The width is that of `wide::f64x4`: two SSE2 registers in a generic x86-64 build, one AVX
//! register in a build for a CPU that has it (`-C target-cpu=...`).

use crate::{
    Body, ContactForces, ContactKinematics, ContactLaw, ContactLedger, DampingModel,
    MAX_OVERLAP_FRACTION, NormalModel, TangentialModel, Vector,
};

/// One value per contact of a group of [`LANES`]: four in a build for a CPU with AVX, two
/// (one SSE2 register) otherwise.
#[cfg(target_feature = "avx")]
pub type Lane = wide::f64x4;
/// One value per contact of a group of [`LANES`]: four in a build for a CPU with AVX, two
/// (one SSE2 register) otherwise.
#[cfg(not(target_feature = "avx"))]
pub type Lane = wide::f64x2;

/// Contacts evaluated together.
pub const LANES: usize = if cfg!(target_feature = "avx") { 4 } else { 2 };

/// The value of lane `l` (`l < LANES`).
#[inline(always)]
pub fn lane(values: Lane, l: usize) -> f64 {
    let array = values.to_array();
    array.get(l).copied().unwrap_or(f64::NAN)
}

/// A lane made by evaluating `value` for each lane in order.
#[inline(always)]
pub fn per_lane(value: impl FnMut(usize) -> f64) -> Lane {
    Lane::from_array(core::array::from_fn(value))
}

/// `if mask { if_true } else { if_false }` lane by lane, `mask` from a comparison.
#[inline(always)]
pub fn select(mask: Lane, if_true: Lane, if_false: Lane) -> Lane {
    mask.select(if_true, if_false)
}

/// A vector per lane: three lanes of components.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneVector {
    /// x components.
    pub x: Lane,
    /// y components.
    pub y: Lane,
    /// z components.
    pub z: Lane,
}

impl LaneVector {
    /// Zero in every lane.
    pub const ZERO: Self = Self {
        x: Lane::ZERO,
        y: Lane::ZERO,
        z: Lane::ZERO,
    };

    /// The vectors `value(l)` of each lane.
    #[inline(always)]
    pub fn from_fn(value: impl FnMut(usize) -> Vector) -> Self {
        Self::from_array(core::array::from_fn(value))
    }

    /// The vectors of the lanes in order.
    #[inline(always)]
    pub fn from_array(v: [Vector; LANES]) -> Self {
        Self {
            x: Lane::from_array(v.map(|v| v.x)),
            y: Lane::from_array(v.map(|v| v.y)),
            z: Lane::from_array(v.map(|v| v.z)),
        }
    }

    /// The vector of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vector {
        Vector::new(lane(self.x, l), lane(self.y, l), lane(self.z, l))
    }

    /// `(x a.x + y a.y) + z a.z`, nalgebra's order for a dot product of 3-vectors.
    #[inline(always)]
    pub fn dot(&self, other: &Self) -> Lane {
        self.x * other.x + self.y * other.y + self.z * other.z
    }

    /// `self . self`.
    #[inline(always)]
    pub fn norm_squared(&self) -> Lane {
        self.dot(self)
    }

    /// The cross product, in nalgebra's order of operations.
    #[inline(always)]
    pub fn cross(&self, b: &Self) -> Self {
        Self {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    /// Each lane's vector times that lane's scalar.
    #[inline(always)]
    pub fn scaled(&self, factor: Lane) -> Self {
        Self {
            x: self.x * factor,
            y: self.y * factor,
            z: self.z * factor,
        }
    }

    /// Component sum.
    #[inline(always)]
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            x: self.x + other.x,
            y: self.y + other.y,
            z: self.z + other.z,
        }
    }

    /// Component difference.
    #[inline(always)]
    pub fn minus(&self, other: &Self) -> Self {
        Self {
            x: self.x - other.x,
            y: self.y - other.y,
            z: self.z - other.z,
        }
    }

    /// The negated vector (the sign bit flipped, zeros included, as nalgebra's `-v`).
    #[inline(always)]
    pub fn negated(&self) -> Self {
        Self {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }

    /// `if mask { if_true } else { if_false }` lane by lane.
    #[inline(always)]
    pub fn select(mask: Lane, if_true: &Self, if_false: &Self) -> Self {
        Self {
            x: select(mask, if_true.x, if_false.x),
            y: select(mask, if_true.y, if_false.y),
            z: select(mask, if_true.z, if_false.z),
        }
    }
}

/// [`Body`]s of [`LANES`] pairs' grains, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyLanes {
    /// Centres.
    pub position: LaneVector,
    /// Velocities.
    pub velocity: LaneVector,
    /// Angular velocities.
    pub angular_velocity: LaneVector,
    /// Radii.
    pub radius: Lane,
    /// Masses (infinite for wall grains).
    pub mass: Lane,
}

impl BodyLanes {
    /// The bodies of the lanes in order.
    #[inline(always)]
    pub fn from_array(b: [Body; LANES]) -> Self {
        Self {
            position: LaneVector::from_array(b.map(|b| b.position)),
            velocity: LaneVector::from_array(b.map(|b| b.velocity)),
            angular_velocity: LaneVector::from_array(b.map(|b| b.angular_velocity)),
            radius: Lane::from_array(b.map(|b| b.radius)),
            mass: Lane::from_array(b.map(|b| b.mass)),
        }
    }

    /// `v + omega x lever` in each lane ([`Body::point_velocity`]).
    #[inline(always)]
    fn point_velocity(&self, lever: &LaneVector) -> LaneVector {
        self.velocity.plus(&self.angular_velocity.cross(lever))
    }
}

/// [`ContactKinematics`] of [`LANES`] contacts, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KinematicsLanes {
    /// Unit normals from j to i.
    pub normal: LaneVector,
    /// Branch vectors.
    pub branch: LaneVector,
    /// Overlaps.
    pub overlap: Lane,
    /// Effective radii.
    pub effective_radius: Lane,
    /// Effective masses.
    pub effective_mass: Lane,
    /// Lever arms of i.
    pub lever_i: Lane,
    /// Lever arms of j.
    pub lever_j: Lane,
    /// Normal relative velocities.
    pub normal_velocity: Lane,
    /// Tangential relative velocities.
    pub tangential_velocity: LaneVector,
    /// Tangential displacements over the step.
    pub tangential_increment: LaneVector,
    /// Time steps.
    pub dt: Lane,
}

impl KinematicsLanes {
    /// The kinematics `contact(l)` of each lane. A group of fewer contacts fills its spare lanes
    /// with a copy of one of them and ignores what they give.
    #[inline(always)]
    pub fn from_fn<'a>(contact: impl FnMut(usize) -> &'a ContactKinematics) -> Self {
        let k: [&ContactKinematics; LANES] = core::array::from_fn(contact);
        Self {
            normal: LaneVector::from_array(k.map(|k| k.normal)),
            branch: LaneVector::from_array(k.map(|k| k.branch)),
            overlap: Lane::from_array(k.map(|k| k.overlap)),
            effective_radius: Lane::from_array(k.map(|k| k.effective_radius)),
            effective_mass: Lane::from_array(k.map(|k| k.effective_mass)),
            lever_i: Lane::from_array(k.map(|k| k.lever_i)),
            lever_j: Lane::from_array(k.map(|k| k.lever_j)),
            normal_velocity: Lane::from_array(k.map(|k| k.normal_velocity)),
            tangential_velocity: LaneVector::from_array(k.map(|k| k.tangential_velocity)),
            tangential_increment: LaneVector::from_array(k.map(|k| k.tangential_increment)),
            dt: Lane::from_array(k.map(|k| k.dt)),
        }
    }

    /// [`ContactKinematics::between_finite`] of the pairs `(i, j)` lane by lane, to the bit;
    /// `None` when any lane's pair would be refused there (coincident centres, a non-finite or
    /// too deep overlap): the caller then asks the scalar function which, and why.
    #[inline(always)]
    pub fn between_finite(i: &BodyLanes, j: &BodyLanes, dt: f64) -> Option<Self> {
        let branch = i.position.minus(&j.position);
        let distance = branch.norm_squared().sqrt();
        let normal = branch.scaled(Lane::ONE / distance);
        let overlap = i.radius + j.radius - distance;
        let smaller = select(j.radius.simd_lt(i.radius), j.radius, i.radius);
        let limit = Lane::splat(MAX_OVERLAP_FRACTION) * smaller;
        // Refused as the scalar function refuses: !(distance > 0), !finite, overlap > limit.
        let accepted = distance.simd_gt(Lane::ZERO) & overlap.is_finite() & !overlap.simd_gt(limit);
        if accepted.to_bitmask() != (1 << LANES) - 1 {
            return None;
        }
        // (m_i m_j / (m_i + m_j), R_i R_j / (R_i + R_j)) with one division where both masses
        // are finite; otherwise m_i where m_j is infinite, m_j where m_i is, and R_i R_j / sum.
        let radius_sum = i.radius + j.radius;
        let mass_sum = i.mass + j.mass;
        let inverse = Lane::ONE / (mass_sum * radius_sum);
        let finite = i.mass.is_finite() & j.mass.is_finite();
        let either = select(
            j.mass.is_infinite(),
            i.mass,
            select(i.mass.is_infinite(), j.mass, i.mass * j.mass / mass_sum),
        );
        let effective_mass = select(finite, i.mass * j.mass * radius_sum * inverse, either);
        let effective_radius = select(
            finite,
            i.radius * j.radius * mass_sum * inverse,
            i.radius * j.radius / radius_sum,
        );
        let mut kinematics = Self {
            normal,
            branch,
            overlap,
            effective_radius,
            effective_mass,
            lever_i: i.radius,
            lever_j: j.radius,
            normal_velocity: Lane::ZERO,
            tangential_velocity: LaneVector::ZERO,
            tangential_increment: LaneVector::ZERO,
            dt: Lane::splat(dt),
        };
        let (normal_velocity, tangential) = kinematics.relative_velocity(i, j);
        kinematics.normal_velocity = normal_velocity;
        kinematics.tangential_velocity = tangential;
        kinematics.tangential_increment = tangential.scaled(kinematics.dt);
        Some(kinematics)
    }

    /// [`ContactKinematics::with_step_velocities`] lane by lane, to the bit.
    #[inline(always)]
    pub fn with_step_velocities(mut self, i: &BodyLanes, j: &BodyLanes) -> Self {
        let (_, tangential) = self.relative_velocity(i, j);
        self.tangential_increment = tangential.scaled(self.dt);
        self
    }

    /// The normal and tangential relative velocities of the contact points, in the scalar
    /// function's order of operations.
    #[inline(always)]
    fn relative_velocity(&self, i: &BodyLanes, j: &BodyLanes) -> (Lane, LaneVector) {
        let n = self.normal;
        let at_i = i.point_velocity(&n.negated().scaled(self.lever_i));
        let at_j = j.point_velocity(&n.scaled(self.lever_j));
        let centre_relative = i.velocity.minus(&j.velocity);
        let normal_velocity = centre_relative.dot(&n);
        let contact_relative = at_i.minus(&at_j);
        let tangential = contact_relative.minus(&n.scaled(contact_relative.dot(&n)));
        (normal_velocity, tangential)
    }

    /// The kinematics of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> ContactKinematics {
        ContactKinematics {
            normal: self.normal.lane(l),
            branch: self.branch.lane(l),
            overlap: lane(self.overlap, l),
            effective_radius: lane(self.effective_radius, l),
            effective_mass: lane(self.effective_mass, l),
            lever_i: lane(self.lever_i, l),
            lever_j: lane(self.lever_j, l),
            normal_velocity: lane(self.normal_velocity, l),
            tangential_velocity: self.tangential_velocity.lane(l),
            tangential_increment: self.tangential_increment.lane(l),
            dt: lane(self.dt, l),
        }
    }
}

/// [`ContactForces`] of [`LANES`] contacts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForcesLanes {
    /// Total forces on i.
    pub force: LaneVector,
    /// Torques on i.
    pub torque_i: LaneVector,
    /// Torques on j.
    pub torque_j: LaneVector,
    /// Normal forces along n, damping included.
    pub normal_force: Lane,
    /// Elastic parts of the normal forces.
    pub elastic_normal_force: Lane,
    /// Tangential forces on i.
    pub tangential_force: LaneVector,
}

impl ForcesLanes {
    /// The forces of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> ContactForces {
        ContactForces {
            force: self.force.lane(l),
            torque_i: self.torque_i.lane(l),
            torque_j: self.torque_j.lane(l),
            normal_force: lane(self.normal_force, l),
            elastic_normal_force: lane(self.elastic_normal_force, l),
            tangential_force: self.tangential_force.lane(l),
        }
    }
}

/// [`ContactLedger`]s of [`LANES`] contacts, channel by channel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LedgerLanes {
    /// Stored normal elastic energies.
    pub normal_elastic: Lane,
    /// Stored tangential elastic energies.
    pub tangential_elastic: Lane,
    /// Normal viscous dissipation rates.
    pub normal_viscous_power: Lane,
    /// Tangential viscous dissipation rates.
    pub tangential_viscous_power: Lane,
    /// Coulomb sliding losses of the step.
    pub coulomb_sliding: Lane,
    /// Work of the stiffness change on the held springs.
    pub stiffness_change: Lane,
    /// Spring energy lost to the projection into the tangent plane.
    pub history_projection: Lane,
}

impl LedgerLanes {
    /// The ledgers `ledgers[l]` in lane `l`.
    #[inline(always)]
    pub fn from_array(ledgers: &[ContactLedger; LANES]) -> Self {
        let channel = |c: fn(&ContactLedger) -> f64| {
            let mut values = [0.0; LANES];
            for (value, ledger) in values.iter_mut().zip(ledgers) {
                *value = c(ledger);
            }
            Lane::from_array(values)
        };
        Self {
            normal_elastic: channel(|l| l.normal_elastic),
            tangential_elastic: channel(|l| l.tangential_elastic),
            normal_viscous_power: channel(|l| l.normal_viscous_power),
            tangential_viscous_power: channel(|l| l.tangential_viscous_power),
            coulomb_sliding: channel(|l| l.coulomb_sliding),
            stiffness_change: channel(|l| l.stiffness_change),
            history_projection: channel(|l| l.history_projection),
        }
    }

    /// The ledger of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> ContactLedger {
        ContactLedger {
            normal_elastic: lane(self.normal_elastic, l),
            tangential_elastic: lane(self.tangential_elastic, l),
            normal_viscous_power: lane(self.normal_viscous_power, l),
            tangential_viscous_power: lane(self.tangential_viscous_power, l),
            coulomb_sliding: lane(self.coulomb_sliding, l),
            stiffness_change: lane(self.stiffness_change, l),
            history_projection: lane(self.history_projection, l),
        }
    }
}

impl<N: NormalModel, D: DampingModel, T: TangentialModel> ContactLaw<N, D, T> {
    /// Whether [`ContactLaw::forces_lanes`] computes in lanes throughout (otherwise some of
    /// its submodels run their scalar code lane by lane: the same result, no faster).
    pub const LANE_KERNEL: bool = N::LANE_KERNEL && D::LANE_KERNEL && T::LANE_KERNEL;

    /// Whether [`ContactLaw::evaluate_lanes`] computes in lanes (the normal elastic energy, two
    /// products, is the scalar model's once a lane).
    pub const BOOKED_LANE_KERNEL: bool = N::LANE_KERNEL && D::LANE_KERNEL && T::BOOKED_LANE_KERNEL;

    /// [`ContactLaw::evaluate`] of [`LANES`] contacts at once: lane `l` gives the forces and
    /// the ledger `self.evaluate(&kinematics.lane(l), &mut histories[l])` gives, to the bit,
    /// and updates its history the same way. Every lane must hold a contact in overlap.
    #[inline]
    pub fn evaluate_lanes(
        &self,
        kinematics: &KinematicsLanes,
        histories: &mut [T::History; LANES],
    ) -> (ForcesLanes, LedgerLanes) {
        self.lanes_booked::<true>(kinematics, histories)
    }

    /// [`ContactLaw::forces`] of [`LANES`] contacts at once: lane `l` gives the bits
    /// `self.forces(&kinematics.lane(l), &mut histories[l])` gives, and updates its history the
    /// same way. Every lane must hold a contact in overlap.
    #[inline]
    pub fn forces_lanes(
        &self,
        kinematics: &KinematicsLanes,
        histories: &mut [T::History; LANES],
    ) -> ForcesLanes {
        self.lanes_booked::<false>(kinematics, histories).0
    }

    /// The lane kernel, booking the ledger when `BOOK` (otherwise it is zero and its
    /// arithmetic not compiled).
    #[inline(always)]
    fn lanes_booked<const BOOK: bool>(
        &self,
        kinematics: &KinematicsLanes,
        histories: &mut [T::History; LANES],
    ) -> (ForcesLanes, LedgerLanes) {
        let n = kinematics.normal;
        let scale = self
            .normal
            .scale_lanes(kinematics.overlap, kinematics.effective_radius);
        let elastic = scale * Lane::splat(self.normal.stiffness()) * kinematics.overlap;
        let eta = self
            .damping
            .coefficient_lanes(&self.normal, kinematics, scale);
        let total = elastic - eta * kinematics.normal_velocity;
        let normal_force = match self.attraction {
            crate::Attraction::Allow => total,
            crate::Attraction::Clamp => select(total.simd_gt(Lane::ZERO), total, Lane::ZERO),
        };
        let (tangential_force, mut ledger) = if BOOK {
            self.tangential
                .force_lanes_booked(histories, kinematics, scale, normal_force)
        } else {
            let force = self
                .tangential
                .force_lanes(histories, kinematics, scale, normal_force);
            (force, LedgerLanes::default())
        };
        if BOOK {
            ledger.normal_elastic = per_lane(|l| {
                self.normal.elastic_energy_at(
                    lane(kinematics.overlap, l),
                    lane(kinematics.effective_radius, l),
                    lane(scale, l),
                )
            });
            ledger.normal_viscous_power = -(normal_force - elastic) * kinematics.normal_velocity;
        }
        let moment = n.cross(&tangential_force);
        let forces = ForcesLanes {
            force: n.scaled(normal_force).plus(&tangential_force),
            torque_i: moment.negated().scaled(kinematics.lever_i),
            torque_j: moment.negated().scaled(kinematics.lever_j),
            normal_force,
            elastic_normal_force: elastic,
            tangential_force,
        };
        (forces, ledger)
    }
}

/// [`crate::sliding_power`] lane by lane, each lane the scalar function's bits: `-F_t . v_t`
/// where `|F_t|^2 > 0` and `|F_t|^2 >= (friction |F_n| (1 - 1e-9))^2`, else 0.
#[inline(always)]
pub fn sliding_power_lanes(
    friction: f64,
    normal_force: Lane,
    tangential_force: &LaneVector,
    tangential_velocity: &LaneVector,
) -> Lane {
    let threshold = Lane::splat(friction) * normal_force.abs() * Lane::splat(1.0 - 1e-9);
    let magnitude_squared = tangential_force.norm_squared();
    let at_limit =
        magnitude_squared.simd_gt(Lane::ZERO) & magnitude_squared.simd_ge(threshold * threshold);
    select(
        at_limit,
        -tangential_force.dot(tangential_velocity),
        Lane::ZERO,
    )
}
