//! `granular collide`: JSON keys and error messages.

use crate::granular;

#[test]
fn json_has_every_documented_key() {
    let output = granular()
        .args(["collide", "--vn", "0.1", "--vt", "0.05", "--json"])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout).unwrap();
    let value: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    for key in [
        "v_n",
        "v_t",
        "e_n",
        "e_t",
        "contact_duration",
        "max_overlap",
        "omega1",
        "omega2",
        "normal_viscous",
        "tangential_viscous",
        "coulomb_sliding",
        "history_projection",
        "stiffness_change",
        "history_discarded",
        "residual",
    ] {
        assert!(value.get(key).is_some(), "missing {key} in {value}");
    }
}

#[test]
fn errors_name_the_value_and_the_limit() {
    for (args, expected) in [
        (vec!["collide", "--preset", "ds9"], "unknown preset 'ds9'"),
        (
            vec!["collide", "--d1=-1"],
            "radius = -0.5 must be finite and greater than 0",
        ),
        (
            vec!["collide", "--restitution", "1.5"],
            "restitution e = 1.5 must lie in (0, 1]",
        ),
        (
            vec!["collide", "--dt-fraction", "0.9"],
            "exceeds the stability limit",
        ),
        (
            vec!["collide", "--mu-p=-0.1"],
            "mu_p = -0.1 must be finite and at least 0",
        ),
        (
            vec!["collide", "--vn", "NaN"],
            "normal impact speed --vn = NaN",
        ),
    ] {
        let output = granular().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?} should fail");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

fn scratch(name: &str, contents: &str) -> std::path::PathBuf {
    crate::scratch_in("collide", name, contents)
}

/// `granular run` of `scene` (a collide scene) with `--json`: one object an impact.
fn scene_table(name: &str, scene: &str) -> (Vec<serde_json::Value>, std::path::PathBuf) {
    let path = scratch(name, scene);
    let out = path.with_extension("run");
    let output = granular()
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .args(["--json", "--overwrite"])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let rows = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (rows, out)
}

/// `granular collide --json` with `args`: one object an impact.
fn collide_json(args: &[&str]) -> Vec<serde_json::Value> {
    let output = granular()
        .args(["collide", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(output.status.success());
    String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A preset's collide scene is `granular collide` of each pair of its classes, to the bit: the
/// pairs (1, 1), (1, 1.2), (1.2, 1.2) in that order, each at the default speeds (0.01, 0.1, 1
/// times sqrt(P / rho) = 1), the same law; collisions.csv holds the same impacts and the scene's
/// identity on every row.
#[test]
fn a_preset_collide_scene_is_granular_collide_of_each_pair() {
    let (rows, out) = scene_table(
        "ds1-collide.toml",
        "preset = \"ds1\"\n[protocol]\nkind = \"collide\"\n",
    );
    assert_eq!(rows.len(), 9);
    for (k, (d1, d2)) in [("1", "1"), ("1", "1.2"), ("1.2", "1.2")]
        .iter()
        .enumerate()
    {
        let cli = collide_json(&["--preset", "ds1", "--d1", d1, "--d2", d2]);
        assert_eq!(cli.len(), 3);
        for (row, reference) in rows[3 * k..3 * k + 3].iter().zip(&cli) {
            let diameter = |g: &str| row[g]["diameter"].as_f64().unwrap();
            assert_eq!(diameter("grain_1"), d1.parse::<f64>().unwrap());
            assert_eq!(diameter("grain_2"), d2.parse::<f64>().unwrap());
            for key in [
                "v_n",
                "e_n",
                "contact_duration",
                "max_overlap",
                "dissipated",
            ] {
                assert_eq!(row[key], reference[key], "pair {d1}-{d2}, {key}");
            }
        }
    }
    let csv = std::fs::read_to_string(out.join("collisions.csv")).unwrap();
    let identity = rows[0]["scene"].as_str().unwrap();
    assert_eq!(csv.lines().count(), 1 + rows.len());
    assert!(csv.lines().next().unwrap().ends_with(",scene"));
    assert!(csv.lines().skip(1).all(|l| l.ends_with(identity)), "{csv}");
    assert!(out.join("scene.toml").exists());
}

/// Two materials: each pair takes the law between its materials and their densities. Each
/// material was calibrated to its restitution (0.9 glass, 0.8 steel) for two of its own beads
/// at its own velocity scale sqrt(P / rho) by an integrator independent of the collision's; at
/// dt = t_c / 200 velocity Verlet differs from its dt -> 0 limit by about (pi / 200)^2 = 2.5e-4
/// times a coefficient below one (verification/tests/paper/restitution.rs), the bound here. The
/// glass-on-steel pair, of the mixed law, is neither material's: its restitution differs from
/// each target by more than 1e-2, forty times that bound.
#[test]
fn a_two_material_table_takes_each_pairs_law_and_densities() {
    let example = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenes/examples/glass-steel-collisions.toml"),
    )
    .unwrap();
    let (glass, steel) = ((1e4_f64 / 2500.0).sqrt(), (1e4_f64 / 7800.0).sqrt());
    let scene = example
        .replace(
            "normal_speeds = [0.2, 1.0, 2.0]",
            &format!("normal_speeds = [{glass}, {steel}]"),
        )
        .replace(
            "tangential_speeds = [0.0, 0.5]",
            "tangential_speeds = [0.0]",
        )
        .replace("dt_fraction = 0.01 ", "dt_fraction = 0.005 ");
    assert_ne!(scene, example);
    let (rows, _) = scene_table("glass-steel.toml", &scene);
    let pairs: Vec<(String, String)> = rows
        .iter()
        .map(|r| {
            (
                r["grain_1"]["density"].to_string(),
                r["grain_2"]["density"].to_string(),
            )
        })
        .collect();
    let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
    assert_eq!(
        pairs,
        [
            pair("2500.0", "2500.0"),
            pair("2500.0", "2500.0"),
            pair("2500.0", "7800.0"),
            pair("2500.0", "7800.0"),
            pair("7800.0", "7800.0"),
            pair("7800.0", "7800.0"),
        ]
    );
    let e = |k: usize| rows[k]["e_n"].as_f64().unwrap();
    println!(
        "glass {} steel {} glass-steel {} {}",
        e(0),
        e(5),
        e(2),
        e(3)
    );
    assert!(
        (e(0) - 0.9).abs() < 2.5e-4,
        "glass on glass at {glass}: {}",
        e(0)
    );
    assert!(
        (e(5) - 0.8).abs() < 2.5e-4,
        "steel on steel at {steel}: {}",
        e(5)
    );
    for k in [2, 3] {
        assert!(
            (e(k) - 0.9).abs() > 1e-2 && (e(k) - 0.8).abs() > 1e-2,
            "{}",
            e(k)
        );
    }
}

/// A collide table's refusals name the key, the value and the limit.
#[test]
fn collide_scene_errors_name_the_key() {
    for (table, expected) in [
        ("normal_speeds = []", "protocol.normal_speeds = []"),
        ("normal_speeds = [0.1, -1.0]", "protocol.normal_speeds: -1"),
        (
            "tangential_speeds = [-0.5]",
            "protocol.tangential_speeds: -0.5",
        ),
        (
            "dt_fraction = 0.5",
            "protocol.dt_fraction = 0.5: must be in [0.00001, 0.1]",
        ),
        ("speeds = [1.0]", "unknown field `speeds`"),
    ] {
        let path = scratch(
            "bad-collide.toml",
            &format!("[protocol]\nkind = \"collide\"\n{table}\n"),
        );
        let output = granular().arg("run").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{table} should fail");
        assert!(stderr.contains(expected), "{table}: {stderr}");
    }
    let path = scratch(
        "ledgerless-collide.toml",
        "[protocol]\nkind = \"collide\"\n[output]\nledger = false\n",
    );
    let output = granular().arg("run").arg(&path).output().unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("output.ledger = false"));
}
