//! Preparing a packing at the confining pressure and shearing it in a Lees-Edwards cell at
//! constant normal stress, with the measurements Eqs. 5, 7 and 8 need.

use crate::SimError;
use crate::packing::{bidisperse, random_loose, spatial_order};
use crate::presets::Preset;
use crate::simulation::{Confinement, PressureControl, Simulation, Velocities};
use granular_core::{DampingModel, NormalModel, TangentialModel};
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
}

/// A mean and its standard error over blocks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Mean over blocks.
    pub mean: f64,
    /// Standard error of the mean (block standard deviation / sqrt(blocks)).
    pub error: f64,
}

/// Mean and standard error of block values.
pub fn estimate(values: &[f64]) -> Estimate {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    Estimate {
        mean,
        error: (variance / n).sqrt(),
    }
}

/// Block-averaged steady-state measurements.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShearSummary {
    /// Inertial number `gammadot d / sqrt(P / rho)` with the measured P.
    pub inertial_number: Estimate,
    /// `sigma_yy` (contact + kinetic).
    pub pressure: Estimate,
    /// Imposed shear rate.
    pub shear_rate: f64,
    /// Solid fraction.
    pub solid_fraction: Estimate,
    /// Coordination `2 N_c / N`.
    pub coordination: Estimate,
    /// Coordination without rattlers (grains with fewer than 2 contacts, removed repeatedly).
    pub coordination_nonrattler: Estimate,
    /// Rate of dilatation `(d ln Ly / dt) / gammadot` (0 in steady state).
    pub beta: Estimate,
    /// Least-squares slope of `v_x` against `y` over all grains, averaged over the samples: the
    /// shear rate the grains actually have.
    pub velocity_profile_slope: Estimate,
    /// `-sigma_yx / sigma_yy`, contact stress only.
    pub mu_eq7_contact: Estimate,
    /// `-sigma_yx / sigma_yy`, total stress.
    pub mu_eq7_total: Estimate,
    /// Eq. 5, `(Z phi / I) <Gamma_c> / Gamma~`, with `Gamma_c` the net energy a contact takes
    /// from the flow: its dissipation less the work its stiffness change does on the tangential
    /// spring (the ledger's `stiffness_change`, an energy source of the Hertz-scaled spring).
    pub mu_eq5: Estimate,
    /// `mu_eq5 - mu_eq7_total` block by block: its error is that of the difference, smaller than
    /// the two errors combined because both follow the same fluctuations.
    pub mu_eq5_minus_eq7: Estimate,
    /// The pressure control's work in Eq. 5's form, `-W_p / (gammadot sigma_yy V t)`: what the
    /// control takes out of the flow, so that Eq. 7 = Eq. 5 + this, up to the ledger residual.
    pub mu_pressure_control: Estimate,
    /// `mu_eq5 + mu_pressure_control - mu_eq7_total` block by block: what the energy balance
    /// leaves unexplained (the integrator's residual, in Eq. 5's form).
    pub mu_unexplained: Estimate,
    /// `mu_eq7_total - mu_eq7_contact` block by block: what the kinetic stress adds.
    pub mu_kinetic: Estimate,
    /// The stiffness-change work in Eq. 5's form (`mu_eq5 + mu_stiffness` is Eq. 5 with the
    /// dissipation alone).
    pub mu_stiffness: Estimate,
    /// Eq. 8, viscous part: the net contact loss but that of sliding contacts.
    pub mu_n: Estimate,
    /// Eq. 8, sliding part: the tangential work of contacts at the Coulomb limit.
    pub mu_s: Estimate,
    /// `Gamma~ = pi d^2 sigma_yy^(3/2) / (3 sqrt(rho))`.
    pub gamma_tilde: Estimate,
    /// Viscous dissipation rate per contact (total less sliding).
    pub gamma_n_per_contact: Estimate,
    /// Sliding dissipation rate per contact (tangential work at the Coulomb limit).
    pub gamma_s_per_contact: Estimate,
    /// Kinetic energy per grain relative to the mean flow, `<T_p>`.
    pub kinetic_per_grain: Estimate,
    /// Elastic energy per contact, `<U_c>`.
    pub elastic_per_contact: Estimate,
    /// Strain measured over.
    pub strain: f64,
    /// Strain sheared before measuring: the fixed transient plus what the steady-state test
    /// needed.
    pub transient_strain: f64,
    /// Steps of the whole run.
    pub steps: u64,
    /// Whole-run throughput.
    pub particle_steps_per_second: f64,
    /// Ledger residual over the measurement, as a fraction of the dissipation.
    pub energy_residual_fraction: f64,
}

/// Contact time of a Hertz contact of the preset's small grains at the confining pressure
/// (overlap `(P d^2 / (k_n sqrt(R)))^(2/3)`): `pi / omega`, `omega^2 = (3/2) k_n sqrt(R delta) / m_eff`.
pub fn contact_time(preset: &Preset, pressure: f64) -> f64 {
    let d = preset.small_diameter;
    let r = 0.25 * d;
    let m = preset.density * core::f64::consts::PI * d * d * d / 12.0;
    let k = preset.parameters.kn;
    let overlap = (pressure * d * d / (k * r.sqrt())).powf(2.0 / 3.0);
    core::f64::consts::PI / (1.5 * k * (r * overlap).sqrt() / m).sqrt()
}

/// Equivalent diameter `(6 V_s / (pi N))^(1/3)` (docs/physics.md §1).
pub fn equivalent_diameter<N, D, T: TangentialModel>(sim: &Simulation<N, D, T>) -> f64 {
    (6.0 * sim.grains().solid_volume() / (core::f64::consts::PI * sim.grains().len() as f64)).cbrt()
}

/// A random loose packing of the preset's bidisperse grains, compressed isotropically to
/// `P = 1` with global damping until the mean stress is within 1% of it and the grains are
/// nearly at rest (kinetic energy per grain below 1e-6 P d^3).
pub fn prepare(
    preset: &Preset,
    particles: usize,
    seed: u64,
    dt_fraction: f64,
) -> Result<
    Simulation<granular_core::Hertz, granular_core::Viscoelastic, granular_core::HistorySpring>,
    SimError,
> {
    if particles < 10 {
        return Err(SimError::Invalid(format!(
            "--particles {particles}: at least 10 grains are needed"
        )));
    }
    let diameters = bidisperse(particles, preset.small_diameter, preset.large_diameter);
    let (cell, grains) = random_loose(&diameters, preset.density, 0.3, seed)?;
    // Spatial order, on bins of the neighbour search's size: the compression is affine and the
    // shear moves rows of grains as one, so neighbours stay close in memory through the run.
    let grains = spatial_order(&cell, &grains, 2.0 * preset.large_diameter);
    let dt = dt_fraction * contact_time(preset, 1.0);
    let mut sim = Simulation::new(preset.law()?, cell, grains, dt, 0.1 * preset.small_diameter)?;
    // Relaxation over ~ 20 contact times per unit of relative pressure error.
    sim.set_pressure_control(Some(PressureControl {
        target: 1.0,
        rate: 1.0 / (20.0 * contact_time(preset, 1.0)),
        confinement: Confinement::Isotropic,
    }))?;
    sim.set_global_damping(1.0 / (5.0 * contact_time(preset, 1.0)))?;
    let budget = (2e4 / dt_fraction) as u64;
    let mut settled = 0;
    for _ in 0..budget {
        sim.step()?;
        if sim.steps() % 100 == 0 {
            let pressure = sim.stress().trace() / 3.0;
            let (translation, rotation) = sim.kinetic_energy();
            let quiet = (translation + rotation) / (particles as f64) < 1e-6;
            settled = if (pressure - 1.0).abs() < 0.01 && quiet {
                settled + 1
            } else {
                0
            };
            if settled >= 5 {
                sim.set_global_damping(0.0)?;
                sim.set_pressure_control(None)?;
                return Ok(sim);
            }
        }
    }
    Err(SimError::Invalid(format!(
        "the packing did not settle at P = 1 within {budget} steps"
    )))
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

/// Layers of the measured profiles.
pub const PROFILE_LAYERS: usize = 10;

/// One layer of a profile along y: sums over samples until [`ProfileRow::mean`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct ProfileRow {
    /// Height of the layer's middle.
    pub y: f64,
    /// Mean `v_x`.
    pub velocity: f64,
    /// Local shear rate.
    pub shear_rate: f64,
    /// Solid fraction.
    pub solid_fraction: f64,
    /// Coordination.
    pub coordination: f64,
    /// `sigma_yy` (total).
    pub pressure: f64,
    /// `-sigma_yx` (total).
    pub shear_stress: f64,
    /// Samples summed.
    pub samples: f64,
}

impl ProfileRow {
    /// Add one sample of the layer.
    pub fn add(&mut self, layer: &crate::layers::LayerSample) {
        let stress = layer.stress();
        self.y += 0.5 * (layer.bottom + layer.top);
        self.velocity += layer.velocity;
        self.shear_rate += layer.shear_rate;
        self.solid_fraction += layer.solid_fraction();
        self.coordination += layer.coordination();
        self.pressure += stress[(1, 1)];
        self.shear_stress += -stress[(1, 0)];
        self.samples += 1.0;
    }

    /// The means of the samples added.
    pub fn mean(&self) -> Self {
        let n = self.samples.max(1.0);
        Self {
            y: self.y / n,
            velocity: self.velocity / n,
            shear_rate: self.shear_rate / n,
            solid_fraction: self.solid_fraction / n,
            coordination: self.coordination / n,
            pressure: self.pressure / n,
            shear_stress: self.shear_stress / n,
            samples: self.samples,
        }
    }
}

/// Where a shear run stands: which stage, and every running sum of it, so that a checkpoint of
/// the simulation with this state resumes the run bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShearState {
    /// The run.
    pub run: ShearRun,
    /// Imposed shear rate.
    pub shear_rate: f64,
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
    /// Layer profiles summed over the samples of the measurement.
    profile: Vec<ProfileRow>,
    /// Wall-clock seconds spent measuring (for the throughput), summed over resumptions.
    pub measuring_seconds: f64,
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
/// as an array in declaration order.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(from = "[f64; 10]", into = "[f64; 10]")]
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
}

impl From<[f64; 10]> for SampleSums {
    fn from(
        [
            pressure,
            shear_stress,
            contact_shear_stress,
            contact_pressure,
            coordination,
            solid_fraction,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            profile_slope,
        ]: [f64; 10],
    ) -> Self {
        Self {
            pressure,
            shear_stress,
            contact_shear_stress,
            contact_pressure,
            coordination,
            solid_fraction,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            profile_slope,
        }
    }
}

impl From<SampleSums> for [f64; 10] {
    fn from(s: SampleSums) -> Self {
        [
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
    /// Switch `sim` to shear at `run.inertial` under constant normal stress 1.
    pub fn begin<N: NormalModel, D: DampingModel, T: TangentialModel>(
        sim: &mut Simulation<N, D, T>,
        run: &ShearRun,
        preset: &Preset,
    ) -> Result<Self, SimError> {
        if !(run.inertial.is_finite() && run.inertial > 0.0) {
            return Err(SimError::Invalid(format!(
                "inertial number I = {} must be positive",
                run.inertial
            )));
        }
        if !(run.strain.is_finite() && run.strain > 0.0) || run.blocks < 2 {
            return Err(SimError::Invalid(format!(
                "--strain {} must be positive and --blocks {} at least 2",
                run.strain, run.blocks
            )));
        }
        let d = equivalent_diameter(sim);
        let shear_rate = run.inertial / d * (1.0 / preset.density).sqrt(); // P = 1
        // Keep the velocities relative to the flow, and switch the flow to the new rate.
        sim.set_shear_rate(shear_rate, Velocities::RelativeToFlow)?;
        // The cell height relaxes to the pressure over a strain of about one.
        sim.set_pressure_control(Some(PressureControl {
            target: 1.0,
            rate: shear_rate.max(0.05),
            confinement: Confinement::Normal,
        }))?;
        let per_block = ((run.strain / run.blocks as f64) / (shear_rate * sim.dt())).ceil() as u64;
        Ok(Self {
            run: *run,
            shear_rate,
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
            settle_limit: run.transient_strain.max(1.0) * 10.0,
            per_block,
            sample_every: (per_block / 50).max(1),
            blocks: Vec::new(),
            sums: SampleSums::default(),
            samples: 0.0,
            block_start: BlockStart::default(),
            measured_steps: 0,
            profile: Vec::new(),
            measuring_seconds: 0.0,
        })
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
    pub fn advance<N: NormalModel, D: DampingModel, T: TangentialModel>(
        &mut self,
        sim: &mut Simulation<N, D, T>,
    ) -> Result<(), SimError> {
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

    fn open_block<N: NormalModel, D: DampingModel, T: TangentialModel>(
        &mut self,
        sim: &Simulation<N, D, T>,
    ) {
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

    fn sample<N: NormalModel, D: DampingModel, T: TangentialModel>(
        &mut self,
        sim: &Simulation<N, D, T>,
    ) -> Result<(), SimError> {
        let stress = sim.stress();
        let contact = sim.contact_sums();
        let volume = sim.cell().volume();
        let (translation, rotation) = sim.kinetic_energy();
        let sums = &mut self.sums;
        sums.pressure += stress[(1, 1)];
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
        let layers = crate::layers::profile(sim, PROFILE_LAYERS)?;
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

    fn close_block<N: NormalModel, D: DampingModel, T: TangentialModel>(
        &mut self,
        sim: &Simulation<N, D, T>,
    ) {
        let start = &self.block_start;
        let duration = sim.time() - start.time;
        let l = &sim.ledger();
        // Eq. 8: sliding is the tangential work of contacts at the Coulomb limit; the rest of
        // the dissipation is viscous. (The ledger's own channels follow LAMMPS's force split,
        // in which the Coulomb channel turns negative when the tangential dashpot alone
        // exceeds the limit: see ContactLedger::coulomb_sliding.)
        let stiffness = (l.stiffness_change - start.ledger.stiffness_change) / duration;
        let total = (l.dissipated() - start.ledger.dissipated()) / duration - stiffness;
        let sliding = (sim.sliding_dissipation() - start.sliding) / duration;
        let viscous = total - sliding;
        let (sums, n) = (&self.sums, self.samples);
        let mean = |sum: f64| sum / n;
        let (p, z, phi) = (
            mean(sums.pressure),
            mean(sums.coordination),
            mean(sums.solid_fraction),
        );
        let control = -(sim.pressure_work() - start.pressure_work)
            / duration
            / (self.shear_rate * p * sim.grains().solid_volume() / phi);
        let (d, rho, shear_rate) = (self.diameter, self.density, self.shear_rate);
        let contacts = z * sim.grains().len() as f64 / 2.0;
        let inertial = shear_rate * d / (p / rho).sqrt();
        let gamma_tilde = core::f64::consts::PI * d * d * p.powf(1.5) / (3.0 * rho.sqrt());
        let eq5 = |rate: f64| z * phi / inertial * (rate / contacts) / gamma_tilde;
        self.blocks.push(BlockRow {
            inertial_number: inertial,
            pressure: p,
            solid_fraction: phi,
            coordination: z,
            mu_eq7_contact: mean(sums.contact_shear_stress) / mean(sums.contact_pressure),
            mu_eq7_total: mean(sums.shear_stress) / p,
            mu_eq5: eq5(total),
            mu_n: eq5(viscous),
            mu_s: eq5(sliding),
            gamma_tilde,
            gamma_n_per_contact: viscous / contacts,
            gamma_s_per_contact: sliding / contacts,
            kinetic_per_grain: mean(sums.kinetic_per_grain),
            elastic_per_contact: mean(sums.elastic_per_contact),
            coordination_nonrattler: mean(sums.coordination_nonrattler),
            beta: (sim.cell().length.y / start.height).ln() / (duration * shear_rate),
            velocity_profile_slope: mean(sums.profile_slope),
            mu_stiffness: eq5(stiffness),
            mu_eq5_minus_eq7: eq5(total) - mean(sums.shear_stress) / p,
            mu_kinetic: mean(sums.shear_stress) / p
                - mean(sums.contact_shear_stress) / mean(sums.contact_pressure),
            mu_pressure_control: control,
            mu_unexplained: eq5(total) + control - mean(sums.shear_stress) / p,
        });
    }

    /// The summary of a finished run.
    pub fn summary<N: NormalModel, D: DampingModel, T: TangentialModel>(
        &self,
        sim: &Simulation<N, D, T>,
    ) -> Result<ShearSummary, SimError> {
        if self.stage != Stage::Done {
            return Err(SimError::Invalid(format!(
                "the run is not finished (stage {:?})",
                self.stage
            )));
        }
        Ok(summary_from_blocks(
            &self.blocks,
            self.shear_rate,
            self.run.strain,
            self.run.transient_strain + self.settled_strain,
            sim.steps(),
            self.measured_steps as f64 * sim.grains().len() as f64
                / self.measuring_seconds.max(1e-9),
            sim.residual_fraction(),
        ))
    }
}

/// One block's measurements, each the block's mean (docs/physics.md §2). A checkpoint stores
/// a block as an array of the fields in declaration order.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(from = "[f64; 22]", into = "[f64; 22]")]
pub struct BlockRow {
    /// Inertial number with the block's pressure (Eq. 1).
    pub inertial_number: f64,
    /// `sigma_yy`, contact and kinetic.
    pub pressure: f64,
    /// Solid fraction.
    pub solid_fraction: f64,
    /// Coordination `2 N_c / N`.
    pub coordination: f64,
    /// Eq. 7 from the contact stress.
    pub mu_eq7_contact: f64,
    /// Eq. 7 from the total stress.
    pub mu_eq7_total: f64,
    /// Eq. 5 with the net contact loss.
    pub mu_eq5: f64,
    /// Eq. 8, viscous part.
    pub mu_n: f64,
    /// Eq. 8, sliding part.
    pub mu_s: f64,
    /// `Gamma~`.
    pub gamma_tilde: f64,
    /// Viscous loss rate per contact.
    pub gamma_n_per_contact: f64,
    /// Sliding loss rate per contact.
    pub gamma_s_per_contact: f64,
    /// `<T_p>`.
    pub kinetic_per_grain: f64,
    /// `<U_c>`.
    pub elastic_per_contact: f64,
    /// Coordination without rattlers.
    pub coordination_nonrattler: f64,
    /// Rate of dilatation over the block.
    pub beta: f64,
    /// Slope of `v_x` against `y`.
    pub velocity_profile_slope: f64,
    /// The stiffness-change work in Eq. 5's form.
    pub mu_stiffness: f64,
    /// Eq. 5 less Eq. 7 (total).
    pub mu_eq5_minus_eq7: f64,
    /// Eq. 7 total less contact.
    pub mu_kinetic: f64,
    /// The pressure control's work in Eq. 5's form.
    pub mu_pressure_control: f64,
    /// Eq. 5 + pressure control - Eq. 7: what the balance leaves unexplained.
    pub mu_unexplained: f64,
}

impl From<[f64; 22]> for BlockRow {
    fn from(
        [
            inertial_number,
            pressure,
            solid_fraction,
            coordination,
            mu_eq7_contact,
            mu_eq7_total,
            mu_eq5,
            mu_n,
            mu_s,
            gamma_tilde,
            gamma_n_per_contact,
            gamma_s_per_contact,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            beta,
            velocity_profile_slope,
            mu_stiffness,
            mu_eq5_minus_eq7,
            mu_kinetic,
            mu_pressure_control,
            mu_unexplained,
        ]: [f64; 22],
    ) -> Self {
        Self {
            inertial_number,
            pressure,
            solid_fraction,
            coordination,
            mu_eq7_contact,
            mu_eq7_total,
            mu_eq5,
            mu_n,
            mu_s,
            gamma_tilde,
            gamma_n_per_contact,
            gamma_s_per_contact,
            kinetic_per_grain,
            elastic_per_contact,
            coordination_nonrattler,
            beta,
            velocity_profile_slope,
            mu_stiffness,
            mu_eq5_minus_eq7,
            mu_kinetic,
            mu_pressure_control,
            mu_unexplained,
        }
    }
}

impl From<BlockRow> for [f64; 22] {
    fn from(b: BlockRow) -> Self {
        [
            b.inertial_number,
            b.pressure,
            b.solid_fraction,
            b.coordination,
            b.mu_eq7_contact,
            b.mu_eq7_total,
            b.mu_eq5,
            b.mu_n,
            b.mu_s,
            b.gamma_tilde,
            b.gamma_n_per_contact,
            b.gamma_s_per_contact,
            b.kinetic_per_grain,
            b.elastic_per_contact,
            b.coordination_nonrattler,
            b.beta,
            b.velocity_profile_slope,
            b.mu_stiffness,
            b.mu_eq5_minus_eq7,
            b.mu_kinetic,
            b.mu_pressure_control,
            b.mu_unexplained,
        ]
    }
}

/// The summary of block rows: each column's mean and standard error.
pub fn summary_from_blocks(
    blocks: &[BlockRow],
    shear_rate: f64,
    strain: f64,
    transient_strain: f64,
    steps: u64,
    particle_steps_per_second: f64,
    energy_residual_fraction: f64,
) -> ShearSummary {
    let column = |k: fn(&BlockRow) -> f64| estimate(&blocks.iter().map(k).collect::<Vec<_>>());
    ShearSummary {
        inertial_number: column(|b| b.inertial_number),
        pressure: column(|b| b.pressure),
        shear_rate,
        solid_fraction: column(|b| b.solid_fraction),
        coordination: column(|b| b.coordination),
        coordination_nonrattler: column(|b| b.coordination_nonrattler),
        beta: column(|b| b.beta),
        velocity_profile_slope: column(|b| b.velocity_profile_slope),
        mu_eq7_contact: column(|b| b.mu_eq7_contact),
        mu_eq7_total: column(|b| b.mu_eq7_total),
        mu_eq5: column(|b| b.mu_eq5),
        mu_stiffness: column(|b| b.mu_stiffness),
        mu_eq5_minus_eq7: column(|b| b.mu_eq5_minus_eq7),
        mu_kinetic: column(|b| b.mu_kinetic),
        mu_pressure_control: column(|b| b.mu_pressure_control),
        mu_unexplained: column(|b| b.mu_unexplained),
        mu_n: column(|b| b.mu_n),
        mu_s: column(|b| b.mu_s),
        gamma_tilde: column(|b| b.gamma_tilde),
        gamma_n_per_contact: column(|b| b.gamma_n_per_contact),
        gamma_s_per_contact: column(|b| b.gamma_s_per_contact),
        kinetic_per_grain: column(|b| b.kinetic_per_grain),
        elastic_per_contact: column(|b| b.elastic_per_contact),
        strain,
        transient_strain,
        steps,
        particle_steps_per_second,
        energy_residual_fraction,
    }
}

/// Shear at `run.inertial` under constant normal stress 1 and measure.
pub fn shear<N: NormalModel, D: DampingModel, T: TangentialModel>(
    sim: &mut Simulation<N, D, T>,
    run: &ShearRun,
    preset: &Preset,
) -> Result<ShearSummary, SimError> {
    let mut state = ShearState::begin(sim, run, preset)?;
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

/// The summary as one flat JSON object: each mean under its name with an `_err` twin.
pub fn flat_json(summary: &ShearSummary) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(summary) {
        for (key, value) in fields {
            match (value.get("mean"), value.get("error")) {
                (Some(mean), Some(error)) => {
                    out.insert(format!("{key}_err"), error.clone());
                    out.insert(key, mean.clone());
                }
                _ => {
                    out.insert(key, value);
                }
            }
        }
    }
    serde_json::Value::Object(out)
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
