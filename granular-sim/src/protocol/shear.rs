//! Steady shear in a Lees-Edwards cell at constant normal stress or at constant volume
//! ([`Hold`]), resumable step by step: a fixed transient, shearing on until the steady-state
//! test passes, then block measurements of everything Eqs. 5, 7 and 8 need.

use crate::SimError;
use crate::limits;
use crate::measure::summary::{
    BlockMeans, BlockRow, PROFILE_LAYERS, ProfileRow, ShearSummary, summary_from_blocks,
};
use crate::presets::{Preset, PresetName};
use crate::protocol::prepare::{bring_to_solid_fraction, equivalent_diameter};
use crate::simulation::{Confinement, PressureControl, Simulation, Velocities};
use serde::Serialize;

/// A steady-shear run in reduced units (P = 1 target, grain density and small diameter from the
/// preset).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ShearRun {
    /// Number of grains.
    pub particles: usize,
    /// Target inertial number.
    pub inertial: f64,
    /// Strain before measuring (transient).
    pub transient_strain: f64,
    /// Strain measured over.
    pub strain: f64,
    /// Blocks for the block averages.
    pub blocks: usize,
    /// Packing seed.
    pub seed: u64,
    /// Time step as a fraction of the contact time at the confining pressure.
    pub dt_fraction: f64,
    /// The most steps the run may take ([`limits::DEFAULT_MAX_STEPS`] unless raised): a run
    /// that could take more is refused before it starts, and stopped if it reaches it.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// Whether the contacts book the energy ledger (default true). Off, the run evaluates forces
    /// only and reports none of what needs it: Eq. 5 and its parts (Eq. 8), the dissipation
    /// per contact, the stored energy per contact, the pressure control's work, the residual
    /// (`NaN` in the summary, `null` in its JSON).
    #[serde(default = "on", skip_serializing_if = "is_on")]
    pub ledger: bool,
}

fn default_max_steps() -> u64 {
    limits::DEFAULT_MAX_STEPS
}

fn on() -> bool {
    true
}

fn is_on(ledger: &bool) -> bool {
    *ledger
}

impl ShearRun {
    /// The longest strain the settling stage may take before the measurement starts anyway.
    pub fn settle_limit(&self) -> f64 {
        self.transient_strain.max(1.0) * 10.0
    }

    /// Steps per unit strain of this run with `preset`, before its packing is made: the shear
    /// rate of [`ShearState::begin`] from the mixture's equivalent diameter, the time step of
    /// [`crate::protocol::prepare::prepare`].
    pub fn steps_per_strain(&self, preset: &Preset) -> f64 {
        let d = crate::protocol::prepare::mixture_diameter(preset, self.particles, self.seed);
        let shear_rate = self.inertial / d * (preset.pressure / preset.density).sqrt();
        let dt = self.dt_fraction * crate::protocol::prepare::contact_time(preset, preset.pressure);
        1.0 / (shear_rate * dt)
    }

    /// Check every value against its limit, with `steps_per_strain` at the run's shear rate
    /// and time step: the grain count against the memory it needs, the blocks against
    /// [`limits::check_blocks`], the longest the run can take against `max_steps`.
    pub fn check(&self, steps_per_strain: f64) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(message));
        if self.particles < 10 {
            return invalid(format!(
                "particles = {} (--particles): at least 10 grains are needed",
                self.particles
            ));
        }
        limits::check_particles(self.particles, limits::available_memory())?;
        if !(self.inertial.is_finite() && self.inertial > 0.0) {
            return invalid(format!(
                "inertial = {} (--inertial): the inertial number must be positive",
                self.inertial
            ));
        }
        if !(self.transient_strain.is_finite() && self.transient_strain >= 0.0) {
            return invalid(format!(
                "transient_strain = {} must be finite and >= 0",
                self.transient_strain
            ));
        }
        if !(self.dt_fraction.is_finite() && self.dt_fraction > 0.0 && self.dt_fraction <= 0.1) {
            return invalid(format!(
                "dt_fraction = {} (--dt-fraction) must lie in (0, 0.1]",
                self.dt_fraction
            ));
        }
        limits::check_blocks(
            self.strain,
            self.blocks,
            steps_per_strain,
            &format!(
                "inertial = {} (--inertial) and dt_fraction = {} (--dt-fraction)",
                limits::show(self.inertial),
                limits::show(self.dt_fraction)
            ),
        )?;
        let longest = self.transient_strain + self.settle_limit() + self.strain;
        limits::check_steps(
            longest * steps_per_strain,
            self.max_steps,
            &format!(
                "transient strain {} + settling up to {} + strain {}, at {steps_per_strain:.3e} \
                 steps per unit strain",
                self.transient_strain,
                self.settle_limit(),
                self.strain
            ),
        )
    }
}

/// Least-squares slope of `v_x` against `y`.
fn profile_slope(position: &[granular_core::Vector], velocity: &[granular_core::Vector]) -> f64 {
    let n = position.len() as f64;
    let my = position.iter().map(|p| p.y).sum::<f64>() / n;
    let mv = velocity.iter().map(|v| v.x).sum::<f64>() / n;
    let sxy: f64 = position
        .iter()
        .zip(velocity)
        .map(|(p, v)| (p.y - my) * (v.x - mv))
        .sum();
    let sxx: f64 = position.iter().map(|p| (p.y - my).powi(2)).sum();
    sxy / sxx
}

/// Whether a series has no significant drift: the least-squares slope over its index is within
/// two standard errors of zero (standard error from the residual scatter).
pub fn steady(series: &[f64]) -> bool {
    let n = series.len();
    if n < 3 {
        return false;
    }
    let nf = n as f64;
    let mx = (nf - 1.0) / 2.0;
    let my = series.iter().sum::<f64>() / nf;
    let sxx: f64 = (0..n).map(|i| (i as f64 - mx).powi(2)).sum();
    let slope = (0..n)
        .map(|i| (i as f64 - mx) * (series[i] - my))
        .sum::<f64>()
        / sxx;
    let residual: f64 = (0..n)
        .map(|i| (series[i] - my - slope * (i as f64 - mx)).powi(2))
        .sum();
    let error = (residual / (nf - 2.0) / sxx).sqrt();
    slope.abs() <= 2.0 * error
}

/// What a Lees-Edwards shear run holds fixed while it shears.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub enum Hold {
    /// The normal stress `sigma_yy` at the preset's pressure: the cell height follows it
    /// (the paper's protocol).
    #[default]
    Pressure,
    /// The volume: no control, the pressure measured. At `solid_fraction` when given (the
    /// prepared packing brought to it by [`bring_to_solid_fraction`] first), else at the
    /// prepared packing's own. The shear rate is the one that gives the run's inertial number
    /// at the preset's pressure; the inertial number reported is the measured one.
    Volume {
        /// The solid fraction to hold, or `None` for the prepared packing's.
        solid_fraction: Option<f64>,
    },
}

impl Hold {
    /// Whether this holds the pressure (the default, written in no checkpoint).
    pub fn is_pressure(&self) -> bool {
        *self == Hold::Pressure
    }
}

/// Where a shear run stands: which stage, and every running sum of it, so that a checkpoint of
/// the simulation with this state resumes the run bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShearState {
    /// The run.
    pub run: ShearRun,
    /// The preset the run was made of (absent from checkpoints of granular 0.1.0).
    #[serde(default)]
    pub preset: Option<PresetName>,
    /// Imposed shear rate.
    pub shear_rate: f64,
    /// What the run holds fixed (the pressure in checkpoints written before it was kept).
    #[serde(default, skip_serializing_if = "Hold::is_pressure")]
    pub hold: Hold,
    /// Equivalent diameter.
    pub diameter: f64,
    /// Grain density.
    pub density: f64,
    /// The stage.
    pub stage: Stage,
    transient_steps: u64,
    done: u64,
    chunk: u64,
    chunk_sums: SettleSums,
    settle_mu: Vec<f64>,
    settle_phi: Vec<f64>,
    settled_strain: f64,
    settle_limit: f64,
    per_block: u64,
    sample_every: u64,
    blocks: Vec<BlockRow>,
    sums: SampleSums,
    samples: f64,
    block_start: BlockStart,
    measured_steps: u64,
    /// The step count at which the run has spent its budget, `max_steps` after it began.
    #[serde(default = "no_step_limit")]
    last_step: u64,
    /// Layer profiles summed over the samples of the measurement.
    profile: Vec<ProfileRow>,
    /// Wall-clock seconds spent measuring (for the throughput), summed over resumptions.
    pub measuring_seconds: f64,
}

/// A checkpoint written before runs had a budget has none.
fn no_step_limit() -> u64 {
    u64::MAX
}

/// The stage of a shear run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum Stage {
    /// The fixed transient strain.
    Transient,
    /// Shearing on until the steady-state test passes.
    Settling,
    /// Block averages.
    Measuring,
    /// Finished.
    Done,
}

/// A block's sums over its samples (means by [`SampleSums::mean`]); a checkpoint stores them
/// as an array in declaration order (checkpoints written before `mean_stress` was summed hold
/// the first ten, and their block in progress reports no mean stress).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<f64>", into = "Vec<f64>")]
struct SampleSums {
    /// `sigma_yy` (total).
    pressure: f64,
    /// `-sigma_yx` (total).
    shear_stress: f64,
    /// `-sigma_yx` of the contacts.
    contact_shear_stress: f64,
    /// `sigma_yy` of the contacts.
    contact_pressure: f64,
    /// Coordination `2 N_c / N`.
    coordination: f64,
    /// Solid fraction.
    solid_fraction: f64,
    /// Kinetic energy per grain relative to the flow.
    kinetic_per_grain: f64,
    /// Elastic energy per contact.
    elastic_per_contact: f64,
    /// Coordination without rattlers.
    coordination_nonrattler: f64,
    /// Slope of `v_x` against `y`.
    profile_slope: f64,
    /// The mean stress `tr(sigma) / 3` (total).
    mean_stress: f64,
}

impl TryFrom<Vec<f64>> for SampleSums {
    type Error = String;
    fn try_from(values: Vec<f64>) -> Result<Self, String> {
        let at = |k: usize| values[k];
        let mean_stress = match values.len() {
            11 => at(10),
            10 => f64::NAN,
            n => return Err(format!("a block's sums hold {n} values, not 10 or 11")),
        };
        Ok(Self {
            pressure: at(0),
            shear_stress: at(1),
            contact_shear_stress: at(2),
            contact_pressure: at(3),
            coordination: at(4),
            solid_fraction: at(5),
            kinetic_per_grain: at(6),
            elastic_per_contact: at(7),
            coordination_nonrattler: at(8),
            profile_slope: at(9),
            mean_stress,
        })
    }
}

impl From<SampleSums> for Vec<f64> {
    fn from(s: SampleSums) -> Self {
        vec![
            s.pressure,
            s.shear_stress,
            s.contact_shear_stress,
            s.contact_pressure,
            s.coordination,
            s.solid_fraction,
            s.kinetic_per_grain,
            s.elastic_per_contact,
            s.coordination_nonrattler,
            s.profile_slope,
            s.mean_stress,
        ]
    }
}

/// Sums over the samples of one settling chunk; an array `[friction, solid fraction,
/// samples]` in a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(from = "[f64; 3]", into = "[f64; 3]")]
struct SettleSums {
    /// `-sigma_yx / sigma_yy`.
    friction: f64,
    /// Solid fraction.
    solid_fraction: f64,
    /// Samples summed.
    samples: f64,
}

impl From<[f64; 3]> for SettleSums {
    fn from([friction, solid_fraction, samples]: [f64; 3]) -> Self {
        Self {
            friction,
            solid_fraction,
            samples,
        }
    }
}

impl From<SettleSums> for [f64; 3] {
    fn from(s: SettleSums) -> Self {
        [s.friction, s.solid_fraction, s.samples]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
struct BlockStart {
    ledger: granular_core::EnergyLedger,
    time: f64,
    height: f64,
    sliding: f64,
    #[serde(default)]
    pressure_work: f64,
}

impl ShearState {
    /// Switch `sim` to shear at `run.inertial` under the constant normal stress of `preset`.
    pub fn begin(sim: &mut Simulation, run: &ShearRun, preset: &Preset) -> Result<Self, SimError> {
        Self::begin_held(sim, run, preset, Hold::Pressure)
    }

    /// Switch `sim` to shear at the rate of `run.inertial` at the preset's pressure, holding
    /// what `hold` says: the normal stress ([`ShearState::begin`]) or the volume, at a solid
    /// fraction reached first when `hold` gives one.
    pub fn begin_held(
        sim: &mut Simulation,
        run: &ShearRun,
        preset: &Preset,
        hold: Hold,
    ) -> Result<Self, SimError> {
        sim.set_ledger(run.ledger);
        if !(run.inertial.is_finite() && run.inertial > 0.0) {
            return Err(SimError::Invalid(format!(
                "inertial = {} (--inertial): the inertial number must be positive",
                run.inertial
            )));
        }
        if run.particles != sim.grains().len() {
            return Err(SimError::Invalid(format!(
                "particles = {} (--particles) but the simulation holds {} grains",
                run.particles,
                sim.grains().len()
            )));
        }
        let d = equivalent_diameter(sim);
        let shear_rate = run.inertial / d * (preset.pressure / preset.density).sqrt();
        run.check(1.0 / (shear_rate * sim.dt()))?;
        if let Hold::Volume {
            solid_fraction: Some(target),
        } = hold
        {
            sim.set_pressure_control(None)?;
            bring_to_solid_fraction(sim, preset, target, run.max_steps)?;
        }
        // Keep the velocities relative to the flow, and switch the flow to the new rate.
        sim.set_shear_rate(shear_rate, Velocities::RelativeToFlow)?;
        // The cell height relaxes to the pressure over a strain of about one.
        sim.set_pressure_control(match hold {
            Hold::Pressure => Some(PressureControl {
                target: preset.pressure,
                rate: shear_rate.max(0.05 / preset.time_scale()),
                confinement: Confinement::Normal,
                max_strain: preset.control_strain_limit(),
            }),
            Hold::Volume { .. } => None,
        })?;
        let per_block = ((run.strain / run.blocks as f64) / (shear_rate * sim.dt())).ceil() as u64;
        Ok(Self {
            run: *run,
            preset: preset.name,
            shear_rate,
            hold,
            diameter: d,
            density: preset.density,
            stage: Stage::Transient,
            transient_steps: (run.transient_strain / (shear_rate * sim.dt())).ceil() as u64,
            done: 0,
            chunk: (0.25 / (shear_rate * sim.dt())).ceil() as u64,
            chunk_sums: SettleSums::default(),
            settle_mu: Vec::new(),
            settle_phi: Vec::new(),
            settled_strain: 0.0,
            settle_limit: run.settle_limit(),
            per_block,
            sample_every: (per_block / limits::SAMPLES_PER_BLOCK).max(1),
            last_step: sim.steps().saturating_add(run.max_steps),
            blocks: Vec::new(),
            sums: SampleSums::default(),
            samples: 0.0,
            block_start: BlockStart::default(),
            measured_steps: 0,
            profile: Vec::new(),
            measuring_seconds: 0.0,
        })
    }

    /// Check a state read from a checkpoint against its simulation `sim`: the run's values
    /// against their limits, every counter positive where the stage divides by it or counts
    /// up to it, the sums' lengths against the run.
    pub fn validate(&self, sim: &Simulation) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(format!("checkpoint: {message}")));
        for (what, value) in [
            ("state.shear_rate", self.shear_rate),
            ("state.diameter", self.diameter),
            ("state.density", self.density),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(format!("{what} = {value} must be finite and > 0"));
            }
        }
        if self.run.particles != sim.free() {
            return invalid(format!(
                "state.run.particles = {} but the simulation holds {} flowing grains",
                self.run.particles,
                sim.free()
            ));
        }
        self.run.check(1.0 / (self.shear_rate * sim.dt()))?;
        if let Hold::Volume {
            solid_fraction: Some(phi),
        } = self.hold
        {
            crate::protocol::prepare::check_solid_fraction(phi)
                .map_err(|e| SimError::Invalid(format!("checkpoint: state.hold: {e}")))?;
        }
        if self.hold.is_pressure() != sim.pressure_control().is_some() {
            return invalid(format!(
                "state.hold = {:?} but the simulation's pressure control is {:?}",
                self.hold,
                sim.pressure_control()
            ));
        }
        for (what, value) in [
            ("state.per_block", self.per_block),
            ("state.sample_every", self.sample_every),
            ("state.chunk", self.chunk),
        ] {
            if value == 0 {
                return invalid(format!("{what} = 0 must be at least 1"));
            }
        }
        let limit = match self.stage {
            Stage::Transient => self.transient_steps,
            Stage::Settling => self.chunk,
            Stage::Measuring => self.per_block,
            Stage::Done => u64::MAX,
        };
        if self.done > limit {
            return invalid(format!(
                "state.done = {} is past the {limit} steps of stage {:?}",
                self.done, self.stage
            ));
        }
        if self.settle_mu.len() != self.settle_phi.len() {
            return invalid(format!(
                "state.settle_mu holds {} chunks but state.settle_phi {}",
                self.settle_mu.len(),
                self.settle_phi.len()
            ));
        }
        let finished = self.blocks.len() == self.run.blocks;
        if self.blocks.len() > self.run.blocks || finished != (self.stage == Stage::Done) {
            return invalid(format!(
                "state.blocks holds {} blocks of {} in stage {:?}",
                self.blocks.len(),
                self.run.blocks,
                self.stage
            ));
        }
        if self.profile.len() > PROFILE_LAYERS {
            return invalid(format!(
                "state.profile holds {} layers, more than the {PROFILE_LAYERS} measured",
                self.profile.len()
            ));
        }
        if !(self.samples.is_finite() && self.samples >= 0.0) {
            return invalid(format!("state.samples = {} must be >= 0", self.samples));
        }
        Ok(())
    }

    /// Fraction of the run done (the settling stage counted at its least length).
    pub fn progress(&self) -> f64 {
        let strain = self.run.transient_strain + 1.0 + self.run.strain;
        let done = match self.stage {
            Stage::Transient => {
                self.done as f64 / self.transient_steps.max(1) as f64 * self.run.transient_strain
            }
            Stage::Settling => self.run.transient_strain + self.settled_strain.min(1.0),
            Stage::Measuring => {
                self.run.transient_strain
                    + 1.0
                    + self.run.strain
                        * (self.blocks.len() as f64 + self.done as f64 / self.per_block as f64)
                        / self.run.blocks as f64
            }
            Stage::Done => strain,
        };
        (done / strain).clamp(0.0, 1.0)
    }

    /// One step of the run and its bookkeeping.
    pub fn advance(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        if sim.steps() >= self.last_step && self.stage != Stage::Done {
            return Err(SimError::Invalid(format!(
                "the run reached its budget of max_steps = {} (--max-steps) at step {} in \
                 stage {:?}",
                self.run.max_steps,
                sim.steps(),
                self.stage
            )));
        }
        match self.stage {
            Stage::Transient => {
                if self.done >= self.transient_steps {
                    self.stage = Stage::Settling;
                    self.done = 0;
                    return Ok(());
                }
                sim.step()?;
                self.done += 1;
            }
            Stage::Settling => {
                sim.step()?;
                if self.done % 20 == 0 {
                    let stress = sim.stress();
                    let sums = &mut self.chunk_sums;
                    sums.friction += -stress[(1, 0)] / stress[(1, 1)];
                    sums.solid_fraction += sim.grains().solid_volume() / sim.cell().volume();
                    sums.samples += 1.0;
                }
                self.done += 1;
                if self.done == self.chunk {
                    let c = self.chunk_sums;
                    self.settle_mu.push(c.friction / c.samples);
                    self.settle_phi.push(c.solid_fraction / c.samples);
                    self.chunk_sums = SettleSums::default();
                    self.done = 0;
                    self.settled_strain += 0.25;
                    let last = self.settle_mu.len().saturating_sub(4);
                    if self.settled_strain >= self.settle_limit
                        || (self.settle_mu.len() >= 4
                            && steady(&self.settle_mu[last..])
                            && steady(&self.settle_phi[last..]))
                    {
                        self.stage = Stage::Measuring;
                        sim.open_ledger();
                        self.open_block(sim);
                    }
                }
            }
            Stage::Measuring => {
                // Per-contact records only for the steps that are sampled.
                sim.set_record_contacts(self.done % self.sample_every == 0);
                sim.step()?;
                self.measured_steps += 1;
                if self.done % self.sample_every == 0 {
                    self.sample(sim)?;
                }
                self.done += 1;
                if self.done == self.per_block {
                    self.close_block(sim);
                    if self.blocks.len() == self.run.blocks {
                        self.stage = Stage::Done;
                    } else {
                        self.open_block(sim);
                    }
                }
            }
            Stage::Done => {}
        }
        Ok(())
    }

    fn open_block(&mut self, sim: &Simulation) {
        self.block_start = BlockStart {
            ledger: *sim.ledger(),
            time: sim.time(),
            height: sim.cell().length.y,
            sliding: sim.sliding_dissipation(),
            pressure_work: sim.pressure_work(),
        };
        self.sums = SampleSums::default();
        self.samples = 0.0;
        self.done = 0;
    }

    fn sample(&mut self, sim: &Simulation) -> Result<(), SimError> {
        let stress = sim.stress();
        let contact = sim.contact_sums();
        let volume = sim.cell().volume();
        let (translation, rotation) = sim.kinetic_energy();
        let sums = &mut self.sums;
        sums.pressure += stress[(1, 1)];
        sums.mean_stress += stress.trace() / 3.0;
        sums.shear_stress += -stress[(1, 0)];
        sums.contact_shear_stress += -contact.stress[(1, 0)] / volume;
        sums.contact_pressure += contact.stress[(1, 1)] / volume;
        sums.coordination += 2.0 * contact.contacts as f64 / sim.grains().len() as f64;
        sums.solid_fraction += sim.grains().solid_volume() / volume;
        sums.kinetic_per_grain += (translation + rotation) / sim.grains().len() as f64;
        sums.coordination_nonrattler += sim.coordination_without_rattlers();
        sums.profile_slope += profile_slope(&sim.grains().position, &sim.grains().velocity);
        sums.elastic_per_contact += if contact.contacts > 0 {
            (contact.ledger.normal_elastic + contact.ledger.tangential_elastic)
                / contact.contacts as f64
        } else {
            0.0
        };
        self.samples += 1.0;
        let layers = crate::measure::layers::profile(sim, PROFILE_LAYERS)?;
        if self.profile.is_empty() {
            self.profile = vec![ProfileRow::default(); layers.len()];
        }
        for (row, layer) in self.profile.iter_mut().zip(&layers) {
            row.add(layer);
        }
        Ok(())
    }

    /// The layer profiles averaged over the measurement.
    pub fn profile(&self) -> Vec<ProfileRow> {
        self.profile.iter().map(ProfileRow::mean).collect()
    }

    fn close_block(&mut self, sim: &Simulation) {
        let start = &self.block_start;
        let duration = sim.time() - start.time;
        let l = &sim.ledger();
        // Eq. 8: sliding is the tangential work of contacts at the Coulomb limit; the rest of
        // the dissipation is viscous. (The ledger's own channels follow LAMMPS's force split,
        // in which the Coulomb channel turns negative when the tangential dashpot alone
        // exceeds the limit: see ContactLedger::coulomb_sliding.)
        // Without the ledger nothing it gives is reported: NaN.
        let booked = |x: f64| if sim.ledger_on() { x } else { f64::NAN };
        let stiffness = booked((l.stiffness_change - start.ledger.stiffness_change) / duration);
        let total = booked((l.dissipated() - start.ledger.dissipated()) / duration - stiffness);
        let sliding = booked((sim.sliding_dissipation() - start.sliding) / duration);
        let (sums, n) = (&self.sums, self.samples);
        let mean = |sum: f64| sum / n;
        let (p, phi) = (mean(sums.pressure), mean(sums.solid_fraction));
        let control = -booked(sim.pressure_work() - start.pressure_work)
            / duration
            / (self.shear_rate * p * sim.grains().solid_volume() / phi);
        self.blocks.push(BlockRow::new(&BlockMeans {
            shear_rate: self.shear_rate,
            diameter: self.diameter,
            density: self.density,
            grains: sim.grains().len(),
            pressure: p,
            mean_stress: mean(sums.mean_stress),
            shear_stress: mean(sums.shear_stress),
            contact_shear_stress: mean(sums.contact_shear_stress),
            contact_pressure: mean(sums.contact_pressure),
            coordination: mean(sums.coordination),
            solid_fraction: phi,
            kinetic_per_grain: mean(sums.kinetic_per_grain),
            elastic_per_contact: booked(mean(sums.elastic_per_contact)),
            coordination_nonrattler: mean(sums.coordination_nonrattler),
            velocity_profile_slope: mean(sums.profile_slope),
            dissipation: total,
            sliding,
            stiffness,
            pressure_control: control,
            beta: (sim.cell().length.y / start.height).ln() / (duration * self.shear_rate),
        }));
    }

    /// The summary of a finished run.
    pub fn summary(&self, sim: &Simulation) -> Result<ShearSummary, SimError> {
        if self.stage != Stage::Done {
            return Err(SimError::Invalid(format!(
                "the run is not finished (stage {:?})",
                self.stage
            )));
        }
        Ok(summary_from_blocks(
            &self.blocks,
            sim.free(),
            self.shear_rate,
            self.run.strain,
            self.run.transient_strain + self.settled_strain,
            sim.steps(),
            self.measured_steps as f64 * sim.grains().len() as f64
                / self.measuring_seconds.max(1e-9),
            if sim.ledger_on() {
                sim.residual_fraction()
            } else {
                f64::NAN
            },
        ))
    }
}

impl ShearState {
    /// The blocks measured so far, in order.
    pub fn blocks(&self) -> &[BlockRow] {
        &self.blocks
    }
}

/// Shear at `run.inertial` under the constant normal stress of `preset` and measure.
pub fn shear(
    sim: &mut Simulation,
    run: &ShearRun,
    preset: &Preset,
) -> Result<ShearSummary, SimError> {
    shear_held(sim, run, preset, Hold::Pressure)
}

/// Shear at the rate of `run.inertial` at the preset's pressure, holding what `hold` says, and
/// measure.
pub fn shear_held(
    sim: &mut Simulation,
    run: &ShearRun,
    preset: &Preset,
    hold: Hold,
) -> Result<ShearSummary, SimError> {
    let mut state = ShearState::begin_held(sim, run, preset, hold)?;
    let mut clock = std::time::Instant::now();
    while state.stage != Stage::Done {
        let measuring = state.stage == Stage::Measuring;
        state.advance(sim)?;
        if !measuring && state.stage == Stage::Measuring {
            clock = std::time::Instant::now();
        }
    }
    state.measuring_seconds = clock.elapsed().as_secs_f64();
    state.summary(sim)
}

#[cfg(test)]
mod tests {
    use super::steady;

    #[test]
    fn steady_state_test_sees_drift_and_not_noise() {
        assert!(steady(&[0.40, 0.41, 0.39, 0.405]));
        assert!(!steady(&[0.30, 0.34, 0.38, 0.42]));
        assert!(!steady(&[0.4, 0.4]));
    }
}
