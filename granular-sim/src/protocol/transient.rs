//! The transient of the paper's section 3.3 and Fig. 4 (docs/physics.md §2, Eq. 6): DS1 grains
//! between rough walls under the confining pressure, pre-sheared at a slow rate to steady state,
//! then the walls stepped to a fast rate; the middle layer is recorded at fine time resolution.
//!
//! This module records the windows ([`record`]): each window's Eq. 7, `mu_ss` (Eq. 5's form),
//! the stored-energy term `Z phi <U_c> + 2 phi <T_p>` and beta from the gap. The fits of Eqs. 10
//! and 11 that turn the record into Eq. 6 are the analysis's (`verification::transient`).

use crate::SimError;
use crate::measure::layers::{LayerSample, middle};
use crate::presets::Preset;
use crate::protocol::prepare::{equivalent_diameter, prepare_with};
use crate::simulation::Law;
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};

/// A transient run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TransientRun {
    /// Number of grains (flowing and wall grains together).
    pub particles: usize,
    /// Inertial number of the pre-shear.
    pub from: f64,
    /// Inertial number after the step.
    pub to: f64,
    /// Least strain of the pre-shear (then on until steady, up to ten times as much).
    pub preshear_strain: f64,
    /// Strain recorded after the step (at the nominal fast rate).
    pub strain: f64,
    /// Packing seed.
    pub seed: u64,
    /// Time step as a fraction of the contact time at the confining pressure.
    pub dt_fraction: f64,
    /// Thickness of the middle layer, as a fraction of the gap.
    pub layer_fraction: f64,
    /// Global damping rate, on the grains' velocities relative to the wall profile and on the
    /// top wall's vertical motion, in units of the inverse time scale
    /// ([`crate::presets::Preset::time_scale`]).
    pub global_damping: f64,
    /// Drag rate on the top wall's vertical motion, in units of the inverse time scale.
    pub wall_drag: f64,
    /// Time windows the record is averaged into.
    pub windows: usize,
    /// The most steps the run may take ([`crate::limits::DEFAULT_MAX_STEPS`] unless raised).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
}

fn default_max_steps() -> u64 {
    crate::limits::DEFAULT_MAX_STEPS
}

impl TransientRun {
    /// The paper's step, I = 0.001 to 0.5, at `particles` grains.
    pub fn paper(particles: usize) -> Self {
        Self {
            particles,
            from: 0.001,
            to: 0.5,
            preshear_strain: 1.0,
            strain: 4.0,
            seed: 1,
            dt_fraction: 0.02,
            layer_fraction: 0.3,
            global_damping: 0.05,
            wall_drag: 1.0,
            windows: 80,
            max_steps: crate::limits::DEFAULT_MAX_STEPS,
        }
    }

    /// Refuse a run that could take more than `max_steps`: the pre-shear at its longest (ten
    /// times its least strain) at the slow rate, then the record at the fast one, at the time
    /// step of [`prepare`](crate::protocol::prepare::prepare) and the mixture's equivalent diameter.
    pub fn check_steps(&self, preset: &Preset) -> Result<(), SimError> {
        let preshear = 10.0 * self.preshear_strain.max(1.0);
        let longest = preshear * self.steps_per_strain(preset, self.from)
            + self.strain * self.steps_per_strain(preset, self.to);
        crate::limits::check_steps(
            longest,
            self.max_steps,
            &format!(
                "a pre-shear of up to strain {preshear} at --from {} and strain {} at --to {}",
                crate::limits::show(self.from),
                crate::limits::show(self.strain),
                crate::limits::show(self.to)
            ),
        )
    }

    /// The fewest steps the run takes: the pre-shear's least strain at the slow rate, then the
    /// record at the fast one (what orders a plan's jobs, the longest first).
    pub fn least_steps(&self, preset: &Preset) -> f64 {
        self.preshear_strain * self.steps_per_strain(preset, self.from)
            + self.strain * self.steps_per_strain(preset, self.to)
    }

    /// Steps per unit strain at inertial number `inertial`, before the packing is made:
    /// `H / (V dt)` with the walls' speed `V = I H sqrt(P / rho) / d`, at the time step of
    /// [`prepare`](crate::protocol::prepare::prepare) and the mixture's equivalent diameter.
    pub fn steps_per_strain(&self, preset: &Preset, inertial: f64) -> f64 {
        let dt = self.dt_fraction * crate::protocol::prepare::contact_time(preset, preset.pressure);
        let d = crate::protocol::prepare::mixture_diameter(preset, self.particles, self.seed);
        d * (preset.density / preset.pressure).sqrt() / (inertial * dt)
    }

    /// Check every value against its limit.
    pub fn validate(&self) -> Result<(), SimError> {
        for (name, value) in [
            ("from (--from)", self.from),
            ("to (--to)", self.to),
            ("strain (--strain)", self.strain),
            ("preshear_strain", self.preshear_strain),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} = {value} must be positive"
                )));
            }
        }
        for (name, value) in [
            ("global_damping (--damping)", self.global_damping),
            ("wall_drag (--wall-drag)", self.wall_drag),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} = {value}: a damping rate must be finite and >= 0"
                )));
            }
        }
        if !(self.dt_fraction.is_finite() && self.dt_fraction > 0.0 && self.dt_fraction <= 0.1) {
            return Err(SimError::Invalid(format!(
                "dt_fraction = {} must lie in (0, 0.1]",
                self.dt_fraction
            )));
        }
        crate::limits::check_particles(self.particles, crate::limits::available_memory())?;
        if !(self.layer_fraction > 0.0 && self.layer_fraction <= 1.0) {
            return Err(SimError::Invalid(format!(
                "layer_fraction = {} must lie in (0, 1]",
                self.layer_fraction
            )));
        }
        if self.windows < 8 {
            return Err(SimError::Invalid(format!(
                "windows = {}: at least 8 are needed for the fits",
                self.windows
            )));
        }
        Ok(())
    }
}

/// One time window after the step, averaged over its samples: what the layer measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowMeasurement {
    /// Time since the step (window middle).
    pub time: f64,
    /// Gap between the walls (window end).
    pub gap: f64,
    /// Local inertial number of the layer.
    pub inertial_number: f64,
    /// Layer `sigma_yy`.
    pub pressure: f64,
    /// Layer solid fraction.
    pub solid_fraction: f64,
    /// Layer coordination.
    pub coordination: f64,
    /// `<U_c>`.
    pub elastic_per_contact: f64,
    /// `<T_p>`.
    pub kinetic_per_grain: f64,
    /// `<Gamma_c>`.
    pub gamma_per_contact: f64,
    /// `Gamma~` of the layer.
    pub gamma_tilde: f64,
    /// Eq. 7, total stress.
    pub mu_eq7_total: f64,
    /// Eq. 7, contact stress.
    pub mu_eq7_contact: f64,
    /// `mu_ss`, the first term of Eq. 6 (Eq. 5's form).
    pub mu_ss: f64,
    /// `Z phi <U_c> + 2 phi <T_p>`, measured.
    pub stored_term: f64,
    /// `beta`, measured from the gap over the window: `d ln H / dt / gammadot`.
    pub beta: f64,
}

/// What a transient records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientRecord {
    /// The run.
    pub run: TransientRun,
    /// Grains that flow.
    pub flowing_grains: usize,
    /// Wall grains.
    pub wall_grains: usize,
    /// Strain of the pre-shear (until steady).
    pub preshear_strain: f64,
    /// Wall speed before and after the step.
    pub wall_speed: (f64, f64),
    /// The windows, in time order.
    pub windows: Vec<WindowMeasurement>,
    /// Ledger residual over the record, as a fraction of the dissipation.
    pub energy_residual_fraction: f64,
    /// Steps of the whole run.
    pub steps: u64,
}

/// The mean of layer samples.
pub(crate) fn average(samples: &[LayerSample]) -> LayerSample {
    let n = samples.len() as f64;
    let mut mean = LayerSample::default();
    for s in samples {
        mean.bottom += s.bottom / n;
        mean.top += s.top / n;
        mean.volume += s.volume / n;
        mean.contact_stress += s.contact_stress / n;
        mean.kinetic_stress += s.kinetic_stress / n;
        mean.grains += s.grains / n;
        mean.contacts += s.contacts / n;
        mean.solid_volume += s.solid_volume / n;
        mean.shear_rate += s.shear_rate / n;
        mean.velocity += s.velocity / n;
        mean.elastic += s.elastic / n;
        mean.kinetic += s.kinetic / n;
        mean.dissipation += s.dissipation / n;
        mean.sliding += s.sliding / n;
        mean.stiffness += s.stiffness / n;
    }
    mean
}

/// `-F_x / F_y` of the grains on the top wall.
fn wall_friction(sim: &Simulation) -> f64 {
    let Some(walls) = sim.walls() else {
        return f64::NAN;
    };
    let (fx, fy) = sim
        .grains()
        .position
        .iter()
        .enumerate()
        .skip(walls.top_start)
        .fold((0.0, 0.0), |(x, y), (i, _)| {
            let f = sim.force(i);
            (x + f.x, y + f.y)
        });
    -fx / fy
}

/// Shearing between the walls in chunks of 0.25 strain until the last four chunk means of the
/// top wall's friction and of the gap show no significant drift, after `least` strain, or until
/// `limit` strain; resumable chunk by chunk (it serializes whole).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallSettling {
    least: f64,
    limit: f64,
    /// Steps of a chunk, fixed at the start (the nominal rate changes with the gap).
    chunk: u64,
    mu: Vec<f64>,
    gap: Vec<f64>,
    /// Strain sheared so far.
    pub strain: f64,
}

impl WallSettling {
    /// Settling of `sim` between `least` and `limit` strain.
    pub fn new(sim: &Simulation, least: f64, limit: f64) -> Self {
        Self {
            least,
            limit,
            chunk: (0.25 / (sim.shear_rate() * sim.dt())).ceil() as u64,
            mu: Vec::new(),
            gap: Vec::new(),
            strain: 0.0,
        }
    }

    /// Check a settling read from a checkpoint, its chunk within the run's step budget.
    pub fn validate(&self, max_steps: u64) -> Result<(), SimError> {
        if self.chunk == 0 || self.chunk > max_steps || self.mu.len() != self.gap.len() {
            return Err(SimError::Invalid(format!(
                "checkpoint: the settling has chunk = {} (1 to max_steps = {max_steps}), {} \
                 friction and {} gap means (as many of each)",
                self.chunk,
                self.mu.len(),
                self.gap.len()
            )));
        }
        Ok(())
    }

    /// Whether the settling is over.
    pub fn done(&self) -> bool {
        let last = self.mu.len().saturating_sub(4);
        self.strain >= self.limit
            || (self.strain >= self.least
                && self.mu.len() >= 4
                && crate::protocol::shear::steady(&self.mu[last..])
                && crate::protocol::shear::steady(&self.gap[last..]))
    }

    /// Shear one chunk.
    pub fn chunk(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        let (mut m, mut h, mut samples) = (0.0, 0.0, 0.0);
        for s in 0..self.chunk {
            sim.step()?;
            if s % 20 == 0 {
                m += wall_friction(sim);
                h += sim.walls().map_or(f64::NAN, |w| w.gap());
                samples += 1.0;
            }
        }
        self.strain += 0.25;
        self.mu.push(m / samples);
        self.gap.push(h / samples);
        Ok(())
    }
}

/// [`WallSettling`] run to its end; returns the strain sheared.
pub fn settle_walls(sim: &mut Simulation, least: f64, limit: f64) -> Result<f64, SimError> {
    let mut settling = WallSettling::new(sim, least, limit);
    loop {
        settling.chunk(sim)?;
        if settling.done() {
            return Ok(settling.strain);
        }
    }
}

/// Where a transient stands: the pre-shear's settling, or the windows recorded after the step.
/// It serializes whole, so that a checkpoint of the simulation with this state resumes the run
/// bit for bit (at the chunk or window it was written after).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransientState {
    /// The run.
    pub run: TransientRun,
    /// Equivalent diameter of the grains.
    diameter: f64,
    /// Grain density.
    density: f64,
    /// Wall speeds before and after the step.
    wall_speed: (f64, f64),
    /// The gap of the prepared cell less the walls, which the speeds are set for.
    nominal_gap: f64,
    stage: TransientStage,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum TransientStage {
    /// The pre-shear at the slow rate, until steady.
    Preshear(WallSettling),
    /// After the step: the windows so far.
    Record(Recording),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Recording {
    preshear_strain: f64,
    per_window: u64,
    sample_every: u64,
    start_time: f64,
    gap_before: f64,
    windows: Vec<WindowMeasurement>,
}

impl TransientState {
    /// The prepared packing of the preset's grains between walls at the slow rate, and the run
    /// at its start.
    pub fn begin(preset: &Preset, run: &TransientRun) -> Result<(Simulation, Self), SimError> {
        Self::begin_with(preset.law()?, preset, run)
    }

    /// [`TransientState::begin`] with the grains of `preset` made of `law`.
    pub fn begin_with(
        law: impl Into<Law>,
        preset: &Preset,
        run: &TransientRun,
    ) -> Result<(Simulation, Self), SimError> {
        let law: Law = law.into();
        run.validate()?;
        let mut sim = prepare_with(law, preset, run.particles, run.seed, run.dt_fraction)?;
        let thickness = preset.wall_layer(sim.cell().length.y)?;
        let d = equivalent_diameter(&sim);
        let rho = preset.density;
        // Wall speed for a nominal I across the gap: V = I H sqrt(P / rho) / d.
        let gap = sim.cell().length.y - 2.0 * thickness;
        let speed = |inertial: f64| inertial * gap / d / (rho / preset.pressure).sqrt();
        sim.attach_walls(thickness, speed(run.from), preset.pressure)?;
        sim.set_wall_mass_ratio(preset.wall_mass_ratio)?;
        sim.set_global_damping(run.global_damping / preset.time_scale())?;
        sim.set_wall_drag(run.wall_drag / preset.time_scale())?;
        let settling = WallSettling::new(
            &sim,
            run.preshear_strain,
            10.0 * run.preshear_strain.max(1.0),
        );
        let state = Self {
            run: *run,
            diameter: d,
            density: rho,
            wall_speed: (speed(run.from), speed(run.to)),
            nominal_gap: gap,
            stage: TransientStage::Preshear(settling),
        };
        Ok((sim, state))
    }

    /// Check a state read from a checkpoint against its simulation `sim`.
    pub fn validate(&self, sim: &Simulation) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(format!("checkpoint: {message}")));
        self.run.validate()?;
        for (what, value) in [
            ("state.diameter", self.diameter),
            ("state.density", self.density),
            ("state.nominal_gap", self.nominal_gap),
            ("state.wall_speed.0", self.wall_speed.0),
            ("state.wall_speed.1", self.wall_speed.1),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(format!("{what} = {value} must be finite and > 0"));
            }
        }
        if sim.walls().is_none() {
            return invalid("a transient's simulation has walls; this one has none".into());
        }
        match &self.stage {
            TransientStage::Preshear(s) if s.chunk == 0 || s.mu.len() != s.gap.len() => {
                invalid(format!(
                    "state.stage.Preshear: chunk = {}, {} friction and {} gap means",
                    s.chunk,
                    s.mu.len(),
                    s.gap.len()
                ))
            }
            TransientStage::Record(r)
                if r.per_window == 0
                    || r.per_window > self.run.max_steps
                    || r.sample_every == 0
                    || r.windows.len() > self.run.windows =>
            {
                invalid(format!(
                    "state.stage.Record: per_window = {}, sample_every = {}, {} windows of {}",
                    r.per_window,
                    r.sample_every,
                    r.windows.len(),
                    self.run.windows
                ))
            }
            _ => Ok(()),
        }
    }

    /// Whether every window is recorded.
    pub fn finished(&self) -> bool {
        matches!(&self.stage, TransientStage::Record(r) if r.windows.len() >= self.run.windows)
    }

    /// Fraction of the run done (the pre-shear counted at its least strain).
    pub fn progress(&self) -> f64 {
        match &self.stage {
            TransientStage::Preshear(s) => {
                0.5 * (s.strain / self.run.preshear_strain.max(0.25)).min(1.0)
            }
            TransientStage::Record(r) => {
                0.5 + 0.5 * r.windows.len() as f64 / self.run.windows.max(1) as f64
            }
        }
    }

    /// One unit of the run: a chunk of the pre-shear, or one window after the step.
    pub fn advance(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        let (d, rho) = (self.diameter, self.density);
        match &mut self.stage {
            TransientStage::Preshear(settling) => {
                settling.chunk(sim)?;
                if settling.done() {
                    let preshear_strain = settling.strain;
                    let fast = self.wall_speed.1;
                    sim.set_wall_speed(fast)?;
                    sim.open_ledger();
                    sim.restart_sliding_dissipation();
                    let gap = sim.walls().map_or(f64::NAN, |w| w.gap());
                    let duration = self.run.strain * self.nominal_gap / fast;
                    let steps = (duration / sim.dt()).ceil() as u64;
                    let per_window = (steps / self.run.windows as u64).max(1);
                    self.stage = TransientStage::Record(Recording {
                        preshear_strain,
                        per_window,
                        // Dissipation is sampled, not integrated: every other step keeps its
                        // noise low.
                        sample_every: 2.min(per_window),
                        start_time: sim.time(),
                        gap_before: gap,
                        windows: Vec::with_capacity(self.run.windows),
                    });
                }
            }
            TransientStage::Record(r) => {
                if r.windows.len() >= self.run.windows {
                    return Ok(());
                }
                let window_start = sim.time();
                let mut samples = Vec::new();
                for s in 0..r.per_window {
                    // Per-contact records only for the steps that are sampled.
                    sim.set_record_contacts(s % r.sample_every == 0);
                    sim.step()?;
                    if s % r.sample_every == 0 {
                        samples.push(middle(sim, self.run.layer_fraction)?);
                    }
                }
                let layer = average(&samples);
                let gap_after = sim.walls().map_or(f64::NAN, |w| w.gap());
                let length = sim.time() - window_start;
                r.windows.push(WindowMeasurement {
                    time: 0.5 * (window_start + sim.time()) - r.start_time,
                    gap: gap_after,
                    inertial_number: layer.inertial(d, rho),
                    pressure: layer.pressure(),
                    solid_fraction: layer.solid_fraction(),
                    coordination: layer.coordination(),
                    elastic_per_contact: layer.elastic_per_contact(),
                    kinetic_per_grain: layer.kinetic_per_grain(),
                    gamma_per_contact: layer.dissipation_per_contact(),
                    gamma_tilde: layer.gamma_tilde(d, rho),
                    mu_eq7_total: layer.mu_total(),
                    mu_eq7_contact: layer.mu_contact(),
                    mu_ss: layer.mu_eq5(d, rho),
                    stored_term: layer.stored_energy_term(),
                    beta: (gap_after / r.gap_before).ln() / length / layer.shear_rate,
                });
                r.gap_before = gap_after;
            }
        }
        Ok(())
    }

    /// The record of a finished run.
    pub fn record(&self, sim: &Simulation) -> Result<TransientRecord, SimError> {
        let TransientStage::Record(r) = &self.stage else {
            return Err(SimError::Invalid(
                "the transient is still in its pre-shear".into(),
            ));
        };
        if !self.finished() {
            return Err(SimError::Invalid(format!(
                "the transient has recorded {} of its {} windows",
                r.windows.len(),
                self.run.windows
            )));
        }
        let walls = sim
            .walls()
            .ok_or_else(|| SimError::Invalid("walls lost".into()))?;
        Ok(TransientRecord {
            run: self.run,
            flowing_grains: walls.free,
            wall_grains: sim.grains().len() - walls.free,
            preshear_strain: r.preshear_strain,
            wall_speed: self.wall_speed,
            windows: r.windows.clone(),
            energy_residual_fraction: sim.residual_fraction(),
            steps: sim.steps(),
        })
    }
}

/// Run the transient with the preset's grains and record its windows.
pub fn record(preset: &Preset, run: &TransientRun) -> Result<TransientRecord, SimError> {
    let (mut sim, mut state) = TransientState::begin(preset, run)?;
    while !state.finished() {
        state.advance(&mut sim)?;
    }
    state.record(&sim)
}

impl crate::protocol::runner::Unitwise for TransientState {
    fn advance(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        TransientState::advance(self, sim)
    }
    fn finished(&self) -> bool {
        TransientState::finished(self)
    }
    fn progress(&self) -> f64 {
        TransientState::progress(self)
    }
    fn validate(&self, sim: &Simulation) -> Result<(), SimError> {
        TransientState::validate(self, sim)
    }
}
