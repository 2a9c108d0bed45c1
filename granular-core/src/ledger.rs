//! The energy ledger (docs/physics.md §5).
//!
//! Per contact and per evaluation, [`ContactLedger`] holds the stored energies, the power of
//! each viscous mechanism and the energy each discrete mechanism moved in this step. The
//! system ledger [`EnergyLedger`] integrates them with the kinetic energy, the boundary work and
//! the global damping, so that
//!
//! `residual = (E_stored - E_initial) + dissipated - stiffness_change - boundary_work`
//!
//! is the integrator's error alone.

use crate::Vector;

/// What one contact evaluation writes. Each field is written by exactly one line of the law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactLedger {
    /// Stored normal elastic energy `U_n(overlap)` (Hooke `k_n overlap^2 / 2`, Hertz
    /// `(2/5) k_n sqrt(R_eff) overlap^(5/2)`), after this evaluation.
    pub normal_elastic: f64,
    /// Stored tangential elastic energy (`s k_t |xi|^2 / 2`, Mindlin `|F_el|^2 / (2 k_t a)`),
    /// after this evaluation.
    pub tangential_elastic: f64,
    /// Normal viscous dissipation rate `-(F_n - F_elastic) v_n` (`eta v_n^2`, less when the
    /// normal force is clamped at zero), >= 0. Integrate over the time the force is applied.
    pub normal_viscous_power: f64,
    /// Tangential viscous dissipation rate `s m_eff gamma_t |v_t|^2` >= 0.
    pub tangential_viscous_power: f64,
    /// Energy dissipated by Coulomb sliding in this step: the mean spring force over the step
    /// times the slip, `s_bar k_t xi_bar . (xi_trial - xi)` (Mindlin:
    /// `F_bar . (F_trial - F) / (k_t a_bar)`), exactly 0 while the contact sticks. Non-negative
    /// whenever the tangential dashpot alone stays below the Coulomb limit; LAMMPS's rescaling
    /// keeps the full dashpot force, so when the dashpot alone exceeds `mu_p |F_n|` the spring
    /// is set backwards and this turns negative (the dashpot channel then exceeds the sum).
    pub coulomb_sliding: f64,
    /// Work done on the spring in this step by the change of its stiffness under the held
    /// history: `(s - s_old) k_t (|xi|^2 + |xi_old|^2) / 4` for the history spring; for Mindlin
    /// the rescaling jump when the contact radius shrinks plus the compliance change, taken from
    /// the exact identity `U_new - U_old = stiffness_change + work_in - sliding` with
    /// `work_in = -F_bar . increment`. Positive when it creates energy.
    pub stiffness_change: f64,
    /// Energy lost when the history is carried into the new tangent plane,
    /// `U_t(held) - U_t(carried)` (> 0 for [`crate::HistoryFrame::Project`], 0 for `Rotate`).
    pub history_projection: f64,
}

/// Eq. 8's sliding power of a contact, `-F_t . v_t` while its tangential force is at the
/// Coulomb limit `friction |F_n|` (to a relative 1e-9, the rounding of the rescale), 0 while it
/// sticks: while a contact slides its whole tangential force is Coulomb friction, dashpot
/// included, so this is the split of the paper's Eq. 8 (not the ledger's
/// [`ContactLedger::coulomb_sliding`], which follows LAMMPS's split of the force into spring
/// and dashpot). `tangential_velocity` is the one the evaluation saw.
#[inline]
pub fn sliding_power(
    friction: f64,
    normal_force: f64,
    tangential_force: &Vector,
    tangential_velocity: &Vector,
) -> f64 {
    let threshold = friction * normal_force.abs() * (1.0 - 1e-9);
    let magnitude_squared = tangential_force.norm_squared();
    if magnitude_squared > 0.0 && magnitude_squared >= threshold * threshold {
        -tangential_force.dot(tangential_velocity)
    } else {
        0.0
    }
}

/// Where a contact evaluation books its channels, one closure per channel: a
/// [`ContactLedger`] runs them; [`Unbooked`], for a code that keeps no energy budget, drops them
/// unrun, so their arithmetic is never done (model only what a scene needs; what it saves is
/// measured in `benches/RESULTS.md`).
pub trait Bookkeeping {
    /// Write channels of this evaluation: a [`ContactLedger`] runs `write` on itself,
    /// [`Unbooked`] drops it unrun.
    fn book(&mut self, write: impl FnOnce(&mut ContactLedger));
}

impl Bookkeeping for ContactLedger {
    #[inline(always)]
    fn book(&mut self, write: impl FnOnce(&mut ContactLedger)) {
        write(self);
    }
}

/// Books nothing: [`crate::ContactLaw::forces`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Unbooked;

impl Bookkeeping for Unbooked {
    #[inline(always)]
    fn book(&mut self, _: impl FnOnce(&mut ContactLedger)) {}
}

/// System-level channels. The simulator fills the kinetic energies and the boundary work; the
/// contact channels come from [`ContactLedger`]s through [`EnergyLedger::add_contact_power`] and
/// [`EnergyLedger::add_contact_step`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EnergyLedger {
    /// Stored energy when the ledger was opened.
    pub initial: f64,
    /// Kinetic energy of translation `sum m v^2 / 2` (now).
    pub kinetic_translation: f64,
    /// Kinetic energy of rotation `sum I w^2 / 2` (now).
    pub kinetic_rotation: f64,
    /// Stored normal elastic energy of all contacts (now).
    pub normal_elastic: f64,
    /// Stored tangential elastic energy of all contacts (now).
    pub tangential_elastic: f64,
    /// Dissipated by normal dashpots, `integral of sum normal_viscous_power dt`.
    pub normal_viscous: f64,
    /// Dissipated by tangential dashpots.
    pub tangential_viscous: f64,
    /// Dissipated by Coulomb sliding.
    pub coulomb_sliding: f64,
    /// Lost to projecting histories into new tangent planes.
    pub history_projection: f64,
    /// Work done on springs by stiffness changes (Hertz scaling, Mindlin rescaling).
    pub stiffness_change: f64,
    /// Spring energy held by contacts when they opened and their history was dropped.
    pub history_discarded: f64,
    /// Work done on the grains by the boundaries (shear and pressure, `p dV` included).
    pub boundary_work: f64,
    /// Dissipated by a global (background) damping.
    pub global_damping: f64,
}

impl EnergyLedger {
    /// Add the viscous powers of one evaluation, applied for `duration`.
    #[inline]
    pub fn add_contact_power(&mut self, contact: &ContactLedger, duration: f64) {
        self.normal_viscous += contact.normal_viscous_power * duration;
        self.tangential_viscous += contact.tangential_viscous_power * duration;
    }

    /// Add the discrete channels and the stored energies of one evaluation. The stored fields
    /// hold the sum over the contacts of the current sweep: zero them before each sweep.
    #[inline]
    pub fn add_contact_step(&mut self, contact: &ContactLedger) {
        self.coulomb_sliding += contact.coulomb_sliding;
        self.history_projection += contact.history_projection;
        self.stiffness_change += contact.stiffness_change;
        self.normal_elastic += contact.normal_elastic;
        self.tangential_elastic += contact.tangential_elastic;
    }

    /// Kinetic plus elastic energy now.
    pub fn stored(&self) -> f64 {
        self.kinetic_translation
            + self.kinetic_rotation
            + self.normal_elastic
            + self.tangential_elastic
    }

    /// Everything dissipated or lost so far.
    pub fn dissipated(&self) -> f64 {
        self.normal_viscous
            + self.tangential_viscous
            + self.coulomb_sliding
            + self.history_projection
            + self.history_discarded
            + self.global_damping
    }

    /// What the channels leave unexplained: the integrator's error.
    pub fn residual(&self) -> f64 {
        self.stored() - self.initial + self.dissipated()
            - self.stiffness_change
            - self.boundary_work
    }
}
