//! The reproduction's plan and the data it collects: sweeps of DS1, DS2 and DS3 in I
//! (Lees-Edwards at constant sigma_yy) and the transient between rough walls. `granular
//! reproduce` and the findings tests collect the same [`Data`] and judge it by the same checks
//! ([`crate::findings`]).

use crate::Error;
use crate::transient::{TransientReport, transient};
use granular_sim::SimError;
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::transient::TransientRun;
use rayon::prelude::*;
use serde::Serialize;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// Presets swept.
    pub presets: Vec<PresetName>,
    /// Inertial numbers of each sweep, increasing.
    pub inertial: Vec<f64>,
    /// The shear run of each point (its `inertial` is replaced).
    pub template: ShearRun,
    /// The transient.
    pub transient: TransientRun,
}

impl Plan {
    /// `--quick`: 500 grains, nine I from 0.01 to 1, strain 2 per point; the transient with 1000
    /// grains from I = 0.01 to 0.5.
    pub fn quick() -> Self {
        let mut transient = TransientRun::paper(1000);
        transient.from = 0.01;
        Self {
            presets: vec![PresetName::Ds1, PresetName::Ds2, PresetName::Ds3],
            inertial: vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0],
            template: ShearRun {
                particles: 500,
                inertial: 0.0,
                transient_strain: 1.0,
                strain: 2.0,
                blocks: 5,
                seed: 1,
                dt_fraction: 0.02,
                max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
            },
            transient,
        }
    }

    /// `--full`: the paper's 10,000 grains, 13 I log-spaced from 0.001 to 1, strain 5 per
    /// point; the transient from I = 0.001 to 0.5.
    pub fn full() -> Self {
        Self {
            presets: vec![PresetName::Ds1, PresetName::Ds2, PresetName::Ds3],
            inertial: (0..13)
                .map(|k| 10f64.powf(-3.0 + 0.25 * f64::from(k)))
                .collect(),
            template: ShearRun {
                particles: 10_000,
                inertial: 0.0,
                transient_strain: 1.0,
                strain: 5.0,
                blocks: 5,
                seed: 1,
                dt_fraction: 0.02,
                max_steps: granular_sim::limits::DEFAULT_MAX_STEPS,
            },
            transient: TransientRun::paper(10_000),
        }
    }

    /// The verification suite's size: 300 grains, eight I from 0.01 to 1; the transient with
    /// 800 grains from I = 0.01.
    pub fn verification() -> Self {
        let mut plan = Self::quick();
        plan.inertial = vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0];
        plan.template.particles = 300;
        plan.transient.particles = 800;
        plan
    }
}

/// The runs of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Data {
    /// The plan.
    pub plan: Plan,
    /// One sweep per preset, in the plan's order.
    pub sweeps: Vec<(PresetName, Vec<ShearSummary>)>,
    /// The transient.
    pub transient: TransientReport,
}

impl Data {
    /// The sweep of `preset`.
    pub fn sweep(&self, preset: PresetName) -> Option<&[ShearSummary]> {
        self.sweeps
            .iter()
            .find(|(name, _)| *name == preset)
            .map(|(_, points)| points.as_slice())
    }
}

/// Run the sweeps (presets in parallel) and the transient; `progress` is told each point. With
/// `checkpoints`, each sweep saves its state after every point into that folder and resumes
/// from it.
pub fn collect(
    plan: &Plan,
    checkpoints: Option<&std::path::Path>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Data, Error> {
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|e| SimError::output(dir, e))?;
    }
    enum Job {
        Sweep(PresetName),
        Transient,
    }
    /// A sweep or the transient.
    type Outcome = (
        Option<(PresetName, Vec<ShearSummary>)>,
        Option<TransientReport>,
    );
    let jobs: Vec<Job> = plan
        .presets
        .iter()
        .map(|p| Job::Sweep(*p))
        .chain(std::iter::once(Job::Transient))
        .collect();
    let results: Vec<Result<Outcome, Error>> = jobs
        .par_iter()
        .map(|job| match job {
            Job::Sweep(name) => {
                let preset = Preset::new(*name)?;
                let checkpoint = checkpoints.map(|d| d.join(format!("sweep-{name}.json")));
                let points = granular_sim::protocol::sweep::resumable_points(
                    &preset,
                    &plan.inertial,
                    &plan.template,
                    checkpoint.as_deref(),
                    |s| {
                        progress(&format!(
                            "{name}: I = {:.4}, mu_eq7 = {:.4}",
                            s.inertial_number.mean, s.mu_eq7_total.mean
                        ));
                        Ok(())
                    },
                )?;
                Ok((Some((*name, points)), None))
            }
            Job::Transient => {
                let report = transient(&Preset::new(PresetName::Ds1)?, &plan.transient)?;
                progress("transient done");
                Ok((None, Some(report)))
            }
        })
        .collect();
    let mut sweeps = Vec::new();
    let mut report = None;
    for result in results {
        let (sweep, transient) = result?;
        sweeps.extend(sweep);
        if transient.is_some() {
            report = transient;
        }
    }
    Ok(Data {
        plan: plan.clone(),
        sweeps,
        transient: report.ok_or_else(|| Error::Invalid("the transient did not run".into()))?,
    })
}
