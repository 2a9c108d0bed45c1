//! C ABI over granular-core (`include/granular.h`): create a LAMMPS-family contact law with the
//! same validation as the Rust API, evaluate one contact into forces, torques, the updated
//! history and the ledger. Errors are status codes with a thread-local message; panics are
//! caught at the boundary and reported as [`GRANULAR_PANIC`].

use granular_core::{
    Attraction, Body, ContactKinematics, ContactLaw, ContactLedger, Hertz, HistorySpring, Hooke,
    LammpsParameters, ParameterError, SpringHistory, Vector, Viscoelastic,
};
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
}

impl From<ContactLedger> for GranularLedger {
    fn from(l: ContactLedger) -> Self {
        Self {
            normal_elastic: l.normal_elastic,
            tangential_elastic: l.tangential_elastic,
            normal_viscous_power: l.normal_viscous_power,
            tangential_viscous_power: l.tangential_viscous_power,
            coulomb_sliding: l.coulomb_sliding,
            stiffness_change: l.stiffness_change,
            history_projection: l.history_projection,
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

/// Evaluate one contact (the Rust side of `granular_contact_evaluate`).
pub fn evaluate(
    law: &GranularLaw,
    i: &GranularBody,
    j: &GranularBody,
    dt: f64,
    history: &mut [f64; HISTORY_DOUBLES],
) -> Result<GranularOutcome, (i32, String)> {
    let (bi, bj) = (body(i), body(j));
    for (name, b) in [("i", &bi), ("j", &bj)] {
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
            if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
                return Err((
                    GRANULAR_INVALID_STATE,
                    format!("{what} of body {name} = {v:?} is not finite"),
                ));
            }
        }
    }
    let mut spring = SpringHistory {
        displacement: Vector::new(history[0], history[1], history[2]),
        scale: history[3],
    };
    if history.iter().any(|h| !h.is_finite()) {
        return Err((
            GRANULAR_INVALID_STATE,
            format!("history {history:?} holds a non-finite value"),
        ));
    }
    let distance = (bi.position - bj.position).norm();
    if distance >= bi.radius + bj.radius {
        let released = match law {
            GranularLaw::Hooke(l) => l.release(&spring),
            GranularLaw::Hertz(l) => l.release(&spring),
        };
        if !released.is_finite() {
            return Err((
                GRANULAR_INVALID_STATE,
                format!(
                    "history {history:?} holds a spring energy that is not finite ({released})"
                ),
            ));
        }
        *history = [0.0; HISTORY_DOUBLES];
        return Ok(GranularOutcome {
            released,
            ..GranularOutcome::default()
        });
    }
    // dt = 0: a pass in which no time passes (LAMMPS's setup pass, `shearupdate = 0`): the
    // forces of the held spring, which is not advanced; the Coulomb limit still truncates it.
    let setup = dt == 0.0;
    let mut kinematics = ContactKinematics::between(&bi, &bj, if setup { 1.0 } else { dt })
        .map_err(|e| (GRANULAR_INVALID_STATE, e.to_string()))?;
    if setup {
        kinematics.tangential_increment = Vector::zeros();
        kinematics.dt = 0.0;
    }
    let out = match law {
        GranularLaw::Hooke(l) => l.evaluate(&kinematics, &mut spring),
        GranularLaw::Hertz(l) => l.evaluate(&kinematics, &mut spring),
    };
    let l = &out.ledger;
    let outputs = [
        out.force.norm(),
        out.torque_i.norm(),
        out.torque_j.norm(),
        out.normal_force,
        spring.displacement.norm(),
        spring.scale,
        l.normal_elastic,
        l.tangential_elastic,
        l.normal_viscous_power,
        l.tangential_viscous_power,
        l.coulomb_sliding,
        l.stiffness_change,
        l.history_projection,
    ];
    if outputs.iter().any(|v| !v.is_finite()) {
        // The history is left as it was: the caller may retry with a smaller step.
        return Err((
            GRANULAR_INVALID_STATE,
            format!(
                "the contact's force or ledger overflowed (force {:?}, normal force {}): the \
                 state or the parameters are out of f64's range",
                out.force, out.normal_force
            ),
        ));
    }
    *history = [
        spring.displacement.x,
        spring.displacement.y,
        spring.displacement.z,
        spring.scale,
    ];
    Ok(GranularOutcome {
        force: out.force.into(),
        torque_i: out.torque_i.into(),
        torque_j: out.torque_j.into(),
        normal_force: out.normal_force,
        ledger: out.ledger.into(),
        released: 0.0,
        in_contact: 1,
    })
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
