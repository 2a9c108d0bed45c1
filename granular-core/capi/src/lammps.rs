//! The native entry for LAMMPS (the Rust side of `granular_lammps_compute`): one call a force
//! pass on LAMMPS's own arrays. It walks the half neighbour list as `gran/hertz/history` does
//! (the pair in contact when `rsq < (R_i + R_j)^2`, a pair apart has its history and touch flag
//! cleared), evaluates each contact in overlap with the law where its history lives, and adds
//! forces and torques in place, in list order: each contact gets the bits
//! `granular_contact_evaluate` gives it alone.
//!
//! Validation is a pass over the atoms before anything is written (every position, velocity
//! and angular velocity finite, radii positive, masses positive or frozen) and a pass over the
//! forces and torques after (a history or a state out of f64's range shows there, named by the
//! atom). In between, a contact costs one test of its admissibility (coincident centres, an
//! overlap beyond [`granular_core::MAX_OVERLAP_FRACTION`], two frozen grains), refused by name.
//! Without the ledger no ledger channel is computed or summed.

use crate::{GRANULAR_INVALID_STATE, HISTORY_DOUBLES, Ledger, all_finite, check_dt};
use granular_core::lanes::{lane, sliding_power_lanes};
use granular_core::{
    Body, BodyLanes, ContactForces, ContactKinematics, ContactLaw, ContactLedger, HistorySpring,
    KinematicsLanes, LANES, Lane, LaneVector, LedgerLanes, NormalModel, PairConstants,
    ParameterError, SpringHistory, TangentialModel, Vector, Viscoelastic, sliding_power,
};

/// LAMMPS's per-atom arrays for `nall` atoms, the `nlocal` owned ones first.
pub struct Atoms<'a> {
    /// Owned atoms.
    pub nlocal: usize,
    /// Positions.
    pub x: &'a [[f64; 3]],
    /// Velocities.
    pub v: &'a [[f64; 3]],
    /// Angular velocities.
    pub omega: &'a [[f64; 3]],
    /// Radii.
    pub radius: &'a [f64],
    /// Masses (`rmass`).
    pub rmass: &'a [f64],
    /// `mask[k] & freeze_bit != 0`: atom k is frozen (infinite mass). Empty: none is.
    pub mask: &'a [i32],
    /// The frozen group's bit.
    pub freeze_bit: i32,
    /// Forces, added to.
    pub f: &'a mut [[f64; 3]],
    /// Torques, added to.
    pub torque: &'a mut [[f64; 3]],
}

/// One row of the half neighbour list: atom `i`'s neighbours, their touch flags and histories.
pub struct Row<'a> {
    /// The owned atom.
    pub i: usize,
    /// Neighbour indices, LAMMPS's special bits still set (masked with the list's mask).
    pub neighbours: &'a [i32],
    /// 1 while the pair is in contact (`fix neigh/history`'s `firstflag`).
    pub touch: &'a mut [i32],
    /// The pairs' histories (`firstvalue`): the spring `xi` and its force scale.
    pub history: &'a mut [[f64; HISTORY_DOUBLES]],
}

/// What a call adds up, each pair across ranks counted half where `newton off` computes it on
/// both ranks: the ledger's energies of this step and the stored elastic energy (booked only),
/// and the virial `sum del_a F_b` as LAMMPS's `ev_tally_xyz` orders it (xx, yy, zz, xy, xz, yz;
/// only when asked).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GranularSums {
    /// Normal dashpot losses over the step.
    pub normal_viscous: f64,
    /// Tangential dashpot losses over the step.
    pub tangential_viscous: f64,
    /// Coulomb sliding losses.
    pub coulomb_sliding: f64,
    /// Spring energy removed by keeping the spring in the tangent plane.
    pub history_projection: f64,
    /// Spring energy of the contacts that opened.
    pub history_discarded: f64,
    /// Work of the Hertz scaling of the held springs (a source).
    pub stiffness_change: f64,
    /// Elastic energy stored in the contacts after the step.
    pub elastic: f64,
    /// Eq. 8's sliding energy over the step: `-F_t . v_t dt` of the contacts at the Coulomb
    /// limit ([`granular_core::sliding_power`]), part of the losses above, not added to them.
    pub sliding: f64,
    /// Contacts in overlap evaluated (with or without the ledger), each with its pair weight:
    /// summed over ranks, the contact count `N_c` (the coordination is `2 N_c / N`).
    pub contacts: f64,
    /// Virial of the contact forces.
    pub virial: [f64; 6],
}

impl GranularSums {
    /// A contact's channels over a step `dt`, counted with `weight`, with the Eq. 8 sliding
    /// power `sliding` of its forces.
    #[inline(always)]
    fn book(&mut self, l: &ContactLedger, sliding: f64, weight: f64, dt: f64) {
        self.sliding += weight * sliding * dt;
        self.normal_viscous += weight * l.normal_viscous_power * dt;
        self.tangential_viscous += weight * l.tangential_viscous_power * dt;
        self.coulomb_sliding += weight * l.coulomb_sliding;
        self.history_projection += weight * l.history_projection;
        self.stiffness_change += weight * l.stiffness_change;
        self.elastic += weight * (l.normal_elastic + l.tangential_elastic);
    }

    fn all_finite(&self) -> bool {
        all_finite(
            [
                self.normal_viscous,
                self.tangential_viscous,
                self.coulomb_sliding,
                self.history_projection,
                self.history_discarded,
                self.stiffness_change,
                self.elastic,
                self.sliding,
                self.contacts,
            ]
            .into_iter()
            .chain(self.virial),
        )
    }
}

/// How a call runs: the step (0 for a pass in which no time passes), `newton_pair`, the
/// ledger, whether the virial is summed.
#[derive(Debug, Clone, Copy)]
pub struct Pass {
    /// Time step, or 0 (LAMMPS's setup pass: the held springs give their forces unadvanced).
    pub dt: f64,
    /// LAMMPS's `newton_pair`: a ghost neighbour receives its reaction.
    pub newton_pair: bool,
    /// Whether the ledger is booked.
    pub ledger: Ledger,
    /// Whether the virial is summed.
    pub virial: bool,
    /// The mask of a neighbour index (LAMMPS's `NEIGHMASK`).
    pub neighmask: i32,
}

impl Atoms<'_> {
    /// The atoms' count, every array checked to hold it.
    fn count(&self) -> Result<usize, (i32, String)> {
        let nall = self.x.len();
        let lengths = [
            self.v.len(),
            self.omega.len(),
            self.radius.len(),
            self.rmass.len(),
            self.f.len(),
            self.torque.len(),
        ];
        if lengths.iter().any(|&n| n != nall)
            || !(self.mask.is_empty() || self.mask.len() == nall)
            || self.nlocal > nall
        {
            return Err((
                GRANULAR_INVALID_STATE,
                format!(
                    "atom arrays of {nall} positions, {lengths:?} (velocities, angular velocities, \
                     radii, masses, forces, torques) and {} masks for {} owned atoms: one length \
                     for all, at least the owned atoms",
                    self.mask.len(),
                    self.nlocal
                ),
            ));
        }
        Ok(nall)
    }

    fn frozen(&self, k: usize) -> bool {
        !self.mask.is_empty() && self.mask[k] & self.freeze_bit != 0
    }

    /// Whether atom `k` is one the law can take: branch-free over its eleven values.
    #[inline(always)]
    fn sound(&self, k: usize) -> bool {
        let kinematics = self.x[k].iter().chain(&self.v[k]).chain(&self.omega[k]);
        let r = self.radius[k];
        all_finite(kinematics.copied())
            & (r.is_finite() & (r > 0.0))
            & (self.frozen(k) | (self.rmass[k] > 0.0))
    }

    /// Refuse the first atom that is not [`Atoms::sound`], by its index and value.
    fn check(&self) -> Result<(), (i32, String)> {
        let nall = self.count()?;
        if (0..nall).fold(true, |all, k| all & self.sound(k)) {
            return Ok(());
        }
        let k = (0..nall).find(|&k| !self.sound(k)).unwrap_or_default();
        let r = self.radius[k];
        let what = if !(r.is_finite() && r > 0.0) {
            format!("radius {r} must be positive")
        } else if !(self.frozen(k) || self.rmass[k] > 0.0) {
            format!("mass {} must be positive", self.rmass[k])
        } else {
            format!(
                "position {:?}, velocity {:?}, angular velocity {:?}: each must be finite",
                self.x[k], self.v[k], self.omega[k]
            )
        };
        Err((
            GRANULAR_INVALID_STATE,
            format!("atom {k} (local index; {} owned): {what}", self.nlocal),
        ))
    }

    #[inline(always)]
    fn body(&self, k: usize) -> Body {
        Body {
            position: Vector::from(self.x[k]),
            velocity: Vector::from(self.v[k]),
            angular_velocity: Vector::from(self.omega[k]),
            radius: self.radius[k],
            mass: if self.frozen(k) {
                f64::INFINITY
            } else {
                self.rmass[k]
            },
        }
    }

    /// The bodies of atoms `k[l]`, lane by lane, gathered straight from the arrays.
    #[inline(always)]
    fn lanes(&self, k: &[usize; LANES]) -> BodyLanes {
        let vector = |field: &[[f64; 3]]| LaneVector {
            x: gather(k, |k| field[k][0]),
            y: gather(k, |k| field[k][1]),
            z: gather(k, |k| field[k][2]),
        };
        BodyLanes {
            position: vector(self.x),
            velocity: vector(self.v),
            angular_velocity: vector(self.omega),
            radius: gather(k, |k| self.radius[k]),
            mass: gather(k, |k| {
                if self.frozen(k) {
                    f64::INFINITY
                } else {
                    self.rmass[k]
                }
            }),
        }
    }

    /// Refuse the first atom whose force or torque is not finite after the contacts.
    fn check_forces(&self) -> Result<(), (i32, String)> {
        let finite = |k: usize| all_finite(self.f[k].iter().chain(&self.torque[k]).copied());
        if (0..self.x.len()).fold(true, |all, k| all & finite(k)) {
            return Ok(());
        }
        let k = (0..self.x.len()).find(|&k| !finite(k)).unwrap_or_default();
        Err((
            GRANULAR_INVALID_STATE,
            format!(
                "atom {k} (local index): force {:?}, torque {:?} after its contacts are not \
                 finite: a contact history or the state is out of f64's range",
                self.f[k], self.torque[k]
            ),
        ))
    }
}

/// `value(k[l])` in lane `l` (a plain loop: `array::map` of a struct was measured not inlined).
#[inline(always)]
fn gather(k: &[usize; LANES], value: impl Fn(usize) -> f64) -> Lane {
    let mut lanes = [0.0; LANES];
    for (lane, &k) in lanes.iter_mut().zip(k) {
        *lane = value(k);
    }
    Lane::from_array(lanes)
}

/// The first contact refused in the pass.
struct Refusal(Option<(usize, usize, String)>);

impl Refusal {
    #[cold]
    fn note(&mut self, i: usize, j: usize, error: ParameterError) {
        if self.0.is_none() {
            self.0 = Some((i, j, error.to_string()));
        }
    }
}

/// One force pass over `rows` (see the module). On a refused atom nothing is written; on a
/// refused contact it adds nothing and keeps its history, the others are evaluated, and the
/// error names the first; a non-finite force or sum is refused after the pass, naming the atom.
pub fn compute<'r, N: NormalModel>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    rows: impl Iterator<Item = Result<Row<'r>, (i32, String)>>,
    pass: &Pass,
) -> Result<GranularSums, (i32, String)> {
    check_dt(pass.dt)?;
    atoms.check()?;
    let mut sums = GranularSums::default();
    let mut refusal = Refusal(None);
    let booked = pass.ledger == Ledger::Booked;
    match (booked, pass.virial) {
        (false, false) => {
            walk_in_build::<N, false, false>(law, atoms, rows, pass, &mut sums, &mut refusal)
        }
        (false, true) => {
            walk_in_build::<N, false, true>(law, atoms, rows, pass, &mut sums, &mut refusal)
        }
        (true, false) => {
            walk_in_build::<N, true, false>(law, atoms, rows, pass, &mut sums, &mut refusal)
        }
        (true, true) => {
            walk_in_build::<N, true, true>(law, atoms, rows, pass, &mut sums, &mut refusal)
        }
    }?;
    atoms.check_forces()?;
    if !sums.all_finite() {
        return Err((
            GRANULAR_INVALID_STATE,
            format!("the pass's sums {sums:?} are not finite: a contact history is out of range"),
        ));
    }
    match refusal.0 {
        None => Ok(sums),
        Some((i, j, message)) => Err((
            GRANULAR_INVALID_STATE,
            format!("contact of atoms {i} and {j} (local indices): {message}"),
        )),
    }
}

/// Whether the pass runs in its wide build: on x86-64 CPUs with AVX2 and FMA (x86-64-v3),
/// unless `GRANULAR_PORTABLE` is set to anything but `0` (detected once a process). Both builds
/// are the same source and the same IEEE arithmetic in the same order (Rust fuses no multiply
/// and add it was not asked to), so they give the same bits.
fn wide_build() -> bool {
    static WIDE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *WIDE.get_or_init(|| {
        let portable = std::env::var("GRANULAR_PORTABLE").is_ok_and(|v| v != "0");
        #[cfg(target_arch = "x86_64")]
        let detected = std::is_x86_feature_detected!("avx")
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
            && std::is_x86_feature_detected!("popcnt");
        #[cfg(not(target_arch = "x86_64"))]
        let detected = false;
        !portable && detected
    })
}

/// [`walk`] in the wide build where [`wide_build`] holds, else in the portable one.
#[inline(always)]
fn walk_in_build<'r, N: NormalModel, const BOOKED: bool, const VIRIAL: bool>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    rows: impl Iterator<Item = Result<Row<'r>, (i32, String)>>,
    pass: &Pass,
    sums: &mut GranularSums,
    refusal: &mut Refusal,
) -> Result<(), (i32, String)> {
    #[cfg(target_arch = "x86_64")]
    if wide_build() {
        // SAFETY: `wide_build` found every feature `walk_wide` is compiled for on this CPU; the
        // function itself is safe Rust.
        #[allow(unsafe_code)]
        return unsafe { walk_wide::<N, BOOKED, VIRIAL>(law, atoms, rows, pass, sums, refusal) };
    }
    walk::<N, BOOKED, VIRIAL>(law, atoms, rows, pass, sums, refusal)
}

/// [`walk`] compiled for the features [`wide_build`] checks.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
fn walk_wide<'r, N: NormalModel, const BOOKED: bool, const VIRIAL: bool>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    rows: impl Iterator<Item = Result<Row<'r>, (i32, String)>>,
    pass: &Pass,
    sums: &mut GranularSums,
    refusal: &mut Refusal,
) -> Result<(), (i32, String)> {
    walk::<N, BOOKED, VIRIAL>(law, atoms, rows, pass, sums, refusal)
}

/// The pass, compiled once for each ledger and virial choice. A law with a lane kernel gathers
/// the contacts in overlap into groups of [`LANES`] and evaluates each group at once
/// ([`ContactLaw::evaluate_lanes`] booked, [`ContactLaw::forces_lanes`] not; every lane the
/// scalar law's bits); a group is
/// scattered in the order its contacts were found, so every force sum keeps the list's order.
#[inline(always)]
fn walk<'r, N: NormalModel, const BOOKED: bool, const VIRIAL: bool>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    rows: impl Iterator<Item = Result<Row<'r>, (i32, String)>>,
    pass: &Pass,
    sums: &mut GranularSums,
    refusal: &mut Refusal,
) -> Result<(), (i32, String)> {
    let nall = atoms.x.len();
    let nlocal = atoms.nlocal;
    let lanes = if BOOKED {
        ContactLaw::<N, Viscoelastic, HistorySpring>::BOOKED_LANE_KERNEL
    } else {
        ContactLaw::<N, Viscoelastic, HistorySpring>::LANE_KERNEL
    };
    let mut group: [Option<Pending<'r>>; LANES] = core::array::from_fn(|_| None);
    let mut filled = 0;
    for row in rows {
        let Row {
            i,
            neighbours,
            touch,
            history,
        } = row?;
        if i >= nlocal || touch.len() != neighbours.len() || history.len() != neighbours.len() {
            return Err((
                GRANULAR_INVALID_STATE,
                format!(
                    "neighbour row of atom {i} ({nlocal} owned): {} neighbours, {} touch flags, \
                     {} histories",
                    neighbours.len(),
                    touch.len(),
                    history.len()
                ),
            ));
        }
        let xi = atoms.x[i];
        let ri = atoms.radius[i];
        let frozen_i = atoms.frozen(i);
        for ((&entry, touched), slot) in neighbours.iter().zip(touch).zip(history) {
            let j = (entry & pass.neighmask) as usize;
            if j >= nall {
                return Err((
                    GRANULAR_INVALID_STATE,
                    format!("neighbour {j} of atom {i} is not one of the {nall} atoms"),
                ));
            }
            let xj = atoms.x[j];
            let del = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
            let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
            let radsum = ri + atoms.radius[j];
            // A pair across ranks with newton off is computed on both: half of it on each.
            let weight = if pass.newton_pair || j < nlocal {
                1.0
            } else {
                0.5
            };
            if rsq >= radsum * radsum {
                if BOOKED && *touched != 0 {
                    sums.history_discarded += weight * law.release(&spring(slot));
                }
                *touched = 0;
                *slot = [0.0; HISTORY_DOUBLES];
                continue;
            }
            *touched = 1;
            let contact = Pending {
                i,
                j,
                del,
                weight,
                slot,
            };
            if frozen_i & atoms.frozen(j) {
                // The contacts found before it first, so that the first refusal is noted first.
                in_lanes::<N, BOOKED, VIRIAL>(law, atoms, &mut group, filled, pass, sums, refusal);
                filled = 0;
                refusal.note(i, j, ParameterError::BothFixed);
            } else if lanes {
                group[filled] = Some(contact);
                filled += 1;
                if filled == LANES {
                    in_lanes::<N, BOOKED, VIRIAL>(
                        law, atoms, &mut group, filled, pass, sums, refusal,
                    );
                    filled = 0;
                }
            } else {
                alone::<N, BOOKED, VIRIAL>(law, atoms, contact, pass, sums, refusal);
            }
        }
    }
    in_lanes::<N, BOOKED, VIRIAL>(law, atoms, &mut group, filled, pass, sums, refusal);
    Ok(())
}

/// A contact in overlap on its way to the law: its atoms, `x_i - x_j`, its weight, its slot.
struct Pending<'r> {
    i: usize,
    j: usize,
    del: [f64; 3],
    weight: f64,
    slot: &'r mut [f64; HISTORY_DOUBLES],
}

/// The time step a pass's kinematics use: the setup pass (`dt` = 0) takes them at a unit step,
/// then advances nothing.
fn kinematic_step(dt: f64) -> f64 {
    if dt == 0.0 { 1.0 } else { dt }
}

/// One contact evaluated alone, its forces added, its ledger booked.
#[inline(always)]
fn alone<N: NormalModel, const BOOKED: bool, const VIRIAL: bool>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    contact: Pending,
    pass: &Pass,
    sums: &mut GranularSums,
    refusal: &mut Refusal,
) {
    let Pending {
        i,
        j,
        del,
        weight,
        slot,
    } = contact;
    let (bi, bj) = (atoms.body(i), atoms.body(j));
    let (mut kinematics, admissible) = ContactKinematics::between_known(
        &bi,
        &bj,
        kinematic_step(pass.dt),
        &PairConstants::of(&bi, &bj),
    );
    if !admissible {
        let error = ContactKinematics::check(&bi, &bj, &kinematics)
            .err()
            .unwrap_or(ParameterError::BothFixed);
        refusal.note(i, j, error);
        return;
    }
    if pass.dt == 0.0 {
        kinematics.tangential_increment = Vector::zeros();
        kinematics.dt = 0.0;
    }
    let mut held = spring(slot);
    let forces = if BOOKED {
        let mut l = ContactLedger::default();
        let forces = law.evaluate_booked(&kinematics, &mut held, &mut l);
        let sliding = sliding_power(
            law.tangential.friction(),
            forces.normal_force,
            &forces.tangential_force,
            &kinematics.tangential_velocity,
        );
        sums.book(&l, sliding, weight, pass.dt);
        forces
    } else {
        law.forces(&kinematics, &mut held)
    };
    *slot = hold(&held);
    scatter::<VIRIAL>(atoms, i, j, &del, weight, &forces, pass, sums);
}

/// The group's `filled` contacts in lanes (the spare lanes repeat the first contact, and what
/// they give is dropped), booked or forces only; a group with a contact the kinematics refuse
/// goes contact by contact, which names it. Nothing to do when `filled` is 0.
#[inline(always)]
fn in_lanes<N: NormalModel, const BOOKED: bool, const VIRIAL: bool>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    atoms: &mut Atoms,
    group: &mut [Option<Pending>; LANES],
    filled: usize,
    pass: &Pass,
    sums: &mut GranularSums,
    refusal: &mut Refusal,
) {
    if filled == 0 {
        return;
    }
    let (mut i, mut j) = ([0; LANES], [0; LANES]);
    let mut springs = [SpringHistory::default(); LANES];
    for l in 0..LANES {
        if let Some(c) = &group[if l < filled { l } else { 0 }] {
            (i[l], j[l], springs[l]) = (c.i, c.j, spring(c.slot));
        }
    }
    let (bi, bj) = (atoms.lanes(&i), atoms.lanes(&j));
    let Some(mut kinematics) = KinematicsLanes::between_finite(&bi, &bj, kinematic_step(pass.dt))
    else {
        for contact in group[..filled].iter_mut().filter_map(Option::take) {
            alone::<N, BOOKED, VIRIAL>(law, atoms, contact, pass, sums, refusal);
        }
        return;
    };
    if pass.dt == 0.0 {
        kinematics.tangential_increment = LaneVector::ZERO;
        kinematics.dt = Lane::ZERO;
    }
    let (forces, ledgers) = if BOOKED {
        law.evaluate_lanes(&kinematics, &mut springs)
    } else {
        (
            law.forces_lanes(&kinematics, &mut springs),
            LedgerLanes::default(),
        )
    };
    let sliding = if BOOKED {
        sliding_power_lanes(
            law.tangential.friction(),
            forces.normal_force,
            &forces.tangential_force,
            &kinematics.tangential_velocity,
        )
    } else {
        Lane::ZERO
    };
    for (l, contact) in group[..filled].iter_mut().enumerate() {
        if let Some(c) = contact.take() {
            *c.slot = hold(&springs[l]);
            let contact_forces = forces.lane(l);
            if BOOKED {
                sums.book(&ledgers.lane(l), lane(sliding, l), c.weight, pass.dt);
            }
            scatter::<VIRIAL>(
                atoms,
                c.i,
                c.j,
                &c.del,
                c.weight,
                &contact_forces,
                pass,
                sums,
            );
        }
    }
}

/// A contact's force and torques added to i and, with newton on or an owned j, to j; the
/// contact counted with its weight; its virial as `ev_tally_xyz` orders it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn scatter<const VIRIAL: bool>(
    atoms: &mut Atoms,
    i: usize,
    j: usize,
    del: &[f64; 3],
    weight: f64,
    forces: &ContactForces,
    pass: &Pass,
    sums: &mut GranularSums,
) {
    let (force, torque_i, torque_j) = (forces.force, forces.torque_i, forces.torque_j);
    sums.contacts += weight;
    for a in 0..3 {
        atoms.f[i][a] += force[a];
        atoms.torque[i][a] += torque_i[a];
    }
    if pass.newton_pair || j < atoms.nlocal {
        for a in 0..3 {
            atoms.f[j][a] -= force[a];
            atoms.torque[j][a] += torque_j[a];
        }
    }
    if VIRIAL {
        let v = [
            del[0] * force[0],
            del[1] * force[1],
            del[2] * force[2],
            del[0] * force[1],
            del[0] * force[2],
            del[1] * force[2],
        ];
        for (total, term) in sums.virial.iter_mut().zip(v) {
            *total += weight * term;
        }
    }
}

/// A spring as its history slot holds it.
#[inline(always)]
fn hold(spring: &SpringHistory) -> [f64; HISTORY_DOUBLES] {
    [
        spring.displacement.x,
        spring.displacement.y,
        spring.displacement.z,
        spring.scale,
    ]
}

/// The spring a history slot holds (checked after the pass, through the forces it gives).
#[inline(always)]
fn spring(slot: &[f64; HISTORY_DOUBLES]) -> SpringHistory {
    SpringHistory {
        displacement: Vector::new(slot[0], slot[1], slot[2]),
        scale: slot[3],
    }
}
