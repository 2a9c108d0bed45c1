//! The C ABI from C: `tests/head_on.c`, compiled with the system C compiler against
//! `include/granular.h` and the static library, collides two DS1 spheres; its restitution
//! coefficient must equal the same loop written in Rust through the same functions (identical
//! arithmetic: to 1e-12), and within 1e-4 of the core's RK4 impact at the same speed (the
//! velocity-Verlet loop at dt = 1e-5 against RK4: a second-order difference).

use granular_capi::{
    GRANULAR_HERTZ, GranularBody, GranularOutcome, HISTORY_DOUBLES, evaluate, law,
};
use std::path::PathBuf;
use std::process::Command;

/// The same loop as head_on.c.
fn rust_restitution(speed: f64) -> f64 {
    let law = law(
        GRANULAR_HERTZ,
        1e5,
        1e5 * 2.0 / 7.0,
        2000.0,
        1000.0,
        0.4,
        true,
    )
    .unwrap();
    let (mass, radius, dt) = (std::f64::consts::PI / 6.0, 0.5, 1e-5);
    let mut a = GranularBody {
        position: [-0.5, 0.0, 0.0],
        velocity: [0.5 * speed, 0.0, 0.0],
        angular_velocity: [0.0; 3],
        radius,
        mass,
    };
    let mut b = GranularBody {
        position: [0.5, 0.0, 0.0],
        velocity: [-0.5 * speed, 0.0, 0.0],
        ..a
    };
    let mut history = [0.0; HISTORY_DOUBLES];
    let (mut force, mut touched) = (0.0, false);
    for _ in 0..10_000_000 {
        a.velocity[0] += 0.5 * dt * force / mass;
        b.velocity[0] -= 0.5 * dt * force / mass;
        a.position[0] += dt * a.velocity[0];
        b.position[0] += dt * b.velocity[0];
        let out: GranularOutcome = evaluate(&law, &a, &b, dt, &mut history).unwrap();
        force = out.force[0];
        a.velocity[0] += 0.5 * dt * force / mass;
        b.velocity[0] -= 0.5 * dt * force / mass;
        touched |= out.in_contact == 1;
        if touched && out.in_contact == 0 {
            break;
        }
    }
    (b.velocity[0] - a.velocity[0]) / speed
}

#[test]
fn c_program_collides_like_rust() {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // The static library is built beside the test binary (in deps/) or one folder up.
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    let profile_dir = deps.parent().unwrap().to_path_buf();
    let library = [&deps, &profile_dir]
        .iter()
        .map(|d| d.join("libgranular_capi.a"))
        .find(|p| p.exists())
        .expect("libgranular_capi.a built with the tests");
    let program = profile_dir.join("granular_head_on");
    let status = Command::new("cc")
        .arg(manifest.join("tests/head_on.c"))
        .arg("-I")
        .arg(manifest.join("include"))
        .arg(&library)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&program)
        .status()
        .expect("a C compiler `cc`");
    assert!(status.success(), "the C program did not compile");
    let output = Command::new(&program).arg("0.1").output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    println!("{stdout}");
    let value = |key: &str| -> f64 {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let c = value("restitution");
    let rust = rust_restitution(0.1);
    assert!((c - rust).abs() < 1e-12, "C {c} against Rust {rust}");
    assert_eq!(value("slots") as usize, HISTORY_DOUBLES);
    assert!(
        stdout.contains("error Kn = -1 must be finite and greater than 0"),
        "{stdout}"
    );
    assert!(stdout.contains("error position"), "{stdout}");
    assert!(stdout.contains("batch agrees"), "{stdout}");
    // The core's RK4 reference at the same speed.
    let reference = granular_core::LammpsParameters::new(1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4)
        .unwrap()
        .hertz_history()
        .unwrap()
        .with_attraction(granular_core::Attraction::Clamp);
    let impact = granular_core::restitution::normal_impact(
        &reference,
        std::f64::consts::PI / 12.0,
        0.25,
        0.1,
    )
    .unwrap();
    println!("C {c}, Rust {rust}, RK4 {}", impact.restitution);
    assert!((c - impact.restitution).abs() < 1e-4);
    // The ledger's dissipation is the kinetic energy lost, (1/2) m_eff v^2 (1 - e^2), to the
    // integrator's error (measured 7.7827e-4 against the same).
    let lost = 0.5 * std::f64::consts::PI / 12.0 * 0.01 * (1.0 - c * c);
    let dissipated = value("dissipated");
    assert!(
        (dissipated / lost - 1.0).abs() < 1e-3,
        "{dissipated} against {lost}"
    );
}
