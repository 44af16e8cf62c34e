//! Sweeps, Monte Carlo, sharding, resume and optimisation on tiny studies (short
//! flights of small nets: each run takes a fraction of a second).

use netcast_study::record::RunRecord;
use netcast_study::{merge, run_optimize, run_sweep, LoadedPlan, Options, Shard};
use std::path::{Path, PathBuf};

/// The fixed part of every test plan: a 0.2 s flight of a 4 x 4 net.
const TINY: &str = "[set]\nduration = 0.2\n\"net.nodes_per_edge\" = 4\n";

fn plan(dir: &Path, name: &str, body: &str) -> LoadedPlan {
    let path = dir.join(name);
    std::fs::write(&path, format!("{body}\n{TINY}")).unwrap();
    LoadedPlan::read(&path).unwrap()
}

fn quiet() -> Options {
    Options { quiet: true, ..Options::default() }
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const MONTE_CARLO: &str = r#"
name = "launch dispersion"
metrics = ["max_area_m2", "max_tension_n", "effective_time_s", "peak_area_m2", "effective_distance_m"]
[monte_carlo]
samples = 6
seed = 11
[[dispersion]]
key = "pilots.speed.*"
distribution = "normal"
sd = 1.0
[[dispersion]]
key = "pilots.angle.*"
distribution = "uniform"
half_width = 3.0
[[dispersion]]
key = "pilots.azimuth.0"
distribution = "normal"
sd = 2.0
[[dispersion]]
key = "pilots.mass.3"
distribution = "uniform"
min = 0.9
max = 1.1
"#;

#[test]
fn seeded_monte_carlo_gives_the_same_bytes_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(dir.path(), "mc.toml", MONTE_CARLO);
    let one = dir.path().join("one");
    let three = dir.path().join("three");
    let a = run_sweep(&p, &one, &Options { threads: Some(1), ..quiet() }).unwrap();
    let b = run_sweep(&p, &three, &Options { threads: Some(3), ..quiet() }).unwrap();
    assert!(a.complete && b.complete);
    assert_eq!(a.ok, 6);
    let csv = read(one.join("results.csv"));
    assert_eq!(csv, read(three.join("results.csv")));
    assert_eq!(read(one.join("distribution.csv")), read(three.join("distribution.csv")));
    // Columns: run, 4 speeds, 4 angles, 1 azimuth, 1 mass, status, 5 metrics, error.
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(head.len(), 1 + 10 + 1 + 5 + 1, "{head:?}");
    assert_eq!(head[1], "pilots.speed.0");
    assert_eq!(csv.lines().count(), 7);
    // Draws differ between runs and respect their distributions.
    let rows: Vec<Vec<String>> = csv.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    assert_ne!(rows[0][1], rows[1][1]);
    for r in &rows {
        let angle: f64 = r[5].parse().unwrap();
        let mass: f64 = r[10].parse().unwrap();
        assert!((42.0..48.0).contains(&angle) && (0.9..1.1).contains(&mass));
    }
    // Quantiles, and a histogram for each metric.
    let dist = read(one.join("distribution.csv"));
    assert!(dist.starts_with("point,metric,runs,ok,mean,sd,min,p05,p25,p50,p75,p95,max"), "{dist}");
    assert_eq!(dist.lines().count(), 1 + 5);
    for m in ["max_area_m2", "effective_time_s", "peak_area_m2", "effective_distance_m"] {
        assert!(one.join("figures").join(format!("hist_{m}.svg")).exists(), "{m}");
        assert!(one.join("figures").join(format!("hist_{m}.png")).exists(), "{m}");
    }
    // Another seed draws other inputs.
    let q = plan(dir.path(), "mc2.toml", &MONTE_CARLO.replace("seed = 11", "seed = 12"));
    let other = dir.path().join("other");
    run_sweep(&q, &other, &quiet()).unwrap();
    assert_ne!(csv, read(other.join("results.csv")));
}

const GRID: &str = r#"
metrics = ["max_area_m2", "max_tension_n", "max_tension_n.riser"]
[[parameter]]
key = "belts.force"
values = [5.0, 20.0]
[[parameter]]
key = "brake.area_min"
values = [0.1, 0.3, 0.7]
[[parameter]]
key = "integrator.dt"
values = [0.0, 0.01]
"#;

#[test]
fn three_shards_merge_into_the_unsharded_sweep_and_failures_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(dir.path(), "grid.toml", GRID);
    let whole = dir.path().join("whole");
    let w = run_sweep(&p, &whole, &quiet()).unwrap();
    assert_eq!((w.total_runs, w.ok, w.invalid, w.failed), (12, 4, 4, 4));
    let csv = read(whole.join("results.csv"));
    // A refused combination and a blow-up are rows with their error.
    let row = |i: usize| csv.lines().nth(i + 1).unwrap().to_string();
    assert!(row(4).contains(",invalid,") && row(4).contains("brake.area_min"), "{}", row(4));
    assert!(row(1).contains(",failed,") && row(1).contains("energy budget"), "{}", row(1));
    assert!(row(0).contains(",ok,"), "{}", row(0));
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = dir.path().join(format!("shard{k}"));
        let s = run_sweep(&p, &d, &Options { shard: Some(Shard { number: k, count: 3 }), ..quiet() }).unwrap();
        assert_eq!(s.selected, 4);
        assert!(s.complete);
        shards.push(d);
    }
    // A shard's own results.csv holds only its runs.
    assert_eq!(read(shards[1].join("results.csv")).lines().count(), 1 + 4);
    let merged = dir.path().join("merged");
    // Two of three shards are not the whole sweep.
    let e = merge(&shards[..2], &merged, &quiet()).unwrap_err().to_string();
    assert!(e.contains("4 of 12 runs are missing"), "{e}");
    merge(&shards, &merged, &quiet()).unwrap();
    assert_eq!(read(merged.join("results.csv")), csv);
    // The same figures as the unsharded sweep (SVG text is deterministic).
    assert_eq!(
        read(merged.join("figures/max_area_m2_vs_belts_force.svg")),
        read(whole.join("figures/max_area_m2_vs_belts_force.svg"))
    );
    // A shard folder reused for another slice is refused.
    let e = run_sweep(&p, &shards[0], &Options { shard: Some(Shard { number: 2, count: 3 }), ..quiet() }).unwrap_err();
    assert!(e.to_string().contains("shard 1/3"), "{e}");
    // Another plan into a used folder is refused.
    let q = plan(dir.path(), "other.toml", &GRID.replace("20.0", "21.0"));
    let e = run_sweep(&q, &whole, &quiet()).unwrap_err().to_string();
    assert!(e.contains("another study"), "{e}");
}

/// Slices of one sweep (the same runs) whose plans differ in what they describe
/// (here the metrics) are refused by name: the message said "another study" and
/// showed the same fingerprint twice.
#[test]
fn merge_names_what_differs_between_slices_of_the_same_runs() {
    let dir = tempfile::tempdir().unwrap();
    let body = "metrics = [\"max_area_m2\"]\n[[parameter]]\nkey = \"belts.force\"\nvalues = [5.0, 20.0]\n";
    let p = plan(dir.path(), "a.toml", body);
    let q = plan(dir.path(), "b.toml", &body.replace("[\"max_area_m2\"]", "[\"max_area_m2\", \"max_tension_n\"]"));
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    run_sweep(&p, &one, &Options { shard: Some(Shard { number: 1, count: 2 }), ..quiet() }).unwrap();
    run_sweep(&q, &two, &Options { shard: Some(Shard { number: 2, count: 2 }), ..quiet() }).unwrap();
    let e = merge(&[one.clone(), two.clone()], &dir.path().join("m"), &quiet()).unwrap_err().to_string();
    assert!(e.contains("holds the runs of the study in"), "{e}");
    assert!(e.contains("`metrics` [\"max_area_m2\",\"max_tension_n\"] against [\"max_area_m2\"]"), "{e}");
    assert!(!e.contains("another study"), "{e}");
    // The slice run again with the first plan merges.
    let again = dir.path().join("again");
    run_sweep(&p, &again, &Options { shard: Some(Shard { number: 2, count: 2 }), ..quiet() }).unwrap();
    merge(&[one, again], &dir.path().join("m"), &quiet()).unwrap();
}

#[test]
fn a_stopped_sweep_resumes_and_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let body = "[[parameter]]\nkey = \"belts.force\"\nmin = 4.0\nmax = 24.0\ncount = 6\n\
                [[parameter]]\nkey = \"brake.force\"\nvalues = [0.0, 2.0]\n";
    let p = plan(dir.path(), "grid.toml", body);
    let full = dir.path().join("full");
    run_sweep(&p, &full, &quiet()).unwrap();
    let part = dir.path().join("part");
    let a = run_sweep(&p, &part, &Options { limit: Some(5), ..quiet() }).unwrap();
    assert!(!a.complete);
    assert_eq!((a.ran, a.reused), (5, 0));
    // A run record that a kill cut short is only a temporary file: it is ignored.
    std::fs::write(part.join("runs").join(".tmp-999-r000007.json"), "{\"index\": 7, \"trunc").unwrap();
    let b = run_sweep(&p, &part, &quiet()).unwrap();
    assert!(b.complete);
    assert_eq!((b.ran, b.reused), (7, 5));
    assert_eq!(read(part.join("results.csv")), read(full.join("results.csv")));
    assert!(!part.join("runs").join(".tmp-999-r000007.json").exists());
    // A 2-D grid of numbers has heat maps.
    assert!(full.join("figures/heatmap_max_area_m2.svg").exists());
    assert!(full.join("figures/heatmap_max_tension_n.png").exists());
    // Once done, the same command runs nothing.
    let c = run_sweep(&p, &part, &quiet()).unwrap();
    assert_eq!((c.ran, c.reused), (0, 12));
    assert_eq!(RunRecord::load_all(&part.join("runs")).unwrap().len(), 12);
}

#[test]
fn sobol_and_latin_hypercube_sweeps_run() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["sobol", "lhs"] {
        // A Sobol sample takes no seed (it is refused): the Latin hypercube does.
        let seed = if method == "lhs" { "seed = 3\n" } else { "" };
        let body = format!(
            "metrics = [\"max_area_m2\"]\n[sample]\nmethod = \"{method}\"\ncount = 4\n{seed}\
             [[parameter]]\nkey = \"belts.force\"\nmin = 2.0\nmax = 30.0\n\
             [[parameter]]\nkey = \"belts.l1_fraction\"\nmin = 0.05\nmax = 0.5\n"
        );
        let p = plan(dir.path(), &format!("{method}.toml"), &body);
        let out = dir.path().join(method);
        let o = run_sweep(&p, &out, &quiet()).unwrap();
        assert_eq!((o.total_runs, o.ok), (4, 4));
        assert!(out.join("figures/max_area_m2_vs_belts_l1_fraction.svg").exists());
    }
}

const OPTIMIZE: &str = r#"
name = "tiny optimisation"
[[variable]]
key = "belts.force"
min = 2.0
max = 30.0
[[variable]]
key = "brake.area_min"
min = 0.0
max = 0.8
[[variable]]
key = "brake.area_max"
min = 0.3
max = 1.0
[[objective]]
metric = "max_area_m2"
sense = "max"
[[objective]]
metric = "max_tension_n"
sense = "min"
[[constraint]]
metric = "energy.closure_rel"
max = 0.01
[optimizer]
population = 6
generations = 3
seed = 5
"#;

#[test]
fn optimisation_writes_the_pareto_set_and_best_scenarios_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(dir.path(), "opt.toml", OPTIMIZE);
    let out = dir.path().join("opt");
    let a = run_optimize(&p, &out, &quiet()).unwrap();
    assert!(a.complete);
    assert_eq!((a.evaluations, a.ran), (18, 18));
    assert!(!a.pareto.is_empty());
    let pareto = read(out.join("pareto.csv"));
    assert!(
        pareto.starts_with(
            "run,generation,belts.force,brake.area_min,brake.area_max,max_area_m2,max_tension_n,energy.closure_rel"
        ),
        "{pareto}"
    );
    assert_eq!(pareto.lines().count(), 1 + a.pareto.len());
    let results = read(out.join("results.csv"));
    assert_eq!(results.lines().count(), 19);
    assert!(out.join("figures/pareto_max_tension_n_vs_max_area_m2.svg").exists());
    // The best scenario of each objective is a full, valid scenario file.
    assert_eq!(a.best.len(), 2);
    for (metric, run, value, path) in &a.best {
        let text = read(path.clone());
        let s: netcast_core::Scenario = toml::from_str(&text).unwrap();
        s.validate().unwrap();
        assert_eq!(s.net.nodes_per_edge, 4);
        // Running it again gives the recorded value.
        let again = netcast_core::Simulation::new(&s).unwrap().run().unwrap();
        let summary = serde_json::to_value(&again.summary).unwrap();
        assert_eq!(netcast_study::metrics::value(&summary, metric), Some(*value), "{metric} of run {run}");
    }
    // Infeasible draws (area_min >= area_max) are recorded, not fatal.
    let invalid = results.lines().filter(|l| l.contains(",invalid,")).count();
    eprintln!("{invalid} of 18 evaluations refused by validate()");
    // Stopped and resumed, the search replays to the same end.
    let part = dir.path().join("part");
    let b = run_optimize(&p, &part, &Options { limit: Some(7), ..quiet() }).unwrap();
    assert!(!b.complete);
    let c = run_optimize(&p, &part, &quiet()).unwrap();
    assert!(c.complete);
    assert_eq!((c.reused, c.ran), (7, 11));
    assert_eq!(read(part.join("pareto.csv")), pareto);
    assert_eq!(read(part.join("results.csv")), results);
}

#[test]
fn plan_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "[[objective]]\nmetric = \"effective_time_s\"\nsense = \"maximum\"\n").unwrap();
    let e = LoadedPlan::read(&path).unwrap_err().to_string();
    assert!(e.contains("sense") && e.contains("maximum") && e.contains("bad.toml"), "{e}");
    std::fs::write(&path, "[[variable]]\nkey = \"brake.force\"\nmin = 3.0\nmax = 1.0\n").unwrap();
    let e = LoadedPlan::read(&path).unwrap_err().to_string();
    assert!(e.contains("variable[0]") && e.contains("min < max"), "{e}");
    std::fs::write(&path, "base = \"nowhere.toml\"\n").unwrap();
    let e = LoadedPlan::read(&path).unwrap_err().to_string();
    assert!(e.contains("`base`") && e.contains("nowhere.toml"), "{e}");
    // A base whose list is longer than its key's was flown with the extra
    // elements dropped unsaid; it is refused as `netcast run` refuses it.
    std::fs::write(dir.path().join("long.toml"), "[environment]\nwind = [0, 0, 0, 1]\n").unwrap();
    std::fs::write(&path, "base = \"long.toml\"\n").unwrap();
    let e = LoadedPlan::read(&path).unwrap_err().to_string();
    assert!(e.contains("`base`: ") && e.contains("long.toml:2:18: key `environment.wind`: invalid length 4"), "{e}");
    // A sweep plan given to optimize, and an optimisation plan given to sweep.
    let p = plan(dir.path(), "opt.toml", OPTIMIZE);
    let e = run_sweep(&p, &dir.path().join("x"), &quiet()).unwrap_err().to_string();
    assert!(e.contains("optimize"), "{e}");
    let p = plan(dir.path(), "grid.toml", GRID);
    let e = run_optimize(&p, &dir.path().join("y"), &quiet()).unwrap_err().to_string();
    assert!(e.contains("[[variable]]"), "{e}");
}

/// The header of a CSV file and its rows, as cells.
fn table(p: PathBuf) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read(p);
    let mut lines = text.lines().map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    let head = lines.next().unwrap();
    (head, lines.collect())
}

fn assert_unique(head: &[String]) {
    for (i, c) in head.iter().enumerate() {
        assert!(!head[..i].contains(c), "column `{c}` twice: {head:?}");
    }
}

#[test]
fn a_dispersion_of_a_swept_key_has_a_column_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    // The draws of pilots.speed.0 scatter about each swept value: the parameter's
    // column is the swept value, `pilots.speed.0 (drawn)` the value flown.
    let body = "metrics = [\"max_area_m2\"]\n[[parameter]]\nkey = \"pilots.speed.0\"\nvalues = [18.0, 22.0]\n\
                [monte_carlo]\nsamples = 3\nseed = 4\n[[dispersion]]\nkey = \"pilots.speed.*\"\n\
                distribution = \"normal\"\nsd = 0.5\n";
    let p = plan(dir.path(), "swept.toml", body);
    let whole = dir.path().join("whole");
    run_sweep(&p, &whole, &quiet()).unwrap();
    let (head, rows) = table(whole.join("results.csv"));
    assert_unique(&head);
    assert_eq!(
        &head[..7],
        [
            "run",
            "pilots.speed.0",
            "pilots.speed.0 (drawn)",
            "pilots.speed.1",
            "pilots.speed.2",
            "pilots.speed.3",
            "status"
        ]
    );
    for (r, row) in rows.iter().enumerate() {
        let swept: f64 = row[1].parse().unwrap();
        let drawn: f64 = row[2].parse().unwrap();
        assert_eq!(swept, if r < 3 { 18.0 } else { 22.0 }, "run {r}: {row:?}");
        assert!(drawn != swept && (drawn - swept).abs() < 3.0, "run {r}: {row:?}");
    }
    // The same draw about each point (common random numbers).
    let d = |r: usize| rows[r][2].parse::<f64>().unwrap();
    assert!((d(3) - d(0) - 4.0).abs() < 1e-9);
    // The record names its inputs as the columns do; the statistics name the point by its swept value.
    let rec = RunRecord::load(&whole.join("runs"), 4).unwrap();
    assert_eq!(rec.inputs[0], ("pilots.speed.0".to_string(), "22.0".to_string()));
    assert_eq!(rec.inputs[1].0, "pilots.speed.0 (drawn)");
    let (dhead, drows) = table(whole.join("distribution.csv"));
    assert_unique(&dhead);
    assert_eq!(&dhead[..3], ["point", "pilots.speed.0", "metric"]);
    assert_eq!((drows[0][1].as_str(), drows[1][1].as_str()), ("18.0", "22.0"));
    let hist = read(whole.join("figures/hist_max_area_m2_point1.svg"));
    assert!(hist.contains("pilots.speed.0 = 22.0"), "the histogram's title names its point");
    // Shards merge into the same table.
    let mut shards = Vec::new();
    for k in 1..=2 {
        let d = dir.path().join(format!("shard{k}"));
        run_sweep(&p, &d, &Options { shard: Some(Shard { number: k, count: 2 }), ..quiet() }).unwrap();
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    merge(&shards, &merged, &quiet()).unwrap();
    assert_eq!(read(merged.join("results.csv")), read(whole.join("results.csv")));
    assert_eq!(read(merged.join("distribution.csv")), read(whole.join("distribution.csv")));
    // A record written with the key twice (before the draw had a name of its own)
    // is read as written now: the study resumes from it to the same table.
    let path = whole.join("runs/r000004.json");
    let text = read(path.clone()).replace("pilots.speed.0 (drawn)", "pilots.speed.0");
    std::fs::write(&path, text).unwrap();
    std::fs::remove_file(whole.join("results.csv")).unwrap();
    let again = run_sweep(&p, &whole, &quiet()).unwrap();
    assert_eq!(again.ran, 0);
    assert_eq!(read(whole.join("results.csv")), read(merged.join("results.csv")));
}

#[test]
fn a_dispersion_of_a_varied_key_has_a_column_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let body = "metrics = [\"max_area_m2\"]\n[[variable]]\nkey = \"pilots.speed.0\"\nmin = 18.0\nmax = 22.0\n\
                [[objective]]\nmetric = \"max_area_m2\"\nsense = \"max\"\n\
                [optimizer]\npopulation = 4\ngenerations = 1\nseed = 1\n\
                [monte_carlo]\nsamples = 2\nseed = 3\n[[dispersion]]\nkey = \"pilots.speed.0\"\n\
                distribution = \"normal\"\nsd = 0.5\n";
    let p = plan(dir.path(), "opt.toml", body);
    let out = dir.path().join("opt");
    run_optimize(&p, &out, &quiet()).unwrap();
    let (head, rows) = table(out.join("flights.csv"));
    assert_unique(&head);
    assert_eq!(&head[..5], ["run", "generation", "pilots.speed.0", "pilots.speed.0 (drawn)", "status"]);
    assert_eq!(rows[0][2], rows[1][2], "a candidate's value in each of its draws");
    assert_ne!(rows[0][2], rows[0][3]);
    for f in ["results.csv", "pareto.csv"] {
        assert_unique(&table(out.join(f)).0);
    }
}

#[test]
fn a_monte_carlo_plan_of_one_sample_has_its_distribution_and_histograms() {
    let dir = tempfile::tempdir().unwrap();
    let body = "metrics = [\"max_area_m2\"]\n[[parameter]]\nkey = \"belts.force\"\nvalues = [4.0, 8.0]\n\
                [monte_carlo]\nsamples = 1\nseed = 2\n[[dispersion]]\nkey = \"pilots.speed.2\"\n\
                distribution = \"normal\"\nsd = 0.5\n";
    let p = plan(dir.path(), "one.toml", body);
    let out = dir.path().join("one");
    run_sweep(&p, &out, &quiet()).unwrap();
    let (head, rows) = table(out.join("distribution.csv"));
    assert_eq!(&head[..6], ["point", "belts.force", "metric", "runs", "ok", "mean"]);
    assert_eq!(rows.len(), 2);
    let (rh, rr) = table(out.join("results.csv"));
    let area = rh.iter().position(|c| c == "max_area_m2").unwrap();
    for (point, row) in rows.iter().enumerate() {
        assert_eq!(&row[3..5], ["1", "1"], "{row:?}");
        assert_eq!(row[5], rr[point][area], "the mean of one draw is the draw");
    }
    assert!(out.join("figures/hist_max_area_m2_point1.svg").exists());
    // A plan without [monte_carlo] has none.
    let q = plan(
        dir.path(),
        "grid.toml",
        "metrics = [\"max_area_m2\"]\n[[parameter]]\nkey = \"belts.force\"\nvalues = [4.0]\n",
    );
    let grid = dir.path().join("grid");
    run_sweep(&q, &grid, &quiet()).unwrap();
    assert!(!grid.join("distribution.csv").exists());
    assert!(!grid.join("figures/hist_max_area_m2.svg").exists());
}
