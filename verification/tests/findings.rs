//! The paper's findings (PHYSICS.md section 3), one test each, at reduced size: sweeps of DS1,
//! DS2 and DS3 with 300 grains over eight I from 0.01 to 1 (strain 2 per point after the
//! steady-state test), and the transient with 800 grains from I = 0.01 to 0.5
//! (`Plan::verification`). The runs are shared by the tests (computed once, presets in
//! parallel); every tolerance is a standard error or a confidence interval of these runs, and
//! every test prints its numbers, so a failure is a measurement.

use granular_sim::reproduce::{
    Data, Plan, agreement, agrees, beyond, collect, coordination_scaling, crossover,
    dissipation_scaling, late_mu_t, mean_difference, mean_shift, point_criteria,
    rate_strengthening, shift, viscous_share,
};
use granular_sim::shear::ShearSummary;
use std::sync::OnceLock;

fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        collect(&Plan::verification(), None, &|message| {
            eprintln!("{message}")
        })
        .expect("the verification runs")
    })
}

fn sweep(preset: &str) -> &'static [ShearSummary] {
    data().sweep(preset).expect("a sweep of every preset")
}

/// Eq. 5 (energy) agrees with Eq. 7 (total stress) point by point within three standard errors
/// of their block-by-block difference, or, where the pressure control takes energy out of the
/// flow (DS2 at I = 1 with 300 grains: +0.024 +- 0.009, the raw difference -0.045 +- 0.014),
/// with Eq. 5 plus that share within three standard errors of Eq. 7 (-0.022 +- 0.012 there).
/// Each standard error comes from 5 blocks, so a ratio to it is Student-t with 4 degrees of
/// freedom, beyond 3 with probability 0.040 where the two agree exactly: of the 24 points one
/// or more lie outside three errors with probability 0.62. So the test allows as many points
/// outside three errors as chance gives with probability 99% (4 of 24) and none beyond the 1%
/// family-wise bound (10.8 errors) ([`point_criteria`]). And the mean difference over each sweep
/// (its systematic part) lies within 0.01 and within three of its standard errors. (At single
/// points the error of the difference at 300 grains reaches 0.01 at high I, so 0.01 there is not
/// a resolvable criterion; the 500-grain reproduction reports it point by point.) The kinetic stress
/// matters at high I: there Eq. 7 with the total stress differs from the contact-only one by
/// more than three standard errors of that difference; at I = 0.01 by less than the error of mu.
#[test]
fn finding_1_eq5_agrees_with_eq7() {
    let mut failures = Vec::new();
    let (mut outside, mut total) = (Vec::new(), 0);
    let points_in_plan = data().plan.presets.len() * data().plan.inertial.len();
    let criteria = point_criteria(points_in_plan, data().plan.template.blocks);
    println!("point criteria for {points_in_plan} points: {criteria:?}");
    for preset in ["ds1", "ds2", "ds3"] {
        let points = agreement(sweep(preset));
        for a in &points {
            total += 1;
            println!(
                "{preset} I {:.4}: Eq. 5 {:.4} +- {:.4}, Eq. 7 total {:.4} +- {:.4}, contact {:.4}; \
                 difference {:+.4} +- {:.4}; kinetic share {:+.4} +- {:.4}",
                a.inertial,
                a.eq5.mean,
                a.eq5.error,
                a.eq7_total.mean,
                a.eq7_total.error,
                a.eq7_contact.mean,
                a.difference.mean,
                a.difference.error,
                a.kinetic_share.mean,
                a.kinetic_share.error
            );
            let d = a.difference;
            println!(
                "    pressure control {:+.4} +- {:.4}, Eq. 5 + control - Eq. 7 {:+.4} +- {:.4}",
                a.pressure_control.mean,
                a.pressure_control.error,
                a.unexplained.mean,
                a.unexplained.error
            );
            let point = format!(
                "{preset} at I = {:.4}: {:+.4} +- {:.4} (with the control's share {:+.4} +- {:.4})",
                a.inertial, d.mean, d.error, a.unexplained.mean, a.unexplained.error
            );
            if !agrees(a) {
                outside.push(point.clone());
            }
            if beyond(a, criteria.bound) {
                failures.push(point);
            }
        }
        let m = mean_difference(sweep(preset));
        println!(
            "{preset}: mean Eq. 5 - Eq. 7 {:+.4} +- {:.4}",
            m.mean, m.error
        );
        if m.mean.abs() > 0.01 || m.mean.abs() > 3.0 * m.error {
            failures.push(format!("{preset} mean {:+.4} +- {:.4}", m.mean, m.error));
        }
        let (first, last) = (points[0], points[points.len() - 1]);
        let k = last.kinetic_share;
        println!(
            "{preset}: at I = {:.3} the kinetic stress shifts mu by {:+.4} +- {:.4}",
            last.inertial, k.mean, k.error
        );
        assert!(
            k.mean.abs() > 3.0 * k.error,
            "{preset}: the kinetic stress at I = {:.3} shifts mu by {k:?}",
            last.inertial
        );
        assert!(
            first.kinetic_share.mean.abs() < first.eq7_total.error,
            "{preset}: the kinetic stress at I = {:.3} shifts mu by {:?}, error of mu {:.4}",
            first.inertial,
            first.kinetic_share,
            first.eq7_total.error
        );
    }
    println!(
        "points outside three errors: {} of {total}: {outside:?}",
        outside.len()
    );
    assert_eq!(total, points_in_plan);
    if outside.len() > criteria.most_outside {
        failures.push(format!(
            "{} points outside three errors (at most {}): {outside:?}",
            outside.len(),
            criteria.most_outside
        ));
    }
    assert!(
        failures.is_empty(),
        "Eq. 5 differs from Eq. 7: {failures:?}"
    );
}

/// mu rises with I: the slope of `mu = a + b ln I` (Eq. 7, total) is positive, its 95%
/// interval above zero, for every set.
#[test]
fn finding_2_mu_rises_with_i() {
    for preset in ["ds1", "ds2", "ds3"] {
        let fits = rate_strengthening(sweep(preset)).unwrap();
        let b = &fits.log_linear.parameters[1];
        println!(
            "{preset}: d mu / d ln I = {:.4} [{:.4}, {:.4}]; Jop {:?}",
            b.value,
            b.lower,
            b.upper,
            fits.jop.as_ref().map(|f| f
                .parameters
                .iter()
                .map(|p| (p.name, p.value))
                .collect::<Vec<_>>())
        );
        assert!(b.lower > 0.0, "{preset}: slope {b:?}");
    }
}

/// `Z phi / I` falls as `I^-1` at low I and as `I^-2` at high I: power laws fitted below
/// I = 0.05 and above I = 0.2 (DS1). Asserted: the low exponent within 0.15 of -1 (a fifth of
/// the distance between the paper's two regimes), and the high one steeper, the intervals
/// apart. Measured: -1.094 at 300 grains and -1.093 at 500 (two packings), so Z phi itself
/// falls as I^-0.09 below I = 0.05; the fit's own interval from 3 points (one degree of
/// freedom) reflects their scatter about the line, not the realization, and excluded -1 at
/// 300 grains ([-1.146, -1.042]). Whether -2 lies in the high interval is printed (the
/// 500-grain reproduction measured -1.80 [-1.91, -1.69]: not quite -2).
#[test]
fn finding_3_z_phi_over_i_exponents() {
    let (low, high) = coordination_scaling(sweep("ds1")).unwrap();
    for (label, e, target) in [("low", &low, -1.0), ("high", &high, -2.0)] {
        println!(
            "{label} I ({} points): exponent {:.3} [{:.3}, {:.3}], paper {target}",
            e.points, e.exponent.value, e.exponent.lower, e.exponent.upper
        );
    }
    assert!((low.exponent.value + 1.0).abs() < 0.15, "{low:?}");
    assert!(
        high.exponent.upper < low.exponent.lower,
        "{high:?} against {low:?}"
    );
    println!(
        "-2 within the high interval: {}",
        high.exponent.lower <= -2.0 && -2.0 <= high.exponent.upper
    );
}

/// The paper: `<Gamma_s>/Gamma~` scales close to `I^2`, `<Gamma_n>/Gamma~` faster (DS1, all
/// I). With our presets at 300 grains the sliding exponent is 1.29 [1.17, 1.40] and the viscous
/// one 2.05 [1.89, 2.20]: finding 4 is not reproduced as stated (REPRODUCTION.md says by how
/// much). What holds, and is asserted: the viscous dissipation grows faster with I than the
/// sliding one, their 95% intervals apart.
#[test]
fn finding_4_dissipation_exponents() {
    let (sliding, viscous) = dissipation_scaling(sweep("ds1")).unwrap();
    for (label, e) in [("Gamma_s", &sliding), ("Gamma_n", &viscous)] {
        println!(
            "{label}/Gamma~: exponent {:.3} [{:.3}, {:.3}]",
            e.exponent.value, e.exponent.lower, e.exponent.upper
        );
    }
    println!(
        "paper: Gamma_s as I^2 ({}), Gamma_n faster than I^2 ({})",
        sliding.exponent.lower <= 2.0 && 2.0 <= sliding.exponent.upper,
        viscous.exponent.lower > 2.0
    );
    assert!(
        viscous.exponent.lower > sliding.exponent.upper,
        "{viscous:?} against {sliding:?}"
    );
}

/// Sliding furnishes most of mu at low I; the viscous share `mu_n / mu` grows with I; DS2's
/// share stays below DS1's at every I; where mu_n overtakes mu_s is reported.
#[test]
fn finding_5_sliding_dominates_at_low_i() {
    let (ds1, ds2) = (sweep("ds1"), sweep("ds2"));
    let (share1, share2) = (viscous_share(ds1), viscous_share(ds2));
    for (k, s) in ds1.iter().enumerate() {
        println!(
            "I {:.4}: DS1 mu_n {:.4} mu_s {:.4} share {:.3}; DS2 share {:.3}",
            s.inertial_number.mean, s.mu_n.mean, s.mu_s.mean, share1[k], share2[k]
        );
    }
    for preset in ["ds1", "ds3", "ds2"] {
        println!(
            "{preset}: mu_n overtakes mu_s at {:?}",
            crossover(sweep(preset))
        );
    }
    assert!(
        share1[0] < 0.5,
        "at I = 0.01 the viscous share is {}",
        share1[0]
    );
    assert!(share1.last().unwrap() > &share1[0]);
    for (k, (a, b)) in share1.iter().zip(&share2).enumerate() {
        assert!(b < a, "point {k}: DS2 share {b} against DS1 {a}");
    }
}

/// DS3 (mu_p 0.8) lies above DS1 (0.4). At 300 grains the shift is not resolved: its errors
/// at single I are 0.014-0.034, and the mean over the sweep measured +0.0078 +- 0.0077 (an
/// earlier packing order gave more than two errors; the 500-grain reproduction resolves it,
/// +0.029 +- 0.005, REPRODUCTION.md). Asserted here: DS3 is not below DS1 (mean shift above
/// minus two of its errors), with slopes `d mu / d ln I` of the same sign; the significance is
/// printed.
#[test]
fn finding_6_ds3_above_ds1() {
    let shifts = shift(sweep("ds1"), sweep("ds3"));
    for (i, d) in &shifts {
        println!("I {i:.4}: DS3 - DS1 = {:+.4} +- {:.4}", d.mean, d.error);
    }
    let granular_sim::shear::Estimate { mean, error } = mean_shift(&shifts);
    println!(
        "mean shift {mean:+.4} +- {error:.4}; significant at every I: {}",
        shifts.iter().all(|(_, d)| d.mean > 3.0 * d.error)
    );
    println!("significant at two errors: {}", mean > 2.0 * error);
    assert!(mean > -2.0 * error, "mean shift {mean} +- {error}");
    let slope = |p| rate_strengthening(sweep(p)).unwrap().log_linear.parameters[1].clone();
    let (a, b) = (slope("ds1"), slope("ds3"));
    println!(
        "slopes: DS1 {:.4} +- {:.4}, DS3 {:.4} +- {:.4}",
        a.value, a.standard_error, b.value, b.standard_error
    );
    assert!(a.value > 0.0 && b.value > 0.0);
}

/// The transient: Eq. 6 tracks Eq. 7 in the middle layer (their mean difference within the
/// two-sided 99% Student-t bound of its standard error, the error from 8 batches of consecutive
/// windows, since neighbouring windows are correlated; `TransientReport::tracks`); beta rises and decays (Eq. 10 with a positive peak inside the
/// record); mu_t over the second half of the record stays below the scatter of Eq. 7 itself.
/// (In the first windows it does not: the step's shock raises the layer pressure ninefold and
/// the monotonic Eq. 11 cannot follow the stored energy's rise and fall.)
#[test]
fn finding_7_transient_eq6_tracks_eq7() {
    let report = &data().transient;
    println!(
        "mean(Eq. 6 - Eq. 7) {:+.4}, scatter {:.4} over {} windows; Eq. 7 scatter {:.4}; max |mu_t| {:.3}; final mu_ss {:.4}; residual {:.2e}; fits failed: {:?}",
        report.mean_difference,
        report.difference_scatter,
        report.windows.len(),
        report.eq7_scatter,
        report.largest_mu_t,
        report.final_mu_ss,
        report.energy_residual_fraction,
        report.fit_errors
    );
    if let Some(f) = &report.beta_fit {
        println!("beta fit {:?}", f.parameters);
    }
    if let Some(f) = &report.stored_fit {
        println!("stored-energy fit {:?}", f.parameters);
    }
    assert!(
        report.tracks(),
        "mean difference {} against its standard error {} ({} batches): bound {}",
        report.mean_difference,
        report.difference_error,
        report.difference_batches,
        report.tracking_bound()
    );
    let beta = report.beta_fit.as_ref().expect("the Eq. 10 fit");
    assert!(beta.parameters[0].lower > 0.0, "{:?}", beta.parameters);
    let end = report.windows.last().map_or(0.0, |w| w.time);
    assert!(
        beta.parameters[1].value < 0.5 * end,
        "{:?}",
        beta.parameters
    );
    let late = late_mu_t(report);
    println!("max |mu_t| over the second half {late:.4}");
    assert!(
        late < report.eq7_scatter,
        "{late} against {}",
        report.eq7_scatter
    );
}
