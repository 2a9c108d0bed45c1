//! `granular export-lammps SCENE` and `granular analyze`: the scenes the export refuses, each
//! naming its key; the outputs of a run read back (a hand-made run whose blocks have known
//! values), and refused naming the file and line when truncated or malformed.

use granular_sim::io::lammps::{FORMAT, MANIFEST, Manifest, Point, export_experiment};
use granular_sim::io::lammps_outputs::analyze;
use granular_sim::io::scene::Scene;
use std::path::PathBuf;

fn folder(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("lammps-export")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn refusal(scene: &str) -> String {
    let scene = Scene::parse(scene, "test").unwrap();
    export_experiment(&scene, [1, 1, 1], &folder("refused"))
        .unwrap_err()
        .to_string()
}

const CONSTANT_VOLUME: &str = "preset = \"ds1\"\nboundary = \"lees-edwards-constant-volume\"\n\
                               particles = 100\n";

#[test]
fn what_lammps_cannot_run_is_refused_naming_the_key() {
    let pressure = refusal("preset = \"ds1\"\nparticles = 100\n");
    assert!(
        pressure.contains("boundary = \"lees-edwards\"") && pressure.contains("press/berendsen"),
        "{pressure}"
    );
    let walls = refusal("preset = \"ds1\"\nboundary = \"walls\"\nparticles = 100\n");
    assert!(walls.contains("boundary = \"walls\""), "{walls}");
    let material = |table: &str| {
        refusal(&format!(
            "{CONSTANT_VOLUME}[material]\n{table}\ndensity = 1.0\n\n[grains]\n\
             distribution = \"mixture\"\ndiameters = [1.0, 1.2]\nfractions = [0.5, 0.5]\n\n\
             [cell]\npressure = 1.0\n"
        ))
    };
    let frictionless = material("kn = 1e5\ntangential = \"none\"\ngamma_n = 2000.0");
    assert!(
        frictionless.contains("material.tangential = \"none\""),
        "{frictionless}"
    );
    let tsuji = material("kn = 1e5\ndamping = \"tsuji\"\nalpha = 0.5\nmu_p = 0.4");
    assert!(tsuji.contains("material.damping = \"tsuji\""), "{tsuji}");
    let mindlin = material("kn = 1e5\ntangential = \"mindlin\"\ngamma_n = 2000.0\nmu_p = 0.4");
    assert!(
        mindlin.contains("material.tangential = \"mindlin\""),
        "{mindlin}"
    );
    let rotate = material("kn = 1e5\nframe = \"rotate\"\ngamma_n = 2000.0\nmu_p = 0.4");
    assert!(rotate.contains("material.frame = \"rotate\""), "{rotate}");
    let several = refusal(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/examples/glass-steel.toml"
        ))
        .unwrap()
        .replace(
            "particles = 1000",
            "particles = 100\nboundary = \"lees-edwards-constant-volume\"",
        ),
    );
    assert!(several.contains("[[material]]"), "{several}");
}

/// A run of 2 blocks of 100 steps from step 300, dt 0.01, at gammadot 0.5: its manifest.
fn manifest() -> Manifest {
    Manifest {
        format: FORMAT,
        scene: "test".into(),
        protocol: "shear".into(),
        grains: 100,
        diameter: 1.0,
        density: 1.0,
        solid_volume: 50.0,
        pressure: 1.0,
        dt: 0.01,
        ledger: true,
        points: vec![Point {
            inertial: 0.5,
            shear_rate: 0.5,
            first_step: 0,
            measure_step: 300,
            per_block: 100,
            sample_every: 10,
            blocks: 2,
            transient_strain: 1.5,
        }],
    }
}

/// The files of [`manifest`]'s run: every block with `sigma_yy` = 2, `-sigma_xy` = 0.8 (0.76
/// of the contacts), Z = 4, phi = 0.6, and a net loss of 8 a unit time (sliding 6) that the
/// shear's work (0.8 V gammadot, V = 50 / 0.6) leaves unbalanced by the stored energy's
/// change alone.
fn files() -> [String; 3] {
    let power = 0.8 * (50.0 / 0.6) * 0.5;
    let means = format!(
        "# Time-averaged data for fix blocks\n# TimeStep v_pyy ...\n\
         400 2 0.8 1.9 1.95 0.76 0.01 {power}\n500 2 0.8 1.9 1.95 0.76 0.01 {power}\n"
    );
    let samples = "# Time-averaged data for fix samples\n400 4 0.001 0.6\n500 4 0.001 0.6\n";
    let end = |step: u64, time: f64| {
        let loss = 8.0 * time;
        format!("{step} {time} 1 2 3 0 0 0 {loss} 0.2 {} 10 1\n", 6.0 * time)
    };
    let ends = format!(
        "# Time-averaged data for fix ends\n{}{}{}",
        end(300, 3.0),
        end(400, 4.0),
        end(500, 5.0)
    );
    [means, samples.to_string(), ends]
}

fn write_run(name: &str, [means, samples, ends]: [String; 3]) -> PathBuf {
    let dir = folder(name);
    std::fs::write(
        dir.join(MANIFEST),
        serde_json::to_string(&manifest()).unwrap(),
    )
    .unwrap();
    let [b, s, e] = Point::files(0);
    std::fs::write(dir.join(b), means).unwrap();
    std::fs::write(dir.join(s), samples).unwrap();
    std::fs::write(dir.join(e), ends).unwrap();
    dir
}

#[test]
fn a_run_read_back_gives_eq5_and_eq7_of_its_blocks() {
    let (_, points) = analyze(&write_run("read", files())).unwrap();
    let s = &points[0].summary;
    // Eq. 7: -sigma_xy / sigma_yy.
    assert!((s.mu_eq7_total.mean - 0.4).abs() < 1e-15);
    assert!((s.mu_eq7_contact.mean - 0.76 / 1.95).abs() < 1e-15);
    // Eq. 1 and Eq. 5 by hand: I = gammadot d / sqrt(P / rho), Gamma~ = pi d^2 P^1.5 / 3,
    // mu = Z phi / I <Gamma_c> / Gamma~ with 200 contacts sharing the loss rate 8.
    let inertial = 0.5 / 2f64.sqrt();
    let gamma_tilde = std::f64::consts::PI * 2f64.powf(1.5) / 3.0;
    let eq5 = |rate: f64| 4.0 * 0.6 / inertial * (rate / 200.0) / gamma_tilde;
    for (name, got, want) in [
        ("I", s.inertial_number.mean, inertial),
        ("mu_eq5", s.mu_eq5.mean, eq5(8.0)),
        ("mu_s", s.mu_s.mean, eq5(6.0)),
        ("mu_n", s.mu_n.mean, eq5(2.0)),
    ] {
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "{name} = {got}, by hand {want}"
        );
    }
    // Strain 2 blocks x 100 steps x dt 0.01 x gammadot 0.5; the balance's residual: nothing
    // stored gained, a loss of 16 against a work of 0.8 V gammadot t = 33.3.
    assert!((s.strain - 1.0).abs() < 1e-12);
    let work = 0.8 * (50.0 / 0.6) * 0.5 * 2.0;
    assert!((s.energy_residual_fraction - (16.0 - work) / 16.0).abs() < 1e-12);
}

#[test]
fn truncated_or_malformed_outputs_are_refused_naming_file_and_line() {
    let [means, samples, ends] = files();
    let cases = [
        // Killed halfway: the last block's rows missing.
        (
            [
                means.lines().take(3).collect::<Vec<_>>().join("\n"),
                samples.clone(),
                ends.clone(),
            ],
            "blocks-0.txt",
            "1 rows of the 2",
        ),
        // A column missing.
        (
            [
                means.clone(),
                samples.replace("400 4 0.001 0.6", "400 4 0.001"),
                ends.clone(),
            ],
            "samples-0.txt",
            "line 2: 3 values",
        ),
        // Not a number, and a number not finite (a run that blew up).
        (
            [means.replace("0.76", "0.7x"), samples.clone(), ends.clone()],
            "blocks-0.txt",
            "line 3: `0.7x`",
        ),
        (
            [means.replace("0.76", "-nan"), samples.clone(), ends.clone()],
            "blocks-0.txt",
            "line 3: `-nan`",
        ),
        // A row at the wrong step (another run's file).
        (
            [
                means.clone(),
                samples.clone(),
                ends.replacen("300 3", "200 3", 1),
            ],
            "ends-0.txt",
            "line 2: step 200",
        ),
    ];
    for (k, (outputs, file, why)) in cases.into_iter().enumerate() {
        let error = analyze(&write_run(&format!("bad-{k}"), outputs))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains(file) && error.contains(why),
            "case {k}: {error}"
        );
    }
    // A manifest whose blocks do not fit: refused naming the point, not an overflow.
    let absurd = write_run("absurd", files());
    let mut manifest = manifest();
    manifest.points[0].per_block = u64::MAX;
    std::fs::write(
        absurd.join(MANIFEST),
        serde_json::to_string(&manifest).unwrap(),
    )
    .unwrap();
    let error = analyze(&absurd).unwrap_err().to_string();
    assert!(
        error.contains("points[0]") && error.contains("per_block"),
        "{error}"
    );
    let missing = write_run("missing", files());
    std::fs::remove_file(missing.join("ends-0.txt")).unwrap();
    let error = analyze(&missing).unwrap_err().to_string();
    assert!(error.contains("ends-0.txt"), "{error}");
}
