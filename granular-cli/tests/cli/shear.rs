//! `granular shear`: the JSON summary keys and the errors.

use crate::granular;

/// The run's stdout as JSON, after checking that it succeeded.
fn json_of(output: &std::process::Output) -> serde_json::Value {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

#[test]
fn shear_json_has_the_summary_keys() {
    let output = granular()
        .args([
            "shear",
            "--particles",
            "120",
            "--strain",
            "0.4",
            "--blocks",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    let value = json_of(&output);
    for key in [
        "inertial_number",
        "pressure",
        "solid_fraction",
        "coordination",
        "coordination_nonrattler",
        "mu_eq7_contact",
        "mu_eq7_total",
        "mu_eq5",
        "mu_n",
        "mu_s",
        "gamma_tilde",
        "gamma_n_per_contact",
        "gamma_s_per_contact",
        "kinetic_per_grain",
        "elastic_per_contact",
        "beta",
    ] {
        assert!(value[key].is_number(), "{key} missing in {value}");
        assert!(
            value[format!("{key}_err")].is_number() || value[format!("{key}_err")].is_null(),
            "{key}_err missing"
        );
    }
    for key in [
        "shear_rate",
        "strain",
        "steps",
        "particle_steps_per_second",
        "energy_residual_fraction",
    ] {
        assert!(value[key].is_number(), "{key} missing");
    }
    // Every dimensional field states its dimension, and only those that are there.
    let units = value["units"].as_object().expect("units");
    for (key, unit) in granular_sim::measure::summary::UNITS {
        assert_eq!(units[key], unit, "{key}");
        assert!(
            value[key].is_number(),
            "units names {key}, which is not in the summary"
        );
    }
    assert_eq!(value["law"], "hertz + viscoelastic + history, clamped");
}

#[test]
fn shear_errors_name_the_value() {
    for (args, expected) in [
        (vec!["shear", "--preset", "ds7"], "unknown preset 'ds7'"),
        (
            vec!["shear", "--inertial=-0.1"],
            "inertial = -0.1 (--inertial): the inertial number must be positive",
        ),
        (
            vec!["shear", "--particles", "3"],
            "particles = 3 (--particles): at least 10 grains are needed",
        ),
        (
            vec!["shear", "--dt-fraction", "0.5"],
            "dt_fraction = 0.5 (--dt-fraction) must lie in (0, 0.1]",
        ),
    ] {
        let output = granular().args(&args).output().unwrap();
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

fn scratch(name: &str, contents: &str) -> std::path::PathBuf {
    crate::scratch_in("shear", name, contents)
}

/// Malformed scenes name the key and the line; a run writes its resolved scene, which reads back
/// to the same scene; an output folder that cannot be written is an error naming it.
#[test]
fn scenes_errors_and_the_resolved_scene() {
    let misspelt = scratch(
        "misspelt.toml",
        "preset = \"ds1\"\nparticles = 120\ninertal = 0.1\n",
    );
    let output = granular()
        .args(["shear", "--scene"])
        .arg(&misspelt)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success()
            && stderr.contains("line 3")
            && stderr.contains("unknown field `inertal`"),
        "{stderr}"
    );
    let wrong_type = scratch("wrong.toml", "particles = \"many\"\n");
    let output = granular()
        .args(["shear", "--scene"])
        .arg(&wrong_type)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("line 1") && stderr.contains("invalid type: string \"many\""),
        "{stderr}"
    );
    let unknown = scratch("unknown.toml", "boundary = \"mirror\"\n");
    let output = granular()
        .args(["shear", "--scene"])
        .arg(&unknown)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains(
        "unknown boundary 'mirror' (known: lees-edwards, lees-edwards-constant-volume, walls)"
    ));

    let scene = scratch("small.toml", "particles = 120\nstrain = 0.4\nblocks = 2\n");
    let out = scene.with_file_name("run");
    let output = granular()
        .args(["shear", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let resolved = granular_sim::io::scene::Scene::read(&out.join("scene.toml")).unwrap();
    assert_eq!(resolved.particles, 120);
    assert_eq!(resolved.strain, 0.4);
    assert_eq!(
        resolved,
        granular_sim::io::scene::Scene {
            particles: 120,
            strain: 0.4,
            blocks: 2,
            ..Default::default()
        }
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["mu_eq5"].is_number());

    let blocked = scene.with_file_name("a-file");
    std::fs::write(&blocked, "not a folder").unwrap();
    let output = granular()
        .args(["shear", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(blocked.join("sub"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("cannot write") && stderr.contains("a-file"),
        "{stderr}"
    );
}

/// A run halted after its checkpoints and continued with `--resume` gives the summary of an
/// uninterrupted run bit for bit (all but the throughput); the dump is a LAMMPS text dump with
/// one frame per `--dump` steps; the layer profile is written.
#[test]
fn resume_is_bit_identical_and_dumps_are_lammps_frames() {
    let base = std::env::temp_dir().join(format!("granular-cli-resume-{}", std::process::id()));
    let (straight, halted) = (base.join("straight"), base.join("halted"));
    let common = [
        "shear",
        "--particles",
        "120",
        "--inertial",
        "0.3",
        "--strain",
        "0.6",
        "--blocks",
        "3",
        "--quiet",
        "--json",
    ];
    let output = granular()
        .args(common)
        .arg("--out")
        .arg(&straight)
        .output()
        .unwrap();
    let expected = json_of(&output);
    // Checkpoints every 0 s: one after every step, the run stops after the 1500th.
    let output = granular()
        .args(common)
        .args([
            "--checkpoint-every",
            "0",
            "--halt-after",
            "1500",
            "--dump",
            "400",
        ])
        .arg("--out")
        .arg(&halted)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success() && stderr.contains("--resume"),
        "{stderr}"
    );
    assert!(!halted.join("summary.json").exists());
    let output = granular()
        .args(["shear", "--quiet", "--json", "--dump", "400", "--resume"])
        .arg(&halted)
        .output()
        .unwrap();
    let resumed = json_of(&output);
    for (key, value) in expected.as_object().unwrap() {
        if key != "particle_steps_per_second" {
            assert_eq!(value, &resumed[key], "{key} differs after --resume");
        }
    }
    let dump = std::fs::read_to_string(halted.join("dump.lammpstrj")).unwrap();
    let frames = dump.matches("ITEM: TIMESTEP").count();
    let steps = expected["steps"].as_u64().unwrap();
    let timesteps: Vec<u64> = dump
        .split("ITEM: TIMESTEP\n")
        .skip(1)
        .map(|frame| frame.lines().next().unwrap().parse().unwrap())
        .collect();
    // The first frame where shearing starts, then every multiple of 400 steps, none twice
    // across the resumption.
    let first = timesteps[0];
    let multiples = (steps / 400 - first / 400) as usize;
    assert_eq!(frames, multiples + 1, "{timesteps:?}");
    assert!(timesteps[1..].iter().all(|t| t % 400 == 0));
    assert!(timesteps.windows(2).all(|w| w[0] < w[1]), "{timesteps:?}");
    assert!(dump.contains("ITEM: ATOMS id type radius x y z vx vy vz omegax omegay omegaz"));
    assert_eq!(dump.matches("ITEM: NUMBER OF ATOMS\n120\n").count(), frames);
    let profile = std::fs::read_to_string(straight.join("profile.csv")).unwrap();
    assert!(
        profile.starts_with("y,velocity,shear_rate,solid_fraction"),
        "{profile}"
    );
    assert_eq!(profile.lines().count(), 11, "a header and ten layers");
    // Every row carries the scene's identity, the summary's.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(straight.join("summary.json")).unwrap())
            .unwrap();
    let identity = summary["scene"].as_str().unwrap();
    assert!(
        profile.lines().next().unwrap().ends_with(",scene"),
        "{profile}"
    );
    assert!(
        profile
            .lines()
            .skip(1)
            .all(|l| l.ends_with(&format!(",{identity}"))),
        "{profile}"
    );
}

#[test]
fn run_option_errors_name_the_problem() {
    for (args, expected) in [
        (
            vec!["shear", "--dump", "10"],
            "--dump needs a run folder (--out DIR)",
        ),
        (
            vec!["shear", "--boundary", "slabs"],
            "unknown boundary 'slabs' (known: lees-edwards, lees-edwards-constant-volume, walls)",
        ),
        (
            vec!["shear", "--resume", "/nonexistent/granular-run"],
            "/nonexistent/granular-run/scene.toml",
        ),
        (
            vec![
                "shear",
                "--particles",
                "120",
                "--dump",
                "0",
                "--out",
                "/tmp/granular-dump0",
            ],
            "--dump 0",
        ),
    ] {
        let output = granular().args(&args).output().unwrap();
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

/// `granular bench` times steady shear and reports the documented keys, without the ledger
/// unless `--ledger on` (the same state then steps to the same mu, P and Z, to the bit), and the
/// build its loops ran in: x86-64-v3 where the CPU has it, portable under `GRANULAR_PORTABLE=1`
/// (the same mu, P and Z, to the bit);
/// `export-lammps` writes a LAMMPS data file with every grain and an input with the preset's
/// pair style.
#[test]
fn bench_and_export_lammps() {
    let state = std::env::temp_dir().join(format!("granular-bench-{}.json", std::process::id()));
    let bench_in = |extra: &[&str], portable: bool| {
        let mut command = granular();
        if portable {
            command.env("GRANULAR_PORTABLE", "1");
        } else {
            command.env_remove("GRANULAR_PORTABLE");
        }
        let output = command
            .args([
                "bench",
                "--particles",
                "120",
                "--steps",
                "100",
                "--json",
                "--state",
            ])
            .arg(&state)
            .args(extra)
            .output()
            .unwrap();
        json_of(&output)
    };
    let bench = |extra: &[&str]| bench_in(extra, false);
    let value = bench(&[]);
    let booked = bench(&["--ledger", "on"]);
    let portable = bench_in(&[], true);
    std::fs::remove_file(&state).ok();
    assert_eq!(value["ledger"], false);
    assert_eq!(booked["ledger"], true);
    for key in ["mu", "pressure", "coordination", "neighbor_builds"] {
        assert_eq!(value[key], booked[key], "{key}");
    }
    // The features the wide build is compiled for (granular-sim's simulation/wide.rs).
    #[cfg(target_arch = "x86_64")]
    let wide = std::is_x86_feature_detected!("avx")
        && std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
        && std::is_x86_feature_detected!("bmi1")
        && std::is_x86_feature_detected!("bmi2")
        && std::is_x86_feature_detected!("lzcnt")
        && std::is_x86_feature_detected!("popcnt");
    #[cfg(not(target_arch = "x86_64"))]
    let wide = false;
    let expected = if wide { "x86-64-v3" } else { "portable" };
    assert_eq!(value["pair_loop"], expected);
    assert_eq!(portable["pair_loop"], "portable");
    for key in [
        "mu",
        "mu_contact",
        "pressure",
        "coordination",
        "neighbor_builds",
    ] {
        assert_eq!(value[key], portable[key], "{key}");
    }
    for key in [
        "particle_steps_per_second",
        "contacts_per_grain",
        "neighbors_per_grain",
        "mu",
        "mu_contact",
        "pressure",
        "coordination",
    ] {
        assert!(value[key].is_number(), "{key} missing in {value}");
    }
    let dir = std::env::temp_dir().join(format!("granular-export-{}", std::process::id()));
    let output = granular()
        .args([
            "export-lammps",
            "--particles",
            "120",
            "--steps",
            "100",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let data = std::fs::read_to_string(dir.join("data.lammps")).unwrap();
    assert!(data.contains("120 atoms") && data.contains("xy xz yz") && data.contains("Velocities"));
    let atoms = data.split("Atoms # sphere").nth(1).unwrap();
    let atoms = atoms.split("Velocities").next().unwrap();
    assert_eq!(atoms.lines().filter(|l| !l.trim().is_empty()).count(), 120);
    let input = std::fs::read_to_string(dir.join("in.lammps")).unwrap();
    assert!(
        input.contains("pair_style gran/hertz/history 100000 28571.428571428572 2000 1000 0.4 1"),
        "{input}"
    );
    assert!(input.contains("fix shear all deform 1 xy erate") && input.contains("run 100"));
}

/// The measured pressure and inertial number of a summary against the scene's, with the
/// tolerances decided before any example ran: the pressure within 50% of the scene's (a
/// 150-grain run over strain 0.3 fluctuates by tens of percent; a pressure in the wrong units
/// is off by orders of magnitude), I within a factor of 2 of its target. At constant volume the
/// solid fraction is what the scene imposes, and the run holds it to rounding (1e-12); its
/// pressure and I are measured, only finite and positive.
fn check_against_scene(summary: &serde_json::Value, scene: &granular_sim::io::scene::Scene) {
    let target = scene.setup().unwrap().pressure;
    let p = summary["pressure"].as_f64().unwrap();
    let i = summary["inertial_number"].as_f64().unwrap();
    if let Some(phi) = scene.cell.and_then(|c| c.solid_fraction) {
        let held = summary["solid_fraction"].as_f64().unwrap();
        assert!((held - phi).abs() <= 1e-12, "phi {held} against {phi}");
        assert!(
            p.is_finite() && p > 0.0 && i.is_finite() && i > 0.0,
            "{summary}"
        );
        assert!(summary["mu_eq5"].as_f64().unwrap().is_finite());
        return;
    }
    assert!(
        (p / target - 1.0).abs() < 0.5,
        "pressure {p} against {target}"
    );
    assert!(
        (0.5..2.0).contains(&(i / scene.inertial)),
        "I = {i} against {}",
        scene.inertial
    );
    assert!(summary["mu_eq5"].as_f64().unwrap().is_finite());
}

/// Every scene in scenes/examples runs under `granular run`, shrunk to 150 grains over strain
/// 0.3 (a sweep to its points at I = 0.1 and 0.3), and gives the pressure and I it asks for; a
/// frictionless scene reports no sliding work at all; a collision table rebounds every impact.
#[test]
fn every_example_scene_runs() {
    use granular_sim::io::protocol::Protocol;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/examples");
    let mut examples: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    examples.sort();
    assert!(examples.len() >= 5, "{examples:?}");
    for example in examples {
        let started = std::time::Instant::now();
        let mut scene = granular_sim::io::scene::Scene::read(&example).unwrap();
        scene.particles = 150;
        // 150 grains make a cell 5.7 high: too low for walls of two layers (each must stay
        // under a quarter of it), so the walls example runs here with the default one layer
        // (granular-sim's scenes.rs tests the thickness key on its own).
        if let Some(cell) = &mut scene.cell {
            cell.wall_thickness = None;
        }
        scene.strain = 0.3;
        scene.blocks = 2;
        if let Protocol::Sweep { inertial, .. } = &mut scene.protocol {
            *inertial = vec![0.1, 0.3];
        }
        let name = example.file_name().unwrap().to_string_lossy().to_string();
        let small = scratch(&format!("small-{name}"), &scene.to_toml().unwrap());
        let out = small.with_extension("run");
        let mut command = granular();
        command
            .arg("run")
            .arg(&small)
            .arg("--out")
            .arg(&out)
            .args(["--quiet", "--overwrite"]);
        if scene.protocol.is_shear() {
            command.arg("--json");
        }
        let output = command.output().unwrap();
        assert!(
            output.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        if let Protocol::Collide { .. } = &scene.protocol {
            // A collision table: every impact rebounds, losing energy (a table's own checks
            // are granular-cli/tests/cli/collide.rs's).
            let table = std::fs::read_to_string(out.join("collisions.csv")).unwrap();
            let mut reader = csv::Reader::from_reader(table.as_bytes());
            let column = reader.headers().unwrap().iter().position(|h| h == "e_n");
            let e: Vec<f64> = reader
                .records()
                .map(|r| r.unwrap()[column.unwrap()].parse().unwrap())
                .collect();
            println!(
                "{name}: {:.1} s, {} impacts, e_n {e:?}",
                started.elapsed().as_secs_f64(),
                e.len()
            );
            assert!(
                !e.is_empty() && e.iter().all(|e| *e > 0.0 && *e < 1.0),
                "{name}"
            );
            continue;
        }
        let summaries: Vec<serde_json::Value> = if scene.protocol.is_shear() {
            vec![json_of(&output)]
        } else {
            let text = std::fs::read_to_string(out.join("sweep.json")).unwrap();
            serde_json::from_str(&text).unwrap()
        };
        let law = scene.setup().unwrap().law;
        for (k, summary) in summaries.iter().enumerate() {
            println!(
                "{name}: {:.1} s, I = {}, P = {}, mu = {}, law {}",
                started.elapsed().as_secs_f64(),
                summary["inertial_number"],
                summary["pressure"],
                summary["mu_eq7_total"],
                summary["law"]
            );
            let mut point = scene.clone();
            if let Protocol::Sweep { inertial, .. } = &scene.protocol {
                point.inertial = inertial[k];
            }
            check_against_scene(summary, &point);
            if law.tangential == granular_sim::law_choice::TangentialChoice::None {
                assert_eq!(summary["mu_s"].as_f64(), Some(0.0), "{name}");
            }
        }
        if let Protocol::Sweep { inertial, .. } = &scene.protocol {
            assert_eq!(summaries.len(), inertial.len(), "{name}");
        }
    }
}

/// `granular run SCENE` runs a scene with its own material, grains and pressure, writes the
/// resolved scene with those tables into its folder, and prints the summary.
#[test]
fn granular_run_runs_a_scene_of_its_own() {
    let scene = scratch(
        "own.toml",
        "particles = 120\nstrain = 0.4\nblocks = 2\ninertial = 0.1\n\
         [material]\nkn = 2e5\ngamma_n = 2828.0\nmu_p = 0.3\ndensity = 1.0\n\
         [grains]\ndistribution = \"uniform\"\nmin = 0.9\nmax = 1.1\n\
         [cell]\npressure = 2.0\n",
    );
    let out = scene.with_file_name("own-run");
    let output = granular()
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .args(["--json", "--quiet"])
        .output()
        .unwrap();
    let summary = json_of(&output);
    let written = granular_sim::io::scene::Scene::read(&out.join("scene.toml")).unwrap();
    assert_eq!(
        written,
        granular_sim::io::scene::Scene::read(&scene).unwrap()
    );
    assert_eq!(written.cell.unwrap().pressure, 2.0);
    check_against_scene(&summary, &written);
    // The summary says which scene it is of.
    assert_eq!(summary["scene"], written.identity().unwrap());
    assert_eq!(summary["preset"], "scene");
    let mut other = written.clone();
    other.seed += 1;
    assert_ne!(other.identity().unwrap(), written.identity().unwrap());
}

/// `--replicas 2` is the runs of seeds 1 and 2: its means are theirs averaged, its block error
/// `sqrt(e1^2 + e2^2) / 2`, its error across replicas `|x1 - x2| / 2` (to round-off: 1e-12 of
/// the value); on 2 threads the same, bit for bit, as on 1.
#[test]
fn replicas_combine_the_runs_of_consecutive_seeds() {
    let small = [
        "--particles",
        "60",
        "--strain",
        "0.2",
        "--blocks",
        "2",
        "--json",
    ];
    let run = |extra: &[&str]| {
        json_of(
            &granular()
                .arg("shear")
                .args(small)
                .args(extra)
                .output()
                .unwrap(),
        )
    };
    let combined = run(&["--replicas", "2"]);
    let (one, two) = (run(&["--seed", "1"]), run(&["--seed", "2"]));
    for key in ["mu_eq7_total", "mu_eq5", "solid_fraction", "pressure"] {
        let value = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
        let (a, b) = (value(&one, key), value(&two, key));
        let (ea, eb) = (
            value(&one, &format!("{key}_err")),
            value(&two, &format!("{key}_err")),
        );
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-300);
        assert_eq!(value(&combined, key), (a + b) / 2.0, "{key}");
        assert!(close(
            value(&combined, &format!("{key}_err")),
            (ea * ea + eb * eb).sqrt() / 2.0
        ));
        assert!(close(
            value(&combined, &format!("{key}_replica_err")),
            (a - b).abs() / 2.0
        ));
    }
    assert_eq!(combined["replicas"], 2);
    // All but the throughput.
    let without_speed = |mut v: serde_json::Value| {
        v.as_object_mut()
            .unwrap()
            .remove("particle_steps_per_second");
        v
    };
    assert_eq!(
        without_speed(run(&["--replicas", "2", "--threads", "2"])),
        without_speed(combined)
    );
}

/// `granular sweep --replicas 2` writes each point's block error and its error across the
/// replicas side by side, with the replica count; a single sweep leaves `_replica_err` empty.
#[test]
fn a_replicated_sweep_writes_both_errors() {
    let sweep = |replicas: &str| {
        let out = std::env::temp_dir().join(format!(
            "granular-sweep-replicas-{replicas}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&out);
        let status = granular()
            .args([
                "sweep",
                "--particles",
                "60",
                "--strain",
                "0.5",
                "--inertial",
                "0.3",
            ])
            .args(["--replicas", replicas, "--threads", "2", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(status.status.success(), "{status:?}");
        let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header = reader.headers().unwrap().clone();
        let row = reader.records().next().unwrap().unwrap();
        let get = |key: &str| row[header.iter().position(|h| h == key).unwrap()].to_string();
        (
            get("replicas"),
            get("mu_eq7_total_err"),
            get("mu_eq7_total_replica_err"),
        )
    };
    let (replicas, block, across) = sweep("2");
    assert_eq!(replicas, "2");
    assert!(block.parse::<f64>().unwrap() > 0.0, "{block}");
    assert!(across.parse::<f64>().unwrap() > 0.0, "{across}");
    let (replicas, _, across) = sweep("1");
    assert_eq!((replicas.as_str(), across.as_str()), ("1", ""));
    let refused = granular()
        .args(["sweep", "--replicas", "0", "--particles", "60"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--replicas 0"));
}

/// `granular sweep --scene` takes the scene's grains, material, run keys and its sweep's points;
/// the flags override the run keys; the resolved scene goes into the folder.
#[test]
fn a_sweep_runs_from_a_scene_with_flags_over_it() {
    let scene = scratch(
        "sweep-scene.toml",
        "particles = 500\nstrain = 9.0\nblocks = 2\n[material]\ntangential = \"none\"\nkn = 1e5\n\
         gamma_n = 2000\ndensity = 1\n[protocol]\nkind = \"sweep\"\ninertial = [0.1, 0.3]\n",
    );
    let out = scene.with_file_name("sweep-scene-run");
    let _ = std::fs::remove_dir_all(&out);
    let output = granular()
        .args(["sweep", "--scene"])
        .arg(&scene)
        .args(["--particles", "60", "--strain", "0.3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        assert_eq!(row["particles"], 60);
        assert_eq!(row["mu_s"].as_f64(), Some(0.0), "frictionless: {row}");
    }
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["law"], "hertz + viscoelastic + none, clamped");
    assert_eq!(run["strain"], 0.3);
    // The folder's scene is the sweep as it ran, flags included; run.json and every row of
    // sweep.csv carry its identity.
    let resolved = granular_sim::io::scene::Scene::read(&out.join("scene.toml")).unwrap();
    assert_eq!((resolved.particles, resolved.strain), (60, 0.3));
    let identity = resolved.identity().unwrap();
    assert_eq!(run["scene"], identity.as_str());
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap().rsplit(',').next(), Some("scene"));
    for line in lines {
        assert_eq!(line.rsplit(',').next(), Some(identity.as_str()), "{line}");
    }
}

/// `[cell] wall_drag` and `layer_fraction` are the walls run's: the scene's run is the library's
/// `shear_walls` with those two values to the bit (and not the one with the defaults, 3 and
/// 0.3); a resume under other values is refused naming them; a transient scene given either is
/// refused, pointing to its `[protocol]` key.
#[test]
fn a_walls_scene_takes_its_drag_and_layer_from_the_cell() {
    use granular_sim::protocol::walls_shear::shear_walls;
    let text = |cell: &str| {
        format!(
            "preset = \"ds1\"\nboundary = \"walls\"\nparticles = 150\ninertial = 0.1\n\
             strain = 0.3\nblocks = 2\n[cell]\npressure = 1\n{cell}"
        )
    };
    let scene = scratch(
        "walls-cell.toml",
        &text("wall_drag = 6\nlayer_fraction = 0.5\n"),
    );
    let out = scene.with_extension("run");
    let output = granular()
        .args(["shear", "--quiet", "--json", "--overwrite", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let summary = json_of(&output);
    let resolved = granular_sim::io::scene::Scene::read(&scene).unwrap();
    let preset = resolved.setup().unwrap();
    assert_eq!((preset.wall_drag, preset.wall_layer_fraction), (6.0, 0.5));
    let library = |layer: f64, drag: f64| {
        let (s, _) = shear_walls(&preset, &resolved.run(), layer, drag).unwrap();
        serde_json::to_value(s).unwrap()
    };
    let (own, defaults) = (library(0.5, 6.0), library(0.3, 3.0));
    // The library's estimates are {mean, error}; the CLI's JSON prints the means.
    let mean = |v: &serde_json::Value| v.get("mean").unwrap_or(v).clone();
    for key in ["mu_eq7_total", "inertial_number", "solid_fraction", "steps"] {
        assert_eq!(summary[key], mean(&own[key]), "{key}");
    }
    assert_ne!(summary["mu_eq7_total"], mean(&defaults["mu_eq7_total"]));
    // Halted after 200 steps, resumed with its folder's scene given another drag: refused,
    // naming both.
    let halted = halt_after(&scene, "200");
    let written = std::fs::read_to_string(halted.join("scene.toml")).unwrap();
    assert!(written.contains("wall_drag = 6.0"), "{written}");
    std::fs::write(
        halted.join("scene.toml"),
        written.replace("wall_drag = 6.0", "wall_drag = 5.0"),
    )
    .unwrap();
    let output = granular()
        .args(["shear", "--quiet"])
        .arg("--resume")
        .arg(&halted)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("layer_fraction 0.5, wall_drag 5") && stderr.contains("checkpoint's"),
        "{stderr}"
    );
    for (cell, expected) in [
        (
            "wall_drag = -1\n",
            "cell.wall_drag = -1: a damping rate must be finite and at least 0",
        ),
        (
            "layer_fraction = 0\n",
            "cell.layer_fraction = 0: the measured layer's share",
        ),
        ("layer_fraction = 1.5\n", "cell.layer_fraction = 1.5"),
    ] {
        let bad = scratch("walls-cell-bad.toml", &text(cell));
        let output = granular()
            .args(["shear", "--scene"])
            .arg(&bad)
            .output()
            .unwrap();
        refused(&output, &[expected], cell);
    }
    let transient = scratch(
        "walls-cell-transient.toml",
        "[cell]\npressure = 1\nwall_drag = 2\n[protocol]\nkind = \"transient\"\nfrom = 0.01\nto = 0.1\n",
    );
    let output = granular().arg("run").arg(&transient).output().unwrap();
    refused(
        &output,
        &[
            "cell.wall_drag with [protocol] kind = \"transient\"",
            "protocol.wall_drag",
        ],
        "transient",
    );
}

/// `[output] dump_every` and `checkpoint_every` are `--dump` and `--checkpoint-every` written in
/// the scene: the scene's dump is the flag's frame for frame, the identity is the same with and
/// without them (neither changes a result), and every refusal names the key.
#[test]
fn the_output_table_sets_the_dump_and_the_checkpoints() {
    let text = |output: &str| {
        format!("particles = 120\ninertial = 0.3\nstrain = 0.4\nblocks = 2\n[output]\n{output}")
    };
    let run = |name: &str, scene: &str, flags: &[&str]| {
        let path = scratch(name, scene);
        let out = path.with_extension("run");
        let output = granular()
            .args(["shear", "--quiet", "--json", "--overwrite", "--scene"])
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .args(flags)
            .output()
            .unwrap();
        (output, out)
    };
    let (own, own_dir) = run(
        "output-dump.toml",
        &text("dump_every = 300\ncheckpoint_every = 30\n"),
        &[],
    );
    let (flag, flag_dir) = run(
        "output-flag.toml",
        &text("ledger = true\n"),
        &["--dump", "300"],
    );
    let (own, flag) = (json_of(&own), json_of(&flag));
    assert_eq!(
        own["scene"], flag["scene"],
        "the identity changed with the output keys"
    );
    assert_eq!(own["mu_eq7_total"], flag["mu_eq7_total"]);
    let dump = |dir: &std::path::Path| std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
    assert!(dump(&own_dir).matches("ITEM: TIMESTEP").count() > 1);
    assert_eq!(dump(&own_dir), dump(&flag_dir));
    let written = std::fs::read_to_string(own_dir.join("scene.toml")).unwrap();
    assert!(written.contains("dump_every = 300") && written.contains("checkpoint_every = 30"));
    for (output, extra, expected) in [
        ("dump_every = 0\n", "", "output.dump_every = 0 (--dump 0)"),
        (
            "dump_every = 10\n",
            "boundary = \"walls\"\n",
            "output.dump_every (--dump) with boundary = \"walls\"",
        ),
        (
            "checkpoint_every = 0.5\n",
            "",
            "output.checkpoint_every = 0.5: --checkpoint-every 0.5: at least 1 s",
        ),
    ] {
        let (result, _) = run("output-bad.toml", &format!("{extra}{}", text(output)), &[]);
        refused(&result, &[expected], output);
    }
    let sweep = scratch(
        "output-sweep.toml",
        "[protocol]\nkind = \"sweep\"\ninertial = [0.1]\n[output]\ncheckpoint_every = 30\n",
    );
    let result = granular().arg("run").arg(&sweep).output().unwrap();
    refused(
        &result,
        &["output.checkpoint_every with [protocol] kind = \"sweep\""],
        "sweep",
    );
}

/// The command failed with every one of `expected` in its error (`what` names the case).
/// The shear run of `scene` halted after `steps` checkpoints, one a step (`--checkpoint-every
/// 0`): its run folder (the scene's path with extension `halted`).
fn halt_after(scene: &std::path::Path, steps: &str) -> std::path::PathBuf {
    let halted = scene.with_extension("halted");
    let output = granular()
        .args(["shear", "--quiet", "--overwrite", "--checkpoint-every", "0"])
        .args(["--halt-after", steps, "--scene"])
        .arg(scene)
        .arg("--out")
        .arg(&halted)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    halted
}

fn refused(output: &std::process::Output, expected: &[&str], what: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{what} was accepted");
    for e in expected {
        assert!(stderr.contains(e), "{what}: {stderr} lacks {e:?}");
    }
}

/// `boundary = "lees-edwards-constant-volume"` with `[cell] solid_fraction`: the run is the
/// library's `shear_held` at that solid fraction to the bit, reports it (to rounding, 1e-12) and
/// its boundary; halted and resumed it finishes as the uninterrupted run to the bit; resumed
/// under another solid fraction it is refused; every refusal names its key.
#[test]
fn a_constant_volume_scene_holds_its_solid_fraction() {
    use granular_sim::protocol::shear::shear_held;
    let text = |phi: &str| {
        format!(
            "preset = \"ds1\"\nboundary = \"lees-edwards-constant-volume\"\nparticles = 150\n\
             inertial = 0.1\nstrain = 0.3\nblocks = 2\n[cell]\npressure = 1\n{phi}"
        )
    };
    let scene = scratch("volume.toml", &text("solid_fraction = 0.55\n"));
    let out = scene.with_extension("run");
    let output = granular()
        .args(["shear", "--quiet", "--json", "--overwrite", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let summary = json_of(&output);
    assert_eq!(summary["boundary"], "lees-edwards-constant-volume");
    let phi = summary["solid_fraction"].as_f64().unwrap();
    assert!((phi - 0.55).abs() <= 1e-12, "{phi}");
    let resolved = granular_sim::io::scene::Scene::read(&scene).unwrap();
    let preset = resolved.setup().unwrap();
    let mut sim = granular_sim::protocol::prepare::prepare(&preset, 150, 1, 0.02).unwrap();
    let library = shear_held(&mut sim, &resolved.run(), &preset, resolved.hold()).unwrap();
    let library = serde_json::to_value(library).unwrap();
    let mean = |v: &serde_json::Value| v.get("mean").unwrap_or(v).clone();
    for key in ["mu_eq7_total", "pressure", "inertial_number", "steps"] {
        assert_eq!(summary[key], mean(&library[key]), "{key}");
    }
    // Halted after 300 steps and resumed: the uninterrupted run to the bit.
    let halted = halt_after(&scene, "300");
    let written = std::fs::read_to_string(halted.join("scene.toml")).unwrap();
    std::fs::copy(halted.join("checkpoint.json"), halted.join("kept.json")).unwrap();
    let output = granular()
        .args(["shear", "--quiet", "--json", "--resume"])
        .arg(&halted)
        .output()
        .unwrap();
    let resumed = json_of(&output);
    for key in ["mu_eq7_total", "pressure", "solid_fraction", "steps"] {
        assert_eq!(resumed[key], summary[key], "{key}");
    }
    // The same checkpoint under another solid fraction: refused.
    std::fs::copy(halted.join("kept.json"), halted.join("checkpoint.json")).unwrap();
    std::fs::write(
        halted.join("scene.toml"),
        written.replace("solid_fraction = 0.55", "solid_fraction = 0.56"),
    )
    .unwrap();
    let output = granular()
        .args(["shear", "--quiet", "--resume"])
        .arg(&halted)
        .output()
        .unwrap();
    refused(
        &output,
        &["cell.solid_fraction", "0.56", "0.55", "checkpoint's"],
        "another solid fraction",
    );
    for (body, expected) in [
        (
            text("solid_fraction = 0.8\n"),
            "cell.solid_fraction = 0.8: must lie in [0.01, 0.7405]",
        ),
        (
            text("solid_fraction = 0\n"),
            "cell.solid_fraction = 0: must lie in",
        ),
        (
            text("solid_fraction = 0.5\n").replace("-constant-volume", ""),
            "cell.solid_fraction = 0.5 with boundary = \"lees-edwards\"",
        ),
        (
            text("").replace("inertial = 0.1\n", "")
                + "[protocol]\nkind = \"sweep\"\ninertial = [0.1, 0.2]\n",
            "boundary = \"lees-edwards-constant-volume\" with [protocol] kind = \"sweep\"",
        ),
    ] {
        let bad = scratch("volume-bad.toml", &body);
        let output = granular().arg("run").arg(&bad).output().unwrap();
        refused(&output, &[expected], &body);
    }
}

/// `export-lammps SCENE` writes the scene's experiment for granular's pair style (the data file,
/// the input, the manifest, the scene), takes none of the bench state's flags beside a scene,
/// and refuses what LAMMPS cannot run naming the key; `analyze` of a folder LAMMPS has not run
/// in names the output it lacks.
#[test]
fn export_lammps_of_a_scene_and_analyze() {
    let base = std::env::temp_dir().join(format!("granular-export-scene-{}", std::process::id()));
    std::fs::create_dir_all(&base).unwrap();
    let scene = base.join("scene.toml");
    std::fs::write(
        &scene,
        "preset = \"ds1\"\nboundary = \"lees-edwards-constant-volume\"\nparticles = 60\n\
         inertial = 0.1\n\n[cell]\npressure = 1.0\nsolid_fraction = 0.56\n",
    )
    .unwrap();
    // `export-lammps SCENE` with `flags` into base/NAME, which must succeed.
    let export = |name: &str, flags: &[&str]| {
        let dir = base.join(name);
        let output = granular()
            .arg("export-lammps")
            .arg(&scene)
            .args(flags)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        dir
    };
    let dir = export("run", &[]);
    let data = std::fs::read_to_string(dir.join("data.lammps")).unwrap();
    assert!(data.contains("60 atoms"), "{data}");
    let input = std::fs::read_to_string(dir.join("in.lammps")).unwrap();
    for line in [
        "pair_style rgran/hertz/history 100000 28571.428571428572 2000 1000 0.4 1 limit_damping",
        "compute ledger all pair rgran/hertz/history",
        "compute peculiar all temp/deform",
        "plugin load ${plugin}",
    ] {
        assert!(input.contains(line), "{line} missing in\n{input}");
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("lammps.json")).unwrap()).unwrap();
    let point = &manifest["points"][0];
    let (per_block, every) = (
        point["per_block"].as_u64().unwrap(),
        point["sample_every"].as_u64().unwrap(),
    );
    assert_eq!(per_block % every, 0, "{manifest}");
    assert_eq!(point["measure_step"].as_u64().unwrap() % per_block, 0);
    assert!(dir.join("scene.toml").is_file());
    // Tiled twice along x: twice the grains, the same solid fraction.
    let tiled = export("tiled", &["--tile", "2,1,1"]);
    let data = std::fs::read_to_string(tiled.join("data.lammps")).unwrap();
    assert!(data.contains("120 atoms"), "{data}");
    let twice: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tiled.join("lammps.json")).unwrap()).unwrap();
    // The same grains twice: the volume summed over 120 grains, to the rounding of the sum.
    let (once, both) = (
        manifest["solid_volume"].as_f64().unwrap(),
        twice["solid_volume"].as_f64().unwrap(),
    );
    assert!(
        (both - 2.0 * once).abs() <= 1e-12 * both,
        "{both} against 2 x {once}"
    );
    // Not run yet: analyze names the first output it lacks.
    let output = granular().arg("analyze").arg(&dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("blocks-0.txt"),
        "{stderr}"
    );
    // A scene and the bench state's flags: one or the other.
    let output = granular()
        .arg("export-lammps")
        .arg(&scene)
        .args(["--particles", "100", "--out"])
        .arg(base.join("both"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("--particles"),
        "{stderr}"
    );
    let output = granular()
        .arg("export-lammps")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenes/examples/ds1-walls.toml"
        ))
        .arg("--out")
        .arg(base.join("walls"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("boundary = \"walls\""),
        "{stderr}"
    );
}
