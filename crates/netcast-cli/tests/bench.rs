//! `netcast bench --json`: the keys scripts read, and the figures they must hold.

use assert_cmd::Command;
use serde_json::Value;

fn bench(args: &[&str]) -> Value {
    let out = Command::cargo_bin("netcast").unwrap().arg("bench").args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("bench --json prints one JSON object")
}

#[test]
fn json_has_the_keys_and_consistent_figures() {
    let v = bench(&[
        "--json",
        "--sizes",
        "10,20",
        "--seconds",
        "0.05",
        "--no-paper",
        "--rounds",
        "3",
        "--ensemble-flights",
        "0",
    ]);
    assert!(v["ensemble"].is_null(), "no ensemble was asked for");
    assert!(v["paper_comparison_wall_s"].is_null(), "no paper comparison was asked for");
    assert_eq!(v["rounds"], 3);
    let sizes = v["sizes"].as_array().unwrap();
    assert_eq!(sizes.len(), 2);
    for (s, n) in sizes.iter().zip([10u64, 20]) {
        for key in [
            "nodes_per_edge",
            "nodes",
            "segments",
            "dt_s",
            "steps_per_s",
            "force_evaluations_per_step",
            "segment_evals_per_s",
            "ns_per_segment_eval",
            "threads",
            "peak_memory_bytes",
        ] {
            assert!(s[key].is_number(), "size {n}: key {key} missing or not a number");
        }
        assert_eq!(s["nodes_per_edge"], n);
        let f = |k: &str| s[k].as_f64().unwrap();
        // N x N mesh nodes, the centre node C (N even), 4 pilots, and the 120 stored
        // tether nodes of a 60 m tether in 0.5 m segments (C is its first node).
        assert_eq!(f("nodes"), (n * n + 1 + 4 + 120) as f64);
        // Verlet: one force evaluation a step, and one more at each tether node
        // paid out (a few in the window, whose length depends on the machine's speed).
        let e = f("force_evaluations_per_step");
        assert!((1.0..1.01).contains(&e), "size {n}: {e} force evaluations a step");
        assert!((f("segment_evals_per_s") / (f("segments") * e * f("steps_per_s")) - 1.0).abs() < 1e-12);
        assert!((f("ns_per_segment_eval") * f("segment_evals_per_s") / 1e9 - 1.0).abs() < 1e-12);
        // steps_per_s is the median of the three rounds.
        let mut r: Vec<f64> = s["steps_per_s_rounds"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(r.len(), 3);
        r.sort_by(f64::total_cmp);
        assert_eq!(f("steps_per_s"), r[1]);
        // The memory target: under 300 bytes a node.
        assert!(
            f("peak_memory_bytes") / f("nodes") < 300.0,
            "size {n}: {} bytes a node",
            f("peak_memory_bytes") / f("nodes")
        );
        assert!(s.get("speedup_vs_one_thread").is_none(), "only with --against-one-thread");
    }
}

#[test]
fn memory_count_is_exact_and_speedup_is_reported_when_asked() {
    let a = bench(&[
        "--json",
        "--sizes",
        "10",
        "--steps",
        "30000",
        "--no-paper",
        "--against-one-thread",
        "--ensemble-flights",
        "0",
    ]);
    let b = bench(&[
        "--json",
        "--sizes",
        "10",
        "--steps",
        "30000",
        "--no-paper",
        "--threads",
        "1",
        "--ensemble-flights",
        "0",
    ]);
    // The same simulation, the same number of steps, holds the same bytes, whatever
    // else the process does. (With a wall-time span the two flew different numbers
    // of steps, and the records of the flight they keep could differ by a reallocation: this
    // failed in CI at 67,012 against 67,068 bytes.)
    assert_eq!(a["sizes"][0]["steps"], 30000);
    assert_eq!(b["sizes"][0]["steps"], 30000);
    assert_eq!(a["sizes"][0]["peak_memory_bytes"], b["sizes"][0]["peak_memory_bytes"]);
    assert!(a["sizes"][0]["speedup_vs_one_thread"].as_f64().unwrap() > 0.0);
}

/// The ensemble object: its keys, the speed-up as the ratio of the two rates, and
/// the memory target of a batch of 8 flights.
#[test]
fn ensemble_object_has_its_keys_and_a_batch_of_8_under_300_bytes_per_node_per_flight() {
    let v = bench(&[
        "--json",
        "--sizes",
        "10",
        "--seconds",
        "0.02",
        "--no-paper",
        "--ensemble-flights",
        "8",
        "--ensemble-duration",
        "0.02",
        "--lanes",
        "8",
        "--rounds",
        "1",
    ]);
    let e = &v["ensemble"];
    for key in
        ["lanes", "flights", "flight_duration_s", "threads", "flights_per_s", "solo_flights_per_s", "batch_speedup"]
    {
        assert!(e[key].is_number(), "ensemble.{key} missing or not a number");
    }
    assert_eq!(e["lanes"], 8);
    assert_eq!(e["flights"], 8);
    let f = |k: &str| e[k].as_f64().unwrap();
    // One round: the speed-up is the ratio of the two rates of that round.
    assert!((f("batch_speedup") / (f("flights_per_s") / f("solo_flights_per_s")) - 1.0).abs() < 1e-12);
    let b = f("batch_of_8_bytes_per_node_per_flight");
    assert!(b > 100.0 && b < 300.0, "{b} bytes per node per flight");
}
