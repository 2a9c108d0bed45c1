//! The integrator's passes over the grains: half kick, drift and wrap; the neighbour
//! bookkeeping and the grains packed for the pair loop; gather and second half kick with the
//! kinetic sums.

use super::*;

impl Simulation {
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
            self.neighbors.tracked_mut(),
        )
    }

    /// What [`Self::track_and_pack`] needs to pack one grain.
    pub(super) fn tracking(&self) -> Tracking {
        let area = self.cell.length.x * self.cell.length.z;
        let h = 0.5 * self.dt;
        Tracking {
            dt: self.dt,
            h,
            spins: self.kernel.exerts_torque(),
            free: self.free(),
            cell: self.cell,
            boundary: self.boundary,
            predicted_walls: self.boundary.walls().map(|mut w| {
                w.top_velocity += h * w.top_acceleration(w.top_force, area);
                w
            }),
            wide: self.wide_registers,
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
            self.neighbors.tracked_mut(),
        )
    }

    /// Pack grain `i` again at its state, its wraps since the build as they now stand (after a
    /// rebuild forgot them), without tracking its displacement: the bits its packing in the
    /// drift would have had.
    pub(super) fn repack(&mut self, i: usize) {
        let tracking = self.tracking();
        let g = &self.grains;
        let state = (g.position[i], g.velocity[i], g.angular_velocity[i]);
        let load = (self.force[i], self.torque[i]);
        let (mass, radius) = (g.mass[i], g.radius[i]);
        let crossed = self.neighbors.crossings()[i];
        let mut untracked = Vector::zeros();
        self.pair_grains[i] = if tracking.spins {
            let rates = kick_rates::<true>(mass, radius, tracking.h);
            let constants = (mass, radius, rates);
            tracking
                .pack::<true>(i, state, load, constants, &mut untracked)
                .0
        } else {
            let rates = kick_rates::<false>(mass, radius, tracking.h);
            let constants = (mass, radius, rates);
            tracking
                .pack::<false>(i, state, load, constants, &mut untracked)
                .0
        };
        if crossed != NO_CROSSING {
            unwrap(&mut self.pair_grains[i], &self.cell, crossed);
        }
    }

    /// One pass over the grains after the pair loop: forces gathered from the scatter parts,
    /// the second half kick, the finiteness check; with the ledger on and without walls or
    /// global damping also the kinetic energy and the kinetic part of the boundary power (what
    /// [`Self::kinetic_energy`] and [`Self::boundary_power_now`] sum, by the same chunks in the
    /// same order).
    pub(super) fn gather_and_kick(&mut self) -> Result<Option<GrainSums>, SimError> {
        let kick = SecondKick {
            h: 0.5 * self.dt,
            spins: self.kernel.exerts_torque(),
            summing: self.ledger_on
                && self.boundary == Boundary::LeesEdwards
                && self.global_damping <= 0.0,
            cell: self.cell,
            steps: self.steps,
            wide: self.wide_registers,
        };
        let sums = kick.run(
            &mut self.scatter,
            &mut self.grains,
            (&mut self.force, &mut self.torque, &mut self.contact_counts),
        );
        self.sum_top_force();
        sums
    }
}

// The passes over the grains, apart from the simulation: each takes the constants it reads,
// and the arrays it writes, as arguments.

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
        tracked: (&mut [Vector], &mut [Crossings]),
    ) -> Result<Option<f64>, SimError> {
        if self.tracking.spins {
            self.pass::<true>(grains, packed, loads, tracked)
        } else {
            self.pass::<false>(grains, packed, loads, tracked)
        }
    }

    /// [`Drift::run`] with the spins kicked or left as they are (`SPINS`, decided once a pass).
    fn pass<const SPINS: bool>(
        &self,
        grains: &mut Grains,
        packed: &mut Vec<PairGrain>,
        (force, torque): (&[Vector], &[Vector]),
        (displacements, crossings): (&mut [Vector], &mut [Crossings]),
    ) -> Result<Option<f64>, SimError> {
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
        let chunk = |chunk: DriftChunk| {
            let work = DriftWork::<SPINS> {
                drift: self,
                constants: (mass, radius),
                loads: (force, torque),
                chunk,
            };
            super::wide::run(self.tracking.wide, work)
        };
        // Per chunk: the first grain out of the gap, the first with a non-finite position, the
        // largest squared displacement.
        let flags: Vec<(Option<usize>, Option<usize>, f64)> = if on_the_caller(n) {
            let grains = (
                (&mut position[..], &mut velocity[..]),
                &mut angular_velocity[..],
            );
            let tracked = ((grains, &mut packed[..]), &mut displacements[..]);
            vec![chunk((0, (tracked, &mut crossings[..])))]
        } else {
            position
                .par_chunks_mut(GRAIN_CHUNK)
                .zip(velocity.par_chunks_mut(GRAIN_CHUNK))
                .zip(angular_velocity.par_chunks_mut(GRAIN_CHUNK))
                .zip(packed.par_chunks_mut(GRAIN_CHUNK))
                .zip(displacements.par_chunks_mut(GRAIN_CHUNK))
                .zip(crossings.par_chunks_mut(GRAIN_CHUNK))
                .enumerate()
                .map(chunk)
                .collect()
        };
        self.outcome(&flags, position)
    }

    /// One chunk of [`Drift::pass`]: per chunk, the first grain out of the gap, the first with a
    /// non-finite position, the largest squared displacement. Always inlined, so that each build
    /// of the pass ([`super::wide`]) compiles it whole.
    #[inline(always)]
    fn chunk<const SPINS: bool>(
        &self,
        (mass, radius): (&[f64], &[f64]),
        (force, torque): (&[Vector], &[Vector]),
        (c, (((((position, velocity), spin), packed), displacement), crossed)): DriftChunk,
    ) -> (Option<usize>, Option<usize>, f64) {
        let (dt, free, cell, walls, track) =
            (self.dt, self.free, self.cell, self.walls, self.track);
        let tracking = &self.tracking;
        // The tracking's half step (`dt / 2`), so that the kick's factors are the packing's too.
        let h = tracking.h;
        let ceiling = walls.map(|w| w.top_surface + w.bottom_surface.max(1.0));
        let (mut left, mut broken, mut largest) = (None, None, 0.0_f64);
        // The chunk's grains of every array, zipped: no bounds check a grain.
        let from = c * GRAIN_CHUNK;
        let to = from + position.len();
        let constants = mass[from..to]
            .iter()
            .zip(&radius[from..to])
            .zip(&force[from..to])
            .zip(&torque[from..to]);
        let grains = position.iter_mut().zip(velocity).zip(spin);
        let outputs = packed
            .iter_mut()
            .zip(displacement.iter_mut())
            .zip(crossed.iter_mut());
        for (k, ((((p, v), w), (((&mass, &radius), &force), &torque)), ((out, d), crossed))) in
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
            let wrapped = cell.wrap(p, v);
            if wrapped != NO_CROSSING {
                for (count, more) in crossed.iter_mut().zip(wrapped) {
                    *count += more;
                }
            }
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
                if *crossed != NO_CROSSING {
                    unwrap(out, &cell, *crossed);
                }
                largest = largest.max(moved);
            }
        }
        (left, broken, largest)
    }

    /// The pass's outcome from its chunks' flags: the first grain out of the gap, the first
    /// with a non-finite position, else the largest squared displacement when it tracked.
    fn outcome(
        &self,
        flags: &[(Option<usize>, Option<usize>, f64)],
        position: &[Vector],
    ) -> Result<Option<f64>, SimError> {
        if let (Some(i), Some(walls)) = (flags.iter().find_map(|f| f.0), self.walls) {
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
        Ok(self
            .track
            .then(|| flags.iter().map(|f| f.2).fold(0.0, f64::max)))
    }
}

/// One chunk of [`Drift::pass`] as [`super::wide::Work`]: the pass, the grains' masses and
/// radii, their forces and torques, and the chunk.
struct DriftWork<'a, 'c, const SPINS: bool> {
    drift: &'a Drift,
    constants: (&'a [f64], &'a [f64]),
    loads: (&'a [Vector], &'a [Vector]),
    chunk: DriftChunk<'c>,
}

impl<const SPINS: bool> super::wide::Work for DriftWork<'_, '_, SPINS> {
    type Output = (Option<usize>, Option<usize>, f64);
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.drift
            .chunk::<SPINS>(self.constants, self.loads, self.chunk)
    }
}

/// One chunk of [`Drift::pass`]: its number, and its grains' positions, velocities, spins,
/// packed grains, displacements and wraps since the build.
type DriftChunk<'a> = (
    usize,
    (
        (
            (
                ((&'a mut [Vector], &'a mut [Vector]), &'a mut [Vector]),
                &'a mut [PairGrain],
            ),
            &'a mut [Vector],
        ),
        &'a mut [Crossings],
    ),
);

/// The constants of [`Simulation::gather_and_kick`]'s pass.
struct SecondKick {
    /// Half the step.
    h: f64,
    /// Whether the contacts can exert torques, so that the spins are kicked.
    spins: bool,
    /// Whether the pass sums the kinetic energy and the boundary power's kinetic part.
    summing: bool,
    cell: ShearCell,
    /// Steps taken (for the errors).
    steps: u64,
    /// Whether it runs in its wide build where the CPU has it ([`super::wide`]).
    wide: bool,
}

impl SecondKick {
    /// The pass: the loads gathered from `parts` into `(force, torque, count)` (the parts left
    /// zero), the grains kicked.
    fn run(
        &self,
        parts: &mut [ScatterPart; SCATTER_PARTS],
        grains: &mut Grains,
        loads: (&mut [Vector], &mut [Vector], &mut [u32]),
    ) -> Result<Option<GrainSums>, SimError> {
        if self.spins {
            self.pass::<true>(parts, grains, loads)
        } else {
            self.pass::<false>(parts, grains, loads)
        }
    }

    /// [`SecondKick::run`] with the spins kicked or left as they are (`SPINS`).
    fn pass<const SPINS: bool>(
        &self,
        parts: &mut [ScatterPart; SCATTER_PARTS],
        grains: &mut Grains,
        (force, torque, counts): (&mut [Vector], &mut [Vector], &mut [u32]),
    ) -> Result<Option<GrainSums>, SimError> {
        let Grains {
            position,
            velocity,
            angular_velocity,
            radius,
            mass,
            ..
        } = grains;
        let (position, radius, mass) = (&*position, &*radius, &*mass);
        let grain_count = force.len();
        let [first, second] = parts;
        let chunk = |chunk: KickChunk| {
            let work = KickWork::<SPINS> {
                kick: self,
                grains: (position, mass, radius),
                chunk,
            };
            super::wide::run(self.wide, work)
        };
        let chunks: Vec<(Option<usize>, GrainSums)> = if on_the_caller(grain_count) {
            let loads = ((&mut force[..], &mut torque[..]), &mut counts[..]);
            let grains = ((loads, &mut velocity[..]), &mut angular_velocity[..]);
            vec![chunk((
                0,
                (grains, (&mut first.load[..], &mut second.load[..])),
            ))]
        } else {
            let parts = first
                .load
                .par_chunks_mut(GRAIN_CHUNK)
                .zip(second.load.par_chunks_mut(GRAIN_CHUNK));
            force
                .par_chunks_mut(GRAIN_CHUNK)
                .zip(torque.par_chunks_mut(GRAIN_CHUNK))
                .zip(counts.par_chunks_mut(GRAIN_CHUNK))
                .zip(velocity.par_chunks_mut(GRAIN_CHUNK))
                .zip(angular_velocity.par_chunks_mut(GRAIN_CHUNK))
                .zip(parts)
                .enumerate()
                .map(chunk)
                .collect()
        };
        (first.zeroed, second.zeroed) = (true, true);
        self.outcome(&chunks)
    }

    /// One chunk of [`SecondKick::pass`]: its first grain with a non-finite velocity or spin,
    /// and its sums. Always inlined, so that each build of the pass ([`super::wide`]) compiles it
    /// whole.
    #[inline(always)]
    fn chunk<const SPINS: bool>(
        &self,
        (position, mass, radius): (&[Vector], &[f64], &[f64]),
        (c, (((((force, torque), count), velocity), spin), (first, second))): KickChunk,
    ) -> (Option<usize>, GrainSums) {
        let (h, summing, cell) = (self.h, self.summing, self.cell);
        let mut broken = None;
        let mut sums = GrainSums::default();
        // The chunk's grains of every array, zipped: no bounds check a grain.
        let from = c * GRAIN_CHUNK;
        let to = from + force.len();
        let loads = force.iter_mut().zip(torque).zip(count);
        let grains = velocity.iter_mut().zip(spin);
        let constants = position[from..to]
            .iter()
            .zip(&mass[from..to])
            .zip(&radius[from..to]);
        let gathered = first.iter_mut().zip(second);
        for (k, (((((f, t), n), (v, w)), ((x, &mass), &radius)), (a, b))) in
            loads.zip(grains).zip(constants).zip(gathered).enumerate()
        {
            // The parts added in order, and left zero for the next pair loop.
            (*f, *t, *n) = take_loads(a, b);
            let rates = kick_rates::<SPINS>(mass, radius, h);
            (*v, *w) = kick::<SPINS>((*v, *w), (*f, *t), rates);
            if broken.is_none() && !all_finite(&[v, w]) {
                broken = Some(from + k);
            }
            if summing {
                let peculiar = *v - cell.streaming_velocity(x.y);
                sums.boundary_kinetic += mass * peculiar.y * peculiar.x;
                sums.translation += 0.5 * mass * peculiar.norm_squared();
                let inertia = 0.4 * mass * radius * radius;
                sums.rotation += 0.5 * inertia * w.norm_squared();
            }
        }
        (broken, sums)
    }

    /// The pass's outcome from its chunks: the first grain with a non-finite velocity or spin,
    /// else the chunks' sums added in order when it summed.
    fn outcome(
        &self,
        chunks: &[(Option<usize>, GrainSums)],
    ) -> Result<Option<GrainSums>, SimError> {
        if let Some(i) = chunks.iter().find_map(|c| c.0) {
            return Err(SimError::NonFinite {
                what: "velocity",
                grain: i,
                step: self.steps as usize,
            });
        }
        Ok(self.summing.then(|| {
            let mut total = GrainSums::default();
            for (_, chunk) in chunks {
                total.boundary_kinetic += chunk.boundary_kinetic;
                total.translation += chunk.translation;
                total.rotation += chunk.rotation;
            }
            total
        }))
    }
}

/// One chunk of [`SecondKick::pass`] as [`super::wide::Work`]: the pass, the grains'
/// positions, masses and radii, and the chunk.
struct KickWork<'a, 'c, const SPINS: bool> {
    kick: &'a SecondKick,
    grains: (&'a [Vector], &'a [f64], &'a [f64]),
    chunk: KickChunk<'c>,
}

impl<const SPINS: bool> super::wide::Work for KickWork<'_, '_, SPINS> {
    type Output = (Option<usize>, GrainSums);
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.kick.chunk::<SPINS>(self.grains, self.chunk)
    }
}

/// One chunk of [`SecondKick::pass`]: its number, and its grains' forces, torques, contact
/// counts, velocities, spins and the two scatter parts' loads.
type KickChunk<'a> = (
    usize,
    (
        (
            (
                ((&'a mut [Vector], &'a mut [Vector]), &'a mut [u32]),
                &'a mut [Vector],
            ),
            &'a mut [Vector],
        ),
        (&'a mut [GrainLoad], &'a mut [GrainLoad]),
    ),
);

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

/// `sum over i < n of term(i)`, by fixed chunks in parallel, the chunks added in order (a sum of
/// numbers, or of tensors: the contact stress by grains).
pub(super) fn chunked_sum<S>(n: usize, term: impl Fn(usize) -> S + Sync + Send) -> S
where
    S: Send + std::iter::Sum<S> + for<'a> std::iter::Sum<&'a S>,
{
    sum_of_chunks(n, &|chunk| chunk.map(&term).sum::<S>())
}

/// [`chunked_sum`]'s parallel part, one call of `chunk_sum` a chunk: generic only over what it
/// sums, so that it is compiled once for each.
fn sum_of_chunks<S>(n: usize, chunk_sum: &(dyn Fn(std::ops::Range<usize>) -> S + Sync)) -> S
where
    S: Send + for<'a> std::iter::Sum<&'a S>,
{
    let chunk = |c: usize| chunk_sum(c * GRAIN_CHUNK..((c + 1) * GRAIN_CHUNK).min(n));
    let chunks = 0..n.div_ceil(GRAIN_CHUNK);
    let partial: Vec<S> = if on_the_caller(n) {
        chunks.map(chunk).collect()
    } else {
        chunks.into_par_iter().map(chunk).collect()
    };
    partial.iter().sum()
}

/// One chunk of [`Tracking::pass`] as [`super::wide::Work`]: the pass, the grains, their forces
/// and torques, their wraps since the build, and the chunk.
struct TrackWork<'a, 'c, const SPINS: bool> {
    tracking: &'a Tracking,
    grains: &'a Grains,
    loads: (&'a [Vector], &'a [Vector]),
    crossings: &'a [Crossings],
    chunk: (usize, (&'c mut [PairGrain], &'c mut [Vector])),
}

impl<const SPINS: bool> super::wide::Work for TrackWork<'_, '_, SPINS> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        self.tracking
            .chunk::<SPINS>(self.grains, self.loads, self.crossings, self.chunk)
    }
}

/// The grain-wise constants of packing one grain for the pair loop after its drift.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tracking {
    dt: f64,
    /// Half the step.
    h: f64,
    /// Whether the contacts can exert torques, so that the spins are kicked.
    spins: bool,
    /// Grains below this index are free, the rest wall grains.
    free: usize,
    cell: ShearCell,
    boundary: Boundary,
    /// The walls at the top wall's predicted full-step speed.
    predicted_walls: Option<Walls>,
    /// Whether its passes (and the drift's) run in their wide build where the CPU has it
    /// ([`super::wide`]).
    wide: bool,
}

impl Tracking {
    /// [`Simulation::track_and_pack`]'s pass over `grains`, packing into `packed`.
    fn run(
        &self,
        g: &Grains,
        packed: &mut Vec<PairGrain>,
        loads: (&[Vector], &[Vector]),
        tracked: (&mut [Vector], &mut [Crossings]),
    ) -> f64 {
        if self.spins {
            self.pass::<true>(g, packed, loads, tracked)
        } else {
            self.pass::<false>(g, packed, loads, tracked)
        }
    }

    /// [`Tracking::run`] with the spins kicked or left as they are (`SPINS`).
    fn pass<const SPINS: bool>(
        &self,
        g: &Grains,
        packed: &mut Vec<PairGrain>,
        (force, torque): (&[Vector], &[Vector]),
        (displacements, crossings): (&mut [Vector], &mut [Crossings]),
    ) -> f64 {
        packed.resize(g.len(), PairGrain::default());
        let crossings = &*crossings;
        let chunk = |chunk: (usize, (&mut [PairGrain], &mut [Vector]))| {
            let work = TrackWork::<SPINS> {
                tracking: self,
                grains: g,
                loads: (force, torque),
                crossings,
                chunk,
            };
            super::wide::run(self.wide, work)
        };
        if on_the_caller(g.len()) {
            chunk((0, (&mut packed[..], displacements)))
        } else {
            packed
                .par_chunks_mut(GRAIN_CHUNK)
                .zip(displacements.par_chunks_mut(GRAIN_CHUNK))
                .enumerate()
                .map(chunk)
                .reduce(|| 0.0, f64::max)
        }
    }

    /// One chunk of [`Tracking::pass`]: its largest squared displacement. Always inlined, so
    /// that each build of the pass ([`super::wide`]) compiles it whole.
    #[inline(always)]
    fn chunk<const SPINS: bool>(
        &self,
        g: &Grains,
        (force, torque): (&[Vector], &[Vector]),
        crossings: &[Crossings],
        (c, (packed, displacement)): (usize, (&mut [PairGrain], &mut [Vector])),
    ) -> f64 {
        let mut largest: f64 = 0.0;
        // The chunk's grains of every array, zipped: no bounds check a grain.
        let from = c * GRAIN_CHUNK;
        let to = from + packed.len();
        let states = g.position[from..to]
            .iter()
            .zip(&g.velocity[from..to])
            .zip(&g.angular_velocity[from..to]);
        let constants = g.mass[from..to].iter().zip(&g.radius[from..to]);
        let loads = force[from..to].iter().zip(&torque[from..to]);
        let outputs = packed
            .iter_mut()
            .zip(displacement)
            .zip(&crossings[from..to]);
        for (k, (((((&x, &v), &w), (&mass, &radius)), (&f, &t)), ((out, d), &crossed))) in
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
            if crossed != NO_CROSSING {
                unwrap(out, &self.cell, crossed);
            }
            largest = largest.max(moved);
        }
        largest
    }

    /// Grain `i` at `(position, velocity, spin)`: its displacement relative to the mean flow
    /// advanced by one step, and its packed state (the dashpots' predicted full-step
    /// velocities, a half kick with the old forces; wall grains at their wall's), to be moved by
    /// its wraps since the build ([`unwrap`]). `rates` are the grain's [`kick_rates`] at this
    /// tracking's `h`. Returns the packed grain and the new squared displacement.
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

/// A packed grain moved back by its wraps since the build (`crossed`): where, and as fast as, it
/// would be had they not happened (a wrap across y also took the image velocity off its x
/// velocity).
#[inline(never)]
pub(super) fn unwrap(grain: &mut PairGrain, cell: &ShearCell, crossed: Crossings) {
    let (shift, velocity) = cell.translation(crossed);
    grain.position += shift;
    grain.rate_velocity.x += velocity;
    grain.step_velocity.x += velocity;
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
