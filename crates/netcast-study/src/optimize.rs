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
//! The output folder holds `study.json`, `runs/`, `results.csv` (every
//! evaluation, with its generation), `pareto.csv` (the non-dominated feasible runs
//! of all evaluated), `figures/pareto_*` and `best_<metric>.toml` for each
//! objective: the full scenario of the best feasible run, ready for `netcast run`.

use crate::error::{Error, Result};
use crate::figures;
use crate::nsga2::{self, Evaluation};
use crate::plan::{apply, Assignment, LoadedPlan, RunSpec, Sense};
use crate::record::{fingerprint, fnv1a, write_atomic, RunRecord, Status};
use crate::runner::{cell, execute, number, prepare, write_results, Options, ResultsTable, StudyInfo};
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

/// The objectives (minimised) and violation of a finished run.
pub fn evaluation(plan: &LoadedPlan, r: &RunRecord) -> Evaluation {
    let p = &plan.plan;
    if r.status != Status::Ok {
        return Evaluation::failed(p.objective.len());
    }
    let mut objectives = Vec::new();
    for o in &p.objective {
        match r.metric(&o.metric).filter(|v| v.is_finite()) {
            Some(v) => objectives.push(if o.sense == Sense::Max { -v } else { v }),
            None => return Evaluation::failed(p.objective.len()),
        }
    }
    let mut violation = 0.0;
    for c in &p.constraint {
        match r.metric(&c.metric).filter(|v| v.is_finite()) {
            Some(v) => {
                violation += c.max.map_or(0.0, |m| (v - m).max(0.0)) + c.min.map_or(0.0, |m| (m - v).max(0.0));
            }
            None => violation = f64::INFINITY,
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
    if !p.parameter.is_empty() || !p.dispersion.is_empty() || !p.case.is_empty() || p.sample.is_some() {
        return Err(err(
            "an optimisation plan takes no [[parameter]], [[case]], [sample] or [[dispersion]]: use `sweep`",
        ));
    }
    if opts.shard.is_some() {
        return Err(Error::Mismatch("--shard slices sweeps; an optimisation runs its generations in turn".into()));
    }
    let s = settings(plan);
    let bounds: Vec<(f64, f64)> = p.variable.iter().map(|v| (v.min, v.max)).collect();
    let base_json = serde_json::to_string(&plan.base).expect("a scenario serialises");
    let described = format!(
        "{base_json}\n{}\n{}\n{}\n{:?}",
        serde_json::to_string(&p.variable).expect("serialises"),
        serde_json::to_string(&p.objective).expect("serialises"),
        serde_json::to_string(&p.constraint).expect("serialises"),
        s
    );
    let mut columns = vec!["generation".to_string()];
    columns.extend(p.variable.iter().map(|v| v.key.clone()));
    let info = StudyInfo {
        netcast_version: netcast_core::VERSION.to_string(),
        kind: "optimize".into(),
        name: p.name.clone(),
        fingerprint: format!("{:016x}", fnv1a(described.as_bytes())),
        total_runs: s.population * s.generations,
        shard: None,
        columns,
        parameter_columns: p.variable.iter().map(|v| v.key.clone()).collect(),
        dispersion_columns: Vec::new(),
        metrics: plan.metrics.clone(),
        points: s.population * s.generations,
        samples: 1,
        grid2: None,
    };
    let _lock = prepare(out, &info)?;
    if !opts.quiet {
        eprintln!(
            "optimize {}: NSGA-II, population {} x {} generations = {} runs into {}",
            plan.path.display(),
            s.population,
            s.generations,
            info.total_runs,
            out.display()
        );
    }
    let runs_dir = out.join("runs");
    let (mut reused, mut ran) = (0usize, 0usize);
    let mut budget = opts.limit;
    let spec_of = |index: usize, x: &[f64]| -> RunSpec {
        let mut assignments =
            vec![Assignment { key: "generation".into(), value: toml::Value::Integer((index / s.population) as i64) }];
        assignments.extend(
            p.variable.iter().zip(x).map(|(v, &x)| Assignment { key: v.key.clone(), value: toml::Value::Float(x) }),
        );
        RunSpec { index, point: index, assignments, overrides: Vec::new() }
    };
    let result = nsga2::run(&bounds, &s, |first, xs| {
        let specs: Vec<RunSpec> = xs.iter().enumerate().map(|(k, x)| spec_of(first + k, x)).collect();
        let fps: Vec<String> = specs.iter().map(|r| fingerprint(&base_json, r)).collect();
        let mut o = opts.clone();
        o.limit = budget;
        let (records, r, n) =
            execute(&plan.base, &specs, &fps, &runs_dir, &o, (first, info.total_runs)).map_err(Stop::Error)?;
        reused += r;
        ran += n;
        budget = budget.map(|b| b - n);
        records
            .into_iter()
            .map(|rec| rec.map(|rec| evaluation(plan, &rec)).ok_or(Stop::Limit))
            .collect::<std::result::Result<Vec<_>, Stop>>()
    });
    let outcome = match result {
        Ok(o) => o,
        Err(Stop::Error(e)) => return Err(e),
        Err(Stop::Limit) => {
            let done: Vec<RunRecord> = RunRecord::load_all(&runs_dir)?.into_values().collect();
            let results = write_results(&out.join("results.csv"), &info, &done)?;
            return Ok(OptimizeOutcome {
                out: out.to_path_buf(),
                evaluations: info.total_runs,
                reused,
                ran,
                complete: false,
                pareto: Vec::new(),
                best: Vec::new(),
                results,
            });
        }
    };
    // Every evaluation, from disk, in run order.
    let records: Vec<RunRecord> = (0..info.total_runs)
        .map(|i| {
            RunRecord::load(&runs_dir, i)
                .ok_or_else(|| Error::Mismatch(format!("run {i} vanished from {}", runs_dir.display())))
        })
        .collect::<Result<_>>()?;
    let results = write_results(&out.join("results.csv"), &info, &records)?;
    let evals: Vec<Evaluation> = outcome.evaluated.iter().map(|i| i.eval.clone()).collect();
    let refs: Vec<&Evaluation> = evals.iter().collect();
    let mut pareto = nsga2::pareto_set(&refs);
    // A point evaluated twice (a child equal to its parent) is listed once.
    let xs: Vec<&Vec<f64>> = outcome.evaluated.iter().map(|i| &i.x).collect();
    pareto.retain(|&i| !(0..i).any(|j| xs[j] == xs[i]));
    pareto.sort_by(|&a, &b| evals[a].objectives[0].total_cmp(&evals[b].objectives[0]).then(a.cmp(&b)));
    write_pareto(&out.join("pareto.csv"), plan, &info, &records, &pareto)?;
    if !opts.no_figures {
        pareto_figures(&out.join("figures"), plan, &records, &evals, &pareto)?;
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
        apply(&mut scenario, &spec_of(i, &outcome.evaluated[i].x).assignments).map_err(|e| err(&e))?;
        let value = records[i].metric(&o.metric).unwrap_or(f64::NAN);
        let path = out.join(format!("best_{}.toml", figures::stem(&o.metric)));
        let mut text = format!(
            "# netcast optimize: the best feasible run for {} {} = {value}\n# (run {i}, generation {}; plan {})\n",
            if o.sense == Sense::Max { "max" } else { "min" },
            o.metric,
            i / s.population,
            plan.path.display()
        );
        for (key, v) in &records[i].inputs {
            if key != "generation" {
                text.push_str(&format!("# {key} = {v}\n"));
            }
        }
        text.push('\n');
        text.push_str(&toml::to_string(&scenario).map_err(|e| Error::write(&path, e))?);
        write_atomic(&path, text.as_bytes())?;
        best.push((o.metric.clone(), i, value, path));
    }
    let pareto_runs: Vec<usize> = pareto.iter().map(|&i| outcome.evaluated[i].id).collect();
    Ok(OptimizeOutcome {
        out: out.to_path_buf(),
        evaluations: info.total_runs,
        reused,
        ran,
        complete: true,
        pareto: pareto_runs,
        best,
        results,
    })
}

fn write_pareto(path: &Path, plan: &LoadedPlan, info: &StudyInfo, records: &[RunRecord], set: &[usize]) -> Result<()> {
    let p = &plan.plan;
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["run".to_string()];
    head.extend(info.columns.iter().cloned());
    let mut shown: Vec<String> = p.objective.iter().map(|o| o.metric.clone()).collect();
    for c in &p.constraint {
        if !shown.contains(&c.metric) {
            shown.push(c.metric.clone());
        }
    }
    for m in &info.metrics {
        if !shown.contains(m) {
            shown.push(m.clone());
        }
    }
    head.extend(shown.iter().cloned());
    w.write_record(&head).map_err(|e| Error::write(path, e))?;
    for &i in set {
        let r = &records[i];
        let mut row = vec![r.index.to_string()];
        for c in &info.columns {
            row.push(r.inputs.iter().find(|(k, _)| k == c).map_or(String::new(), |(_, v)| cell(v)));
        }
        row.extend(shown.iter().map(|m| number(r.metric(m))));
        w.write_record(&row).map_err(|e| Error::write(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| Error::write(path, e))?;
    write_atomic(path, &bytes)
}

fn pareto_figures(
    dir: &Path,
    plan: &LoadedPlan,
    records: &[RunRecord],
    evals: &[Evaluation],
    set: &[usize],
) -> Result<()> {
    let obj = &plan.plan.objective;
    let pick = |i: usize, a: usize, b: usize| -> Option<(f64, f64)> {
        Some((records[i].metric(&obj[a].metric)?, records[i].metric(&obj[b].metric)?))
    };
    let arrow = |s: Sense| if s == Sense::Max { "(max)" } else { "(min)" };
    if obj.len() == 1 {
        // One objective: its value over the evaluations.
        let all: Vec<(f64, f64)> = (0..records.len())
            .filter(|&i| evals[i].feasible())
            .filter_map(|i| Some((i as f64, records[i].metric(&obj[0].metric)?)))
            .collect();
        let front: Vec<(f64, f64)> =
            set.iter().filter_map(|&i| Some((i as f64, records[i].metric(&obj[0].metric)?))).collect();
        let title = format!("{} over the search", obj[0].metric);
        return figures::pareto(dir, "pareto", &title, ("run", &obj[0].metric), &all, &front, false);
    }
    for a in 0..obj.len() {
        for b in a + 1..obj.len() {
            let all: Vec<(f64, f64)> =
                (0..records.len()).filter(|&i| evals[i].feasible()).filter_map(|i| pick(i, a, b)).collect();
            let front: Vec<(f64, f64)> = set.iter().filter_map(|&i| pick(i, a, b)).collect();
            let stem = format!("pareto_{}_vs_{}", figures::stem(&obj[b].metric), figures::stem(&obj[a].metric));
            let title = if obj.len() == 2 {
                "Pareto front".to_string()
            } else {
                format!("Pareto set, objectives {} and {}", a + 1, b + 1)
            };
            let x = format!("{} {}", obj[a].metric, arrow(obj[a].sense));
            let y = format!("{} {}", obj[b].metric, arrow(obj[b].sense));
            figures::pareto(dir, &stem, &title, (&x, &y), &all, &front, obj.len() == 2)?;
        }
    }
    Ok(())
}
