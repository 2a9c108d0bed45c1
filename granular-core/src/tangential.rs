//! Tangential models: none, the LAMMPS classic history spring, and Mindlin.
//!
//! Evaluation order, written once for every model (as LAMMPS `granular_model.cpp`):
//! 1. carry the history into the new tangent plane ([`HistoryFrame`]);
//! 2. apply the change of contact stiffness to the held history;
//! 3. add the step's tangential displacement;
//! 4. form the trial force, spring plus tangential dashpot;
//! 5. truncate at `mu_p |F_n|` (Coulomb), rescaling the history so that the spring holds the
//!    truncated force at the same velocity (LAMMPS classic).
//!
//! Each step that changes the spring energy writes its own ledger channel.

use crate::lanes::{KinematicsLanes, Lane, LaneVector, LedgerLanes, lane, select};
use crate::{
    Bookkeeping, ContactKinematics, ContactLedger, ParameterError, Unbooked, Vector, non_negative,
    positive,
};

/// How the history is carried into the tangent plane of the current normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum HistoryFrame {
    /// Remove the normal component (LAMMPS `gran/*/history`): the spring shortens as the normal
    /// turns. The energy lost is written to `history_projection`. The default, because the
    /// presets are LAMMPS `gran/hertz/history` and forces must match it digit for digit.
    #[default]
    Project,
    /// Project, then restore the length (LAMMPS `pair granular`): frame indifferent, no energy
    /// lost to the projection.
    Rotate,
}

impl HistoryFrame {
    /// Carry `history` into the plane normal to `normal`. Returns the carried history and the
    /// squared length it lost, `|history|^2 - |carried|^2`: the squared normal component
    /// `(history . n)^2` when projected (no cancellation), 0 when rotated (all of it when the
    /// history lies along `n` and nothing is left to rotate).
    #[inline]
    fn carry(self, history: Vector, normal: &Vector) -> (Vector, f64) {
        let along = history.dot(normal);
        let projected = history - normal * along;
        match self {
            Self::Project => (projected, along * along),
            Self::Rotate => {
                let kept = history.norm();
                let now = projected.norm();
                if now > 0.0 {
                    (projected * (kept / now), 0.0)
                } else {
                    (projected, along * along)
                }
            }
        }
    }

    /// [`HistoryFrame::carry`] in each lane, to the bit: the carried history and the squared
    /// length lost.
    #[inline(always)]
    fn carry_lanes(self, history: &LaneVector, normal: &LaneVector) -> (LaneVector, Lane) {
        let along = history.dot(normal);
        let projected = history.minus(&normal.scaled(along));
        match self {
            Self::Project => (projected, along * along),
            Self::Rotate => {
                let kept = history.norm_squared().sqrt();
                let now = projected.norm_squared().sqrt();
                let rotated = projected.scaled(kept / now);
                let turned = now.simd_gt(Lane::ZERO);
                (
                    LaneVector::select(turned, &rotated, &projected),
                    select(turned, Lane::ZERO, along * along),
                )
            }
        }
    }
}

/// A tangential model. The history it stores is an associated type: `()` when frictionless.
pub trait TangentialModel: Copy + core::fmt::Debug + Send + Sync {
    /// Per-contact state carried from step to step.
    type History: Copy + Default + core::fmt::Debug + PartialEq + Send + Sync;
    /// Name used in reports.
    const NAME: &'static str;
    /// Number of f64 the history holds (for embedding codes that allocate it).
    const HISTORY_LEN: usize;
    /// Whether `history` is the default one, that of a pair not in contact: exactly
    /// `*history == Self::History::default()`. A pair loop asks this of every pair a step.
    #[inline(always)]
    fn at_rest(history: &Self::History) -> bool {
        *history == Self::History::default()
    }
    /// The history of the same contact seen from its other grain, for the pair `(j, i)` when
    /// it was kept for `(i, j)` (a renumbering of the grains can swap a pair's order): the
    /// vectors it holds on i are negated (exactly: IEEE negation only flips the sign), its
    /// scalars kept.
    fn reversed(history: &Self::History) -> Self::History;
    /// Tangential force on i (step 1-5 above), booking the tangential ledger channels.
    /// `scale` is the normal model's `s`, `normal_force` the normal force magnitude with its
    /// damping part (the Coulomb limit is `mu_p |normal_force|`, as LAMMPS).
    fn force<B: Bookkeeping>(
        &self,
        history: &mut Self::History,
        kinematics: &ContactKinematics,
        scale: f64,
        normal_force: f64,
        ledger: &mut B,
    ) -> Vector;
    /// Whether [`TangentialModel::force_lanes`] computes in lanes (crate::lanes).
    const LANE_KERNEL: bool = false;
    /// Whether the model can give a tangential force, and so a torque. Where it cannot
    /// ([`Frictionless`]) an integrator need neither advance the contacts' tangential
    /// displacement nor integrate the grains' spins: contacts never change them.
    const EXERTS_TORQUE: bool = true;
    /// [`TangentialModel::force`] without the ledger in each lane, to the bit, each lane's
    /// history updated as `force` updates it; by default the scalar code once a lane.
    #[inline]
    fn force_lanes(
        &self,
        histories: &mut [Self::History; crate::LANES],
        kinematics: &KinematicsLanes,
        scale: Lane,
        normal_force: Lane,
    ) -> LaneVector {
        let mut forces = [Vector::zeros(); crate::LANES];
        for (l, (force, history)) in forces.iter_mut().zip(histories.iter_mut()).enumerate() {
            *force = self.force(
                history,
                &kinematics.lane(l),
                lane(scale, l),
                lane(normal_force, l),
                &mut Unbooked,
            );
        }
        LaneVector::from_array(forces)
    }
    /// Whether [`TangentialModel::force_lanes_booked`] computes in lanes (crate::lanes).
    const BOOKED_LANE_KERNEL: bool = false;
    /// [`TangentialModel::force`] booked, in each lane, to the bit: the force, each lane's
    /// history updated as `force` updates it, and the tangential channels `force` books
    /// (tangential elastic and viscous, Coulomb sliding, stiffness change, projection; the
    /// normal channels of the result are zero); by default the scalar code once a lane.
    #[inline]
    fn force_lanes_booked(
        &self,
        histories: &mut [Self::History; crate::LANES],
        kinematics: &KinematicsLanes,
        scale: Lane,
        normal_force: Lane,
    ) -> (LaneVector, LedgerLanes) {
        let mut forces = [Vector::zeros(); crate::LANES];
        let mut ledgers = [ContactLedger::default(); crate::LANES];
        let each = forces
            .iter_mut()
            .zip(&mut ledgers)
            .zip(histories.iter_mut());
        for (l, ((force, ledger), history)) in each.enumerate() {
            *force = self.force(
                history,
                &kinematics.lane(l),
                lane(scale, l),
                lane(normal_force, l),
                ledger,
            );
        }
        (
            LaneVector::from_array(forces),
            LedgerLanes::from_array(&ledgers),
        )
    }
    /// Elastic energy the history holds.
    fn stored_energy(&self, history: &Self::History) -> f64;
    /// Work the held spring force still does on the pair in the step in which the contact is
    /// found open: velocity Verlet gives each force the trapezoid over the increments before
    /// and after it, and the one after is `F_held . increment / 2`, `increment` the relative
    /// tangential displacement of the contact point over that step. The rest of the stored
    /// energy is lost with the history.
    fn opening_work(&self, history: &Self::History, increment: &Vector) -> f64;
    /// Tangential stiffness at this contact (for the stability limit).
    fn tangent_stiffness(&self, scale: f64, overlap: f64, effective_radius: f64) -> f64;
    /// The friction coefficient `mu_p` (0 when frictionless).
    fn friction(&self) -> f64 {
        0.0
    }
}

/// No tangential force. Stores nothing, computes nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Frictionless;

impl TangentialModel for Frictionless {
    type History = ();
    const NAME: &'static str = "none";
    const HISTORY_LEN: usize = 0;
    const EXERTS_TORQUE: bool = false;
    fn reversed(_: &()) {}
    #[inline]
    fn force<B: Bookkeeping>(
        &self,
        _: &mut (),
        _: &ContactKinematics,
        _: f64,
        _: f64,
        _: &mut B,
    ) -> Vector {
        Vector::zeros()
    }
    const LANE_KERNEL: bool = true;
    #[inline(always)]
    fn force_lanes(
        &self,
        _: &mut [(); crate::LANES],
        _: &KinematicsLanes,
        _: Lane,
        _: Lane,
    ) -> LaneVector {
        LaneVector::ZERO
    }
    const BOOKED_LANE_KERNEL: bool = true;
    #[inline(always)]
    fn force_lanes_booked(
        &self,
        _: &mut [(); crate::LANES],
        _: &KinematicsLanes,
        _: Lane,
        _: Lane,
    ) -> (LaneVector, LedgerLanes) {
        (LaneVector::ZERO, LedgerLanes::default())
    }
    fn stored_energy(&self, _: &()) -> f64 {
        0.0
    }
    fn opening_work(&self, _: &(), _: &Vector) -> f64 {
        0.0
    }
    fn tangent_stiffness(&self, _: f64, _: f64, _: f64) -> f64 {
        0.0
    }
}

/// History of [`HistorySpring`]: the spring displacement and the force scale it was last
/// evaluated with (to book the stiffness change exactly).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SpringHistory {
    /// Spring displacement `xi` in the tangent plane.
    pub displacement: Vector,
    /// Force scale `s` at the last evaluation.
    pub scale: f64,
}

/// LAMMPS classic tangential spring: `F_t = -s (k_t xi + m_eff gamma_t v_t)`, truncated to
/// `|F_t| <= mu_p |F_n|`, with `s` the normal model's scale.
///
/// Stored energy `U_t = s k_t |xi|^2 / 2`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HistorySpring {
    stiffness: f64,
    gamma_t: f64,
    friction: f64,
    frame: HistoryFrame,
}

impl HistorySpring {
    /// The lane kernel of [`HistorySpring::force`], booking the tangential channels when
    /// `BOOK` (otherwise the ledger is zero and its arithmetic not compiled).
    #[inline(always)]
    fn spring_lanes<const BOOK: bool>(
        &self,
        histories: &mut [SpringHistory; crate::LANES],
        k: &KinematicsLanes,
        scale: Lane,
        normal_force: Lane,
    ) -> (LaneVector, LedgerLanes) {
        let mut held = [Vector::zeros(); crate::LANES];
        let mut old = [0.0; crate::LANES];
        for ((held, old), h) in held.iter_mut().zip(&mut old).zip(histories.iter()) {
            (*held, *old) = (h.displacement, h.scale);
        }
        let held = LaneVector::from_array(held);
        let old_scale = Lane::from_array(old);
        let kt = Lane::splat(self.stiffness);
        let (framed, lost) = self.frame.carry_lanes(&held, &k.normal);
        let trial = framed.plus(&k.tangential_increment);
        let damping_rate = k.effective_mass * Lane::splat(self.gamma_t);
        let viscous = k.tangential_velocity.scaled(scale * damping_rate);
        let force = trial.scaled(scale * kt).plus(&viscous).negated();
        let limit = Lane::splat(self.friction) * normal_force.abs();
        let sliding = force.norm_squared().simd_gt(limit * limit);
        let stretched = trial.norm_squared().simd_gt(Lane::ZERO);
        let ratio = limit / force.norm_squared().sqrt();
        let lag = k
            .tangential_velocity
            .scaled(k.effective_mass * Lane::splat(self.gamma_t / self.stiffness));
        let rescaled = trial.plus(&lag).scaled(ratio).minus(&lag);
        let displacement = LaneVector::select(sliding & stretched, &rescaled, &trial);
        let truncated = LaneVector::select(stretched, &force.scaled(ratio), &LaneVector::ZERO);
        for (l, history) in histories.iter_mut().enumerate() {
            history.displacement = displacement.lane(l);
            history.scale = lane(scale, l);
        }
        let mut ledger = LedgerLanes::default();
        if BOOK {
            let half = Lane::splat(0.5);
            ledger.history_projection = half * old_scale * kt * lost;
            ledger.stiffness_change = half * (scale - old_scale) * kt * displacement.dot(&framed);
            let mean = framed
                .scaled(old_scale)
                .plus(&displacement.scaled(scale))
                .scaled(Lane::splat(0.5 * self.stiffness));
            let stuck = displacement.x.simd_eq(trial.x)
                & displacement.y.simd_eq(trial.y)
                & displacement.z.simd_eq(trial.z);
            let slip = trial.minus(&displacement);
            ledger.coulomb_sliding = select(stuck, Lane::ZERO, mean.dot(&slip));
            ledger.tangential_viscous_power =
                scale * damping_rate * k.tangential_velocity.norm_squared();
            ledger.tangential_elastic = half * scale * kt * displacement.norm_squared();
        }
        (LaneVector::select(sliding, &truncated, &force), ledger)
    }

    /// Spring `k_t` (> 0), tangential damping `gamma_t` (>= 0), friction `mu_p` (>= 0).
    pub fn new(stiffness: f64, gamma_t: f64, friction: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            stiffness: positive("Kt", stiffness)?,
            gamma_t: non_negative("gamma_t", gamma_t)?,
            friction: non_negative("mu_p", friction)?,
            frame: HistoryFrame::default(),
        })
    }

    /// The same spring carried into the tangent plane by `frame`.
    pub fn with_frame(mut self, frame: HistoryFrame) -> Self {
        self.frame = frame;
        self
    }
}

impl TangentialModel for HistorySpring {
    type History = SpringHistory;
    const NAME: &'static str = "history";
    const HISTORY_LEN: usize = 4;

    /// Every component `== 0.0` (a zero of either sign; NaN is not): the components' bits
    /// without their sign bits are all zero. One test, no branch a component.
    #[inline(always)]
    fn at_rest(history: &SpringHistory) -> bool {
        let d = &history.displacement;
        (d.x.to_bits() | d.y.to_bits() | d.z.to_bits() | history.scale.to_bits()) << 1 == 0
    }

    fn reversed(history: &SpringHistory) -> SpringHistory {
        SpringHistory {
            displacement: -history.displacement,
            scale: history.scale,
        }
    }

    // Always inlined: a pair loop compiled for many laws in one crate otherwise calls it out
    // of line.
    #[inline(always)]
    fn force<B: Bookkeeping>(
        &self,
        history: &mut SpringHistory,
        k: &ContactKinematics,
        scale: f64,
        normal_force: f64,
        ledger: &mut B,
    ) -> Vector {
        let kt = self.stiffness;
        let held = history.displacement;
        let old_scale = history.scale;
        // 1. frame: energy taken by the projection, at the old stiffness.
        let (framed, lost) = self.frame.carry(held, &k.normal);
        ledger.book(|l| l.history_projection = 0.5 * old_scale * kt * lost);
        // 3. displacement of this step.
        let trial = framed + k.tangential_increment;
        // 4. trial force.
        let damping_rate = k.effective_mass * self.gamma_t;
        let viscous = k.tangential_velocity * (scale * damping_rate);
        let mut force = -(trial * (scale * kt) + viscous);
        // 5. Coulomb: rescale so that -s (k_t xi + m gamma_t v_t) equals the truncated force.
        // Compared squared: a stuck contact takes no square root and no division.
        let limit = self.friction * normal_force.abs();
        let mut displacement = trial;
        if force.norm_squared() > limit * limit {
            if trial.norm_squared() > 0.0 {
                let ratio = limit / force.norm();
                // gamma_t / k_t is the law's constant: the pair loop hoists the division.
                let lag = k.tangential_velocity * (k.effective_mass * (self.gamma_t / kt));
                displacement = (trial + lag) * ratio - lag;
                force *= ratio;
            } else {
                force = Vector::zeros();
            }
        }
        // Ledger, exact for the step's own quadrature: velocity Verlet gives the grains the
        // trapezoid of the spring forces over the increment, `-(F_old + F) . increment / 2` with
        // `F = s k_t xi` (the held spring at its old stiffness, the new one at the new), so the
        // spring's work is booked as that trapezoid. With it, the exact identity
        // U(s, xi) - U(s_old, xi_framed) = stiffness_change + k_t (s_old xi_framed + s xi) / 2 . increment - sliding
        // splits the change of spring energy into
        // 2. stiffness s_old -> s: (s - s_old) k_t (xi . xi_framed) / 2 (0 at first touch);
        ledger.book(|l| {
            l.stiffness_change = 0.5 * (scale - old_scale) * kt * displacement.dot(&framed)
        });
        // Coulomb sliding: the mean spring force times the slip `trial - xi` (0 while stuck).
        ledger.book(|l| {
            l.coulomb_sliding = if displacement == trial {
                0.0
            } else {
                let mean = (framed * old_scale + displacement * scale) * (0.5 * kt);
                mean.dot(&(trial - displacement))
            }
        });
        ledger.book(|l| {
            l.tangential_viscous_power = scale * damping_rate * k.tangential_velocity.norm_squared()
        });
        history.displacement = displacement;
        history.scale = scale;
        ledger.book(|l| l.tangential_elastic = self.stored_energy(history));
        force
    }

    const LANE_KERNEL: bool = true;
    /// Steps 1, 3, 4 and 5 of [`HistorySpring::force`] in lanes, the truncation's two branches
    /// (history stretched or not) as selects.
    #[inline(always)]
    fn force_lanes(
        &self,
        histories: &mut [SpringHistory; crate::LANES],
        k: &KinematicsLanes,
        scale: Lane,
        normal_force: Lane,
    ) -> LaneVector {
        self.spring_lanes::<false>(histories, k, scale, normal_force)
            .0
    }

    const BOOKED_LANE_KERNEL: bool = true;
    /// [`HistorySpring::force`] in lanes with its ledger, each channel in the scalar code's
    /// order of operations; the sliding channel's "exactly 0 while stuck" as a select.
    #[inline(always)]
    fn force_lanes_booked(
        &self,
        histories: &mut [SpringHistory; crate::LANES],
        k: &KinematicsLanes,
        scale: Lane,
        normal_force: Lane,
    ) -> (LaneVector, LedgerLanes) {
        self.spring_lanes::<true>(histories, k, scale, normal_force)
    }

    #[inline]
    fn stored_energy(&self, history: &SpringHistory) -> f64 {
        0.5 * history.scale * self.stiffness * history.displacement.norm_squared()
    }

    fn opening_work(&self, history: &SpringHistory, increment: &Vector) -> f64 {
        -0.5 * history.scale * self.stiffness * history.displacement.dot(increment)
    }

    fn tangent_stiffness(&self, scale: f64, _: f64, _: f64) -> f64 {
        scale * self.stiffness
    }

    fn friction(&self) -> f64 {
        self.friction
    }
}

/// History of [`Mindlin`]: the elastic tangential force and the contact radius it was last
/// evaluated at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MindlinHistory {
    /// Elastic tangential force on i, accumulated incrementally.
    pub force: Vector,
    /// Contact radius `a = sqrt(overlap R_eff)` at the last evaluation.
    pub contact_radius: f64,
}

/// Mindlin (1949) incremental tangential force, stiffness `k_t a` with `a = sqrt(overlap R_eff)`
/// (LAMMPS `pair granular ... tangential mindlin_rescale`):
/// `F_el += -k_t a v_t dt`; when the contact radius shrinks the held force is scaled by
/// `a_new / a_old`, so unloading does not create tangential force; tangential dashpot
/// `-a m_eff gamma_t v_t`; Coulomb truncation as [`HistorySpring`].
///
/// Stored energy `U_t = |F_el|^2 / (2 k_t a)`. With material constants `k_t = 8 G*`
/// = `4 G / (2 - nu)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mindlin {
    stiffness: f64,
    gamma_t: f64,
    friction: f64,
    frame: HistoryFrame,
}

impl Mindlin {
    /// Stiffness `k_t` (force per area), tangential damping `gamma_t`, friction `mu_p`.
    pub fn new(stiffness: f64, gamma_t: f64, friction: f64) -> Result<Self, ParameterError> {
        Ok(Self {
            stiffness: positive("Kt", stiffness)?,
            gamma_t: non_negative("gamma_t", gamma_t)?,
            friction: non_negative("mu_p", friction)?,
            frame: HistoryFrame::Rotate,
        })
    }

    /// The same model carried into the tangent plane by `frame` (default: rotate, as LAMMPS
    /// `pair granular`).
    pub fn with_frame(mut self, frame: HistoryFrame) -> Self {
        self.frame = frame;
        self
    }

    fn energy(&self, force: &Vector, contact_radius: f64) -> f64 {
        if contact_radius > 0.0 {
            force.norm_squared() / (2.0 * self.stiffness * contact_radius)
        } else {
            0.0
        }
    }
}

impl TangentialModel for Mindlin {
    type History = MindlinHistory;
    const NAME: &'static str = "mindlin";
    const HISTORY_LEN: usize = 4;

    fn reversed(history: &MindlinHistory) -> MindlinHistory {
        MindlinHistory {
            force: -history.force,
            contact_radius: history.contact_radius,
        }
    }

    // Always inlined: a pair loop compiled for many laws in one crate otherwise calls it out
    // of line.
    #[inline(always)]
    fn force<B: Bookkeeping>(
        &self,
        history: &mut MindlinHistory,
        k: &ContactKinematics,
        _scale: f64,
        normal_force: f64,
        ledger: &mut B,
    ) -> Vector {
        let radius = libm::sqrt(k.overlap.max(0.0) * k.effective_radius);
        let old_radius = history.contact_radius;
        let held = history.force;
        // 1. frame.
        let (framed, lost) = self.frame.carry(held, &k.normal);
        let framed_energy = self.energy(&framed, old_radius);
        ledger.book(|l| {
            l.history_projection = if old_radius > 0.0 {
                lost / (2.0 * self.stiffness * old_radius)
            } else {
                0.0
            }
        });
        // 2. contact radius a_old -> a: rescale the held force when it shrinks.
        let rescaled = if radius < old_radius {
            framed * (radius / old_radius)
        } else {
            framed
        };
        // 3. increment with the mid-step stiffness k_t (a_old + a) / 2 (second order).
        let mean_stiffness = self.stiffness * 0.5 * (old_radius + radius);
        let trial = rescaled - k.tangential_increment * mean_stiffness;
        // 4. trial force.
        let viscous = k.tangential_velocity * (radius * k.effective_mass * self.gamma_t);
        let mut force = trial - viscous;
        // 5. Coulomb.
        let limit = self.friction * normal_force.abs();
        let magnitude = force.norm();
        let mut elastic = trial;
        if magnitude > limit {
            let ratio = limit / magnitude;
            elastic = (trial - viscous) * ratio + viscous;
            force *= ratio;
        }
        // Ledger: with c = 1/(k_t a) the compliance, U = c |F|^2 / 2, and the exact identity
        // U_new - U_rescaled(old c) = stiffness_change - F_bar . increment - sliding:
        // sliding is the mean force over the slip (0 while stuck); the stiffness change is
        // the rescaling jump plus the compliance change and its quadrature remainder.
        let mean_force = (rescaled + elastic) * 0.5;
        let mean_compliance = if mean_stiffness > 0.0 {
            1.0 / mean_stiffness
        } else {
            0.0
        };
        let sliding = mean_force.dot(&(trial - elastic)) * mean_compliance;
        ledger.book(|l| l.coulomb_sliding = sliding);
        let new_energy = self.energy(&elastic, radius);
        let work_in = -mean_force.dot(&k.tangential_increment);
        ledger.book(|l| l.stiffness_change = new_energy - framed_energy - work_in + sliding);
        ledger.book(|l| l.tangential_viscous_power = viscous.dot(&k.tangential_velocity));
        history.force = elastic;
        history.contact_radius = radius;
        ledger.book(|l| l.tangential_elastic = self.stored_energy(history));
        force
    }

    fn stored_energy(&self, history: &MindlinHistory) -> f64 {
        self.energy(&history.force, history.contact_radius)
    }

    fn opening_work(&self, history: &MindlinHistory, increment: &Vector) -> f64 {
        0.5 * history.force.dot(increment)
    }

    fn tangent_stiffness(&self, _: f64, overlap: f64, effective_radius: f64) -> f64 {
        self.stiffness * libm::sqrt(overlap.max(0.0) * effective_radius)
    }

    fn friction(&self) -> f64 {
        self.friction
    }
}
