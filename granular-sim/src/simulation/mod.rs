//! The sheared assembly: grains in a Lees-Edwards cell, a contact law, the neighbour list, the
//! contact histories keyed by pair, and the energy ledger, advanced by velocity Verlet.
//!
//! The integrator is the one of [`crate::protocol::collide`]: dashpots see the predicted full-step velocity
//! `v_n + a_n dt`, histories advance with the half-step velocities, kicks use the forces at the
//! step ends. Energies are kept relative to the mean flow `u = gammadot (y - Ly/2) x`: with
//! Lees-Edwards images, Newton's equations for the total velocity are SLLOD's for the peculiar
//! one, and `d(K' + U)/dt = -Gamma - gammadot V sigma_yx` (compression positive, kinetic part
//! included), so the boundary work is `integral of -gammadot V sigma_yx dt`, integrated like the
//! dashpot powers over the kicks (trapezoid).

use crate::SimError;
use crate::neighbors::{ENGAGED, NeighborList};
use crate::state::boundary::Boundary;
use crate::state::cell::{Crossings, ImageTable, NO_CROSSING, NO_IMAGE, ShearCell};
use crate::state::grains::Grains;
use crate::state::walls::Walls;
use granular_core::{
    Body, ContactKinematics, ContactLaw, ContactLedger, EnergyLedger, PairConstants, Tensor,
    Vector, stress_contribution,
};
use rayon::prelude::*;

mod contacts;
mod controls;
mod integrate;
mod kernel;
mod observables;
mod order;
mod pair_loop;
mod step;
mod validate;
mod wide;

use contacts::PairTable;
pub use controls::{Confinement, PressureControl, Velocities};
use controls::{control_work, set_wall_velocities};
use integrate::*;
use kernel::Kernel;
pub use kernel::Law;
use order::Sorting;
pub use order::{SORT_FROM_GRAINS, SORT_INTERVAL};
use pair_loop::*;
pub use pair_loop::{ContactRecord, ContactSums};
pub use validate::MIN_SOLID_FRACTION;

/// A sheared assembly of grains under one contact law ([`Law`], any of the supported
/// `ContactLaw<N, D, T>`, its type erased at the pair loop: `simulation/kernel.rs`). It
/// serializes whole (every field, histories and neighbour-list bookkeeping included), so a run
/// resumed from a checkpoint continues bit for bit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Simulation {
    /// The contact law, its material table and the contact histories kept in the neighbour
    /// list's pair order (`law` in checkpoints: `kernel.rs`).
    #[serde(rename = "law")]
    kernel: Kernel,
    /// The cell.
    cell: ShearCell,
    /// The grains.
    grains: Grains,
    /// Time step.
    dt: f64,
    /// Time.
    time: f64,
    /// Steps taken.
    steps: u64,
    /// The energy ledger since [`Simulation::open_ledger`].
    ledger: EnergyLedger,
    neighbors: NeighborList,
    force: Vec<Vector>,
    torque: Vec<Vector>,
    /// The contact sums of the last force evaluation (its stress and contact count formed only
    /// when asked, while `stress_pending`: [`Simulation::contact_sums`]).
    contacts: ContactSums,
    /// Whether `contacts` lacks its stress and count: formed from the grains, their wraps since
    /// the build, their forces and `image_stress` when read (checkpoints say so only when it
    /// does).
    #[serde(default, skip_serializing_if = "is_off")]
    stress_pending: bool,
    /// `sum T (x) f` over the pairs across a face at the last force evaluation (`T` the
    /// translation of the second grain's image).
    #[serde(default = "Tensor::zeros", skip_serializing_if = "is_zero")]
    image_stress: Tensor,
    boundary_power: f64,
    /// Contacts of each grain at the last force evaluation.
    contact_counts: Vec<u32>,
    /// Pressure control, if any.
    pressure_control: Option<PressureControl>,
    /// Reused buffer of the pair loop, one record per pair.
    #[serde(skip)]
    pair_forces: Vec<PairForce>,
    /// Reused buffer of the pair loop, one packed grain per grain.
    #[serde(skip)]
    pair_grains: Vec<PairGrain>,
    /// Each pair's constants, for the neighbour list's build.
    #[serde(skip)]
    pair_constants: PairTable,
    /// Whether the step's hot loops (the pair loop, the passes over the grains) run in their
    /// wide build where the CPU has it (`simulation/wide.rs`; the same bits as the portable one).
    #[serde(skip, default = "on")]
    wide_registers: bool,
    /// Per-part buffers of the parallel force scatter.
    #[serde(skip)]
    scatter: [ScatterPart; SCATTER_PARTS],
    /// Whether force evaluations keep the per-contact records of
    /// [`Simulation::contact_records`] (on unless switched off: a timed run needs none).
    #[serde(skip, default = "on")]
    record_contacts: bool,
    /// Whether the contacts book the energy ledger (on unless switched off: a run that reports
    /// nothing the ledger gives, as `granular bench`, evaluates forces only).
    #[serde(skip, default = "on")]
    ledger_on: bool,
    /// Whether the last force evaluation booked its contacts' ledger channels (their elastic
    /// energies and powers, which the next step's first half books and an opening ledger
    /// starts from). Checkpoints say so only when it did not (a run without the ledger).
    #[serde(default = "on", skip_serializing_if = "is_on")]
    contacts_booked: bool,
    /// Force evaluations so far (since the simulation was made or loaded).
    #[serde(skip)]
    evaluations: u64,
    /// The evaluation whose contacts the records hold.
    #[serde(skip)]
    recorded_at: Option<u64>,
    /// Work of the tangential forces of sliding contacts since the ledger was opened (the
    /// sliding dissipation of Eq. 8), integrated over the kicks like the ledger's powers.
    sliding_dissipation: f64,
    /// Global damping rate `alpha`: peculiar velocities and spins decay as `exp(-alpha t)`; the
    /// energy removed is booked as global damping.
    global_damping: f64,
    /// Work of the pressure control since the simulation began (part of the boundary work):
    /// negative when the control takes energy out, as it does on average when the pressure
    /// fluctuates (`-V rate <P (P - P_target)> / P_target`).
    #[serde(default)]
    pressure_work: f64,
    /// Lees-Edwards images or rough walls in y ([`Simulation::attach_walls`]); `walls` in
    /// checkpoints.
    #[serde(default, rename = "walls")]
    boundary: Boundary,
    /// When the grains are renumbered in spatial order ([`Simulation::sort_grains`]).
    #[serde(default, skip_serializing_if = "Sorting::is_default")]
    sorting: Sorting,
}

/// What a simulation holds, read without its law's traits.
impl Simulation {
    /// The contact law (of the first material, where there are several).
    pub fn law(&self) -> Law {
        Law(self.kernel.law_only())
    }

    /// The cell: its lengths, shear rate and image offset.
    pub fn cell(&self) -> &ShearCell {
        &self.cell
    }

    /// The grains (flowing first, then the walls' when there are walls), in the current
    /// numbering: a run renumbers them in spatial order now and then
    /// ([`Simulation::sort_grains`]), and each keeps its identifier ([`Grains::id_of`]). Read
    /// only: grains are added or removed by building a new simulation, so every per-grain
    /// array keeps their count.
    pub fn grains(&self) -> &Grains {
        &self.grains
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Change the time step: finite and positive, or an error naming the value.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), SimError> {
        granular_core::positive("dt", dt)?;
        self.dt = dt;
        Ok(())
    }

    /// Time since the simulation was made.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The energy ledger since [`Simulation::open_ledger`].
    pub fn ledger(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// Work of the tangential forces of sliding contacts (the sliding dissipation of Eq. 8),
    /// since [`Simulation::restart_sliding_dissipation`] or the walls were attached; a ledger
    /// channel, so nothing is added while the ledger is off ([`Simulation::set_ledger`]).
    pub fn sliding_dissipation(&self) -> f64 {
        self.sliding_dissipation
    }

    /// Count the sliding dissipation from zero again.
    pub fn restart_sliding_dissipation(&mut self) {
        self.sliding_dissipation = 0.0;
    }

    /// Work of the pressure control since the simulation began (part of the boundary work).
    pub fn pressure_work(&self) -> f64 {
        self.pressure_work
    }

    /// Whether force evaluations keep the per-contact records of
    /// [`Simulation::contact_records`].
    pub fn records_contacts(&self) -> bool {
        self.record_contacts
    }

    /// Keep (or stop keeping) the per-contact records from the next force evaluation on: a
    /// timed run needs none, a measurement of layers needs them at its sampled steps.
    pub fn set_record_contacts(&mut self, keep: bool) {
        self.record_contacts = keep;
    }

    /// Whether the contacts book the energy ledger ([`Simulation::set_ledger`]).
    pub fn ledger_on(&self) -> bool {
        self.ledger_on
    }

    /// The boundary in y.
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// The walls, when the boundary is walls.
    pub fn walls(&self) -> Option<Walls> {
        self.boundary.walls()
    }

    /// Number of flowing grains (all of them without walls; they come first).
    pub fn free(&self) -> usize {
        self.boundary.walls().map_or(self.grains.len(), |w| w.free)
    }

    /// Contact force on grain `i` (of the current numbering) at the last evaluation.
    pub fn force(&self, i: usize) -> Vector {
        self.force[i]
    }
}

impl Simulation {
    /// An assembly at rest (forces evaluated once). `skin` is the neighbour-list skin.
    pub fn new(
        law: impl Into<Law>,
        cell: ShearCell,
        grains: Grains,
        dt: f64,
        skin: f64,
    ) -> Result<Self, SimError> {
        granular_core::positive("dt", dt)?;
        granular_core::positive("skin", skin)?;
        if grains.position.len() == grains.len() {
            validate::check_inside(&cell, &grains).map_err(SimError::Invalid)?;
        }
        let neighbors = NeighborList::build(&cell, &grains, skin);
        let n = grains.len();
        let mut kernel = law.into().kernel();
        kernel.carry_over(&[], &neighbors.pairs);
        let mut simulation = Self {
            kernel,
            cell,
            grains,
            dt,
            time: 0.0,
            steps: 0,
            ledger: EnergyLedger::default(),
            neighbors,
            force: vec![Vector::zeros(); n],
            torque: vec![Vector::zeros(); n],
            contacts: ContactSums::default(),
            stress_pending: false,
            image_stress: Tensor::zeros(),
            boundary_power: 0.0,
            contact_counts: vec![0; n],
            pressure_control: None,
            pair_forces: Vec::new(),
            pair_grains: Vec::new(),
            pair_constants: PairTable::default(),
            wide_registers: true,
            scatter: Default::default(),
            record_contacts: true,
            ledger_on: true,
            contacts_booked: true,
            evaluations: 0,
            recorded_at: None,
            sliding_dissipation: 0.0,
            global_damping: 0.0,
            pressure_work: 0.0,
            boundary: Boundary::LeesEdwards,
            sorting: Sorting::default(),
        };
        simulation.evaluate_forces_at_rest()?;
        simulation.boundary_power = simulation.boundary_power_now();
        simulation.open_ledger();
        Ok(simulation)
    }

    /// Grains of several materials: `laws[a * count + b]` between materials `a` and `b`
    /// (`count * count` laws, symmetric, the first `law` itself), each grain's material in
    /// [`Grains::material`]. The forces are evaluated anew (the simulation must be at rest, as
    /// [`Simulation::new`] leaves it).
    pub fn set_material_laws<L: Into<Law>>(
        &mut self,
        laws: impl IntoIterator<Item = L>,
    ) -> Result<(), SimError> {
        let laws: Vec<Law> = laws.into_iter().map(Into::into).collect();
        let count = laws.len().isqrt();
        let invalid = |why: String| Err(SimError::Invalid(format!("material laws: {why}")));
        if count * count != laws.len() || laws.first() != Some(&self.law()) {
            return invalid(format!(
                "{} laws: a square table whose first is the simulation's law is needed",
                laws.len()
            ));
        }
        if (0..count).any(|a| (0..count).any(|b| laws[a * count + b] != laws[b * count + a])) {
            return invalid("the table is not symmetric".into());
        }
        let n = self.grains.len();
        if self.grains.material.len() != n
            || self
                .grains
                .material
                .iter()
                .any(|&m| usize::from(m) >= count)
        {
            return invalid(format!(
                "every one of the {n} grains needs a material below {count}"
            ));
        }
        self.kernel.set_table(if count > 1 { &laws } else { &[] })?;
        self.evaluate_forces_at_rest()?;
        self.boundary_power = self.boundary_power_now();
        self.open_ledger();
        Ok(())
    }

    /// Book (or stop booking) the energy ledger from the next step on. Off, the contacts give
    /// their forces only ([`ContactLaw::forces`], the same forces to the bit) and nothing is
    /// booked for the pressure control or for contacts that open: [`Simulation::ledger`],
    /// [`Simulation::residual_fraction`], [`Simulation::sliding_dissipation`] and the energies
    /// of [`Simulation::contact_records`] then mean nothing, and the shear protocols refuse such
    /// a simulation. Switching it on again reopens the ledger ([`Simulation::open_ledger`]):
    /// after steps without it, at the end of the next step, the first whose contacts are booked.
    pub fn set_ledger(&mut self, on: bool) {
        let reopen = on && !self.ledger_on;
        self.ledger_on = on;
        // After steps without it the ledger opens at the end of the next step instead.
        if reopen && self.contacts_booked {
            // Not kept while the ledger was off (the step books it only when on).
            self.boundary_power = self.boundary_power_now();
            self.open_ledger();
        }
    }

    /// Run the step's hot loops (the pair loop, the passes over the grains) in their wide build
    /// (x86-64-v3) where the CPU has it (`on`, the default), or in their portable build: the same
    /// bits either way. `GRANULAR_PORTABLE=1` in the
    /// environment keeps every simulation portable.
    pub fn set_wide_registers(&mut self, on: bool) {
        self.wide_registers = on;
    }

    /// The build the step's hot loops run in: `"x86-64-v3"` or `"portable"`.
    pub fn pair_loop_build(&self) -> &'static str {
        wide::build_name(self.wide_registers)
    }

    /// Start the ledger afresh from the current state: its stored energy, the kinetic energies
    /// and the contacts' elastic energies of the last force evaluation, is its `initial`. Where
    /// that evaluation did not book its contacts (steps without the ledger, which leave no
    /// elastic energies and no powers for the next step's first half), the ledger opens instead
    /// at the end of the next step, whose contacts are booked; until then it holds what it held.
    pub fn open_ledger(&mut self) {
        if !self.contacts_booked {
            return;
        }
        let (translation, rotation) = self.kinetic_energy();
        self.ledger = EnergyLedger {
            kinetic_translation: translation,
            kinetic_rotation: rotation,
            normal_elastic: self.contacts.ledger.normal_elastic,
            tangential_elastic: self.contacts.ledger.tangential_elastic,
            ..EnergyLedger::default()
        };
        self.ledger.initial = self.ledger.stored();
    }

    /// Write a checkpoint (JSON: f64 values round-trip exactly).
    pub fn save(&self, path: &std::path::Path) -> Result<(), SimError> {
        crate::io::files::save_json(path, self)
    }

    /// Read a checkpoint written by [`Simulation::save`] (checkpoint format 3, which saves the
    /// law's models; an older one is refused naming its format: [`Simulation::load_as`] reads
    /// it).
    pub fn load(path: &std::path::Path) -> Result<Self, SimError> {
        let value: serde_json::Value = crate::io::files::load_json(path, "a checkpoint")?;
        Self::from_saved(value, path)
    }

    /// [`Simulation::load`] of a simulation of `law`: one saved before the law's models were
    /// (formats 1 and 2) is read as `law`'s models (`Law::upgrade_saved`); one whose law is not
    /// `law` is refused.
    pub fn load_as(path: &std::path::Path, law: &Law) -> Result<Self, SimError> {
        let mut value: serde_json::Value = crate::io::files::load_json(path, "a checkpoint")?;
        law.upgrade_saved(&mut value);
        let sim = Self::from_saved(value, path)?;
        if sim.law() != *law {
            return Err(SimError::input(
                path,
                format!(
                    "the checkpoint's contact law ({:?}) is not the run's ({law:?})",
                    sim.law()
                ),
            ));
        }
        Ok(sim)
    }

    /// A simulation from its saved JSON, checked whole ([`Simulation::validate`]).
    fn from_saved(value: serde_json::Value, path: &std::path::Path) -> Result<Self, SimError> {
        let sim: Self = serde_json::from_value(value)
            .map_err(|e| SimError::input(path, format!("not a checkpoint: {e}")))?;
        sim.validate().map_err(|e| SimError::input(path, e))?;
        Ok(sim)
    }
}

/// Serde's default of the switches that are on unless turned off (contact records, the ledger).
fn on() -> bool {
    true
}

/// Whether a flag is on (serde leaves such a flag out of checkpoints: on is the default).
fn is_on(flag: &bool) -> bool {
    *flag
}

/// Whether a flag is off (serde leaves such a flag out of checkpoints: off is the default).
fn is_off(flag: &bool) -> bool {
    !*flag
}

/// Whether a tensor is zero (serde leaves it out of checkpoints: zero is the default).
fn is_zero(tensor: &Tensor) -> bool {
    *tensor == Tensor::zeros()
}
