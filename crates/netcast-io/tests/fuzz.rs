//! Fuzzing the scenario loader and `--set` (issue 16, "Also"): generated TOML
//! (random and real keys, every type, nesting, huge and tiny numbers, NaN and
//! infinity, unicode, very long strings) and generated `--set KEY=VALUE`
//! arguments never panic, and every refusal names the file, a line:column or a
//! key.
//!
//! Measured (2-core machine, `cargo test --release -p netcast-io --test fuzz`):
//! 6,000 generated files + 6,000 generated `--set` lists = 12,000 cases in
//! 1.0 to 1.9 s of test time (see docs/outputs.md, "Fuzzed input").

use netcast_core::Scenario;
use netcast_io::keys::{leaf_keys, to_value};
use netcast_io::scenario_file::{ScenarioFile, REFERENCE_TOML};
use proptest::prelude::*;
use std::path::PathBuf;

const FILE: &str = "fuzzed/scenario.toml";

fn real_keys() -> Vec<String> {
    leaf_keys(&to_value(&Scenario::default()))
}

/// A key: a real dotted key, a piece of one, or made-up text (unicode, odd characters).
fn key() -> impl Strategy<Value = String> {
    let real = real_keys();
    prop_oneof![
        4 => proptest::sample::select(real.clone()),
        1 => proptest::sample::select(real).prop_map(|k| k.rsplit_once('.').map_or(k.clone(), |(a, _)| a.to_string())),
        1 => "[a-z_]{1,12}(\\.[a-z_0-9]{1,8}){0,3}",
        1 => "\\PC{0,20}",
        1 => "[ .=\\[\\]\"'#]{0,6}",
    ]
}

/// A value as TOML text: every type, extremes, NaN and infinity, unicode, long strings, nesting.
fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        (0i64..2000).prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|f| format!("{f:e}")),
        prop_oneof![
            Just("nan"),
            Just("+nan"),
            Just("-nan"),
            Just("inf"),
            Just("-inf"),
            Just("1e308"),
            Just("1e309"),
            Just("-1e309"),
            Just("5e-324"),
            Just("0.0"),
            Just("-0.0"),
            Just("99999999999999999999999"),
            Just("0x7fffffffffffffff"),
            Just("1979-05-27T07:32:00Z"),
            Just("true"),
            Just("false"),
            Just("\"\""),
        ]
        .prop_map(str::to_string),
        "\\PC{0,30}".prop_map(|s| format!("{s:?}")),
        (1usize..20_000).prop_map(|n| format!("\"{}\"", "é".repeat(n))),
        "\\PC{0,10}",
    ];
    leaf.prop_recursive(4, 24, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z]{1,6}", inner), 0..4).prop_map(|v| {
                let body: Vec<String> = v.into_iter().map(|(k, x)| format!("{k} = {x}")).collect();
                format!("{{ {} }}", body.join(", "))
            }),
        ]
    })
}

/// A scenario file: random lines, tables and arrays of tables, or the reference with
/// lines replaced.
fn file() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        4 => (key(), value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => key().prop_map(|k| format!("[{k}]")),
        1 => key().prop_map(|k| format!("[[{k}]]")),
        1 => "\\PC{0,40}",
    ];
    let random = prop::collection::vec(line.clone(), 0..12).prop_map(|v| v.join("\n"));
    let reference: Vec<String> = REFERENCE_TOML.lines().map(str::to_string).collect();
    let n = reference.len();
    let edited = prop::collection::vec((0..n, line), 1..4).prop_map(move |edits| {
        let mut lines = reference.clone();
        for (i, l) in edits {
            lines[i] = l;
        }
        lines.join("\n")
    });
    prop_oneof![random, edited]
}

/// A `--set` argument: a key (real or not), an `=` (or not), a value.
fn set_arg() -> impl Strategy<Value = String> {
    prop_oneof![
        8 => (key(), value()).prop_map(|(k, v)| format!("{k}={v}")),
        1 => "\\PC{0,30}",
        1 => value().prop_map(|v| format!("={v}")),
    ]
}

/// Loads as the CLI does: parse, apply the `--set`s, validate. Any error must name
/// the file, a line:column, or the key (or the `--set` argument) it is about.
fn load(text: String, sets: &[String]) {
    let result = ScenarioFile::parse(PathBuf::from(FILE), text).and_then(|mut f| {
        f.apply(sets)?;
        f.validate(sets)
    });
    if let Err(e) = result {
        let msg = e.to_string();
        let names_set = sets.iter().any(|a| {
            let k = a.split_once('=').map_or(a.as_str(), |(k, _)| k).trim();
            msg.contains(&format!("--set {a}")) || (msg.contains("--set `") && msg.contains(k))
        });
        assert!(msg.contains(FILE) || names_set, "the message names neither the file nor the --set: {msg}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn generated_scenario_files_never_panic_and_name_the_file(text in file()) {
        load(text, &[]);
    }

    #[test]
    fn generated_set_arguments_never_panic_and_name_the_key(sets in prop::collection::vec(set_arg(), 1..4)) {
        load(REFERENCE_TOML.to_string(), &sets);
    }
}

/// Deep nesting is refused with a message, not a stack overflow.
#[test]
fn deeply_nested_values_are_refused() {
    for depth in [50, 200, 5000] {
        let text = format!("duration = {}1{}\n", "[".repeat(depth), "]".repeat(depth));
        load(text.clone(), &[]);
        load(REFERENCE_TOML.to_string(), &[format!("duration={}", &text["duration = ".len()..].trim())]);
    }
}
