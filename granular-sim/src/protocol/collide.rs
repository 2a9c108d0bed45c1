//! Binary collisions: two spheres (or a sphere and a wall) meeting at first touch, integrated
//! with velocity Verlet including rotation, and measured: restitution, duration, overlap, spin,
//! and every ledger channel integrated over the collision.
//!
//! The integrator is velocity Verlet with the dissipative forces evaluated at the predicted
//! full-step velocity `v_n + a_n dt` (Groot and Warren 1997 with lambda = 1), and the spring
//! history advanced with the half-step velocities (a midpoint rule). LAMMPS's `fix nve/sphere`
//! evaluates damping at the half-step velocity, which is first order in dt for velocity-dependent
//! forces; this is second order (both orders are measured against the closed form of a linear
//! dashpot by `verification/tests/paper/restitution.rs` and `verification/lammps/dashpot_order.sh`).
//! The end of contact (overlap zero under `Allow`, normal force
//! zero under `Clamp`) is located within the last step by bisection on a shortened step, so the
//! force jump at the end costs no first-order error.

use crate::SimError;
use granular_core::{
    Attraction, Body, ContactKinematics, ContactLaw, ContactLedger, ContactOutcome, DampingModel,
    EnergyLedger, NormalModel, TangentialModel, Vector, Wall,
};
use serde::Serialize;

/// The largest share of the impact's kinetic energy the ledger may leave unexplained, and the
/// most a rebound may gain, before a collision counts as a failed integration: an energy
/// balance off by more than 5% of the impact's energy is no measurement of restitution at the
/// percent level. The residual is the integrator's error, second order in dt; at dt = t_c/10
/// it reaches this bound for an impact on a wall (benches/RESULTS.md, "The limits' figures").
pub const RESIDUAL_LIMIT: f64 = 0.05;

/// The most steps one collision may take.
pub const MAX_COLLISION_STEPS: usize = 10_000_000;

/// How finely f64 positions must resolve the largest overlap: to one part in a million.
pub const OVERLAP_RESOLUTION: f64 = 1e-6;

/// What the first grain hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Partner {
    /// A second sphere of diameter `diameter_2`.
    Sphere,
    /// A flat wall of infinite mass.
    Wall,
    /// A sphere of diameter `diameter_2` and infinite mass at rest: a grain of a rough wall.
    WallGrain,
}

/// How the time step is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// An absolute step.
    Absolute(f64),
    /// A fraction of the elastic contact time of the law at this impact speed.
    FractionOfContact(f64),
}

/// One impact to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Diameter of grain 1.
    pub diameter_1: f64,
    /// Diameter of grain 2 (ignored against a wall).
    pub diameter_2: f64,
    /// Density of grain 1, and of grain 2 where `density_2` is `None`.
    pub density: f64,
    /// Density of grain 2 where its material's differs (ignored against a wall).
    pub density_2: Option<f64>,
    /// Sphere or wall.
    pub partner: Partner,
    /// Normal approach speed (> 0).
    pub normal_speed: f64,
    /// Tangential speed of the contact point (>= 0), along +y.
    pub tangential_speed: f64,
    /// Time step.
    pub time_step: TimeStep,
}

/// Everything measured of one impact. Energies are integrated over the collision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionReport {
    /// Normal impact speed.
    pub v_n: f64,
    /// Tangential impact speed at the contact point.
    pub v_t: f64,
    /// Normal restitution `-v_n(after) / v_n(before)`.
    pub e_n: f64,
    /// Tangential restitution at the contact point, `-v_t(after) . t / |v_t(before)|`
    /// (`None` for a head-on impact).
    pub e_t: Option<f64>,
    /// Contact duration (to overlap zero, or to force zero under clamp).
    pub contact_duration: f64,
    /// Largest overlap (parabola through the three samples around the peak).
    pub max_overlap: f64,
    /// Angular velocity of grain 1 after.
    pub omega1: [f64; 3],
    /// Angular velocity of grain 2 after.
    pub omega2: [f64; 3],
    /// Normal impulse, `integral of F_n dt` along the turning normal.
    pub normal_impulse: f64,
    /// Tangential impulse magnitude, `integral of |F_t| dt`.
    pub tangential_impulse: f64,
    /// Dissipated by the normal dashpot.
    pub normal_viscous: f64,
    /// Dissipated by the tangential dashpot.
    pub tangential_viscous: f64,
    /// Dissipated by Coulomb sliding.
    pub coulomb_sliding: f64,
    /// Lost to projecting the history into new tangent planes.
    pub history_projection: f64,
    /// Work done on the spring by stiffness changes.
    pub stiffness_change: f64,
    /// Spring energy dropped when the contact opened.
    pub history_discarded: f64,
    /// Total dissipated.
    pub dissipated: f64,
    /// Kinetic energy before.
    pub kinetic_before: f64,
    /// Kinetic energy after.
    pub kinetic_after: f64,
    /// What the ledger leaves unexplained: `K_after - K_before + dissipated - stiffness_change`.
    pub residual: f64,
    /// `residual / dissipated` (or `/ K_before` when nothing is dissipated).
    pub residual_fraction: f64,
    /// Time step used.
    pub dt: f64,
    /// Steps taken (the last one shortened to end the contact).
    pub steps: usize,
}

#[derive(Debug, Clone, Copy)]
struct State<H> {
    i: Body,
    j: Body,
    force: Vector,
    torque_i: Vector,
    torque_j: Vector,
    history: H,
    ledger: ContactLedger,
    overlap: f64,
    normal: Vector,
    /// Positive while the contact lasts (overlap, or unclamped normal force under clamp).
    contact_measure: f64,
    normal_force: f64,
    tangential_force: f64,
}

fn inertia(body: &Body) -> f64 {
    0.4 * body.mass * body.radius * body.radius
}

fn kinetic(body: &Body) -> (f64, f64) {
    if body.mass.is_infinite() {
        return (0.0, 0.0);
    }
    (
        0.5 * body.mass * body.velocity.norm_squared(),
        0.5 * inertia(body) * body.angular_velocity.norm_squared(),
    )
}

struct Runner<N, D, T> {
    law: ContactLaw<N, D, T>,
    wall: Option<Wall>,
}

impl<N: NormalModel, D: DampingModel, T: TangentialModel> Runner<N, D, T> {
    fn kinematics(&self, i: &Body, j: &Body, dt: f64) -> Result<ContactKinematics, SimError> {
        Ok(match &self.wall {
            Some(wall) => ContactKinematics::against_wall(i, wall, dt)?,
            None => ContactKinematics::between(i, j, dt)?,
        })
    }

    /// Positive while the contact lasts: the overlap under `Allow`, the lesser of the overlap
    /// and the unclamped normal force under `Clamp`.
    fn contact_measure(&self, kinematics: &ContactKinematics) -> f64 {
        match self.law.attraction {
            Attraction::Allow => kinematics.overlap,
            Attraction::Clamp => self
                .law
                .unclamped_normal_force(kinematics)
                .min(kinematics.overlap),
        }
    }

    fn evaluate(
        &self,
        kinematics: &ContactKinematics,
        history: &mut T::History,
    ) -> (ContactOutcome, f64) {
        (
            self.law.evaluate(kinematics, history),
            self.contact_measure(kinematics),
        )
    }

    fn settle(
        state: &mut State<T::History>,
        kinematics: &ContactKinematics,
        outcome: &ContactOutcome,
        measure: f64,
    ) {
        state.force = outcome.force;
        state.torque_i = outcome.torque_i;
        state.torque_j = outcome.torque_j;
        state.ledger = outcome.ledger;
        state.overlap = kinematics.overlap;
        state.normal = kinematics.normal;
        state.contact_measure = measure;
        state.normal_force = outcome.normal_force;
        state.tangential_force = outcome.tangential_force.norm();
    }

    /// One velocity-Verlet step of length `tau`.
    fn step(&self, state: &State<T::History>, tau: f64) -> Result<State<T::History>, SimError> {
        let inverse = |b: &Body| {
            if b.mass.is_infinite() {
                (0.0, 0.0)
            } else {
                (1.0 / b.mass, 1.0 / inertia(b))
            }
        };
        let (im_i, ii_i) = inverse(&state.i);
        let (im_j, ii_j) = inverse(&state.j);
        let mut half_i = state.i;
        let mut half_j = state.j;
        half_i.velocity += state.force * (0.5 * tau * im_i);
        half_i.angular_velocity += state.torque_i * (0.5 * tau * ii_i);
        half_j.velocity -= state.force * (0.5 * tau * im_j);
        half_j.angular_velocity += state.torque_j * (0.5 * tau * ii_j);
        half_i.position += half_i.velocity * tau;
        half_j.position += half_j.velocity * tau;
        let mut predicted_i = half_i;
        let mut predicted_j = half_j;
        predicted_i.velocity = state.i.velocity + state.force * (tau * im_i);
        predicted_i.angular_velocity = state.i.angular_velocity + state.torque_i * (tau * ii_i);
        predicted_j.velocity = state.j.velocity - state.force * (tau * im_j);
        predicted_j.angular_velocity = state.j.angular_velocity + state.torque_j * (tau * ii_j);
        let kinematics = self.kinematics(&predicted_i, &predicted_j, tau)?;
        let kinematics = match &self.wall {
            Some(wall) => kinematics.with_step_velocities_wall(&half_i, wall),
            None => kinematics.with_step_velocities(&half_i, &half_j),
        };
        let mut next = *state;
        let (outcome, measure) = self.evaluate(&kinematics, &mut next.history);
        Self::settle(&mut next, &kinematics, &outcome, measure);
        next.i = half_i;
        next.j = half_j;
        next.i.velocity += next.force * (0.5 * tau * im_i);
        next.i.angular_velocity += next.torque_i * (0.5 * tau * ii_i);
        next.j.velocity -= next.force * (0.5 * tau * im_j);
        next.j.angular_velocity += next.torque_j * (0.5 * tau * ii_j);
        if self.law.attraction == Attraction::Clamp {
            // The end of contact is where the unclamped force vanishes at the grains' actual
            // (post-kick) velocities, not the predicted ones.
            next.contact_measure = self.contact_measure(&self.kinematics(&next.i, &next.j, tau)?);
        }
        for (grain, body) in [(1, &next.i), (2, &next.j)] {
            for (what, value) in [
                ("position", body.position.norm()),
                ("velocity", body.velocity.norm()),
                ("angular velocity", body.angular_velocity.norm()),
            ] {
                if !value.is_finite() {
                    return Err(SimError::NonFinite {
                        what,
                        grain,
                        step: 0,
                    });
                }
            }
        }
        Ok(next)
    }
}

/// The undamped impact of a collision's pair at its normal speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticImpact {
    /// Contact duration.
    pub duration: f64,
    /// Largest overlap.
    pub max_overlap: f64,
    /// Effective mass of the pair (the grain's own against a wall).
    pub effective_mass: f64,
    /// Effective radius of the pair.
    pub effective_radius: f64,
}

/// Elastic contact time and largest overlap of `law` for this collision's pair at its normal
/// speed, with the pair's effective mass and radius.
pub fn contact_time<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: &ContactLaw<N, D, T>,
    collision: &Collision,
) -> Result<ElasticImpact, SimError> {
    let (i, j) = bodies(collision)?;
    let (m, r) = match collision.partner {
        Partner::Wall => (i.mass, i.radius),
        Partner::WallGrain => (i.mass, i.radius * j.radius / (i.radius + j.radius)),
        Partner::Sphere => (
            i.mass * j.mass / (i.mass + j.mass),
            i.radius * j.radius / (i.radius + j.radius),
        ),
    };
    let (duration, max_overlap) = law.normal.elastic_impact(m, r, collision.normal_speed);
    Ok(ElasticImpact {
        duration,
        max_overlap,
        effective_mass: m,
        effective_radius: r,
    })
}

fn bodies(collision: &Collision) -> Result<(Body, Body), SimError> {
    let mass = |rho: f64, d: f64| rho * core::f64::consts::PI * d * d * d / 6.0;
    granular_core::positive("density", collision.density)?;
    let density_2 = collision.density_2.unwrap_or(collision.density);
    granular_core::positive("density_2", density_2)?;
    let r1 = 0.5 * collision.diameter_1;
    let r2 = 0.5 * collision.diameter_2;
    let j = Body::sphere(Vector::zeros(), r2, mass(density_2, collision.diameter_2))?;
    let i = Body::sphere(
        Vector::new(r1 + r2, 0.0, 0.0),
        r1,
        mass(collision.density, collision.diameter_1),
    )?;
    Ok((i, j))
}

/// Run one impact with `law`.
pub fn collide<N: NormalModel, D: DampingModel, T: TangentialModel>(
    law: ContactLaw<N, D, T>,
    collision: &Collision,
) -> Result<CollisionReport, SimError> {
    let vn = collision.normal_speed;
    let vt = collision.tangential_speed;
    granular_core::positive("normal impact speed --vn", vn)?;
    granular_core::non_negative("tangential impact speed --vt", vt)?;
    let ElasticImpact {
        duration,
        max_overlap: max_overlap_estimate,
        effective_mass: m_eff,
        effective_radius: r_eff,
    } = contact_time(&law, collision)?;
    let dt = match collision.time_step {
        TimeStep::Absolute(dt) => dt,
        TimeStep::FractionOfContact(fraction) => fraction * duration,
    };
    law.check_time_step(dt, m_eff, r_eff, max_overlap_estimate)?;
    let (mut i, mut j) = bodies(collision)?;
    check_resolved(collision, &i, &j, dt, max_overlap_estimate)?;
    // A tenth of the budget over the elastic duration leaves the rest for damped contacts that
    // last longer (one that never ends stops with NoSeparation at the budget).
    if (duration / dt).is_nan() || duration / dt > MAX_COLLISION_STEPS as f64 / 10.0 {
        return Err(SimError::Invalid(format!(
            "dt = {dt:.3e} would take about {:.3e} steps through a contact of {duration:.3e}, \
             over a tenth of the budget of {MAX_COLLISION_STEPS} steps: a larger --dt or \
             --dt-fraction",
            duration / dt
        )));
    }
    let relative = Vector::new(-vn, vt, 0.0);
    let wall = match collision.partner {
        Partner::Wall => {
            let wall = Wall::new(Vector::new(i.radius, 0.0, 0.0), Vector::x())?;
            i.position = Vector::new(2.0 * i.radius, 0.0, 0.0);
            j = Body::fixed(wall.point - Vector::x() * j.radius, j.radius)?;
            i.velocity = relative;
            Some(wall)
        }
        Partner::WallGrain => {
            j = Body::fixed(j.position, j.radius)?;
            i.velocity = relative;
            None
        }
        Partner::Sphere => {
            let total = i.mass + j.mass;
            i.velocity = relative * (j.mass / total);
            j.velocity = -relative * (i.mass / total);
            None
        }
    };
    let runner = Runner { law, wall };
    let mut state = State {
        i,
        j,
        force: Vector::zeros(),
        torque_i: Vector::zeros(),
        torque_j: Vector::zeros(),
        history: T::History::default(),
        ledger: ContactLedger::default(),
        overlap: 0.0,
        normal: Vector::x(),
        contact_measure: 0.0,
        normal_force: 0.0,
        tangential_force: 0.0,
    };
    // First touch: the force at t = 0, with no history increment yet.
    let mut first = runner.kinematics(&state.i, &state.j, dt)?;
    first.tangential_increment = Vector::zeros();
    let (outcome, measure) = runner.evaluate(&first, &mut state.history);
    Runner::<N, D, T>::settle(&mut state, &first, &outcome, measure);
    let kinetic_sum = |s: &State<T::History>| {
        let (a, b) = kinetic(&s.i);
        let (c, d) = kinetic(&s.j);
        (a + c, b + d)
    };
    let before = kinetic_sum(&state);
    let mut ledger = EnergyLedger {
        initial: before.0 + before.1,
        ..EnergyLedger::default()
    };
    ledger.add_contact_step(&state.ledger);
    let mut impulses = [0.0_f64; 2];
    let mut time = 0.0;
    let mut overlaps = [0.0_f64; 3];
    let mut peak = 0.0_f64;
    let max_steps = MAX_COLLISION_STEPS;
    let mut steps = 0usize;
    loop {
        let mut tau = dt;
        let mut next = runner.step(&state, tau).map_err(|e| with_step(e, steps))?;
        let ended = steps > 0 && next.contact_measure <= 0.0;
        if ended {
            let (mut low, mut high) = (0.0, dt);
            for _ in 0..80 {
                let middle = 0.5 * (low + high);
                if runner.step(&state, middle)?.contact_measure <= 0.0 {
                    high = middle;
                } else {
                    low = middle;
                }
            }
            tau = high;
            next = runner.step(&state, tau)?;
        }
        ledger.add_contact_power(&state.ledger, 0.5 * tau);
        ledger.add_contact_power(&next.ledger, 0.5 * tau);
        impulses[0] += 0.5 * tau * (state.normal_force + next.normal_force);
        impulses[1] += 0.5 * tau * (state.tangential_force + next.tangential_force);
        ledger.normal_elastic = 0.0;
        ledger.tangential_elastic = 0.0;
        ledger.add_contact_step(&next.ledger);
        time += tau;
        steps += 1;
        if !ended {
            overlaps = [overlaps[1], overlaps[2], next.overlap];
            if overlaps[1] > peak && overlaps[1] >= overlaps[0] && overlaps[1] >= overlaps[2] {
                let curvature = 2.0 * overlaps[1] - overlaps[0] - overlaps[2];
                let refined = if curvature > 0.0 {
                    overlaps[1] + (overlaps[2] - overlaps[0]).powi(2) / (8.0 * curvature)
                } else {
                    overlaps[1]
                };
                peak = peak.max(refined);
            }
            peak = peak.max(next.overlap);
        }
        state = next;
        if ended {
            break;
        }
        if steps >= max_steps {
            return Err(SimError::NoSeparation { steps, time });
        }
    }
    // After the end the grains fly apart free of force: under clamp the elastic energy left at
    // force zero is absorbed by the clamped dashpot during the separation (exactly
    // U_n(overlap_end)); the spring's energy is dropped with the history.
    ledger.normal_viscous += ledger.normal_elastic;
    ledger.normal_elastic = 0.0;
    ledger.history_discarded += runner.law.release(&state.history);
    ledger.tangential_elastic = 0.0;
    let after = kinetic_sum(&state);
    ledger.kinetic_translation = after.0;
    ledger.kinetic_rotation = after.1;
    let n = state.normal;
    let relative_after = state.i.velocity - state.j.velocity;
    let v_n_after = relative_after.dot(&n);
    let contact_after = (state.i.velocity + state.i.angular_velocity.cross(&(-n * state.i.radius)))
        - (state.j.velocity
            + state.j.angular_velocity.cross(
                &(n * if runner.wall.is_some() {
                    0.0
                } else {
                    state.j.radius
                }),
            ));
    let dissipated = ledger.dissipated();
    let residual = ledger.residual();
    let e_n = v_n_after / vn;
    check_closed(e_n, residual, ledger.initial, dt)?;
    Ok(CollisionReport {
        v_n: vn,
        v_t: vt,
        e_n,
        e_t: if vt > 0.0 {
            Some(-contact_after.y / vt)
        } else {
            None
        },
        contact_duration: time,
        max_overlap: peak,
        omega1: state.i.angular_velocity.into(),
        omega2: state.j.angular_velocity.into(),
        normal_impulse: impulses[0],
        tangential_impulse: impulses[1],
        normal_viscous: ledger.normal_viscous,
        tangential_viscous: ledger.tangential_viscous,
        coulomb_sliding: ledger.coulomb_sliding,
        history_projection: ledger.history_projection,
        stiffness_change: ledger.stiffness_change,
        history_discarded: ledger.history_discarded,
        dissipated,
        kinetic_before: ledger.initial,
        kinetic_after: after.0 + after.1,
        residual,
        residual_fraction: if dissipated > 1e-9 * ledger.initial {
            residual / dissipated
        } else {
            residual / ledger.initial
        },
        dt,
        steps,
    })
}

/// Refuse an impact the step cannot resolve: an overlap deeper than the core accepts
/// ([`granular_core::MAX_OVERLAP_FRACTION`] of the smaller radius), one too shallow for f64
/// positions to resolve ([`OVERLAP_RESOLUTION`]), or grains that travel more than the overlap
/// limit in one step (they would cross each other within it).
fn check_resolved(
    collision: &Collision,
    i: &Body,
    j: &Body,
    dt: f64,
    max_overlap: f64,
) -> Result<(), SimError> {
    let smaller = i.radius.min(j.radius);
    let limit = granular_core::MAX_OVERLAP_FRACTION * smaller;
    let (vn, vt) = (collision.normal_speed, collision.tangential_speed);
    if max_overlap.is_nan() || max_overlap > limit {
        return Err(SimError::Invalid(format!(
            "an impact at --vn {vn} overlaps by about {max_overlap:.3e}, beyond the limit of \
             {} of the smaller radius ({limit:.3e}): the law is far outside its validity",
            granular_core::MAX_OVERLAP_FRACTION
        )));
    }
    let resolution = f64::EPSILON * (i.position.norm() + j.position.norm() + i.radius + j.radius);
    if (max_overlap * OVERLAP_RESOLUTION).is_nan() || max_overlap * OVERLAP_RESOLUTION < resolution
    {
        return Err(SimError::Invalid(format!(
            "an impact at --vn {vn} overlaps by about {max_overlap:.3e}, which f64 positions \
             resolve only to {resolution:.3e}: not to {OVERLAP_RESOLUTION} of the overlap (a \
             softer --kn or a faster impact)"
        )));
    }
    let travel = vn.hypot(vt) * dt;
    if travel.is_nan() || travel > limit {
        return Err(SimError::Invalid(format!(
            "at --vn {vn} and --vt {vt} the grains move {travel:.3e} in one step of {dt:.3e}, \
             beyond the overlap limit {limit:.3e}: they would cross each other within a step \
             (a smaller --dt or --dt-fraction)"
        )));
    }
    Ok(())
}

/// Refuse a result that is not a measurement: a rebound faster than the approach beyond the
/// integration error, or a ledger residual above [`RESIDUAL_LIMIT`] of the impact's energy.
fn check_closed(e_n: f64, residual: f64, kinetic: f64, dt: f64) -> Result<(), SimError> {
    if e_n < 0.0 {
        return Err(SimError::FailedIntegration(format!(
            "e_n = {e_n} < 0: the grains still approach after the contact ended (dt = {dt:.3e})"
        )));
    }
    if (e_n * e_n).is_nan() || e_n * e_n > 1.0 + RESIDUAL_LIMIT {
        return Err(SimError::FailedIntegration(format!(
            "e_n = {e_n} > 1: the step dt = {dt:.3e} created energy (more than {RESIDUAL_LIMIT} \
             of the impact's); use a smaller --dt-fraction"
        )));
    }
    if residual.abs().is_nan() || residual.abs() > RESIDUAL_LIMIT * kinetic {
        return Err(SimError::FailedIntegration(format!(
            "the ledger leaves {residual:.3e} of the impact's kinetic energy {kinetic:.3e} \
             unexplained, over its bound of {RESIDUAL_LIMIT} of it (dt = {dt:.3e}); use a \
             smaller --dt-fraction"
        )));
    }
    Ok(())
}

fn with_step(error: SimError, step: usize) -> SimError {
    match error {
        SimError::NonFinite { what, grain, .. } => SimError::NonFinite { what, grain, step },
        other => other,
    }
}
