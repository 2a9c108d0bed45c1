//! A scene's `[protocol]` table: what is done with its grains. `shear` (the default) is one
//! steady shear at the scene's `inertial`; `sweep` a list of inertial numbers from one
//! preparation; `transient` the step between rough walls from one I to another (the paper's
//! Fig. 4b, 4c). The run's other keys (`particles`, `strain`, `seed`, `dt_fraction`, ...) are
//! the scene's own.

use crate::SimError;
use crate::protocol::transient::TransientRun;
use serde::{Deserialize, Serialize};

fn one() -> usize {
    1
}
fn preshear_strain() -> f64 {
    TransientRun::paper(0).preshear_strain
}
fn transient_strain() -> f64 {
    TransientRun::paper(0).strain
}
fn windows() -> usize {
    TransientRun::paper(0).windows
}
fn layer_fraction() -> f64 {
    TransientRun::paper(0).layer_fraction
}
fn global_damping() -> f64 {
    TransientRun::paper(0).global_damping
}
fn wall_drag() -> f64 {
    TransientRun::paper(0).wall_drag
}
fn head_on() -> Vec<f64> {
    vec![0.0]
}
fn collide_dt_fraction() -> f64 {
    COLLIDE_DT_FRACTION
}

/// A collision table's time step where the scene does not say: a hundredth of the elastic
/// contact time, as `granular collide`'s (the restitution converges at second order in it:
/// `verification/tests/paper/restitution.rs`).
pub const COLLIDE_DT_FRACTION: f64 = 0.01;

/// The largest time step a collision table takes, as a fraction of the contact time: at a
/// tenth a wall impact's energy balance already fails the 5% limit
/// ([`crate::protocol::collide::RESIDUAL_LIMIT`]; the figure in benches/RESULTS.md, "The limits'
/// figures").
pub const COLLIDE_DT_FRACTION_MAX: f64 = 0.1;

/// The smallest time step a collision table takes, as a fraction of the contact time: a
/// contact of 100,000 steps, a hundredth of an impact's step budget
/// ([`crate::protocol::collide::MAX_COLLISION_STEPS`]), leaving the rest to a damped contact
/// that outlasts the elastic one.
pub const COLLIDE_DT_FRACTION_MIN: f64 = 1e-5;

/// A collision table's normal impact speeds where the scene does not say, in units of the
/// velocity scale `sqrt(P / rho)` (`granular collide`'s 0.01, 0.1 and 1 for the presets).
pub const COLLIDE_SPEEDS: [f64; 3] = [0.01, 0.1, 1.0];

/// The `[protocol]` table, by its `kind`. Unknown keys are refused.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Protocol {
    /// Steady shear at the scene's `inertial`, its `boundary` (Lees-Edwards or walls).
    #[default]
    Shear,
    /// Steady shear at each of `inertial` in turn, each point started from the previous state
    /// (Lees-Edwards), `replicas` independent sweeps from consecutive seeds combined point by
    /// point. The scene's `strain`, `transient_strain` and `blocks` are each point's.
    Sweep {
        /// The inertial numbers, each positive. Required.
        inertial: Vec<f64>,
        /// Independent sweeps (default 1).
        #[serde(default = "one")]
        replicas: usize,
    },
    /// Between rough walls: a pre-shear at I = `from` until steady, then a step to I = `to`,
    /// recorded in `windows` time windows over `strain` (the scene's `strain` is not used).
    Transient {
        /// Inertial number of the pre-shear. Required.
        from: f64,
        /// Inertial number after the step. Required.
        to: f64,
        /// Least strain of the pre-shear (then on until steady). Default 1.
        #[serde(default = "preshear_strain")]
        preshear_strain: f64,
        /// Strain recorded after the step. Default 4.
        #[serde(default = "transient_strain")]
        strain: f64,
        /// Time windows of the record. Default 80.
        #[serde(default = "windows")]
        windows: usize,
        /// The measured middle layer, a fraction of the gap. Default 0.3.
        #[serde(default = "layer_fraction")]
        layer_fraction: f64,
        /// Global damping rate in units of the inverse time scale `sqrt(P / rho) / d`.
        /// Default 0.05.
        #[serde(default = "global_damping")]
        global_damping: f64,
        /// The top wall's drag in the same units. Default 1.
        #[serde(default = "wall_drag")]
        wall_drag: f64,
    },
    /// The binary-collision table of the scene's grains
    /// ([`crate::protocol::collision_table`]): each pair of its size classes with the law
    /// between their materials, or each against a flat wall, at each speed. The scene's run
    /// keys are not used.
    Collide {
        /// Normal impact speeds, each positive. Default [`COLLIDE_SPEEDS`] times the velocity
        /// scale `sqrt(P / rho)` of the scene's pressure and mean density.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        normal_speeds: Option<Vec<f64>>,
        /// Tangential speeds of the contact point, each at least zero. Default `[0]` (head-on).
        #[serde(default = "head_on")]
        tangential_speeds: Vec<f64>,
        /// Each class against a flat wall of infinite mass. Default false (each pair).
        #[serde(default)]
        wall: bool,
        /// Time step as a fraction of each impact's elastic contact time, in
        /// [[`COLLIDE_DT_FRACTION_MIN`], [`COLLIDE_DT_FRACTION_MAX`]]. Default
        /// [`COLLIDE_DT_FRACTION`].
        #[serde(default = "collide_dt_fraction")]
        dt_fraction: f64,
    },
}

impl Protocol {
    /// Whether this is the default, one shear run.
    pub fn is_shear(&self) -> bool {
        *self == Protocol::Shear
    }

    /// The protocol's name (`shear`, `sweep`, `transient`, `collide`).
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::Shear => "shear",
            Protocol::Sweep { .. } => "sweep",
            Protocol::Transient { .. } => "transient",
            Protocol::Collide { .. } => "collide",
        }
    }

    /// Check the table's own values; errors name `protocol.KEY`, the value and the limit.
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            Protocol::Shear => Ok(()),
            Protocol::Sweep { inertial, replicas } => {
                if inertial.is_empty() {
                    return Err(SimError::Invalid(
                        "protocol.inertial = []: a sweep needs at least one inertial number".into(),
                    ));
                }
                if let Some(i) = inertial.iter().find(|i| !(i.is_finite() && **i > 0.0)) {
                    return Err(SimError::Invalid(format!(
                        "protocol.inertial: {i} is not a positive inertial number"
                    )));
                }
                if *replicas == 0 {
                    return Err(SimError::Invalid(
                        "protocol.replicas = 0: at least one replica is needed".into(),
                    ));
                }
                Ok(())
            }
            Protocol::Transient { .. } => Ok(()),
            Protocol::Collide {
                normal_speeds,
                tangential_speeds,
                dt_fraction,
                ..
            } => {
                let speeds = |key: &str, speeds: &[f64], least: &str, ok: fn(f64) -> bool| {
                    if speeds.is_empty() {
                        return Err(SimError::Invalid(format!(
                            "protocol.{key} = []: the table needs at least one speed"
                        )));
                    }
                    match speeds.iter().find(|v| !(v.is_finite() && ok(**v))) {
                        Some(v) => Err(SimError::Invalid(format!(
                            "protocol.{key}: {v} is not a finite speed {least}"
                        ))),
                        None => Ok(()),
                    }
                };
                if let Some(normal) = normal_speeds {
                    speeds("normal_speeds", normal, "above zero", |v| v > 0.0)?;
                }
                speeds(
                    "tangential_speeds",
                    tangential_speeds,
                    "of at least zero",
                    |v| v >= 0.0,
                )?;
                let f = *dt_fraction;
                if !(f.is_finite()
                    && (COLLIDE_DT_FRACTION_MIN..=COLLIDE_DT_FRACTION_MAX).contains(&f))
                {
                    return Err(SimError::Invalid(format!(
                        "protocol.dt_fraction = {f}: must be in [{COLLIDE_DT_FRACTION_MIN}, \
                         {COLLIDE_DT_FRACTION_MAX}] of the contact time"
                    )));
                }
                Ok(())
            }
        }
    }

    /// The collision table this table describes for the grains of `preset` (the default speeds
    /// scaled by its velocity scale); `None` for another kind.
    pub fn collision_table(
        &self,
        preset: &crate::presets::Preset,
    ) -> Option<crate::protocol::collision_table::TableSpec> {
        let Protocol::Collide {
            normal_speeds,
            tangential_speeds,
            wall,
            dt_fraction,
        } = self
        else {
            return None;
        };
        let scale = (preset.pressure / preset.density).sqrt();
        Some(crate::protocol::collision_table::TableSpec {
            normal_speeds: normal_speeds
                .clone()
                .unwrap_or_else(|| COLLIDE_SPEEDS.iter().map(|v| v * scale).collect()),
            tangential_speeds: tangential_speeds.clone(),
            wall: *wall,
            dt_fraction: *dt_fraction,
        })
    }

    /// The transient this table describes for a scene of `particles` grains (walls included),
    /// packing seed `seed`, time step `dt_fraction` and step budget `max_steps`, checked
    /// ([`TransientRun::validate`], its errors in the table's keys); `None` for another kind.
    pub fn transient(
        &self,
        particles: usize,
        seed: u64,
        dt_fraction: f64,
        max_steps: u64,
    ) -> Result<Option<TransientRun>, SimError> {
        let Protocol::Transient {
            from,
            to,
            preshear_strain,
            strain,
            windows,
            layer_fraction,
            global_damping,
            wall_drag,
        } = *self
        else {
            return Ok(None);
        };
        let run = TransientRun {
            particles,
            from,
            to,
            preshear_strain,
            strain,
            seed,
            dt_fraction,
            layer_fraction,
            global_damping,
            wall_drag,
            windows,
            max_steps,
        };
        run.validate()
            .map_err(|e| SimError::Invalid(format!("[protocol] kind = \"transient\": {e}")))?;
        Ok(Some(run))
    }
}
