//! The batch entry (`granular_contacts_evaluate`, `evaluate_many`) against one call per
//! contact: every contact's outcome and history bit for bit what `evaluate` gives it alone
//! (booked), or its forces, torques and history bit for bit with a zero ledger (unbooked: the
//! lane kernel); refusals naming the contact, before anything is written where the input is
//! bad.

use granular_capi::{
    GRANULAR_HERTZ, GRANULAR_HOOKE, GRANULAR_INVALID_STATE, GRANULAR_NULL_POINTER, GRANULAR_OK,
    GranularBody, GranularLaw, GranularOutcome, HISTORY_DOUBLES, Ledger, evaluate, evaluate_many,
    granular_contacts_evaluate, granular_last_error, law,
};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// A contact of a batch: in overlap (half stuck, half sliding, by the size of the held
/// spring), just apart with a spring held (a contact that opened), or far apart.
fn contact() -> impl Strategy<Value = (GranularBody, GranularBody, [f64; HISTORY_DOUBLES])> {
    let unit = || -1.0..1.0f64;
    (
        [unit(), unit(), unit()],
        (0.3..0.7f64, 0.3..0.7f64),
        (
            0.5..10.0f64,
            prop_oneof![4 => 0.5..10.0f64, 1 => Just(f64::INFINITY)],
        ),
        0usize..3,
        1e-4..3e-2f64,
        [[unit(), unit(), unit()], [unit(), unit(), unit()]],
        [[unit(), unit(), unit()], [unit(), unit(), unit()]],
        prop_oneof![1e-6..1e-4f64, 1e-3..1e-1f64],
        [unit(), unit(), unit()],
    )
        .prop_map(
            |(direction, (ri, rj), (mi, mj), kind, depth, [vi, vj], [wi, wj], spring, xi)| {
                let length = direction
                    .iter()
                    .map(|d| d * d)
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-3);
                let reach = ri + rj;
                let distance = match kind {
                    0 => reach * (1.0 - depth),
                    1 => reach * (1.0 + depth),
                    _ => 3.0 * reach,
                };
                let j = GranularBody {
                    position: [0.1, -0.2, 0.3],
                    velocity: vj,
                    angular_velocity: wj,
                    radius: rj,
                    mass: mj,
                };
                let i = GranularBody {
                    position: core::array::from_fn(|a| {
                        j.position[a] + direction[a] / length * distance
                    }),
                    velocity: vi,
                    angular_velocity: wi,
                    radius: ri,
                    mass: mi,
                };
                let history = [
                    xi[0] * spring,
                    xi[1] * spring,
                    xi[2] * spring,
                    1.0 + xi[0].abs(),
                ];
                (i, j, history)
            },
        )
}

fn bits(out: &GranularOutcome) -> Vec<u64> {
    let l = &out.ledger;
    out.force
        .iter()
        .chain(&out.torque_i)
        .chain(&out.torque_j)
        .chain(&[
            out.normal_force,
            l.normal_elastic,
            l.tangential_elastic,
            l.normal_viscous_power,
            l.tangential_viscous_power,
            l.coulomb_sliding,
            l.stiffness_change,
            l.history_projection,
            l.sliding_power,
            out.released,
            f64::from(out.in_contact),
        ])
        .map(|v| v.to_bits())
        .collect()
}

fn history_bits(h: &[f64; HISTORY_DOUBLES]) -> [u64; HISTORY_DOUBLES] {
    h.map(f64::to_bits)
}

fn the_law(normal: i32) -> GranularLaw {
    law(normal, 1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4, true).unwrap()
}

proptest! {
    #![proptest_config(Config {
        cases: 400,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0xba7c),
        failure_persistence: None,
        ..Config::default()
    })]

    /// Batches of 0 to 40 contacts of both laws, stepped (dt > 0) and in a setup pass (dt =
    /// 0), booked and unbooked.
    #[test]
    fn a_batch_gives_each_contact_what_one_call_gives_it(
        contacts in prop::collection::vec(contact(), 0..40),
        normal in prop_oneof![Just(GRANULAR_HOOKE), Just(GRANULAR_HERTZ)],
        dt in prop_oneof![Just(0.0), 1e-5..1e-3f64],
    ) {
        let law = the_law(normal);
        let i: Vec<_> = contacts.iter().map(|c| c.0).collect();
        let j: Vec<_> = contacts.iter().map(|c| c.1).collect();
        let start: Vec<_> = contacts.iter().map(|c| c.2).collect();
        let alone: Vec<_> = contacts
            .iter()
            .map(|(i, j, h)| {
                let mut h = *h;
                let out = evaluate(&law, i, j, dt, &mut h).unwrap();
                (out, h)
            })
            .collect();
        for ledger in [Ledger::Booked, Ledger::Unbooked] {
            let mut histories = start.clone();
            let mut out = vec![GranularOutcome::default(); contacts.len()];
            evaluate_many(&law, &i, &j, dt, &mut histories, &mut out, ledger).unwrap();
            for (k, ((one, h), (many, hm))) in alone.iter().zip(out.iter().zip(&histories)).enumerate() {
                prop_assert_eq!(history_bits(h), history_bits(hm), "history of contact {}", k);
                let expected = match ledger {
                    Ledger::Booked => *one,
                    Ledger::Unbooked => GranularOutcome {
                        ledger: Default::default(),
                        released: 0.0,
                        ..*one
                    },
                };
                prop_assert_eq!(bits(&expected), bits(many), "contact {} {:?}", k, ledger);
            }
        }
    }
}

fn pair(distance: f64) -> (GranularBody, GranularBody) {
    let i = GranularBody {
        position: [distance, 0.0, 0.0],
        velocity: [-0.1, 0.02, 0.0],
        angular_velocity: [0.0, 0.0, 0.3],
        radius: 0.5,
        mass: 0.5,
    };
    let j = GranularBody {
        position: [0.0; 3],
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
        ..i
    };
    (i, j)
}

/// A bad body, history or dt anywhere in a batch is refused before anything is evaluated: the
/// message names the contact, nothing is written.
#[test]
fn bad_input_is_refused_before_anything_is_written() {
    let law = the_law(GRANULAR_HERTZ);
    let (a, b) = pair(0.99);
    let mut i = vec![a; 6];
    let j = vec![b; 6];
    let held = [1e-4, 2e-4, 0.0, 1.0];
    let sentinel = GranularOutcome {
        normal_force: 42.0,
        ..Default::default()
    };
    i[3].velocity[1] = f64::NAN;
    let mut histories = vec![held; 6];
    let mut out = vec![sentinel; 6];
    let (code, message) = evaluate_many(
        &law,
        &i,
        &j,
        1e-4,
        &mut histories,
        &mut out,
        Ledger::Unbooked,
    )
    .unwrap_err();
    assert_eq!(code, GRANULAR_INVALID_STATE);
    assert!(
        message.starts_with("contact 3: velocity of body i"),
        "{message}"
    );
    assert!(histories.iter().all(|h| *h == held) && out.iter().all(|o| *o == sentinel));
    i[3] = a;
    histories[5][3] = f64::INFINITY;
    let (_, message) =
        evaluate_many(&law, &i, &j, 1e-4, &mut histories, &mut out, Ledger::Booked).unwrap_err();
    assert!(message.starts_with("contact 5: history"), "{message}");
    assert!(out.iter().all(|o| *o == sentinel));
    histories[5] = held;
    for dt in [-1e-4, f64::NAN, f64::INFINITY] {
        let (_, message) =
            evaluate_many(&law, &i, &j, dt, &mut histories, &mut out, Ledger::Booked).unwrap_err();
        assert!(
            message.starts_with(&format!("dt = {dt} must be positive")),
            "{message}"
        );
    }
    let (_, message) = evaluate_many(
        &law,
        &i,
        &j[..5],
        1e-4,
        &mut histories,
        &mut out,
        Ledger::Booked,
    )
    .unwrap_err();
    assert!(message.contains("one length for all"), "{message}");
    assert!(histories.iter().all(|h| *h == held) && out.iter().all(|o| *o == sentinel));
}

/// A contact refused in its evaluation (coincident centres, in lanes and alone) keeps its
/// history and gets a zero outcome; the others are evaluated as alone; the error is the first
/// refused contact's.
#[test]
fn a_contact_refused_in_evaluation_leaves_the_others_evaluated() {
    let law = the_law(GRANULAR_HERTZ);
    for ledger in [Ledger::Booked, Ledger::Unbooked] {
        let (a, b) = pair(0.99);
        let (c, d) = pair(0.0);
        let i = [a, c, a, a, c];
        let j = [b, d, b, b, d];
        let held = [1e-4, 2e-4, 0.0, 1.0];
        let mut histories = [held; 5];
        let mut out = [GranularOutcome::default(); 5];
        let (code, message) =
            evaluate_many(&law, &i, &j, 1e-4, &mut histories, &mut out, ledger).unwrap_err();
        assert_eq!(code, GRANULAR_INVALID_STATE);
        assert!(message.starts_with("contact 1: "), "{message}");
        let mut alone = held;
        let expected = evaluate(&law, &a, &b, 1e-4, &mut alone).unwrap();
        for k in [0, 2, 3] {
            assert_eq!(out[k].force, expected.force, "{ledger:?} contact {k}");
            assert_eq!(histories[k], alone);
        }
        for k in [1, 4] {
            assert_eq!(histories[k], held);
            assert_eq!(out[k], GranularOutcome::default());
        }
    }
}

/// Through the C entry point: null pointers refused by name, n = 0 reads nothing, a batch of
/// the same contact in every slot gives each slot the single call's outcome.
#[test]
#[allow(unsafe_code)]
fn the_c_entry_point_checks_its_pointers() {
    let law = Box::new(the_law(GRANULAR_HOOKE));
    let (a, b) = pair(0.99);
    let message = || {
        let mut buffer = [0 as std::ffi::c_char; 256];
        // SAFETY: a writable buffer of its length.
        unsafe { granular_last_error(buffer.as_mut_ptr(), buffer.len()) };
        // SAFETY: NUL-terminated by granular_last_error.
        unsafe { std::ffi::CStr::from_ptr(buffer.as_ptr()) }
            .to_string_lossy()
            .into_owned()
    };
    let null = std::ptr::null();
    // SAFETY: n = 0 reads no array.
    let status = unsafe {
        granular_contacts_evaluate(
            &*law,
            0,
            null,
            null,
            1e-4,
            std::ptr::null(),
            1,
            std::ptr::null_mut(),
        )
    };
    assert_eq!(status, GRANULAR_OK);
    let mut slots = [[1e-4, 0.0, 0.0, 1.0]; 3];
    let mut pointers: Vec<*mut f64> = slots.iter_mut().map(|s| s.as_mut_ptr()).collect();
    let (i, j) = ([a; 3], [b; 3]);
    let mut out = [GranularOutcome::default(); 3];
    // SAFETY: three bodies, pointers to three distinct slots and three outcomes.
    let status = unsafe {
        granular_contacts_evaluate(
            &*law,
            3,
            i.as_ptr(),
            null,
            1e-4,
            pointers.as_ptr(),
            1,
            out.as_mut_ptr(),
        )
    };
    assert_eq!(status, GRANULAR_NULL_POINTER);
    assert_eq!(message(), "bodies j is a null pointer");
    pointers[2] = std::ptr::null_mut();
    // SAFETY: as above, the third history pointer null (refused).
    let status = unsafe {
        granular_contacts_evaluate(
            &*law,
            3,
            i.as_ptr(),
            j.as_ptr(),
            1e-4,
            pointers.as_ptr(),
            1,
            out.as_mut_ptr(),
        )
    };
    assert_eq!(status, GRANULAR_NULL_POINTER);
    assert_eq!(message(), "history of contact 2 is a null pointer");
    pointers[2] = slots[2].as_mut_ptr();
    for book in [1, 0] {
        let mut alone = slots[0];
        let expected = evaluate(&law, &a, &b, 1e-4, &mut alone).unwrap();
        // SAFETY: as above, every pointer valid.
        let status = unsafe {
            granular_contacts_evaluate(
                &*law,
                3,
                i.as_ptr(),
                j.as_ptr(),
                1e-4,
                pointers.as_ptr(),
                book,
                out.as_mut_ptr(),
            )
        };
        assert_eq!(status, GRANULAR_OK, "{}", message());
        for (k, o) in out.iter().enumerate() {
            assert_eq!(o.force, expected.force, "slot {k}");
            assert_eq!(
                o.ledger.normal_elastic == expected.ledger.normal_elastic,
                book == 1
            );
        }
        assert!(slots.iter().all(|s| *s == alone));
        slots = [[1e-4, 0.0, 0.0, 1.0]; 3];
    }
}
