//! Scenes as TOML: every option of a shear run with documented defaults, and the grains and
//! material it is made of, a preset's or the scene's own tables (`[material]`, `[grains]`,
//! `[cell]`). `granular shear --scene FILE` reads one; every run writes the resolved scene next
//! to its results; the presets themselves are scene files (`scenes/ds1.toml` ...).

use crate::SimError;
use crate::io::protocol::Protocol;
use crate::material::{CellSpec, Materials};
use crate::presets::{Preset, PresetName};
use crate::protocol::shear::{Hold, ShearRun};
use crate::protocol::transient::TransientRun;
use crate::state::boundary::BoundaryKind;
use crate::state::sizes::Sizes;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A scene: the grains and material (a preset's, or its own tables), the run's keys, and what
/// is done with them (`[protocol]`, a shear run by default). Unknown keys are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Preset (`ds1`, `ds2`, `ds3`): the grains and material, where the scene's own tables do
    /// not replace them. Default `ds1`.
    pub preset: PresetName,
    /// The contact law's parameters and the grain density (replaces the preset's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<Materials>,
    /// The size distribution (replaces the preset's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grains: Option<Sizes>,
    /// The confining pressure (replaces the preset's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell: Option<CellSpec>,
    /// Number of grains. Default 1000.
    pub particles: usize,
    /// Target inertial number. Default 0.1.
    pub inertial: f64,
    /// Strain before measuring. Default 1.
    pub transient_strain: f64,
    /// Strain measured over. Default 2.
    pub strain: f64,
    /// Blocks of the block averages. Default 5.
    pub blocks: usize,
    /// Packing seed. Default 1.
    pub seed: u64,
    /// Time step as a fraction of the contact time at the confining pressure. Default 0.02.
    pub dt_fraction: f64,
    /// Threads of the force loop (results do not depend on it). Default 1.
    pub threads: usize,
    /// Boundary: `lees-edwards` (periodic with sheared images, constant `sigma_yy` by the cell
    /// height) or `walls` (rough walls, the top one free in y under the pressure; measured in
    /// the middle 30% of the gap). Default `lees-edwards`.
    pub boundary: BoundaryKind,
    /// The most steps the run may take (a run that could take more is refused before it
    /// starts). Default 1e8 ([`crate::limits::DEFAULT_MAX_STEPS`]).
    pub max_steps: u64,
    /// What is done with the grains ([`Protocol`]): one shear run (the default, written in no
    /// table), a sweep or the transient.
    #[serde(skip_serializing_if = "Protocol::is_shear")]
    pub protocol: Protocol,
    /// What the run keeps and reports ([`Output`]).
    #[serde(skip_serializing_if = "Output::is_default")]
    pub output: Output,
}

/// The `[output]` table. Unknown keys are refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Whether the contacts book the energy ledger (default true). `false` evaluates forces
    /// only (its cost measured in `benches/RESULTS.md`): the shear summary's Eq. 5, its
    /// parts, the dissipation and stored energy per contact and the residual are then `null`;
    /// the transient and runs between walls, which report nothing without it, refuse it.
    pub ledger: bool,
    /// A LAMMPS text dump (`dump.lammpstrj` in the run folder) every this many steps (`--dump`);
    /// a Lees-Edwards shear run only; at least 1. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dump_every: Option<u64>,
    /// Seconds of wall time between checkpoints of a shear run or a transient in its run
    /// folder (`--checkpoint-every`); at least [`crate::limits::MIN_CHECKPOINT_SECONDS`].
    /// Default [`DEFAULT_CHECKPOINT_SECONDS`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<f64>,
}

/// Seconds between a run's checkpoints where neither its scene nor a flag says.
pub const DEFAULT_CHECKPOINT_SECONDS: f64 = 60.0;

impl Default for Output {
    fn default() -> Self {
        Self {
            ledger: true,
            dump_every: None,
            checkpoint_every: None,
        }
    }
}

impl Output {
    /// Whether this is the default (written in no table).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Seconds between checkpoints: the table's, or [`DEFAULT_CHECKPOINT_SECONDS`].
    pub fn checkpoint_seconds(&self) -> f64 {
        self.checkpoint_every.unwrap_or(DEFAULT_CHECKPOINT_SECONDS)
    }

    /// Check the table's own values, and the dump against the scene's `protocol` and
    /// `boundary`; errors name `output.KEY` and its flag.
    fn validate(&self, protocol: &Protocol, boundary: BoundaryKind) -> Result<(), SimError> {
        match self.dump_every {
            Some(0) => {
                return Err(SimError::Invalid(
                    "output.dump_every = 0 (--dump 0): a frame every 0 steps is not a \
                     frequency; give at least 1"
                        .into(),
                ));
            }
            Some(_) if !protocol.is_shear() || boundary == BoundaryKind::Walls => {
                return Err(SimError::Invalid(format!(
                    "output.dump_every (--dump) with {}: dumps are written by Lees-Edwards shear \
                     runs only",
                    if protocol.is_shear() {
                        "boundary = \"walls\"".to_string()
                    } else {
                        format!("[protocol] kind = \"{}\"", protocol.name())
                    }
                )));
            }
            _ => {}
        }
        if let Some(seconds) = self.checkpoint_every {
            if matches!(protocol, Protocol::Sweep { .. } | Protocol::Collide { .. }) {
                return Err(SimError::Invalid(format!(
                    "output.checkpoint_every with [protocol] kind = \"{}\": {}",
                    protocol.name(),
                    if protocol.name() == "sweep" {
                        "a sweep checkpoints after each point and its running point every 300 s"
                    } else {
                        "a collision table keeps no checkpoints"
                    }
                )));
            }
            crate::limits::check_checkpoint_every(seconds).map_err(|e| {
                SimError::Invalid(format!("output.checkpoint_every = {seconds}: {e}"))
            })?;
        }
        Ok(())
    }
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            preset: PresetName::Ds1,
            material: None,
            grains: None,
            cell: None,
            particles: 1000,
            inertial: 0.1,
            transient_strain: 1.0,
            strain: 2.0,
            blocks: 5,
            seed: 1,
            dt_fraction: 0.02,
            threads: 1,
            boundary: BoundaryKind::LeesEdwards,
            max_steps: crate::limits::DEFAULT_MAX_STEPS,
            protocol: Protocol::Shear,
            output: Output::default(),
        }
    }
}

impl Scene {
    /// Read a TOML scene; errors name the file, the key and the line.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| SimError::input(path, e.to_string()))?;
        let scene = Self::parse(&text, &path.display().to_string())?;
        scene.validate()?;
        Ok(scene)
    }

    /// Parse a TOML scene from `text` (`origin` names it in errors), without checking its
    /// values' limits ([`Scene::validate`]).
    pub fn parse(text: &str, origin: &str) -> Result<Self, SimError> {
        toml::from_str(text).map_err(|e| {
            SimError::input(
                std::path::Path::new(origin),
                e.to_string().trim_end().to_string(),
            )
        })
    }

    /// The grains and material of this scene: the preset's, with each of the scene's own
    /// tables in place of the preset's part (the name is then the scene's, not the preset's).
    pub fn setup(&self) -> Result<Preset, SimError> {
        if self.material.is_none() && self.grains.is_none() && self.cell.is_none() {
            return Preset::new(self.preset);
        }
        let (material, sizes, cell) = Preset::tables(self.preset)?;
        Preset::from_tables(
            self.material.as_ref().unwrap_or(&material),
            self.grains.as_ref().unwrap_or(&sizes),
            &self.cell.unwrap_or(cell),
        )
    }

    /// Check every value against its limit (the run's, [`ShearRun::check`], at the scene's
    /// time step and shear rate).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.threads == 0 {
            return Err(SimError::Invalid(
                "threads = 0 (--threads): at least one thread is needed".into(),
            ));
        }
        self.protocol.validate()?;
        self.output.validate(&self.protocol, self.boundary)?;
        let constant_volume = self.boundary == BoundaryKind::LeesEdwardsConstantVolume;
        if let Some(phi) = self.cell.and_then(|c| c.solid_fraction)
            && !constant_volume
        {
            return Err(SimError::Invalid(format!(
                "cell.solid_fraction = {phi} with boundary = \"{}\": a solid fraction is held \
                 by boundary = \"lees-edwards-constant-volume\" only (under a pressure the \
                 packing finds its own)",
                self.boundary
            )));
        }
        if constant_volume && !matches!(self.protocol, Protocol::Shear | Protocol::Collide { .. }) {
            return Err(SimError::Invalid(format!(
                "boundary = \"lees-edwards-constant-volume\" with [protocol] kind = \"{}\": \
                 only a shear run holds the volume (a sweep and the transient hold the \
                 pressure)",
                self.protocol.name()
            )));
        }
        if let (Protocol::Transient { .. }, Some(cell)) = (&self.protocol, &self.cell) {
            for (key, given) in [
                ("wall_drag", cell.wall_drag.is_some()),
                ("layer_fraction", cell.layer_fraction.is_some()),
            ] {
                if given {
                    return Err(SimError::Invalid(format!(
                        "cell.{key} with [protocol] kind = \"transient\": the transient's is \
                         protocol.{key} (cell.{key} is steady shear's between walls)"
                    )));
                }
            }
        }
        if !self.output.ledger && matches!(self.protocol, Protocol::Collide { .. }) {
            return Err(SimError::Invalid(
                "output.ledger = false with [protocol] kind = \"collide\": a collision's \
                 dissipation and its check of the energy balance are the ledger's"
                    .into(),
            ));
        }
        if !self.output.ledger
            && (self.boundary == BoundaryKind::Walls
                || matches!(self.protocol, Protocol::Transient { .. }))
        {
            return Err(SimError::Invalid(format!(
                "output.ledger = false with {}: its measurement in the middle layer needs the \
                 ledger (Lees-Edwards shear runs and sweeps report without it)",
                if self.boundary == BoundaryKind::Walls {
                    "boundary = \"walls\""
                } else {
                    "[protocol] kind = \"transient\""
                }
            )));
        }
        let setup = self.setup()?;
        let run = self.run();
        match &self.protocol {
            Protocol::Shear => run.check(run.steps_per_strain(&setup)),
            Protocol::Sweep { inertial, .. } => {
                if self.boundary == BoundaryKind::Walls {
                    return Err(SimError::Invalid(
                        "boundary = \"walls\" with [protocol] kind = \"sweep\": sweeps run \
                         between Lees-Edwards images only (not yet between walls)"
                            .into(),
                    ));
                }
                for &i in inertial {
                    let point = ShearRun { inertial: i, ..run };
                    point.check(point.steps_per_strain(&setup))?;
                }
                Ok(())
            }
            Protocol::Transient { .. } => match self.transient()? {
                Some(transient) => transient.check_steps(&setup),
                None => Ok(()),
            },
            // Each impact checks its own steps and limits as it runs.
            Protocol::Collide { .. } => Ok(()),
        }
    }

    /// What a Lees-Edwards shear run of this scene holds: the volume, at `cell.solid_fraction`
    /// when given, for `boundary = "lees-edwards-constant-volume"`; the pressure otherwise.
    pub fn hold(&self) -> Hold {
        match self.boundary {
            BoundaryKind::LeesEdwardsConstantVolume => Hold::Volume {
                solid_fraction: self.cell.and_then(|c| c.solid_fraction),
            },
            BoundaryKind::LeesEdwards | BoundaryKind::Walls => Hold::Pressure,
        }
    }

    /// The transient of a scene whose `[protocol]` is one, checked; `None` otherwise.
    pub fn transient(&self) -> Result<Option<TransientRun>, SimError> {
        self.protocol
            .transient(self.particles, self.seed, self.dt_fraction, self.max_steps)
    }

    /// Refuse to continue a checkpoint's run (`theirs`, of `preset` between `boundary`) under
    /// this scene where they disagree: every key but `threads` (results do not depend on it)
    /// must be the checkpoint's, so that what a run folder says it holds is what it holds.
    pub fn check_resumes(
        &self,
        theirs: &ShearRun,
        preset: Option<PresetName>,
        boundary: BoundaryKind,
    ) -> Result<(), SimError> {
        let mine = self.run();
        let mut differ: Vec<String> = Vec::new();
        let mut compare = |key: &str, a: String, b: String| {
            if a != b {
                differ.push(format!("{key} = {a} (the checkpoint's: {b})"));
            }
        };
        if let Some(preset) = preset {
            compare("preset", self.preset.to_string(), preset.to_string());
        }
        compare("boundary", self.boundary.to_string(), boundary.to_string());
        compare(
            "particles",
            mine.particles.to_string(),
            theirs.particles.to_string(),
        );
        compare(
            "inertial",
            mine.inertial.to_string(),
            theirs.inertial.to_string(),
        );
        compare(
            "transient_strain",
            mine.transient_strain.to_string(),
            theirs.transient_strain.to_string(),
        );
        compare("strain", mine.strain.to_string(), theirs.strain.to_string());
        compare("blocks", mine.blocks.to_string(), theirs.blocks.to_string());
        compare("seed", mine.seed.to_string(), theirs.seed.to_string());
        compare(
            "dt_fraction",
            mine.dt_fraction.to_string(),
            theirs.dt_fraction.to_string(),
        );
        compare(
            "max_steps",
            mine.max_steps.to_string(),
            theirs.max_steps.to_string(),
        );
        compare(
            "output.ledger",
            mine.ledger.to_string(),
            theirs.ledger.to_string(),
        );
        if differ.is_empty() {
            Ok(())
        } else {
            Err(SimError::Invalid(format!(
                "the scene and flags contradict the checkpoint they would continue: {}",
                differ.join(", ")
            )))
        }
    }

    /// The shear run this scene describes.
    pub fn run(&self) -> ShearRun {
        ShearRun {
            particles: self.particles,
            inertial: self.inertial,
            transient_strain: self.transient_strain,
            strain: self.strain,
            blocks: self.blocks,
            seed: self.seed,
            dt_fraction: self.dt_fraction,
            max_steps: self.max_steps,
            ledger: self.output.ledger,
        }
    }

    /// This scene as the sweep over `inertial` with `replicas` that `template`'s run keys make
    /// (its material, grains and cell kept): what a sweep's folder and rows are labelled with.
    pub fn as_sweep(&self, template: &ShearRun, inertial: &[f64], replicas: usize) -> Self {
        Self {
            particles: template.particles,
            transient_strain: template.transient_strain,
            strain: template.strain,
            blocks: template.blocks,
            seed: template.seed,
            dt_fraction: template.dt_fraction,
            max_steps: template.max_steps,
            output: Output {
                ledger: template.ledger,
                ..self.output
            },
            protocol: Protocol::Sweep {
                inertial: inertial.to_vec(),
                replicas,
            },
            ..self.clone()
        }
    }

    /// This scene as the transient `run` between rough walls (its material, grains and cell
    /// kept): what a transient's folder and rows are labelled with.
    pub fn as_transient(&self, run: &TransientRun) -> Self {
        Self {
            particles: run.particles,
            seed: run.seed,
            dt_fraction: run.dt_fraction,
            max_steps: run.max_steps,
            boundary: BoundaryKind::Walls,
            protocol: Protocol::Transient {
                from: run.from,
                to: run.to,
                preshear_strain: run.preshear_strain,
                strain: run.strain,
                windows: run.windows,
                layer_fraction: run.layer_fraction,
                global_damping: run.global_damping,
                wall_drag: run.wall_drag,
            },
            ..self.clone()
        }
    }

    /// The scene's identity: FNV-1a (64 bits) of its resolved TOML ([`Scene::to_toml`]), as
    /// 16 hexadecimal digits. Two runs with one identity ran the same scene (threads, dumps and
    /// checkpoint frequency aside: none changes a result).
    pub fn identity(&self) -> Result<String, SimError> {
        let mut scene = self.clone();
        scene.threads = 1;
        scene.output.dump_every = None;
        scene.output.checkpoint_every = None;
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for byte in scene.to_toml()?.bytes() {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(format!("{hash:016x}"))
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Invalid(e.to_string()))
    }
}
