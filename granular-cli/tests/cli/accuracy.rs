//! `granular accuracy` writes its tables, its JSON and both Pareto plots.

use std::process::Command;

#[test]
fn accuracy_writes_the_report_and_both_plots() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("accuracy-cli");
    let output = Command::new(env!("CARGO_BIN_EXE_granular"))
        .args([
            "accuracy",
            "--particles",
            "300",
            "--strain",
            "0.05",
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
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.contains("t_c/"), "{table}");
    for file in [
        "accuracy.json",
        "accuracy.md",
        "accuracy_energy.png",
        "accuracy_mu.png",
    ] {
        let bytes = std::fs::metadata(dir.join(file)).unwrap().len();
        assert!(bytes > 100, "{file}: {bytes} bytes");
    }
}
