//! C ABI over granular-core (`include/granular.h`): create a LAMMPS-family contact law with the
//! same validation as the Rust API, evaluate one contact into forces, torques, the updated
//! history and the ledger, many contacts in one call ([`evaluate_many`], forces-only ones in
//! SIMD lanes), or a whole force pass on LAMMPS's own arrays and neighbour list ([`compute`],
//! the entry the LAMMPS plugin uses). Errors are status codes with a thread-local message;
//! panics are caught at the boundary and reported as [`GRANULAR_PANIC`].

use granular_core::{
    Attraction, Body, ContactForces, ContactKinematics, ContactLaw, ContactLedger, Hertz,
    HistorySpring, Hooke, LammpsParameters, NormalModel, ParameterError, SpringHistory,
    TangentialModel, Vector, Viscoelastic, positive,
};

mod batch;
mod lammps;
pub use batch::evaluate_many;
pub use lammps::{Atoms, GranularSums, Pass, Row, compute};
use std::cell::RefCell;
use std::ffi::c_char;

/// Success.
pub const GRANULAR_OK: i32 = 0;
/// A law parameter out of its range.
pub const GRANULAR_INVALID_PARAMETER: i32 = 1;
/// NaN state, coincident centres, too deep an overlap, `dt <= 0`.
pub const GRANULAR_INVALID_STATE: i32 = 2;
/// A null pointer where one is needed.
pub const GRANULAR_NULL_POINTER: i32 = 3;
/// A bug in granular, caught before it crossed the boundary.
pub const GRANULAR_PANIC: i32 = 4;
/// `gran/hooke/history`.
pub const GRANULAR_HOOKE: i32 = 0;
/// `gran/hertz/history`.
pub const GRANULAR_HERTZ: i32 = 1;

/// Doubles of history per pair: the spring `xi` and its force scale.
pub const HISTORY_DOUBLES: usize = 4;

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn fail(code: i32, message: String) -> i32 {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
    code
}

/// A sphere, as C sees it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GranularBody {
    /// Centre.
    pub position: [f64; 3],
    /// Velocity.
    pub velocity: [f64; 3],
    /// Angular velocity.
    pub angular_velocity: [f64; 3],
    /// Radius.
    pub radius: f64,
    /// Mass (infinite for a wall grain).
    pub mass: f64,
}

/// The ledger of one evaluation ([`ContactLedger`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GranularLedger {
    /// Stored normal elastic energy.
    pub normal_elastic: f64,
    /// Stored tangential elastic energy.
    pub tangential_elastic: f64,
    /// Normal viscous power.
    pub normal_viscous_power: f64,
    /// Tangential viscous power.
    pub tangential_viscous_power: f64,
    /// Coulomb sliding loss of this step.
    pub coulomb_sliding: f64,
    /// Stiffness-change work of this step.
    pub stiffness_change: f64,
    /// Projection loss of this step.
    pub history_projection: f64,
    /// Eq. 8's sliding power, `-F_t . v_t` while the contact is at the Coulomb limit, else 0
    /// ([`granular_core::sliding_power`]).
    pub sliding_power: f64,
}

impl GranularLedger {
    /// The channels of `l` with Eq. 8's `sliding_power` beside them.
    fn of(l: ContactLedger, sliding_power: f64) -> Self {
        Self {
            normal_elastic: l.normal_elastic,
            tangential_elastic: l.tangential_elastic,
            normal_viscous_power: l.normal_viscous_power,
            tangential_viscous_power: l.tangential_viscous_power,
            coulomb_sliding: l.coulomb_sliding,
            stiffness_change: l.stiffness_change,
            history_projection: l.history_projection,
            sliding_power,
        }
    }
}

/// What one evaluation gives.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GranularOutcome {
    /// Force on i.
    pub force: [f64; 3],
    /// Torque on i.
    pub torque_i: [f64; 3],
    /// Torque on j.
    pub torque_j: [f64; 3],
    /// Normal force along n (positive repulsive).
    pub normal_force: f64,
    /// Ledger.
    pub ledger: GranularLedger,
    /// Spring energy released by a contact that opened.
    pub released: f64,
    /// 1 in overlap, 0 not.
    pub in_contact: i32,
}

/// The laws the C ABI offers.
#[derive(Debug, Clone, Copy)]
pub enum GranularLaw {
    /// `gran/hooke/history`.
    Hooke(ContactLaw<Hooke, Viscoelastic, HistorySpring>),
    /// `gran/hertz/history`.
    Hertz(ContactLaw<Hertz, Viscoelastic, HistorySpring>),
}

/// Build a law (the Rust side of `granular_law_new`).
pub fn law(
    normal: i32,
    kn: f64,
    kt: f64,
    gamma_n: f64,
    gamma_t: f64,
    xmu: f64,
    clamp: bool,
) -> Result<GranularLaw, (i32, String)> {
    let invalid = |e: ParameterError| (GRANULAR_INVALID_PARAMETER, e.to_string());
    let parameters = LammpsParameters::new(kn, kt, gamma_n, gamma_t, xmu).map_err(invalid)?;
    let attraction = if clamp {
        Attraction::Clamp
    } else {
        Attraction::Allow
    };
    match normal {
        GRANULAR_HOOKE => Ok(GranularLaw::Hooke(
            parameters
                .hooke_history()
                .map_err(invalid)?
                .with_attraction(attraction),
        )),
        GRANULAR_HERTZ => Ok(GranularLaw::Hertz(
            parameters
                .hertz_history()
                .map_err(invalid)?
                .with_attraction(attraction),
        )),
        other => Err((
            GRANULAR_INVALID_PARAMETER,
            format!("normal model {other} is not known (0 = Hooke, 1 = Hertz)"),
        )),
    }
}

fn body(b: &GranularBody) -> Body {
    Body {
        position: Vector::from(b.position),
        velocity: Vector::from(b.velocity),
        angular_velocity: Vector::from(b.angular_velocity),
        radius: b.radius,
        mass: b.mass,
    }
}

/// Whether an evaluation books the energy ledger.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ledger {
    /// Every channel, and the spring energy a contact that opened releases.
    Booked,
    /// Forces only ([`ContactLaw::forces`]): the outcome's ledger and `released` are zero.
    Unbooked,
}

/// Refuse a pair of bodies the law cannot evaluate: a radius not positive, a mass NaN or not
/// positive, a non-finite position or velocity, two bodies of infinite mass.
fn check_bodies(i: &GranularBody, j: &GranularBody) -> Result<(), (i32, String)> {
    if sound(i) && sound(j) && !(i.mass.is_infinite() && j.mass.is_infinite()) {
        return Ok(());
    }
    for (name, b) in [("i", i), ("j", j)] {
        if !(b.radius.is_finite() && b.radius > 0.0) {
            return Err((
                GRANULAR_INVALID_STATE,
                format!("radius of body {name} = {} must be positive", b.radius),
            ));
        }
        if b.mass.is_nan() || b.mass <= 0.0 {
            return Err((
                GRANULAR_INVALID_STATE,
                format!("mass of body {name} = {} must be positive", b.mass),
            ));
        }
        for (what, v) in [
            ("position", b.position),
            ("velocity", b.velocity),
            ("angular velocity", b.angular_velocity),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err((
                    GRANULAR_INVALID_STATE,
                    format!("{what} of body {name} = {v:?} is not finite"),
                ));
            }
        }
    }
    if i.mass.is_infinite() && j.mass.is_infinite() {
        return Err((
            GRANULAR_INVALID_STATE,
            ParameterError::BothFixed.to_string(),
        ));
    }
    Ok(())
}

/// Whether a body passes [`check_bodies`]'s tests of one body, branch-free.
#[inline]
fn sound(b: &GranularBody) -> bool {
    let kinematics = b
        .position
        .iter()
        .chain(&b.velocity)
        .chain(&b.angular_velocity);
    all_finite(kinematics.copied()) & (b.radius.is_finite() & (b.radius > 0.0)) & (b.mass > 0.0)
}

/// Whether every value is finite: the tests and-ed without a branch per value, each one
/// independent of the last.
#[inline]
fn all_finite(values: impl IntoIterator<Item = f64>) -> bool {
    values.into_iter().fold(true, |all, x| all & x.is_finite())
}

/// The spring a history slot holds, refused when a value is not finite.
fn spring(history: &[f64; HISTORY_DOUBLES]) -> Result<SpringHistory, (i32, String)> {
    if history.iter().any(|h| !h.is_finite()) {
        return Err((
            GRANULAR_INVALID_STATE,
            format!("history {history:?} holds a non-finite value"),
        ));
    }
    Ok(SpringHistory {
        displacement: Vector::new(history[0], history[1], history[2]),
        scale: history[3],
    })
}

/// Refuse a time step that is neither positive nor zero (a pass in which no time passes).
fn check_dt(dt: f64) -> Result<(), (i32, String)> {
    if dt == 0.0 || positive("dt", dt).is_ok() {
        Ok(())
    } else {
        Err((
            GRANULAR_INVALID_STATE,
            format!("dt = {dt} must be positive, or 0 for a pass in which no time passes"),
        ))
    }
}

/// The outcome of a contact in overlap written to `out`, and its spring to `history`;
/// refused, both left as they were, when a force, torque, the spring or a ledger channel is not
/// finite.
fn in_contact(
    forces: &ContactForces,
    ledger: ContactLedger,
    sliding_power: f64,
    advanced: &SpringHistory,
    history: &mut [f64; HISTORY_DOUBLES],
    out: &mut GranularOutcome,
) -> Result<(), (i32, String)> {
    let l = &ledger;
    let vectors = [
        forces.force,
        forces.torque_i,
        forces.torque_j,
        advanced.displacement,
    ];
    let scalars = [
        forces.normal_force,
        advanced.scale,
        l.normal_elastic,
        l.tangential_elastic,
        l.normal_viscous_power,
        l.tangential_viscous_power,
        l.coulomb_sliding,
        l.stiffness_change,
        l.history_projection,
        sliding_power,
    ];
    if !all_finite(
        vectors
            .iter()
            .flat_map(|v| v.iter().copied())
            .chain(scalars),
    ) {
        // The history is left as it was: the caller may retry with a smaller step.
        return Err((
            GRANULAR_INVALID_STATE,
            format!(
                "the contact's force or ledger overflowed (force {:?}, normal force {}): the \
                 state or the parameters are out of f64's range",
                forces.force, forces.normal_force
            ),
        ));
    }
    *history = [
        advanced.displacement.x,
        advanced.displacement.y,
        advanced.displacement.z,
        advanced.scale,
    ];
    *out = GranularOutcome {
        force: forces.force.into(),
        torque_i: forces.torque_i.into(),
        torque_j: forces.torque_j.into(),
        normal_force: forces.normal_force,
        ledger: GranularLedger::of(ledger, sliding_power),
        released: 0.0,
        in_contact: 1,
    };
    Ok(())
}

/// The outcome of a pair not in overlap: no force, the history zeroed, the spring energy it
/// held released (booked only).
fn apart<N: NormalModel>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    held: &SpringHistory,
    history: &mut [f64; HISTORY_DOUBLES],
    ledger: Ledger,
    out: &mut GranularOutcome,
) -> Result<(), (i32, String)> {
    let released = match ledger {
        Ledger::Booked => law.release(held),
        Ledger::Unbooked => 0.0,
    };
    if !released.is_finite() {
        return Err((
            GRANULAR_INVALID_STATE,
            format!("history {history:?} holds a spring energy that is not finite ({released})"),
        ));
    }
    *history = [0.0; HISTORY_DOUBLES];
    *out = GranularOutcome {
        released,
        ..GranularOutcome::default()
    };
    Ok(())
}

/// One contact of checked bodies and history into `out` (see [`evaluate`]); on a refusal
/// `out` and `history` are left as they were.
pub(crate) fn evaluate_checked<N: NormalModel>(
    law: &ContactLaw<N, Viscoelastic, HistorySpring>,
    bi: &Body,
    bj: &Body,
    dt: f64,
    history: &mut [f64; HISTORY_DOUBLES],
    ledger: Ledger,
    out: &mut GranularOutcome,
) -> Result<(), (i32, String)> {
    let mut spring = spring(history)?;
    let distance = (bi.position - bj.position).norm();
    if distance >= bi.radius + bj.radius {
        return apart(law, &spring, history, ledger, out);
    }
    // dt = 0: a pass in which no time passes (LAMMPS's setup pass, `shearupdate = 0`): the
    // forces of the held spring, which is not advanced; the Coulomb limit still truncates it.
    let setup = dt == 0.0;
    let mut kinematics = ContactKinematics::between_finite(bi, bj, if setup { 1.0 } else { dt })
        .map_err(|e| (GRANULAR_INVALID_STATE, e.to_string()))?;
    if setup {
        kinematics.tangential_increment = Vector::zeros();
        kinematics.dt = 0.0;
    }
    let (forces, booked, sliding) = match ledger {
        Ledger::Booked => {
            let out = law.evaluate(&kinematics, &mut spring);
            let sliding = granular_core::sliding_power(
                law.tangential.friction(),
                out.normal_force,
                &out.tangential_force,
                &kinematics.tangential_velocity,
            );
            (out.forces(), out.ledger, sliding)
        }
        Ledger::Unbooked => (
            law.forces(&kinematics, &mut spring),
            ContactLedger::default(),
            0.0,
        ),
    };
    in_contact(&forces, booked, sliding, &spring, history, out)
}

/// Evaluate one contact (the Rust side of `granular_contact_evaluate`), booking the ledger.
pub fn evaluate(
    law: &GranularLaw,
    i: &GranularBody,
    j: &GranularBody,
    dt: f64,
    history: &mut [f64; HISTORY_DOUBLES],
) -> Result<GranularOutcome, (i32, String)> {
    check_bodies(i, j)?;
    check_dt(dt)?;
    let (bi, bj) = (body(i), body(j));
    let mut out = GranularOutcome::default();
    match law {
        GranularLaw::Hooke(l) => {
            evaluate_checked(l, &bi, &bj, dt, history, Ledger::Booked, &mut out)
        }
        GranularLaw::Hertz(l) => {
            evaluate_checked(l, &bi, &bj, dt, history, Ledger::Booked, &mut out)
        }
    }?;
    Ok(out)
}

/// Run `work` with panics caught; its error becomes this thread's message.
fn guarded(work: impl FnOnce() -> Result<(), (i32, String)>) -> i32 {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
        Ok(Ok(())) => GRANULAR_OK,
        Ok(Err((code, message))) => fail(code, message),
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            fail(GRANULAR_PANIC, format!("granular panicked: {message}"))
        }
    }
}

fn null(what: &str) -> (i32, String) {
    (GRANULAR_NULL_POINTER, format!("{what} is a null pointer"))
}

/// See `granular.h`.
///
/// # Safety
/// `out` must be null or point to writable storage for one pointer.
#[allow(unsafe_code)] // C ABI: writes through the caller's pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_law_new(
    normal: i32,
    kn: f64,
    kt: f64,
    gamma_n: f64,
    gamma_t: f64,
    xmu: f64,
    clamp: i32,
    out: *mut *mut GranularLaw,
) -> i32 {
    guarded(|| {
        if out.is_null() {
            return Err(null("law"));
        }
        let made = law(normal, kn, kt, gamma_n, gamma_t, xmu, clamp != 0)?;
        // SAFETY: `out` is non-null and, by the contract, writable.
        unsafe { *out = Box::into_raw(Box::new(made)) };
        Ok(())
    })
}

/// See `granular.h`.
///
/// # Safety
/// `law` must be null or come from [`granular_law_new`], and not be used after.
#[allow(unsafe_code)] // C ABI: takes back ownership of a pointer we gave out.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_law_free(law: *mut GranularLaw) {
    if !law.is_null() {
        // SAFETY: by the contract the pointer came from Box::into_raw and is freed once.
        drop(unsafe { Box::from_raw(law) });
    }
}

/// See `granular.h`.
///
/// # Safety
/// `law` must be null or a live law.
#[allow(unsafe_code)] // C ABI: reads through the caller's pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_law_history_doubles(law: *const GranularLaw) -> usize {
    if law.is_null() { 0 } else { HISTORY_DOUBLES }
}

/// See `granular.h`.
///
/// # Safety
/// `law` a live law; `i`, `j` readable bodies; `history` `granular_law_history_doubles`
/// writable doubles; `out` writable.
#[allow(unsafe_code)] // C ABI: reads and writes through the caller's pointers.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_contact_evaluate(
    law: *const GranularLaw,
    i: *const GranularBody,
    j: *const GranularBody,
    dt: f64,
    history: *mut f64,
    out: *mut GranularOutcome,
) -> i32 {
    guarded(|| {
        // SAFETY: each pointer is checked for null; the contract makes them valid.
        let law = unsafe { law.as_ref() }.ok_or_else(|| null("law"))?;
        let i = unsafe { i.as_ref() }.ok_or_else(|| null("body i"))?;
        let j = unsafe { j.as_ref() }.ok_or_else(|| null("body j"))?;
        if history.is_null() {
            return Err(null("history"));
        }
        if out.is_null() {
            return Err(null("outcome"));
        }
        // SAFETY: non-null, and by the contract HISTORY_DOUBLES writable doubles.
        let slot = unsafe { &mut *history.cast::<[f64; HISTORY_DOUBLES]>() };
        let outcome = evaluate(law, i, j, dt, slot)?;
        // SAFETY: non-null and writable by the contract.
        unsafe { *out = outcome };
        Ok(())
    })
}

/// See `granular.h`.
///
/// # Safety
/// `law` a live law; `i`, `j` and `out` each `n` readable (`out` writable) elements; `history`
/// `n` readable pointers, each to `granular_law_history_doubles` writable doubles that no
/// other contact of the call points into. With `n == 0` nothing is read.
#[allow(unsafe_code)] // C ABI: reads and writes through the caller's arrays.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_contacts_evaluate(
    law: *const GranularLaw,
    n: usize,
    i: *const GranularBody,
    j: *const GranularBody,
    dt: f64,
    history: *const *mut f64,
    book_ledger: i32,
    out: *mut GranularOutcome,
) -> i32 {
    guarded(|| {
        // SAFETY: each pointer is checked for null; the contract makes them valid for n.
        let law = unsafe { law.as_ref() }.ok_or_else(|| null("law"))?;
        if n == 0 {
            return Ok(());
        }
        for (what, missing) in [
            ("bodies i", i.is_null()),
            ("bodies j", j.is_null()),
            ("history", history.is_null()),
            ("outcomes", out.is_null()),
        ] {
            if missing {
                return Err(null(what));
            }
        }
        // SAFETY: non-null, and by the contract n elements each.
        let (i, j, slots, out) = unsafe {
            (
                std::slice::from_raw_parts(i, n),
                std::slice::from_raw_parts(j, n),
                std::slice::from_raw_parts(history, n),
                std::slice::from_raw_parts_mut(out, n),
            )
        };
        // The histories are copied in and out, so that two slots the caller made overlap
        // cannot alias a Rust reference.
        let mut histories = Vec::with_capacity(n);
        for (k, slot) in slots.iter().enumerate() {
            if slot.is_null() {
                return Err(null(&format!("history of contact {k}")));
            }
            // SAFETY: non-null, and by the contract HISTORY_DOUBLES readable doubles.
            histories.push(unsafe { slot.cast::<[f64; HISTORY_DOUBLES]>().read_unaligned() });
        }
        let ledger = if book_ledger != 0 {
            Ledger::Booked
        } else {
            Ledger::Unbooked
        };
        let evaluated = evaluate_many(law, i, j, dt, &mut histories, out, ledger);
        for (slot, h) in slots.iter().zip(&histories) {
            // SAFETY: as read above, and writable by the contract.
            unsafe { slot.cast::<[f64; HISTORY_DOUBLES]>().write_unaligned(*h) };
        }
        evaluated
    })
}

/// LAMMPS's per-atom arrays as C hands them (`granular.h`): vectors as 3 doubles an atom
/// (`atom->x[0]`), `nall` atoms, the `nlocal` owned ones first.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct GranularAtoms {
    /// Owned atoms.
    pub nlocal: i32,
    /// Owned and ghost atoms.
    pub nall: i32,
    /// Positions.
    pub x: *const f64,
    /// Velocities.
    pub v: *const f64,
    /// Angular velocities.
    pub omega: *const f64,
    /// Radii.
    pub radius: *const f64,
    /// Masses.
    pub rmass: *const f64,
    /// Group masks (null: no atom frozen).
    pub mask: *const i32,
    /// The frozen group's bit (`mask[k] & freeze_bit`: infinite mass).
    pub freeze_bit: i32,
    /// Forces, added to.
    pub f: *mut f64,
    /// Torques, added to.
    pub torque: *mut f64,
}

/// A LAMMPS half neighbour list with `fix neigh/history`'s arrays (`granular.h`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct GranularNeighbours {
    /// Rows.
    pub inum: i32,
    /// The owned atom of each row.
    pub ilist: *const i32,
    /// Neighbours of atom i.
    pub numneigh: *const i32,
    /// Neighbour indices of atom i (special bits masked off with `neighmask`).
    pub firstneigh: *const *const i32,
    /// LAMMPS's `NEIGHMASK`.
    pub neighmask: i32,
    /// Touch flags of atom i's pairs.
    pub firsttouch: *const *mut i32,
    /// Histories of atom i's pairs, `granular_law_history_doubles` doubles each.
    pub firstvalue: *const *mut f64,
}

/// A slice of `n` elements at `pointer`, refused by name when it is null.
///
/// # Safety
/// A non-null `pointer` must be valid for `n` elements for the call.
#[allow(unsafe_code)] // C ABI: the caller's arrays.
unsafe fn array<'a, T>(pointer: *const T, n: usize, what: &str) -> Result<&'a [T], (i32, String)> {
    if n == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, and valid for n elements by the contract.
    Ok(unsafe { std::slice::from_raw_parts(pointer, n) })
}

/// [`array`], writable.
///
/// # Safety
/// As [`array`], and no other live reference into the elements.
#[allow(unsafe_code)] // C ABI: the caller's arrays.
unsafe fn array_mut<'a, T>(
    pointer: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], (i32, String)> {
    if n == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, valid for n elements and unaliased by the contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(pointer, n) })
}

/// See `granular.h`.
///
/// # Safety
/// `law` a live law; `atoms` and `list` readable, their arrays valid for the lengths
/// `granular.h` states, the written ones (forces, torques, touch flags, histories) not
/// overlapping any other; `sums` writable.
#[allow(unsafe_code)] // C ABI: reads and writes LAMMPS's arrays.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_lammps_compute(
    law: *const GranularLaw,
    atoms: *const GranularAtoms,
    list: *const GranularNeighbours,
    dt: f64,
    newton_pair: i32,
    book_ledger: i32,
    virial: i32,
    sums: *mut GranularSums,
) -> i32 {
    guarded(|| {
        // SAFETY: each pointer is checked for null; the contract makes them valid.
        let law = unsafe { law.as_ref() }.ok_or_else(|| null("law"))?;
        let a = unsafe { atoms.as_ref() }.ok_or_else(|| null("atoms"))?;
        let list = unsafe { list.as_ref() }.ok_or_else(|| null("neighbour list"))?;
        if sums.is_null() {
            return Err(null("sums"));
        }
        let (Ok(nall), Ok(nlocal), Ok(inum)) = (
            usize::try_from(a.nall),
            usize::try_from(a.nlocal),
            usize::try_from(list.inum),
        ) else {
            return Err((
                GRANULAR_INVALID_STATE,
                format!(
                    "nall = {}, nlocal = {}, inum = {}: none may be negative",
                    a.nall, a.nlocal, list.inum
                ),
            ));
        };
        // SAFETY: by the contract each array holds nall atoms (3 doubles each for vectors),
        // and the written ones overlap nothing else.
        let mut atoms = unsafe {
            Atoms {
                nlocal,
                x: array(a.x.cast::<[f64; 3]>(), nall, "x")?,
                v: array(a.v.cast::<[f64; 3]>(), nall, "v")?,
                omega: array(a.omega.cast::<[f64; 3]>(), nall, "omega")?,
                radius: array(a.radius, nall, "radius")?,
                rmass: array(a.rmass, nall, "rmass")?,
                mask: if a.mask.is_null() {
                    &[]
                } else {
                    array(a.mask, nall, "mask")?
                },
                freeze_bit: a.freeze_bit,
                f: array_mut(a.f.cast::<[f64; 3]>(), nall, "f")?,
                torque: array_mut(a.torque.cast::<[f64; 3]>(), nall, "torque")?,
            }
        };
        // SAFETY: ilist holds inum rows; numneigh, firstneigh, firsttouch and firstvalue are
        // indexed by owned atoms (checked below to be under nlocal).
        let (ilist, numneigh, firstneigh, firsttouch, firstvalue) = unsafe {
            (
                array(list.ilist, inum, "ilist")?,
                array(list.numneigh, nlocal, "numneigh")?,
                array(list.firstneigh, nlocal, "firstneigh")?,
                array(list.firsttouch, nlocal, "firsttouch")?,
                array(list.firstvalue, nlocal, "firstvalue")?,
            )
        };
        // Each row once: the walk holds the histories of several rows at a time (a lane group
        // spans rows), so a row listed twice would be two writable views of one slot.
        let mut listed = vec![false; nlocal];
        for &entry in ilist {
            let i = usize::try_from(entry)
                .ok()
                .filter(|&i| i < nlocal)
                .ok_or_else(|| {
                    (
                        GRANULAR_INVALID_STATE,
                        format!("ilist names atom {entry}, not one of the {nlocal} owned"),
                    )
                })?;
            if std::mem::replace(&mut listed[i], true) {
                return Err((
                    GRANULAR_INVALID_STATE,
                    format!("ilist names atom {i} twice: each owned atom has one row"),
                ));
            }
        }
        let rows = ilist.iter().map(|&entry| {
            // Checked above: an owned atom's index.
            let i = entry as usize;
            let n = usize::try_from(numneigh[i]).map_err(|_| {
                (
                    GRANULAR_INVALID_STATE,
                    format!("numneigh[{i}] = {} is negative", numneigh[i]),
                )
            })?;
            // SAFETY: row i's arrays hold numneigh[i] pairs by the contract; each row's touch
            // flags and histories are its own (fix neigh/history's pages), and each row is
            // made once (ilist checked above to name each atom at most once), so no two
            // writable slices overlap.
            unsafe {
                Ok(Row {
                    i,
                    neighbours: array(firstneigh[i], n, "firstneigh row")?,
                    touch: array_mut(firsttouch[i], n, "firsttouch row")?,
                    history: array_mut(
                        firstvalue[i].cast::<[f64; HISTORY_DOUBLES]>(),
                        n,
                        "firstvalue row",
                    )?,
                })
            }
        });
        let pass = Pass {
            dt,
            newton_pair: newton_pair != 0,
            ledger: if book_ledger != 0 {
                Ledger::Booked
            } else {
                Ledger::Unbooked
            },
            virial: virial != 0,
            neighmask: list.neighmask,
        };
        let result = match law {
            GranularLaw::Hooke(l) => compute(l, &mut atoms, rows, &pass),
            GranularLaw::Hertz(l) => compute(l, &mut atoms, rows, &pass),
        };
        let (written, outcome) = match result {
            Ok(s) => (s, Ok(())),
            Err(e) => (GranularSums::default(), Err(e)),
        };
        // SAFETY: non-null and writable by the contract.
        unsafe { *sums = written };
        outcome
    })
}

/// See `granular.h`.
///
/// # Safety
/// `buffer` null or writable for `len` bytes.
#[allow(unsafe_code)] // C ABI: writes into the caller's buffer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn granular_last_error(buffer: *mut c_char, len: usize) -> usize {
    LAST_ERROR.with(|e| {
        let message = e.borrow();
        let bytes = message.as_bytes();
        if !buffer.is_null() && len > 0 {
            let n = bytes.len().min(len - 1);
            // SAFETY: the buffer holds len >= n + 1 bytes by the contract.
            unsafe {
                std::ptr::copy_nonoverlapping(bytes.as_ptr().cast::<c_char>(), buffer, n);
                *buffer.add(n) = 0;
            }
        }
        bytes.len()
    })
}
