//! granular's contact law running inside LAMMPS: the pair styles `rgran/hertz/history` and
//! `rgran/hooke/history` of `granular-core/capi/lammps`, loaded with `plugin load` into the
//! LAMMPS that `granular-core/capi/lammps/setup.sh` builds from Debian's source package
//! (29 Sep 2021 update 2, with GRANULAR, PLUGIN, OPENMP and MPI).
//!
//! All runs start from the state `granular export-lammps` writes: 300 DS1 grains in steady
//! Lees-Edwards shear at I = 0.1 (`fix deform xy erate remap v`), histories cleared.
//!
//! The environment is read from `$GRANULAR_LAMMPS_ENV` or `target/lammps/env` (written by the
//! setup script). Absent, the tests say they were skipped; under `CI=true` they fail, since
//! `.ci/run` runs the setup script first.

use granular_sim::presets::Preset;
use granular_sim::protocol::bench::{export_lammps, steady_state};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub(super) struct Lammps {
    binary: PathBuf,
    library_path: PathBuf,
    pub(super) plugin: PathBuf,
}

impl Lammps {
    /// LAMMPS on `ranks` MPI ranks (alone for one), its libraries found.
    pub(super) fn on(&self, ranks: usize) -> Command {
        let mut command = if ranks > 1 {
            let mut c = Command::new("mpirun");
            c.args(["--allow-run-as-root", "--oversubscribe", "-np"])
                .arg(ranks.to_string())
                .arg(&self.binary);
            c
        } else {
            Command::new(&self.binary)
        };
        command.env("LD_LIBRARY_PATH", &self.library_path);
        command
    }
}

pub(super) fn lammps() -> Option<&'static Lammps> {
    static FOUND: OnceLock<Option<Lammps>> = OnceLock::new();
    FOUND
        .get_or_init(|| {
            let file = std::env::var_os("GRANULAR_LAMMPS_ENV")
                .map(PathBuf::from)
                .unwrap_or_else(|| {
                    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/lammps/env")
                });
            let text = std::fs::read_to_string(&file).unwrap_or_default();
            let value = |key: &str| {
                text.lines()
                    .find_map(|l| l.strip_prefix(key)?.strip_prefix('='))
                    .map(PathBuf::from)
            };
            match (
                value("LAMMPS_BIN"),
                value("LAMMPS_LIBRARY_PATH"),
                value("GRANULAR_LAMMPS_PLUGIN"),
            ) {
                (Some(binary), Some(library_path), Some(plugin))
                    if binary.is_file() && plugin.is_file() =>
                {
                    Some(Lammps {
                        binary,
                        library_path,
                        plugin,
                    })
                }
                _ if std::env::var("CI").is_ok_and(|v| v == "true") => panic!(
                    "LAMMPS plugin environment not found at {} (run \
                     granular-core/capi/lammps/setup.sh): required under CI=true",
                    file.display()
                ),
                _ => {
                    eprintln!(
                        "SKIPPED: LAMMPS plugin environment not found at {} (run \
                         granular-core/capi/lammps/setup.sh to build LAMMPS and the plugin)",
                        file.display()
                    );
                    None
                }
            }
        })
        .as_ref()
}

/// The exported state and the parameters of its `in.lammps` (pair_style arguments, neighbour
/// line, shear rate, dt).
struct State {
    dir: PathBuf,
    pair_arguments: String,
    neighbor: String,
    rate: f64,
    dt: f64,
}

fn state() -> &'static State {
    static STATE: OnceLock<State> = OnceLock::new();
    STATE.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lammps-plugin");
        std::fs::create_dir_all(&dir).unwrap();
        let preset = Preset::named("ds1").unwrap();
        let sim = steady_state(&preset, 300, 1, 0.1).unwrap();
        export_lammps(&sim, &preset, 100, &dir).unwrap();
        let input = std::fs::read_to_string(dir.join("in.lammps")).unwrap();
        let line = |prefix: &str| {
            input
                .lines()
                .find_map(|l| l.strip_prefix(prefix))
                .unwrap()
                .trim()
                .to_string()
        };
        let rate = line("fix shear all deform 1 xy erate ")
            .trim_end_matches("remap v")
            .trim()
            .parse()
            .unwrap();
        State {
            pair_arguments: line("pair_style gran/hertz/history "),
            neighbor: line("neighbor "),
            rate,
            dt: line("timestep ").parse().unwrap(),
            dir,
        }
    })
}

/// An input for `style` (`gran/...` LAMMPS's own, `rgran/...` the plugin's) with `body`
/// appended after the setup.
fn input(lammps: &Lammps, style: &str, arguments: &str, dt: f64, body: &str) -> String {
    let s = state();
    let load = if style.starts_with("rgran") {
        format!("plugin load {}\n", lammps.plugin.display())
    } else {
        String::new()
    };
    format!(
        "units lj\natom_style sphere\nboundary p p p\nnewton off\ncomm_modify vel yes\n\
         read_data data.lammps\n{load}pair_style {style} {arguments}\npair_coeff * *\n\
         neighbor {}\nneigh_modify delay 0 every 1 check yes\nfix integrate all nve/sphere\n\
         variable rate equal {}\nfix shear all deform 1 xy erate ${{rate}} remap v\n\
         timestep {dt}\n{body}",
        s.neighbor, s.rate
    )
}

/// Run LAMMPS on `text` in the state's folder (on `ranks` MPI ranks); returns the log.
fn run(lammps: &Lammps, name: &str, text: &str, ranks: usize) -> String {
    let dir = &state().dir;
    let path = dir.join(format!("in.{name}"));
    std::fs::write(&path, text).unwrap();
    let log = dir.join(format!("log.{name}"));
    let output = lammps
        .on(ranks)
        .current_dir(dir)
        .arg("-in")
        .arg(&path)
        .arg("-log")
        .arg(&log)
        .arg("-screen")
        .arg("none")
        .output()
        .unwrap();
    let log_text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        output.status.success(),
        "LAMMPS failed on {name}: {}\n{}",
        String::from_utf8_lossy(&output.stderr),
        {
            let lines: Vec<&str> = log_text.lines().collect();
            lines[lines.len().saturating_sub(15)..].join("\n")
        }
    );
    log_text
}

/// Thermo rows (step -> values) of the first run in a log.
fn thermo(log: &str) -> BTreeMap<u64, Vec<f64>> {
    let mut rows = BTreeMap::new();
    let mut on = false;
    for line in log.lines() {
        if line.starts_with("Step") {
            on = true;
            continue;
        }
        if on {
            if line.starts_with("Loop") {
                break;
            }
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            rows.insert(v[0] as u64, v[1..].to_vec());
        }
    }
    rows
}

/// Frames of a dump (per-atom or local): step -> key -> columns, keyed by the first `key_columns`.
fn dump(path: &Path, key_columns: usize) -> BTreeMap<u64, BTreeMap<Vec<i64>, Vec<f64>>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut frames = BTreeMap::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if line != "ITEM: TIMESTEP" {
            continue;
        }
        let step: u64 = lines.next().unwrap().trim().parse().unwrap();
        for l in lines.by_ref() {
            if l.starts_with("ITEM: ATOMS") || l.starts_with("ITEM: ENTRIES") {
                break;
            }
        }
        let mut rows = BTreeMap::new();
        while let Some(l) = lines.peek() {
            if l.starts_with("ITEM") {
                break;
            }
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            let key = v[..key_columns].iter().map(|&x| x as i64).collect();
            rows.insert(key, v[key_columns..].to_vec());
            lines.next();
        }
        frames.insert(step, rows);
    }
    frames
}

/// Largest difference of two dumps' frames, relative to the largest value in the frame; the
/// key sets must be equal.
fn largest_relative_difference(
    a: &BTreeMap<u64, BTreeMap<Vec<i64>, Vec<f64>>>,
    b: &BTreeMap<u64, BTreeMap<Vec<i64>, Vec<f64>>>,
) -> Vec<(u64, usize, f64)> {
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    a.iter()
        .map(|(step, rows)| {
            let other = &b[step];
            assert_eq!(
                rows.keys().collect::<Vec<_>>(),
                other.keys().collect::<Vec<_>>(),
                "step {step}: the two runs list different atoms or pairs"
            );
            let scale = rows.values().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
            let worst = rows
                .iter()
                .flat_map(|(k, r)| r.iter().zip(&other[k]).map(|(x, y)| (x - y).abs()))
                .fold(0.0_f64, f64::max);
            (*step, rows.len(), worst / scale)
        })
        .collect()
}

/// Forces and torques, atom by atom and contact by contact (`compute pair/local` through the
/// styles' `single`), of the plugin and of LAMMPS's own style on the same sheared packing, at
/// step 0 (the setup pass, histories empty) and after 50 and 100 steps in which each style
/// built its own histories. Bound 1e-10 of the largest value in each frame (the issue's); the
/// differences measured are rounding (figures in benches/RESULTS.md). `extra` is appended to
/// the plugin's arguments.
fn forces_match(style: &str, arguments: &str, extra: &str) {
    let Some(lammps) = lammps() else { return };
    let s = state();
    let body = |name: &str| {
        format!(
            "compute pl all pair/local dist fx fy fz p1 p2 p3\n\
             compute pp all property/local patom1 patom2\n\
             dump forces all custom 50 forces.{name}.dump id fx fy fz tqx tqy tqz\n\
             dump_modify forces format float %.17g sort id\n\
             dump contacts all local 50 contacts.{name}.dump c_pp[1] c_pp[2] c_pl[2] c_pl[3] \
             c_pl[4] c_pl[5] c_pl[6] c_pl[7]\n\
             dump_modify contacts format float %.17g\nrun 100\n"
        )
    };
    let ours = format!("r{}{}", style.replace('/', "-"), extra.replace(' ', "-"));
    let theirs = style.replace('/', "-");
    run(
        lammps,
        &theirs,
        &input(lammps, style, arguments, s.dt, &body(&theirs)),
        1,
    );
    run(
        lammps,
        &ours,
        &input(
            lammps,
            &format!("r{style}"),
            &format!("{arguments} {extra}"),
            s.dt,
            &body(&ours),
        ),
        1,
    );
    for (what, keys) in [("forces", 1), ("contacts", 2)] {
        let a = dump(&s.dir.join(format!("{what}.{theirs}.dump")), keys);
        let b = dump(&s.dir.join(format!("{what}.{ours}.dump")), keys);
        for (step, count, relative) in largest_relative_difference(&a, &b) {
            eprintln!(
                "{style} {what} step {step}: {count} rows, largest difference {relative:.2e}"
            );
            assert!(count > 100, "too few {what} at step {step}: {count}");
            assert!(
                relative < 1e-10,
                "{style} {what} at step {step}: plugin and LAMMPS differ by {relative:.3e} \
                 of the largest value"
            );
        }
    }
}

#[test]
fn plugin_forces_equal_lammps_hertz_history() {
    if lammps().is_none() {
        return;
    }
    forces_match("gran/hertz/history", &state().pair_arguments.clone(), "");
}

/// `ledger no`: forces only, the contacts in overlap evaluated in SIMD lanes by the C ABI's
/// batch entry; the same bound against LAMMPS's own style.
#[test]
fn plugin_forces_without_the_ledger_equal_lammps_hertz_history() {
    if lammps().is_none() {
        return;
    }
    forces_match(
        "gran/hertz/history",
        &state().pair_arguments.clone(),
        "ledger no",
    );
}

/// Hooke with a spring stiff enough for this packing's overlaps at this dt (kn = 2000, kt =
/// 2/7 kn by NULL, gamma_n = 50, gamma_t = gamma_n / 2 by NULL, mu_p = 0.4).
#[test]
fn plugin_forces_equal_lammps_hooke_history() {
    if lammps().is_none() {
        return;
    }
    forces_match("gran/hooke/history", "2000 NULL 50 NULL 0.4 1", "");
}

/// The same 200 steps on one rank and on two (`mpirun -np 2`, newton off: pairs across ranks
/// are computed on both and their energy halved on each): the ledger totals after
/// reduction across ranks agree to 1e-12 of the net dissipation (the difference is summation
/// order), the trajectory to 1e-12 (measured figures in benches/RESULTS.md).
#[test]
fn ledger_and_trajectory_equal_on_one_and_two_ranks() {
    let Some(lammps) = lammps() else { return };
    let s = state();
    let body = |ranks: usize| {
        format!(
            "compute ledger all pair rgran/hertz/history\n\
             thermo_style custom step c_ledger[1] c_ledger[2] c_ledger[3] c_ledger[4] \
             c_ledger[5] c_ledger[6] c_ledger[7] c_ledger[8]\n\
             thermo_modify format float %.17g norm no\nthermo 10\n\
             dump traj all custom 20 traj.{ranks}.dump id x y z vx vy vz omegax omegay omegaz\n\
             dump_modify traj format float %.17g sort id\nrun 200\n"
        )
    };
    let style = "rgran/hertz/history";
    let one = thermo(&run(
        lammps,
        "ranks1",
        &input(lammps, style, &s.pair_arguments, s.dt, &body(1)),
        1,
    ));
    let two = thermo(&run(
        lammps,
        "ranks2",
        &input(lammps, style, &s.pair_arguments, s.dt, &body(2)),
        2,
    ));
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    let dissipation = one.values().last().unwrap()[6];
    assert!(dissipation > 0.0);
    for (step, a) in &one {
        let b = &two[step];
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        if step % 50 == 0 {
            eprintln!(
                "step {step}: ledger 1 vs 2 ranks {:.2e} of the dissipation",
                worst / dissipation
            );
        }
        assert!(
            worst <= 1e-12 * dissipation,
            "step {step}: ledger on 1 and 2 ranks differs by {worst:.3e} (dissipation {dissipation})"
        );
    }
    let a = dump(&s.dir.join("traj.1.dump"), 1);
    let b = dump(&s.dir.join("traj.2.dump"), 1);
    for (step, rows) in &a {
        let worst = rows
            .iter()
            .flat_map(|(k, r)| r.iter().zip(&b[step][k]).map(|(x, y)| (x - y).abs()))
            .fold(0.0_f64, f64::max);
        if step % 100 == 0 {
            eprintln!("step {step}: trajectory 1 vs 2 ranks {worst:.2e}");
        }
        assert!(
            worst < 1e-12,
            "step {step}: trajectories on 1 and 2 ranks differ by {worst:.3e}"
        );
    }
}

/// The ledger inside LAMMPS closes against the boundary work of `fix deform`:
/// Delta(K' + K_rot + U) + D = int -gammadot (V p_xy + sum_i T_z,i) dt, with K' the peculiar
/// kinetic energy (`compute temp/deform`), U the contacts' stored energy (the plugin's pair
/// energy), D the net dissipation (the plugin's ledger), p_xy the pressure with the peculiar
/// kinetic part. The torque sum turns LAMMPS's virial x F_y into the y F_x the power needs
/// (for spheres (r x F)_z = -(|r| / (R_i + R_j)) (T_i + T_j)_z, so the error is the overlap
/// fraction, 1e-3, of a 0.6% term). LAMMPS's dashpot sees half-step velocities, so the residual
/// is first order in dt (figures in benches/RESULTS.md). Asserted: under 1e-2 at dt and order
/// in [0.8, 1.4].
#[test]
fn ledger_closes_against_fix_deform_work() {
    let Some(lammps) = lammps() else { return };
    let s = state();
    let mut fractions = Vec::new();
    for refinement in [1u32, 2, 4] {
        let dt = s.dt / f64::from(refinement);
        let body = format!(
            "compute peculiar all temp/deform\ncompute stress all pressure peculiar\n\
             compute spin all erotate/sphere\ncompute ledger all pair rgran/hertz/history\n\
             compute tq all property/atom tqz\ncompute torque all reduce sum c_tq\n\
             variable kinetic equal 0.5*(c_peculiar[1]+c_peculiar[2]+c_peculiar[3])\n\
             variable power equal -v_rate*(vol*c_stress[4]+c_torque)\n\
             thermo_style custom step v_kinetic c_spin c_ledger[8] c_ledger[7] v_power\n\
             thermo_modify format float %.17g norm no\nthermo 1\nrun {}\n",
            400 * refinement
        );
        let rows = thermo(&run(
            lammps,
            &format!("closure{refinement}"),
            &input(lammps, "rgran/hertz/history", &s.pair_arguments, dt, &body),
            1,
        ));
        let values: Vec<&Vec<f64>> = rows.values().collect();
        let work: f64 = values
            .windows(2)
            .map(|w| 0.5 * (w[0][4] + w[1][4]) * dt)
            .sum();
        let (first, last) = (values[0], values[values.len() - 1]);
        let energy = |r: &Vec<f64>| r[0] + r[1] + r[2];
        let dissipation = last[3] - first[3];
        let residual = work - (energy(last) - energy(first)) - dissipation;
        let fraction = residual.abs() / dissipation;
        eprintln!(
            "dt/{refinement}: work {work:.6}, dissipation {dissipation:.6}, residual {fraction:.3e} of it"
        );
        fractions.push(fraction);
    }
    assert!(fractions[0] < 1e-2, "residual {:.3e} of D", fractions[0]);
    for pair in fractions.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (0.8..=1.4).contains(&order),
            "closure order {order:.2} (residuals {fractions:?})"
        );
    }
}

/// The two ways a force pass crosses into granular give each contact the same bits: the native
/// entry (one `granular_lammps_compute` a pass, the default) and `entry batch` (contacts
/// gathered into `granular_contacts_evaluate`, forces-only ones in SIMD lanes), booking the
/// ledger and not, over 200 steps of the sheared packing with histories built and released.
/// The native run also dumps `compute stress/atom` every 50 steps, which sends those passes
/// through the batch entry: mixing the two leaves the trajectory unchanged. Asserted: positions,
/// velocities, forces and torques equal to the last bit at every frame, the ledger's channels too
/// (each summed in pair order on both). The pair energy and the virial are tallied differently
/// (LAMMPS's `ev_tally_xyz` adds half a pair twice under newton off, the native entry the pair
/// once): each is bounded by the rounding of one sum over the contacts, about 900 contacts x
/// 1.1e-16, so 1e-13 of its largest value over the run.
#[test]
fn native_and_batch_entries_give_the_same_bits() {
    let Some(lammps) = lammps() else { return };
    let s = state();
    for ledger in ["yes", "no"] {
        let mut runs = Vec::new();
        for entry in ["native", "batch"] {
            let name = format!("entry-{entry}-ledger-{ledger}");
            let per_atom = if entry == "native" {
                "compute sa all stress/atom NULL pair\n\
                 dump sa all custom 50 sa.dump id c_sa[1] c_sa[4]\n"
            } else {
                ""
            };
            let body = format!(
                "compute ledger all pair rgran/hertz/history\n\
                 thermo_style custom step c_ledger[1] c_ledger[2] c_ledger[3] c_ledger[4] \
                 c_ledger[5] c_ledger[6] c_ledger[7] c_ledger[8] pe press pxy\n\
                 thermo_modify format float %.17g norm no\nthermo 10\n{per_atom}\
                 dump traj all custom 50 traj.{name}.dump id x y z vx vy vz fx fy fz \
                 tqx tqy tqz\ndump_modify traj format float %.17g sort id\nrun 200\n"
            );
            let arguments = format!("{} ledger {ledger} entry {entry}", s.pair_arguments);
            let log = run(
                lammps,
                &name,
                &input(lammps, "rgran/hertz/history", &arguments, s.dt, &body),
                1,
            );
            runs.push((
                thermo(&log),
                dump(&s.dir.join(format!("traj.{name}.dump")), 1),
            ));
        }
        let ((thermo_n, traj_n), (thermo_b, traj_b)) = (&runs[0], &runs[1]);
        assert_eq!(traj_n.len(), 5, "frames at steps 0, 50, ..., 200");
        assert_eq!(
            traj_n, traj_b,
            "ledger {ledger}: the entries' trajectories differ"
        );
        assert_eq!(thermo_n.len(), 21);
        for (step, a) in thermo_n {
            assert_eq!(
                a[..8],
                thermo_b[step][..8],
                "ledger {ledger}, step {step}: channels"
            );
        }
        // pe, press, pxy: each against its largest value over the run.
        for column in 8..11 {
            let scale = thermo_n
                .values()
                .fold(0.0_f64, |m, r| m.max(r[column].abs()));
            for (step, a) in thermo_n {
                let (x, y) = (a[column], thermo_b[step][column]);
                assert!(
                    (x - y).abs() <= 1e-13 * scale,
                    "ledger {ledger}, step {step}, column {column}: {x} against {y}"
                );
            }
        }
        if ledger == "yes" {
            let last = thermo_n.values().last().unwrap();
            assert!(last[6] > 0.0, "the run dissipates: {last:?}");
        }
        eprintln!("ledger {ledger}: trajectories and ledgers bit-equal over 200 steps");
    }
}
