//! The sheared assembly: grains in a Lees-Edwards cell, a contact law, the neighbour list, the
//! contact histories keyed by pair, and the energy ledger, advanced by velocity Verlet.
//!
//! The integrator is the one of [`crate::collide`]: dashpots see the predicted full-step velocity
//! `v_n + a_n dt`, histories advance with the half-step velocities, kicks use the forces at the
//! step ends. Energies are kept relative to the mean flow `u = gammadot (y - Ly/2) x`: with
//! Lees-Edwards images, Newton's equations for the total velocity are SLLOD's for the peculiar
//! one, and `d(K' + U)/dt = -Gamma - gammadot V sigma_yx` (compression positive, kinetic part
//! included), so the boundary work is `integral of -gammadot V sigma_yx dt`, integrated like the
//! dashpot powers over the kicks (trapezoid).

use crate::SimError;
use crate::cell::ShearCell;
use crate::grains::Grains;
use crate::neighbors::NeighborList;
use crate::walls::Walls;
use granular_core::{
    Body, ContactKinematics, ContactLaw, ContactLedger, DampingModel, EnergyLedger, NormalModel,
    TangentialModel, Tensor, Vector, stress_contribution,
};
use rayon::prelude::*;

/// What one pair in contact gave in a force evaluation: what the force scatter needs, and what
/// [`Simulation::contact_records`] reports. Pairs not in contact leave `touching` false.
#[derive(Debug, Clone, Copy, Default)]
struct PairForce {
    touching: bool,
    i: u32,
    j: u32,
    force: Vector,
    branch: Vector,
    /// Stored elastic energy after the evaluation.
    elastic: f64,
    /// Net loss rate (see [`ContactRecord::dissipation`]).
    dissipation: f64,
    /// Stiffness-change work over dt.
    stiffness: f64,
    /// Sliding power (Eq. 8).
    sliding: f64,
}

/// Pairs per chunk of the pair loop's sums. Fixed, so that the sums (formed per chunk in pair
/// order, then over chunks in order) do not depend on the number of threads, nor on the
/// [`SCATTER_PARTS`] the loop runs in.
const PAIR_CHUNK: usize = 2048;

/// Pairs per block of the pair loop's two passes (separations and kinematics, then the law):
/// a block's kinematics (160 bytes a pair in overlap, up to 40 KiB) fit the 48 KiB L1 of the
/// development VM's cores. 64 and 256 measured alike, 4-7% faster than one pass
/// (benches/RESULTS.md).
const PAIR_BLOCK: usize = 256;

/// Sums of one chunk of pairs.
#[derive(Debug, Clone, Copy, Default)]
struct ChunkSums {
    contacts: ContactSums,
    /// Spring energy of histories dropped by contacts that opened.
    released: f64,
}

impl ChunkSums {
    /// Add one pair's term.
    #[inline]
    fn add(&mut self, term: &PairSum) {
        match term {
            PairSum::Released(energy) => self.released += energy,
            PairSum::Contact {
                stress,
                ledger,
                sliding,
            } => {
                let totals = &mut self.contacts;
                totals.stress += stress;
                totals.contacts += 1;
                totals.sliding_power += sliding;
                add_ledger(&mut totals.ledger, ledger);
            }
        }
    }
}

fn add_ledger(sum: &mut ContactLedger, c: &ContactLedger) {
    sum.normal_elastic += c.normal_elastic;
    sum.tangential_elastic += c.tangential_elastic;
    sum.normal_viscous_power += c.normal_viscous_power;
    sum.tangential_viscous_power += c.tangential_viscous_power;
    sum.coulomb_sliding += c.coulomb_sliding;
    sum.stiffness_change += c.stiffness_change;
    sum.history_projection += c.history_projection;
}

/// Sums over the contacts of one force evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ContactSums {
    /// `sum l (x) f` over contacts (V times the contact stress of Eq. 7).
    pub stress: Tensor,
    /// Number of contacts in overlap.
    pub contacts: usize,
    /// The contacts' ledger channels summed.
    pub ledger: ContactLedger,
    /// Tangential power `-F_t . v_t` of the contacts at the Coulomb limit (sliding), for the
    /// Eq. 8 split: while a contact slides, its whole tangential force is Coulomb friction.
    pub sliding_power: f64,
}

/// Which stress the pressure control holds, by straining which axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Confinement {
    /// Mean stress `tr(sigma)/3`, all three axes strained alike (isotropic compression).
    Isotropic,
    /// `sigma_yy`, the cell height alone strained (shear at constant pressure).
    Normal,
}

/// Pressure control: the cell is strained at the rate `rate (P - P_target) / P_target`
/// (first-order relaxation, time scale 1/rate), positions affinely with it; peculiar velocities
/// are kept. Its work, `-(sum_contacts l_a f_a) d epsilon` over the strained axes, is booked as
/// boundary work.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PressureControl {
    /// Target pressure (compression positive).
    pub target: f64,
    /// Relaxation rate (1/time).
    pub rate: f64,
    /// Which stress and axes.
    pub confinement: Confinement,
}

/// A sheared assembly with contact law `ContactLaw<N, D, T>`. It serializes whole (every
/// field, histories and neighbour-list bookkeeping included), so a run resumed from a
/// checkpoint continues bit for bit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "N: serde::Serialize, D: serde::Serialize, T: serde::Serialize, T::History: serde::Serialize",
    deserialize = "N: serde::de::DeserializeOwned, D: serde::de::DeserializeOwned, T: serde::de::DeserializeOwned, T::History: serde::de::DeserializeOwned"
))]
pub struct Simulation<N, D, T: TangentialModel> {
    /// The contact law.
    pub law: ContactLaw<N, D, T>,
    /// The cell.
    pub cell: ShearCell,
    /// The grains.
    pub grains: Grains,
    /// Time step.
    pub dt: f64,
    /// Time.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The energy ledger since [`Simulation::open_ledger`].
    pub ledger: EnergyLedger,
    neighbors: NeighborList,
    histories: Vec<T::History>,
    force: Vec<Vector>,
    torque: Vec<Vector>,
    contacts: ContactSums,
    boundary_power: f64,
    /// Contacts of each grain at the last force evaluation.
    contact_counts: Vec<u32>,
    /// Pressure control, if any.
    pub pressure_control: Option<PressureControl>,
    /// Reused buffer of the pair loop, one record per pair.
    #[serde(skip)]
    pair_forces: Vec<PairForce>,
    /// Reused buffer of the pair loop, one packed grain per grain.
    #[serde(skip)]
    pair_grains: Vec<PairGrain>,
    /// Per-part buffers of the parallel force scatter.
    #[serde(skip)]
    scatter: Vec<ScatterPart>,
    /// The velocities at the start of the step, kept for the pressure control.
    #[serde(skip)]
    previous_velocity: Vec<Vector>,
    /// Whether force evaluations keep the per-contact records of
    /// [`Simulation::contact_records`] (on unless switched off: a timed run needs none).
    #[serde(skip, default = "keep_records")]
    pub record_contacts: bool,
    /// Force evaluations so far (since the simulation was made or loaded).
    #[serde(skip)]
    evaluations: u64,
    /// The evaluation whose contacts the records hold.
    #[serde(skip)]
    recorded_at: Option<u64>,
    /// Work of the tangential forces of sliding contacts since the ledger was opened (the
    /// sliding dissipation of Eq. 8), integrated over the kicks like the ledger's powers.
    pub sliding_dissipation: f64,
    /// Global damping rate `alpha`: peculiar velocities and spins decay as `exp(-alpha t)`; the
    /// energy removed is booked as global damping.
    pub global_damping: f64,
    /// Work of the pressure control since the simulation began (part of the boundary work):
    /// negative when the control takes energy out, as it does on average when the pressure
    /// fluctuates (`-V rate <P (P - P_target)> / P_target`).
    #[serde(default)]
    pub pressure_work: f64,
    /// Rough walls instead of Lees-Edwards images in y ([`Simulation::attach_walls`]).
    #[serde(default)]
    pub walls: Option<Walls>,
}

impl<N: NormalModel, D: DampingModel, T: TangentialModel> Simulation<N, D, T> {
    /// An assembly at rest (forces evaluated once). `skin` is the neighbour-list skin.
    pub fn new(
        law: ContactLaw<N, D, T>,
        cell: ShearCell,
        grains: Grains,
        dt: f64,
        skin: f64,
    ) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(granular_core::ParameterError::NotPositive {
                name: "dt",
                value: dt,
            }
            .into());
        }
        if !(skin.is_finite() && skin > 0.0) {
            return Err(granular_core::ParameterError::NotPositive {
                name: "skin",
                value: skin,
            }
            .into());
        }
        let neighbors = NeighborList::build(&cell, &grains, skin);
        let n = grains.len();
        let mut simulation = Self {
            law,
            cell,
            grains,
            dt,
            time: 0.0,
            steps: 0,
            ledger: EnergyLedger::default(),
            histories: vec![T::History::default(); neighbors.pairs.len()],
            neighbors,
            force: vec![Vector::zeros(); n],
            torque: vec![Vector::zeros(); n],
            contacts: ContactSums::default(),
            boundary_power: 0.0,
            contact_counts: vec![0; n],
            pressure_control: None,
            pair_forces: Vec::new(),
            pair_grains: Vec::new(),
            scatter: Vec::new(),
            previous_velocity: Vec::new(),
            record_contacts: true,
            evaluations: 0,
            recorded_at: None,
            sliding_dissipation: 0.0,
            global_damping: 0.0,
            pressure_work: 0.0,
            walls: None,
        };
        let velocities = (
            simulation.grains.velocity.clone(),
            simulation.grains.angular_velocity.clone(),
        );
        simulation.evaluate_forces(
            (&velocities.0, &velocities.1),
            (&velocities.0, &velocities.1),
            false,
        )?;
        simulation.boundary_power = simulation.boundary_power_now();
        simulation.open_ledger();
        Ok(simulation)
    }

    /// Start the ledger afresh from the current state.
    pub fn open_ledger(&mut self) {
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

    /// Number of flowing grains (all of them without walls; they come first).
    pub fn free(&self) -> usize {
        self.walls.map_or(self.grains.len(), |w| w.free)
    }

    /// The mean flow at height `y`: the Lees-Edwards streaming velocity, or the linear profile
    /// between the walls.
    pub fn mean_flow(&self, y: f64) -> Vector {
        match &self.walls {
            Some(walls) => walls.mean_flow(y),
            None => self.cell.streaming_velocity(y),
        }
    }

    /// Nominal shear rate: the cell's, or `V / H` between walls.
    pub fn shear_rate(&self) -> f64 {
        self.walls
            .as_ref()
            .map_or(self.cell.shear_rate, Walls::shear_rate)
    }

    /// The frame of the ledger's kinetic energy: relative to the streaming velocity with
    /// Lees-Edwards images (SLLOD), the laboratory between walls (whose work is booked).
    fn ledger_flow(&self, y: f64) -> Vector {
        match &self.walls {
            Some(_) => Vector::zeros(),
            None => self.cell.streaming_velocity(y),
        }
    }

    /// Volume of the flowing region: the cell, or `Lx Lz H` between walls.
    pub fn volume(&self) -> f64 {
        match &self.walls {
            Some(walls) => self.cell.length.x * self.cell.length.z * walls.gap(),
            None => self.cell.volume(),
        }
    }

    /// Kinetic energy of the flowing grains, of translation (relative to the streaming velocity
    /// with Lees-Edwards images, in the laboratory between walls) and of rotation.
    pub fn kinetic_energy(&self) -> (f64, f64) {
        let g = &self.grains;
        let translation = chunked_sum(self.free(), |i| {
            0.5 * g.mass[i] * (g.velocity[i] - self.ledger_flow(g.position[i].y)).norm_squared()
        });
        let rotation = chunked_sum(self.free(), |i| {
            0.5 * g.inertia(i) * g.angular_velocity[i].norm_squared()
        });
        (translation, rotation)
    }

    /// `sum m v' (x) v'` over the flowing grains (V times the kinetic stress), `v'` relative to
    /// the mean flow.
    pub fn kinetic_stress(&self) -> Tensor {
        let g = &self.grains;
        (0..self.free())
            .map(|i| {
                let v = g.velocity[i] - self.mean_flow(g.position[i].y);
                v * v.transpose() * g.mass[i]
            })
            .sum()
    }

    /// Stress tensor `(sum l (x) f + sum m v' (x) v') / V` (compression positive), contact part
    /// from the last force evaluation.
    pub fn stress(&self) -> Tensor {
        (self.contacts.stress + self.kinetic_stress()) / self.volume()
    }

    /// Coordination without rattlers: grains with fewer than 2 contacts are removed, with their
    /// contacts, repeatedly until none is left; `2 N_c' / N'` over the rest (0 when none is).
    pub fn coordination_without_rattlers(&self) -> f64 {
        let mut counts = self.contact_counts.clone();
        let mut alive = vec![true; counts.len()];
        let touching: Vec<(usize, usize)> = self
            .neighbors
            .pairs
            .iter()
            .filter(|&&(i, j)| {
                let (d, _, _) = self.cell.minimum_image(
                    &self.grains.position[i as usize],
                    &self.grains.position[j as usize],
                );
                d.norm() < self.grains.radius[i as usize] + self.grains.radius[j as usize]
            })
            .map(|&(i, j)| (i as usize, j as usize))
            .collect();
        loop {
            let mut changed = false;
            for k in 0..counts.len() {
                if alive[k] && counts[k] < 2 {
                    alive[k] = false;
                    changed = true;
                    for &(i, j) in &touching {
                        if i == k && alive[j] {
                            counts[j] -= 1;
                        } else if j == k && alive[i] {
                            counts[i] -= 1;
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let kept = alive.iter().filter(|a| **a).count();
        let contacts = touching
            .iter()
            .filter(|(i, j)| alive[*i] && alive[*j])
            .count();
        if kept == 0 {
            0.0
        } else {
            2.0 * contacts as f64 / kept as f64
        }
    }

    /// The contact sums of the last force evaluation.
    pub fn contact_sums(&self) -> &ContactSums {
        &self.contacts
    }

    /// Power the boundaries put in now: with Lees-Edwards images
    /// `-gammadot (sum l_y f_x + sum m v'_y v'_x)`; between walls `-sum_w F_w . v_w` over the
    /// wall grains.
    fn boundary_power_now(&self) -> f64 {
        match &self.walls {
            Some(walls) => -(walls.free..self.grains.len())
                .map(|w| self.force[w].dot(&walls.velocity(w)))
                .sum::<f64>(),
            None => {
                let g = &self.grains;
                let kinetic = chunked_sum(self.free(), |i| {
                    let v = g.velocity[i] - self.cell.streaming_velocity(g.position[i].y);
                    g.mass[i] * v.y * v.x
                });
                -self.cell.shear_rate * (self.contacts.stress[(1, 0)] + kinetic)
            }
        }
    }

    /// Pack what the pair loop reads of each grain: dashpots see the `rate` velocities,
    /// histories advance with the `step` velocities.
    fn pack_grains(&mut self, rate: (&[Vector], &[Vector]), step: (&[Vector], &[Vector])) {
        let (grains, free) = (&self.grains, self.free());
        let mut packed = std::mem::take(&mut self.pair_grains);
        packed.clear();
        packed.par_extend((0..grains.len()).into_par_iter().map(|i| PairGrain {
            position: grains.position[i],
            radius: grains.radius[i],
            mass: if i < free {
                grains.mass[i]
            } else {
                f64::INFINITY
            },
            rate_velocity: rate.0[i],
            rate_spin: rate.1[i],
            step_velocity: step.0[i],
            step_spin: step.1[i],
        }));
        self.pair_grains = packed;
    }

    /// Forces at the current positions from velocities `rate` and `step`, outside a step.
    fn evaluate_forces(
        &mut self,
        rate: (&[Vector], &[Vector]),
        step: (&[Vector], &[Vector]),
        advance: bool,
    ) -> Result<(), SimError> {
        self.pack_grains(rate, step);
        self.evaluate_pairs(advance)?;
        let parts = std::mem::take(&mut self.scatter);
        self.force
            .par_iter_mut()
            .zip(self.torque.par_iter_mut())
            .zip(self.contact_counts.par_iter_mut())
            .enumerate()
            .for_each(|(g, ((force, torque), count))| {
                (*force, *torque, *count) = gather(&parts, g);
            });
        self.scatter = parts;
        self.sum_top_force();
        Ok(())
    }

    /// The vertical contact force on the top wall.
    fn sum_top_force(&mut self) {
        if let Some(walls) = &mut self.walls {
            walls.top_force = self.force[walls.top_start..].iter().map(|f| f.y).sum();
        }
    }

    /// The pair loop over the packed grains: forces scattered into the parts' per-grain
    /// buffers (gathered by the caller with [`gather`]), histories advanced (when `advance`),
    /// the contact sums formed, records kept when [`Simulation::record_contacts`] is set.
    ///
    /// The pairs are split into [`SCATTER_PARTS`] fixed parts run in parallel, each scattering
    /// into its own buffers in pair order; the sums are formed by fixed chunks of
    /// [`PAIR_CHUNK`] pairs in pair order and then over chunks in order (a chunk cut by a part
    /// boundary is finished from the later part's per-pair terms). Nothing depends on the
    /// number of threads. Each part runs its pairs by blocks of [`PAIR_BLOCK`] in two passes,
    /// separations and kinematics first, then the contact law, scatter and sums of the pairs
    /// in overlap, in pair order: the same arithmetic in the same order as one pass.
    fn evaluate_pairs(&mut self, advance: bool) -> Result<(), SimError> {
        let (cell, law, dt) = (&self.cell, &self.law, self.dt);
        let friction = law.tangential.friction();
        let n = self.grains.len();
        let pairs = &self.neighbors.pairs;
        let recording = self.record_contacts;
        let mut records = std::mem::take(&mut self.pair_forces);
        records.clear();
        if recording {
            records.resize(pairs.len(), PairForce::default());
        }
        let mut parts = std::mem::take(&mut self.scatter);
        parts.resize_with(SCATTER_PARTS, ScatterPart::default);
        let per = pairs.len().div_ceil(SCATTER_PARTS).max(1);
        let packed = &self.pair_grains;
        // Each part's pairs, histories and records.
        let mut work = Vec::with_capacity(SCATTER_PARTS);
        let (mut histories, mut rest_records) = (&mut self.histories[..], &mut records[..]);
        for (k, part) in parts.iter_mut().enumerate() {
            let range = (k * per).min(pairs.len())..((k + 1) * per).min(pairs.len());
            let (own, more) = histories.split_at_mut(range.len());
            histories = more;
            let own_records = if recording {
                let (own, more) = rest_records.split_at_mut(range.len());
                rest_records = more;
                Some(own)
            } else {
                None
            };
            work.push((range, own, own_records, part));
        }
        work.par_iter_mut()
            .for_each(|(range, histories, records, part)| {
                part.clear(n);
                let start = range.start;
                // Pairs before `own_from` finish the chunk the previous part began.
                let own_from = start.next_multiple_of(PAIR_CHUNK).min(range.end);
                let pairs = &pairs[range.clone()];
                // Two passes per block of pairs: the separations and, for the pairs in
                // overlap, their kinematics; then the law, scatter and sums of those. Each term
                // still enters its chunk's sums in pair order: released energies and contact
                // terms have separate sums.
                let mut touching: Vec<(usize, ContactKinematics)> = Vec::with_capacity(PAIR_BLOCK);
                for block in (0..pairs.len()).step_by(PAIR_BLOCK) {
                    touching.clear();
                    for offset in block..(block + PAIR_BLOCK).min(pairs.len()) {
                        let (i, j) = pairs[offset];
                        let (gi, gj) = (&packed[i as usize], &packed[j as usize]);
                        let (separation, shift, velocity_shift) =
                            cell.minimum_image(&gi.position, &gj.position);
                        let reach = gi.radius + gj.radius;
                        if separation.norm_squared() >= reach * reach {
                            let history = &mut histories[offset];
                            if *history != T::History::default() {
                                let released = law.release(history);
                                *history = T::History::default();
                                part.add(start + offset, own_from, PairSum::Released(released));
                            }
                            continue;
                        }
                        let bi = gi.body(true, Vector::zeros(), Vector::zeros());
                        let bj = gj.body(true, shift, velocity_shift);
                        // Every grain's state is checked finite once a step (Simulation::step).
                        let kinematics = match ContactKinematics::between_finite(&bi, &bj, dt) {
                            Ok(k) => k,
                            Err(e) => {
                                part.error = Some(e);
                                return;
                            }
                        };
                        let kinematics = if advance {
                            let si = gi.body(false, Vector::zeros(), Vector::zeros());
                            let sj = gj.body(false, shift, velocity_shift);
                            kinematics.with_step_velocities(&si, &sj)
                        } else {
                            ContactKinematics {
                                tangential_increment: Vector::zeros(),
                                ..kinematics
                            }
                        };
                        touching.push((offset, kinematics));
                    }
                    for (offset, kinematics) in &touching {
                        let offset = *offset;
                        let (i, j) = pairs[offset];
                        let out = law.evaluate(kinematics, &mut histories[offset]);
                        let c = &out.ledger;
                        let sliding =
                            sliding_power(friction, &out, &kinematics.tangential_velocity);
                        let (iu, ju) = (i as usize, j as usize);
                        let load_i = &mut part.load[iu];
                        load_i.force += out.force;
                        load_i.torque += out.torque_i;
                        load_i.count += 1;
                        let load_j = &mut part.load[ju];
                        load_j.force -= out.force;
                        load_j.torque += out.torque_j;
                        load_j.count += 1;
                        if let Some(records) = records.as_deref_mut() {
                            records[offset] = PairForce {
                                touching: true,
                                i,
                                j,
                                force: out.force,
                                branch: kinematics.branch,
                                elastic: c.normal_elastic + c.tangential_elastic,
                                dissipation: c.normal_viscous_power
                                    + c.tangential_viscous_power
                                    + (c.coulomb_sliding + c.history_projection
                                        - c.stiffness_change)
                                        / dt,
                                stiffness: c.stiffness_change / dt,
                                sliding,
                            };
                        }
                        let term = PairSum::Contact {
                            stress: stress_contribution(&kinematics.branch, &out.force),
                            ledger: *c,
                            sliding,
                        };
                        part.add(start + offset, own_from, term);
                    }
                }
                // Chunks without a term still count (in order) so that the part's chunks are
                // the chunks its range begins.
                let begun = (range.end.max(own_from) - own_from).div_ceil(PAIR_CHUNK);
                part.chunks
                    .resize(begun.max(part.chunks.len()), ChunkSums::default());
            });
        drop(work);
        self.pair_forces = records;
        self.evaluations += 1;
        if recording {
            self.recorded_at = Some(self.evaluations);
        }
        if let Some(e) = parts.iter_mut().find_map(|p| p.error.take()) {
            self.scatter = parts;
            return Err(e.into());
        }
        // Chunks in pair order: a part's carried terms finish the chunk open before it.
        let mut sums = ContactSums::default();
        let mut open: Option<ChunkSums> = None;
        let mut close = |chunk: ChunkSums, ledger: &mut EnergyLedger| {
            ledger.history_discarded += chunk.released;
            sums.stress += chunk.contacts.stress;
            sums.contacts += chunk.contacts.contacts;
            sums.sliding_power += chunk.contacts.sliding_power;
            add_ledger(&mut sums.ledger, &chunk.contacts.ledger);
        };
        for part in &parts {
            if !part.carried.is_empty() {
                let chunk = open.get_or_insert_with(ChunkSums::default);
                for term in &part.carried {
                    chunk.add(term);
                }
            }
            for chunk in &part.chunks {
                if let Some(finished) = open.take() {
                    close(finished, &mut self.ledger);
                }
                open = Some(*chunk);
            }
        }
        if let Some(finished) = open {
            close(finished, &mut self.ledger);
        }
        self.contacts = sums;
        self.scatter = parts;
        Ok(())
    }

    /// Carry the histories over a neighbour-list rebuild, keyed by the pair.
    fn rebuild_neighbors(&mut self) {
        let mut old: Vec<((u32, u32), T::History)> = std::mem::take(&mut self.neighbors.pairs)
            .into_iter()
            .zip(std::mem::take(&mut self.histories))
            .filter(|(_, h)| *h != T::History::default())
            .collect();
        if !old.is_sorted_by_key(|(p, _)| *p) {
            old.sort_unstable_by_key(|(p, _)| *p);
        }
        self.neighbors.rebuild(&self.cell, &self.grains);
        let free = self.free() as u32;
        // Wall grains do not act on each other (pairs are (i, j) with i < j, walls last).
        self.neighbors.pairs.retain(|&(i, _)| i < free);
        // Both lists are in increasing pair order: carry the histories over by a merge.
        let mut k = 0;
        self.histories = self
            .neighbors
            .pairs
            .iter()
            .map(|pair| {
                while k < old.len() && old[k].0 < *pair {
                    k += 1;
                }
                match old.get(k) {
                    Some((p, h)) if p == pair => *h,
                    _ => T::History::default(),
                }
            })
            .collect();
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.dt;
        // First half kick with the old forces, and the first half of their work.
        let previous = self.contacts.ledger;
        self.ledger.add_contact_power(&previous, 0.5 * dt);
        self.sliding_dissipation += 0.5 * dt * self.contacts.sliding_power;
        self.ledger.boundary_work += 0.5 * dt * self.boundary_power;
        let area = self.cell.length.x * self.cell.length.z;
        if let Some(walls) = &mut self.walls {
            walls.top_velocity += 0.5 * dt * walls.top_acceleration(walls.top_force, area);
            walls.top_surface += walls.top_velocity * dt;
        }
        if self.pressure_control.is_some() {
            self.previous_velocity.clone_from(&self.grains.velocity);
        }
        // The images shear over the step; grains drift and wrap (crossing y shifts x and v_x).
        self.cell.advance(dt);
        // Without pressure control nothing moves the grains between the drift and the
        // packing: one pass does both.
        let fused = self.kick_drift_wrap(self.pressure_control.is_none())?;
        if let Some(control) = self.pressure_control {
            // The control reads the stress with the velocities of the step's start (kept in
            // `previous_velocity` before the kick) and strains the half-step ones.
            let mut half = std::mem::replace(
                &mut self.grains.velocity,
                std::mem::take(&mut self.previous_velocity),
            );
            let controlled = self.control_pressure(&control, &mut half);
            self.previous_velocity = std::mem::replace(&mut self.grains.velocity, half);
            controlled?;
        }
        // Neighbour bookkeeping, the dashpots' predicted full-step velocities, the packing.
        let largest = match fused {
            Some(largest) => largest,
            None => self.track_and_pack(),
        };
        self.neighbors.record_shear(self.shear_rate(), dt);
        if self.neighbors.stale_given(largest) {
            self.rebuild_neighbors();
        }
        self.evaluate_pairs(true)?;
        // Second half kick with the new forces (and, without walls or damping, the sums of the
        // kinetic energy and of the boundary power in the same pass).
        let sums = self.gather_and_kick()?;
        if let Some(walls) = &mut self.walls {
            walls.top_velocity += 0.5 * dt * walls.top_acceleration(walls.top_force, area);
            set_wall_velocities(
                walls,
                &mut self.grains.velocity,
                &mut self.grains.angular_velocity,
            );
        }
        if self.global_damping > 0.0 {
            self.damp_globally();
        }
        let (translation, rotation) = match sums {
            Some(GrainSums {
                boundary_kinetic,
                translation,
                rotation,
            }) => {
                self.boundary_power =
                    -self.cell.shear_rate * (self.contacts.stress[(1, 0)] + boundary_kinetic);
                (translation, rotation)
            }
            None => {
                self.boundary_power = self.boundary_power_now();
                self.kinetic_energy()
            }
        };
        let current = self.contacts.ledger;
        self.ledger.add_contact_power(&current, 0.5 * dt);
        self.sliding_dissipation += 0.5 * dt * self.contacts.sliding_power;
        self.ledger.boundary_work += 0.5 * dt * self.boundary_power;
        self.ledger.normal_elastic = 0.0;
        self.ledger.tangential_elastic = 0.0;
        self.ledger.add_contact_step(&current);
        self.ledger.kinetic_translation = translation;
        self.ledger.kinetic_rotation = rotation;
        self.time += dt;
        self.steps += 1;
        Ok(())
    }

    /// Half kick with the old forces (wall grains take their wall's velocity), drift, wrap into
    /// the (already advanced) cell, in one pass over the grains; errors when a grain left the
    /// gap between the walls or its position is no longer finite. With `track`, the same pass
    /// does [`Self::track_and_pack`]'s work and returns its largest squared displacement.
    fn kick_drift_wrap(&mut self, track: bool) -> Result<Option<f64>, SimError> {
        let (dt, h, free, cell, walls) =
            (self.dt, 0.5 * self.dt, self.free(), self.cell, self.walls);
        let ceiling = walls.map(|w| w.top_surface + w.bottom_surface.max(1.0));
        let tracking = self.tracking();
        let n = self.grains.len();
        // `grains` is a public field: grains added or removed without a rebuild would leave
        // the per-grain arrays short (and the passes' zips would skip grains).
        let (forces, displaced) = (self.force.len(), self.neighbors.displacements_mut().len());
        if forces != n || self.torque.len() != n || displaced != n {
            return Err(SimError::Invalid(format!(
                "{n} grains but {forces} forces and {displaced} neighbour displacements: grains \
                 were added or removed without rebuilding the simulation"
            )));
        }
        let mut packed = std::mem::take(&mut self.pair_grains);
        packed.resize(n, PairGrain::default());
        let Grains {
            position,
            velocity,
            angular_velocity,
            radius,
            mass,
        } = &mut self.grains;
        let (radius, mass, force, torque) = (&*radius, &*mass, &self.force, &self.torque);
        // Per chunk: the first grain out of the gap, the first with a non-finite position, the
        // largest squared displacement.
        let flags: Vec<(Option<usize>, Option<usize>, f64)> = position
            .par_chunks_mut(GRAIN_CHUNK)
            .zip(velocity.par_chunks_mut(GRAIN_CHUNK))
            .zip(angular_velocity.par_chunks_mut(GRAIN_CHUNK))
            .zip(packed.par_chunks_mut(GRAIN_CHUNK))
            .zip(
                self.neighbors
                    .displacements_mut()
                    .par_chunks_mut(GRAIN_CHUNK),
            )
            .enumerate()
            .map(
                |(c, ((((position, velocity), spin), packed), displacement))| {
                    let (mut left, mut broken, mut largest) = (None, None, 0.0_f64);
                    for (k, ((p, v), w)) in position.iter_mut().zip(velocity).zip(spin).enumerate()
                    {
                        let i = c * GRAIN_CHUNK + k;
                        (*v, *w) =
                            half_kick((*v, *w), (force[i], torque[i]), mass[i], radius[i], h);
                        if let Some(walls) = &walls
                            && i >= free
                        {
                            *v = walls.velocity(i);
                            *w = Vector::zeros();
                        }
                        *p += *v * dt;
                        if let Some(ceiling) = ceiling
                            && i < free
                            && left.is_none()
                            && !(0.0..ceiling).contains(&p.y)
                        {
                            left = Some(i);
                        }
                        cell.wrap(p, v);
                        if broken.is_none() && !p.iter().all(|c| c.is_finite()) {
                            broken = Some(i);
                        }
                        if track {
                            let moved;
                            (packed[k], moved) = tracking.pack(
                                i,
                                (*p, *v, *w),
                                (force[i], torque[i]),
                                (mass[i], radius[i]),
                                &mut displacement[k],
                            );
                            largest = largest.max(moved);
                        }
                    }
                    (left, broken, largest)
                },
            )
            .collect();
        self.pair_grains = packed;
        if let (Some(i), Some(walls)) = (flags.iter().find_map(|f| f.0), walls) {
            return Err(SimError::Invalid(format!(
                "grain {i} left the gap between the walls at step {} (y = {}, walls at {} and {})",
                self.steps, self.grains.position[i].y, walls.bottom_surface, walls.top_surface
            )));
        }
        if let Some(i) = flags.iter().find_map(|f| f.1) {
            return Err(SimError::NonFinite {
                what: "position",
                grain: i,
                step: self.steps as usize,
            });
        }
        Ok(track.then(|| flags.iter().map(|f| f.2).fold(0.0, f64::max)))
    }

    /// What [`Self::track_and_pack`] needs to pack one grain.
    fn tracking(&self) -> Tracking {
        let area = self.cell.length.x * self.cell.length.z;
        let h = 0.5 * self.dt;
        Tracking {
            dt: self.dt,
            h,
            free: self.free(),
            cell: self.cell,
            walls: self.walls,
            predicted_walls: self.walls.map(|mut w| {
                w.top_velocity += h * w.top_acceleration(w.top_force, area);
                w
            }),
        }
    }

    /// One pass over the grains: their displacement relative to the mean flow for the
    /// neighbour list, the predicted full-step velocities (half kick with the old forces; the
    /// walls' at the top wall's predicted speed), and the packed grains of the pair loop (the
    /// dashpots see the predicted velocities, the histories the half-step ones). Returns the
    /// largest squared displacement since the list was built.
    fn track_and_pack(&mut self) -> f64 {
        let tracking = self.tracking();
        let n = self.grains.len();
        let mut packed = std::mem::take(&mut self.pair_grains);
        packed.resize(n, PairGrain::default());
        let g = &self.grains;
        let (force, torque) = (&self.force, &self.torque);
        let largest = packed
            .par_chunks_mut(GRAIN_CHUNK)
            .zip(
                self.neighbors
                    .displacements_mut()
                    .par_chunks_mut(GRAIN_CHUNK),
            )
            .enumerate()
            .map(|(c, (packed, displacement))| {
                let mut largest: f64 = 0.0;
                for (k, (out, d)) in packed.iter_mut().zip(displacement).enumerate() {
                    let i = c * GRAIN_CHUNK + k;
                    let moved;
                    (*out, moved) = tracking.pack(
                        i,
                        (g.position[i], g.velocity[i], g.angular_velocity[i]),
                        (force[i], torque[i]),
                        (g.mass[i], g.radius[i]),
                        d,
                    );
                    largest = largest.max(moved);
                }
                largest
            })
            .reduce(|| 0.0, f64::max);
        self.pair_grains = packed;
        largest
    }

    /// One pass over the grains after the pair loop: forces gathered from the scatter parts,
    /// the second half kick, the finiteness check; without walls or global damping also the
    /// kinetic energy and the kinetic part of the boundary power (what [`Self::kinetic_energy`]
    /// and [`Self::boundary_power_now`] sum, by the same chunks in the same order).
    fn gather_and_kick(&mut self) -> Result<Option<GrainSums>, SimError> {
        let h = 0.5 * self.dt;
        let summing = self.walls.is_none() && self.global_damping <= 0.0;
        let cell = self.cell;
        let parts = std::mem::take(&mut self.scatter);
        let Grains {
            position,
            velocity,
            angular_velocity,
            radius,
            mass,
        } = &mut self.grains;
        let (position, radius, mass) = (&*position, &*radius, &*mass);
        let chunks: Vec<(Option<usize>, GrainSums)> = self
            .force
            .par_chunks_mut(GRAIN_CHUNK)
            .zip(self.torque.par_chunks_mut(GRAIN_CHUNK))
            .zip(self.contact_counts.par_chunks_mut(GRAIN_CHUNK))
            .zip(velocity.par_chunks_mut(GRAIN_CHUNK))
            .zip(angular_velocity.par_chunks_mut(GRAIN_CHUNK))
            .enumerate()
            .map(|(c, ((((force, torque), count), velocity), spin))| {
                let mut broken = None;
                let mut sums = GrainSums::default();
                for k in 0..force.len() {
                    let i = c * GRAIN_CHUNK + k;
                    (force[k], torque[k], count[k]) = gather(&parts, i);
                    let (v, w) = (&mut velocity[k], &mut spin[k]);
                    (*v, *w) = half_kick((*v, *w), (force[k], torque[k]), mass[i], radius[i], h);
                    if broken.is_none()
                        && !(v.iter().all(|c| c.is_finite()) && w.iter().all(|c| c.is_finite()))
                    {
                        broken = Some(i);
                    }
                    if summing {
                        let peculiar = *v - cell.streaming_velocity(position[i].y);
                        sums.boundary_kinetic += mass[i] * peculiar.y * peculiar.x;
                        sums.translation += 0.5 * mass[i] * peculiar.norm_squared();
                        let inertia = 0.4 * mass[i] * radius[i] * radius[i];
                        sums.rotation += 0.5 * inertia * w.norm_squared();
                    }
                }
                (broken, sums)
            })
            .collect();
        self.scatter = parts;
        self.sum_top_force();
        if let Some(i) = chunks.iter().find_map(|c| c.0) {
            return Err(SimError::NonFinite {
                what: "velocity",
                grain: i,
                step: self.steps as usize,
            });
        }
        Ok(summing.then(|| {
            let mut total = GrainSums::default();
            for (_, chunk) in &chunks {
                total.boundary_kinetic += chunk.boundary_kinetic;
                total.translation += chunk.translation;
                total.rotation += chunk.rotation;
            }
            total
        }))
    }

    /// Strain the cell by the pressure error over one step (positions affinely, peculiar
    /// velocities kept) and book the work.
    fn control_pressure(
        &mut self,
        control: &PressureControl,
        velocity: &mut [Vector],
    ) -> Result<(), SimError> {
        let stress = self.stress();
        let (pressure, axes): (f64, &[usize]) = match control.confinement {
            Confinement::Isotropic => (stress.trace() / 3.0, &[0, 1, 2]),
            Confinement::Normal => (stress[(1, 1)], &[1]),
        };
        if !pressure.is_finite() {
            return Err(SimError::NonFinite {
                what: "pressure",
                grain: 0,
                step: self.steps as usize,
            });
        }
        // Strain increment, limited to 1e-4 per step so that overlaps change smoothly.
        let strain = (control.rate * (pressure - control.target) / control.target * self.dt)
            .clamp(-1e-4, 1e-4);
        let mut work = 0.0;
        for &a in axes {
            work -= self.contacts.stress[(a, a)] * strain;
        }
        self.ledger.boundary_work += work;
        self.pressure_work += work;
        let peculiar: Vec<Vector> = (0..self.grains.len())
            .map(|i| velocity[i] - self.cell.streaming_velocity(self.grains.position[i].y))
            .collect();
        for position in &mut self.grains.position {
            for &a in axes {
                position[a] *= 1.0 + strain;
            }
        }
        for &a in axes {
            self.cell.length[a] *= 1.0 + strain;
        }
        for (i, v) in velocity.iter_mut().enumerate() {
            *v = peculiar[i] + self.cell.streaming_velocity(self.grains.position[i].y);
        }
        self.neighbors.strain(strain);
        Ok(())
    }

    /// Global damping over one step (velocities relative to the mean flow, and spins), booked
    /// exactly as the kinetic energy it removes. Between walls the top wall's vertical motion is
    /// damped alike (it is not in the grains' ledger).
    fn damp_globally(&mut self) {
        let factor = (-self.global_damping * self.dt).exp();
        let before = self.kinetic_energy();
        for i in 0..self.free() {
            let flow = self.mean_flow(self.grains.position[i].y);
            self.grains.velocity[i] = flow + (self.grains.velocity[i] - flow) * factor;
            self.grains.angular_velocity[i] *= factor;
        }
        if let Some(walls) = &mut self.walls {
            walls.top_velocity *= factor;
            set_wall_velocities(
                walls,
                &mut self.grains.velocity,
                &mut self.grains.angular_velocity,
            );
        }
        let after = self.kinetic_energy();
        self.ledger.global_damping += (before.0 + before.1) - (after.0 + after.1);
    }

    /// Replace the Lees-Edwards images in y by rough walls (the cell must be at rest, with no
    /// image offset, and without pressure control): grains whose centres lie within `thickness`
    /// of `y = 0` are glued into the bottom wall, within `thickness` of `y = Ly` into the top
    /// wall; the cell is doubled in y so that nothing meets across it. The walls move at `-+V/2`
    /// with `speed` V, the top wall has ten times the mass of its grains and is pushed by
    /// `pressure`. Histories restart (the grains are renumbered: flowing, bottom, top) and the
    /// ledger is reopened.
    pub fn attach_walls(
        &mut self,
        thickness: f64,
        speed: f64,
        pressure: f64,
    ) -> Result<(), SimError> {
        if self.walls.is_some() || self.cell.shear_rate != 0.0 || self.cell.shear_offset != 0.0 {
            return Err(SimError::Invalid(
                "walls are attached once, to a cell at rest with no Lees-Edwards offset".into(),
            ));
        }
        if self.pressure_control.is_some() {
            return Err(SimError::Invalid(
                "walls replace the pressure control: switch it off first".into(),
            ));
        }
        let height = self.cell.length.y;
        let largest = self.grains.radius.iter().copied().fold(0.0, f64::max);
        if !(thickness.is_finite() && thickness >= 2.0 * largest && 4.0 * thickness < height) {
            return Err(SimError::Invalid(format!(
                "wall thickness {thickness} must be at least the largest diameter {} and under a \
                 quarter of the cell height {height}",
                2.0 * largest
            )));
        }
        for (name, value) in [("wall speed", speed), ("wall pressure", pressure)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} {value} must be finite and >= 0"
                )));
            }
        }
        let place = |y: f64| {
            if y < thickness {
                1
            } else if y >= height - thickness {
                2
            } else {
                0
            }
        };
        let mut order: Vec<usize> = (0..self.grains.len()).collect();
        order.sort_by_key(|&i| place(self.grains.position[i].y));
        let g = std::mem::take(&mut self.grains);
        self.grains = Grains {
            position: order.iter().map(|&i| g.position[i]).collect(),
            velocity: order.iter().map(|&i| g.velocity[i]).collect(),
            angular_velocity: order.iter().map(|&i| g.angular_velocity[i]).collect(),
            radius: order.iter().map(|&i| g.radius[i]).collect(),
            mass: order.iter().map(|&i| g.mass[i]).collect(),
        };
        let count = |kind: usize| {
            order
                .iter()
                .filter(|&&i| place(g.position[i].y) == kind)
                .count()
        };
        let (free, bottom) = (count(0), count(1));
        let top_mass = 10.0 * self.grains.mass[free + bottom..].iter().sum::<f64>();
        let walls = Walls {
            free,
            top_start: free + bottom,
            speed,
            top_mass,
            top_velocity: 0.0,
            pressure,
            drag: 0.0,
            bottom_surface: thickness,
            top_surface: height - thickness,
            top_force: 0.0,
        };
        self.walls = Some(walls);
        self.cell.length.y *= 2.0;
        self.histories.clear();
        self.neighbors.pairs.clear();
        self.rebuild_neighbors();
        set_wall_velocities(
            &walls,
            &mut self.grains.velocity,
            &mut self.grains.angular_velocity,
        );
        self.force = vec![Vector::zeros(); self.grains.len()];
        self.torque = vec![Vector::zeros(); self.grains.len()];
        let velocities = (
            self.grains.velocity.clone(),
            self.grains.angular_velocity.clone(),
        );
        self.evaluate_forces(
            (&velocities.0, &velocities.1),
            (&velocities.0, &velocities.1),
            false,
        )?;
        self.boundary_power = self.boundary_power_now();
        self.sliding_dissipation = 0.0;
        self.open_ledger();
        Ok(())
    }

    /// Change the walls' relative speed `V` (the step of the transient): the wall grains take
    /// their new velocities at once.
    pub fn set_wall_speed(&mut self, speed: f64) -> Result<(), SimError> {
        let Some(walls) = &mut self.walls else {
            return Err(SimError::Invalid("no walls to move".into()));
        };
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(SimError::Invalid(format!(
                "wall speed {speed} must be finite and >= 0"
            )));
        }
        walls.speed = speed;
        let walls = *walls;
        set_wall_velocities(
            &walls,
            &mut self.grains.velocity,
            &mut self.grains.angular_velocity,
        );
        self.boundary_power = self.boundary_power_now();
        Ok(())
    }

    /// The ledger's residual as a fraction of what was dissipated (or of the stored energy).
    pub fn residual_fraction(&self) -> f64 {
        // The ledger books each force's power for the half kicks it has acted in, so at the end
        // of a step it is consistent with the velocities as they stand.
        let residual = self.ledger.residual();
        let scale = self.ledger.dissipated();
        residual
            / if scale > 0.0 {
                scale
            } else {
                self.ledger.stored().max(f64::MIN_POSITIVE)
            }
    }

    /// The history of pair `(i, j)` (`i < j`), when the pair is in the neighbour list.
    pub fn history(&self, i: u32, j: u32) -> Option<T::History> {
        let k = self.neighbors.pairs.binary_search(&(i, j)).ok()?;
        self.histories.get(k).copied()
    }

    /// Rebuild the neighbour list now, carrying the histories over.
    pub fn force_rebuild(&mut self) {
        self.rebuild_neighbors();
    }

    /// Write a checkpoint (JSON: f64 values round-trip exactly).
    pub fn save(&self, path: &std::path::Path) -> Result<(), SimError>
    where
        N: serde::Serialize,
        D: serde::Serialize,
        T: serde::Serialize,
        T::History: serde::Serialize,
    {
        crate::files::save_json(path, self)
    }

    /// Read a checkpoint written by [`Simulation::save`].
    pub fn load(path: &std::path::Path) -> Result<Self, SimError>
    where
        N: serde::de::DeserializeOwned,
        D: serde::de::DeserializeOwned,
        T: serde::de::DeserializeOwned,
        T::History: serde::de::DeserializeOwned,
    {
        crate::files::load_json(path, "a checkpoint")
    }

    /// Contact force on grain `i` at the last evaluation.
    pub fn force(&self, i: usize) -> Vector {
        self.force[i]
    }

    /// The contacts of the last force evaluation, in pair order. Errors when that evaluation
    /// kept no records ([`Simulation::record_contacts`] was off).
    pub fn contact_records(&self) -> Result<impl Iterator<Item = ContactRecord> + '_, SimError> {
        if self.recorded_at != Some(self.evaluations) {
            return Err(SimError::Invalid(format!(
                "the last force evaluation (step {}) kept no contact records: set \
                 record_contacts before the step",
                self.steps
            )));
        }
        Ok(self.pair_forces.iter().filter(|r| r.touching).map(|r| {
            let (i, j) = (r.i as usize, r.j as usize);
            let (ri, rj) = (self.grains.radius[i], self.grains.radius[j]);
            ContactRecord {
                i,
                j,
                branch: r.branch,
                force: r.force,
                point: self.grains.position[i] - r.branch * (ri / (ri + rj)),
                elastic: r.elastic,
                dissipation: r.dissipation,
                stiffness: r.stiffness,
                sliding: r.sliding,
            }
        }))
    }

    /// Pairs in the neighbour list.
    pub fn neighbor_pairs(&self) -> usize {
        self.neighbors.pairs.len()
    }

    /// Forget every contact history (the tangential springs restart from zero).
    pub fn clear_histories(&mut self) {
        self.histories
            .iter_mut()
            .for_each(|h| *h = T::History::default());
    }

    /// Change the neighbour-list skin; the list is rebuilt at once, histories carried over.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), SimError> {
        if !(skin.is_finite() && skin > 0.0) {
            return Err(granular_core::ParameterError::NotPositive {
                name: "skin",
                value: skin,
            }
            .into());
        }
        self.neighbors.skin = skin;
        self.rebuild_neighbors();
        Ok(())
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbors.builds
    }
}

/// Tangential power `-F_t . v_t` of a contact at the Coulomb limit (0 while it sticks): while a
/// contact slides, its whole tangential force is Coulomb friction (Eq. 8).
fn sliding_power(
    friction: f64,
    out: &granular_core::ContactOutcome,
    tangential_velocity: &Vector,
) -> f64 {
    let threshold = friction * out.normal_force.abs() * (1.0 - 1e-9);
    let magnitude_squared = out.tangential_force.norm_squared();
    if magnitude_squared > 0.0 && magnitude_squared >= threshold * threshold {
        -out.tangential_force.dot(tangential_velocity)
    } else {
        0.0
    }
}

/// One contact of the last force evaluation, as measurements need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRecord {
    /// The pair.
    pub i: usize,
    /// The pair.
    pub j: usize,
    /// Branch vector from (the image of) j to i.
    pub branch: Vector,
    /// Force on i.
    pub force: Vector,
    /// Contact point, on the branch at `R_j / (R_i + R_j)` of the way from j.
    pub point: Vector,
    /// Stored elastic energy (normal and tangential spring).
    pub elastic: f64,
    /// Net loss rate: viscous powers plus the step's Coulomb and projection losses over dt, less
    /// the stiffness-change work over dt.
    pub dissipation: f64,
    /// The stiffness-change work over dt (an energy source).
    pub stiffness: f64,
    /// Sliding part of it (Eq. 8).
    pub sliding: f64,
}

/// Grains per chunk of the parallel passes and sums over grains (fixed, so that the sums, per
/// chunk in grain order and then over chunks in order, do not depend on the number of threads;
/// one chunk, the serial order, up to this many grains).
const GRAIN_CHUNK: usize = 512;

/// `(v + F h / m, w + T h / I)`, `I = 2 m R^2 / 5` (a solid sphere): one half kick of one grain.
#[inline(always)]
fn half_kick(
    (velocity, spin): (Vector, Vector),
    (force, torque): (Vector, Vector),
    mass: f64,
    radius: f64,
    h: f64,
) -> (Vector, Vector) {
    (
        velocity + force * (h / mass),
        spin + torque * (h / (0.4 * mass * radius * radius)),
    )
}

/// Serde's default of [`Simulation::record_contacts`].
fn keep_records() -> bool {
    true
}

/// What the pass after the pair loop sums over the grains.
#[derive(Debug, Clone, Copy, Default)]
struct GrainSums {
    /// `sum m v'_y v'_x` (the kinetic part of the boundary power over `-gammadot`).
    boundary_kinetic: f64,
    /// Kinetic energy of translation relative to the streaming velocity.
    translation: f64,
    /// Kinetic energy of rotation.
    rotation: f64,
}

/// `sum over i < n of term(i)`, by fixed chunks in parallel, the chunks added in order.
fn chunked_sum(n: usize, term: impl Fn(usize) -> f64 + Sync + Send) -> f64 {
    let partial: Vec<f64> = (0..n.div_ceil(GRAIN_CHUNK))
        .into_par_iter()
        .map(|c| {
            (c * GRAIN_CHUNK..((c + 1) * GRAIN_CHUNK).min(n))
                .map(&term)
                .sum::<f64>()
        })
        .collect();
    partial.iter().sum()
}

/// Parts the pair loop is split into, run in parallel, each scattering into its own per-grain
/// buffers (fixed, for thread-count independence: the forces are the parts' sums added in
/// order). Two parts use two threads; more would cost every thread count a buffer each.
const SCATTER_PARTS: usize = 2;

/// One part of the pair loop: its per-grain sums of the force scatter and its chunk sums.
#[derive(Debug, Clone, Default)]
struct ScatterPart {
    /// Per grain, in grain order.
    load: Vec<GrainLoad>,
    /// Sums of the chunks that begin in this part, in order.
    chunks: Vec<ChunkSums>,
    /// Terms of the pairs at the start of the part that finish a chunk begun before it.
    carried: Vec<PairSum>,
    /// The first contact the kinematics refused.
    error: Option<granular_core::ParameterError>,
}

impl ScatterPart {
    /// Add the term of the pair at `index` to its chunk's sums (pairs before `own_from`
    /// finish the chunk the previous part began: they are carried).
    #[inline]
    fn add(&mut self, index: usize, own_from: usize, term: PairSum) {
        if index < own_from {
            self.carried.push(term);
        } else {
            let chunk = (index - own_from) / PAIR_CHUNK;
            if self.chunks.len() <= chunk {
                self.chunks.resize(chunk + 1, ChunkSums::default());
            }
            self.chunks[chunk].add(&term);
        }
    }

    /// Zeroed for `n` grains.
    fn clear(&mut self, n: usize) {
        self.load.clear();
        self.load.resize(n, GrainLoad::default());
        self.chunks.clear();
        self.carried.clear();
        self.error = None;
    }
}

/// What one part's contacts put on one grain: one cache line, so that scattering a contact's
/// force to its second grain (anywhere in memory) costs one miss, not one per array.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct GrainLoad {
    force: Vector,
    torque: Vector,
    count: u32,
}

/// Force, torque and contact count of grain `g`, the parts added in order.
#[inline]
fn gather(parts: &[ScatterPart], g: usize) -> (Vector, Vector, u32) {
    let GrainLoad {
        mut force,
        mut torque,
        mut count,
    } = parts[0].load[g];
    for part in &parts[1..] {
        let load = &part.load[g];
        force += load.force;
        torque += load.torque;
        count += load.count;
    }
    (force, torque, count)
}

/// What one pair adds to its chunk's sums.
#[derive(Debug, Clone, Copy)]
enum PairSum {
    /// A contact that opened dropped this spring energy.
    Released(f64),
    /// A contact in overlap.
    Contact {
        stress: Tensor,
        ledger: ContactLedger,
        sliding: f64,
    },
}

/// Wall grains move with their wall and do not spin.
fn set_wall_velocities(walls: &Walls, velocity: &mut [Vector], spin: &mut [Vector]) {
    for i in walls.free..velocity.len() {
        velocity[i] = walls.velocity(i);
        spin[i] = Vector::zeros();
    }
}

/// The grain-wise constants of packing one grain for the pair loop after its drift.
#[derive(Debug, Clone, Copy)]
struct Tracking {
    dt: f64,
    /// Half the step.
    h: f64,
    /// Grains below this index are free, the rest wall grains.
    free: usize,
    cell: ShearCell,
    walls: Option<Walls>,
    /// The walls at the top wall's predicted full-step speed.
    predicted_walls: Option<Walls>,
}

impl Tracking {
    /// Grain `i` at `(position, velocity, spin)`: its displacement relative to the mean flow
    /// advanced by one step, and its packed state (the dashpots' predicted full-step
    /// velocities, a half kick with the old forces; wall grains at their wall's). Returns the
    /// packed grain and the new squared displacement.
    #[inline(always)]
    fn pack(
        &self,
        i: usize,
        (position, velocity, spin): (Vector, Vector, Vector),
        load: (Vector, Vector),
        (mass, radius): (f64, f64),
        displacement: &mut Vector,
    ) -> (PairGrain, f64) {
        let flow = match &self.walls {
            Some(walls) => walls.mean_flow(position.y),
            None => self.cell.streaming_velocity(position.y),
        };
        *displacement += (velocity - flow) * self.dt;
        let (mut rate_velocity, mut rate_spin) =
            half_kick((velocity, spin), load, mass, radius, self.h);
        if let Some(walls) = &self.predicted_walls
            && i >= self.free
        {
            rate_velocity = walls.velocity(i);
            rate_spin = Vector::zeros();
        }
        let grain = PairGrain {
            position,
            radius,
            mass: if i < self.free { mass } else { f64::INFINITY },
            rate_velocity,
            rate_spin,
            step_velocity: velocity,
            step_spin: spin,
        };
        (grain, displacement.norm_squared())
    }
}

/// What the pair loop reads of one grain, packed together: the position and radius first (all
/// an open pair needs), then the dashpots' and the history's velocities. Gathered once a step,
/// it costs the pair loop one or two cache lines per grain instead of one per array.
#[derive(Debug, Clone, Copy, Default)]
struct PairGrain {
    position: Vector,
    radius: f64,
    /// Infinite for wall grains.
    mass: f64,
    rate_velocity: Vector,
    rate_spin: Vector,
    step_velocity: Vector,
    step_spin: Vector,
}

impl PairGrain {
    /// The body with the dashpots' (`rate`) or the history's velocities, at its image `shift`
    /// moving `velocity_shift`.
    #[inline(always)]
    fn body(&self, rate: bool, shift: Vector, velocity_shift: Vector) -> Body {
        let (velocity, spin) = if rate {
            (self.rate_velocity, self.rate_spin)
        } else {
            (self.step_velocity, self.step_spin)
        };
        Body {
            position: self.position + shift,
            velocity: velocity + velocity_shift,
            angular_velocity: spin,
            radius: self.radius,
            mass: self.mass,
        }
    }
}
