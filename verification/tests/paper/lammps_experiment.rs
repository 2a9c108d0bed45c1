//! A scene's experiment run twice: by granular's engine, and by LAMMPS on granular's pair style
//! from what `granular export-lammps SCENE` writes (on 1 and on 2 MPI ranks), its outputs read
//! back as `granular analyze` reads them. The two are different integrators of the same law
//! (LAMMPS's dashpot sees half-step velocities) and their trajectories part within a strain,
//! so they agree as samples of one steady state: each quantity within three standard errors of
//! the difference (the block errors of the two runs combined), the solid fraction, which both
//! hold, to rounding.

use super::lammps_plugin::{Lammps, lammps};
use granular_sim::io::lammps::export_experiment;
use granular_sim::io::lammps_outputs::analyze;
use granular_sim::io::scene::Scene;
use granular_sim::measure::summary::{Estimate, ShearSummary};
use granular_sim::protocol::prepare::prepare_with;
use granular_sim::protocol::shear::shear_held;
use std::path::Path;

/// DS1 at constant volume, dense (phi = 0.57) and sheared at the rate of I = 0.1 at P = 1:
/// 300 grains, ten blocks over a strain of 3.
const SCENE: &str = r#"
preset = "ds1"
boundary = "lees-edwards-constant-volume"
particles = 300
inertial = 0.1
strain = 3.0
blocks = 10

[cell]
pressure = 1.0
solid_fraction = 0.57
"#;

/// The experiment of `dir` run by LAMMPS on `ranks` ranks.
fn run_lammps(lammps: &Lammps, dir: &Path, ranks: usize) {
    let output = lammps
        .on(ranks)
        .current_dir(dir)
        .args([
            "-in",
            "in.lammps",
            "-log",
            "log.lammps",
            "-screen",
            "none",
            "-var",
        ])
        .arg("plugin")
        .arg(&lammps.plugin)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "LAMMPS failed in {}: {}",
        dir.display(),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// `|a - b|` in standard errors of the difference.
fn separation(a: Estimate, b: Estimate) -> f64 {
    (a.mean - b.mean).abs() / a.error.hypot(b.error)
}

#[test]
fn a_scene_run_on_lammps_measures_what_granular_measures_on_one_and_two_ranks() {
    let Some(lammps) = lammps() else { return };
    let scene = Scene::parse(SCENE, "the test's scene").unwrap();
    let preset = scene.setup().unwrap();
    let run = scene.run();
    let mut sim = prepare_with(
        preset.contact_law().unwrap(),
        &preset,
        run.particles,
        run.seed,
        run.dt_fraction,
    )
    .unwrap();
    let native = shear_held(&mut sim, &run, &preset, scene.hold()).unwrap();
    let base = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lammps-experiment");
    for ranks in [1, 2] {
        let dir = base.join(format!("ranks-{ranks}"));
        let _ = std::fs::remove_dir_all(&dir);
        export_experiment(&scene, [1, 1, 1], &dir).unwrap();
        run_lammps(lammps, &dir, ranks);
        let (_, points) = analyze(&dir).unwrap();
        let on_lammps: &ShearSummary = &points[0].summary;
        let mut report = Vec::new();
        for (name, get) in [
            ("mu_eq5", (|s| s.mu_eq5) as fn(&ShearSummary) -> Estimate),
            ("mu_eq7_total", |s| s.mu_eq7_total),
            ("mu_eq7_contact", |s| s.mu_eq7_contact),
            ("mu_s", |s| s.mu_s),
            ("coordination", |s| s.coordination),
        ] {
            let (a, b) = (get(&native), get(on_lammps));
            let sigmas = separation(a, b);
            report.push(format!(
                "{name}: granular {:.4} +- {:.4}, LAMMPS {:.4} +- {:.4} ({sigmas:.2} errors)",
                a.mean, a.error, b.mean, b.error
            ));
            assert!(
                sigmas <= 3.0,
                "{ranks} rank(s): {name} differs by {sigmas:.2} standard errors\n{}",
                report.join("\n")
            );
        }
        // Eq. 5 = Eq. 7 on LAMMPS too: the ledger's channels and the shear's work balance.
        let balance = on_lammps.mu_eq5_minus_eq7;
        assert!(
            balance.mean.abs() <= 3.0 * balance.error,
            "{ranks} rank(s): Eq. 5 - Eq. 7 = {} +- {} on LAMMPS",
            balance.mean,
            balance.error
        );
        let phi = (native.solid_fraction.mean, on_lammps.solid_fraction.mean);
        assert!(
            (phi.0 - phi.1).abs() <= 1e-12 * phi.0,
            "solid fractions {phi:?}"
        );
        eprintln!("{ranks} rank(s):\n{}", report.join("\n"));
    }
}
