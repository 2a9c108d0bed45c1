//! The paper's findings (docs/physics.md §7), one test each, at reduced size: sweeps of DS1,
//! DS2 and DS3 with 300 grains over eight I from 0.01 to 1 (strain 2 per point after the
//! steady-state test), and the transient with 800 grains from I = 0.01 to 0.5
//! (`Plan::verification`). The runs are shared by the tests (computed once, presets in
//! parallel). Each test judges its finding by the same `check` that `granular reproduce`
//! reports, prints the numbers and every claim, and asserts the claims marked asserted: every
//! bound is a standard error or a confidence interval of these runs, so a failure is a
//! measurement.

use std::sync::OnceLock;
use verification::findings::{Claim, f1, f2, f3, f4, f5, f6, f7, failed_assertions};
use verification::{Data, Plan, collect};

fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        collect(&Plan::verification(), None, &|message| {
            eprintln!("{message}")
        })
        .expect("the verification runs")
    })
}

/// Print every claim; fail on the asserted claims that do not hold.
fn judge(finding: u8, claims: &[Claim]) {
    for c in claims {
        println!(
            "finding {finding}: {} [{}{}]",
            c.statement,
            if c.holds { "holds" } else { "does not hold" },
            if c.asserted { ", asserted" } else { "" }
        );
    }
    let failed = failed_assertions(claims);
    assert!(failed.is_empty(), "finding {finding}: {failed:#?}");
}

/// Eq. 5 (energy) agrees with Eq. 7 (total stress) point by point within three standard errors
/// of their block-by-block difference, or, where the pressure control takes energy out of the
/// flow (DS2 at I = 1 with 300 grains), with Eq. 5 plus that share within three standard
/// errors of Eq. 7. Each standard error comes from 5 blocks, so a ratio to it is Student-t with
/// 4 degrees of freedom, beyond 3 with probability 0.040 where the two agree exactly: of the 24
/// points one or more lie outside three errors with probability 0.62. So the check allows as
/// many points outside three errors as chance gives with probability 99% (4 of 24) and none
/// beyond the 1% family-wise bound (10.8 errors). And the mean difference over each sweep (its
/// systematic part) lies within 0.01 and within three of its standard errors. (At single points
/// the error of the difference at 300 grains reaches 0.01 at high I, so 0.01 there is not a
/// resolvable criterion; the 500-grain reproduction reports it point by point.) The kinetic
/// stress matters at high I: there Eq. 7 with the total stress differs from the contact-only
/// one by more than three standard errors of that difference; at I = 0.01 by less than the
/// error of mu.
#[test]
fn finding_1_eq5_agrees_with_eq7() {
    let v = f1::check(data()).unwrap();
    println!("point criteria: {:?}", v.criteria);
    for p in &v.points {
        let a = &p.agreement;
        println!(
            "{} I {:.4}: Eq. 5 {:.4} +- {:.4}, Eq. 7 total {:.4} +- {:.4}, contact {:.4}; \
             difference {:+.4} +- {:.4}; kinetic share {:+.4} +- {:.4}; pressure control \
             {:+.4} +- {:.4}, Eq. 5 + control - Eq. 7 {:+.4} +- {:.4}; agrees {}",
            p.preset,
            a.inertial,
            a.eq5.mean,
            a.eq5.error,
            a.eq7_total.mean,
            a.eq7_total.error,
            a.eq7_contact.mean,
            a.difference.mean,
            a.difference.error,
            a.kinetic_share.mean,
            a.kinetic_share.error,
            a.pressure_control.mean,
            a.pressure_control.error,
            a.unexplained.mean,
            a.unexplained.error,
            p.agrees
        );
    }
    for m in &v.means {
        println!(
            "{}: mean Eq. 5 - Eq. 7 {:+.4} +- {:.4}",
            m.preset, m.difference.mean, m.difference.error
        );
    }
    judge(1, &v.claims());
}

/// mu rises with I: the slope of `mu = a + b ln I` (Eq. 7, total) is positive, its 95%
/// interval above zero, for every set.
#[test]
fn finding_2_mu_rises_with_i() {
    let v = f2::check(data()).unwrap();
    for (preset, fits) in &v.sets {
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
    }
    judge(2, &v.claims());
}

/// `Z phi / I` falls as `I^-1` at low I and as `I^-2` at high I: power laws fitted below
/// I = 0.055 and above I = 0.19 (DS1). Asserted: the high exponent steeper than the low one,
/// the intervals apart. The fit's own interval from 3 points (one degree of freedom) reflects
/// their scatter about the line, not the realisation, so whether -1 and -2 lie inside the
/// intervals is reported, not asserted (an earlier bound, the low exponent within 0.15 of -1,
/// had no source and is gone); the paper-scale verdict (the committed run's, a regression check)
/// is `paper_scale::committed_run_keeps_findings_3_and_4_verdicts`.
#[test]
fn finding_3_z_phi_over_i_exponents() {
    let v = f3::check(data()).unwrap();
    for (label, e, target) in [("low", &v.low, -1.0), ("high", &v.high, -2.0)] {
        println!(
            "{label} I ({} points): exponent {:.3} [{:.3}, {:.3}], paper {target}",
            e.points, e.exponent.value, e.exponent.lower, e.exponent.upper
        );
    }
    judge(3, &v.claims());
}

/// The paper: `<Gamma_s>/Gamma~` scales close to `I^2`, `<Gamma_n>/Gamma~` faster (DS1, all
/// I). What holds with our presets at 300 grains, and is asserted: the viscous dissipation
/// grows faster with I than the sliding one, their 95% intervals apart; the paper's exponents
/// are reported.
#[test]
fn finding_4_dissipation_exponents() {
    let v = f4::check(data()).unwrap();
    for (label, e) in [("Gamma_s", &v.sliding), ("Gamma_n", &v.viscous)] {
        println!(
            "{label}/Gamma~: exponent {:.3} [{:.3}, {:.3}]",
            e.exponent.value, e.exponent.lower, e.exponent.upper
        );
    }
    judge(4, &v.claims());
}

/// Sliding furnishes most of mu at low I; the viscous share `mu_n / mu` grows with I; DS2's
/// share stays below DS1's at every I; where mu_n overtakes mu_s is reported.
#[test]
fn finding_5_sliding_dominates_at_low_i() {
    let v = f5::check(data()).unwrap();
    for set in &v.sets {
        println!(
            "{}: viscous share {:.3?}; mu_n overtakes mu_s at {:?}",
            set.preset, set.share, set.crossover
        );
    }
    judge(5, &v.claims());
}

/// DS3 (mu_p 0.8) lies above DS1 (0.4). At 300 grains the shift is not resolved at single I
/// (errors 0.014-0.034); asserted: the shift averaged over the sweep above two of its standard
/// errors (one-sided, 97.7% where the shift is exactly two errors; the points' block errors
/// combined as independent), and slopes `d mu / d ln I` of the same sign. Three errors at
/// every I is reported; at the paper's size it is
/// `paper_scale::committed_run_keeps_finding_6_verdicts`.
#[test]
fn finding_6_ds3_above_ds1() {
    let v = f6::check(data()).unwrap();
    for (i, d) in &v.shifts {
        println!("I {i:.4}: DS3 - DS1 = {:+.4} +- {:.4}", d.mean, d.error);
    }
    println!(
        "mean shift {:+.4} +- {:.4}; slopes: DS1 {:.4} +- {:.4}, DS3 {:.4} +- {:.4}",
        v.mean.mean,
        v.mean.error,
        v.slope_ds1.value,
        v.slope_ds1.standard_error,
        v.slope_ds3.value,
        v.slope_ds3.standard_error
    );
    judge(6, &v.claims());
}

/// The transient: Eq. 6 tracks Eq. 7 in the middle layer (their mean difference within the
/// two-sided 99% Student-t bound of its standard error, the error from 8 batches of consecutive
/// windows, since neighbouring windows are correlated); beta rises and decays (Eq. 10 with a
/// positive peak inside the record). Reported, not asserted: mu_t over the second half of the
/// record below the scatter of Eq. 7 itself, a bound the suite's 800 grains make wide enough to
/// hold by noise alone; at 10,000 grains it does not hold
/// (`paper_scale::committed_run_keeps_finding_7_verdicts`). (In the
/// first windows mu_t is large at any size: the step's shock raises the layer's pressure many
/// times over, as REPRODUCTION.md gives it, and the monotonic Eq. 11 cannot follow the stored
/// energy's rise and fall.)
#[test]
fn finding_7_transient_eq6_tracks_eq7() {
    let report = &data().transient;
    println!(
        "mean(Eq. 6 - Eq. 7) {:+.4} +- {:.4} ({} batches, bound {:.4}), scatter {:.4} over {} \
         windows; Eq. 7 scatter {:.4}; max |mu_t| {:.3}; final mu_ss {:.4}; residual {:.2e}; \
         fits failed: {:?}",
        report.mean_difference,
        report.difference_error,
        report.difference_batches,
        report.tracking_bound(),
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
    let v = f7::check(data()).unwrap();
    println!("max |mu_t| over the second half {:.4}", v.late_mu_t);
    judge(7, &v.claims());
}

/// A series row judges a sweep as the findings do: its exponents, slope and crossover are
/// those of findings 2 to 5 on the same points (the series table of the paper-scale
/// reproduction is made of these rows), and the table has one line per row.
#[test]
fn series_rows_are_the_findings_on_one_sweep() {
    use granular_sim::names::Named;
    use granular_sim::presets::{Preset, PresetName};
    use verification::series::{row, table};
    let data = data();
    let mut rows = Vec::new();
    for name in [PresetName::Ds1, PresetName::Ds2, PresetName::Ds3] {
        let points = data.sweep(name).expect("the sweep");
        let r = row(name.name(), &Preset::new(name).unwrap(), points).unwrap();
        let (low, high) = f3::coordination_scaling(points).unwrap();
        assert_eq!(r.coordination, (Some(low), Some(high.clone())));
        assert_eq!(r.dissipation, f4::dissipation_scaling(points).unwrap());
        assert_eq!(r.crossover, f5::crossover(points));
        let fits = f2::rate_strengthening(points).unwrap();
        let b = fits
            .log_linear
            .parameters
            .iter()
            .find(|p| p.name == "b")
            .unwrap();
        assert_eq!(r.slope, (b.value, b.lower, b.upper));
        assert_eq!(r.particles, Plan::verification().template.particles);
        rows.push(r);
    }
    // A sweep whose I reaches below 0.055 at two points only (DS1 without its I = 0.05 point,
    // as the middle layer between walls) still has a row: the low exponent is not fitted, the
    // rest is judged on its points as before.
    let ds1 = data.sweep(PresetName::Ds1).unwrap();
    let short: Vec<_> = ds1
        .iter()
        .filter(|s| !(0.03..=0.055).contains(&s.inertial_number.mean))
        .cloned()
        .collect();
    assert_eq!(short.len(), ds1.len() - 1);
    let r = row("ds1-short", &Preset::new(PresetName::Ds1).unwrap(), &short).unwrap();
    assert_eq!(r.coordination.0, None);
    assert_eq!(
        r.coordination.1,
        Some(f3::coordination_scaling(ds1).unwrap().1)
    );
    assert_eq!(r.dissipation, f4::dissipation_scaling(&short).unwrap());
    rows.push(r);
    let text = table(&rows);
    println!("{text}");
    assert_eq!(text.lines().count(), 2 + rows.len());
    assert!(text.contains("| ds1-short | 300 |"), "{text}");
    assert!(text.contains("not fitted (fewer than 3 points)"), "{text}");
    for name in ["ds1", "ds2", "ds3"] {
        assert!(text.contains(&format!("| {name} | 300 |")), "{text}");
    }
}
