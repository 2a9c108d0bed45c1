//! `granular fit`: JSON, plot, and error messages.

use crate::granular;

fn scratch(name: &str, contents: &str) -> std::path::PathBuf {
    crate::scratch_in("fit", name, contents)
}

/// Noise-free Eq. 11 data: the fit returns the generating parameters to 1e-8.
#[test]
fn fit_eq11_from_csv_with_json_and_plot() {
    let mut csv = String::from("time,energy\n");
    for i in 0..40 {
        let t = 0.25 * f64::from(i);
        csv += &format!("{t},{}\n", 0.2 + (0.55 - 0.2) * t / (1.5 + t));
    }
    let file = scratch("eq11.csv", &csv);
    let png = file.with_extension("png");
    let output = granular()
        .args(["fit", "eq11"])
        .arg(&file)
        .args(["--y", "energy", "--json", "--plot"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let parameters = &value["fits"][0]["report"]["parameters"];
    for (k, truth) in [0.2, 0.55, 1.5].iter().enumerate() {
        let v = parameters[k]["value"].as_f64().unwrap();
        assert!((v - truth).abs() < 1e-8, "{}: {v}", parameters[k]["name"]);
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn fit_errors_name_the_line_and_column() {
    let file = scratch("bad.csv", "I,mu\n0.1,0.4\n0.2,oops\n0.3,0.5\n");
    let output = granular()
        .args(["fit", "mu-linear"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("line 3, column 'mu': 'oops' is not a number"),
        "{stderr}"
    );
    let output = granular()
        .args(["fit", "mu-linear"])
        .arg(&file)
        .args(["--y", "phi"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("no column 'phi' (columns: I, mu)"));
    let output = granular()
        .args(["fit", "eq12"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("invalid value 'eq12'"));
    let file = scratch("few.csv", "t,f\n1,0.2\n2,0.3\n");
    let output = granular()
        .args(["fit", "eq11"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&output.stderr)
            .contains("2 data points leave no degree of freedom for 3 parameters")
    );
}
