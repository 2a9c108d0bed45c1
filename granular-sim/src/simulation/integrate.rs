//! The integrator's passes over the grains: half kick, drift and wrap; the neighbour
//! bookkeeping and the grains packed for the pair loop; gather and second half kick with the
//! kinetic sums.

use super::*;

impl<N: NormalModel, D: DampingModel, T: TangentialModel> Simulation<N, D, T> {
    /// Half kick with the old forces (wall grains take their wall's velocity), drift, wrap into
    /// the (already advanced) cell, in one pass over the grains; errors when a grain left the
    /// gap between the walls or its position is no longer finite. With
    /// [`Packing::InTheDrift`], the same pass does [`Self::track_and_pack`]'s work and returns
    /// its largest squared displacement.
    pub(super) fn kick_drift_wrap(&mut self, packing: Packing) -> Result<Option<f64>, SimError> {
        let drift = Drift {
            dt: self.dt,
            free: self.free(),
            cell: self.cell,
            walls: self.boundary.walls(),
            steps: self.steps,
            track: packing == Packing::InTheDrift,
            tracking: self.tracking(),
        };
        drift.run(
            &mut self.grains,
            &mut self.pair_grains,
            (&self.force, &self.torque),
            self.neighbors.displacements_mut(),
        )
    }

    /// What [`Self::track_and_pack`] needs to pack one grain.
    pub(super) fn tracking(&self) -> Tracking {
        let area = self.cell.length.x * self.cell.length.z;
        let h = 0.5 * self.dt;
        Tracking {
            dt: self.dt,
            h,
            spins: T::EXERTS_TORQUE,
            owned: self.ownership.boundary,
            free: self.free(),
            cell: self.cell,
            boundary: self.boundary,
            predicted_walls: self.boundary.walls().map(|mut w| {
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
    pub(super) fn track_and_pack(&mut self) -> f64 {
        self.tracking().run(
            &self.grains,
            &mut self.pair_grains,
            (&self.force, &self.torque),
            self.neighbors.displacements_mut(),
        )
    }

    /// The constants of the second half kick, which the pair loop's sweep gives each grain as
    /// soon as its load is final ([`KickPart`]): with the ledger on and without walls or global
    /// damping it also sums the kinetic energy and the kinetic part of the boundary power (what
    /// [`Self::kinetic_energy`] and [`Self::boundary_power_now`] sum, by the same chunks in the
    /// same order).
    pub(super) fn second_kick(&self) -> SecondKick {
        SecondKick {
            h: 0.5 * self.dt,
            spins: T::EXERTS_TORQUE,
            summing: self.ledger_on
                && self.boundary == Boundary::LeesEdwards
                && self.global_damping <= 0.0,
            cell: self.cell,
            steps: self.steps,
        }
    }
}

// The passes over the grains do not depend on the contact law: as free functions they are
// compiled once, not once for every law a binary offers (with their parallel iterators' code).

/// The constants of [`Simulation::kick_drift_wrap`]'s pass.
struct Drift {
    dt: f64,
    /// Grains below this index are free, the rest wall grains.
    free: usize,
    cell: ShearCell,
    walls: Option<Walls>,
    /// Steps taken (for the errors).
    steps: u64,
    /// Whether the pass also packs the grains for the pair loop (with `tracking`).
    track: bool,
    tracking: Tracking,
}

impl Drift {
    /// The pass over `grains`, packing into `packed` when it tracks.
    fn run(
        &self,
        grains: &mut Grains,
        packed: &mut Vec<PairGrain>,
        loads: (&[Vector], &[Vector]),
        displacements: &mut [Vector],
    ) -> Result<Option<f64>, SimError> {
        if self.tracking.spins {
            self.pass::<true>(grains, packed, loads, displacements)
        } else {
            self.pass::<false>(grains, packed, loads, displacements)
        }
    }

    /// [`Drift::run`] with the spins kicked or left as they are (`SPINS`, decided once a pass).
    fn pass<const SPINS: bool>(
        &self,
        grains: &mut Grains,
        packed: &mut Vec<PairGrain>,
        (force, torque): (&[Vector], &[Vector]),
        displacements: &mut [Vector],
    ) -> Result<Option<f64>, SimError> {
        let (dt, free, cell, walls, track) =
            (self.dt, self.free, self.cell, self.walls, self.track);
        let tracking = &self.tracking;
        // The tracking's half step (`dt / 2`), so that the kick's factors are the packing's too.
        let h = tracking.h;
        let ceiling = walls.map(|w| w.top_surface + w.bottom_surface.max(1.0));
        let n = grains.len();
        packed.resize(n, PairGrain::default());
        let Grains {
            position,
            velocity,
            angular_velocity,
            radius,
            mass,
            ..
        } = grains;
        let (radius, mass) = (&*radius, &*mass);
        let chunk = |(from, ((((position, velocity), spin), packed), displacement)): DriftChunk| {
            let (mut left, mut broken, mut largest) = (None, None, 0.0_f64);
            // The piece's grains of every array, zipped: no bounds check a grain.
            let to = from + position.len();
            let constants = mass[from..to]
                .iter()
                .zip(&radius[from..to])
                .zip(&force[from..to])
                .zip(&torque[from..to]);
            let grains = position.iter_mut().zip(velocity).zip(spin);
            let outputs = packed.iter_mut().zip(displacement.iter_mut());
            for (k, ((((p, v), w), (((&mass, &radius), &force), &torque)), (out, d))) in
                grains.zip(constants).zip(outputs).enumerate()
            {
                let i = from + k;
                // One pair of divisions for this kick and the packing's predicted one
                // (the same h, mass and radius: the same factors).
                let rates = kick_rates::<SPINS>(mass, radius, h);
                (*v, *w) = kick::<SPINS>((*v, *w), (force, torque), rates);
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
                if broken.is_none() && !all_finite(&[p]) {
                    broken = Some(i);
                }
                if track {
                    let moved;
                    (*out, moved) = tracking.pack::<SPINS>(
                        i,
                        (*p, *v, *w),
                        (force, torque),
                        (mass, radius, rates),
                        d,
                    );
                    largest = largest.max(moved);
                }
            }
            (left, broken, largest)
        };
        // Per piece: the first grain out of the gap, the first with a non-finite position, the
        // largest squared displacement. Each part's thread its own grains (the per-grain
        // arithmetic does not depend on the pieces).
        let all = (
            (
                (
                    (&mut position[..], &mut velocity[..]),
                    &mut angular_velocity[..],
                ),
                &mut packed[..],
            ),
            &mut displacements[..],
        );
        let flags: Vec<(Option<usize>, Option<usize>, f64)> =
            if on_the_caller(n) || !(1..n).contains(&tracking.owned) {
                vec![chunk((0, all))]
            } else {
                let at = tracking.owned;
                let ((((p, v), w), g), d) = all;
                let (p, p2) = p.split_at_mut(at);
                let (v, v2) = v.split_at_mut(at);
                let (w, w2) = w.split_at_mut(at);
                let (g, g2) = g.split_at_mut(at);
                let (d, d2) = d.split_at_mut(at);
                let (first, second) = rayon::join(
                    || chunk((0, ((((p, v), w), g), d))),
                    || chunk((at, ((((p2, v2), w2), g2), d2))),
                );
                vec![first, second]
            };
        if let (Some(i), Some(walls)) = (flags.iter().find_map(|f| f.0), walls) {
            return Err(SimError::Invalid(format!(
                "grain {i} left the gap between the walls at step {} (y = {}, walls at {} and {})",
                self.steps, position[i].y, walls.bottom_surface, walls.top_surface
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
}

/// One piece of [`Drift::pass`]: its first grain, and its grains' positions, velocities, spins,
/// packed grains and displacements.
type DriftChunk<'a> = (
    usize,
    (
        (
            ((&'a mut [Vector], &'a mut [Vector]), &'a mut [Vector]),
            &'a mut [PairGrain],
        ),
        &'a mut [Vector],
    ),
);

/// The constants of the second half kick ([`Simulation::second_kick`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct SecondKick {
    /// Half the step.
    h: f64,
    /// Whether the contacts can exert torques, so that the spins are kicked.
    spins: bool,
    /// Whether the kick sums the kinetic energy and the boundary power's kinetic part.
    pub(super) summing: bool,
    cell: ShearCell,
    /// Steps taken (for the errors).
    steps: u64,
}

/// What the second kick reads of every grain.
#[derive(Debug, Clone, Copy)]
pub(super) struct KickConstants<'a> {
    pub(super) position: &'a [Vector],
    pub(super) mass: &'a [f64],
    pub(super) radius: &'a [f64],
}

/// What the second kick writes of the grains `from..from + velocity.len()`.
#[derive(Debug)]
pub(super) struct KickGrains<'a> {
    pub(super) from: usize,
    pub(super) velocity: &'a mut [Vector],
    pub(super) spin: &'a mut [Vector],
    pub(super) force: &'a mut [Vector],
    pub(super) torque: &'a mut [Vector],
    pub(super) count: &'a mut [u32],
    /// Each grain's terms of the kinetic sums, where the kick sums (else empty).
    pub(super) terms: &'a mut [GrainSums],
}

impl<'a> KickGrains<'a> {
    /// The grains before `at` (a grain index) and those from it.
    pub(super) fn split_at(self, at: usize) -> (Self, Self) {
        let k = at - self.from;
        let (velocity, velocity_rest) = self.velocity.split_at_mut(k);
        let (spin, spin_rest) = self.spin.split_at_mut(k);
        let (force, force_rest) = self.force.split_at_mut(k);
        let (torque, torque_rest) = self.torque.split_at_mut(k);
        let (count, count_rest) = self.count.split_at_mut(k);
        let (terms, terms_rest) = if self.terms.is_empty() {
            (self.terms, Default::default())
        } else {
            self.terms.split_at_mut(k)
        };
        (
            Self {
                from: self.from,
                velocity,
                spin,
                force,
                torque,
                count,
                terms,
            },
            Self {
                from: at,
                velocity: velocity_rest,
                spin: spin_rest,
                force: force_rest,
                torque: torque_rest,
                count: count_rest,
                terms: terms_rest,
            },
        )
    }
}

/// The second half kick of the grains one part of the pair loop owns, given by the part's
/// thread once its pairs are done (not generic over the law: compiled once).
#[derive(Debug)]
pub(super) struct KickPart<'a> {
    kick: SecondKick,
    constants: KickConstants<'a>,
    grains: KickGrains<'a>,
    /// The grains of this part that the other part reaches too ([`Ownership::shared`]),
    /// increasing: kicked after both parts, by [`KickPart::shared`].
    skip: &'a [u32],
    /// The first grain whose velocity or spin is not finite after its kick.
    broken: Option<usize>,
}

impl<'a> KickPart<'a> {
    /// The kick of `grains`, but for `skip`.
    pub(super) fn new(
        kick: SecondKick,
        constants: KickConstants<'a>,
        grains: KickGrains<'a>,
        skip: &'a [u32],
    ) -> Self {
        Self {
            kick,
            constants,
            grains,
            skip,
            broken: None,
        }
    }

    /// Kick this part's grains but the skipped ones, each with its load in `loads`, this
    /// part's buffer (left zero), once the part's pairs are done: no other part reaches these
    /// grains, whose loads in the other part's buffer are zero.
    #[inline(never)]
    pub(super) fn own(&mut self, loads: &mut [GrainLoad]) {
        if self.kick.spins {
            self.run::<true>(loads);
        } else {
            self.run::<false>(loads);
        }
    }

    /// [`KickPart::own`] with the spins kicked or left as they are (`SPINS`).
    fn run<const SPINS: bool>(&mut self, loads: &mut [GrainLoad]) {
        let (mut next, end) = (
            self.grains.from,
            self.grains.from + self.grains.velocity.len(),
        );
        let mut skip = self.skip.iter().map(|&g| g as usize).peekable();
        while next < end {
            // The grains up to the next skipped one, then that one passed over.
            let stop = skip.next().map_or(end, |g| {
                debug_assert!((next..end).contains(&g), "a skipped grain of another part");
                g.clamp(next, end)
            });
            self.segment::<SPINS>(next, &mut loads[next..stop]);
            next = stop + 1;
        }
    }

    /// Kick the grains from `from` on with `loads` (theirs, this part's, left zero): no other
    /// part reaches them, and their loads in the other part's buffer are zero, so the two
    /// parts' sum (`take_loads`) is this part's plus zero. The arrays zipped: no bounds check
    /// a grain.
    #[inline(always)]
    fn segment<const SPINS: bool>(&mut self, from: usize, loads: &mut [GrainLoad]) {
        let to = from + loads.len();
        let (k, l) = (from - self.grains.from, to - self.grains.from);
        let (h, summing, cell) = (self.kick.h, self.kick.summing, self.kick.cell);
        let g = &mut self.grains;
        let states = g.velocity[k..l].iter_mut().zip(&mut g.spin[k..l]);
        let outputs = g.force[k..l]
            .iter_mut()
            .zip(&mut g.torque[k..l])
            .zip(&mut g.count[k..l]);
        let constants = self.constants.mass[from..to]
            .iter()
            .zip(&self.constants.radius[from..to]);
        let zero = GrainLoad::default();
        let mut broken = None;
        for (offset, (((load, (v, w)), ((f, t), n)), (&mass, &radius))) in loads
            .iter_mut()
            .zip(states)
            .zip(outputs)
            .zip(constants)
            .enumerate()
        {
            (*f, *t, *n) = (
                load.force + zero.force,
                load.torque + zero.torque,
                load.count,
            );
            *load = zero;
            let rates = kick_rates::<SPINS>(mass, radius, h);
            (*v, *w) = kick::<SPINS>((*v, *w), (*f, *t), rates);
            if broken.is_none() && !all_finite(&[v, w]) {
                broken = Some(from + offset);
            }
        }
        if summing {
            let grains = g.velocity[k..l].iter().zip(&g.spin[k..l]);
            let constants = self.constants.position[from..to]
                .iter()
                .zip(&self.constants.mass[from..to])
                .zip(&self.constants.radius[from..to]);
            for (term, ((v, w), ((x, &mass), &radius))) in
                g.terms[k..l].iter_mut().zip(grains.zip(constants))
            {
                *term = kinetic_terms(cell, (x, v, w), (mass, radius));
            }
        }
        if let Some(b) = broken
            && self.broken.is_none_or(|first| b < first)
        {
            self.broken = Some(b);
        }
    }

    /// Kick the grains `shared` (this part's, which the other part reaches too), each with the
    /// sum of the two parts' loads (`take_loads`, both left zero), after both parts are done.
    pub(super) fn shared(
        &mut self,
        (first, second): (&mut [GrainLoad], &mut [GrainLoad]),
        shared: &[u32],
    ) {
        for &g in shared {
            let g = g as usize;
            let total = take_loads(&mut first[g], &mut second[g]);
            if self.kick.spins {
                self.grain::<true>(g, total);
            } else {
                self.grain::<false>(g, total);
            }
        }
    }

    /// Grain `g`'s second half kick with its load `(force, torque, contacts)`.
    #[inline(always)]
    fn grain<const SPINS: bool>(&mut self, g: usize, (f, t, n): (Vector, Vector, u32)) {
        let k = g - self.grains.from;
        let (mass, radius) = (self.constants.mass[g], self.constants.radius[g]);
        let grains = &mut self.grains;
        (grains.force[k], grains.torque[k], grains.count[k]) = (f, t, n);
        let rates = kick_rates::<SPINS>(mass, radius, self.kick.h);
        let (v, w) = kick::<SPINS>((grains.velocity[k], grains.spin[k]), (f, t), rates);
        (grains.velocity[k], grains.spin[k]) = (v, w);
        if !all_finite(&[&v, &w]) && self.broken.is_none_or(|b| g < b) {
            self.broken = Some(g);
        }
        if self.kick.summing {
            let x = &self.constants.position[g];
            grains.terms[k] = kinetic_terms(self.kick.cell, (x, &v, &w), (mass, radius));
        }
    }

    /// The first grain of either part whose kick left it not finite, as an error.
    pub(super) fn check(parts: [&Self; 2]) -> Result<(), SimError> {
        let broken = parts.iter().filter_map(|p| p.broken).min();
        match broken {
            Some(i) => Err(SimError::NonFinite {
                what: "velocity",
                grain: i,
                step: parts[0].kick.steps as usize,
            }),
            None => Ok(()),
        }
    }
}

/// One grain's terms of the kinetic sums at `(position, velocity, spin)`: `m v'_y v'_x`, the
/// translational and the rotational kinetic energy (`v'` relative to the streaming velocity).
#[inline(always)]
fn kinetic_terms(
    cell: ShearCell,
    (x, v, w): (&Vector, &Vector, &Vector),
    (mass, radius): (f64, f64),
) -> GrainSums {
    let peculiar = v - cell.streaming_velocity(x.y);
    let inertia = 0.4 * mass * radius * radius;
    GrainSums {
        boundary_kinetic: mass * peculiar.y * peculiar.x,
        translation: 0.5 * mass * peculiar.norm_squared(),
        rotation: 0.5 * inertia * w.norm_squared(),
    }
}

/// The kinetic sums of the grains' `terms`, by the fixed chunks of [`GRAIN_CHUNK`] grains in
/// grain order and then over the chunks in order (the sums of [`Simulation::kinetic_energy`]).
pub(super) fn kinetic_sums(terms: &[GrainSums]) -> GrainSums {
    let mut total = GrainSums::default();
    for chunk in terms.chunks(GRAIN_CHUNK) {
        let mut sums = GrainSums::default();
        for term in chunk {
            sums.boundary_kinetic += term.boundary_kinetic;
            sums.translation += term.translation;
            sums.rotation += term.rotation;
        }
        total.boundary_kinetic += sums.boundary_kinetic;
        total.translation += sums.translation;
        total.rotation += sums.rotation;
    }
    total
}

/// Where the step packs the grains for the pair loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Packing {
    /// In the drift's own pass (nothing moves the grains between the drift and the pair loop).
    InTheDrift,
    /// In a pass of its own after the pressure control has strained the cell.
    AfterTheControl,
}

/// Grains per chunk of the parallel passes and sums over grains (fixed, so that the sums, per
/// chunk in grain order and then over chunks in order, do not depend on the number of threads;
/// one chunk, the serial order, up to this many grains).
pub(super) const GRAIN_CHUNK: usize = 512;

/// Whether a pass over `n` grains runs on the calling thread: at most one chunk, which one
/// thread does either way, so that the pool would add only its hand-off (a caller outside the
/// pool waits for a worker to take the chunk and finish it). The same arithmetic.
#[inline]
pub(super) fn on_the_caller(n: usize) -> bool {
    n <= GRAIN_CHUNK
}

/// The factors of one half kick of one grain, `(h / m, h / I)` with `I = 2 m R^2 / 5` (a solid
/// sphere), computed once for a pass that kicks the grain twice. Without `SPINS` (contacts that
/// exert no torque: [`TangentialModel::EXERTS_TORQUE`]) there is no angular factor, and
/// [`kick`] leaves the spin as it is: what a kick by the zero torque gives.
#[inline(always)]
fn kick_rates<const SPINS: bool>(mass: f64, radius: f64, h: f64) -> (f64, f64) {
    let angular = if SPINS {
        h / (0.4 * mass * radius * radius)
    } else {
        0.0
    };
    (h / mass, angular)
}

/// `(v + F h / m, w + T h / I)`: one half kick of one grain with its [`kick_rates`] (the spin
/// left as it is without `SPINS`).
#[inline(always)]
fn kick<const SPINS: bool>(
    (velocity, spin): (Vector, Vector),
    (force, torque): (Vector, Vector),
    (linear, angular): (f64, f64),
) -> (Vector, Vector) {
    let spin = if SPINS { spin + torque * angular } else { spin };
    (velocity + force * linear, spin)
}

/// Whether every component of `vectors` is finite: `0 x` is zero for a finite `x` and NaN for
/// an infinite or NaN one, and a sum with a NaN in it is NaN. One comparison instead of a branch
/// a component, in the passes that check every grain every step.
#[inline(always)]
pub(super) fn all_finite(vectors: &[&Vector]) -> bool {
    let mut zero = 0.0;
    for v in vectors {
        zero += (v.x * 0.0 + v.y * 0.0) + v.z * 0.0;
    }
    zero == 0.0
}

/// What the pass after the pair loop sums over the grains.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct GrainSums {
    /// `sum m v'_y v'_x` (the kinetic part of the boundary power over `-gammadot`).
    pub(super) boundary_kinetic: f64,
    /// Kinetic energy of translation relative to the streaming velocity.
    pub(super) translation: f64,
    /// Kinetic energy of rotation.
    pub(super) rotation: f64,
}

/// `sum over i < n of term(i)`, by fixed chunks in parallel, the chunks added in order.
pub(super) fn chunked_sum(n: usize, term: impl Fn(usize) -> f64 + Sync + Send) -> f64 {
    sum_of_chunks(n, &|chunk| chunk.map(&term).sum::<f64>())
}

/// [`chunked_sum`]'s parallel part, one call of `chunk_sum` a chunk: not generic, so that
/// it is compiled once.
fn sum_of_chunks(n: usize, chunk_sum: &(dyn Fn(std::ops::Range<usize>) -> f64 + Sync)) -> f64 {
    let chunk = |c: usize| chunk_sum(c * GRAIN_CHUNK..((c + 1) * GRAIN_CHUNK).min(n));
    let chunks = 0..n.div_ceil(GRAIN_CHUNK);
    let partial: Vec<f64> = if on_the_caller(n) {
        chunks.map(chunk).collect()
    } else {
        chunks.into_par_iter().map(chunk).collect()
    };
    partial.iter().sum()
}

/// The grain-wise constants of packing one grain for the pair loop after its drift.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tracking {
    dt: f64,
    /// Half the step.
    h: f64,
    /// Whether the contacts can exert torques, so that the spins are kicked.
    spins: bool,
    /// The grains below this index are the pair loop's first part's ([`Ownership::boundary`]):
    /// the passes give the thread of each part its own grains.
    owned: usize,
    /// Grains below this index are free, the rest wall grains.
    free: usize,
    cell: ShearCell,
    boundary: Boundary,
    /// The walls at the top wall's predicted full-step speed.
    predicted_walls: Option<Walls>,
}

impl Tracking {
    /// [`Simulation::track_and_pack`]'s pass over `grains`, packing into `packed`.
    fn run(
        &self,
        g: &Grains,
        packed: &mut Vec<PairGrain>,
        loads: (&[Vector], &[Vector]),
        displacements: &mut [Vector],
    ) -> f64 {
        if self.spins {
            self.pass::<true>(g, packed, loads, displacements)
        } else {
            self.pass::<false>(g, packed, loads, displacements)
        }
    }

    /// [`Tracking::run`] with the spins kicked or left as they are (`SPINS`).
    fn pass<const SPINS: bool>(
        &self,
        g: &Grains,
        packed: &mut Vec<PairGrain>,
        (force, torque): (&[Vector], &[Vector]),
        displacements: &mut [Vector],
    ) -> f64 {
        packed.resize(g.len(), PairGrain::default());
        let chunk = |(from, (packed, displacement)): (usize, (&mut [PairGrain], &mut [Vector]))| {
            let mut largest: f64 = 0.0;
            // The piece's grains of every array, zipped: no bounds check a grain.
            let to = from + packed.len();
            let states = g.position[from..to]
                .iter()
                .zip(&g.velocity[from..to])
                .zip(&g.angular_velocity[from..to]);
            let constants = g.mass[from..to].iter().zip(&g.radius[from..to]);
            let loads = force[from..to].iter().zip(&torque[from..to]);
            let outputs = packed.iter_mut().zip(displacement);
            for (k, (((((&x, &v), &w), (&mass, &radius)), (&f, &t)), (out, d))) in
                states.zip(constants).zip(loads).zip(outputs).enumerate()
            {
                let moved;
                (*out, moved) = self.pack::<SPINS>(
                    from + k,
                    (x, v, w),
                    (f, t),
                    (mass, radius, kick_rates::<SPINS>(mass, radius, self.h)),
                    d,
                );
                largest = largest.max(moved);
            }
            largest
        };
        // Each part's thread its own grains, as in the drift.
        let n = g.len();
        if on_the_caller(n) || !(1..n).contains(&self.owned) {
            chunk((0, (&mut packed[..], displacements)))
        } else {
            let (p, p2) = packed.split_at_mut(self.owned);
            let (d, d2) = displacements.split_at_mut(self.owned);
            let (first, second) =
                rayon::join(|| chunk((0, (p, d))), || chunk((self.owned, (p2, d2))));
            first.max(second)
        }
    }

    /// Grain `i` at `(position, velocity, spin)`: its displacement relative to the mean flow
    /// advanced by one step, and its packed state (the dashpots' predicted full-step
    /// velocities, a half kick with the old forces; wall grains at their wall's). `rates` are
    /// the grain's [`kick_rates`] at this tracking's `h`. Returns the packed grain and the new
    /// squared displacement.
    #[inline(always)]
    fn pack<const SPINS: bool>(
        &self,
        i: usize,
        (position, velocity, spin): (Vector, Vector, Vector),
        load: (Vector, Vector),
        (mass, radius, rates): (f64, f64, (f64, f64)),
        displacement: &mut Vector,
    ) -> (PairGrain, f64) {
        let flow = self.boundary.mean_flow(&self.cell, position.y);
        *displacement += (velocity - flow) * self.dt;
        let (mut rate_velocity, mut rate_spin) = kick::<SPINS>((velocity, spin), load, rates);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `all_finite` is `is_finite` of every component: each non-finite value in each place is
    /// caught, the largest finite values are not.
    #[test]
    fn all_finite_is_every_component_finite() {
        let big = Vector::new(f64::MAX, -f64::MAX, f64::MIN_POSITIVE);
        assert!(all_finite(&[&big, &Vector::new(0.0, -0.0, 1e-320)]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for k in 0..6 {
                let mut pair = [big, big];
                pair[k / 3][k % 3] = bad;
                assert!(!all_finite(&[&pair[0], &pair[1]]), "{bad} at {k}");
            }
        }
    }
}
