//! Steady shear between rough walls at a nominal inertial number across the gap, resumable
//! block by block: prepared as for the transient, sheared until [`WallSettling`] finds no drift
//! (after the run's transient strain), then measured in the middle layer over the run's strain
//! in its blocks. `beta` is the rate of change of the gap.

use crate::SimError;
use crate::measure::layers::middle;
use crate::measure::summary::{BlockRow, PROFILE_LAYERS, ProfileRow, ShearSummary};
use crate::presets::{Preset, PresetName};
use crate::protocol::prepare::{equivalent_diameter, prepare_with};
use crate::protocol::runner::Unitwise;
use crate::protocol::shear::ShearRun;
use crate::protocol::transient::{WallSettling, average};
use crate::simulation::Law;
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};

/// Where a shear run between walls stands; it serializes whole, so that a checkpoint of the
/// simulation with this state resumes the run bit for bit (at the chunk or block it was
/// written after).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallShearState {
    /// The run.
    pub run: ShearRun,
    /// The preset it was made of (`None`: a scene's own grains and material).
    pub preset: Option<PresetName>,
    /// Thickness of the measured middle layer, as a fraction of the gap.
    layer_fraction: f64,
    diameter: f64,
    density: f64,
    stage: WallStage,
    /// Wall-clock seconds spent measuring (for the throughput), summed over resumptions.
    pub measuring_seconds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum WallStage {
    Settling(WallSettling),
    Measuring(Blocks),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Blocks {
    settling_strain: f64,
    per_block: u64,
    sample_every: u64,
    steps_before: u64,
    rows: Vec<BlockRow>,
    profile: Vec<ProfileRow>,
}

impl WallShearState {
    /// The prepared packing between walls moving at the run's nominal rate, and the run at its
    /// start; `layer_fraction` of the gap measured, the top wall's drag `wall_drag` in units of
    /// the inverse time scale ([`Preset::time_scale`]).
    pub fn begin(
        preset: &Preset,
        run: &ShearRun,
        layer_fraction: f64,
        wall_drag: f64,
    ) -> Result<(Simulation, Self), SimError> {
        Self::begin_with(preset.law()?, preset, run, layer_fraction, wall_drag)
    }

    /// [`WallShearState::begin_with`] measured in `preset`'s layer with its wall drag (a
    /// scene's `cell.layer_fraction` and `cell.wall_drag`).
    pub fn begin_in_cell(
        law: impl Into<Law>,
        preset: &Preset,
        run: &ShearRun,
    ) -> Result<(Simulation, Self), SimError> {
        let law: Law = law.into();
        Self::begin_with(
            law,
            preset,
            run,
            preset.wall_layer_fraction,
            preset.wall_drag,
        )
    }

    /// [`WallShearState::begin`] with the grains of `preset` made of `law`.
    pub fn begin_with(
        law: impl Into<Law>,
        preset: &Preset,
        run: &ShearRun,
        layer_fraction: f64,
        wall_drag: f64,
    ) -> Result<(Simulation, Self), SimError> {
        let law: Law = law.into();
        run.check(run.steps_per_strain(preset))?;
        let mut sim = prepare_with(law, preset, run.particles, run.seed, run.dt_fraction)?;
        let thickness = preset.wall_layer(sim.cell().length.y)?;
        let d = equivalent_diameter(&sim);
        let rho = preset.density;
        let gap = sim.cell().length.y - 2.0 * thickness;
        sim.attach_walls(
            thickness,
            run.inertial * gap / d / (rho / preset.pressure).sqrt(),
            preset.pressure,
        )?;
        sim.set_wall_mass_ratio(preset.wall_mass_ratio)?;
        sim.set_wall_drag(wall_drag / preset.time_scale())?;
        let settling = WallSettling::new(
            &sim,
            run.transient_strain,
            10.0 * run.transient_strain.max(1.0),
        );
        let state = Self {
            run: *run,
            preset: preset.name,
            layer_fraction,
            diameter: d,
            density: rho,
            stage: WallStage::Settling(settling),
            measuring_seconds: 0.0,
        };
        Ok((sim, state))
    }

    /// The measured middle layer's share of the gap.
    pub fn layer_fraction(&self) -> f64 {
        self.layer_fraction
    }

    /// The summary of a finished run and the layer profiles averaged over it.
    pub fn summary(&self, sim: &Simulation) -> Result<(ShearSummary, Vec<ProfileRow>), SimError> {
        let WallStage::Measuring(b) = &self.stage else {
            return Err(SimError::Invalid("the run is still settling".into()));
        };
        if !self.finished() {
            return Err(SimError::Invalid(format!(
                "the run has measured {} of its {} blocks",
                b.rows.len(),
                self.run.blocks
            )));
        }
        let summary = crate::measure::summary::summary_from_blocks(
            &b.rows,
            sim.free(),
            sim.shear_rate(),
            self.run.strain,
            b.settling_strain,
            sim.steps(),
            (sim.steps() - b.steps_before) as f64 * sim.grains().len() as f64
                / self.measuring_seconds.max(1e-9),
            sim.residual_fraction(),
        );
        Ok((summary, b.profile.iter().map(ProfileRow::mean).collect()))
    }

    fn block(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        let (d, rho, layer_fraction) = (self.diameter, self.density, self.layer_fraction);
        let WallStage::Measuring(b) = &mut self.stage else {
            return Ok(());
        };
        let started = std::time::Instant::now();
        let (time, gap_before) = (sim.time(), sim.walls().map_or(f64::NAN, |w| w.gap()));
        let mut samples = Vec::new();
        let mut rattler_free = 0.0;
        for s in 0..b.per_block {
            sim.set_record_contacts(s % b.sample_every == 0);
            sim.step()?;
            if s % b.sample_every == 0 {
                samples.push(middle(sim, layer_fraction)?);
                rattler_free += sim.coordination_without_rattlers();
                let layers = crate::measure::layers::profile(sim, PROFILE_LAYERS)?;
                for (row, layer) in b.profile.iter_mut().zip(layers) {
                    row.add(&layer);
                }
            }
        }
        let layer = average(&samples);
        let gap_after = sim.walls().map_or(f64::NAN, |w| w.gap());
        let (inertial, gamma_tilde) = (layer.inertial(d, rho), layer.gamma_tilde(d, rho));
        let scale = layer.coordination() * layer.solid_fraction() / inertial / gamma_tilde;
        let viscous = (layer.dissipation - layer.sliding) / layer.contacts;
        let sliding = layer.sliding / layer.contacts;
        b.rows.push(BlockRow {
            inertial_number: inertial,
            pressure: layer.pressure(),
            solid_fraction: layer.solid_fraction(),
            coordination: layer.coordination(),
            mu_eq7_contact: layer.mu_contact(),
            mu_eq7_total: layer.mu_total(),
            mu_eq5: layer.mu_eq5(d, rho),
            mu_n: scale * viscous,
            mu_s: scale * sliding,
            gamma_tilde,
            gamma_n_per_contact: viscous,
            gamma_s_per_contact: sliding,
            kinetic_per_grain: layer.kinetic_per_grain(),
            elastic_per_contact: layer.elastic_per_contact(),
            coordination_nonrattler: rattler_free / samples.len() as f64,
            beta: (gap_after / gap_before).ln() / ((sim.time() - time) * layer.shear_rate),
            velocity_profile_slope: layer.shear_rate,
            mu_stiffness: scale * layer.stiffness / layer.contacts,
            mu_eq5_minus_eq7: layer.mu_eq5(d, rho) - layer.mu_total(),
            mu_kinetic: layer.mu_total() - layer.mu_contact(),
            mu_pressure_control: 0.0,
            mu_unexplained: f64::NAN,
            mean_stress: layer.mean_stress(),
            inertial_number_mean_stress: layer.shear_rate * d / (layer.mean_stress() / rho).sqrt(),
            mu_eq7_mean_stress: layer.mu_mean_stress(),
        });
        self.measuring_seconds += started.elapsed().as_secs_f64();
        Ok(())
    }
}

impl Unitwise for WallShearState {
    /// A chunk of the settling, or one block of the measurement.
    fn advance(&mut self, sim: &mut Simulation) -> Result<(), SimError> {
        match &mut self.stage {
            WallStage::Settling(settling) => {
                settling.chunk(sim)?;
                if settling.done() {
                    sim.open_ledger();
                    let per_block = ((self.run.strain / self.run.blocks as f64)
                        / (sim.shear_rate() * sim.dt()))
                    .ceil() as u64;
                    self.stage = WallStage::Measuring(Blocks {
                        settling_strain: settling.strain,
                        per_block,
                        sample_every: (per_block / 100).max(1),
                        steps_before: sim.steps(),
                        rows: Vec::new(),
                        profile: vec![ProfileRow::default(); PROFILE_LAYERS],
                    });
                }
                Ok(())
            }
            WallStage::Measuring(_) => self.block(sim),
        }
    }

    fn finished(&self) -> bool {
        matches!(&self.stage, WallStage::Measuring(b) if b.rows.len() >= self.run.blocks)
    }

    fn progress(&self) -> f64 {
        let total = self.run.transient_strain + self.run.strain;
        let done = match &self.stage {
            WallStage::Settling(s) => s.strain.min(self.run.transient_strain),
            WallStage::Measuring(b) => {
                self.run.transient_strain
                    + self.run.strain * b.rows.len() as f64 / self.run.blocks as f64
            }
        };
        (done / total.max(1e-12)).clamp(0.0, 1.0)
    }

    fn validate(&self, sim: &Simulation) -> Result<(), SimError> {
        let invalid = |message: String| Err(SimError::Invalid(format!("checkpoint: {message}")));
        if sim.walls().is_none() {
            return invalid("a shear run between walls has walls; this one has none".into());
        }
        if self.run.particles != sim.grains().len() {
            return invalid(format!(
                "state.run.particles = {} but the simulation holds {} grains (walls included)",
                self.run.particles,
                sim.grains().len()
            ));
        }
        self.run.check(1.0 / (sim.shear_rate() * sim.dt()))?;
        for (what, value) in [
            ("state.diameter", self.diameter),
            ("state.density", self.density),
            ("state.layer_fraction", self.layer_fraction),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(format!("{what} = {value} must be finite and > 0"));
            }
        }
        match &self.stage {
            WallStage::Settling(s) => s.validate(self.run.max_steps),
            WallStage::Measuring(b)
                if b.per_block == 0
                    || b.per_block > self.run.max_steps
                    || b.sample_every == 0
                    || b.rows.len() > self.run.blocks
                    || b.profile.len() != PROFILE_LAYERS =>
            {
                invalid(format!(
                    "state.stage.Measuring: per_block = {}, sample_every = {}, {} blocks of {}, \
                     {} profile layers of {PROFILE_LAYERS}",
                    b.per_block,
                    b.sample_every,
                    b.rows.len(),
                    self.run.blocks,
                    b.profile.len()
                ))
            }
            WallStage::Measuring(_) => Ok(()),
        }
    }
}

/// Steady shear between rough walls, run to its end: the summary and the layer profiles
/// (arguments as [`WallShearState::begin`]'s).
pub fn shear_walls(
    preset: &Preset,
    run: &ShearRun,
    layer_fraction: f64,
    wall_drag: f64,
) -> Result<(ShearSummary, Vec<ProfileRow>), SimError> {
    shear_walls_with(preset.law()?, preset, run, layer_fraction, wall_drag)
}

/// [`shear_walls`] with the grains of `preset` made of `law`.
pub fn shear_walls_with(
    law: impl Into<Law>,
    preset: &Preset,
    run: &ShearRun,
    layer_fraction: f64,
    wall_drag: f64,
) -> Result<(ShearSummary, Vec<ProfileRow>), SimError> {
    let law: Law = law.into();
    let (mut sim, mut state) =
        WallShearState::begin_with(law, preset, run, layer_fraction, wall_drag)?;
    while !state.finished() {
        state.advance(&mut sim)?;
    }
    state.summary(&sim)
}
