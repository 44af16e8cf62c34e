//! Ensembles end to end: `netcast run --ensemble K` and `netcast paper --ensemble K`
//! on short flights. The files and their keys, statistics equal to a hand computation
//! from flights.csv, draws fixed by (seed, flight), and the same bytes on any thread
//! count and lane width.

use assert_cmd::Command;
use netcast_core::Scenario;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

fn netcast() -> Command {
    Command::cargo_bin("netcast").unwrap()
}

/// Runs `netcast run --ensemble K` of 0.3 s flights into `out`, with extra arguments.
fn ensemble(out: &Path, k: usize, extra: &[&str]) {
    netcast()
        .args(["run", "--quiet", "--ensemble", &k.to_string(), "--set", "duration=0.3"])
        .args(["--out", out.to_str().unwrap()])
        .args(extra)
        .assert()
        .success()
        .stdout("");
}

fn json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

/// flights.csv as (header, rows).
fn flights(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (head, rows)
}

/// Every file under `dir`, by relative path, with its bytes.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Quantile q of sorted values, linear between order statistics (type 7), by hand.
fn q7(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, f) = (h.floor() as usize, h - h.floor());
    if lo + 1 < sorted.len() {
        sorted[lo] + f * (sorted[lo + 1] - sorted[lo])
    } else {
        sorted[lo]
    }
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300), "{what}: {a} against {b}");
}

/// Checks one metric's statistics in ensemble.json against its values.
fn check_stats(st: &Value, values: &[f64], t975: f64, what: &str) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let g = |k: &str| st[k].as_f64().unwrap_or_else(|| panic!("{what}: `{k}` is not a number: {st}"));
    assert_eq!(st["n"].as_u64(), Some(values.len() as u64), "{what}");
    close(g("mean"), mean, &format!("{what} mean"));
    assert!((g("sd") - sd).abs() <= 1e-9 * sd.max(1e-300) + 1e-15 * mean.abs(), "{what} sd: {} against {sd}", g("sd"));
    assert!((g("se") - sd / n.sqrt()).abs() <= 1e-9 * sd.max(1e-300) + 1e-15 * mean.abs(), "{what} se");
    close(g("p05"), q7(&sorted, 0.05), &format!("{what} p05"));
    close(g("p50"), q7(&sorted, 0.5), &format!("{what} p50"));
    close(g("p95"), q7(&sorted, 0.95), &format!("{what} p95"));
    let ci: Vec<f64> = st["ci95"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let half = t975 * sd / n.sqrt();
    assert_eq!(ci.len(), 2);
    for (got, want) in ci.iter().zip([mean - half, mean + half]) {
        assert!((got - want).abs() <= 1e-9 * half.max(1e-300) + 1e-15 * mean.abs(), "{what} ci95: {ci:?}, want {want}");
    }
}

#[test]
fn run_ensemble_writes_its_files_and_statistics_from_its_flights() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("e");
    ensemble(&out, 6, &["--seed", "3"]);
    for f in ["ensemble.json", "flights.csv", "report.md", "scenario.toml"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    for (stem, _) in netcast_io::figures::ENSEMBLE_FIGURES {
        assert!(std::fs::metadata(out.join(format!("{stem}.png"))).unwrap().len() > 0, "{stem}.png");
        assert!(std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap().starts_with("<svg"), "{stem}.svg");
    }
    let e = json(&out.join("ensemble.json"));
    assert_eq!((e["flights"].as_u64(), e["seed"].as_u64(), e["failed"].as_u64()), (Some(6), Some(3), Some(0)));
    let d = Scenario::default().dispersion;
    assert_eq!(e["dispersion"], serde_json::to_value(&d).unwrap());
    let metrics = e["metrics"].as_object().unwrap();
    for m in ["effective_time_s", "peak_area_m2", "max_area_m2", "energy.closure_rel", "max_tension_n.diagonal"] {
        let st = metrics.get(m).unwrap_or_else(|| panic!("metric {m} missing"));
        for k in ["mean", "sd", "se", "p05", "p50", "p95", "ci95"] {
            assert!(st.get(k).is_some(), "{m} lacks {k}");
        }
    }

    let (head, rows) = flights(&out.join("flights.csv"));
    assert_eq!(head[0], "flight");
    assert_eq!(head[1], "pilots.speed.0");
    assert_eq!(head[20], "pilots.delay.3");
    assert_eq!(head[21], "status");
    assert_eq!(head.last().unwrap(), "error");
    assert_eq!(rows.len(), 6);
    let nominal = Scenario::default();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k.to_string());
        assert_eq!(r[21], "ok");
        // The drawn inputs are draw k of seed 3, to the last bit.
        let want = nominal.draw(3, k).launch_inputs();
        for (j, (key, v)) in want.iter().enumerate() {
            assert_eq!(&head[1 + j], key);
            assert_eq!(r[1 + j].parse::<f64>().unwrap(), *v, "flight {k} {key}");
        }
    }
    assert_ne!(rows[0][1..21], rows[1][1..21]);

    // Every metric of ensemble.json, by hand from flights.csv; t(0.975, 5).
    let metric_cols = &head[22..head.len() - 1];
    assert_eq!(metric_cols.len(), metrics.len());
    let mut varied = 0;
    for (j, m) in metric_cols.iter().enumerate() {
        let values: Vec<f64> = rows.iter().map(|r| r[22 + j].parse::<f64>().unwrap()).collect();
        check_stats(&metrics[m.as_str()], &values, 2.570581835636314, m);
        varied += usize::from(values.iter().any(|v| *v != values[0]));
    }
    assert!(varied >= 10, "only {varied} metrics vary between the flights");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("speed sd 0.2 m/s") && report.contains("(ensemble_area_time.png)"), "{report}");
}

#[test]
fn the_same_seed_gives_the_same_bytes_on_any_thread_count_and_lane_width() {
    let tmp = tempfile::tempdir().unwrap();
    let runs: Vec<(&str, Vec<&str>)> = vec![
        ("t1", vec!["--threads", "1"]),
        ("t2", vec!["--threads", "2"]),
        ("l1", vec!["--lanes", "1"]),
        ("l8", vec!["--lanes", "8"]),
    ];
    let mut trees = Vec::new();
    for (name, args) in &runs {
        let out = tmp.path().join(name);
        ensemble(&out, 5, args);
        trees.push(tree(&out));
    }
    assert!(trees[0].len() >= 10, "{:?}", trees[0].keys());
    for (t, (name, _)) in trees.iter().zip(&runs).skip(1) {
        assert_eq!(t.keys().collect::<Vec<_>>(), trees[0].keys().collect::<Vec<_>>(), "{name}");
        for (file, bytes) in t {
            assert!(bytes == &trees[0][file], "{name}: {file} differs from --threads 1");
        }
    }
    // A smaller ensemble is the first flights of a larger one; another seed differs.
    let small = tmp.path().join("small");
    ensemble(&small, 2, &[]);
    let (_, a) = flights(&small.join("flights.csv"));
    let (_, b) = flights(&tmp.path().join("t1").join("flights.csv"));
    assert_eq!(a[..], b[..2]);
    let other = tmp.path().join("other");
    ensemble(&other, 2, &["--seed", "1"]);
    let (_, c) = flights(&other.join("flights.csv"));
    assert_ne!(c[0][1..21], a[0][1..21]);
}

#[test]
fn no_scatter_flies_the_nominal_flight_k_times() {
    let tmp = tempfile::tempdir().unwrap();
    let zero: Vec<String> = ["speed_sd", "angle_sd", "azimuth_sd", "mass_sd", "delay_max"]
        .iter()
        .flat_map(|k| ["--set".to_string(), format!("dispersion.{k}=0")])
        .collect();
    let zero: Vec<&str> = zero.iter().map(String::as_str).collect();
    let out = tmp.path().join("calm");
    ensemble(&out, 3, &zero);
    let nominal = tmp.path().join("nominal");
    netcast().args(["run", "--quiet", "--set", "duration=0.3", "--out", nominal.to_str().unwrap()]).assert().success();
    let summary = json(&nominal.join("summary.json"));
    let (head, rows) = flights(&out.join("flights.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    for r in &rows {
        assert_eq!(r[1..], rows[0][1..], "flights differ without scatter");
    }
    // Each flight through the batch engine is the nominal flight of `netcast run`, bit for bit.
    for m in ["max_area_m2", "max_area_time_s", "energy.closure_rel", "max_tension_n.riser", "final_com.position.2"] {
        let want = m.split('.').fold(&summary, |v, k| if let Ok(i) = k.parse::<usize>() { &v[i] } else { &v[k] });
        assert_eq!(rows[0][col(m)].parse::<f64>().unwrap(), want.as_f64().unwrap(), "{m}");
    }
    let e = json(&out.join("ensemble.json"));
    assert_eq!(e["metrics"]["max_area_m2"]["sd"].as_f64(), Some(0.0));
    let ci = &e["metrics"]["max_area_m2"]["ci95"];
    assert_eq!(ci[0], ci[1]);
}

#[test]
fn paper_ensemble_pairs_the_cases_draw_by_draw() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let assert = netcast()
        .args(["paper", "--ensemble", "3", "--seed", "9", "--set", "duration=0.3", "--out", out.to_str().unwrap()])
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    assert!(
        stdout.contains("Dispersion") && stdout.contains("speed sd 0.2 m/s") && stdout.contains("| both | 3 of 3 |"),
        "{stdout}"
    );
    let top = json(&out.join("ensemble.json"));
    assert_eq!((top["flights"].as_u64(), top["seed"].as_u64()), (Some(3), Some(9)));
    assert_eq!(top["reference"], "no-control");
    let (head, reference) = flights(&out.join("no-control/flights.csv"));
    let col = head.iter().position(|h| h == "max_area_m2").unwrap();
    for case in ["belts", "brake", "both"] {
        let (h, rows) = flights(&out.join(case).join("flights.csv"));
        assert_eq!(h, head);
        // Common draws: flight k of every case has the same launch.
        for (a, b) in rows.iter().zip(&reference) {
            assert_eq!(a[..21], b[..21], "{case}");
        }
        let case_json = json(&out.join(case).join("ensemble.json"));
        assert_eq!(case_json["metrics"], top["cases"][case]["metrics"], "{case}");
        // The paired difference, by hand.
        let d: Vec<f64> = rows
            .iter()
            .zip(&reference)
            .map(|(a, b)| a[col].parse::<f64>().unwrap() - b[col].parse::<f64>().unwrap())
            .collect();
        let st = &top["differences"][case]["max_area_m2"];
        check_stats(st, &d, 4.302652729749464, &format!("{case} - no-control"));
        let above = d.iter().filter(|x| **x > 0.0).count() as f64 / 3.0;
        assert_eq!(st["above_zero"].as_f64(), Some(above));
    }
    assert!(top["differences"].get("no-control").is_none());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for want in [
        "Under launch scatter: 3 flights per case",
        "speed sd 0.2 m/s",
        "same draw k",
        "| both | 3 of 3 |",
        "The nominal flights",
        "(ensemble_hist_effective_time.png)",
    ] {
        assert!(report.contains(want), "report.md lacks `{want}`");
    }
}

#[test]
fn paper_flies_16_draws_by_default_and_none_with_ensemble_0() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    netcast().args(["paper", "--quiet", "--set", "duration=0.05", "--out", out.to_str().unwrap()]).assert().success();
    assert_eq!(json(&out.join("ensemble.json"))["flights"].as_u64(), Some(16));
    let (_, rows) = flights(&out.join("both/flights.csv"));
    assert_eq!(rows.len(), 16);
    let none = tmp.path().join("n");
    let assert = netcast()
        .args(["paper", "--ensemble", "0", "--set", "duration=0.05", "--out", none.to_str().unwrap()])
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&assert.get_output().stdout).contains("nominal flights only"));
    assert!(!none.join("ensemble.json").exists() && !none.join("both/flights.csv").exists());
    assert!(!std::fs::read_to_string(none.join("report.md")).unwrap().contains("launch scatter"));
}

/// Runs `netcast <args>` and checks it fails with exit `code` and a message holding every `expect`.
fn refused(args: &[&str], code: i32, expect: &[&str]) {
    let out = netcast().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{err}");
    for e in expect {
        assert!(err.contains(e), "args {args:?}: `{e}` not in: {err}");
    }
}

#[test]
fn bad_ensemble_arguments_name_the_option_and_what_is_allowed() {
    let never = "/tmp/netcast-never-written";
    refused(
        &["run", "--ensemble", "-1", "--out", never],
        2,
        &["--ensemble", "-1", "allowed a whole number of flights from 0"],
    );
    refused(&["run", "--ensemble", "2.5", "--out", never], 2, &["--ensemble", "2.5"]);
    refused(&["paper", "--ensemble", "-3", "--out", never], 2, &["--ensemble", "allowed"]);
    refused(&["run", "--ensemble", "2", "--lanes", "3", "--out", never], 2, &["--lanes", "auto, 1, 2, 4 or 8", "`3`"]);
    refused(&["paper", "--lanes", "16", "--out", never], 2, &["--lanes", "auto, 1, 2, 4 or 8"]);
    refused(
        &["run", "--ensemble", "2", "--seed", "-4", "--out", never],
        2,
        &["--seed", "-4", "allowed a whole number"],
    );
    refused(&["run", "--seed", "4", "--out", never], 2, &["--ensemble"]);
    refused(
        &["run", "--ensemble", "2", "--set", "dispersion.speed_sd=-1", "--out", never],
        1,
        &["`dispersion.speed_sd`", "allowed"],
    );
    refused(
        &["run", "--ensemble", "2", "--set", "dispersion.delay_max=nan", "--out", never],
        1,
        &["`dispersion.delay_max`"],
    );
    assert!(!Path::new(never).exists());
}

#[test]
fn a_plans_monte_carlo_without_dispersions_flies_the_same_draws_as_run_ensemble() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("mc.toml");
    std::fs::write(
        &plan,
        "metrics = [\"max_area_m2\"]\n[set]\nduration = 0.2\n\"net.nodes_per_edge\" = 4\n[monte_carlo]\nsamples = 3\nseed = 2\n",
    )
    .unwrap();
    let sweep = tmp.path().join("sweep");
    netcast().args(["sweep", plan.to_str().unwrap(), "--quiet", "--out", sweep.to_str().unwrap()]).assert().success();
    let run = tmp.path().join("run");
    netcast()
        .args([
            "run",
            "--quiet",
            "--ensemble",
            "3",
            "--seed",
            "2",
            "--set",
            "duration=0.2",
            "--set",
            "net.nodes_per_edge=4",
        ])
        .args(["--out", run.to_str().unwrap()])
        .assert()
        .success();
    let (sh, srows) = flights(&sweep.join("results.csv"));
    let (fh, frows) = flights(&run.join("flights.csv"));
    assert_eq!(sh[1..21], fh[1..21]);
    let (sa, fa) =
        (sh.iter().position(|h| h == "max_area_m2").unwrap(), fh.iter().position(|h| h == "max_area_m2").unwrap());
    assert_eq!(srows.len(), 3);
    for (s, f) in srows.iter().zip(&frows) {
        let num = |r: &[String]| r.iter().map(|x| x.parse::<f64>().unwrap()).collect::<Vec<_>>();
        assert_eq!(num(&s[1..21]), num(&f[1..21]), "the sweep's draw differs from the ensemble's");
        assert_eq!(s[sa].parse::<f64>().unwrap(), f[fa].parse::<f64>().unwrap());
    }
}

/// An ensemble whose nominal flight is refused before its first step (here a
/// target over the folded net) is refused as `run` refuses the one flight: exit 1,
/// the key named, nothing written. It was flown, every draw "failed", exit 0.
#[test]
fn an_ensemble_of_a_flight_refused_before_it_starts_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("over.toml");
    std::fs::write(&bad, "duration = 0.05\n[target]\nshape = \"sphere\"\nradius = 2.0\nposition = [0.0, 0.0, 0.5]\n")
        .unwrap();
    let out = dir.path().join("out");
    refused(
        &["run", bad.to_str().unwrap(), "--ensemble", "2", "--out", out.to_str().unwrap()],
        1,
        &["`target.position`", "clears the folded net"],
    );
    assert!(!out.exists(), "nothing written");
}

/// An ensemble none of whose flights ends well (a step three times the stable
/// one: each breaks its energy budget once the threads go taut) reports `-` for
/// every statistic of the report's table, not `NaN - NaN` for the effective
/// time's range, and exits 0: failed flights are its result, not an error.
#[test]
fn an_ensemble_whose_flights_all_fail_reports_dashes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fail");
    let args = ["run", "--ensemble", "2", "--set", "integrator.dt=3e-4", "--set", "duration=0.3", "--quiet", "--out"];
    netcast().args(args).arg(&out).assert().success();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let row = report.lines().find(|l| l.starts_with("| reference | 0 of 2 |")).expect("the case's row, no flight ok");
    assert_eq!(row, "| reference | 0 of 2 | - | - | - | - |", "{report}");
    assert!(!report.contains("NaN"), "{report}");
}

/// Options that were read and then not used, and counts with no bound, are refused
/// before anything flies: `--seed` and `--lanes` with `--ensemble 0` (no draw),
/// a paper base whose cases would not be what their names say (its belts off, or
/// no brake force: the four flights were then two, labelled as four), and a
/// `bench --ensemble-flights` beyond `--ensemble`'s bound (it panicked, exit 101,
/// or aborted on the allocation, exit 134), and `bench`'s ensemble options with no
/// ensemble to measure.
#[test]
fn options_that_would_not_be_used_and_unbounded_counts_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    let never = out.to_str().unwrap();
    refused(&["paper", "--ensemble", "0", "--seed", "5", "--out", never], 1, &["--seed with --ensemble 0"]);
    refused(&["paper", "--ensemble", "0", "--lanes", "8", "--out", never], 1, &["--lanes with --ensemble 0"]);
    refused(&["run", "--ensemble", "0", "--seed", "5", "--out", never], 1, &["--seed with --ensemble 0"]);
    refused(&["run", "--ensemble", "0", "--lanes", "8", "--out", never], 1, &["--lanes with --ensemble 0"]);
    refused(&["paper", "--set", "brake.force=0", "--out", never], 1, &["`brake.force` = 0", "paper's four cases"]);
    refused(&["paper", "--set", "belts.enabled=false", "--out", never], 1, &["`belts.enabled` = false"]);
    for k in ["100001", "18446744073709551615", "-1"] {
        refused(
            &["bench", "--no-paper", "--sizes", "10", "--steps", "1", "--ensemble-flights", k],
            2,
            &["--ensemble-flights", "allowed a whole number of flights from 0 to 100000"],
        );
    }
    let bench = ["bench", "--no-paper", "--sizes", "10", "--steps", "1", "--ensemble-flights", "0"];
    refused(
        &[&bench[..], &["--ensemble-duration", "3"]].concat(),
        1,
        &["--ensemble-duration with --ensemble-flights 0"],
    );
    refused(&[&bench[..], &["--lanes", "8"]].concat(), 1, &["--lanes with --ensemble-flights 0 and --no-paper"]);
    refused(&["bench", "--no-paper", "--seconds", "0"], 2, &["--seconds", "allowed a number of seconds in (0, 3600]"]);
    assert!(!out.exists(), "nothing written");
    // The nominal flights alone, with no option to spare, still fly.
    netcast()
        .args(["paper", "--quiet", "--ensemble", "0", "--set", "duration=0.02", "--out", never])
        .assert()
        .success();
}

/// With fewer than two draws that end well there is no interval: the paper's
/// verdicts said "+0.000 s [NaN, NaN] ... not resolved: the interval holds 0"
/// (one draw), and "NaN s [NaN, NaN]" when every draw was refused. They now say
/// there are too few flights, as the differences table does.
#[test]
fn a_paper_verdict_without_an_interval_says_there_are_too_few_flights() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, extra) in
        [("one", &["--ensemble", "1"][..]), ("none", &["--ensemble", "2", "--set", "dispersion.mass_sd=1000"][..])]
    {
        let out = tmp.path().join(name);
        let o = netcast()
            .args(["paper", "--no-replay", "--set", "duration=0.05", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let terminal = String::from_utf8_lossy(&o.stdout).into_owned();
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        for text in [&terminal, &report] {
            let verdicts: Vec<&str> =
                text.lines().filter(|l| l.contains("effective working time") && l.starts_with("- **")).collect();
            assert_eq!(verdicts.len(), 3, "{name}: {text}");
            for v in verdicts {
                assert!(v.contains("too few flights to compare") && !v.contains("NaN"), "{name}: {v}");
            }
        }
    }
}
