//! Multi-objective optimisation of a scenario's controls with NSGA-II.
//!
//! The plan's `[[variable]]` entries are the decision variables (dotted keys with
//! `min` and `max`), its `[[objective]]` entries the metrics to maximise or
//! minimise, its `[[constraint]]` entries bounds on metrics (Deb's constrained
//! domination: the violation is the sum of how far each bound is missed). A run
//! whose inputs are refused (say `brake.area_min >= brake.area_max`) or whose
//! simulation fails is recorded and counts as infeasible, worse than any run that
//! ended. Every evaluation is a run record, so a killed optimisation resumes: the
//! search is replayed from the seed and the stored runs, and only the missing
//! runs are run.
//!
//! An objective with `sense = "target"` and `value = X` minimises `|metric - X|`
//! (calibration against a published or measured figure).
//!
//! **Robust optimisation.** With a `[monte_carlo]` table every candidate is flown
//! over `samples` draws (the scenario's launch scatter, or the plan's
//! `[[dispersion]]`), the same draws for every candidate (common random numbers),
//! and each objective and constraint reads a `statistic` of its metric over the
//! draws (default the mean; [`Statistic`]). A candidate with a draw that was
//! refused or failed is infeasible. `runs/` keeps every flight (so a killed search
//! resumes) and `flights.csv` lists them; `results.csv` has one row per candidate
//! with every statistic of every metric.
//!
//! The output folder holds `study.json`, `runs/`, `results.csv` (every
//! candidate, with its generation), `pareto.csv` (the non-dominated feasible
//! candidates of all evaluated), `figures/pareto_*` and `best_<metric>.toml` for each
//! objective: the full scenario of the best feasible candidate, ready for `netcast run`.

use crate::error::{Error, Result};
use crate::figures;
use crate::nsga2::{self, Evaluation};
use crate::plan::{apply, Assignment, LoadedPlan, RunSpec, Sense, Statistic};
use crate::record::{fingerprint, fnv1a, write_atomic, RunRecord, Status};
use crate::runner::{
    cell, execute, number, prepare, worker_pool, write_results, write_table, Options, ResultsTable, StudyInfo,
};
use std::path::{Path, PathBuf};

/// What an optimisation did.
#[derive(Clone, Debug)]
pub struct OptimizeOutcome {
    /// The output folder.
    pub out: PathBuf,
    /// Evaluations in the whole search.
    pub evaluations: usize,
    /// Evaluations found already done and reused.
    pub reused: usize,
    /// Evaluations run now.
    pub ran: usize,
    /// Whether the search ran to its end (false when `limit` stopped it).
    pub complete: bool,
    /// Runs in the Pareto set (feasible, non-dominated among all evaluated).
    pub pareto: Vec<usize>,
    /// For each objective: its metric, the best run, its value and its scenario file.
    pub best: Vec<(String, usize, f64, PathBuf)>,
    /// The table of `results.csv` (every evaluation so far), as written.
    pub results: ResultsTable,
}

enum Stop {
    Error(Error),
    Limit,
}

/// The NSGA-II settings of a plan.
pub fn settings(plan: &LoadedPlan) -> nsga2::Settings {
    let o = plan.plan.optimizer.clone().unwrap_or_default();
    nsga2::Settings {
        population: o.population.div_ceil(2) * 2,
        generations: o.generations,
        seed: o.seed,
        crossover_probability: o.crossover_probability,
        crossover_eta: o.crossover_eta,
        mutation_probability: o.mutation_probability,
        mutation_eta: o.mutation_eta,
    }
}

/// One candidate of the search: its inputs, and the value of every column that
/// describes it (each metric, or each statistic of each metric over its draws).
#[derive(Clone, Debug)]
pub struct Candidate {
    /// Its number in the search (0-based), the row of results.csv.
    pub index: usize,
    /// Its generation and variables, as results.csv shows them.
    pub inputs: Vec<(String, String)>,
    /// Flights that ended well, of its draws.
    pub flights_ok: usize,
    /// Its draws (1 without `[monte_carlo]`).
    pub flights: usize,
    /// Value by column name: `metric` (one flight) or `metric.statistic`.
    pub values: std::collections::BTreeMap<String, f64>,
}

impl Candidate {
    /// The candidate of a run's records (one per draw); `columns` the statistics
    /// columns (see [`candidate_columns`]).
    pub fn of(plan: &LoadedPlan, index: usize, inputs: Vec<(String, String)>, records: &[RunRecord]) -> Candidate {
        let mc = plan.plan.monte_carlo.is_some();
        let ok: Vec<&RunRecord> = records.iter().filter(|r| r.status == Status::Ok).collect();
        let mut values = std::collections::BTreeMap::new();
        if ok.len() == records.len() {
            for (column, metric, statistic, threshold) in candidate_columns(plan) {
                let v: Vec<f64> = ok.iter().map(|r| r.metric(&metric).unwrap_or(f64::NAN)).collect();
                let value = match statistic {
                    None if !mc => v[0],
                    s if v.iter().all(|x| x.is_finite()) => s.unwrap_or(Statistic::Mean).of(&v, threshold),
                    _ => f64::NAN,
                };
                values.insert(column, value);
            }
        }
        Candidate { index, inputs, flights_ok: ok.len(), flights: records.len(), values }
    }

    /// The value of a column (NaN where it is missing: a failed candidate).
    pub fn value(&self, column: &str) -> f64 {
        self.values.get(column).copied().unwrap_or(f64::NAN)
    }
}

/// The columns that describe a candidate, with their metric, statistic and
/// threshold: each kept metric (one flight), or each of [`Statistic::COLUMNS`] of
/// each kept metric, then the objectives' and constraints' own statistics that are
/// not among them (a `fraction_above`).
pub fn candidate_columns(plan: &LoadedPlan) -> Vec<(String, String, Option<Statistic>, Option<f64>)> {
    let p = &plan.plan;
    let mc = p.monte_carlo.is_some();
    let mut out = Vec::new();
    for m in &plan.metrics {
        if mc {
            for s in Statistic::COLUMNS {
                out.push((crate::plan::statistic_column(m, Some(s), None), m.clone(), Some(s), None));
            }
        } else {
            out.push((m.clone(), m.clone(), None, None));
        }
    }
    let extra = p
        .objective
        .iter()
        .map(|o| (o.column(mc), o.metric.clone(), o.statistic(mc), o.threshold))
        .chain(p.constraint.iter().map(|c| (c.column(mc), c.metric.clone(), c.statistic(mc), c.threshold)));
    for e in extra {
        if !out.iter().any(|(c, ..)| *c == e.0) {
            out.push(e);
        }
    }
    out
}

/// The objectives (minimised) and violation of a candidate.
pub fn evaluation(plan: &LoadedPlan, c: &Candidate) -> Evaluation {
    let p = &plan.plan;
    let mc = p.monte_carlo.is_some();
    if c.flights_ok < c.flights {
        return Evaluation::failed(p.objective.len());
    }
    let mut objectives = Vec::new();
    for o in &p.objective {
        let v = c.value(&o.column(mc));
        if !v.is_finite() {
            return Evaluation::failed(p.objective.len());
        }
        objectives.push(match o.sense {
            Sense::Max => -v,
            Sense::Min => v,
            Sense::Target => (v - o.value.expect("checked at load")).abs(),
        });
    }
    let mut violation = 0.0;
    for k in &p.constraint {
        let v = c.value(&k.column(mc));
        if v.is_finite() {
            violation += k.max.map_or(0.0, |m| (v - m).max(0.0)) + k.min.map_or(0.0, |m| (m - v).max(0.0));
        } else {
            violation = f64::INFINITY;
        }
    }
    Evaluation { objectives, violation }
}

/// Runs the optimisation of a plan into `out`. See the module documentation.
pub fn run_optimize(plan: &LoadedPlan, out: &Path, opts: &Options) -> Result<OptimizeOutcome> {
    let p = &plan.plan;
    let err = |message: &str| Error::Plan { path: plan.path.clone(), message: message.to_string() };
    if p.variable.is_empty() || p.objective.is_empty() {
        return Err(err("an optimisation needs [[variable]] and [[objective]] entries"));
    }
    if !p.parameter.is_empty() || !p.case.is_empty() || p.sample.is_some() {
        return Err(err("an optimisation plan takes no [[parameter]], [[case]] or [sample]: use `sweep`"));
    }
    if opts.shard.is_some() {
        return Err(crate::shard::optimize_runs_on_one_node());
    }
    let s = settings(plan);
    let mc = p.monte_carlo.is_some();
    let (samples, draw_keys, draws) = plan.draws();
    let bounds: Vec<(f64, f64)> = p.variable.iter().map(|v| (v.min, v.max)).collect();
    let base_json = serde_json::to_string(&plan.base).expect("a scenario serialises");
    let described = format!(
        "{base_json}\n{}\n{}\n{}\n{:?}{}",
        serde_json::to_string(&p.variable).expect("serialises"),
        serde_json::to_string(&p.objective).expect("serialises"),
        serde_json::to_string(&p.constraint).expect("serialises"),
        s,
        match &p.monte_carlo {
            None => String::new(),
            Some(m) => format!(
                "\n{}\n{}",
                serde_json::to_string(m).expect("serialises"),
                serde_json::to_string(&p.dispersion).expect("serialises")
            ),
        }
    );
    let mut columns = vec!["generation".to_string()];
    columns.extend(p.variable.iter().map(|v| v.key.clone()));
    let candidate_inputs = columns.clone();
    columns.extend(draw_keys.iter().cloned());
    // A draw of a varied key is named `KEY (drawn)`: the key's column holds the candidate's value.
    let columns = crate::record::column_names(columns.iter().map(String::as_str));
    let dispersion_columns = columns[candidate_inputs.len()..].to_vec();
    let candidates = s.population * s.generations;
    let info = StudyInfo {
        netcast_version: netcast_core::VERSION.to_string(),
        kind: "optimize".into(),
        name: p.name.clone(),
        fingerprint: format!("{:016x}", fnv1a(described.as_bytes())),
        total_runs: candidates * samples,
        shard: None,
        columns,
        parameter_columns: p.variable.iter().map(|v| v.key.clone()).collect(),
        dispersion_columns,
        metrics: plan.metrics.clone(),
        points: candidates,
        samples,
        grid2: None,
        saltelli: None,
    };
    let pool = worker_pool(opts)?;
    let _lock = prepare(out, &info)?;
    if !opts.quiet {
        let draws_note = if mc { format!(" x {samples} draws") } else { String::new() };
        eprintln!(
            "optimize {}: NSGA-II, population {} x {}{draws_note} = {} into {}",
            plan.path.display(),
            s.population,
            crate::count(s.generations, "generation"),
            crate::count(info.total_runs, "run"),
            out.display()
        );
    }
    let runs_dir = out.join("runs");
    let (mut reused, mut ran) = (0usize, 0usize);
    let mut budget = opts.limit;
    // The runs of candidate `c` (its draws, in draw order) and its inputs.
    let specs_of = |c: usize, x: &[f64]| -> Vec<RunSpec> {
        let mut head =
            vec![Assignment { key: "generation".into(), value: toml::Value::Integer((c / s.population) as i64) }];
        head.extend(
            p.variable.iter().zip(x).map(|(v, &x)| Assignment { key: v.key.clone(), value: toml::Value::Float(x) }),
        );
        let mut nominal = plan.base.clone();
        // A refused value makes every draw a refused run, recorded as such.
        let _ = apply(&mut nominal, &head);
        plan.draw_inputs(&nominal, &draw_keys, &draws)
            .into_iter()
            .take(samples)
            .enumerate()
            .map(|(d, inputs)| {
                let mut assignments = head.clone();
                assignments.extend(inputs);
                RunSpec { index: c * samples + d, point: c, assignments, overrides: Vec::new() }
            })
            .collect()
    };
    let inputs_of = |spec: &RunSpec| -> Vec<(String, String)> {
        crate::record::inputs(&spec.assignments[..candidate_inputs.len()])
    };
    let result = nsga2::run(&bounds, &s, |first, xs| {
        let specs: Vec<RunSpec> = xs.iter().enumerate().flat_map(|(k, x)| specs_of(first + k, x)).collect();
        let fps: Vec<String> = specs.iter().map(|r| fingerprint(&base_json, r)).collect();
        let mut o = opts.clone();
        o.limit = budget;
        let (records, r, n) =
            execute(&plan.base, &specs, &fps, &runs_dir, (&o, &pool), (first * samples, info.total_runs))
                .map_err(Stop::Error)?;
        reused += r;
        ran += n;
        budget = budget.map(|b| b - n);
        let records: Vec<RunRecord> = records.into_iter().collect::<Option<Vec<_>>>().ok_or(Stop::Limit)?;
        Ok(records
            .chunks(samples)
            .zip(specs.chunks(samples))
            .enumerate()
            .map(|(k, (recs, sp))| evaluation(plan, &Candidate::of(plan, first + k, inputs_of(&sp[0]), recs)))
            .collect())
    });
    let outcome = match result {
        Ok(o) => o,
        Err(Stop::Error(e)) => return Err(e),
        Err(Stop::Limit) => {
            let done: Vec<RunRecord> = RunRecord::load_all(&runs_dir)?.into_values().collect();
            // The flights so far (a candidate's statistics need all its draws).
            let file = if mc { "flights.csv" } else { "results.csv" };
            let results = write_results(&out.join(file), &info, &done)?;
            return Ok(OptimizeOutcome {
                out: out.to_path_buf(),
                evaluations: candidates,
                reused,
                ran,
                complete: false,
                pareto: Vec::new(),
                best: Vec::new(),
                results,
            });
        }
    };
    // Every flight, from disk, in run order; then the candidates.
    let records: Vec<RunRecord> = (0..info.total_runs)
        .map(|i| {
            RunRecord::load(&runs_dir, i)
                .ok_or_else(|| Error::Mismatch(format!("run {i} vanished from {}", runs_dir.display())))
        })
        .collect::<Result<_>>()?;
    let all: Vec<Candidate> = outcome
        .evaluated
        .iter()
        .enumerate()
        .map(|(c, ind)| {
            let specs = specs_of(c, &ind.x);
            Candidate::of(plan, c, inputs_of(&specs[0]), &records[c * samples..(c + 1) * samples])
        })
        .collect();
    let results = if mc {
        write_results(&out.join("flights.csv"), &info, &records)?;
        let table = candidates_table(plan, &candidate_inputs, &all);
        write_table(&out.join("results.csv"), &table)?;
        table
    } else {
        write_results(&out.join("results.csv"), &info, &records)?
    };
    let evals: Vec<Evaluation> = outcome.evaluated.iter().map(|i| i.eval.clone()).collect();
    let refs: Vec<&Evaluation> = evals.iter().collect();
    let mut pareto = nsga2::pareto_set(&refs);
    // A point evaluated twice (a child equal to its parent) is listed once.
    let xs: Vec<&Vec<f64>> = outcome.evaluated.iter().map(|i| &i.x).collect();
    pareto.retain(|&i| !(0..i).any(|j| xs[j] == xs[i]));
    pareto.sort_by(|&a, &b| evals[a].objectives[0].total_cmp(&evals[b].objectives[0]).then(a.cmp(&b)));
    write_pareto(&out.join("pareto.csv"), plan, &candidate_inputs, &all, &pareto)?;
    if !opts.no_figures {
        pareto_figures(&out.join("figures"), plan, &all, &evals, &pareto)?;
    }
    let mut best = Vec::new();
    for (k, o) in p.objective.iter().enumerate() {
        let Some(i) = (0..evals.len())
            .filter(|&i| evals[i].feasible())
            .min_by(|&a, &b| evals[a].objectives[k].total_cmp(&evals[b].objectives[k]).then(a.cmp(&b)))
        else {
            continue;
        };
        let mut scenario = plan.base.clone();
        let specs = specs_of(i, &outcome.evaluated[i].x);
        apply(&mut scenario, &specs[0].assignments[..candidate_inputs.len()]).map_err(|e| err(&e))?;
        let column = o.column(mc);
        let value = all[i].value(&column);
        let path = out.join(format!("best_{}.toml", figures::stem(&column)));
        let sense = match o.sense {
            Sense::Max => "max".to_string(),
            Sense::Min => "min".to_string(),
            Sense::Target => format!("target {}", o.value.unwrap_or(f64::NAN)),
        };
        let mut text = format!(
            "# netcast optimize: the best feasible candidate for {sense} {column} = {value}\n# (candidate {i}, generation {}{}; plan {})\n",
            i / s.population,
            if mc { format!(", over {samples} draws") } else { String::new() },
            plan.path.display()
        );
        for (key, v) in &all[i].inputs {
            if key != "generation" {
                text.push_str(&format!("# {key} = {v}\n"));
            }
        }
        text.push('\n');
        text.push_str(&toml::to_string(&scenario).map_err(|e| Error::write(&path, e))?);
        write_atomic(&path, text.as_bytes())?;
        best.push((column, i, value, path));
    }
    let pareto_runs: Vec<usize> = pareto.iter().map(|&i| outcome.evaluated[i].id).collect();
    Ok(OptimizeOutcome {
        out: out.to_path_buf(),
        evaluations: candidates,
        reused,
        ran,
        complete: true,
        pareto: pareto_runs,
        best,
        results,
    })
}

/// results.csv of a Monte Carlo optimisation: one row per candidate, its inputs,
/// its flights, and every column of [`candidate_columns`].
fn candidates_table(plan: &LoadedPlan, inputs: &[String], all: &[Candidate]) -> ResultsTable {
    let stats = candidate_columns(plan);
    let mut columns = vec!["candidate".to_string()];
    columns.extend(inputs.iter().cloned());
    columns.extend(["flights".to_string(), "flights_ok".to_string()]);
    columns.extend(stats.iter().map(|c| c.0.clone()));
    let rows = all
        .iter()
        .map(|c| {
            let mut row = vec![c.index.to_string()];
            row.extend(
                inputs
                    .iter()
                    .map(|k| c.inputs.iter().find(|(key, _)| key == k).map_or(String::new(), |(_, v)| cell(v))),
            );
            row.extend([c.flights.to_string(), c.flights_ok.to_string()]);
            row.extend(stats.iter().map(|col| number(c.values.get(&col.0).copied())));
            row
        })
        .collect();
    ResultsTable { columns, rows }
}

fn write_pareto(path: &Path, plan: &LoadedPlan, inputs: &[String], all: &[Candidate], set: &[usize]) -> Result<()> {
    let p = &plan.plan;
    let mc = p.monte_carlo.is_some();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec![if mc { "candidate" } else { "run" }.to_string()];
    head.extend(inputs.iter().cloned());
    let mut shown: Vec<String> = p.objective.iter().map(|o| o.column(mc)).collect();
    for c in &p.constraint {
        if !shown.contains(&c.column(mc)) {
            shown.push(c.column(mc));
        }
    }
    for (column, ..) in candidate_columns(plan) {
        if !shown.contains(&column) {
            shown.push(column);
        }
    }
    head.extend(shown.iter().cloned());
    w.write_record(&head).map_err(|e| Error::write(path, e))?;
    for &i in set {
        let c = &all[i];
        let mut row = vec![c.index.to_string()];
        for k in inputs {
            row.push(c.inputs.iter().find(|(key, _)| key == k).map_or(String::new(), |(_, v)| cell(v)));
        }
        row.extend(shown.iter().map(|m| number(c.values.get(m).copied())));
        w.write_record(&row).map_err(|e| Error::write(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| Error::write(path, e))?;
    write_atomic(path, &bytes)
}

fn pareto_figures(dir: &Path, plan: &LoadedPlan, all: &[Candidate], evals: &[Evaluation], set: &[usize]) -> Result<()> {
    let obj = &plan.plan.objective;
    let mc = plan.plan.monte_carlo.is_some();
    let col: Vec<String> = obj.iter().map(|o| o.column(mc)).collect();
    let get = |i: usize, a: usize| Some(all[i].value(&col[a])).filter(|v| v.is_finite());
    let pick = |i: usize, a: usize, b: usize| -> Option<(f64, f64)> { Some((get(i, a)?, get(i, b)?)) };
    let arrow = |o: &crate::plan::Objective| match o.sense {
        Sense::Max => "(max)".to_string(),
        Sense::Min => "(min)".to_string(),
        Sense::Target => format!("(target {})", o.value.unwrap_or(f64::NAN)),
    };
    if obj.len() == 1 {
        // One objective: its value over the evaluations.
        let all_pts: Vec<(f64, f64)> =
            (0..all.len()).filter(|&i| evals[i].feasible()).filter_map(|i| Some((i as f64, get(i, 0)?))).collect();
        let front: Vec<(f64, f64)> = set.iter().filter_map(|&i| Some((i as f64, get(i, 0)?))).collect();
        let title = format!("{} over the search", col[0]);
        let x = if mc { "candidate" } else { "run" };
        return figures::pareto(dir, "pareto", &title, (x, &col[0]), &all_pts, &front, false);
    }
    for a in 0..obj.len() {
        for b in a + 1..obj.len() {
            let all_pts: Vec<(f64, f64)> =
                (0..all.len()).filter(|&i| evals[i].feasible()).filter_map(|i| pick(i, a, b)).collect();
            let front: Vec<(f64, f64)> = set.iter().filter_map(|&i| pick(i, a, b)).collect();
            let stem = format!("pareto_{}_vs_{}", figures::stem(&col[b]), figures::stem(&col[a]));
            let title = if obj.len() == 2 {
                "Pareto front".to_string()
            } else {
                format!("Pareto set, objectives {} and {}", a + 1, b + 1)
            };
            let x = format!("{} {}", col[a], arrow(&obj[a]));
            let y = format!("{} {}", col[b], arrow(&obj[b]));
            figures::pareto(dir, &stem, &title, (&x, &y), &all_pts, &front, obj.len() == 2)?;
        }
    }
    Ok(())
}
