//! `granular transient --scene`: a scene's grains, material and transient, the flags over them;
//! the same run as `granular run` of that scene.

use std::path::{Path, PathBuf};
use std::process::Command;

fn granular(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_granular"))
        .args(args)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("granular-transient-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn succeeded(output: &std::process::Output) {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn transient_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("transient.json")).unwrap()).unwrap()
}

/// DS1's grains with mu_p 0.6, 200 grains, a short transient from I = 0.1 to 0.5.
const SCENE: &str = r#"
particles = 200

[material]
kn = 1e5
gamma_n = 2000
gamma_t = 1000
mu_p = 0.6
density = 1

[protocol]
kind = "transient"
from = 0.1
to = 0.5
preshear_strain = 0.5
strain = 0.5
windows = 8
"#;

/// The scene's transient runs from `transient --scene` as from `run` (the same windows to the
/// bit); a flag overrides its key (`--to 0.4`), and the folder's scene.toml and transient.json
/// say so; a scene without the ledger is refused naming the key.
#[test]
fn a_transient_runs_from_its_scene_with_the_flags_over_it() {
    let dir = scratch("scene");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let scene = scene.to_str().unwrap();
    let (by_run, by_transient, lower) = (dir.join("run"), dir.join("transient"), dir.join("lower"));
    succeeded(&granular(&[
        "run",
        scene,
        "--out",
        by_run.to_str().unwrap(),
    ]));
    succeeded(&granular(&[
        "transient",
        "--scene",
        scene,
        "--out",
        by_transient.to_str().unwrap(),
    ]));
    let (a, b) = (transient_json(&by_run), transient_json(&by_transient));
    assert_eq!(a["windows"], b["windows"]);
    assert_eq!(a["scene"], b["scene"]);
    assert_eq!(b["run"]["windows"], 8);
    succeeded(&granular(&[
        "transient",
        "--scene",
        scene,
        "--to",
        "0.4",
        "--out",
        lower.to_str().unwrap(),
    ]));
    let c = transient_json(&lower);
    assert_eq!(c["run"]["to"], 0.4);
    assert_eq!(c["run"]["from"], 0.1);
    assert_ne!(c["scene"], a["scene"]);
    let resolved = std::fs::read_to_string(lower.join("scene.toml")).unwrap();
    assert!(resolved.contains("to = 0.4"), "{resolved}");
    assert!(resolved.contains("mu_p = 0.6"), "{resolved}");
    // A shear scene without the ledger: its grains would do, its output cannot.
    let no_ledger = dir.join("no-ledger.toml");
    std::fs::write(&no_ledger, "particles = 200\n\n[output]\nledger = false\n").unwrap();
    let refused = granular(&[
        "transient",
        "--scene",
        no_ledger.to_str().unwrap(),
        "--out",
        dir.join("refused").to_str().unwrap(),
    ]);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("output.ledger = false"), "{stderr}");
    assert!(!dir.join("refused").join("scene.toml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
