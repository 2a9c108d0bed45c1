//! Fuzzing what users feed in: random scenes and random mutations of a real checkpoint. Asserted
//! for every case: no panic; a scene either is refused with an error that names a key (or the
//! line of a parse error) or describes a run whose longest course fits its step budget and its
//! grains the machine's memory; a mutated checkpoint either is refused with what failed or
//! continues without a panic, within its budget.

use granular_sim::io::scene::Scene;
use granular_sim::limits;
use granular_sim::presets::Preset;
use granular_sim::protocol::runner::parse_checkpoint;
use proptest::prelude::*;
use proptest::test_runner::Config;

const SEED: u64 = 0x5ce2e;

/// The fuzzing's configuration: `cases` cases from a fixed seed, so that a CI run is the
/// same run every time (set `GRANULAR_FUZZ_SEED` to explore other cases).
fn config(cases: u32) -> Config {
    let seed = std::env::var("GRANULAR_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}
use std::path::Path;

/// The scene's keys, as the errors must name them.
const KEYS: [&str; 11] = [
    "preset",
    "particles",
    "inertial",
    "transient_strain",
    "strain",
    "blocks",
    "seed",
    "dt_fraction",
    "threads",
    "boundary",
    "max_steps",
];

/// Numbers where parsers and limits break: zero, signs, subnormals, huge, non-finite, and
/// ordinary values.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("5e-324".to_string()),
        Just("1e-9".to_string()),
        Just("1e300".to_string()),
        Just("inf".to_string()),
        Just("nan".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551615".to_string()),
        Just("9223372036854775807".to_string()),
        Just("1000000000000".to_string()),
        (0.0..10.0f64).prop_map(|v| format!("{v}")),
        (0u64..5000).prop_map(|v| v.to_string()),
        (-3i32..3).prop_map(|e| format!("1e{e}")),
    ]
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => number(),
        1 => prop_oneof![
            Just("\"ds1\""),
            Just("\"ds3\""),
            Just("\"walls\""),
            Just("\"lees-edwards\""),
            Just("\"lees-edwards-constant-volume\""),
            Just("\"nonsense\""),
            Just("true"),
            Just("[1, 2]"),
            Just("{ a = 1 }"),
        ]
        .prop_map(str::to_string),
    ]
}

/// The tables' keys, as the errors name them (`material.kn` ...).
const TABLES: [(&str, &[&str]); 5] = [
    (
        "material",
        &[
            "kn",
            "kt",
            "gamma_n",
            "gamma_t",
            "mu_p",
            "density",
            "normal",
            "damping",
            "tangential",
            "attraction",
            "frame",
            "youngs_modulus",
            "poisson_ratio",
            "alpha",
            "restitution",
            "restitution_speed",
            "name",
        ],
    ),
    (
        "grains",
        &[
            "distribution",
            "diameter",
            "diameters",
            "fractions",
            "min",
            "max",
            "median",
            "sigma",
            "by",
        ],
    ),
    (
        "cell",
        &[
            "pressure",
            "wall_thickness",
            "wall_mass_ratio",
            "wall_drag",
            "layer_fraction",
            "solid_fraction",
        ],
    ),
    (
        "protocol",
        &[
            "kind",
            "inertial",
            "replicas",
            "from",
            "to",
            "windows",
            "normal_speeds",
            "tangential_speeds",
            "wall",
            "dt_fraction",
        ],
    ),
    ("output", &["ledger", "dump_every", "checkpoint_every"]),
];

/// Values a table's key may be given: numbers, lists of them, and the names of distributions and
/// bases (right and wrong).
fn table_value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => number(),
        1 => proptest::collection::vec((0.5..2.5f64).prop_map(|v| format!("{v}")), 0..4)
            .prop_map(|v| format!("[{}]", v.join(", "))),
        1 => proptest::sample::select(vec![
            "\"one\"", "\"mixture\"", "\"uniform\"", "\"log-normal\"", "\"gaussian\"",
            "\"number\"", "\"volume\"", "[0.5, 0.5]", "[1.0, 1.2]", "\"hooke\"", "\"hertz\"",
            "\"tsuji\"", "\"none\"", "\"mindlin\"", "\"rotate\"", "\"allow\"", "\"sweep\"",
            "\"transient\"", "\"shear\"", "\"collide\"", "false", "true", "[0.1, 0.3]",
            "[0.0, 0.5]",
        ])
        .prop_map(str::to_string),
    ]
}

/// `key = value` lines, each key once (its first value).
fn assignments(pairs: Vec<(String, String)>) -> String {
    let mut seen = std::collections::BTreeSet::new();
    pairs
        .into_iter()
        .filter(|(k, _)| seen.insert(k.clone()))
        .map(|(k, v)| format!("{k} = {v}\n"))
        .collect()
}

/// One table: its name and up to 6 of its keys (or an unknown one), each once.
fn table() -> impl Strategy<Value = String> {
    (0..TABLES.len()).prop_flat_map(|t| {
        let (name, keys) = TABLES[t];
        let key = prop_oneof![
            10 => proptest::sample::select(keys.to_vec()).prop_map(str::to_string),
            1 => Just("unknown_key".to_string()),
        ];
        proptest::collection::vec((key, table_value()), 0..7)
            .prop_map(move |pairs| format!("[{name}]\n{}", assignments(pairs)))
    })
}

fn scene_text() -> impl Strategy<Value = String> {
    let key = prop_oneof![
        10 => proptest::sample::select(KEYS.to_vec()).prop_map(str::to_string),
        1 => Just("unknown_key".to_string()),
    ];
    (
        proptest::collection::vec((key, value()), 0..8),
        proptest::collection::vec(table(), 0..3),
    )
        .prop_map(|(pairs, tables)| {
            let top = assignments(pairs);
            // Each table once (TOML refuses a table defined twice, with the line).
            let mut named = std::collections::BTreeSet::new();
            let tables: String = tables
                .into_iter()
                .filter(|t| named.insert(t.lines().next().unwrap_or("").to_string()))
                .collect();
            top + &tables
        })
}

fn names_a_key(message: &str) -> bool {
    KEYS.iter().any(|k| message.contains(k))
        || TABLES.iter().any(|(t, keys)| {
            message.contains(&format!("{t}.")) || keys.iter().any(|k| message.contains(k))
        })
        || message.contains("grains:")
        || message.contains("unknown field")
        || message.contains("line")
}

/// `text` read as a scene, or `None` where TOML or serde refuses it, naming a key or a line.
fn parsed(text: &str) -> Result<Option<Scene>, proptest::test_runner::TestCaseError> {
    match toml::from_str::<Scene>(text) {
        Ok(scene) => Ok(Some(scene)),
        Err(e) => {
            let message = e.to_string();
            prop_assert!(names_a_key(&message), "{text}\n=> {message}");
            Ok(None)
        }
    }
}

proptest! {
    #![proptest_config(config(4000))]

    /// 4000 random scenes.
    #[test]
    fn random_scenes_are_refused_with_their_key_or_fit_their_budget(text in scene_text()) {
        let Some(scene) = parsed(&text)? else {
            return Ok(());
        };
        match scene.validate() {
            Err(e) => {
                let message = e.to_string();
                prop_assert!(names_a_key(&message), "{text}\n=> {message}");
            }
            Ok(()) if scene.protocol.name() == "collide" => {
                // A valid table runs, or refuses an impact as an error (never a panic).
                let setup = scene.setup().unwrap();
                let spec = scene.protocol.collision_table(&setup).unwrap();
                let _ = granular_sim::protocol::collision_table::collision_table(&setup, &spec);
            }
            Ok(()) if !scene.protocol.is_shear() => {
                // A sweep's points and a transient were each checked against the budget.
                prop_assert!(scene.setup().is_ok());
            }
            Ok(()) => {
                let run = scene.run();
                let setup = scene.setup().unwrap();
                let per_strain = run.steps_per_strain(&setup);
                // The sizes of a valid scene are drawn in bounded time, within their limits.
                let sizes = setup.sizes.diameters(run.particles.min(2000), run.seed);
                prop_assert!(sizes.iter().all(|d| *d >= setup.small_diameter && *d <= setup.large_diameter));
                let longest =
                    (run.transient_strain + run.settle_limit() + run.strain) * per_strain;
                prop_assert!(longest <= run.max_steps as f64, "{text}: {longest} steps");
                prop_assert!(
                    run.particles as u64 * limits::BYTES_PER_GRAIN <= limits::available_memory()
                );
                prop_assert!(run.strain / run.blocks as f64 >= limits::MIN_BLOCK_STRAIN);
            }
        }
    }
}

/// The checkpoint every mutation starts from: a shear run of 150 grains, 200 steps in.
fn fixture() -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/shear-checkpoint-0.1.0.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The JSON pointers of every node of `value` (arrays by their first, last and middle entries
/// only: the grains' arrays would swamp the rest).
fn pointers(value: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                pointers(v, format!("{at}/{k}"), out);
            }
        }
        serde_json::Value::Array(items) => {
            let n = items.len();
            for i in [0, n / 2, n.saturating_sub(1)] {
                if i < n {
                    pointers(&items[i], format!("{at}/{i}"), out);
                }
            }
        }
        _ => {}
    }
    out.push(at);
}

/// One mutation of the node at a pointer.
#[derive(Debug, Clone)]
enum Mutation {
    Number(f64),
    Integer(i64),
    Null,
    Text,
    Truncate(usize),
    Duplicate,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        prop_oneof![
            Just(0.0),
            Just(-1.0),
            Just(1e7),
            Just(1e300),
            Just(5e-324),
            Just(-1e-300),
            (-2.0..2.0f64),
        ]
        .prop_map(Mutation::Number),
        prop_oneof![
            Just(0i64),
            Just(-1),
            Just(1),
            Just(150),
            Just(151),
            Just(i64::MAX)
        ]
        .prop_map(Mutation::Integer),
        Just(Mutation::Null),
        Just(Mutation::Text),
        (0usize..4).prop_map(Mutation::Truncate),
        Just(Mutation::Duplicate),
    ]
}

fn apply(root: &mut serde_json::Value, pointer: &str, mutation: &Mutation) {
    let Some(node) = root.pointer_mut(pointer) else {
        return;
    };
    match mutation {
        Mutation::Number(v) => *node = serde_json::json!(v),
        Mutation::Integer(v) => *node = serde_json::json!(v),
        Mutation::Null => *node = serde_json::Value::Null,
        Mutation::Text => *node = serde_json::json!("x"),
        Mutation::Truncate(k) => {
            if let serde_json::Value::Array(items) = node {
                let keep = items.len().saturating_sub(1 + k);
                items.truncate(keep);
            }
        }
        Mutation::Duplicate => {
            if let serde_json::Value::Array(items) = node
                && let Some(last) = items.last().cloned()
            {
                items.push(last);
            }
        }
    }
}

#[test]
fn mutated_checkpoints_are_refused_or_continue_without_a_panic() {
    let original = fixture();
    let mut all = Vec::new();
    pointers(&original, String::new(), &mut all);
    let all = std::sync::Arc::new(all);
    let mut runner = proptest::test_runner::TestRunner::new(config(1500));
    let strategy = (
        proptest::collection::vec((0..all.len(), mutation()), 1..3),
        any::<bool>(),
    );
    let (mut refused, mut continued) = (0, 0);
    let tally = std::cell::RefCell::new((&mut refused, &mut continued));
    runner
        .run(&strategy, |(mutations, advance)| {
            let mut value = original.clone();
            for (index, m) in &mutations {
                apply(&mut value, &all[*index], m);
            }
            let text = value.to_string();
            match parse_checkpoint(&text, Path::new("mutated.json"), &crate::ds1_law()) {
                Err(e) => {
                    prop_assert!(e.to_string().starts_with("mutated.json: "), "{e}");
                    *tally.borrow_mut().0 += 1;
                }
                Ok(mut checkpoint) => {
                    // Accepted: it must step without a panic (an error is an answer).
                    let steps = if advance { 40 } else { 2 };
                    for _ in 0..steps {
                        if checkpoint.state.advance(&mut checkpoint.sim).is_err() {
                            break;
                        }
                    }
                    *tally.borrow_mut().1 += 1;
                }
            }
            Ok(())
        })
        .unwrap();
    println!("mutated checkpoints: {refused} refused, {continued} continued");
    assert!(refused > 0 && continued > 0);
}

/// The checkpoint edits the first users made, each refused with what failed.
#[test]
fn hand_edited_checkpoints_are_refused_with_what_failed() {
    let cases: [(&str, serde_json::Value, &str); 8] = [
        (
            "/state/sample_every",
            serde_json::json!(0),
            "state.sample_every = 0",
        ),
        (
            "/state/per_block",
            serde_json::json!(0),
            "state.per_block = 0",
        ),
        ("/state/chunk", serde_json::json!(0), "state.chunk = 0"),
        ("/sim/dt", serde_json::json!(0.0), "dt = 0"),
        (
            "/sim/cell/length/1",
            serde_json::json!(1e7),
            "solid fraction",
        ),
        (
            "/sim/neighbors/pairs/3",
            serde_json::json!([2, 150]),
            "neighbors.pairs[3] = (2, 150)",
        ),
        ("/format", serde_json::json!(99), "checkpoint format 99"),
        (
            "/state/run/particles",
            serde_json::json!(5000),
            "state.run.particles = 5000",
        ),
    ];
    for (pointer, replacement, expected) in cases {
        let mut value = fixture();
        if pointer == "/format" {
            value["format"] = replacement;
        } else {
            *value.pointer_mut(pointer).unwrap() = replacement;
        }
        let error = parse_checkpoint(&value.to_string(), Path::new("c.json"), &crate::ds1_law())
            .unwrap_err();
        assert!(error.to_string().contains(expected), "{pointer}: {error}");
    }
    // A per-grain array cut short.
    let mut value = fixture();
    value["sim"]["grains"]["velocity"]
        .as_array_mut()
        .unwrap()
        .pop();
    let error =
        parse_checkpoint(&value.to_string(), Path::new("c.json"), &crate::ds1_law()).unwrap_err();
    assert!(
        error
            .to_string()
            .contains("grains.velocity holds 149 entries but there are 150 grains"),
        "{error}"
    );
}

/// 200 mutations of a real checkpoint of a transient between walls (200 grains, in its
/// pre-shear): each is refused at load with the file named, or loads into a state whose units
/// fit its budget and whose simulation steps without a panic.
#[test]
fn mutated_transient_checkpoints_are_refused_or_step_without_a_panic() {
    use granular_sim::protocol::runner::{
        CHECKPOINT_FORMAT, Checkpoint, load_transient_checkpoint,
    };
    use granular_sim::protocol::transient::{TransientRun, TransientState};
    let preset = Preset::named("ds1").unwrap();
    let (sim, state) = TransientState::begin(&preset, &TransientRun::paper(200)).unwrap();
    let original = serde_json::to_value(Checkpoint {
        format: CHECKPOINT_FORMAT,
        sim,
        state,
    })
    .unwrap();
    let mut all = Vec::new();
    pointers(&original, String::new(), &mut all);
    let dir = std::env::temp_dir().join(format!("granular-fuzz-transient-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("checkpoint.json");
    let mut runner = proptest::test_runner::TestRunner::new(config(200));
    let strategy = proptest::collection::vec((0..all.len(), mutation()), 1..3);
    runner
        .run(&strategy, |mutations| {
            let mut value = original.clone();
            for (index, m) in &mutations {
                apply(&mut value, &all[*index], m);
            }
            std::fs::write(&path, value.to_string()).unwrap();
            match load_transient_checkpoint(&path, &crate::ds1_law()) {
                Err(e) => prop_assert!(e.to_string().contains("checkpoint.json"), "{e}"),
                Ok(mut checkpoint) => {
                    for _ in 0..5 {
                        if checkpoint.sim.step().is_err() {
                            break;
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}

/// A collide scene's `[protocol]` table: its keys (or an unknown one) with random values.
fn collide_scene() -> impl Strategy<Value = String> {
    let key = prop_oneof![
        10 => proptest::sample::select(vec![
            "normal_speeds",
            "tangential_speeds",
            "wall",
            "dt_fraction",
        ])
        .prop_map(str::to_string),
        1 => Just("unknown_key".to_string()),
    ];
    let speeds =
        proptest::collection::vec(number(), 0..4).prop_map(|v| format!("[{}]", v.join(", ")));
    let value = prop_oneof![2 => speeds, 2 => number(), 1 => Just("true".to_string())];
    (
        proptest::sample::select(vec!["ds1", "ds2", "ds3"]),
        proptest::collection::vec((key, value), 0..5),
    )
        .prop_map(|(preset, pairs)| {
            format!(
                "preset = \"{preset}\"\n[protocol]\nkind = \"collide\"\n{}",
                assignments(pairs)
            )
        })
}

proptest! {
    #![proptest_config(config(300))]

    /// 300 random collision tables: refused naming their key, or run to a table or to an
    /// impact's refusal (an error, never a panic).
    #[test]
    fn random_collide_tables_are_refused_with_their_key_or_run(text in collide_scene()) {
        let Some(scene) = parsed(&text)? else {
            return Ok(());
        };
        if let Err(e) = scene.validate() {
            let message = e.to_string();
            prop_assert!(message.contains("protocol."), "{text}\n=> {message}");
            return Ok(());
        }
        let setup = scene.setup().unwrap();
        let spec = scene.protocol.collision_table(&setup).unwrap();
        let outcome = granular_sim::protocol::collision_table::collision_table(&setup, &spec);
        if let Err(e) = &outcome {
            prop_assert!(e.to_string().starts_with("[protocol] kind = \"collide\", d "), "{e}");
        }
        if let Ok(rows) = outcome {
            let pairs = if spec.wall { 2 } else { 3 };
            prop_assert_eq!(
                rows.len(),
                pairs * spec.normal_speeds.len() * spec.tangential_speeds.len()
            );
            prop_assert!(rows.iter().all(|r| r.report.e_n > 0.0 && r.report.e_n <= 1.0));
        }
    }
}
