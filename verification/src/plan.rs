//! The reproduction's plan and the data it collects: sweeps of DS1, DS2 and DS3 in I
//! (Lees-Edwards at constant sigma_yy) and the transient between rough walls. `granular
//! reproduce` and the findings tests collect the same [`Data`] and judge it by the same checks
//! ([`crate::findings`]).

use crate::Error;
use crate::series::SeriesSweep;
use crate::transient::{TransientReport, transient};
use granular_sim::SimError;
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::shear::ShearRun;
use granular_sim::protocol::transient::TransientRun;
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
    /// Independent sweeps of each preset (packings from consecutive seeds), combined point by
    /// point; 1 unless asked for.
    pub replicas: usize,
    /// The thickness of the transient's wall layers where not the preset's (one largest grain):
    /// two of DS1's largest grains at the paper's size, where a grain squeezed through a
    /// one-grain wall at 2000 grains (not written where `None`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient_wall_thickness: Option<f64>,
    /// The size and parameter series: further sweeps of the same I, each from one packing
    /// (empty but at the paper's size; not written where empty).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub series: Vec<SeriesSweep>,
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
                ledger: true,
            },
            transient,
            replicas: 1,
            transient_wall_thickness: None,
            series: Vec::new(),
        }
    }

    /// `--paper`: the paper's 10,000 grains in every sweep and in the transient, everything
    /// else as [`Plan::quick`] (the same nine I from 0.01 to 1, strain 2 a point, the transient
    /// from I = 0.01 to 0.5), so that the two differ in size alone; and the size and parameter
    /// series ([`crate::series::paper_series`]).
    pub fn paper() -> Self {
        Self {
            series: crate::series::paper_series(),
            transient_wall_thickness: Some(PAPER_WALL_THICKNESS),
            ..Self::quick().with_particles(PAPER_PARTICLES)
        }
    }

    /// The same plan with `particles` grains in every sweep and in the transient (a size
    /// series: `granular reproduce --particles N`).
    pub fn with_particles(mut self, particles: usize) -> Self {
        self.template.particles = particles;
        self.transient.particles = particles;
        self
    }

    /// How many independent values each point's error comes from, `n` in Student's t with
    /// `n - 1` degrees of freedom: the replicas where there are several (the findings then judge
    /// by the error across them), the blocks of the one run otherwise.
    pub fn error_samples(&self) -> usize {
        if self.replicas > 1 {
            self.replicas
        } else {
            self.template.blocks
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

/// The checkpoint file of `name`'s sweep from the packing of `seed`, `first` the plan's seed
/// (`sweep-ds1.json`, the replicas beyond the first `sweep-ds1-seed2.json`, ...).
pub(crate) fn sweep_file(name: PresetName, seed: u64, first: u64) -> String {
    if seed == first {
        format!("sweep-{name}.json")
    } else {
        format!("sweep-{name}-seed{seed}.json")
    }
}

/// The checkpoint file of a series sweep (`series-ds1-n2000.json`).
pub(crate) fn series_file(sweep: &SeriesSweep) -> String {
    format!("series-{}.json", sweep.label())
}

/// The paper's system size: grains of each sweep and of the transient.
pub const PAPER_PARTICLES: usize = 10_000;

/// The paper-size transient's wall layers: two of DS1's largest grains (1.2).
pub const PAPER_WALL_THICKNESS: f64 = 2.4;

/// The runs of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Data {
    /// The plan.
    pub plan: Plan,
    /// One sweep per preset, in the plan's order, with the errors the findings judge by: with
    /// replicas, the means over them with the standard error across them; without, the block
    /// errors of the one run.
    pub sweeps: Vec<(PresetName, Vec<ShearSummary>)>,
    /// With replicas, the same means with the block error of each mean, `sqrt(sum e_i^2) / R`
    /// (empty without replicas: `sweeps` holds the block errors then).
    pub block_errors: Vec<(PresetName, Vec<ShearSummary>)>,
    /// The transient.
    pub transient: TransientReport,
    /// Each sweep of the plan's series with its points (block errors), in the plan's order.
    pub series: Vec<(SeriesSweep, Vec<ShearSummary>)>,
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

/// Run the sweeps (presets and their replicas in parallel) and the transient; `progress` is
/// told each point. The series' sweeps begin first, in their order (they are small, so that an
/// invocation stopped early has them), then the rest, the most grain-steps first; each thread
/// of the pool takes the next job as it finishes one ([`crate::schedule`]). With
/// `checkpoints`, each sweep saves its state after every point into that folder
/// (`sweep-ds1.json`, the replicas beyond the first `sweep-ds1-seed2.json`, ...) and its running
/// point beside it (`sweep-ds1.point.json`) every
/// [`granular_sim::protocol::sweep::POINT_CHECKPOINT_EVERY`], the transient into
/// `transient.json` as often and once finished, and each resumes from its file.
pub fn collect(
    plan: &Plan,
    checkpoints: Option<&std::path::Path>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Data, Error> {
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|e| SimError::output(dir, e))?;
    }
    if plan.replicas == 0 {
        return Err(Error::Invalid(
            "replicas = 0: at least one replica is needed".into(),
        ));
    }
    enum Job {
        /// A preset's sweep from the packing of this seed.
        Sweep(PresetName, u64),
        Transient,
        /// The series' sweep of this index.
        Series(usize),
    }
    /// A sweep, the transient or a series' sweep.
    enum Outcome {
        Sweep(PresetName, Vec<ShearSummary>),
        Transient(Box<TransientReport>),
        Series(usize, Vec<ShearSummary>),
    }
    let seed = plan.template.seed;
    let last = seed.checked_add(plan.replicas as u64 - 1).ok_or_else(|| {
        Error::Invalid(format!(
            "seed = {seed} with replicas = {}: the replicas' seeds pass 2^64",
            plan.replicas
        ))
    })?;
    let jobs: Vec<Job> = (0..plan.series.len())
        .map(Job::Series)
        .chain(
            plan.presets
                .iter()
                .flat_map(|p| (seed..=last).map(|s| Job::Sweep(*p, s))),
        )
        .chain(std::iter::once(Job::Transient))
        .collect();
    // What orders the jobs after the series: the grain-steps of each at its least strains (zero
    // where the preset is unknown: the job says why when it runs).
    let grain_steps = |job: &Job| -> f64 {
        match job {
            Job::Sweep(name, replica_seed) => Preset::new(*name).map_or(0.0, |preset| {
                let run = |inertial: f64| ShearRun {
                    inertial,
                    seed: *replica_seed,
                    ..plan.template
                };
                let strain = plan.template.transient_strain + plan.template.strain;
                let steps: f64 = (plan.inertial.iter())
                    .map(|&i| strain * run(i).steps_per_strain(&preset))
                    .sum();
                steps * plan.template.particles as f64
            }),
            Job::Transient => Preset::new(PresetName::Ds1).map_or(0.0, |preset| {
                plan.transient.least_steps(&preset) * plan.transient.particles as f64
            }),
            Job::Series(_) => 0.0,
        }
    };
    let costs: Vec<f64> = jobs.iter().map(grain_steps).collect();
    // One sweep of the plan's I, checkpointed in `file` of the folder, each point told.
    let sweep_points = |preset: &Preset, template: &ShearRun, file: &str, label: &str| {
        granular_sim::protocol::sweep::resumable_points(
            preset.law()?,
            preset,
            &plan.inertial,
            template,
            checkpoints.map(|d| d.join(file)).as_deref(),
            |s| {
                progress(&format!(
                    "{label}: I = {:.4}, mu_eq7 = {:.4}",
                    s.inertial_number.mean, s.mu_eq7_total.mean
                ));
                Ok(())
            },
        )
    };
    // The same between rough walls, each point its own preparation.
    let walls_points = |preset: &Preset, template: &ShearRun, file: &str, label: &str| {
        granular_sim::protocol::walls_sweep::walls_points(
            preset.law()?,
            preset,
            &plan.inertial,
            template,
            checkpoints.map(|d| d.join(file)).as_deref(),
            granular_sim::protocol::sweep::PointCheckpoints::default(),
            |s| {
                progress(&format!(
                    "{label}: I = {:.4}, mu_eq7 = {:.4}",
                    s.inertial_number.mean, s.mu_eq7_total.mean
                ));
                Ok(())
            },
        )?
        .ok_or_else(|| Error::Invalid(format!("{label}: the sweep halted")))
    };
    let run = |k: usize| -> Result<Outcome, Error> {
        let Some(job) = jobs.get(k) else {
            return Err(Error::Invalid(format!("job {k} of {}", jobs.len())));
        };
        match job {
            Job::Sweep(name, replica_seed) => {
                let preset = Preset::new(*name)?;
                let file = sweep_file(*name, *replica_seed, seed);
                let template = ShearRun {
                    seed: *replica_seed,
                    ..plan.template
                };
                let label = format!("{name} (seed {replica_seed})");
                let points = sweep_points(&preset, &template, &file, &label)?;
                Ok(Outcome::Sweep(*name, points))
            }
            Job::Series(k) => {
                let sweep = &plan.series[*k];
                let label = sweep.label();
                let preset = sweep.preset()?;
                let template = ShearRun {
                    particles: sweep.particles,
                    ..plan.template
                };
                let file = series_file(sweep);
                let points = if sweep.walls.is_some() {
                    walls_points(&preset, &template, &file, &format!("series {label}"))?
                } else {
                    sweep_points(&preset, &template, &file, &format!("series {label}"))?
                };
                Ok(Outcome::Series(*k, points))
            }
            Job::Transient => {
                let mut preset = Preset::new(PresetName::Ds1)?;
                if let Some(thickness) = plan.transient_wall_thickness {
                    preset.wall_thickness = thickness;
                }
                let report = match checkpoints {
                    None => transient(&preset, &plan.transient)?,
                    Some(dir) => {
                        use granular_sim::protocol::runner::{Monitor, resumable_transient};
                        let mut monitor = Monitor {
                            checkpoint: Some(dir.join("transient.json")),
                            checkpoint_every: granular_sim::protocol::sweep::POINT_CHECKPOINT_EVERY,
                            ..Monitor::quiet()
                        };
                        let record =
                            resumable_transient(&preset, &plan.transient, &mut monitor)?
                                .ok_or_else(|| Error::Invalid("the transient halted".into()))?;
                        crate::transient::analyse(&record)?
                    }
                };
                progress("transient done");
                Ok(Outcome::Transient(Box::new(report)))
            }
        }
    };
    let results = crate::schedule::run_longest_first(&costs, plan.series.len(), &run);
    let mut runs: Vec<(PresetName, Vec<ShearSummary>)> = Vec::new();
    let mut report = None;
    let mut series = Vec::new();
    for result in results {
        match result? {
            Outcome::Sweep(name, points) => runs.push((name, points)),
            Outcome::Transient(transient) => report = Some(*transient),
            Outcome::Series(k, points) => series.push((plan.series[k].clone(), points)),
        }
    }
    let (sweeps, block_errors) = if plan.replicas == 1 {
        (runs, Vec::new())
    } else {
        // The replicas of each preset, in seed order, combined point by point.
        let mut sweeps = Vec::new();
        let mut block_errors = Vec::new();
        for name in &plan.presets {
            let replicas: Vec<&Vec<ShearSummary>> = runs
                .iter()
                .filter(|(n, _)| n == name)
                .map(|(_, s)| s)
                .collect();
            let combined =
                granular_sim::measure::replicas::replicated_sweeps(&replicas, plan.inertial.len())?;
            sweeps.push((*name, combined.iter().map(|c| c.across.clone()).collect()));
            block_errors.push((*name, combined.into_iter().map(|c| c.block).collect()));
        }
        (sweeps, block_errors)
    };
    Ok(Data {
        plan: plan.clone(),
        sweeps,
        block_errors,
        transient: report.ok_or_else(|| Error::Invalid("the transient did not run".into()))?,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::Plan;

    /// A point's error comes from its run's blocks, or from the replicas where there are several:
    /// finding 1's Student-t takes one fewer degrees of freedom than these.
    #[test]
    fn the_paper_plan_is_the_quick_one_at_the_papers_size() {
        let paper = Plan::paper();
        assert_eq!(paper.template.particles, super::PAPER_PARTICLES);
        assert_eq!(paper.transient.particles, super::PAPER_PARTICLES);
        // Everything else as the quick plan: a size series differs in size alone.
        assert_eq!(
            paper.clone().with_particles(500).template,
            Plan::quick().template
        );
        assert_eq!(paper.series, crate::series::paper_series());
        let mut quick = Plan::quick().with_particles(super::PAPER_PARTICLES);
        quick.series = paper.series.clone();
        quick.transient_wall_thickness = Some(super::PAPER_WALL_THICKNESS);
        assert_eq!(quick, paper);
        quick.transient.particles = 1000;
        assert_eq!(quick.transient, Plan::quick().transient);
    }

    #[test]
    fn errors_come_from_the_blocks_or_the_replicas() {
        let mut plan = Plan::quick();
        assert_eq!(plan.error_samples(), plan.template.blocks);
        plan.replicas = 8;
        assert_eq!(plan.error_samples(), 8);
    }
}
