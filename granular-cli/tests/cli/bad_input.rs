//! Every input a first user found to panic, hang or print plausible nonsense (issue 18's table),
//! as a regression test: each is refused with a non-zero exit, a message that names the value
//! and the limit, no panic, within seconds, and nothing written into an existing run folder.

use crate::granular;
use std::path::PathBuf;
use std::process::Output;
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granular-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Run `args`; assert a refusal within `seconds` whose message holds every one of `expected`.
fn refused(args: &[&str], expected: &[&str], seconds: u64) -> String {
    let started = Instant::now();
    let output: Output = granular().args(args).output().unwrap();
    let elapsed = started.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(!output.status.success(), "{args:?} succeeded: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    for want in expected {
        assert!(stderr.contains(want), "{args:?}: {want:?} not in {stderr}");
    }
    assert!(
        elapsed < Duration::from_secs(seconds),
        "{args:?} took {elapsed:?}"
    );
    stderr
}

/// A small shear run in `dir`, halted after its third checkpoint (one every step).
fn halted_run(dir: &std::path::Path) {
    let output = granular()
        .args([
            "shear",
            "--particles",
            "60",
            "--strain",
            "0.2",
            "--blocks",
            "2",
            "--quiet",
        ])
        .args([
            "--out",
            dir.to_str().unwrap(),
            "--checkpoint-every",
            "0",
            "--halt-after",
            "3",
        ])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn particle_counts_beyond_memory_are_refused() {
    for count in ["18446744073709551615", "1000000000000"] {
        refused(
            &["shear", "--particles", count, "--quiet"],
            &[&format!("particles = {count} (--particles)"), "at most"],
            10,
        );
    }
}

#[test]
fn blocks_too_short_to_mean_anything_are_refused() {
    refused(
        &[
            "shear",
            "--particles",
            "50",
            "--strain",
            "5e-324",
            "--blocks",
            "2",
            "--quiet",
        ],
        &["strain = 5e-324 (--strain)", "0.1"],
        10,
    );
    refused(
        &["shear", "--particles", "50", "--strain", "1e-9", "--quiet"],
        &["strain = 1e-9 (--strain)", "ask for at least strain = 0.5"],
        10,
    );
}

#[test]
fn a_run_over_its_step_budget_is_refused_with_its_estimate() {
    refused(
        &[
            "shear",
            "--particles",
            "50",
            "--dt-fraction",
            "1e-9",
            "--quiet",
        ],
        &[
            "could take 4.",
            "e12 steps",
            "max_steps = 100000000 (--max-steps)",
        ],
        10,
    );
}

#[test]
fn checkpoints_every_step_are_refused() {
    let dir = scratch("every0");
    refused(
        &[
            "shear",
            "--particles",
            "50",
            "--checkpoint-every",
            "0",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ],
        &["--checkpoint-every 0", "at least 1 s"],
        10,
    );
    assert!(!dir.join("scene.toml").exists());
}

#[test]
fn collisions_the_step_cannot_resolve_are_refused() {
    refused(
        &["collide", "--vn", "1e6"],
        &["--vn 1000000", "0.2 of the smaller radius"],
        10,
    );
    refused(
        &["collide", "--vt", "1e6"],
        &["--vt 1000000", "cross each other within a step"],
        10,
    );
    refused(
        &["collide", "--kn", "1e300"],
        &["f64 positions resolve only"],
        10,
    );
}

/// A size ratio of a million was a residual of -3e7 %: the fraction was taken of a dissipation
/// of 1e-35, round-off. Against the impact's kinetic energy the ledger closes, as it does at a
/// size ratio of 100: the residual is the integrator's error, about 3 (dt/t_c)^2 = 3e-4 of the
/// kinetic energy at the default dt = t_c/100, so the bound is 1e-3.
#[test]
fn a_tiny_partner_integrates_with_its_ledger_closed() {
    for d2 in ["1e-6", "0.01"] {
        let output = granular()
            .args(["collide", "--d2", d2, "--json"])
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        for line in String::from_utf8_lossy(&output.stdout).lines() {
            let value: serde_json::Value = serde_json::from_str(line).unwrap();
            let residual = value["residual"].as_f64().unwrap();
            let kinetic = value["kinetic_before"].as_f64().unwrap();
            let e = value["e_n"].as_f64().unwrap();
            assert!(residual.abs() <= 1e-3 * kinetic, "d2 {d2}: {line}");
            assert!(e > 0.0 && e <= 1.0 + 1e-9, "d2 {d2}: {line}");
        }
    }
}

#[test]
fn a_fit_without_a_degree_of_freedom_is_refused() {
    let dir = scratch("fit3");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("three.csv");
    std::fs::write(&csv, "I,mu\n0.01,0.3\n0.1,0.4\n1,0.6\n").unwrap();
    for model in ["mu-jop", "eq11"] {
        refused(
            &["fit", model, csv.to_str().unwrap()],
            &["3 data points leave no degree of freedom for 3 parameters"],
            10,
        );
    }
}

#[test]
fn a_plot_that_cannot_be_written_is_an_io_error_before_the_fit() {
    let dir = scratch("plot");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("line.csv");
    std::fs::write(&csv, "I,mu\n0.01,0.3\n0.1,0.4\n0.5,0.5\n1,0.6\n").unwrap();
    let message = refused(
        &[
            "fit",
            "mu-linear",
            csv.to_str().unwrap(),
            "--plot",
            "/proc/x.png",
        ],
        &["cannot write /proc/x.png"],
        10,
    );
    assert!(
        !message.contains("ImageError") && !message.contains("Os {"),
        "{message}"
    );
}

#[test]
fn a_bench_of_no_steps_is_refused() {
    refused(
        &["bench", "--steps", "0"],
        &["--steps 0", "at least 10"],
        30,
    );
}

#[test]
fn a_negative_damping_is_refused() {
    refused(
        &["transient", "--quick", "--damping=-5"],
        &["global_damping (--damping) = -5", ">= 0"],
        10,
    );
}

/// A pre-shear at I = 1e-300 would never end: refused with its estimate, before anything is
/// written to its folder (a second try would otherwise find the folder taken).
#[test]
fn a_transient_over_its_step_budget_is_refused() {
    let out = scratch("transient-over-budget");
    let _ = std::fs::remove_dir_all(&out);
    for _ in 0..2 {
        let mut args = vec!["transient", "--quick", "--from", "1e-300", "--out"];
        args.push(out.to_str().unwrap());
        refused(
            &args,
            &["--from 1e-300", "max_steps = 100000000 (--max-steps)"],
            10,
        );
    }
    assert!(!out.join("scene.toml").exists());
}

#[test]
fn an_output_folder_that_cannot_be_written_is_refused_before_the_run() {
    refused(
        &["transient", "--quick", "--out", "/proc/x"],
        &["cannot write /proc/x"],
        10,
    );
}

#[test]
fn an_out_folder_holding_another_run_is_refused() {
    let dir = scratch("occupied");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "{}\n").unwrap();
    refused(
        &[
            "shear",
            "--particles",
            "50",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ],
        &["holds another run (summary.json)", "--overwrite"],
        10,
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("summary.json")).unwrap(),
        "{}\n"
    );
    // A sweep's and a transient's folders alike, before anything runs.
    let swept = scratch("swept");
    std::fs::create_dir_all(&swept).unwrap();
    std::fs::write(swept.join("sweep.csv"), "I\n").unwrap();
    let out = swept.to_str().unwrap();
    refused(
        &[
            "sweep",
            "--particles",
            "60",
            "--inertial",
            "0.3",
            "--out",
            out,
        ],
        &["holds another run (sweep.csv)", "--overwrite"],
        10,
    );
    refused(
        &["transient", "--quick", "--out", out],
        &["holds another run (sweep.csv)", "--overwrite"],
        10,
    );
    assert_eq!(
        std::fs::read_to_string(swept.join("sweep.csv")).unwrap(),
        "I\n"
    );
}

/// A checkpoint whose run the flags contradict: the run would continue the checkpoint's run
/// under the flags' label. Refused, naming each key that differs; the folder is untouched.
#[test]
fn resuming_under_other_flags_or_another_scene_is_refused() {
    let dir = scratch("resume");
    halted_run(&dir);
    let checkpoint = std::fs::read(dir.join("checkpoint.json")).unwrap();
    refused(
        &[
            "shear",
            "--resume",
            dir.to_str().unwrap(),
            "--particles",
            "5000",
            "--preset",
            "ds2",
        ],
        &[
            "contradict the checkpoint",
            "particles = 5000 (the checkpoint's: 60)",
            "preset = ds2",
        ],
        10,
    );
    // Another run's scene beside this checkpoint.
    std::fs::write(
        dir.join("scene.toml"),
        "particles = 60\nstrain = 0.2\nblocks = 2\nseed = 7\n",
    )
    .unwrap();
    refused(
        &["shear", "--resume", dir.to_str().unwrap(), "--quiet"],
        &["seed = 7 (the checkpoint's: 1)"],
        10,
    );
    // The same run's keys, another material or pressure (a scene's own tables).
    std::fs::write(
        dir.join("scene.toml"),
        "particles = 60\nstrain = 0.2\nblocks = 2\n[cell]\npressure = 2.0\n",
    )
    .unwrap();
    refused(
        &["shear", "--resume", dir.to_str().unwrap(), "--quiet"],
        &[
            "[material] or [cell]",
            "pressure 2",
            "is not the checkpoint's",
        ],
        10,
    );
    // Other grains: the same run's keys, another size distribution.
    std::fs::write(
        dir.join("scene.toml"),
        "particles = 60\nstrain = 0.2\nblocks = 2\n[grains]\ndistribution = \"one\"\ndiameter = 1.0\n",
    )
    .unwrap();
    refused(
        &["shear", "--resume", dir.to_str().unwrap(), "--quiet"],
        &[
            "[grains]",
            "do not give the checkpoint's grains",
            "radii 0.5 to 0.6",
        ],
        10,
    );
    // A Lees-Edwards checkpoint is not a run between walls.
    std::fs::write(
        dir.join("scene.toml"),
        "particles = 60\nstrain = 0.2\nblocks = 2\n",
    )
    .unwrap();
    refused(
        &[
            "shear",
            "--resume",
            dir.to_str().unwrap(),
            "--boundary",
            "walls",
            "--quiet",
        ],
        &["checkpoint.json: not a checkpoint of this run"],
        10,
    );
    assert_eq!(
        std::fs::read(dir.join("checkpoint.json")).unwrap(),
        checkpoint
    );
    assert!(!dir.join("summary.json").exists());
}

/// A checkpoint with `dt` 0 ran and printed null results with exit 0.
#[test]
fn a_checkpoint_with_no_time_step_is_refused() {
    let dir = scratch("dt0");
    halted_run(&dir);
    let path = dir.join("checkpoint.json");
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    value["sim"]["dt"] = serde_json::json!(0.0);
    std::fs::write(&path, value.to_string()).unwrap();
    refused(
        &["shear", "--resume", dir.to_str().unwrap(), "--quiet"],
        &["checkpoint.json", "dt = 0 must be finite and > 0"],
        10,
    );
}

/// 300 sets of random flag values for `granular shear` (under a step budget of 20,000 so that an accepted
/// run is short): no panic, an answer within 30 s, and every refusal naming a key or flag.
#[test]
fn random_shear_flags_are_refused_by_name_or_run_within_their_budget() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let number = || {
        prop_oneof![
            Just("0".to_string()),
            Just("-1".to_string()),
            Just("5e-324".to_string()),
            Just("1e300".to_string()),
            Just("nan".to_string()),
            Just("inf".to_string()),
            Just("x".to_string()),
            (0.0..3.0f64).prop_map(|v| format!("{v}")),
            (0u64..80).prop_map(|v| v.to_string()),
        ]
    };
    let flags = proptest::collection::vec(
        (
            proptest::sample::select(vec![
                "--particles",
                "--strain",
                "--blocks",
                "--dt-fraction",
                "--inertial",
                "--threads",
                "--seed",
                "--checkpoint-every",
            ]),
            number(),
        ),
        1..5,
    );
    let mut runner = TestRunner::new(Config {
        cases: 300,
        rng_seed: RngSeed::Fixed(0x5eed),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&flags, |flags| {
            let mut args: Vec<String> = vec!["shear".into(), "--quiet".into()];
            args.extend([
                "--max-steps".into(),
                "20000".into(),
                "--particles".into(),
                "30".into(),
            ]);
            for (flag, value) in &flags {
                args.push(format!("{flag}={value}"));
            }
            let started = Instant::now();
            let output = granular().args(&args).output().unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr);
            prop_assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
            prop_assert!(started.elapsed() < Duration::from_secs(30), "{args:?}");
            if !output.status.success() {
                let named = flags.iter().any(|(flag, _)| stderr.contains(&flag[2..]))
                    || stderr.contains("max_steps")
                    || stderr.contains("particles");
                prop_assert!(named, "{args:?}: {stderr}");
            }
            Ok(())
        })
        .unwrap();
}

/// 200 random CSV files for `granular fit`: headers missing or repeated, ragged rows, text and
/// non-finite cells, any length. No panic, an answer within 30 s, and every refusal naming the
/// file or a value.
#[test]
fn random_csv_files_are_fitted_or_refused_by_name() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let cell = prop_oneof![
        Just(String::new()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("x".to_string()),
        Just("\"a,b\"".to_string()),
        (1e-3..2.0f64).prop_map(|v| format!("{v}")),
    ];
    let row = proptest::collection::vec(cell, 0..4).prop_map(|cells| cells.join(","));
    let header = prop_oneof![
        Just("I,mu".to_string()),
        Just("x,y,z".to_string()),
        Just("x,x".to_string()),
        Just(String::new()),
        Just("0.1,0.4".to_string()),
    ];
    let file = (header, proptest::collection::vec(row, 0..12));
    let model = proptest::sample::select(vec![
        "eq10",
        "eq11",
        "mu-linear",
        "mu-jop",
        "power",
        "power2",
    ]);
    let dir = scratch("csv");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("data.csv");
    let mut runner = TestRunner::new(Config {
        cases: 200,
        rng_seed: RngSeed::Fixed(0xc5f),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&(file, model), |((header, rows), model)| {
            std::fs::write(&path, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
            let started = Instant::now();
            let output = granular()
                .args(["fit", model, path.to_str().unwrap()])
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr);
            prop_assert!(!stderr.contains("panicked"), "{stderr}");
            prop_assert!(started.elapsed() < Duration::from_secs(30));
            if !output.status.success() {
                prop_assert!(
                    stderr.contains("data.csv")
                        || stderr.contains(" = ")
                        || stderr.contains("points"),
                    "{header} / {rows:?}: {stderr}"
                );
            }
            Ok(())
        })
        .unwrap();
}
