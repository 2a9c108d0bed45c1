//! The native entry (`granular_lammps_compute`) against one call per contact: on a packing held
//! in LAMMPS's layout (owned atoms, then ghosts; a half list; touch flags and histories), every
//! force, torque, history, touch flag and sum bit for bit what a walk of the same list with
//! `evaluate` gives, booked and unbooked, newton on and off, stepped and in a setup pass; and
//! its refusals naming the atom or the pair. The entry runs in its wide build where the CPU has
//! AVX2 and FMA; `the_portable_build_gives_the_same_bits` runs the comparison again in a child
//! process with `GRANULAR_PORTABLE=1`, so that both builds meet the reference (compiled for the
//! baseline in this test binary).

use granular_capi::{
    GRANULAR_HERTZ, GRANULAR_HOOKE, GRANULAR_INVALID_STATE, GRANULAR_NULL_POINTER, GRANULAR_OK,
    GranularAtoms, GranularBody, GranularLaw, GranularNeighbours, GranularSums, HISTORY_DOUBLES,
    evaluate, granular_lammps_compute, granular_last_error, law,
};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// LAMMPS's `NEIGHMASK`, and a special bit set on some neighbours (the entry must mask it off).
const NEIGHMASK: i32 = 0x3FFF_FFFF;
const SPECIAL: i32 = 1 << 30;
const FREEZE: i32 = 1 << 3;

/// A 3 x 3 x 3 lattice of spacing 1 with jitter, radii 0.45..0.52 (overlaps below 0.08, under
/// the law's limit 0.2 x 0.45), the last `ghosts` atoms ghosts; random velocities and spins,
/// one atom frozen or none; a half list of every pair within R_i + R_j + 0.3 with i owned (the
/// lattice's 54 edges);
/// histories half stretched past the Coulomb limit, touch flags random (pairs apart with a held
/// spring release it).
#[derive(Debug, Clone)]
struct Packing {
    nlocal: usize,
    x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    omega: Vec<[f64; 3]>,
    radius: Vec<f64>,
    rmass: Vec<f64>,
    mask: Vec<i32>,
    rows: Vec<ListRow>,
}

/// A row of the half list: the owned atom, its neighbours, their touch flags and histories.
type ListRow = (usize, Vec<i32>, Vec<i32>, Vec<[f64; HISTORY_DOUBLES]>);

/// A spoiled atom: the message the refusal must hold, and the spoiling.
type Spoil = (&'static str, fn(&mut Packing));

fn packing() -> impl Strategy<Value = Packing> {
    let unit = || -1.0..1.0f64;
    let atom = (
        [unit(), unit(), unit()],
        0.45..0.52f64,
        0.5..2.0f64,
        [unit(), unit(), unit()],
        [unit(), unit(), unit()],
    );
    (
        prop::collection::vec(atom, 27),
        0usize..8,
        prop_oneof![Just(None), (0usize..27).prop_map(Some)],
        prop::collection::vec(
            ([unit(), unit(), unit()], 0.0..1.0f64, any::<bool>()),
            27 * 27,
        ),
    )
        .prop_map(|(atoms, ghosts, frozen, springs)| {
            let mut p = Packing {
                nlocal: 27 - ghosts,
                x: vec![],
                v: vec![],
                omega: vec![],
                radius: vec![],
                rmass: vec![],
                mask: vec![1; 27],
                rows: vec![],
            };
            for (k, (jitter, r, m, v, w)) in atoms.into_iter().enumerate() {
                let site = [k % 3, (k / 3) % 3, k / 9].map(|c| c as f64);
                p.x.push(core::array::from_fn(|a| site[a] + 0.02 * jitter[a]));
                p.radius.push(r);
                p.rmass.push(m);
                p.v.push(v);
                p.omega.push(w);
            }
            if let Some(f) = frozen {
                p.mask[f] |= FREEZE;
            }
            for i in 0..p.nlocal {
                let (mut neighbours, mut touch, mut history) = (vec![], vec![], vec![]);
                for j in i + 1..27 {
                    let d: f64 = (0..3).map(|a| (p.x[i][a] - p.x[j][a]).powi(2)).sum();
                    if d.sqrt() < p.radius[i] + p.radius[j] + 0.3 {
                        let (xi, size, touched) = springs[i * 27 + j];
                        let length = if size < 0.5 { 1e-5 } else { 1e-1 };
                        neighbours.push(j as i32 | if j % 4 == 0 { SPECIAL } else { 0 });
                        touch.push(i32::from(touched));
                        history.push([xi[0] * length, xi[1] * length, xi[2] * length, 0.5 + size]);
                    }
                }
                p.rows.push((i, neighbours, touch, history));
            }
            p
        })
}

/// The state after a pass: forces, torques, histories and touch flags.
#[derive(Debug, Clone, PartialEq)]
struct After {
    f: Vec<[u64; 3]>,
    torque: Vec<[u64; 3]>,
    touch: Vec<Vec<i32>>,
    history: Vec<Vec<[u64; HISTORY_DOUBLES]>>,
}

fn bits3(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|a| a.map(f64::to_bits)).collect()
}

/// The pass as the per-contact entry gives it, contact after contact in list order (the rows
/// in `ilist`'s order: [`native`] lists them last first).
fn reference(
    law: &GranularLaw,
    p: &Packing,
    dt: f64,
    newton: bool,
    booked: bool,
    virial: bool,
) -> (After, GranularSums) {
    let n = p.x.len();
    let (mut f, mut torque) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    let mut sums = GranularSums::default();
    let mut rows = p.rows.clone();
    let body = |k: usize| GranularBody {
        position: p.x[k],
        velocity: p.v[k],
        angular_velocity: p.omega[k],
        radius: p.radius[k],
        mass: if p.mask[k] & FREEZE != 0 {
            f64::INFINITY
        } else {
            p.rmass[k]
        },
    };
    for (i, neighbours, touch, history) in rows.iter_mut().rev() {
        let i = *i;
        for ((&entry, touched), slot) in neighbours.iter().zip(touch).zip(history) {
            let j = (entry & NEIGHMASK) as usize;
            let weight = if newton || j < p.nlocal { 1.0 } else { 0.5 };
            let del: [f64; 3] = core::array::from_fn(|a| p.x[i][a] - p.x[j][a]);
            let rsq = del[0] * del[0] + del[1] * del[1] + del[2] * del[2];
            let radsum = p.radius[i] + p.radius[j];
            let was = *touched;
            *touched = i32::from(rsq < radsum * radsum);
            let out = evaluate(law, &body(i), &body(j), dt, slot).unwrap();
            assert_eq!(out.in_contact, *touched, "the two contact tests disagree");
            if out.in_contact == 0 {
                if booked && was != 0 {
                    sums.history_discarded += weight * out.released;
                }
                continue;
            }
            sums.contacts += weight;
            if booked {
                let l = &out.ledger;
                sums.normal_viscous += weight * l.normal_viscous_power * dt;
                sums.tangential_viscous += weight * l.tangential_viscous_power * dt;
                sums.coulomb_sliding += weight * l.coulomb_sliding;
                sums.history_projection += weight * l.history_projection;
                sums.stiffness_change += weight * l.stiffness_change;
                sums.elastic += weight * (l.normal_elastic + l.tangential_elastic);
                sums.sliding += weight * l.sliding_power * dt;
            }
            for a in 0..3 {
                f[i][a] += out.force[a];
                torque[i][a] += out.torque_i[a];
            }
            if newton || j < p.nlocal {
                for a in 0..3 {
                    f[j][a] -= out.force[a];
                    torque[j][a] += out.torque_j[a];
                }
            }
            if virial {
                let fo = out.force;
                let v = [
                    del[0] * fo[0],
                    del[1] * fo[1],
                    del[2] * fo[2],
                    del[0] * fo[1],
                    del[0] * fo[2],
                    del[1] * fo[2],
                ];
                for (t, term) in sums.virial.iter_mut().zip(v) {
                    *t += weight * term;
                }
            }
        }
    }
    let after = After::of(&f, &torque, &rows);
    (after, sums)
}

impl After {
    /// The bits of a pass's forces, torques, touch flags and histories.
    fn of(f: &[[f64; 3]], torque: &[[f64; 3]], rows: &[ListRow]) -> Self {
        After {
            f: bits3(f),
            torque: bits3(torque),
            touch: rows.iter().map(|r| r.2.clone()).collect(),
            history: rows
                .iter()
                .map(|r| r.3.iter().map(|h| h.map(f64::to_bits)).collect())
                .collect(),
        }
    }
}

/// The pass through the C ABI, on copies of the packing's arrays laid out as LAMMPS's.
#[allow(unsafe_code)]
fn native(
    law: &GranularLaw,
    p: &Packing,
    dt: f64,
    newton: bool,
    booked: bool,
    virial: bool,
) -> (i32, String, After, GranularSums) {
    let n = p.x.len();
    let (mut f, mut torque) = (vec![[0.0f64; 3]; n], vec![[0.0f64; 3]; n]);
    let mut rows = p.rows.clone();
    // Owned atoms without neighbours keep empty rows, indexed by atom as LAMMPS's.
    let mut numneigh = vec![0i32; p.nlocal];
    let mut firstneigh = vec![std::ptr::null::<i32>(); p.nlocal];
    let mut firsttouch = vec![std::ptr::null_mut::<i32>(); p.nlocal];
    let mut firstvalue = vec![std::ptr::null_mut::<f64>(); p.nlocal];
    // ilist in reverse: the entry must follow it, not the atom order.
    let ilist: Vec<i32> = rows.iter().rev().map(|r| r.0 as i32).collect();
    for (i, neighbours, touch, history) in &mut rows {
        numneigh[*i] = neighbours.len() as i32;
        firstneigh[*i] = neighbours.as_ptr();
        firsttouch[*i] = touch.as_mut_ptr();
        firstvalue[*i] = history.as_mut_ptr().cast();
    }
    let atoms = GranularAtoms {
        nlocal: p.nlocal as i32,
        nall: n as i32,
        x: p.x.as_ptr().cast(),
        v: p.v.as_ptr().cast(),
        omega: p.omega.as_ptr().cast(),
        radius: p.radius.as_ptr(),
        rmass: p.rmass.as_ptr(),
        mask: p.mask.as_ptr(),
        freeze_bit: FREEZE,
        f: f.as_mut_ptr().cast(),
        torque: torque.as_mut_ptr().cast(),
    };
    let list = GranularNeighbours {
        inum: ilist.len() as i32,
        ilist: ilist.as_ptr(),
        numneigh: numneigh.as_ptr(),
        firstneigh: firstneigh.as_ptr(),
        neighmask: NEIGHMASK,
        firsttouch: firsttouch.as_ptr(),
        firstvalue: firstvalue.as_ptr(),
    };
    let mut sums = GranularSums::default();
    // SAFETY: every array lives for the call and holds the lengths the header states.
    let status = unsafe {
        granular_lammps_compute(
            law,
            &atoms,
            &list,
            dt,
            i32::from(newton),
            i32::from(booked),
            i32::from(virial),
            &mut sums,
        )
    };
    let after = After::of(&f, &torque, &rows);
    (status, last_error(), after, sums)
}

#[allow(unsafe_code)]
fn last_error() -> String {
    let mut buffer = vec![0 as std::ffi::c_char; 512];
    // SAFETY: the buffer holds its length.
    unsafe { granular_last_error(buffer.as_mut_ptr(), buffer.len()) };
    // SAFETY: NUL-terminated by granular_last_error.
    unsafe { std::ffi::CStr::from_ptr(buffer.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn sum_bits(s: &GranularSums) -> Vec<u64> {
    [
        s.normal_viscous,
        s.tangential_viscous,
        s.coulomb_sliding,
        s.history_projection,
        s.history_discarded,
        s.stiffness_change,
        s.elastic,
        s.sliding,
        s.contacts,
    ]
    .iter()
    .chain(&s.virial)
    .map(|v| v.to_bits())
    .collect()
}

fn the_law(normal: i32) -> GranularLaw {
    law(normal, 1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4, true).unwrap()
}

proptest! {
    #![proptest_config(Config {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x1a4),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn the_native_pass_gives_each_contact_what_one_call_gives_it(
        p in packing(),
        normal in prop_oneof![Just(GRANULAR_HOOKE), Just(GRANULAR_HERTZ)],
        dt in prop_oneof![Just(0.0), 1e-5..1e-3f64],
        newton in any::<bool>(),
    ) {
        let law = the_law(normal);
        let contacts: usize = p.rows.iter().map(|r| r.1.len()).sum();
        prop_assert!(contacts > 20, "only {} pairs", contacts);
        for (booked, virial) in [(true, true), (true, false), (false, true), (false, false)] {
            let (want, want_sums) = reference(&law, &p, dt, newton, booked, virial);
            let (status, message, got, sums) = native(&law, &p, dt, newton, booked, virial);
            prop_assert_eq!(status, GRANULAR_OK, "{}", message);
            prop_assert_eq!(&want, &got, "booked {} virial {}", booked, virial);
            prop_assert_eq!(sum_bits(&want_sums), sum_bits(&sums));
        }
    }
}

/// A packing with contacts, for the refusals.
/// The bit-for-bit comparison again in the portable build (the build is chosen once a process,
/// so in a child process of this test binary with `GRANULAR_PORTABLE=1`).
#[test]
fn the_portable_build_gives_the_same_bits() {
    if std::env::var_os("GRANULAR_PORTABLE").is_some() {
        return;
    }
    let output = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "the_native_pass_gives_each_contact_what_one_call_gives_it",
            "--test-threads",
            "1",
        ])
        .env("GRANULAR_PORTABLE", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success() && text.contains("1 passed"),
        "the portable build: {text}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn sample() -> Packing {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut p = packing().new_tree(&mut runner).unwrap().current();
    p.mask = vec![1; p.x.len()];
    p
}

/// A bad atom is refused by its index and value before anything is written.
#[test]
fn a_bad_atom_is_refused_by_index_before_anything_is_written() {
    let law = the_law(GRANULAR_HERTZ);
    let clean = sample();
    let untouched = After {
        f: vec![[0; 3]; clean.x.len()],
        torque: vec![[0; 3]; clean.x.len()],
        touch: clean.rows.iter().map(|r| r.2.clone()).collect(),
        history: clean
            .rows
            .iter()
            .map(|r| r.3.iter().map(|h| h.map(f64::to_bits)).collect())
            .collect(),
    };
    let cases: [Spoil; 4] = [
        ("atom 5 (local index", |p| p.v[5][1] = f64::NAN),
        ("atom 7 (local index", |p| p.x[7][0] = f64::INFINITY),
        ("radius -0.5 must be positive", |p| p.radius[2] = -0.5),
        ("mass 0 must be positive", |p| p.rmass[3] = 0.0),
    ];
    for (expected, spoil) in cases {
        let mut p = clean.clone();
        spoil(&mut p);
        let (status, message, after, sums) = native(&law, &p, 1e-4, true, true, true);
        assert_eq!(status, GRANULAR_INVALID_STATE, "{message}");
        assert!(message.contains(expected), "{message}");
        assert_eq!(after, untouched, "written before the refusal: {message}");
        assert_eq!(sums, GranularSums::default());
    }
    // A frozen atom may have any mass; two frozen atoms in contact are refused by the pair.
    let (i, j) = first_contact(&clean);
    let mut p = clean.clone();
    p.rmass[j] = 0.0;
    p.mask[j] |= FREEZE;
    let (status, message, ..) = native(&law, &p, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_OK, "{message}");
    p.mask[i] |= FREEZE;
    let (status, message, ..) = native(&law, &p, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_INVALID_STATE);
    assert!(
        message.contains(&format!("contact of atoms {i} and {j}"))
            && message.contains("infinite mass"),
        "{message}"
    );
}

/// The first pair of the list in overlap, `(i, j)`.
fn first_contact(p: &Packing) -> (usize, usize) {
    p.rows
        .iter()
        .find_map(|(i, neighbours, ..)| {
            neighbours.iter().find_map(|&j| {
                let j = (j & NEIGHMASK) as usize;
                let d: f64 = (0..3).map(|a| (p.x[*i][a] - p.x[j][a]).powi(2)).sum();
                (d.sqrt() < p.radius[*i] + p.radius[j]).then_some((*i, j))
            })
        })
        .unwrap()
}

/// A contact too deep is refused by its pair; it adds nothing and keeps its history, and every
/// other contact is evaluated as without it.
#[test]
fn a_contact_too_deep_is_refused_by_its_pair_and_the_rest_evaluated() {
    let law = the_law(GRANULAR_HERTZ);
    let mut p = sample();
    // Atoms 0 and 1 (lattice neighbours along x) pushed to an overlap of 0.3.
    p.x[1] = [
        p.x[0][0] + p.radius[0] + p.radius[1] - 0.3,
        p.x[0][1],
        p.x[0][2],
    ];
    let (status, message, after, _) = native(&law, &p, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_INVALID_STATE);
    assert!(message.starts_with("contact of atoms 0 and 1"), "{message}");
    let row = p.rows.iter().position(|r| r.0 == 0).unwrap();
    let k = p.rows[row]
        .1
        .iter()
        .position(|&j| j & NEIGHMASK == 1)
        .unwrap();
    assert_eq!(
        after.history[row][k],
        p.rows[row].3[k].map(f64::to_bits),
        "the refused contact's history changed"
    );
    // Without that pair in the list, the same forces on every atom.
    let mut without = p.clone();
    without.rows[row].1.remove(k);
    without.rows[row].2.remove(k);
    without.rows[row].3.remove(k);
    let (status, message, expected, _) = native(&law, &without, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_OK, "{message}");
    assert_eq!((after.f, after.torque), (expected.f, expected.torque));
}

/// A history out of f64's range shows in the forces after the pass, refused naming the atom.
#[test]
fn a_history_out_of_range_is_refused_by_the_atom_it_reaches() {
    let law = the_law(GRANULAR_HERTZ);
    let mut p = sample();
    let (i, j) = first_contact(&p);
    let row = p.rows.iter().position(|r| r.0 == i).unwrap();
    let k = p.rows[row]
        .1
        .iter()
        .position(|&n| (n & NEIGHMASK) as usize == j)
        .unwrap();
    p.rows[row].3[k][0] = f64::NAN;
    let (status, message, ..) = native(&law, &p, 1e-4, true, false, false);
    assert_eq!(status, GRANULAR_INVALID_STATE);
    assert!(
        message.starts_with(&format!("atom {i} (local index)")),
        "{message}"
    );
}

/// Null arrays and neighbours outside the atoms are refused by name.
#[test]
#[allow(unsafe_code)]
fn null_arrays_and_stray_neighbours_are_refused_by_name() {
    let law = the_law(GRANULAR_HOOKE);
    let mut p = sample();
    let mut sums = GranularSums::default();
    // SAFETY: null pointers only.
    let status = unsafe {
        granular_lammps_compute(
            &law,
            std::ptr::null(),
            std::ptr::null(),
            1e-4,
            1,
            1,
            0,
            &mut sums,
        )
    };
    assert_eq!(status, GRANULAR_NULL_POINTER);
    assert_eq!(last_error(), "atoms is a null pointer");
    let n = p.x.len() as i32;
    p.rows[0].1[0] = n + 3;
    let (status, message, ..) = native(&law, &p, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_INVALID_STATE);
    assert_eq!(
        message,
        format!(
            "neighbour {} of atom {} is not one of the {n} atoms",
            n + 3,
            p.rows[0].0
        )
    );
    // A row listed twice is refused before anything is written.
    let mut p = sample();
    let twice = p.rows[0].clone();
    p.rows.push(twice);
    let (status, message, after, _) = native(&law, &p, 1e-4, true, true, false);
    assert_eq!(status, GRANULAR_INVALID_STATE);
    assert_eq!(
        message,
        format!(
            "ilist names atom {} twice: each owned atom has one row",
            p.rows[0].0
        )
    );
    assert!(after.f.iter().flatten().all(|&b| b == 0), "forces written");
}
