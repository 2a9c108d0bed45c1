//! The paper-size run's verdicts, re-judged from its committed checkpoints
//! (`verification/results/paper/checkpoints/`: 10,000 grains in each sweep and in the
//! transient, and the size, parameter and boundary series) by the same `check` of each finding
//! that the tests at the suite's size and `granular reproduce` use. The run takes hours of the
//! machine (`granular reproduce --paper`); these tests run nothing: they read the finished run,
//! print each claim with its numbers, and assert each claim's verdict as
//! `verification/results/paper/REPRODUCTION.md` states it, reproduced or not. So a change to a
//! check, or to the data, that alters a verdict at the paper's size fails here, and every claim
//! the suite asserts at its own size must hold at the paper's too. The errors are block errors
//! (one packing a sweep: the run has no replicas).
//!
//! These are regression checks of committed data, not evidence: each asserts the verdict the
//! committed run gave, and the names say so (`committed_run_keeps_...`).

use std::path::PathBuf;
use std::sync::OnceLock;
use verification::findings::{Claim, f1, f2, f3, f4, f5, f6, f7};
use verification::series::{SeriesRow, row};
use verification::{Data, Plan, collect};

fn folder() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("results/paper/checkpoints")
}

/// The committed run, read; refused (so that no test starts hours of simulation) unless every
/// sweep and the transient are finished there.
fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        let plan = Plan::paper();
        let status = verification::status::status(&plan, &folder()).expect("the run's status");
        assert!(
            status.complete(),
            "the committed paper-size run is not complete:\n{}",
            status.markdown()
        );
        collect(&plan, Some(&folder()), &|_| {}).expect("the committed run, read")
    })
}

/// Print every claim; assert that the claims' verdicts are `expected`, in order, and that every
/// claim the suite asserts at its size holds.
fn verdicts(finding: u8, claims: &[Claim], expected: &[bool]) {
    for c in claims {
        println!(
            "finding {finding} at 10,000 grains: {} [{}{}]",
            c.statement,
            if c.holds { "holds" } else { "does not hold" },
            if c.asserted { ", asserted at 300" } else { "" }
        );
    }
    let found: Vec<bool> = claims.iter().map(|c| c.holds).collect();
    assert_eq!(found, expected, "finding {finding}: {claims:#?}");
    assert!(claims.iter().all(|c| c.holds || !c.asserted));
}

/// Eq. 5 agrees with Eq. 7 at every point (none outside three block errors; each set's mean
/// difference within 0.01 and three errors); the kinetic stress matters at the highest I only.
#[test]
fn committed_run_keeps_finding_1_verdicts() {
    let v = f1::check(data()).unwrap();
    assert_eq!(v.outside, 0);
    for m in &v.means {
        println!(
            "{}: mean Eq. 5 - Eq. 7 {:+.4} +- {:.4}",
            m.preset, m.difference.mean, m.difference.error
        );
    }
    verdicts(1, &v.claims(), &[true, true, true, true]);
}

/// mu rises with I for every set, the slope's 95% interval above zero.
#[test]
fn committed_run_keeps_finding_2_verdicts() {
    verdicts(2, &f2::check(data()).unwrap().claims(), &[true]);
}

/// Finding 3: the low-I exponent of `Z phi / I` admits -1, the high-I one does not admit -2;
/// the two regimes apart. Finding 4: neither of the paper's dissipation exponents (`Gamma_s`
/// as I^2, `Gamma_n` faster); `Gamma_n` faster than `Gamma_s`. The exponents are printed and
/// stand in the run's README.
#[test]
fn committed_run_keeps_findings_3_and_4_verdicts() {
    let v3 = f3::check(data()).unwrap();
    println!(
        "low {:.3} [{:.3}, {:.3}], high {:.3} [{:.3}, {:.3}]",
        v3.low.exponent.value,
        v3.low.exponent.lower,
        v3.low.exponent.upper,
        v3.high.exponent.value,
        v3.high.exponent.lower,
        v3.high.exponent.upper
    );
    verdicts(3, &v3.claims(), &[true, false, true]);
    verdicts(
        4,
        &f4::check(data()).unwrap().claims(),
        &[false, false, true],
    );
}

/// Sliding dominates at low I and the viscous share grows; DS2 never crosses; DS1 and DS3 cross
/// below the paper's 0.62 and 0.55, each interval wholly below the paper's value.
#[test]
fn committed_run_keeps_finding_5_verdicts() {
    let v = f5::check(data()).unwrap();
    verdicts(5, &v.claims(), &[true]);
    for (set, paper) in v.sets.iter().zip([Some(0.62), None, Some(0.55)]) {
        println!(
            "{}: crossover {:?}, paper {paper:?}",
            set.preset, set.crossover
        );
        match (set.crossover, paper) {
            (Some(c), Some(p)) => assert!(c.interval.1 < p, "{c:?} against {p}"),
            (None, None) => {}
            (c, p) => panic!("{}: crossover {c:?} against the paper's {p:?}", set.preset),
        }
    }
}

/// DS3 above DS1 by more than three block errors at every I and on average; both slopes
/// positive.
#[test]
fn committed_run_keeps_finding_6_verdicts() {
    let v = f6::check(data()).unwrap();
    println!("mean shift {:+.4} +- {:.4}", v.mean.mean, v.mean.error);
    verdicts(6, &v.claims(), &[true, true, true]);
}

/// The transient at 10,000 grains: Eq. 6 tracks Eq. 7 and beta rises and decays, but mu_t over
/// the second half of the record is not below Eq. 7's own window scatter, which shrinks with
/// the layer's grains.
#[test]
fn committed_run_keeps_finding_7_verdicts() {
    let v = f7::check(data()).unwrap();
    println!(
        "late |mu_t| {:.4}, Eq. 7 scatter {:.4}",
        v.late_mu_t, v.eq7_scatter
    );
    verdicts(7, &v.claims(), &[true, true, false]);
}

/// The row of the series sweep labelled `label`, or of the plan's own sweep `ds1-n10000`.
fn series_row(label: &str) -> SeriesRow {
    let data = data();
    for (name, points) in &data.sweeps {
        let own = format!("{name}-n{}", data.plan.template.particles);
        if own == label {
            let preset = granular_sim::presets::Preset::new(*name).unwrap();
            return row(label, &preset, points).unwrap();
        }
    }
    let (sweep, points) = data
        .series
        .iter()
        .find(|(s, _)| s.label() == label)
        .unwrap_or_else(|| panic!("no series sweep {label}"));
    row(label, &sweep.preset().unwrap(), points).unwrap()
}

/// Whether two 95% intervals overlap.
fn overlap(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 <= b.1 && b.0 <= a.1
}

/// What the size series shows: for each preset, the high-I exponent of `Z phi / I`, the
/// exponent of `Gamma_s` and (where it crosses) the crossover at 500, 2000 and 10,000 grains
/// have overlapping 95% intervals. The findings the paper's size does not reproduce (3's high
/// exponent, 4, 5's crossovers) are not effects of size.
#[test]
fn committed_size_series_keeps_the_findings_unmoved() {
    for preset in ["ds1", "ds2", "ds3"] {
        let rows: Vec<SeriesRow> = [500, 2000, 10000]
            .iter()
            .map(|n| series_row(&format!("{preset}-n{n}")))
            .collect();
        for pair in rows.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let high = |r: &SeriesRow| {
                let e = &r.coordination.1.as_ref().unwrap().exponent;
                (e.lower, e.upper)
            };
            let sliding = |r: &SeriesRow| {
                (
                    r.dissipation.0.exponent.lower,
                    r.dissipation.0.exponent.upper,
                )
            };
            println!(
                "{} / {}: high {:?} / {:?}, Gamma_s {:?} / {:?}, crossover {:?} / {:?}",
                a.label,
                b.label,
                high(a),
                high(b),
                sliding(a),
                sliding(b),
                a.crossover,
                b.crossover
            );
            assert!(overlap(high(a), high(b)), "{} / {}", a.label, b.label);
            assert!(overlap(sliding(a), sliding(b)), "{} / {}", a.label, b.label);
            match (a.crossover, b.crossover) {
                (Some(x), Some(y)) => assert!(overlap(x.interval, y.interval)),
                (None, None) => {}
                (x, y) => panic!("{} / {}: {x:?} / {y:?}", a.label, b.label),
            }
        }
    }
}

/// What the damping series shows: DS1's crossover falls as `gamma_n` rises (500, 1000, 2000,
/// 4000), and only with `gamma_n` = 500 does its interval admit the paper's 0.62; DS3 with
/// `gamma_n` = 500 still crosses far below the paper's 0.55.
#[test]
fn committed_damping_series_keeps_the_crossover_moving() {
    let crossover = |label: &str| {
        series_row(label)
            .crossover
            .unwrap_or_else(|| panic!("{label} does not cross"))
    };
    let ds1: Vec<_> = [
        "ds1-n500-gamma_n500",
        "ds1-n500-gamma_n1000",
        "ds1-n500",
        "ds1-n500-gamma_n4000",
    ]
    .iter()
    .map(|l| crossover(l))
    .collect();
    println!("DS1 crossovers by gamma_n 500, 1000, 2000, 4000: {ds1:?}");
    assert!(ds1.windows(2).all(|w| w[1].interval.1 < w[0].interval.0));
    let admits = |c: &f5::Crossover, p: f64| c.interval.0 <= p && p <= c.interval.1;
    assert!(admits(&ds1[0], 0.62));
    assert!(ds1[1..].iter().all(|c| !admits(c, 0.62)));
    let ds3 = crossover("ds3-n500-gamma_n500");
    println!("DS3 with gamma_n 500: {ds3:?}");
    assert!(ds3.interval.1 < 0.55);
}

/// The replica study beside it (`verification/results/replicas/`: the quick plan, 500 grains,
/// four packings a preset): pooled over the three presets' points, the scatter of mu (Eq. 7)
/// between packings is what the block errors say (1 inside rho's interval), while that of
/// Eq. 5 - Eq. 7 is smaller (rho's interval below 1): judged by block errors, finding 1 is
/// conservative. The ratios are printed and stand in that folder's README.
#[test]
fn committed_replicas_keep_the_block_errors_verdict() {
    use verification::replicas::{QUANTITIES, quantity_ratio};
    let folder = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("results/replicas/checkpoints");
    let mut plan = Plan::quick();
    plan.replicas = 4;
    let status = verification::status::status(&plan, &folder).unwrap();
    assert!(status.complete(), "{}", status.markdown());
    let data = collect(&plan, Some(&folder), &|_| {}).unwrap();
    let (mut across, mut block) = (Vec::new(), Vec::new());
    for ((_, a), (_, b)) in data.sweeps.iter().zip(&data.block_errors) {
        across.extend(a.iter().cloned());
        block.extend(b.iter().cloned());
    }
    let ratio = |wanted: &str| {
        let (_, quantity) = QUANTITIES.iter().find(|(name, _)| *name == wanted).unwrap();
        quantity_ratio(&across, &block, plan.replicas, *quantity).unwrap()
    };
    for (name, _) in QUANTITIES {
        println!("{name}: {:?}", ratio(name));
    }
    let (mu, difference) = (ratio("mu (Eq. 7)"), ratio("Eq. 5 - Eq. 7"));
    assert_eq!(mu.degrees_of_freedom, 81.0);
    assert!(mu.consistent(), "{mu:?}");
    assert!(difference.interval.1 < 1.0, "{difference:?}");
}
