//! The contact law: normal + damping + tangential, evaluated in one fixed order.

use crate::{
    Bookkeeping, ContactKinematics, ContactLedger, DampingModel, NormalModel, ParameterError,
    RestitutionTarget, TangentialModel, Unbooked, Vector, restitution,
};

/// Whether the damped normal force may pull before the grains separate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Attraction {
    /// `F_n` may turn negative while the overlap is still positive (LAMMPS classic styles).
    /// A collision then ends when the overlap returns to zero.
    Allow,
    /// `F_n = max(0, ...)` (LAMMPS `limit_damping`). A collision ends when the force returns
    /// to zero. The default: dry grains cannot pull on each other, and the published
    /// restitution of viscoelastic spheres (Schwager and Poeschel 2008) assumes it.
    #[default]
    Clamp,
}

/// A contact law `ContactLaw<Normal, Damping, Tangential>`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactLaw<N, D, T> {
    /// Normal elastic model.
    pub normal: N,
    /// Normal damping model.
    pub damping: D,
    /// Tangential model.
    pub tangential: T,
    /// Attraction policy of the damped normal force.
    pub attraction: Attraction,
}

/// What one evaluation gives back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOutcome {
    /// Total force on i from j (j receives its negative).
    pub force: Vector,
    /// Torque on i: `-R_i n x F_t`.
    pub torque_i: Vector,
    /// Torque on j: `-R_j n x F_t`.
    pub torque_j: Vector,
    /// Normal force along n, damping included (positive repulsive).
    pub normal_force: f64,
    /// The normal force's elastic part `s k_n overlap` (before the dashpot and the clamp): the
    /// force whose work changes the normal elastic energy.
    pub elastic_normal_force: f64,
    /// Tangential force on i.
    pub tangential_force: Vector,
    /// Ledger channels of this evaluation.
    pub ledger: ContactLedger,
}

/// The forces of one evaluation, without its ledger ([`ContactLaw::forces`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForces {
    /// Total force on i from j (j receives its negative).
    pub force: Vector,
    /// Torque on i: `-R_i n x F_t`.
    pub torque_i: Vector,
    /// Torque on j: `-R_j n x F_t`.
    pub torque_j: Vector,
    /// Normal force along n, damping included (positive repulsive).
    pub normal_force: f64,
    /// The normal force's elastic part `s k_n overlap` (before the dashpot and the clamp): the
    /// force whose work changes the normal elastic energy.
    pub elastic_normal_force: f64,
    /// Tangential force on i.
    pub tangential_force: Vector,
}

impl ContactOutcome {
    /// These forces without the ledger (the inverse of [`ContactForces::with_ledger`]).
    #[inline]
    pub fn forces(&self) -> ContactForces {
        ContactForces {
            force: self.force,
            torque_i: self.torque_i,
            torque_j: self.torque_j,
            normal_force: self.normal_force,
            elastic_normal_force: self.elastic_normal_force,
            tangential_force: self.tangential_force,
        }
    }
}

impl ContactForces {
    /// These forces with the ledger channels booked for them (all zero when nothing was).
    #[inline]
    pub fn with_ledger(self, ledger: ContactLedger) -> ContactOutcome {
        ContactOutcome {
            force: self.force,
            torque_i: self.torque_i,
            torque_j: self.torque_j,
            normal_force: self.normal_force,
            elastic_normal_force: self.elastic_normal_force,
            tangential_force: self.tangential_force,
            ledger,
        }
    }
}

impl<N: NormalModel, D: DampingModel, T: TangentialModel> ContactLaw<N, D, T> {
    /// Compose a law; attraction defaults to [`Attraction::Clamp`].
    pub fn new(normal: N, damping: D, tangential: T) -> Self {
        Self {
            normal,
            damping,
            tangential,
            attraction: Attraction::default(),
        }
    }

    /// The same law with another attraction policy.
    pub fn with_attraction(mut self, attraction: Attraction) -> Self {
        self.attraction = attraction;
        self
    }

    /// Normal force along n and its elastic part, for an overlap and a normal velocity:
    /// `F_n = s (k_n overlap) - eta v_n`, clamped at zero under [`Attraction::Clamp`].
    #[inline]
    pub fn normal_force(&self, kinematics: &ContactKinematics, scale: f64) -> (f64, f64) {
        let (total, elastic) = self.damped_normal_force(kinematics, scale);
        match self.attraction {
            Attraction::Allow => (total, elastic),
            Attraction::Clamp => (crate::positive_part(total), elastic),
        }
    }

    /// The normal force without the clamp, `s k_n overlap - eta v_n`: a collision under
    /// [`Attraction::Clamp`] ends where it vanishes.
    #[inline]
    pub fn unclamped_normal_force(&self, kinematics: &ContactKinematics) -> f64 {
        let scale = self
            .normal
            .scale(kinematics.overlap, kinematics.effective_radius);
        self.damped_normal_force(kinematics, scale).0
    }

    /// `(s k_n overlap - eta v_n, s k_n overlap)`.
    #[inline]
    fn damped_normal_force(&self, kinematics: &ContactKinematics, scale: f64) -> (f64, f64) {
        let elastic = scale * self.normal.stiffness() * kinematics.overlap;
        let eta = self.damping.coefficient(&self.normal, kinematics, scale);
        (elastic - eta * kinematics.normal_velocity, elastic)
    }

    /// Evaluate one contact in overlap (`overlap >= 0`), updating its history.
    ///
    /// Order: normal force (elastic, damping, clamp), Coulomb limit from the damped normal
    /// force, tangential force, torques, ledger.
    #[inline]
    pub fn evaluate(
        &self,
        kinematics: &ContactKinematics,
        history: &mut T::History,
    ) -> ContactOutcome {
        let mut ledger = ContactLedger::default();
        self.evaluate_booked(kinematics, history, &mut ledger)
            .with_ledger(ledger)
    }

    /// [`ContactLaw::evaluate`] without the ledger, for a code that keeps no energy budget:
    /// the same forces, torques and history to the last bit, without the arithmetic of the
    /// energy channels.
    #[inline]
    pub fn forces(
        &self,
        kinematics: &ContactKinematics,
        history: &mut T::History,
    ) -> ContactForces {
        self.evaluate_booked(kinematics, history, &mut Unbooked)
    }

    /// [`ContactLaw::evaluate`], booking the channels into `ledger`. Always inlined, so that a
    /// caller's loop keeps the kinematics, the history and the ledger in registers instead of
    /// copying them through a call (what that cost the LAMMPS plugin: benches/RESULTS.md).
    #[inline(always)]
    pub fn evaluate_booked<B: Bookkeeping>(
        &self,
        kinematics: &ContactKinematics,
        history: &mut T::History,
        ledger: &mut B,
    ) -> ContactForces {
        let n = kinematics.normal;
        let scale = self
            .normal
            .scale(kinematics.overlap, kinematics.effective_radius);
        let (normal_force, elastic) = self.normal_force(kinematics, scale);
        ledger.book(|l| {
            l.normal_elastic = self.normal.elastic_energy_at(
                kinematics.overlap,
                kinematics.effective_radius,
                scale,
            )
        });
        ledger.book(|l| {
            l.normal_viscous_power = -(normal_force - elastic) * kinematics.normal_velocity
        });
        let tangential_force =
            self.tangential
                .force(history, kinematics, scale, normal_force, ledger);
        let moment = n.cross(&tangential_force);
        ContactForces {
            force: n * normal_force + tangential_force,
            torque_i: -moment * kinematics.lever_i,
            torque_j: -moment * kinematics.lever_j,
            normal_force,
            elastic_normal_force: elastic,
            tangential_force,
        }
    }

    /// The spring energy a history holds, all of it lost when a contact ends at an exact event
    /// (force zero) and its history is dropped (book it into
    /// [`crate::EnergyLedger::history_discarded`]).
    #[inline]
    pub fn release(&self, history: &T::History) -> f64 {
        self.tangential.stored_energy(history)
    }

    /// The spring energy lost when a contact is found open after a step of velocity Verlet:
    /// the stored energy less the work its last force still did on the pair over that step (the
    /// second half of the trapezoid Verlet gives each force, [`TangentialModel::opening_work`]).
    /// `increment` is the relative displacement of the contact points over the step. Negative
    /// when the held spring was loaded against the motion (LAMMPS's rescaling at first touch):
    /// the spring then gave the pair more than it stored.
    pub fn release_over(&self, history: &T::History, increment: &Vector) -> f64 {
        self.tangential.stored_energy(history) - self.tangential.opening_work(history, increment)
    }

    /// Stability limit of an explicit step for a contact of this law at `max_overlap`:
    /// `2 (sqrt(1 + zeta^2) - zeta) / omega`, with `omega^2` the larger of `k_n' / m_eff`
    /// (normal) and `(7/2) k_t' / m_eff` (tangential, solid spheres rolling on each other),
    /// `k'` the tangent stiffnesses and `zeta = eta / (2 m_eff omega)` the damping ratio.
    pub fn stability_limit(
        &self,
        effective_mass: f64,
        effective_radius: f64,
        max_overlap: f64,
    ) -> f64 {
        let overlap = max_overlap.max(0.0);
        let scale = self.normal.scale(overlap, effective_radius);
        let normal = self.normal.tangent_stiffness(overlap, effective_radius) / effective_mass;
        let tangential = 3.5
            * self
                .tangential
                .tangent_stiffness(scale, overlap, effective_radius)
            / effective_mass;
        let omega = libm::sqrt(normal.max(tangential));
        let probe = ContactKinematics::head_on(overlap, 0.0, effective_mass, effective_radius, 1.0);
        let eta = self.damping.coefficient(&self.normal, &probe, scale);
        let zeta = eta / (2.0 * effective_mass * omega);
        2.0 * (libm::sqrt(1.0 + zeta * zeta) - zeta) / omega
    }

    /// `Ok` when `dt` is positive and at most [`ContactLaw::stability_limit`].
    pub fn check_time_step(
        &self,
        dt: f64,
        effective_mass: f64,
        effective_radius: f64,
        max_overlap: f64,
    ) -> Result<(), ParameterError> {
        crate::positive("dt", dt)?;
        let limit = self.stability_limit(effective_mass, effective_radius, max_overlap);
        if dt > limit {
            return Err(ParameterError::TimeStepTooLarge { dt, limit });
        }
        Ok(())
    }

    /// The same law with the damping parameter set so that a head-on impact of the target pair
    /// at the target speed rebounds with the target restitution (bisection on the parameter,
    /// [`restitution::normal_impact`] for each trial, to 1e-10 in e).
    pub fn with_restitution(self, target: RestitutionTarget) -> Result<Self, ParameterError> {
        let e = target.restitution;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            return Err(ParameterError::Restitution { value: e });
        }
        let m = crate::positive("effective mass", target.effective_mass)?;
        let r = crate::positive("effective radius", target.effective_radius)?;
        let v = crate::positive("reference impact speed", target.impact_speed)?;
        if e == 1.0 {
            return Ok(Self {
                damping: self.damping.with_parameter(0.0)?,
                ..self
            });
        }
        let restitution_at = |parameter: f64| -> Result<f64, ParameterError> {
            let law = Self {
                damping: self.damping.with_parameter(parameter)?,
                ..self
            };
            Ok(restitution::normal_impact(&law, m, r, v)?.restitution)
        };
        // Bracket: grow the parameter until e falls below the target.
        let mut high = 1e-6;
        let mut e_high = restitution_at(high)?;
        let mut grown = 0;
        while e_high > e {
            high *= 4.0;
            e_high = restitution_at(high)?;
            grown += 1;
            if grown > 80 {
                return Err(ParameterError::Unreachable {
                    target: e,
                    lowest: e_high,
                });
            }
        }
        let mut low = 0.0;
        for _ in 0..200 {
            let middle = 0.5 * (low + high);
            let e_middle = restitution_at(middle)?;
            if e_middle > e {
                low = middle;
            } else {
                high = middle;
                e_high = e_middle;
            }
            if (e_high - e).abs() < 1e-10 || high - low <= 1e-15 * high {
                break;
            }
        }
        Ok(Self {
            damping: self.damping.with_parameter(0.5 * (low + high))?,
            ..self
        })
    }
}
