//! Fuzzing the plan loader (issue 16, "Also"): generated plans (every section,
//! real and made-up keys, every type, huge and tiny numbers, NaN and infinity,
//! unicode, long strings) never panic, and every refusal names the plan file.
//! The run list of a sweep is built too, so that a plan asking for an absurd
//! number of runs is refused rather than allocated (the regression tests below).
//!
//! Measured (2-core machine, `cargo test --release -p netcast-study --test fuzz`):
//! 10,000 generated plans in about 1.1 s of test time (see docs/outputs.md,
//! "Fuzzed input").

use netcast_study::{LoadedPlan, Plan};
use proptest::prelude::*;
use std::path::Path;

const FILE: &str = "fuzzed/plan.toml";

fn load(text: &str) -> Result<usize, String> {
    let path = Path::new(FILE);
    let plan = Plan::parse(text, path).map_err(|e| e.to_string())?;
    let loaded = LoadedPlan::from_plan(plan, path).map_err(|e| e.to_string())?;
    loaded.sweep_runs().map(|r| r.runs.len()).map_err(|e| e.to_string())
}

fn check(text: &str) {
    if let Err(msg) = load(text) {
        assert!(msg.contains(FILE), "the message does not name the plan: {msg}");
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (0i64..12).prop_map(|i| i.to_string()),
        (-3.0f64..3.0).prop_map(|f| format!("{f:?}")),
        any::<f64>().prop_map(|f| format!("{f:e}")),
        prop_oneof![
            Just("nan"),
            Just("inf"),
            Just("-inf"),
            Just("1e308"),
            Just("5e-324"),
            Just("-1"),
            Just("0"),
            Just("1000001"),
            Just("4294967296"),
            Just("9223372036854775807"),
            Just("-9223372036854775808"),
        ]
        .prop_map(str::to_string),
    ]
}

fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        3 => number(),
        1 => prop_oneof![
            Just("\"net.nodes_per_edge\""),
            Just("\"duration\""),
            Just("\"brake.force\""),
            Just("\"pilots.mass.0\""),
            Just("\"max_area_m2\""),
            Just("\"effective_time_s\""),
            Just("\"grid\""),
            Just("\"lhs\""),
            Just("\"sobol\""),
            Just("\"normal\""),
            Just("\"uniform\""),
            Just("\"minimize\""),
            Just("true"),
        ]
        .prop_map(str::to_string),
        1 => "\\PC{0,20}".prop_map(|s| format!("{s:?}")),
        1 => (1usize..5000).prop_map(|n| format!("\"{}\"", "ü".repeat(n))),
        1 => "\\PC{0,8}",
    ];
    leaf.prop_recursive(3, 12, 4, |inner| {
        prop::collection::vec(inner, 0..5).prop_map(|v| format!("[{}]", v.join(", ")))
    })
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => proptest::sample::select(vec![
            "name", "base", "metrics", "key", "values", "min", "max", "count", "step", "method", "seed",
            "distribution", "sd", "mean", "half_width", "samples", "metric", "sense", "population",
            "generations", "crossover_probability", "mutation_probability", "duration",
            "\"net.nodes_per_edge\"", "\"integrator.dt\"",
        ])
        .prop_map(str::to_string),
        1 => "[a-z_]{1,10}",
        1 => "\\PC{1,10}".prop_map(|s| format!("{s:?}")),
    ]
}

fn section() -> impl Strategy<Value = String> {
    let header = prop_oneof![
        Just(""),
        Just("[set]"),
        Just("[[case]]"),
        Just("[[parameter]]"),
        Just("[sample]"),
        Just("[[dispersion]]"),
        Just("[monte_carlo]"),
        Just("[[variable]]"),
        Just("[[objective]]"),
        Just("[[constraint]]"),
        Just("[optimizer]"),
        Just("[case.set]"),
        Just("[[nonsense]]"),
    ];
    (header, prop::collection::vec((key(), value()), 0..6)).prop_map(|(h, body)| {
        let lines: Vec<String> = body.into_iter().map(|(k, v)| format!("{k} = {v}")).collect();
        format!("{h}\n{}", lines.join("\n"))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn generated_plans_never_panic_and_name_the_file(sections in prop::collection::vec(section(), 0..6)) {
        check(&sections.join("\n"));
    }
}

/// Found while writing this fuzzer (by reading `grid_values`): a `count` of 2^63 - 1 allocated the grid axis (a capacity
/// overflow panic, or the memory of the machine).
#[test]
fn huge_parameter_count_is_refused_not_a_panic() {
    let msg =
        load("[[parameter]]\nkey = \"duration\"\nmin = 0.1\nmax = 1.0\ncount = 9223372036854775807\n").unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("parameter[0]") && msg.contains("too many"), "{msg}");
}

/// Found the same way: `monte_carlo.samples` of 2^63 - 1 allocated every draw.
#[test]
fn huge_monte_carlo_samples_is_refused_not_a_panic() {
    let msg = load("[monte_carlo]\nsamples = 9223372036854775807\n").unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("monte_carlo.samples") && msg.contains("too many"), "{msg}");
}

/// An lhs sample of 2^63 - 1 points is refused, naming `sample.count`.
#[test]
fn huge_sample_count_is_refused_not_a_panic() {
    let msg = load("[sample]\nmethod = \"lhs\"\ncount = 9223372036854775807\n[[parameter]]\nkey = \"duration\"\nmin = 0.1\nmax = 1.0\n")
        .unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("sample.count") && msg.contains("too many"), "{msg}");
}

/// Axes that are each allowed but whose product is not: refused before it is built.
#[test]
fn huge_grid_product_is_refused() {
    let axis = |k: &str| format!("[[parameter]]\nkey = \"{k}\"\nmin = 0.1\nmax = 1.0\ncount = 1000000\n");
    let msg = load(&format!("{}{}", axis("duration"), axis("brake.force"))).unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("runs") && msg.contains("too many"), "{msg}");
}

/// Found by probing the sweep: a NaN among a parameter's values became one
/// "invalid" run ("invalid type: string \"NaN\", expected f64", as Rust's `NaN` is
/// not TOML), and a value of the wrong type after the first was not looked at
/// until its run. Both are refused with the plan, by the value's place.
#[test]
fn every_listed_value_is_checked_with_the_plan() {
    let msg = load("[[parameter]]\nkey = \"duration\"\nvalues = [1.0, nan]\n").unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("parameter[0].values[1]") && msg.contains("finite"), "{msg}");
    let msg = load("[[parameter]]\nkey = \"duration\"\nvalues = [1.0, -inf]\n").unwrap_err();
    assert!(msg.contains("parameter[0].values[1]") && msg.contains("-inf"), "{msg}");
    let msg = load("[[parameter]]\nkey = \"duration\"\nvalues = [1.0, 2.0, \"long\"]\n").unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("parameter[0].values[2]"), "{msg}");
    assert_eq!(load("[[parameter]]\nkey = \"duration\"\nvalues = [1.0, 2.0]\n"), Ok(2));
    assert_eq!(netcast_study::plan::toml_text(&toml::Value::Float(f64::NAN)), "nan");
}

/// Found by probing `optimize`: a variable (or a parameter given by `min` and
/// `max`) on a key that is not a number, `target.shape`, was taken, and each of
/// the 240 runs was "invalid" (`invalid type: unit variant, expected string
/// only`). Refused with the plan; a numeric key, an integer one among them, is
/// taken, and a non-numeric key with listed values too.
#[test]
fn a_range_over_a_key_that_is_not_a_number_is_refused() {
    let variable = "[[variable]]\nkey = \"target.shape\"\nmin = 1.0\nmax = 2.0\n\
                    [[objective]]\nmetric = \"effective_time_s\"\nsense = \"max\"\n";
    let msg = load(variable).unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("variable[0].key `target.shape` is not a number"), "{msg}");
    let parameter = "[[parameter]]\nkey = \"belts.law\"\nmin = 1.0\nmax = 2.0\ncount = 2\n";
    let msg = load(parameter).unwrap_err();
    assert!(msg.contains(FILE) && msg.contains("parameter[0].key `belts.law` is not a number"), "{msg}");
    assert_eq!(load("[[parameter]]\nkey = \"net.nodes_per_edge\"\nmin = 4\nmax = 6\nstep = 1\n"), Ok(3));
    assert_eq!(load("[[parameter]]\nkey = \"belts.law\"\nvalues = [\"paper\", \"fitted\"]\n"), Ok(2));
}
