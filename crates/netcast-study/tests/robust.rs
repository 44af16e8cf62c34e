//! Robust optimisation (issue 11): statistics over Monte Carlo draws, checked by
//! hand against the flights; common random numbers; target objectives converging
//! on a problem with a closed-form answer.

use netcast_study::plan::Statistic;
use netcast_study::{run_optimize, LoadedPlan, Options};
use std::collections::BTreeMap;
use std::path::Path;

fn plan(dir: &Path, name: &str, body: &str) -> LoadedPlan {
    let path = dir.join(name);
    std::fs::write(&path, body).unwrap();
    LoadedPlan::read(&path).unwrap()
}

fn quiet() -> Options {
    Options { quiet: true, ..Options::default() }
}

/// A CSV file as a header and rows of cells.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

const ROBUST: &str = r#"
name = "robust, tiny"
metrics = ["max_area_m2", "energy.initial_j"]
[set]
duration = 0.05
"net.nodes_per_edge" = 4
[[variable]]
key = "pilots.speed.*"
min = 15.0
max = 25.0
[[objective]]
metric = "max_area_m2"
sense = "max"
statistic = "p10"
[[constraint]]
metric = "energy.initial_j"
statistic = "fraction_above"
threshold = 700.0
min = 0.5
[monte_carlo]
samples = 5
seed = 3
[optimizer]
population = 4
generations = 2
seed = 1
"#;

#[test]
fn candidates_read_statistics_of_their_own_draws_and_share_the_draws() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(dir.path(), "robust.toml", ROBUST);
    let out = dir.path().join("out");
    let o = run_optimize(&p, &out, &quiet()).unwrap();
    assert!(o.complete);
    assert_eq!(o.evaluations, 8);
    let (fh, flights) = table(&out.join("flights.csv"));
    let (rh, cands) = table(&out.join("results.csv"));
    assert_eq!(flights.len(), 8 * 5, "every flight is kept");
    assert_eq!(cands.len(), 8, "one row per candidate");
    // By hand: each candidate's statistics from its five flights.
    let area = col(&fh, "max_area_m2");
    let energy = col(&fh, "energy.initial_j");
    let speed0 = col(&fh, "pilots.speed.0");
    let nominal = col(&fh, "pilots.speed.*");
    let mut offsets: Vec<Vec<f64>> = Vec::new();
    for (c, row) in cands.iter().enumerate() {
        let mine = &flights[c * 5..(c + 1) * 5];
        let a: Vec<f64> = mine.iter().map(|f| f[area].parse().unwrap()).collect();
        let e: Vec<f64> = mine.iter().map(|f| f[energy].parse().unwrap()).collect();
        let mut sorted = a.clone();
        sorted.sort_by(f64::total_cmp);
        // p10 of five values, linear between order statistics: h = 0.4.
        let p10 = sorted[0] + 0.4 * (sorted[1] - sorted[0]);
        let mean = a.iter().sum::<f64>() / 5.0;
        let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0).sqrt();
        let above = e.iter().filter(|&&x| x >= 700.0).count() as f64 / 5.0;
        let got = |name: &str| -> f64 { row[col(&rh, name)].parse().unwrap() };
        assert!((got("max_area_m2.p10") - p10).abs() <= 1e-12 * p10, "candidate {c}");
        assert!((got("max_area_m2.mean") - mean).abs() <= 1e-12 * mean, "candidate {c}");
        assert!((got("max_area_m2.sd") - sd).abs() <= 1e-9 * sd, "candidate {c}");
        assert_eq!(got("max_area_m2.min"), sorted[0]);
        assert_eq!(got("max_area_m2.max"), sorted[4]);
        assert_eq!(got("energy.initial_j.fraction_above_700"), above);
        assert_eq!(Statistic::P10.of(&a, None), got("max_area_m2.p10"));
        // Common random numbers: each draw scatters the candidate's own nominal
        // speed by the same amount for every candidate.
        let v: f64 = mine[0][nominal].parse().unwrap();
        offsets.push(mine.iter().map(|f| f[speed0].parse::<f64>().unwrap() - v).collect());
    }
    for o in &offsets[1..] {
        for (x, y) in o.iter().zip(&offsets[0]) {
            assert!((x - y).abs() < 1e-9, "{o:?} against {:?}", offsets[0]);
        }
    }
    assert!(offsets[0].iter().any(|x| x.abs() > 1e-3), "the draws scatter the speed: {:?}", offsets[0]);
    // The best candidate file names the statistic and holds the candidate's nominal inputs.
    let best = std::fs::read_to_string(out.join("best_max_area_m2_p10.toml")).unwrap();
    assert!(best.contains("over 5 draws"), "{best}");
    // A resumed search reuses every flight.
    let again = run_optimize(&p, &out, &quiet()).unwrap();
    assert_eq!((again.reused, again.ran), (40, 0));
}

/// The launch energy of four 1 kg pilots at speed v is 2 v^2 J: a target of
/// 800 J has the closed-form answer v = 20 m/s, which the search must approach.
#[test]
fn a_target_objective_converges_on_a_known_answer() {
    let dir = tempfile::tempdir().unwrap();
    let body = r#"
metrics = ["energy.initial_j"]
[set]
duration = 0.001
"net.nodes_per_edge" = 3
"tether.enabled" = false
[[variable]]
key = "pilots.speed.*"
min = 5.0
max = 40.0
[[objective]]
metric = "energy.initial_j"
sense = "target"
value = 800.0
[optimizer]
population = 12
generations = 12
seed = 5
"#;
    let p = plan(dir.path(), "target.toml", body);
    let out = dir.path().join("out");
    let o = run_optimize(&p, &out, &quiet()).unwrap();
    let (_, run, value, path) = &o.best[0];
    assert!((value - 800.0).abs() < 8.0, "best {value} J (run {run})");
    let best = std::fs::read_to_string(path).unwrap();
    let speed: BTreeMap<String, f64> = best
        .lines()
        .filter_map(|l| l.strip_prefix("# pilots.speed.* = "))
        .map(|v| ("v".to_string(), v.parse().unwrap()))
        .collect();
    assert!((speed["v"] - 20.0).abs() < 0.1, "speed {}", speed["v"]);
    // The first generation alone was further off: the search improved on it.
    let (h, rows) = table(&out.join("results.csv"));
    let e = col(&h, "energy.initial_j");
    let first_best =
        rows[..12].iter().map(|r| (r[e].parse::<f64>().unwrap() - 800.0).abs()).fold(f64::INFINITY, f64::min);
    assert!((value - 800.0).abs() < first_best, "{value} against the first generation's {first_best}");
}

#[test]
fn statistic_errors_name_the_entry() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"max\"\nstatistic=\"p10\"\n", "add a [monte_carlo] table"),
        ("[monte_carlo]\nsamples=2\n[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"max\"\nstatistic=\"fraction_above\"\n", "needs a `threshold`"),
        ("[monte_carlo]\nsamples=2\n[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"max\"\nthreshold=3.0\n", "`threshold` belongs"),
        ("[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"target\"\n", "needs a `value`"),
        ("[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"max\"\nvalue=3.0\n", "`value` is the target"),
        ("[monte_carlo]\nsamples=2\n[[variable]]\nkey=\"belts.force\"\nmin=1.0\nmax=2.0\n[[objective]]\nmetric=\"max_area_m2\"\nsense=\"max\"\nstatistic=\"p07\"\n", "p07"),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, body).unwrap();
        let e = LoadedPlan::read(&path).unwrap_err().to_string();
        assert!(e.contains(want), "case {i}: {e}");
        assert!(e.contains(&format!("bad{i}.toml")), "case {i} names the file: {e}");
    }
}
