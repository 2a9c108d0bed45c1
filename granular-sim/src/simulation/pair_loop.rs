//! The force pass: the pair loop over the neighbour list in fixed parts and chunks (so that
//! every sum is independent of the number of threads), the contact law per pair, the force
//! scatter, the contact sums (Eq. 7 stress, ledger channels, sliding power) and the per-contact
//! records measurements read.

use super::kernel::Typed;
use super::*;
use crate::law_choice::{Damping, Normal, Tangential};

impl Simulation {
    /// Pack what the pair loop reads of each grain at the current state: the dashpots and
    /// the histories see the same (current) velocities.
    pub(super) fn pack_current(&mut self) {
        pack_current(&self.grains, self.free(), &mut self.pair_grains);
        for (grain, &crossed) in self.pair_grains.iter_mut().zip(self.neighbors.crossings()) {
            if crossed != NO_CROSSING {
                unwrap(grain, &self.cell, crossed);
            }
        }
    }

    /// Forces at the current state outside a step, the springs held (the setup pass after
    /// the simulation is made or the walls are attached).
    pub(super) fn evaluate_forces_at_rest(&mut self) -> Result<(), SimError> {
        self.restore_images()?;
        self.pack_current();
        self.evaluate_pairs(Springs::Hold)?;
        gather_loads(
            &mut self.scatter,
            (&mut self.force, &mut self.torque, &mut self.contact_counts),
        );
        self.sum_top_force();
        Ok(())
    }

    /// The pair loop over the packed grains: forces scattered into the parts' per-grain
    /// buffers (gathered, and left zero, by the second kick or [`gather_loads`], each grain with
    /// [`take_loads`]), the springs advanced or held, the booked contact sums formed, records
    /// kept when [`Simulation::record_contacts`] is set. The contact stress and count are not
    /// formed here: [`Simulation::contact_sums`] forms them from the grains' forces when asked
    /// (the forces by image of the pairs across a face kept for it, `image_stress`).
    ///
    /// Each pair is tested where its grains would be had they not been wrapped since the list
    /// was built, against the image of its second grain fixed at the build (the neighbour
    /// list's image codes): no minimum image.
    ///
    /// The pairs are split into [`SCATTER_PARTS`] fixed parts run in parallel, each scattering
    /// into its own buffers in pair order; the sums are formed by fixed chunks of
    /// [`PAIR_CHUNK`] pairs in pair order and then over chunks in order (a chunk cut by a part
    /// boundary is finished from the later part's per-pair terms). Nothing depends on the
    /// number of threads. Each part runs its pairs by blocks of [`PAIR_BLOCK`] in two passes:
    /// the separations first, the pairs in overlap and the contacts that opened compacted into
    /// lists without a branch on the outcome (as a branch, this test mispredicts more than any
    /// other of the step: `benches/RESULTS.md`); then those, each list in pair order: the same
    /// arithmetic in the same order as one pass.
    pub(super) fn evaluate_pairs(&mut self, springs: Springs) -> Result<(), SimError> {
        self.pair_constants
            .refresh(&self.neighbors, &self.pair_grains, self.free());
        let images = self.cell.image_table();
        let (pairs, codes) = self.neighbors.pairs_and_images_mut();
        let pass = PairPass {
            images: &images,
            constants: &self.pair_constants.constants,
            dt: self.dt,
            grains: &self.grains,
            pairs,
            packed: &self.pair_grains,
            booked: self.ledger_on,
            springs,
            wide: self.wide_registers,
        };
        let recording = self.record_contacts;
        self.contacts_booked = pass.booked;
        let mut records = std::mem::take(&mut self.pair_forces);
        records.clear();
        if recording {
            records.resize(pass.pairs.len(), PairForce::default());
        }
        let mut parts = std::mem::take(&mut self.scatter);
        self.kernel.evaluate(
            &pass,
            codes,
            &mut parts,
            recording.then_some(&mut records[..]),
        );
        self.pair_forces = records;
        self.evaluations += 1;
        if recording {
            self.recorded_at = Some(self.evaluations);
        }
        if let Some((source, i, j)) = parts.iter_mut().find_map(|p| p.error.take()) {
            self.scatter = parts;
            return Err(SimError::Contact {
                i: self.grains.id_of(i as usize),
                j: self.grains.id_of(j as usize),
                step: self.steps,
                source,
            });
        }
        // The pairs across a face: `sum T (x) f` over their images, the parts in order.
        let mut image_stress = Tensor::zeros();
        for part in &parts {
            for (k, force) in part.image_force.iter().enumerate() {
                if *force != Vector::zeros() {
                    image_stress += stress_contribution(&images.shift[k], force);
                }
            }
        }
        self.image_stress = image_stress;
        self.stress_pending = true;
        // Chunks in pair order: a part's carried terms finish the chunk open before it.
        let mut sums = ContactSums::default();
        let mut open: Option<ChunkSums> = None;
        let mut close = |chunk: ChunkSums, ledger: &mut EnergyLedger| {
            ledger.history_discarded += chunk.released;
            sums.elastic_virial += chunk.contacts.elastic_virial;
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

    /// The contacts of the last force evaluation, in pair order. Errors when that evaluation
    /// kept no records ([`Simulation::set_record_contacts`] had switched them off).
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
}

/// What the pair loop reads: the images' translations, the step, the grains (their materials),
/// the pairs, the packed grains and what the evaluation books.
pub(super) struct PairPass<'a> {
    pub(super) images: &'a ImageTable,
    /// Each pair's constants, in pair order.
    pub(super) constants: &'a [PairConstants],
    pub(super) dt: f64,
    pub(super) grains: &'a Grains,
    pub(super) pairs: &'a [(u32, u32)],
    pub(super) packed: &'a [PairGrain],
    pub(super) booked: bool,
    pub(super) springs: Springs,
    /// Whether the loop runs in its wide build where the CPU has it ([`super::wide`]; the unit
    /// tests' build has none).
    pub(super) wide: bool,
}

/// The pair loop of one law ([`Simulation::evaluate_pairs`]): the one part of a force evaluation
/// compiled for each law. One function, its closure over a part whole: split into a function
/// a stage (the test, the contacts that opened, the contacts) it ran more instructions a step
/// (benches/RESULTS.md, "The contact path rebuilt").
///
/// The pairs' image codes (`codes`, in pair order) mark every pair whose history is not at rest
/// ([`ENGAGED`]; a pair in contact is marked whatever its history): the test reads them instead
/// of the histories, and only a marked pair apart reads its history; the loop keeps them so.
pub(super) fn evaluate_typed<N: Normal, D: Damping, T: Tangential>(
    kernel: &mut Typed<N, D, T>,
    pass: &PairPass<'_>,
    codes: &mut [u8],
    parts: &mut [ScatterPart; SCATTER_PARTS],
    mut records: Option<&mut [PairForce]>,
) {
    let pairs = pass.pairs;
    let laws = (&kernel.law, &kernel.material_laws[..]);
    let per = pairs.len().div_ceil(SCATTER_PARTS).max(1);
    // Each part's pairs, histories and records.
    let mut work = Vec::with_capacity(SCATTER_PARTS);
    let mut histories = &mut kernel.histories[..];
    let mut codes = codes;
    for (k, part) in parts.iter_mut().enumerate() {
        let range = (k * per).min(pairs.len())..((k + 1) * per).min(pairs.len());
        let (own, more) = histories.split_at_mut(range.len());
        histories = more;
        let (own_codes, more) = codes.split_at_mut(range.len());
        codes = more;
        let own_records = records.take().map(|rest| {
            let (own, more) = rest.split_at_mut(range.len());
            records = Some(more);
            own
        });
        work.push((range, (own, own_codes), own_records, part));
    }
    let serial = pairs.len() <= SERIAL_PAIRS;
    crate::parallel::for_each_mut(&mut work, serial, &|work| {
        super::wide::run(pass.wide, Part { pass, laws, work })
    });
}

/// The law of a pair loop and its material table (empty with one material).
pub(super) type Laws<'a, N, D, T> = (&'a ContactLaw<N, D, T>, &'a [ContactLaw<N, D, T>]);

/// What one part of the pair loop works on: its pairs' range, their histories and codes, their
/// records (when kept) and its scatter buffers.
pub(super) type PartWork<'a, H> = (
    std::ops::Range<usize>,
    (&'a mut [H], &'a mut [u8]),
    Option<&'a mut [PairForce]>,
    &'a mut ScatterPart,
);

/// One part of the pair loop as [`super::wide::Work`].
struct Part<'p, 'w, 'h, N: Normal, D: Damping, T: Tangential> {
    pass: &'p PairPass<'p>,
    laws: Laws<'p, N, D, T>,
    work: &'w mut PartWork<'h, T::History>,
}

impl<N: Normal, D: Damping, T: Tangential> super::wide::Work for Part<'_, '_, '_, N, D, T> {
    type Output = ();
    #[inline(always)]
    fn run(self) {
        evaluate_part(self.pass, self.laws, self.work);
    }
}

/// One part of [`evaluate_typed`] under the law `laws.0` (or the material table `laws.1`).
/// Always inlined, so that each build of it ([`super::wide`]) compiles the whole
/// part, the law included, for its registers.
#[inline(always)]
pub(super) fn evaluate_part<N: Normal, D: Damping, T: Tangential>(
    pass: &PairPass<'_>,
    (one_law, table): Laws<'_, N, D, T>,
    (range, (histories, codes), records, part): &mut PartWork<'_, T::History>,
) {
    let PairPass {
        images,
        constants,
        dt,
        grains,
        pairs,
        packed,
        booked,
        springs,
        wide: _,
    } = *pass;
    // A code's translation and velocity (the codes are below 64: no bounds check).
    let shift_of = |code: u8| images.shift[usize::from(code & 63)];
    let velocity_of = |code: u8| Vector::new(images.velocity[usize::from(code & 63)], -0.0, -0.0);
    let law_of = |i: u32, j: u32| material_law(one_law, table, grains, i as usize, j as usize);
    let n = grains.len();
    part.clear(n);
    let start = range.start;
    // Pairs before `own_from` finish the chunk the previous part began.
    let own_from = start.next_multiple_of(PAIR_CHUNK).min(range.end);
    let pairs = &pairs[range.clone()];
    let constants = &constants[range.clone()];
    // Two passes per block of pairs. The first tests every pair's separation and
    // compacts, without a branch on the outcome, the offsets of the pairs in overlap
    // and of the pairs apart whose history is not at rest (contacts that opened). The
    // second books those that opened, then evaluates those in overlap, each in pair
    // order: each term still enters its chunk's sums in pair order (released energies
    // and contact terms have separate sums).
    let mut touching = [0usize; PAIR_BLOCK];
    let mut opened = [0usize; PAIR_BLOCK];
    for block in (0..pairs.len()).step_by(PAIR_BLOCK) {
        let end = (block + PAIR_BLOCK).min(pairs.len());
        let (mut in_overlap, mut opening) = (0, 0);
        let mut refused = false;
        let tested = (block..end).zip(&pairs[block..end]).zip(&codes[block..end]);
        for ((offset, &(i, j)), &code) in tested {
            let (gi, gj) = (&packed[i as usize], &packed[j as usize]);
            let separation = gi.position - (gj.position + shift_of(code));
            let reach = gi.radius + gj.radius;
            // A NaN separation counts as overlap: the kinematics then refuse it.
            let apart = separation.norm_squared() >= reach * reach;
            let overlap = !apart;
            let open = apart & (code & ENGAGED != 0);
            // Both counts are below the block's length before its last pair: the
            // remainder changes no index, and spares a bounds check a pair.
            touching[in_overlap % PAIR_BLOCK] = offset;
            in_overlap += usize::from(overlap);
            opened[opening % PAIR_BLOCK] = offset;
            opening += usize::from(open);
        }
        for &offset in &opened[..opening] {
            let (i, j) = pairs[offset];
            let (gi, gj) = (&packed[i as usize], &packed[j as usize]);
            let history = &mut histories[offset];
            codes[offset] &= !ENGAGED;
            // Engaged, the history may still be at rest (a contact that touched with
            // none): then nothing opened.
            if T::at_rest(history) {
                continue;
            }
            let law = law_of(i, j);
            // The held force's half of the trapezoid over this step's increment is work
            // done, not energy lost.
            let released = if !booked {
                0.0
            } else if springs == Springs::Advance {
                let code = codes[offset];
                let si = gi.step_body(NO_SHIFT, NO_SHIFT);
                let sj = gj.step_body(shift_of(code), velocity_of(code));
                let separation = si.position - sj.position;
                let increment = opening_increment(&si, &sj, &separation, dt);
                law.release_over(history, &increment)
            } else {
                law.release(history)
            };
            *history = T::History::default();
            part.add(start + offset, own_from, PairSum::Released(released));
        }
        for &offset in &touching[..in_overlap] {
            let (i, j) = pairs[offset];
            let (gi, gj) = (&packed[i as usize], &packed[j as usize]);
            let code = codes[offset];
            let (shift, velocity_shift) = (shift_of(code), velocity_of(code));
            let bi = gi.rate_body(NO_SHIFT, NO_SHIFT);
            let bj = gj.rate_body(shift, velocity_shift);
            // Every grain's state is checked finite once a step (Simulation::step); the
            // contacts' geometry once a block, below.
            let (kinematics, admissible) =
                ContactKinematics::between_known(&bi, &bj, dt, &constants[offset]);
            refused |= !admissible;
            // A model without tangential force never reads the increment.
            let kinematics = &if springs == Springs::Advance && T::EXERTS_TORQUE {
                let si = gi.step_body(NO_SHIFT, NO_SHIFT);
                let sj = gj.step_body(shift, velocity_shift);
                kinematics.with_step_velocities(&si, &sj)
            } else {
                ContactKinematics {
                    tangential_increment: Vector::zeros(),
                    ..kinematics
                }
            };
            let law = law_of(i, j);
            let out = if booked {
                law.evaluate(kinematics, &mut histories[offset])
            } else {
                law.forces(kinematics, &mut histories[offset])
                    .with_ledger(ContactLedger::default())
            };
            codes[offset] = code | ENGAGED;
            let c = &out.ledger;
            // Sliding power is a ledger channel (Eq. 8): zero while the ledger is off.
            let sliding = if booked {
                sliding_power(
                    law.tangential.friction(),
                    &out,
                    &kinematics.tangential_velocity,
                )
            } else {
                0.0
            };
            let (iu, ju) = (i as usize, j as usize);
            // Without tangential force the torques are zero, and the loads' (zero at
            // the start) stay zero without them.
            let load_i = &mut part.load[iu];
            load_i.force += out.force;
            if T::EXERTS_TORQUE {
                load_i.torque += out.torque_i;
            }
            load_i.count += 1;
            let load_j = &mut part.load[ju];
            load_j.force -= out.force;
            if T::EXERTS_TORQUE {
                load_j.torque += out.torque_j;
            }
            load_j.count += 1;
            if code & 63 != NO_IMAGE {
                part.image_force[usize::from(code & 63)] += out.force;
            }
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
                        + (c.coulomb_sliding + c.history_projection - c.stiffness_change) / dt,
                    stiffness: c.stiffness_change / dt,
                    sliding,
                };
            }
            if booked {
                let term = PairSum::Contact {
                    elastic_virial: kinematics.branch.component_mul(&kinematics.normal)
                        * out.elastic_normal_force,
                    ledger: *c,
                    sliding,
                };
                part.add(start + offset, own_from, term);
            }
        }
        // The block's contacts one by one where the block check refused one (none refused
        // there: the block stands, as every contact in it was admissible).
        if refused
            && let Some(refusal) =
                first_refused(pairs, codes, packed, images, &touching[..in_overlap])
        {
            part.error = Some(refusal);
            return;
        }
    }
    // Chunks without a term still count (in order) so that the part's chunks are
    // the chunks its range begins.
    let begun = (range.end.max(own_from) - own_from).div_ceil(PAIR_CHUNK);
    part.chunks
        .resize(begun.max(part.chunks.len()), ChunkSums::default());
}

/// The first of the contacts at `offsets` (into `pairs` and `codes`) the core refuses, with its
/// pair: the block's contacts checked one by one, as the block check found one.
#[cold]
fn first_refused(
    pairs: &[(u32, u32)],
    codes: &[u8],
    packed: &[PairGrain],
    images: &ImageTable,
    offsets: &[usize],
) -> Option<(granular_core::ParameterError, u32, u32)> {
    offsets.iter().find_map(|&offset| {
        let (i, j) = pairs[offset];
        let code = usize::from(codes[offset] & 63);
        let bi = packed[i as usize].rate_body(NO_SHIFT, NO_SHIFT);
        let bj = packed[j as usize].rate_body(images.shift[code], NO_SHIFT);
        ContactKinematics::between_finite(&bi, &bj, 1.0)
            .err()
            .map(|e| (e, i, j))
    })
}

/// `code` with [`ENGAGED`] set where `history` is not at rest, cleared where it is.
#[inline(always)]
pub(super) fn engaged<T: Tangential>(code: u8, history: &T::History) -> u8 {
    if T::at_rest(history) {
        code & !ENGAGED
    } else {
        code | ENGAGED
    }
}

/// The relative displacement over `dt` of the points of i and j that face each other across
/// `separation` (`x_i - x_j`, not zero: the pair is apart), for the pair found open this step.
/// Not projected: the held spring lies in the tangent plane of its last evaluation, and its dot
/// product with the whole displacement is the work its force does.
fn opening_increment(i: &Body, j: &Body, separation: &Vector, dt: f64) -> Vector {
    let n = separation * (1.0 / separation.norm());
    (i.point_velocity(&(-n * i.radius)) - j.point_velocity(&(n * j.radius))) * dt
}

/// What one pair in contact gave in a force evaluation: what the force scatter needs, and what
/// [`Simulation::contact_records`] reports. Pairs not in contact leave `touching` false.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairForce {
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
pub(super) const PAIR_CHUNK: usize = 2048;

/// Up to this many pairs the pair loop's parts run one after the other on the calling thread
/// (the same arithmetic): a second thread gains less than the hand-off costs there (measured
/// in `benches/RESULTS.md`, "Small simulations on the calling thread, and no zeroing pass").
pub(super) const SERIAL_PAIRS: usize = 1024;

/// Pairs per block of the pair loop's two passes (the separations, then the pairs in overlap and
/// the contacts that opened): both passes read the same block's grains and histories. What the
/// blocks buy is measured in `benches/RESULTS.md`.
pub(super) const PAIR_BLOCK: usize = 256;

/// Sums of one chunk of pairs.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ChunkSums {
    contacts: ContactSums,
    /// Spring energy of histories dropped by contacts that opened.
    released: f64,
}

impl ChunkSums {
    /// Add one pair's term.
    #[inline(always)]
    fn add(&mut self, term: &PairSum) {
        match term {
            PairSum::Released(energy) => self.released += energy,
            PairSum::Contact {
                elastic_virial,
                ledger,
                sliding,
            } => {
                let totals = &mut self.contacts;
                totals.elastic_virial += elastic_virial;
                totals.sliding_power += sliding;
                add_ledger(&mut totals.ledger, ledger);
            }
        }
    }
}

pub(super) fn add_ledger(sum: &mut ContactLedger, c: &ContactLedger) {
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
    /// `sum l (x) f` over contacts (V times the contact stress of Eq. 7), formed as
    /// `sum x_i (x) F_i` over the grains (each at its position in the pair loop, `F_i` its
    /// contact force) less `sum T (x) f` over the pairs across a face (`T` the translation of
    /// the second grain's image): the same sum, by grains in fixed chunks.
    pub stress: Tensor,
    /// The diagonal of `sum l (x) n f_el` over contacts: the virial of the elastic normal
    /// forces alone, whose trapezoid over the pressure control's strain is that strain's work
    /// (zero when the ledger is off; zero in checkpoints written before it was kept).
    #[serde(default)]
    pub elastic_virial: Vector,
    /// Number of contacts in overlap (half the grains' contact counts summed).
    pub contacts: usize,
    /// The contacts' ledger channels summed.
    pub ledger: ContactLedger,
    /// Tangential power `-F_t . v_t` of the contacts at the Coulomb limit (sliding), for the
    /// Eq. 8 split: while a contact slides, its whole tangential force is Coulomb friction.
    pub sliding_power: f64,
}

/// Tangential power `-F_t . v_t` of a contact at the Coulomb limit (0 while it sticks):
/// [`granular_core::sliding_power`] of the outcome (Eq. 8).
pub(super) fn sliding_power(
    friction: f64,
    out: &granular_core::ContactOutcome,
    tangential_velocity: &Vector,
) -> f64 {
    granular_core::sliding_power(
        friction,
        out.normal_force,
        &out.tangential_force,
        tangential_velocity,
    )
}

/// One contact of the last force evaluation, as measurements need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRecord {
    /// The pair's first grain (an index of the current numbering, `i < j`).
    pub i: usize,
    /// The pair's second grain.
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

/// Parts the pair loop is split into, run in parallel, each scattering into its own per-grain
/// buffers (fixed, for thread-count independence: the forces are the parts' sums added in
/// order). Two parts use two threads; more would cost every thread count a buffer each.
pub(super) const SCATTER_PARTS: usize = 2;

/// One part of the pair loop: its per-grain sums of the force scatter and its chunk sums.
#[derive(Debug, Clone, Default)]
pub(super) struct ScatterPart {
    /// Per grain, in grain order.
    pub(super) load: Vec<GrainLoad>,
    /// Sums of the chunks that begin in this part, in order.
    chunks: Vec<ChunkSums>,
    /// Terms of the pairs at the start of the part that finish a chunk begun before it.
    carried: Vec<PairSum>,
    /// The first contact the kinematics refused, and its pair.
    error: Option<(granular_core::ParameterError, u32, u32)>,
    /// The forces on the first grains of the pairs across a face, summed by image code (64,
    /// the codes below it).
    image_force: Vec<Vector>,
    /// Whether `load` is all zero: the gather after the pair loop zeroes what it reads, so that
    /// no pass over the buffers zeroes them before the next loop.
    pub(super) zeroed: bool,
}

impl ScatterPart {
    /// Add the term of the pair at `index` to its chunk's sums (pairs before `own_from`
    /// finish the chunk the previous part began: they are carried). Always inlined: the term
    /// is large, and called out of line it is copied for every pair.
    #[inline(always)]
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

    /// Zeroed for `n` grains: the loads are written only where the gather did not leave them
    /// zero for as many grains (a loop that stopped at an error, a new count).
    fn clear(&mut self, n: usize) {
        if !(self.zeroed && self.load.len() == n) {
            self.load.clear();
            self.load.resize(n, GrainLoad::default());
        }
        self.zeroed = false;
        self.chunks.clear();
        self.carried.clear();
        self.error = None;
        self.image_force.clear();
        self.image_force.resize(64, Vector::zeros());
    }
}

/// What one part's contacts put on one grain: one cache line, so that scattering a contact's
/// force to its second grain (anywhere in memory) costs one miss, not one per array.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(super) struct GrainLoad {
    pub(super) force: Vector,
    pub(super) torque: Vector,
    pub(super) count: u32,
}

/// The grains as the pair loop reads them at their current state.
fn pack_current(grains: &Grains, free: usize, packed: &mut Vec<PairGrain>) {
    packed.clear();
    packed.par_extend((0..grains.len()).into_par_iter().map(|i| PairGrain {
        position: grains.position[i],
        radius: grains.radius[i],
        mass: if i < free {
            grains.mass[i]
        } else {
            f64::INFINITY
        },
        rate_velocity: grains.velocity[i],
        rate_spin: grains.angular_velocity[i],
        step_velocity: grains.velocity[i],
        step_spin: grains.angular_velocity[i],
    }));
}

/// Every grain's load gathered from the scatter parts, which are left zero.
fn gather_loads(
    parts: &mut [ScatterPart; SCATTER_PARTS],
    (force, torque, counts): (&mut [Vector], &mut [Vector], &mut [u32]),
) {
    let [first, second] = parts;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(counts.par_iter_mut())
        .zip(first.load.par_iter_mut().zip(second.load.par_iter_mut()))
        .for_each(|(((force, torque), count), (a, b))| {
            (*force, *torque, *count) = take_loads(a, b);
        });
    first.zeroed = true;
    second.zeroed = true;
}

/// Force, torque and contact count of one grain from the two parts' loads `a` and `b`, added in
/// order; both are left zero.
#[inline(always)]
pub(super) fn take_loads(a: &mut GrainLoad, b: &mut GrainLoad) -> (Vector, Vector, u32) {
    let sum = (a.force + b.force, a.torque + b.torque, a.count + b.count);
    (*a, *b) = (GrainLoad::default(), GrainLoad::default());
    sum
}

/// Whether a force evaluation advances the tangential springs (a step) or holds them (the
/// setup pass, LAMMPS's `dt = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Springs {
    /// Advanced by the half-step velocities over dt.
    Advance,
    /// Held as they are.
    Hold,
}

/// What one pair adds to its chunk's sums. A contact in an evaluation without the ledger adds
/// nothing: its ledger channels, elastic virial and sliding power are zero, and the sums they
/// would enter (zero at the start) stay zero without them.
#[derive(Debug, Clone, Copy)]
pub(super) enum PairSum {
    /// A contact that opened dropped this spring energy.
    Released(f64),
    /// A contact in overlap, booked.
    Contact {
        elastic_virial: Vector,
        ledger: ContactLedger,
        sliding: f64,
    },
}

/// The shift of a grain's own body (not an image): negative zeros, because `x + (-0.0)` is `x`
/// for every `x`, signed zeros included (IEEE 754), so that the compiler drops the additions
/// (with `+0.0` it may not: `-0.0 + 0.0` is `+0.0`). A component that is `-0.0` stays so in the
/// body, where zero shifts of `+0.0` made it `+0.0`: only the sign of a zero can differ.
pub(super) const NO_SHIFT: Vector = Vector::new(-0.0, -0.0, -0.0);

/// What the pair loop reads of one grain, packed together: the position and radius first (all
/// an open pair needs), then the dashpots' and the history's velocities. Gathered once a step,
/// it costs the pair loop one or two cache lines per grain instead of one per array.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairGrain {
    pub(super) position: Vector,
    pub(super) radius: f64,
    /// Infinite for wall grains.
    pub(super) mass: f64,
    pub(super) rate_velocity: Vector,
    pub(super) rate_spin: Vector,
    pub(super) step_velocity: Vector,
    pub(super) step_spin: Vector,
}

impl PairGrain {
    /// The body with the dashpots' velocities (the predicted full-step ones), at its image
    /// `shift` moving `velocity_shift`.
    #[inline(always)]
    pub(super) fn rate_body(&self, shift: Vector, velocity_shift: Vector) -> Body {
        self.body(self.rate_velocity, self.rate_spin, shift, velocity_shift)
    }

    /// The body with the velocities the history advances with (the half-step ones).
    #[inline(always)]
    pub(super) fn step_body(&self, shift: Vector, velocity_shift: Vector) -> Body {
        self.body(self.step_velocity, self.step_spin, shift, velocity_shift)
    }

    #[inline(always)]
    fn body(&self, velocity: Vector, spin: Vector, shift: Vector, velocity_shift: Vector) -> Body {
        Body {
            position: self.position + shift,
            velocity: velocity + velocity_shift,
            angular_velocity: spin,
            radius: self.radius,
            mass: self.mass,
        }
    }
}

/// The law between grains `i` and `j`: `law` where the grains are of one material (`table`
/// empty), else the table's entry for their materials.
#[inline(always)]
pub(super) fn material_law<'a, N, D, T>(
    law: &'a ContactLaw<N, D, T>,
    table: &'a [ContactLaw<N, D, T>],
    grains: &Grains,
    i: usize,
    j: usize,
) -> &'a ContactLaw<N, D, T> {
    if table.is_empty() {
        law
    } else {
        let count = table.len().isqrt();
        &table[grains.material_of(i) * count + grains.material_of(j)]
    }
}
