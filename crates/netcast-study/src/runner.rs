//! Running a sweep: in parallel (rayon), each run stored the moment it ends,
//! resumable, shardable; then `results.csv`, the statistics and the figures.
//!
//! An output folder holds:
//! - `study.json`: what the study is (its fingerprint, columns, metrics, shard);
//! - `runs/r000012.json`: one record per finished run (see [`crate::record`]);
//! - `results.csv`: one row per run, in run order, assembled from the records;
//! - `distribution.csv`: quantiles of each metric at each point (Monte Carlo plans);
//! - `figures/`: each metric against each parameter, heat maps of 2-D grids,
//!   histograms of Monte Carlo metrics (PNG and SVG).
//!
//! Running the same command again reuses every stored run and runs the others;
//! a folder of another study is refused.

use crate::error::{Error, Result};
use crate::figures;
use crate::plan::{apply, LoadedPlan, RunSpec};
use crate::record::{clean_temporaries, fingerprint, fnv1a, inputs, write_atomic, RunRecord, Status};
use netcast_core::batch::{self, Lanes};
use netcast_core::{RunOutput, Scenario};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One slice of a sweep: runs `i` with `i % count == number - 1`, so that slices of
/// a sweep whose cost varies along an axis stay balanced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// The slice, 1-based.
    pub number: usize,
    /// Slices in all.
    pub count: usize,
}

impl Shard {
    /// Whether run `index` belongs to this slice.
    pub fn holds(&self, index: usize) -> bool {
        index % self.count == self.number - 1
    }
}

impl std::str::FromStr for Shard {
    type Err = Error;
    /// `K/N`, 1 <= K <= N.
    fn from_str(s: &str) -> Result<Shard> {
        let bad = || Error::Shard(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (number, count): (usize, usize) =
            (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if number == 0 || count == 0 || number > count {
            return Err(bad());
        }
        Ok(Shard { number, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.number, self.count)
    }
}

/// How a study runs.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Only this slice of the runs.
    pub shard: Option<Shard>,
    /// Worker threads (None: all cores, or `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// Run at most this many new runs, then stop (the study stays resumable).
    pub limit: Option<usize>,
    /// No progress lines on stderr.
    pub quiet: bool,
    /// Skip the figures.
    pub no_figures: bool,
    /// Flights per SIMD batch ([`netcast_core::batch`]); the results are the same
    /// bits at every width.
    pub lanes: Lanes,
    /// Stops the study, as SIGINT does, when asked (beside the process-wide
    /// request): the Python module stops one call's study with it.
    pub stop: netcast_core::stop::Token,
}

/// What an output folder holds: written as `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyInfo {
    /// netcast's version.
    pub netcast_version: String,
    /// `"sweep"` or `"optimize"`.
    pub kind: String,
    /// The plan's name.
    pub name: Option<String>,
    /// Fingerprint of every run's inputs and base scenario.
    pub fingerprint: String,
    /// Runs in the whole study.
    pub total_runs: usize,
    /// The slice this folder holds (None: all of it).
    pub shard: Option<Shard>,
    /// Input columns of results.csv.
    pub columns: Vec<String>,
    /// The columns that are swept parameters.
    pub parameter_columns: Vec<String>,
    /// The columns that are random dispersions.
    pub dispersion_columns: Vec<String>,
    /// The metrics kept.
    pub metrics: Vec<String>,
    /// Parameter points.
    pub points: usize,
    /// Monte Carlo draws per point.
    pub samples: usize,
    /// The 2-D grid, when the parameters form one: `(key_1, values_1, key_2, values_2)`.
    pub grid2: Option<(String, Vec<f64>, String, Vec<f64>)>,
    /// A Saltelli sample's bootstrap seed (None: not a Saltelli sample).
    #[serde(default)]
    pub saltelli: Option<u64>,
}

impl StudyInfo {
    /// Whether the study draws (a `[monte_carlo]` plan, one sample a point too):
    /// its draws have columns.
    pub fn draws(&self) -> bool {
        self.samples > 1 || !self.dispersion_columns.is_empty()
    }
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// The output folder.
    pub out: PathBuf,
    /// Runs in the whole study.
    pub total_runs: usize,
    /// Runs of this slice.
    pub selected: usize,
    /// Runs found already done and reused.
    pub reused: usize,
    /// Runs run now.
    pub ran: usize,
    /// Runs that ended well / were refused / failed, of those done.
    pub ok: usize,
    /// Refused inputs.
    pub invalid: usize,
    /// Failed runs.
    pub failed: usize,
    /// Whether every run of the slice is done.
    pub complete: bool,
    /// The table of `results.csv`, as written.
    pub results: ResultsTable,
}

/// The table of `results.csv`: its header and its rows, as the file's cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResultsTable {
    /// The header: `run`, the input columns, `status`, the metrics, `error`.
    pub columns: Vec<String>,
    /// One row per run, in run order.
    pub rows: Vec<Vec<String>>,
}

/// The scenario of one run: the base with the run's overrides and assignments,
/// validated; or why it is refused.
fn scenario_of(base: &Scenario, spec: &RunSpec) -> std::result::Result<Scenario, String> {
    let mut s = base.clone();
    apply(&mut s, &spec.overrides)
        .and_then(|_| apply(&mut s, &spec.assignments))
        .and_then(|_| s.validate().map_err(|e| e.to_string()))?;
    Ok(s)
}

/// The record of one run from its outcome.
fn record_of(spec: &RunSpec, fingerprint: String, outcome: Outcome, wall_s: f64) -> RunRecord {
    let mut record = RunRecord {
        index: spec.index,
        fingerprint,
        inputs: inputs(&spec.assignments),
        status: Status::Ok,
        error: None,
        summary: None,
        wall_s,
    };
    match outcome {
        Outcome::Flown(out) => record.summary = Some(serde_json::to_value(&out.summary).expect("a summary serialises")),
        Outcome::Invalid(e) => {
            record.status = Status::Invalid;
            record.error = Some(e);
        }
        Outcome::Failed(e) => {
            record.status = Status::Failed;
            record.error = Some(e);
        }
    }
    record
}

/// How one run ended.
enum Outcome {
    Flown(Box<RunOutput>),
    Invalid(String),
    Failed(String),
}

/// Runs one run alone (never panics, never fails: the outcome is in the record).
pub fn run_one(base: &Scenario, spec: &RunSpec, fingerprint: String) -> RunRecord {
    let start = Instant::now();
    let outcome = match scenario_of(base, spec) {
        Err(e) => Outcome::Invalid(e),
        Ok(s) => fly_chunk(&[s], Lanes::Fixed(1), &netcast_core::stop::Token::default()).pop().expect("one flight"),
    };
    record_of(spec, fingerprint, outcome, start.elapsed().as_secs_f64())
}

/// Flies valid scenarios through the batch engine; a panic fails the whole chunk
/// with its message instead of ending the study.
fn fly_chunk(scenarios: &[Scenario], lanes: Lanes, stop: &netcast_core::stop::Token) -> Vec<Outcome> {
    let run =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| batch::fly_with(scenarios, lanes, &|| (), stop)));
    match run {
        Ok(results) => results
            .into_iter()
            .map(|r| match r {
                Ok(out) => Outcome::Flown(Box::new(out)),
                Err(e) => Outcome::Failed(e.to_string()),
            })
            .collect(),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            scenarios.iter().map(|_| Outcome::Failed(format!("panic: {msg}"))).collect()
        }
    }
}

/// Runs the specs that `runs` does not hold yet, through the batch engine,
/// storing the records of each chunk as it ends; returns every spec's record in
/// spec order, and how many were reused.
pub(crate) fn execute(
    base: &Scenario,
    specs: &[RunSpec],
    fingerprints: &[String],
    runs: &Path,
    (opts, pool): (&Options, &rayon::ThreadPool),
    (done_before, total_label): (usize, usize),
) -> Result<(Vec<Option<RunRecord>>, usize, usize)> {
    std::fs::create_dir_all(runs).map_err(|e| Error::write(runs, e))?;
    let mut out: Vec<Option<RunRecord>> = Vec::with_capacity(specs.len());
    let mut pending = Vec::new();
    for (k, (spec, fp)) in specs.iter().zip(fingerprints).enumerate() {
        match RunRecord::load(runs, spec.index) {
            Some(r) if &r.fingerprint == fp => out.push(Some(r)),
            Some(_) => {
                return Err(Error::Mismatch(format!(
                    "{} holds run {} of a different study (other inputs or base scenario): use a new output folder",
                    runs.display(),
                    spec.index
                )))
            }
            None => {
                out.push(None);
                pending.push(k);
            }
        }
    }
    let reused = specs.len() - pending.len();
    if let Some(limit) = opts.limit {
        pending.truncate(limit);
    }
    let mut done = done_before + reused;
    // Flown together between two stores of the finished records: one full batch
    // per thread, so that an interrupted study loses at most one batch a thread.
    let chunk = opts.lanes.width() * pool.current_num_threads().max(1);
    let ran = pending.len();
    // A stop (SIGINT, SIGTERM) ends the loop before or after a chunk: the runs of a
    // chunk cut short are not stored (they would read as failed), those stored stay.
    let interrupted = |done: usize| match opts.stop.requested() {
        Some(signal) => Err(Error::Interrupted {
            signal,
            message: format!(
                "{done} of {} finished and kept in {}; the same command resumes the rest",
                crate::count(total_label, "run"),
                runs.display()
            ),
        }),
        None => Ok(()),
    };
    for ks in pending.chunks(chunk) {
        interrupted(done)?;
        let start = Instant::now();
        let prepared: Vec<std::result::Result<Scenario, String>> =
            ks.iter().map(|&k| scenario_of(base, &specs[k])).collect();
        let valid: Vec<Scenario> = prepared.iter().filter_map(|p| p.as_ref().ok().cloned()).collect();
        let mut flown = pool.install(|| fly_chunk(&valid, opts.lanes, &opts.stop)).into_iter();
        interrupted(done)?;
        let wall = start.elapsed().as_secs_f64() / ks.len() as f64;
        for (&k, p) in ks.iter().zip(prepared) {
            let outcome = match p {
                Err(e) => Outcome::Invalid(e),
                Ok(_) => flown.next().expect("one outcome per valid run"),
            };
            let rec = record_of(&specs[k], fingerprints[k].clone(), outcome, wall);
            rec.store(runs)?;
            done += 1;
            if !opts.quiet {
                let cells: Vec<String> = rec.inputs.iter().map(|(key, v)| format!("{key}={v}")).collect();
                let err = rec.error.as_deref().map(|e| format!(": {e}")).unwrap_or_default();
                eprintln!(
                    "[{done}/{total_label}] run {} {} ({:.2} s a flight)  {}{err}",
                    rec.index,
                    rec.status.word(),
                    rec.wall_s,
                    cells.join(" ")
                );
            }
            out[k] = Some(rec);
        }
    }
    Ok((out, reused, ran))
}

/// The fields of `study.json` in which two descriptions differ, with both values
/// where they are short: `metrics ["a"] against ["a", "b"]`.
fn differences(first: &StudyInfo, other: &StudyInfo) -> String {
    let (serde_json::Value::Object(a), serde_json::Value::Object(b)) =
        (serde_json::to_value(first).expect("serialises"), serde_json::to_value(other).expect("serialises"))
    else {
        unreachable!("a StudyInfo is a JSON object")
    };
    let shown = |v: Option<&serde_json::Value>| {
        let text = v.map_or("nothing".to_string(), |v| v.to_string());
        if text.chars().count() > 80 {
            format!("{}...", text.chars().take(77).collect::<String>())
        } else {
            text
        }
    };
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("`{k}` {} against {}", shown(b.get(k)), shown(a.get(k))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The study's worker threads (`--threads`), started before the output folder is
/// made, so that a study that cannot start them leaves no folder behind.
pub(crate) fn worker_pool(opts: &Options) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new().num_threads(opts.threads.unwrap_or(0)).build().map_err(|e| {
        let n = opts.threads.map_or("the".to_string(), |n| n.to_string());
        Error::Mismatch(format!("cannot start {n} worker threads (--threads): {e}; ask for fewer"))
    })
}

/// Takes the lock of the output folder (held until the returned lock is dropped:
/// a second study or run into the same folder meanwhile refuses, naming it), then
/// creates the folder, or checks that it holds the same study and slice.
pub(crate) fn prepare(out: &Path, info: &StudyInfo) -> Result<netcast_io::outdir::Lock> {
    let lock = netcast_io::outdir::Lock::take(out).map_err(|e| match e {
        netcast_io::Error::Write { path, message } => Error::Write { path, message },
        other => Error::Write { path: out.to_path_buf(), message: other.to_string() },
    })?;
    std::fs::create_dir_all(out.join("runs")).map_err(|e| Error::write(out, e))?;
    let path = out.join("study.json");
    if let Ok(text) = std::fs::read(&path) {
        let old: StudyInfo = serde_json::from_slice(&text)
            .map_err(|e| Error::Mismatch(format!("{} is not a study description: {e}", path.display())))?;
        if old.fingerprint != info.fingerprint || old.kind != info.kind {
            return Err(Error::Mismatch(format!(
                "{} holds another study (fingerprint {} {}, this plan {} {}): use a new output folder",
                out.display(),
                old.kind,
                old.fingerprint,
                info.kind,
                info.fingerprint
            )));
        }
        if old.shard != info.shard {
            let show = |s: &Option<Shard>| s.map_or("the whole sweep".to_string(), |s| format!("shard {s}"));
            return Err(Error::Mismatch(format!(
                "{} holds {} of this study, not {}",
                out.display(),
                show(&old.shard),
                show(&info.shard)
            )));
        }
    }
    let json = serde_json::to_vec_pretty(info).map_err(|e| Error::write(&path, e))?;
    write_atomic(&path, &json)?;
    clean_temporaries(&out.join("runs"));
    clean_temporaries(&out.join("figures"));
    clean_temporaries(out);
    Ok(lock)
}

/// Runs a sweep (or its slice) into `out`. See the module documentation.
pub fn run_sweep(plan: &LoadedPlan, out: &Path, opts: &Options) -> Result<SweepOutcome> {
    let list = plan.sweep_runs()?;
    let base_json = serde_json::to_string(&plan.base).expect("a scenario serialises");
    let fps: Vec<String> = list.runs.iter().map(|r| fingerprint(&base_json, r)).collect();
    let info = StudyInfo {
        netcast_version: netcast_core::VERSION.to_string(),
        kind: "sweep".into(),
        name: plan.plan.name.clone(),
        fingerprint: format!("{:016x}", fnv1a(fps.join(",").as_bytes())),
        total_runs: list.runs.len(),
        shard: opts.shard,
        columns: list.columns.clone(),
        parameter_columns: list.parameter_columns.clone(),
        dispersion_columns: list.dispersion_columns.clone(),
        metrics: plan.metrics.clone(),
        points: list.points,
        samples: list.samples,
        grid2: list.grid2.clone(),
        saltelli: plan
            .plan
            .sample
            .as_ref()
            .filter(|s| s.method == crate::plan::Method::Saltelli && plan.plan.case.is_empty())
            .map(|s| s.seed()),
    };
    if let Some(s) = opts.shard.filter(|s| s.count > list.runs.len()) {
        return Err(Error::Mismatch(format!(
            "--shard {s}: this plan has {}, so at most {} (--shard K/N with N <= {n}): with more \
             slices than runs, some slices hold no run",
            crate::count(list.runs.len(), "run"),
            crate::count(list.runs.len(), "slice"),
            n = list.runs.len()
        )));
    }
    let pool = worker_pool(opts)?;
    let _lock = prepare(out, &info)?;
    let chosen: Vec<usize> =
        (0..list.runs.len()).filter(|&i| opts.shard.is_none_or(|s| s.holds(list.runs[i].index))).collect();
    let specs: Vec<RunSpec> = chosen.iter().map(|&i| list.runs[i].clone()).collect();
    let sel_fps: Vec<String> = chosen.iter().map(|&i| fps[i].clone()).collect();
    if !opts.quiet {
        let what = opts.shard.map_or(String::new(), |s| format!(" (shard {s}: {})", crate::count(specs.len(), "run")));
        eprintln!(
            "sweep {}: {}{what} into {}",
            plan.path.display(),
            crate::count(list.runs.len(), "run"),
            out.display()
        );
    }
    let (records, reused, ran) =
        execute(&plan.base, &specs, &sel_fps, &out.join("runs"), (opts, &pool), (0, specs.len()))?;
    let complete = records.iter().all(|r| r.is_some());
    let (done, results) = assemble(out, &info, opts)?;
    let count = |s: Status| done.iter().filter(|r| r.status == s).count();
    Ok(SweepOutcome {
        out: out.to_path_buf(),
        total_runs: list.runs.len(),
        selected: specs.len(),
        reused,
        ran,
        ok: count(Status::Ok),
        invalid: count(Status::Invalid),
        failed: count(Status::Failed),
        complete,
        results,
    })
}

/// Reads the stored runs of a folder (of its slice) from disk, in run order, and
/// writes results.csv; and, for a whole study, the statistics and the figures.
fn assemble(out: &Path, info: &StudyInfo, opts: &Options) -> Result<(Vec<RunRecord>, ResultsTable)> {
    let all = RunRecord::load_all(&out.join("runs"))?;
    let done: Vec<RunRecord> = all
        .into_values()
        .filter(|r| r.index < info.total_runs && info.shard.is_none_or(|s| s.holds(r.index)))
        .collect();
    let results = write_results(&out.join("results.csv"), info, &done)?;
    let whole = info.shard.is_none() && done.len() == info.total_runs;
    if whole {
        if info.draws() {
            write_distribution(&out.join("distribution.csv"), info, &done)?;
        }
        let sensitivity = match info.saltelli {
            Some(seed) => write_sensitivity(&out.join("sensitivity.csv"), info, &done, seed)?,
            None => Vec::new(),
        };
        if !opts.no_figures {
            sweep_figures(&out.join("figures"), info, &done)?;
            for (metric, indices, groups) in &sensitivity {
                figures::sensitivity(
                    &out.join("figures"),
                    &format!("sensitivity_{}", figures::stem(metric)),
                    &format!("Sobol indices of {metric}{} ({groups} base points)", mean_note(info)),
                    &info.parameter_columns,
                    indices,
                )?;
            }
        }
    }
    Ok((done, results))
}

fn mean_note(info: &StudyInfo) -> String {
    if info.samples > 1 {
        format!(", mean of {} draws", info.samples)
    } else {
        String::new()
    }
}

/// The indices of a metric: its name, one [`Indices`] per parameter, and the
/// base points used.
type MetricIndices = (String, Vec<crate::sensitivity::Indices>, usize);

/// Writes sensitivity.csv of a Saltelli sweep: for every metric and parameter the
/// first-order and total Sobol indices with their 95 % bootstrap intervals.
fn write_sensitivity(path: &Path, info: &StudyInfo, records: &[RunRecord], seed: u64) -> Result<Vec<MetricIndices>> {
    let d = info.parameter_columns.len();
    let mut w = csv::Writer::from_writer(Vec::new());
    let head = ["metric", "parameter", "first", "first_lo", "first_hi", "total", "total_lo", "total_hi", "base_points"];
    w.write_record(head).map_err(|e| Error::write(path, e))?;
    let mut out = Vec::new();
    for m in &info.metrics {
        // One value a point: the metric, or its mean over the point's draws; NaN
        // where a run of the point did not end well.
        let f: Vec<f64> = (0..info.points)
            .map(|point| {
                let v: Vec<f64> = records[point * info.samples..(point + 1) * info.samples]
                    .iter()
                    .map(|r| if r.status == Status::Ok { r.metric(m).unwrap_or(f64::NAN) } else { f64::NAN })
                    .collect();
                v.iter().sum::<f64>() / v.len() as f64
            })
            .collect();
        let (indices, groups) = crate::sensitivity::sobol_indices(&f, d, seed);
        for (p, ix) in info.parameter_columns.iter().zip(&indices) {
            let row = [
                m.clone(),
                p.clone(),
                number(Some(ix.first)),
                number(Some(ix.first_ci[0])),
                number(Some(ix.first_ci[1])),
                number(Some(ix.total)),
                number(Some(ix.total_ci[0])),
                number(Some(ix.total_ci[1])),
                groups.to_string(),
            ];
            w.write_record(&row).map_err(|e| Error::write(path, e))?;
        }
        out.push((m.clone(), indices, groups));
    }
    let bytes = w.into_inner().map_err(|e| Error::write(path, e))?;
    write_atomic(path, &bytes)?;
    Ok(out)
}

/// The CSV cell of a stored TOML text (strings unquoted).
pub fn cell(text: &str) -> String {
    match format!("v = {text}").parse::<toml::Table>().ok().and_then(|mut t| t.remove("v")) {
        Some(toml::Value::String(s)) => s,
        _ => text.to_string(),
    }
}

/// A metric as a CSV cell: every digit, empty when absent.
pub fn number(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:?}"))
}

/// The table of results.csv: run, inputs, status, metrics, error; in run order.
pub fn results_table(info: &StudyInfo, records: &[RunRecord]) -> ResultsTable {
    let mut columns = vec!["run".to_string()];
    columns.extend(info.columns.iter().cloned());
    columns.push("status".into());
    columns.extend(info.metrics.iter().cloned());
    columns.push("error".into());
    let rows = records
        .iter()
        .map(|r| {
            let mut row = vec![r.index.to_string()];
            let by_key: BTreeMap<&str, &str> = r.inputs.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
            for c in &info.columns {
                row.push(by_key.get(c.as_str()).map_or(String::new(), |v| cell(v)));
            }
            row.push(r.status.word().into());
            for m in &info.metrics {
                row.push(number(r.metric(m)));
            }
            row.push(r.error.as_deref().unwrap_or("").replace(['\n', '\r'], " "));
            row
        })
        .collect();
    ResultsTable { columns, rows }
}

/// Writes results.csv ([`results_table`]) and returns its table.
pub fn write_results(path: &Path, info: &StudyInfo, records: &[RunRecord]) -> Result<ResultsTable> {
    let table = results_table(info, records);
    write_table(path, &table)?;
    Ok(table)
}

/// Writes a table as CSV, atomically.
pub(crate) fn write_table(path: &Path, table: &ResultsTable) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&table.columns).map_err(|e| Error::write(path, e))?;
    for row in &table.rows {
        w.write_record(row).map_err(|e| Error::write(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| Error::write(path, e))?;
    write_atomic(path, &bytes)
}

/// Quantile `q` of sorted values, linear between order statistics: the one
/// definition, shared with the ensembles.
pub use netcast_io::ensemble::quantile;

/// The quantiles reported: p05, p25, p50, p75, p95.
pub const QUANTILES: [(&str, f64); 5] = [("p05", 0.05), ("p25", 0.25), ("p50", 0.5), ("p75", 0.75), ("p95", 0.95)];

/// Writes distribution.csv: for each point and metric, the runs, mean, standard
/// deviation, extremes and quantiles over the Monte Carlo draws that ended well.
fn write_distribution(path: &Path, info: &StudyInfo, records: &[RunRecord]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let fixed: Vec<&String> = info.columns.iter().filter(|c| !info.dispersion_columns.contains(c)).collect();
    let mut head = vec!["point".to_string()];
    head.extend(fixed.iter().map(|c| c.to_string()));
    head.extend(["metric", "runs", "ok", "mean", "sd", "min"].map(String::from));
    head.extend(QUANTILES.iter().map(|(n, _)| n.to_string()));
    head.push("max".into());
    w.write_record(&head).map_err(|e| Error::write(path, e))?;
    for point in 0..info.points {
        let rs: Vec<&RunRecord> = records.iter().filter(|r| r.index / info.samples == point).collect();
        let Some(first) = rs.first() else { continue };
        let by_key: BTreeMap<&str, &str> = first.inputs.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        for m in &info.metrics {
            let mut v: Vec<f64> = rs.iter().filter_map(|r| r.metric(m)).filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd =
                if v.len() > 1 { (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
            let mut row = vec![point.to_string()];
            row.extend(fixed.iter().map(|c| by_key.get(c.as_str()).map_or(String::new(), |t| cell(t))));
            row.extend([m.clone(), rs.len().to_string(), v.len().to_string()]);
            if v.is_empty() {
                row.extend(std::iter::repeat_n(String::new(), 3 + QUANTILES.len() + 1));
            } else {
                row.extend([number(Some(mean)), number(Some(sd)), number(Some(v[0]))]);
                row.extend(QUANTILES.iter().map(|(_, q)| number(Some(quantile(&v, *q)))));
                row.push(number(v.last().copied()));
            }
            w.write_record(&row).map_err(|e| Error::write(path, e))?;
        }
    }
    let bytes = w.into_inner().map_err(|e| Error::write(path, e))?;
    write_atomic(path, &bytes)
}

/// Each metric against each parameter; heat maps of a 2-D grid; histograms of a
/// Monte Carlo study.
fn sweep_figures(dir: &Path, info: &StudyInfo, records: &[RunRecord]) -> Result<()> {
    let input =
        |r: &RunRecord, key: &str| -> Option<String> { r.inputs.iter().find(|(k, _)| k == key).map(|(_, v)| cell(v)) };
    let has_case = info.columns.first().is_some_and(|c| c == "case");
    for p in &info.parameter_columns {
        for m in &info.metrics {
            let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for r in records {
                let (Some(x), Some(y)) = (input(r, p).and_then(|v| v.parse::<f64>().ok()), r.metric(m)) else {
                    continue;
                };
                let label = if has_case { input(r, "case").unwrap_or_default() } else { String::new() };
                match groups.iter_mut().find(|g| g.0 == label) {
                    Some(g) => g.1.push((x, y)),
                    None => groups.push((label, vec![(x, y)])),
                }
            }
            if groups.is_empty() {
                continue;
            }
            let stem = format!("{}_vs_{}", figures::stem(m), figures::stem(p));
            figures::scatter(dir, &stem, &format!("{m} against {p}"), p, m, &groups)?;
        }
    }
    if let Some((xk, xs, yk, ys)) = &info.grid2 {
        for m in &info.metrics {
            let mut values = vec![vec![None; ys.len()]; xs.len()];
            for (i, row) in values.iter_mut().enumerate() {
                for (j, cell) in row.iter_mut().enumerate() {
                    let point = i * ys.len() + j;
                    let v: Vec<f64> = records
                        .iter()
                        .filter(|r| r.index / info.samples == point)
                        .filter_map(|r| r.metric(m))
                        .collect();
                    if !v.is_empty() {
                        *cell = Some(v.iter().sum::<f64>() / v.len() as f64);
                    }
                }
            }
            let what = if info.samples > 1 { format!("{m} (mean of {} draws)", info.samples) } else { m.clone() };
            figures::heatmap(dir, &format!("heatmap_{}", figures::stem(m)), &what, (xk, xs), (yk, ys), &values)?;
        }
    }
    if info.draws() && info.points <= 6 {
        for point in 0..info.points {
            for m in &info.metrics {
                let mut v: Vec<f64> = records
                    .iter()
                    .filter(|r| r.index / info.samples == point)
                    .filter_map(|r| r.metric(m))
                    .filter(|x| x.is_finite())
                    .collect();
                if v.is_empty() {
                    continue;
                }
                v.sort_by(f64::total_cmp);
                let marks: Vec<(String, f64)> = [("p05", 0.05), ("p50", 0.5), ("p95", 0.95)]
                    .iter()
                    .map(|(n, q)| (n.to_string(), quantile(&v, *q)))
                    .collect();
                let stem = if info.points == 1 {
                    format!("hist_{}", figures::stem(m))
                } else {
                    format!("hist_{}_point{point}", figures::stem(m))
                };
                let at: Vec<String> = records
                    .iter()
                    .find(|r| r.index / info.samples == point)
                    .map(|r| {
                        r.inputs
                            .iter()
                            .filter(|(k, _)| !info.dispersion_columns.contains(k))
                            .map(|(k, t)| format!("{k} = {}", cell(t)))
                            .collect()
                    })
                    .unwrap_or_default();
                let title = if at.is_empty() {
                    format!("{m}: {} draws", v.len())
                } else {
                    format!("{m}, {}: {} draws", at.join(", "), v.len())
                };
                figures::histogram(dir, &stem, &title, m, &v, &marks)?;
            }
        }
    }
    Ok(())
}

/// Joins the slices of a sweep (`--shard K/N` folders) into `out`: checks that
/// they are slices of one study, copies every run record, and writes results.csv,
/// the statistics and the figures as an unsharded sweep would.
pub fn merge(dirs: &[PathBuf], out: &Path, opts: &Options) -> Result<SweepOutcome> {
    if dirs.is_empty() {
        return Err(Error::Mismatch("merge: give the shard folders to join".into()));
    }
    let mut info: Option<StudyInfo> = None;
    let mut records: BTreeMap<usize, RunRecord> = BTreeMap::new();
    // The folders by their real path, and which folder holds each run by its slice:
    // a folder given twice, or slices that share a run, are refused (a run of one
    // would silently replace the other's).
    let mut real: Vec<PathBuf> = Vec::new();
    let mut holder: Vec<u32> = Vec::new();
    let mut slices: Vec<Option<Shard>> = Vec::new();
    let what = |s: &Option<Shard>| s.map_or("the whole sweep".to_string(), |s| format!("shard {s}"));
    for (n, d) in dirs.iter().enumerate() {
        let canonical = std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
        if let Some(j) = real.iter().position(|r| *r == canonical) {
            return Err(Error::Mismatch(format!(
                "merge: the folder {} is given twice ({} and {}): give each slice once",
                d.display(),
                dirs[j].display(),
                d.display()
            )));
        }
        real.push(canonical);
        let path = d.join("study.json");
        let text = std::fs::read(&path).map_err(|e| Error::read(&path, e))?;
        let this: StudyInfo = serde_json::from_slice(&text)
            .map_err(|e| Error::Mismatch(format!("{} is not a study description: {e}", path.display())))?;
        if this.kind != "sweep" {
            return Err(Error::Mismatch(format!("{}: only sweeps are merged, not a {}", d.display(), this.kind)));
        }
        match &info {
            None => info = Some(this.clone()),
            Some(i) => {
                let mut a = i.clone();
                let mut b = this.clone();
                a.shard = None;
                b.shard = None;
                if a.fingerprint != b.fingerprint || a.kind != b.kind {
                    return Err(Error::Mismatch(format!(
                        "{} holds another study than {} (fingerprint {} against {})",
                        d.display(),
                        dirs[0].display(),
                        this.fingerprint,
                        i.fingerprint
                    )));
                }
                if a != b {
                    return Err(Error::Mismatch(format!(
                        "{} holds the runs of the study in {} (fingerprint {}) but describes them otherwise: {}; \
                         run its slice again into a new folder with the plan and the netcast of the others",
                        d.display(),
                        dirs[0].display(),
                        this.fingerprint,
                        differences(&a, &b)
                    )));
                }
            }
        }
        let total = info.as_ref().map_or(0, |i| i.total_runs);
        holder.resize(total, u32::MAX);
        let (first, step) = this.shard.map_or((0, 1), |s| (s.number - 1, s.count));
        for ix in (first..total).step_by(step) {
            if let Some(&j) = holder.get(ix).filter(|&&j| j != u32::MAX) {
                let j = j as usize;
                return Err(Error::Mismatch(format!(
                    "merge: {} ({}) and {} ({}) overlap: both hold run {ix}; give slices that share no run, \
                     each once (--shard K/N for K = 1 to N)",
                    dirs[j].display(),
                    what(&slices[j]),
                    d.display(),
                    what(&this.shard)
                )));
            }
            holder[ix] = n as u32;
        }
        slices.push(this.shard);
        for (ix, r) in RunRecord::load_all(&d.join("runs"))? {
            if let Some(old) = records.get(&ix) {
                if old.fingerprint != r.fingerprint || old.inputs != r.inputs {
                    return Err(Error::Mismatch(format!("run {ix} differs between the folders")));
                }
                continue;
            }
            records.insert(ix, r);
        }
    }
    let mut info = info.expect("at least one folder");
    info.shard = None;
    let missing: Vec<usize> = (0..info.total_runs).filter(|i| !records.contains_key(i)).collect();
    if !missing.is_empty() {
        let show: Vec<String> = missing.iter().take(12).map(|i| i.to_string()).collect();
        return Err(Error::Mismatch(format!(
            "merge: {} of {} {} missing (runs {}{}): run the missing shards first (the same command resumes them)",
            missing.len(),
            crate::count(info.total_runs, "run"),
            if missing.len() == 1 { "is" } else { "are" },
            show.join(", "),
            if missing.len() > 12 { ", ..." } else { "" }
        )));
    }
    let _lock = prepare(out, &info)?;
    let runs = out.join("runs");
    for r in records.values() {
        if RunRecord::load(&runs, r.index).as_ref() != Some(r) {
            r.store(&runs)?;
        }
    }
    let (done, results) = assemble(out, &info, opts)?;
    let count = |s: Status| done.iter().filter(|r| r.status == s).count();
    Ok(SweepOutcome {
        out: out.to_path_buf(),
        total_runs: info.total_runs,
        selected: info.total_runs,
        reused: info.total_runs,
        ran: 0,
        ok: count(Status::Ok),
        invalid: count(Status::Invalid),
        failed: count(Status::Failed),
        complete: true,
        results,
    })
}
