//! Isotropic compression gives an isotropic stress (the LAMMPS bug class of its issue 4219:
//! a deviatoric stress left by a compression that should leave none).

use granular_sim::presets::Preset;
use granular_sim::protocol::prepare::prepare;

/// Four packings of 300 DS1 grains compressed to P = 1: the mean stress is within 1% of the
/// target (the preparation's stopping rule), and no axis is systematically loaded: for each
/// axis, the mean over the packings of `(sigma_aa - p) / p` is within `T_3` standard errors of
/// 0. (A frozen, random anisotropy remains in each small packing: measured |dev|/p of 0.06 to
/// 0.17 at N = 300, 0.03 to 0.09 at N = 1000, 0.02 to 0.05 at N = 3000, falling like N^-1/2.)
///
/// The standard error is estimated from the four packings, so the mean over it follows
/// Student's t with 3 degrees of freedom: `T_3` = 5.841 is its two-sided 1% point. The bound of
/// 3 standard errors this test had before was a false alarm 5.8% of the time on each axis; it
/// raised one at the change of the control's splitting (issue 19): 3.24 on z, where 20 further
/// packings (seeds 5 to 24) gave -0.15 standard errors (benches/RESULTS.md).
const T_3: f64 = 5.841;
#[test]
fn isotropic_compression_gives_an_isotropic_stress() {
    let preset = Preset::named("ds1").unwrap();
    let mut deviations = [Vec::new(), Vec::new(), Vec::new()];
    for seed in 1..=4 {
        let sim = prepare(&preset, 300, seed, 0.02).unwrap();
        let stress = sim.stress();
        let p = stress.trace() / 3.0;
        assert!((p - 1.0).abs() < 0.011, "seed {seed}: mean stress {p}");
        for (axis, d) in deviations.iter_mut().enumerate() {
            d.push((stress[(axis, axis)] - p) / p);
        }
    }
    for (axis, d) in deviations.iter().enumerate() {
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let error = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        println!("axis {axis}: mean deviation {mean:.4} +- {error:.4}");
        assert!(
            mean.abs() < T_3 * error,
            "axis {axis}: systematic deviation {mean} +- {error}"
        );
    }
}
