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
}

impl Protocol {
    /// Whether this is the default, one shear run.
    pub fn is_shear(&self) -> bool {
        *self == Protocol::Shear
    }

    /// The protocol's name (`shear`, `sweep`, `transient`).
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::Shear => "shear",
            Protocol::Sweep { .. } => "sweep",
            Protocol::Transient { .. } => "transient",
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
        }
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
