//! What `granular reproduce` writes: the figures like the paper's (2a, 2b, 3a, 3b, 4b, 4c), the
//! sweep's CSV and JSON, the findings in JSON, and REPRODUCTION.md with each finding, reproduced
//! or not, beside the paper's claim. Every verdict is the one `verification::findings` judges.

use crate::error::Error;
use crate::report::plot::{Axes, Mark, Marker, PALETTE, REFERENCE, RGBColor, Series, plot};
use granular_sim::SimError;
use granular_sim::measure::summary::{Estimate, ShearSummary};
use granular_sim::names::Named;
use granular_sim::presets::{Preset, PresetName};
use std::fmt::Write as _;
use std::path::Path;
use verification::Data;
use verification::findings::f1::agreement;
use verification::findings::f2::rate_strengthening;
use verification::findings::f3::{coordination_scaling, z_phi_over_i};
use verification::findings::f4::{dissipation_scaling, gamma_n_ratio, gamma_s_ratio};
use verification::findings::f5::crossover;
use verification::findings::{f1, f2, f3, f4, f5, f6, f7};

fn output(path: &Path, e: impl ToString) -> SimError {
    SimError::output(path, e.to_string())
}

fn axes(title: &str, x: &str, y: &str, log_x: bool, log_y: bool) -> Axes {
    Axes {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        log_x,
        log_y,
    }
}

fn points(sweep: &[ShearSummary], value: impl Fn(&ShearSummary) -> f64) -> Vec<(f64, f64)> {
    sweep
        .iter()
        .map(|s| (s.inertial_number.mean, value(s)))
        .collect()
}

/// A measured quantity of one preset against I: its preset's colour, the quantity's marker,
/// error bars from `estimate` (the errors the findings judge by).
fn measured(
    label: String,
    sweep: &[ShearSummary],
    color: RGBColor,
    marker: Marker,
    estimate: fn(&ShearSummary) -> Estimate,
) -> Series {
    Series {
        label,
        points: points(sweep, |s| estimate(s).mean),
        errors: sweep.iter().map(|s| estimate(s).error).collect(),
        mark: Mark::Points,
        marker,
        color: Some(color),
    }
}

/// A derived quantity (no error of its own) of one preset against I.
fn derived(
    label: String,
    sweep: &[ShearSummary],
    color: RGBColor,
    marker: Marker,
    value: fn(&ShearSummary) -> f64,
) -> Series {
    Series {
        label,
        points: points(sweep, value),
        mark: Mark::Points,
        marker,
        color: Some(color),
        ..Series::default()
    }
}

/// A reference drawn in black: a guide `c I^p` through `(at, value)` over the sweep's range of
/// I, or the paper's crossover as a vertical line.
fn guide(label: String, sweep: &[ShearSummary], exponent: f64, at: f64, value: f64) -> Series {
    let scale = value / at.powf(exponent);
    Series {
        label,
        points: points(sweep, |s| scale * s.inertial_number.mean.powf(exponent)),
        mark: Mark::Dashed,
        color: Some(REFERENCE),
        ..Series::default()
    }
}

/// The colour of a preset: DS1, DS2, DS3 the palette's first three.
fn preset_color(name: PresetName) -> RGBColor {
    match name {
        PresetName::Ds1 => PALETTE[0],
        PresetName::Ds2 => PALETTE[1],
        PresetName::Ds3 => PALETTE[2],
    }
}

fn figures(dir: &Path, data: &Data) -> Result<(), Error> {
    let bars = if data.plan.replicas > 1 {
        format!("bars: error across {} replicas", data.plan.replicas)
    } else {
        "bars: block standard error".to_string()
    };
    let (mut mu, mut parts, mut coordination, mut gamma) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for (name, sweep) in &data.sweeps {
        let label = name.name().to_uppercase();
        let color = preset_color(*name);
        mu.push(measured(
            format!("{label} Eq. 7"),
            sweep,
            color,
            Marker::Circle,
            |s| s.mu_eq7_total,
        ));
        mu.push(measured(
            format!("{label} Eq. 5"),
            sweep,
            color,
            Marker::Triangle,
            |s| s.mu_eq5,
        ));
        parts.push(measured(
            format!("{label} μ_n"),
            sweep,
            color,
            Marker::Circle,
            |s| s.mu_n,
        ));
        parts.push(measured(
            format!("{label} μ_s"),
            sweep,
            color,
            Marker::Square,
            |s| s.mu_s,
        ));
        for s in sweep {
            low = low.min(s.mu_n.mean.min(s.mu_s.mean));
            high = high.max(s.mu_n.mean.max(s.mu_s.mean));
        }
        coordination.push(derived(
            format!("{label} Z φ/I"),
            sweep,
            color,
            Marker::Circle,
            z_phi_over_i,
        ));
        if *name == PresetName::Ds1
            && let Ok((low_fit, high_fit)) = coordination_scaling(sweep)
        {
            for e in [&low_fit, &high_fit] {
                let c = e.fit.parameters[0].value;
                let p = e.exponent.value;
                let range: Vec<f64> = sweep
                    .iter()
                    .map(|s| s.inertial_number.mean)
                    .filter(|i| (e.range.0..=e.range.1).contains(i))
                    .collect();
                coordination.push(Series {
                    label: format!("DS1 fit, I^{p:.2}"),
                    points: range.iter().map(|&i| (i, c * i.powf(p))).collect(),
                    mark: Mark::Line,
                    color: Some(color),
                    ..Series::default()
                });
            }
        }
        gamma.push(derived(
            format!("{label} Γ_n/Γ~"),
            sweep,
            color,
            Marker::Circle,
            gamma_n_ratio,
        ));
        gamma.push(derived(
            format!("{label} Γ_s/Γ~"),
            sweep,
            color,
            Marker::Square,
            gamma_s_ratio,
        ));
    }
    if let Some((_, first)) = data.sweeps.first()
        && let (Some(start), Some(end)) = (first.first(), first.last())
    {
        // The paper's slopes, through the first preset's first and last points.
        let (i0, i1) = (start.inertial_number.mean, end.inertial_number.mean);
        coordination.push(guide(
            "paper: I^-1 (low I)".into(),
            first,
            -1.0,
            i0,
            z_phi_over_i(start),
        ));
        coordination.push(guide(
            "paper: I^-2 (high I)".into(),
            first,
            -2.0,
            i1,
            z_phi_over_i(end),
        ));
        let mid = &first[first.len() / 2];
        gamma.push(guide(
            "paper: Γ_s/Γ~ ∝ I²".into(),
            first,
            2.0,
            mid.inertial_number.mean,
            gamma_s_ratio(mid),
        ));
        // The paper's crossovers of μ_n and μ_s (finding 5; none for DS2).
        for (name, at) in [(PresetName::Ds1, 0.62), (PresetName::Ds3, 0.55)] {
            if low.is_finite() {
                parts.push(Series {
                    label: format!("paper: {} crossover, I = {at}", name.name().to_uppercase()),
                    points: vec![(at, low), (at, high)],
                    mark: Mark::Dashed,
                    color: Some(preset_color(name)),
                    ..Series::default()
                });
            }
        }
    }
    let title = |text: &str| format!("{text} ({bars})");
    plot(
        &dir.join("fig2a.png"),
        &axes(
            &title("Fig. 2a: μ(I), Eq. 7 and Eq. 5"),
            "I",
            "μ",
            false,
            false,
        ),
        &mu,
    )?;
    plot(
        &dir.join("fig2a_log.png"),
        &axes(
            &title("Fig. 2a inset: μ(I) on log I"),
            "I",
            "μ",
            true,
            false,
        ),
        &mu,
    )?;
    plot(
        &dir.join("fig2b.png"),
        &axes(
            &title("Fig. 2b: μ_n and μ_s (Eq. 8)"),
            "I",
            "μ",
            true,
            false,
        ),
        &parts,
    )?;
    plot(
        &dir.join("fig3a.png"),
        &axes(
            "Fig. 3a: Z φ / I with the fitted and the paper's slopes",
            "I",
            "Z φ / I",
            true,
            true,
        ),
        &coordination,
    )?;
    plot(
        &dir.join("fig3b.png"),
        &axes(
            "Fig. 3b: dissipation per contact over Γ~",
            "I",
            "Γ / Γ~",
            true,
            true,
        ),
        &gamma,
    )?;
    Ok(())
}

/// The identity of each sweep's scene: its preset's, with the plan's run keys and points.
fn scenes(data: &Data) -> Result<Vec<String>, SimError> {
    data.sweeps
        .iter()
        .map(|(name, _)| {
            granular_sim::io::scene::Scene {
                preset: *name,
                ..Default::default()
            }
            .as_sweep(&data.plan.template, &data.plan.inertial, data.plan.replicas)
            .identity()
        })
        .collect()
}

/// Every point of every sweep, with its block errors and, with replicas, those across them;
/// `scenes` the sweeps' scene identities.
fn rows<'a>(
    data: &'a Data,
    scenes: &'a [String],
) -> impl Iterator<Item = crate::report::sweep::SweepRow<'a>> {
    let replicas = data.plan.replicas;
    data.sweeps
        .iter()
        .zip(scenes)
        .enumerate()
        .flat_map(move |(k, ((name, sweep), scene))| {
            // With replicas, `sweeps` holds the errors across them, `block_errors` the block ones.
            let block = data.block_errors.get(k).map(|(_, b)| b);
            sweep.iter().enumerate().map(move |(p, s)| {
                let (block, across) = match block.and_then(|b| b.get(p)) {
                    Some(b) => (b, Some(s)),
                    None => (s, None),
                };
                crate::report::sweep::SweepRow {
                    preset: name.name(),
                    scene,
                    block,
                    across,
                    replicas,
                }
            })
        })
}

fn csv(dir: &Path, data: &Data) -> Result<(), SimError> {
    let path = dir.join("sweep.csv");
    let scenes = scenes(data)?;
    let text = crate::report::sweep::csv(rows(data, &scenes)).map_err(|e| output(&path, e))?;
    std::fs::write(&path, text).map_err(|e| output(&path, e))
}

/// Yes or no, as the report prints it.
fn verdict(holds: bool) -> &'static str {
    if holds {
        "reproduced"
    } else {
        "NOT reproduced"
    }
}

/// One sweep's grain-steps and run time in seconds, summed over its points: each point's own
/// steps times its grains, over its measured throughput for the time. A Lees-Edwards sweep's
/// points continue one simulation, whose `steps` count from its preparation, so a point's own
/// steps are the difference from the point before (`continued`); a sweep between walls
/// prepares each point anew.
fn sweep_cost(points: &[ShearSummary], continued: bool) -> (f64, f64) {
    let mut before = 0;
    let (mut grain_steps, mut seconds) = (0.0, 0.0);
    for s in points {
        let own = if continued {
            s.steps.saturating_sub(before)
        } else {
            s.steps
        };
        before = s.steps;
        let work = own as f64 * s.particles as f64;
        grain_steps += work;
        seconds += work / s.particle_steps_per_second.max(f64::MIN_POSITIVE);
    }
    (grain_steps, seconds)
}

/// The sweep points' grain-steps and run time in hours, summed over every sweep
/// ([`sweep_cost`]; the replicas of a replicated sweep counted by the plan's number of them).
fn points_cost(data: &Data) -> (f64, f64) {
    let add = |a: (f64, f64), b: (f64, f64)| (a.0 + b.0, a.1 + b.1);
    let presets = data
        .sweeps
        .iter()
        .map(|(_, points)| sweep_cost(points, true))
        .fold((0.0, 0.0), add);
    let series = data
        .series
        .iter()
        .map(|(sweep, points)| sweep_cost(points, sweep.walls.is_none()))
        .fold((0.0, 0.0), add);
    let replicas = data.plan.replicas as f64;
    (
        presets.0 * replicas + series.0,
        (presets.1 * replicas + series.1) / 3600.0,
    )
}

fn findings_markdown(data: &Data, seconds: f64) -> Result<String, Error> {
    let mut md = String::new();
    let cost = points_cost(data);
    let plan = &data.plan;
    let _ = writeln!(md, "# Reproduction of the paper's findings\n");
    let _ = writeln!(
        md,
        "Presets {:?} (docs/physics.md §6: Hertz + viscoelastic damping + history, Kn = 1e5, \
         Kt = 2/7 Kn), {} grains per sweep, I = {:?}, strain {} per point after the steady-state \
         test, Lees-Edwards at constant sigma_yy = 1. Transient: {} grains between rough walls, \
         I = {} to {}, wall drag {}, global damping {}{}. Wall time of this invocation {:.0} s \
         (sweep points found in the run folder's checkpoints are not run again); the sweep \
         points' own work, summed over every invocation that ran them, {:.3e} grain-steps in \
         {:.1} h (each point's own steps, its preparation's included, times its grains, over \
         its measured throughput for the time: wall-clock, so a point that shared the machine \
         or was stopped counts the whole; points that ran side by side each counted, the \
         transient not).\n",
        plan.presets.iter().map(|p| p.name()).collect::<Vec<_>>(),
        plan.template.particles,
        plan.inertial,
        plan.template.strain,
        plan.transient.particles,
        plan.transient.from,
        plan.transient.to,
        plan.transient.wall_drag,
        plan.transient.global_damping,
        plan.transient_wall_thickness
            .map_or(String::new(), |t| format!(", wall layers {t} thick")),
        seconds,
        cost.0,
        cost.1
    );
    if data.plan.replicas > 1 {
        let _ = writeln!(
            md,
            "Errors are standard errors across {} replicas (packings from seeds {} to {}), by \
             which the findings are judged; intervals are 95%.\n",
            data.plan.replicas,
            data.plan.template.seed,
            data.plan.template.seed + data.plan.replicas as u64 - 1
        );
        replicas_markdown(&mut md, data);
    } else {
        let _ = writeln!(md, "Errors are block standard errors; intervals are 95%.\n");
    }
    finding_1(&mut md, &f1::check(data)?, data.plan.replicas > 1);
    let _ = writeln!(
        md,
        "## 2. mu rises with I; 6. DS3 above DS1 with a similar shape\n"
    );
    finding_2(&mut md, &f2::check(data)?);
    finding_6(&mut md, &f6::check(data)?);
    finding_3(&mut md, &f3::check(data)?);
    finding_4(&mut md, &f4::check(data)?);
    finding_5(&mut md, &f5::check(data)?);
    finding_7(&mut md, data, &f7::check(data)?);
    if !data.series.is_empty() {
        series_markdown(&mut md, data)?;
    }
    let _ = writeln!(
        md,
        "Figures: fig2a.png (and fig2a_log.png, the inset on log I), fig2b.png, fig3a.png, \
         fig3b.png, fig4b.png, fig4c.png. Data: sweep.csv, sweep.json, transient.csv, \
         transient.json, findings.json."
    );
    Ok(md)
}

/// How the scatter between the replicas compares with the block errors within them
/// ([`verification::replicas`]), quantity by quantity, each preset's points and all pooled.
fn replicas_markdown(md: &mut String, data: &Data) {
    use verification::replicas::{ErrorRatio, QUANTITIES, quantity_ratio};
    let _ = writeln!(
        md,
        "## The errors: scatter between replicas against block errors\n\n\
         Each entry is rho, the standard deviation of the replicas' means at a point in units \
         of their block errors' root mean square, pooled over the points (chi-squared with \
         points x (replicas - 1) degrees of freedom where the block errors are right: rho = 1), \
         with its 95% interval. Where rho exceeds 1 the block errors understate the scatter \
         between packings, and a verdict judged by them is that much too confident.\n"
    );
    let mut header = String::from("| set |");
    let mut rule = String::from("|---|");
    for (name, _) in QUANTITIES {
        header += &format!(" {name} |");
        rule += "---|";
    }
    let _ = writeln!(md, "{header}\n{rule}");
    let cell = |r: Option<ErrorRatio>| {
        r.map_or("n/a".to_string(), |r| {
            format!(
                "{:.2} [{:.2}, {:.2}] ({:.0})",
                r.ratio, r.interval.0, r.interval.1, r.degrees_of_freedom
            )
        })
    };
    let replicas = data.plan.replicas;
    let (mut all_across, mut all_block) = (Vec::new(), Vec::new());
    for ((name, across), (_, block)) in data.sweeps.iter().zip(&data.block_errors) {
        let mut line = format!("| {name} |");
        for (_, value) in QUANTITIES {
            line += &format!(
                " {} |",
                cell(quantity_ratio(across, block, replicas, value))
            );
        }
        let _ = writeln!(md, "{line}");
        all_across.extend(across.iter().cloned());
        all_block.extend(block.iter().cloned());
    }
    let mut line = String::from("| all |");
    for (_, value) in QUANTITIES {
        line += &format!(
            " {} |",
            cell(quantity_ratio(&all_across, &all_block, replicas, value))
        );
    }
    let _ = writeln!(md, "{line}\n");
}

/// The size and parameter series beside the plan's own sweeps, each judged on findings 2 to 5
/// ([`verification::series`]).
fn series_markdown(md: &mut String, data: &Data) -> Result<(), Error> {
    let _ = writeln!(
        md,
        "## Size and parameter series (findings 2 to 5 on each sweep)\n\n\
         The plan's sweeps at {} grains, then each preset at other sizes, then DS1 with one \
         parameter of its material changed (`gamma_t` = `gamma_n` / 2 throughout). Block errors; \
         intervals 95%; data in series.json. What the series say of the findings this run does \
         not reproduce (size, damping or grain friction) is read in README.md beside this \
         file.\n",
        data.plan.template.particles
    );
    let own = data.sweeps.iter().map(|(name, points)| {
        let label = format!("{name}-n{}", data.plan.template.particles);
        let preset = Preset::new(*name).map_err(verification::Error::from);
        (label, preset, points.as_slice())
    });
    let series = data
        .series
        .iter()
        .map(|(sweep, points)| (sweep.label(), sweep.preset(), points.as_slice()));
    let _ = writeln!(
        md,
        "{}",
        verification::series::judged_table(own.chain(series))
    );
    Ok(())
}

/// series.json: each series sweep, what it changes and its points as sweep.json writes them.
fn series_json(dir: &Path, data: &Data) -> Result<(), SimError> {
    let path = dir.join("series.json");
    let sweeps: Vec<serde_json::Value> = data
        .series
        .iter()
        .map(|(sweep, points)| {
            serde_json::json!({
                "label": sweep.label(),
                "sweep": sweep,
                "points": points
                    .iter()
                    .map(|s| crate::report::sweep::replicated_row(s, None, 1))
                    .collect::<Vec<_>>(),
            })
        })
        .collect();
    std::fs::write(&path, format!("{:#}\n", serde_json::Value::Array(sweeps)))
        .map_err(|e| output(&path, e))
}

fn yes_no(holds: bool) -> &'static str {
    if holds { "yes" } else { "no" }
}

fn finding_1(md: &mut String, v: &f1::Verdict, replicated: bool) {
    let _ = writeln!(
        md,
        "## 1. Eq. 5 agrees with Eq. 7 (paper: within 0.05, every set and I)\n"
    );
    let _ = writeln!(
        md,
        "| set | I | Eq. 5 | Eq. 7 total | Eq. 7 contact | kinetic share | Eq. 5 - Eq. 7 | pressure control | unexplained | within 3 SE | within 0.01 |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for p in &v.points {
        let a = &p.agreement;
        let _ = writeln!(
            md,
            "| {} | {:.4} | {:.4} +- {:.4} | {:.4} +- {:.4} | {:.4} | {:+.4} +- {:.4} | {:+.4} +- {:.4} | {:+.4} +- {:.4} | {:+.4} | {} | {} |",
            p.preset,
            a.inertial,
            a.eq5.mean,
            a.eq5.error,
            a.eq7_total.mean,
            a.eq7_total.error,
            a.eq7_contact.mean,
            a.kinetic_share.mean,
            a.kinetic_share.error,
            a.difference.mean,
            a.difference.error,
            a.pressure_control.mean,
            a.pressure_control.error,
            a.unexplained.mean,
            yes_no(p.agrees),
            yes_no(p.within_hundredth)
        );
    }
    let means: Vec<String> = v
        .means
        .iter()
        .map(|m| {
            format!(
                "{} {:+.4} +- {:.4}",
                m.preset, m.difference.mean, m.difference.error
            )
        })
        .collect();
    let within = v.points.iter().filter(|p| p.within_hundredth).count();
    let total = v.points.len();
    let _ = writeln!(
        md,
        "\nMean of Eq. 5 - Eq. 7 over each sweep: {}. Within 0.01 at {within} of {total} points; \
         at the others the block error of the difference is itself near 0.01.\n\n\
         The pressure control (the cell height follows sigma_yy at the rate max(gammadot, 0.05)) \
         takes energy out of the flow when the pressure fluctuates; its share is largest for \
         DS2 at high I. Eq. 5 plus that share less Eq. 7 is the unexplained column: the \
         integrator's residual.\n\n\
         Finding 1 (Eq. 5 - Eq. 7 within three of its {} standard errors, or Eq. 5 plus the \
         pressure control's share within three standard errors of Eq. 7, at all points but as \
         many as chance leaves outside: with {} {} a point lies outside three errors with \
         probability {:.3} where the two are equal, so at most {} of {total} with probability \
         99%; here {}; none beyond {:.1} errors, the 1% family-wise bound; each set's mean \
         difference within 0.01 and three of its standard errors): **{}**.\n",
        means.join("; "),
        if replicated { "replica" } else { "block" },
        v.blocks,
        if replicated { "replicas" } else { "blocks" },
        v.criteria.beyond_three,
        v.criteria.most_outside,
        v.outside,
        v.criteria.bound,
        verdict(v.agrees())
    );
}

fn finding_2(md: &mut String, v: &f2::Verdict) {
    let _ = writeln!(
        md,
        "| set | d mu / d ln I (95%) | Jop mu_1, mu_2, I_0 |\n|---|---|---|"
    );
    for (name, fits) in &v.sets {
        let b = &fits.log_linear.parameters[1];
        let jop = fits
            .jop
            .as_ref()
            .map_or("did not converge".to_string(), |f| {
                f.parameters
                    .iter()
                    .map(|p| format!("{:.3} +- {:.3}", p.value, p.standard_error))
                    .collect::<Vec<_>>()
                    .join(", ")
            });
        let _ = writeln!(
            md,
            "| {name} | {:.4} [{:.4}, {:.4}] | {jop} |",
            b.value, b.lower, b.upper
        );
    }
    let _ = writeln!(md, "\nFinding 2: **{}**.\n", verdict(v.rising()));
}

fn finding_6(md: &mut String, v: &f6::Verdict) {
    let text: Vec<String> = v
        .shifts
        .iter()
        .map(|(i, d)| format!("{i:.3}: {:+.4} +- {:.4}", d.mean, d.error))
        .collect();
    let _ = writeln!(
        md,
        "DS3 - DS1 (Eq. 7) at each I: {}. Mean shift {:+.4} +- {:.4}.\n\n\
         Finding 6: above three standard errors at every I: **{}**; on average over the \
         sweep, above two of its standard errors: **{}** (the slopes are in the table).\n",
        text.join("; "),
        v.mean.mean,
        v.mean.error,
        verdict(v.above_everywhere()),
        verdict(v.above_on_average())
    );
}

fn finding_3(md: &mut String, v: &f3::Verdict) {
    let (low, high) = (&v.low, &v.high);
    let _ = writeln!(
        md,
        "## 3. Z phi / I: I^-1 at low I, I^-2 at high I (DS1)\n\n\
         Below I = 0.05 ({} points): exponent {:.3} [{:.3}, {:.3}], paper -1: **{}**.\n\
         Above I = 0.2 ({} points): exponent {:.3} [{:.3}, {:.3}], paper -2: **{}**; \
         steeper than below, intervals apart: **{}**.\n",
        low.points,
        low.exponent.value,
        low.exponent.lower,
        low.exponent.upper,
        verdict(v.low_is_minus_one()),
        high.points,
        high.exponent.value,
        high.exponent.lower,
        high.exponent.upper,
        verdict(v.high_is_minus_two()),
        verdict(v.steeper_at_high_i())
    );
}

fn finding_4(md: &mut String, v: &f4::Verdict) {
    let (sliding, viscous) = (&v.sliding, &v.viscous);
    let _ = writeln!(
        md,
        "## 4. <Gamma_s>/Gamma~ close to I^2, <Gamma_n>/Gamma~ faster (DS1)\n\n\
         Gamma_s: exponent {:.3} [{:.3}, {:.3}] (**{}** as I^2). Gamma_n: exponent {:.3} \
         [{:.3}, {:.3}] (**{}** as faster than I^2). Gamma_n grows faster than Gamma_s, \
         intervals apart: **{}**.\n",
        sliding.exponent.value,
        sliding.exponent.lower,
        sliding.exponent.upper,
        verdict(v.sliding_as_i_squared()),
        viscous.exponent.value,
        viscous.exponent.lower,
        viscous.exponent.upper,
        verdict(v.viscous_faster_than_i_squared()),
        verdict(v.viscous_faster())
    );
}

fn finding_5(md: &mut String, v: &f5::Verdict) {
    let _ = writeln!(
        md,
        "## 5. Sliding dominates at low I; mu_n overtakes mu_s near I = 0.62 (DS1), 0.55 (DS3), \
         never for DS2\n\n| set | viscous share mu_n/mu at each I | crossover I (interval) |\n|---|---|---|"
    );
    for set in &v.sets {
        let share: Vec<String> = set.share.iter().map(|v| format!("{v:.2}")).collect();
        let cross = set.crossover.map_or("none in range".to_string(), |c| {
            format!(
                "{:.3} [{:.3}, {:.3}]",
                c.inertial, c.interval.0, c.interval.1
            )
        });
        let _ = writeln!(md, "| {} | {} | {cross} |", set.preset, share.join(", "));
    }
    let _ = writeln!(
        md,
        "\nFinding 5 (sliding share above half at the lowest I, viscous share growing, DS2's \
         below DS1's at every I): **{}**.\n",
        verdict(v.sliding_dominates)
    );
}

fn finding_7(md: &mut String, data: &Data, v: &f7::Verdict) {
    let t = &data.transient;
    // The shock of the step: the layer's largest sigma_yy over the record, in units of the
    // walls' pressure, and when.
    let peak = t
        .windows
        .iter()
        .max_by(|a, b| a.pressure.total_cmp(&b.pressure))
        .map_or((f64::NAN, f64::NAN), |w| (w.pressure, w.time));
    // The transient's grains and walls are DS1's (verification::plan::collect).
    let walls = Preset::new(PresetName::Ds1).map_or(f64::NAN, |p| p.pressure);
    let _ = writeln!(
        md,
        "## 7. Transient I = {} to {} (DS1, rough walls): Eq. 6 tracks Eq. 7, beta rises and \
         decays, mu_t negligible\n\n\
         Mean Eq. 6 - Eq. 7 over {} windows: {:+.4} (standard error {:.4} from {} batches of \
         consecutive windows, bound {:.4} = the 99% Student-t quantile times it; scatter {:.4}; \
         Eq. 7's own scatter {:.4}): **{}**. Largest |mu_t| {:.3} against final mu_ss {:.3} (in \
         the first windows: the step's shock raises the layer's sigma_yy to {:.1} times the \
         walls' at t = {:.2}, and the Eq. 11 form, monotonic from t = 0, cannot follow the \
         stored energy's rise and fall); over the second half of the record the largest |mu_t| \
         is {:.4}; mu_t negligible there, below Eq. 7's own scatter: **{}**. Beta rises and \
         decays (the Eq. 10 peak positive, inside the first half of the record): **{}**; fit \
         (Eq. 10): {}. Stored-energy fit (Eq. 11): {}. {}\n",
        t.run.from,
        t.run.to,
        t.windows.len(),
        t.mean_difference,
        t.difference_error,
        t.difference_batches,
        t.tracking_bound(),
        t.difference_scatter,
        t.eq7_scatter,
        verdict(v.tracks),
        t.largest_mu_t,
        t.final_mu_ss,
        peak.0 / walls,
        peak.1,
        v.late_mu_t,
        verdict(v.mu_t_negligible()),
        verdict(v.beta_rises_and_decays),
        t.beta_fit
            .as_ref()
            .map_or("failed".to_string(), |f| format!(
                "beta* = {:.4} +- {:.4}, t* = {:.3} +- {:.3}",
                f.parameters[0].value,
                f.parameters[0].standard_error,
                f.parameters[1].value,
                f.parameters[1].standard_error
            )),
        t.stored_fit.as_ref().map_or("failed".to_string(), |f| f
            .parameters
            .iter()
            .map(|p| format!("{} = {:.4} +- {:.4}", p.name, p.value, p.standard_error))
            .collect::<Vec<_>>()
            .join(", ")),
        t.fit_errors.join("; ")
    );
}

/// Write everything into `dir`; returns REPRODUCTION.md's text.
pub fn write(dir: &Path, data: &Data, seconds: f64) -> Result<String, Error> {
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
    csv(dir, data)?;
    let json_path = dir.join("sweep.json");
    let scenes = scenes(data)?;
    let rows: Vec<serde_json::Value> = rows(data, &scenes)
        .map(|r| {
            let mut row = crate::report::sweep::replicated_row(r.block, r.across, r.replicas);
            if let Some(object) = row.as_object_mut() {
                object.insert("preset".into(), r.preset.into());
                object.insert("scene".into(), r.scene.into());
            }
            row
        })
        .collect();
    std::fs::write(
        &json_path,
        format!("{:#}\n", serde_json::Value::Array(rows)),
    )
    .map_err(|e| output(&json_path, e))?;
    let findings_path = dir.join("findings.json");
    let findings = serde_json::json!({
        "plan": data.plan,
        "agreement": data.sweeps.iter().map(|(n, s)| (*n, agreement(s))).collect::<Vec<_>>(),
        "rate_strengthening": data.sweeps.iter().map(|(n, s)| (*n, rate_strengthening(s).ok())).collect::<Vec<_>>(),
        "coordination_scaling": data.sweep(PresetName::Ds1).and_then(|s| coordination_scaling(s).ok()),
        "dissipation_scaling": data.sweep(PresetName::Ds1).and_then(|s| dissipation_scaling(s).ok()),
        "crossover": data.sweeps.iter().map(|(n, s)| (*n, crossover(s))).collect::<Vec<_>>(),
        "wall_seconds": seconds,
    });
    std::fs::write(&findings_path, format!("{findings:#}\n"))
        .map_err(|e| output(&findings_path, e))?;
    figures(dir, data)?;
    if !data.series.is_empty() {
        series_json(dir, data)?;
    }
    // The transient is DS1's (verification::plan), with the plan's walls where it sets them.
    let cell = match data.plan.transient_wall_thickness {
        Some(thickness) => {
            let (_, _, mut cell) = Preset::tables(PresetName::Ds1)?;
            cell.wall_thickness = Some(thickness);
            Some(cell)
        }
        None => None,
    };
    let transient_scene = granular_sim::io::scene::Scene {
        preset: PresetName::Ds1,
        cell,
        ..Default::default()
    }
    .as_transient(&data.plan.transient)
    .identity()?;
    crate::report::transient::write(&data.transient, &transient_scene, dir)?;
    let md = findings_markdown(data, seconds)?;
    let md_path = dir.join("REPRODUCTION.md");
    std::fs::write(&md_path, &md).map_err(|e| output(&md_path, e))?;
    Ok(md)
}
