//! `granular collide`: JSON keys and error messages.

use std::process::Command;

fn granular() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granular"))
}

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
