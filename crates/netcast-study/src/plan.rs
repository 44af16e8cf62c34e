//! The plan file: what a study runs. See `docs/design-study.md` for the format.
//!
//! A plan is TOML. Every table refuses unknown keys, and every refusal names the
//! key: a typo never silently does nothing.
//!
//! ```toml
//! name = "belt force and brake force"
//! base = "../scenarios/paper.toml"   # optional; relative to the plan; absent = reference
//! metrics = ["effective_time_s", "peak_area_m2", "max_tension_n"]
//!
//! [set]                               # fixed overrides by dotted key
//! duration = 2.5
//! "net.nodes_per_edge" = 10
//!
//! [[parameter]]                       # a list ...
//! key = "belts.force"
//! values = [5, 10, 20]
//!
//! [[parameter]]                       # ... or a range
//! key = "brake.force"
//! min = 0.0
//! max = 4.0
//! count = 5                           # or step = 1.0
//! ```
//!
//! `[sample] method = "lhs" | "sobol"` (with `count` and `seed`) samples the box
//! `min..max` of the parameters instead of the grid. `[[dispersion]]` with
//! `[monte_carlo]` draws random inputs; `[monte_carlo]` without `[[dispersion]]`
//! draws the launch scatter of the scenario's own `[dispersion]` table
//! ([`netcast_core::Scenario::draw`], the same draws as `netcast run --ensemble`),
//! so that the plan and the scenario are never two mechanisms; `[[variable]]`, `[[objective]]`,
//! `[[constraint]]` and `[optimizer]` make an optimisation plan.

use crate::error::{Error, Result};
use crate::metrics;
use crate::rng::Rng;
use crate::sobol;
use netcast_core::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The most runs (or values of one grid axis) a plan may ask for; more is refused
/// at load, before anything is allocated.
pub const MAX_RUNS: usize = 1_000_000;

/// A study plan, as written.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// A name for the study, shown in outputs.
    #[serde(default)]
    pub name: Option<String>,
    /// The base scenario file, relative to the plan file; absent: the reference.
    #[serde(default)]
    pub base: Option<PathBuf>,
    /// The metrics to keep: summary keys (`effective_time_s`), dotted paths
    /// (`max_tension_n.mesh`, `energy.closure_rel`) or `max_tension_n`, the largest
    /// tension of any thread class. Absent: [`metrics::DEFAULT_METRICS`] (an empty
    /// list in a plan file is refused; an empty list built in code means the defaults).
    #[serde(default, deserialize_with = "non_empty_metrics")]
    pub metrics: Vec<String>,
    /// Fixed overrides of the base scenario, by dotted key.
    #[serde(default)]
    pub set: toml::Table,
    /// Named cases: each one a set of overrides; an axis of the sweep (outermost).
    #[serde(default)]
    pub case: Vec<Case>,
    /// The swept parameters.
    #[serde(default)]
    pub parameter: Vec<Parameter>,
    /// How the parameters are sampled (default: the full grid).
    #[serde(default)]
    pub sample: Option<Sample>,
    /// Random dispersions of the inputs (Monte Carlo). None with `[monte_carlo]`: the
    /// launch scatter of the scenario's `[dispersion]` table, draw s of every point
    /// being [`Scenario::draw`]`(seed, s)` of that point's scenario.
    #[serde(default)]
    pub dispersion: Vec<Dispersion>,
    /// Monte Carlo settings: how many draws, and the seed.
    #[serde(default)]
    pub monte_carlo: Option<MonteCarlo>,
    /// Decision variables of an optimisation.
    #[serde(default)]
    pub variable: Vec<Variable>,
    /// Objectives of an optimisation.
    #[serde(default)]
    pub objective: Vec<Objective>,
    /// Constraints of an optimisation.
    #[serde(default)]
    pub constraint: Vec<Constraint>,
    /// Optimiser settings.
    #[serde(default)]
    pub optimizer: Option<OptimizerConfig>,
}

/// `metrics = [...]` as written: a list of at least one metric (`metrics = []` is
/// refused, never read as the defaults).
fn non_empty_metrics<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Vec<String>, D::Error> {
    let v = Vec::<String>::deserialize(d)?;
    if v.is_empty() {
        return Err(serde::de::Error::custom(format!(
            "`metrics` is empty: list at least one metric, or leave `metrics` out for the defaults ({})",
            metrics::DEFAULT_METRICS.join(", ")
        )));
    }
    Ok(v)
}

/// A named case: a set of overrides applied on top of `[set]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The case's name (the `case` column of results.csv).
    pub name: String,
    /// Its overrides, by dotted key.
    #[serde(default)]
    pub set: toml::Table,
}

/// One swept parameter.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// The dotted scenario key.
    pub key: String,
    /// Explicit values (numbers, strings or booleans).
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// Lower end of a range or of the sampled box.
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper end of a range or of the sampled box.
    #[serde(default)]
    pub max: Option<f64>,
    /// Number of evenly spaced values from min to max, both included.
    #[serde(default)]
    pub count: Option<usize>,
    /// Spacing of values from min up to max.
    #[serde(default)]
    pub step: Option<f64>,
}

/// How the parameters are sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Every combination of the parameters' values (the first parameter outermost).
    Grid,
    /// A Latin-hypercube sample of the box min..max.
    Lhs,
    /// The first `count` points of the Sobol sequence, scaled to the box min..max.
    Sobol,
    /// A Saltelli sample of `count` base points (`count (d + 2)` points for d
    /// parameters), for first-order and total Sobol indices: `sensitivity.csv`
    /// ([`crate::sensitivity`]).
    Saltelli,
}

/// The `[sample]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// Sampling method. Default `"grid"`.
    #[serde(default = "default_method")]
    pub method: Method,
    /// Points to draw (lhs, sobol, saltelli; a grid takes none).
    #[serde(default)]
    pub count: Option<usize>,
    /// Seed of the Latin hypercube, and of the bootstrap of a Saltelli sample's
    /// intervals. Default 0; a grid and a Sobol sample take none.
    #[serde(default)]
    pub seed: Option<u64>,
}

impl Sample {
    /// The seed, 0 when not given.
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(0)
    }
}

fn default_method() -> Method {
    Method::Grid
}

/// A dispersion's distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    /// Normal: `sd`, and `mean` (default: the nominal value).
    Normal,
    /// Uniform: `min` and `max`, or `half_width` about the nominal value.
    Uniform,
}

/// One random input of a Monte Carlo plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersion {
    /// The dotted scenario key; a final `*` stands for every pilot mass
    /// (`pilots.speed.*` is four independent draws).
    pub key: String,
    /// The distribution.
    pub distribution: Distribution,
    /// Standard deviation (normal).
    #[serde(default)]
    pub sd: Option<f64>,
    /// Mean (normal); default: the nominal value of the run.
    #[serde(default)]
    pub mean: Option<f64>,
    /// Lower bound (uniform).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound (uniform).
    #[serde(default)]
    pub max: Option<f64>,
    /// Half width about the nominal value (uniform).
    #[serde(default)]
    pub half_width: Option<f64>,
}

/// The `[monte_carlo]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// Draws for each parameter point.
    pub samples: usize,
    /// Seed of the draws. Default 0.
    #[serde(default)]
    pub seed: u64,
}

/// One decision variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// The dotted scenario key.
    pub key: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// Whether an objective is maximised, minimised or brought to a target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sense {
    /// Maximise.
    Max,
    /// Minimise.
    Min,
    /// Minimise |value - target| (`value` gives the target): calibration.
    Target,
}

/// A statistic of a metric over a candidate's Monte Carlo draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// Mean.
    Mean,
    /// Sample standard deviation (divisor n - 1).
    Sd,
    /// Smallest value.
    Min,
    /// Largest value.
    Max,
    /// 5 % quantile (linear between order statistics, as everywhere in netcast).
    P05,
    /// 10 % quantile.
    P10,
    /// Median.
    P50,
    /// 90 % quantile.
    P90,
    /// 95 % quantile.
    P95,
    /// The share of draws whose value is at or above `threshold`.
    FractionAbove,
}

impl Statistic {
    /// The statistics that results.csv gives for every metric of a Monte Carlo
    /// optimisation, in column order.
    pub const COLUMNS: [Statistic; 9] = [
        Statistic::Mean,
        Statistic::Sd,
        Statistic::Min,
        Statistic::P05,
        Statistic::P10,
        Statistic::P50,
        Statistic::P90,
        Statistic::P95,
        Statistic::Max,
    ];

    /// Its name in plans and column headers.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::Sd => "sd",
            Statistic::Min => "min",
            Statistic::Max => "max",
            Statistic::P05 => "p05",
            Statistic::P10 => "p10",
            Statistic::P50 => "p50",
            Statistic::P90 => "p90",
            Statistic::P95 => "p95",
            Statistic::FractionAbove => "fraction_above",
        }
    }

    /// The statistic of `values` (NaN for none, and for the sd of fewer than two);
    /// `threshold` is that of [`Statistic::FractionAbove`].
    ///
    /// ```
    /// use netcast_study::plan::Statistic;
    /// let v = [0.3, 0.1, 0.4, 0.2];
    /// assert_eq!(Statistic::Mean.of(&v, None), 0.25);
    /// assert_eq!(Statistic::P50.of(&v, None), 0.25);
    /// assert_eq!(Statistic::FractionAbove.of(&v, Some(0.3)), 0.5);
    /// ```
    pub fn of(self, values: &[f64], threshold: Option<f64>) -> f64 {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| crate::runner::quantile(&v, p);
        match self {
            Statistic::Mean => netcast_io::ensemble::Stats::of(values).mean,
            Statistic::Sd => netcast_io::ensemble::Stats::of(values).sd,
            Statistic::Min => v.first().copied().unwrap_or(f64::NAN),
            Statistic::Max => v.last().copied().unwrap_or(f64::NAN),
            Statistic::P05 => q(0.05),
            Statistic::P10 => q(0.10),
            Statistic::P50 => q(0.50),
            Statistic::P90 => q(0.90),
            Statistic::P95 => q(0.95),
            Statistic::FractionAbove => {
                let t = threshold.expect("fraction_above has a threshold (checked at load)");
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().filter(|&&x| x >= t).count() as f64 / v.len() as f64
                }
            }
        }
    }
}

/// The column of results.csv that holds `metric` under `statistic` (the metric
/// itself without one).
pub fn statistic_column(metric: &str, statistic: Option<Statistic>, threshold: Option<f64>) -> String {
    match statistic {
        None => metric.to_string(),
        Some(Statistic::FractionAbove) => format!("{metric}.fraction_above_{}", threshold.unwrap_or(f64::NAN)),
        Some(s) => format!("{metric}.{}", s.name()),
    }
}

/// One objective.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// The metric (see [`Plan::metrics`]).
    pub metric: String,
    /// `"max"`, `"min"` or `"target"`.
    pub sense: Sense,
    /// The target of `sense = "target"`, in the metric's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// With `[monte_carlo]`: the statistic over each candidate's draws that is
    /// optimised. Default `"mean"`; refused without `[monte_carlo]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistic: Option<Statistic>,
    /// The threshold of `statistic = "fraction_above"`, in the metric's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

/// One constraint on a metric: `min <= metric <= max` (or on a statistic of it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// The metric.
    pub metric: String,
    /// Lower bound.
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound.
    #[serde(default)]
    pub max: Option<f64>,
    /// With `[monte_carlo]`: the statistic bounded. Default `"mean"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistic: Option<Statistic>,
    /// The threshold of `statistic = "fraction_above"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

impl Objective {
    /// The statistic used: the one given, or the mean with `[monte_carlo]`.
    pub fn statistic(&self, monte_carlo: bool) -> Option<Statistic> {
        self.statistic.or(monte_carlo.then_some(Statistic::Mean))
    }
    /// Its column in results.csv.
    pub fn column(&self, monte_carlo: bool) -> String {
        statistic_column(&self.metric, self.statistic(monte_carlo), self.threshold)
    }
}

impl Constraint {
    /// The statistic used: the one given, or the mean with `[monte_carlo]`.
    pub fn statistic(&self, monte_carlo: bool) -> Option<Statistic> {
        self.statistic.or(monte_carlo.then_some(Statistic::Mean))
    }
    /// Its column in results.csv.
    pub fn column(&self, monte_carlo: bool) -> String {
        statistic_column(&self.metric, self.statistic(monte_carlo), self.threshold)
    }
}

/// Checks a statistic and its threshold (`what` names the entry in errors).
fn check_statistic(
    what: &str,
    statistic: Option<Statistic>,
    threshold: Option<f64>,
    monte_carlo: bool,
) -> std::result::Result<(), String> {
    if statistic.is_some() && !monte_carlo {
        return Err(format!("{what}: `statistic` is taken over Monte Carlo draws: add a [monte_carlo] table"));
    }
    match (statistic, threshold) {
        (Some(Statistic::FractionAbove), None) => {
            Err(format!("{what}: `statistic = \"fraction_above\"` needs a `threshold`"))
        }
        (Some(Statistic::FractionAbove), Some(t)) if !t.is_finite() => {
            Err(format!("{what}: `threshold` must be a finite number"))
        }
        (s, Some(_)) if s != Some(Statistic::FractionAbove) => {
            Err(format!("{what}: `threshold` belongs to `statistic = \"fraction_above\"`"))
        }
        _ => Ok(()),
    }
}

/// The `[optimizer]` table (NSGA-II).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerConfig {
    /// Population size: even, at least 4. Default 24.
    #[serde(default = "default_population")]
    pub population: usize,
    /// Generations, the random start included: population x generations runs. Default 10.
    #[serde(default = "default_generations")]
    pub generations: usize,
    /// Seed. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// SBX crossover probability per pair. Default 0.9.
    #[serde(default = "default_crossover_probability")]
    pub crossover_probability: f64,
    /// SBX distribution index. Default 15.
    #[serde(default = "default_crossover_eta")]
    pub crossover_eta: f64,
    /// Polynomial-mutation probability per variable. Default 1 / variables.
    #[serde(default)]
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index. Default 20.
    #[serde(default = "default_mutation_eta")]
    pub mutation_eta: f64,
}

fn default_population() -> usize {
    24
}
fn default_generations() -> usize {
    10
}
fn default_crossover_probability() -> f64 {
    0.9
}
fn default_crossover_eta() -> f64 {
    15.0
}
fn default_mutation_eta() -> f64 {
    20.0
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        OptimizerConfig {
            population: default_population(),
            generations: default_generations(),
            seed: 0,
            crossover_probability: default_crossover_probability(),
            crossover_eta: default_crossover_eta(),
            mutation_probability: None,
            mutation_eta: default_mutation_eta(),
        }
    }
}

/// One input of one run: a dotted key and its value.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    /// The dotted scenario key (or `case` for a named case).
    pub key: String,
    /// The value.
    pub value: toml::Value,
}

/// One run of a study, before it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The run's number in the whole study (0-based), its order in results.csv.
    pub index: usize,
    /// The parameter point (case x grid/sample point) it belongs to.
    pub point: usize,
    /// Its inputs: case, parameters, then dispersions, in column order.
    pub assignments: Vec<Assignment>,
    /// Overrides applied before the assignments and not shown as columns (a case's `set`).
    pub overrides: Vec<Assignment>,
}

/// The resolved run list of a sweep, with what the outputs need to know of its shape.
#[derive(Clone, Debug)]
pub struct RunList {
    /// Every run, in order.
    pub runs: Vec<RunSpec>,
    /// The input columns of results.csv, in order.
    pub columns: Vec<String>,
    /// The columns that are swept parameters (not dispersions, not the case).
    pub parameter_columns: Vec<String>,
    /// The columns that are random dispersions (a draw of a swept key named
    /// `KEY (drawn)`: [`crate::record::column_names`]).
    pub dispersion_columns: Vec<String>,
    /// Parameter points (cases x grid or sample points).
    pub points: usize,
    /// Monte Carlo draws per point (1 without dispersions).
    pub samples: usize,
    /// `(key_1, values_1, key_2, values_2)` when the parameters form a 2-D grid of numbers.
    pub grid2: Option<(String, Vec<f64>, String, Vec<f64>)>,
}

/// A plan read from its file, with its base scenario resolved and `[set]` applied.
#[derive(Clone, Debug)]
pub struct LoadedPlan {
    /// The plan file.
    pub path: PathBuf,
    /// The plan as written.
    pub plan: Plan,
    /// The base scenario with `[set]` applied, validated.
    pub base: Scenario,
    /// The metrics kept, resolved (defaults, objectives and constraints added).
    pub metrics: Vec<String>,
}

/// The value as TOML text, for [`Scenario::set`]; floats keep every digit.
pub fn toml_text(v: &toml::Value) -> String {
    match v {
        // TOML's own spelling of the non-finite floats (Rust's `NaN` and `inf` are
        // not TOML, and read back as a string).
        toml::Value::Float(f) if f.is_nan() => "nan".into(),
        toml::Value::Float(f) if f.is_infinite() => (if *f > 0.0 { "inf" } else { "-inf" }).into(),
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// The value as a CSV cell: strings unquoted, floats with every digit.
pub fn display(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => toml_text(other),
    }
}

/// The value as a number, where it is one (booleans as 0 and 1).
pub fn numeric(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Boolean(b) => Some(if *b { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// Flattens a table of overrides into `(dotted key, value)` pairs, in order.
pub fn flatten(table: &toml::Table) -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// The value of a dotted key in a scenario ([`Scenario::get`]; `list.*` gives the
/// first element), or None for a key it does not have.
pub fn get(scenario: &Scenario, key: &str) -> Option<toml::Value> {
    scenario.get(key).ok()
}

/// Columns of results.csv that are not scenario keys.
pub const PSEUDO_KEYS: [&str; 2] = ["case", "generation"];

/// Applies a list of assignments to a scenario (skipping [`PSEUDO_KEYS`]).
pub fn apply(scenario: &mut Scenario, assignments: &[Assignment]) -> std::result::Result<(), String> {
    for a in assignments {
        if PSEUDO_KEYS.contains(&a.key.as_str()) {
            continue;
        }
        scenario.set(&a.key, &toml_text(&a.value)).map_err(|e| e.to_string())?;
    }
    Ok(())
}

impl Plan {
    /// Parses a plan from its text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Plan> {
        toml::from_str::<Plan>(text)
            .map_err(|e| Error::Plan { path: path.to_path_buf(), message: e.to_string().trim_end().to_string() })
    }
}

impl LoadedPlan {
    /// Reads a plan file, its base scenario, applies `[set]` and checks every key.
    pub fn read(path: &Path) -> Result<LoadedPlan> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
        let plan = Plan::parse(&text, path)?;
        LoadedPlan::from_plan(plan, path)
    }

    /// Resolves a parsed plan; `path` is where it came from (relative bases start there).
    pub fn from_plan(plan: Plan, path: &Path) -> Result<LoadedPlan> {
        let err = |message: String| Error::Plan { path: path.to_path_buf(), message };
        let mut base = match &plan.base {
            None => Scenario::default(),
            Some(b) => {
                let file = path.parent().unwrap_or(Path::new(".")).join(b);
                let text =
                    std::fs::read_to_string(&file).map_err(|e| err(format!("`base` = {}: {e}", file.display())))?;
                // As `netcast run` reads it: a list longer than its key's is refused too.
                netcast_io::scenario_file::ScenarioFile::parse(file, text)
                    .map_err(|e| err(format!("`base`: {e}")))?
                    .scenario
            }
        };
        for (k, v) in flatten(&plan.set) {
            base.set(&k, &toml_text(&v)).map_err(|e| err(format!("[set] `{k}`: {e}")))?;
            // A parameter or a variable is applied after [set]: its value would never be flown.
            let swept = plan.parameter.iter().enumerate().map(|(j, q)| (format!("parameter[{j}]"), &q.key));
            let varied = plan.variable.iter().enumerate().map(|(j, q)| (format!("variable[{j}]"), &q.key));
            if let Some((place, key)) = swept.chain(varied).find(|(_, key)| set_overlaps(&k, key)) {
                return Err(err(format!(
                    "[set] `{k}`: {place} sets `{key}` in every run, so the value of [set] would never be \
                     flown: leave it out of [set]"
                )));
            }
        }
        base.validate().map_err(|e| err(format!("the base scenario with [set] applied is invalid: {e}")))?;
        let mut names: Vec<String> = Vec::new();
        for (i, c) in plan.case.iter().enumerate() {
            if c.name.is_empty() || names.contains(&c.name) {
                return Err(err(format!("case[{i}].name `{}`: names must be non-empty and distinct", c.name)));
            }
            names.push(c.name.clone());
            let mut s = base.clone();
            for (k, v) in flatten(&c.set) {
                s.set(&k, &toml_text(&v)).map_err(|e| err(format!("case[{i}] (`{}`) set `{k}`: {e}", c.name)))?;
                // A parameter is applied after the case's set: the case's value would
                // never be flown.
                if let Some((j, q)) = plan.parameter.iter().enumerate().find(|(_, q)| set_overlaps(&k, &q.key)) {
                    return Err(err(format!(
                        "case[{i}] (`{}`) set `{k}`: parameter[{j}] sweeps `{}`, whose values replace the case's \
                         in every run: set the key in the case or sweep it, not both",
                        c.name, q.key
                    )));
                }
            }
        }
        let method = plan.sample.as_ref().map_or(Method::Grid, |s| s.method);
        if let Some(sample) = &plan.sample {
            let name = if method == Method::Grid { "grid" } else { "sobol sample" };
            if method == Method::Grid && sample.count.is_some() {
                return Err(err(
                    "sample.count: a grid takes no `count` (it runs every combination of the parameters' values); \
                     give `method = \"lhs\"`, `\"sobol\"` or `\"saltelli\"` to sample `count` points"
                        .into(),
                ));
            }
            if matches!(method, Method::Grid | Method::Sobol) && sample.seed.is_some() {
                return Err(err(format!(
                    "sample.seed: a {name} takes no `seed` ({}); a seed is taken by `method = \"lhs\"` and \
                     `\"saltelli\"` (its bootstrap)",
                    if method == Method::Grid {
                        "it draws nothing"
                    } else {
                        "it is the first `count` points of the Sobol sequence, the same points every time"
                    }
                )));
            }
        }
        for (i, p) in plan.parameter.iter().enumerate() {
            check_key(&base, &p.key, &None).map_err(|m| err(format!("parameter[{i}].key: {m}")))?;
            // Applied in order, the later parameter would replace the earlier's
            // values (all or some of them: a list and its element, `pilots.speed.*`
            // and `pilots.speed.1`, `pilots.speed.0` and `pilots.speed.00`).
            if let Some(j) = plan.parameter[..i].iter().position(|q| set_overlaps(&q.key, &p.key)) {
                return Err(err(format!(
                    "parameter[{i}].key `{}` is swept twice (also parameter[{j}], `{}`, sets it): the later                      parameter's values would replace the earlier's in every run; sweep each value once",
                    p.key, plan.parameter[j].key
                )));
            }
            match &p.values {
                // Every listed value: a number finite, and each one that the key
                // takes (its range is the run's to check).
                Some(values) => {
                    for (j, v) in values.iter().enumerate() {
                        if matches!(v, toml::Value::Float(f) if !f.is_finite()) {
                            return Err(err(format!(
                                "parameter[{i}].values[{j}] (`{}`) = {}: allowed finite numbers",
                                p.key,
                                toml_text(v)
                            )));
                        }
                        check_key(&base, &p.key, &Some(v.clone()))
                            .map_err(|m| err(format!("parameter[{i}].values[{j}]: {m}")))?;
                    }
                }
                // `min` and `max`: a key that takes real numbers, or whole numbers on
                // a grid whose every value is whole.
                None => match get(&base, &p.key) {
                    Some(toml::Value::Float(_)) => {}
                    Some(toml::Value::Integer(_)) if method == Method::Grid => {
                        axis_values(&base, p).map_err(|m| err(format!("parameter[{i}] (`{}`): {m}", p.key)))?;
                    }
                    Some(toml::Value::Integer(_)) => {
                        return Err(err(format!(
                            "parameter[{i}].key `{}` takes whole numbers, and a {} sample draws real numbers from \
                             `min` to `max`: sweep it on a grid (`values`, or `min`, `max` and a whole `step`)",
                            p.key,
                            method_name(method)
                        )))
                    }
                    other => {
                        return Err(err(format!(
                            "parameter[{i}].key `{}` is not a number ({}): `min` and `max` give numbers; list its \
                             values instead",
                            p.key,
                            kind(other.as_ref())
                        )))
                    }
                },
            }
        }
        let mut drawn: Vec<(String, usize)> = Vec::new();
        for (i, d) in plan.dispersion.iter().enumerate() {
            for key in dispersion_keys(&d.key) {
                check_key(&base, &key, &None).map_err(|m| err(format!("dispersion[{i}].key: {m}")))?;
                match get(&base, &key) {
                    Some(toml::Value::Float(_)) => {}
                    Some(toml::Value::Integer(_)) => {
                        return Err(err(format!(
                            "dispersion[{i}].key `{key}` takes whole numbers: a dispersion draws real numbers"
                        )))
                    }
                    other => {
                        return Err(err(format!(
                            "dispersion[{i}].key `{key}` is not a number ({}): a dispersion draws real numbers",
                            kind(other.as_ref())
                        )))
                    }
                }
                if let Some((_, j)) = drawn.iter().find(|(k, _)| keys_overlap(k, &key)) {
                    return Err(err(format!(
                        "dispersion[{i}].key `{}`: `{key}` is drawn twice (also by dispersion[{j}])",
                        d.key
                    )));
                }
                drawn.push((key, i));
            }
            d.check().map_err(|m| err(format!("dispersion[{i}] (`{}`): {m}", d.key)))?;
        }
        if !plan.dispersion.is_empty() && plan.monte_carlo.is_none() {
            return Err(err("[[dispersion]] needs a [monte_carlo] table with `samples`".into()));
        }
        if let Some(mc) = &plan.monte_carlo {
            if mc.samples == 0 {
                return Err(err("monte_carlo.samples must be at least 1".into()));
            }
            if mc.samples > MAX_RUNS {
                return Err(err(format!("monte_carlo.samples = {}: too many (at most {MAX_RUNS})", mc.samples)));
            }
        }
        for (i, v) in plan.variable.iter().enumerate() {
            check_key(&base, &v.key, &None).map_err(|m| err(format!("variable[{i}].key: {m}")))?;
            match get(&base, &v.key) {
                Some(toml::Value::Float(_)) => {}
                Some(toml::Value::Integer(_)) => {
                    return Err(err(format!(
                        "variable[{i}].key `{}` takes whole numbers: a variable takes the real numbers from min to max",
                        v.key
                    )))
                }
                other => {
                    return Err(err(format!(
                    "variable[{i}].key `{}` is not a number ({}): a variable takes the real numbers from min to max",
                    v.key,
                    kind(other.as_ref())
                )))
                }
            }
            if let Some(j) = plan.variable[..i].iter().position(|w| keys_overlap(&w.key, &v.key)) {
                return Err(err(format!(
                    "variable[{i}].key `{}` is given twice (also variable[{j}], `{}`)",
                    v.key, plan.variable[j].key
                )));
            }
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                return Err(err(format!("variable[{i}] (`{}`): needs finite min < max", v.key)));
            }
        }
        let mc = plan.monte_carlo.is_some();
        for (i, o) in plan.objective.iter().enumerate() {
            let what = format!("objective[{i}] (`{}`)", o.metric);
            check_statistic(&what, o.statistic, o.threshold, mc).map_err(err)?;
            match (o.sense, o.value) {
                (Sense::Target, None) => return Err(err(format!("{what}: `sense = \"target\"` needs a `value`"))),
                (Sense::Target, Some(v)) if !v.is_finite() => {
                    return Err(err(format!("{what}: `value` must be a finite number")))
                }
                (Sense::Max | Sense::Min, Some(_)) => {
                    return Err(err(format!("{what}: `value` is the target of `sense = \"target\"`")))
                }
                _ => {}
            }
            // An objective is a column of pareto.csv and a best_<column>.toml.
            let column = o.column(mc);
            if let Some(j) = plan.objective[..i].iter().position(|p| p.column(mc) == column) {
                return Err(err(format!(
                    "{what}: objective[{j}] ranks by `{column}` too, and each objective has a column of its own in \
                     pareto.csv and a best_<column>.toml: give each objective another metric or statistic"
                )));
            }
        }
        for (i, c) in plan.constraint.iter().enumerate() {
            if c.min.is_none() && c.max.is_none() {
                return Err(err(format!("constraint[{i}] (`{}`): give `min`, `max` or both", c.metric)));
            }
            for (field, bound) in [("min", c.min), ("max", c.max)] {
                if let Some(x) = bound.filter(|x| !x.is_finite()) {
                    return Err(err(format!(
                        "constraint[{i}].{field} (`{}`) = {}: allowed a finite number",
                        c.metric,
                        toml_text(&toml::Value::Float(x))
                    )));
                }
            }
            if let (Some(lo), Some(hi)) = (c.min, c.max) {
                if lo > hi {
                    return Err(err(format!(
                        "constraint[{i}].min (`{}`) = {lo} is above constraint[{i}].max = {hi}: allowed min <= max",
                        c.metric
                    )));
                }
            }
            check_statistic(&format!("constraint[{i}] (`{}`)", c.metric), c.statistic, c.threshold, mc).map_err(err)?;
        }
        if let Some(o) = &plan.optimizer {
            if o.population < 4 || o.generations < 1 {
                return Err(err("optimizer: population must be at least 4 and generations at least 1".into()));
            }
            if o.population.checked_mul(o.generations).is_none_or(|n| n > MAX_RUNS) {
                return Err(err(format!(
                    "optimizer: population {} x generations {}: too many runs (at most {MAX_RUNS})",
                    o.population, o.generations
                )));
            }
            if o.population % 2 == 1 {
                return Err(err(format!(
                    "optimizer.population = {}: allowed an even number, at least 4 (NSGA-II breeds pairs)",
                    o.population
                )));
            }
            if !(0.0..=1.0).contains(&o.crossover_probability)
                || o.mutation_probability.is_some_and(|p| !(0.0..=1.0).contains(&p))
            {
                let (field, p) = if (0.0..=1.0).contains(&o.crossover_probability) {
                    ("mutation_probability", o.mutation_probability.unwrap_or(f64::NAN))
                } else {
                    ("crossover_probability", o.crossover_probability)
                };
                return Err(err(format!(
                    "optimizer.{field} = {}: probabilities must lie in [0, 1]",
                    toml_text(&toml::Value::Float(p))
                )));
            }
            for (field, eta) in [("crossover_eta", o.crossover_eta), ("mutation_eta", o.mutation_eta)] {
                if !(eta.is_finite() && eta >= 0.0) {
                    return Err(err(format!(
                        "optimizer.{field} = {}: allowed a finite number >= 0 (a distribution index)",
                        toml_text(&toml::Value::Float(eta))
                    )));
                }
            }
        }
        for (i, m) in plan.metrics.iter().enumerate() {
            if let Some(j) = plan.metrics[..i].iter().position(|n| n == m) {
                return Err(err(format!("metrics[{i}] `{m}` is listed twice (also metrics[{j}])")));
            }
        }
        let mut metrics: Vec<String> = if plan.metrics.is_empty() {
            metrics::DEFAULT_METRICS.iter().map(|s| s.to_string()).collect()
        } else {
            plan.metrics.clone()
        };
        for m in plan.objective.iter().map(|o| &o.metric).chain(plan.constraint.iter().map(|c| &c.metric)) {
            if !metrics.contains(m) {
                metrics.push(m.clone());
            }
        }
        for (i, m) in metrics.iter().enumerate() {
            metrics::check(m).map_err(|e| err(format!("metric `{m}` (metrics[{i}] or an objective): {e}")))?;
        }
        Ok(LoadedPlan { path: path.to_path_buf(), plan, base, metrics })
    }

    /// The run list of a sweep: cases x (grid or sample) x Monte Carlo draws.
    pub fn sweep_runs(&self) -> Result<RunList> {
        let err = |message: String| Error::Plan { path: self.path.clone(), message };
        let p = &self.plan;
        if !p.variable.is_empty() || !p.objective.is_empty() || p.optimizer.is_some() {
            return Err(err(
                "this plan has [[variable]], [[objective]] or [optimizer]: run it with `optimize`, not `sweep`".into(),
            ));
        }
        let method = p.sample.as_ref().map_or(Method::Grid, |s| s.method);
        // Parameter points, each a list of values in parameter order.
        let points: Vec<Vec<toml::Value>> = match method {
            Method::Grid => {
                let axes: Vec<Vec<toml::Value>> = p
                    .parameter
                    .iter()
                    .enumerate()
                    .map(|(i, q)| {
                        axis_values(&self.base, q).map_err(|m| err(format!("parameter[{i}] (`{}`): {m}", q.key)))
                    })
                    .collect::<Result<_>>()?;
                // Refuse a study too big to list before listing it.
                let cases = p.case.len().max(1);
                let samples = p.monte_carlo.as_ref().map_or(1, |mc| mc.samples.max(1));
                let total = axes.iter().try_fold(cases.saturating_mul(samples), |n, a| n.checked_mul(a.len()));
                if total.is_none_or(|n| n > MAX_RUNS) {
                    let sizes: Vec<String> = axes.iter().map(|a| a.len().to_string()).collect();
                    return Err(err(format!(
                        "{cases} case(s) x {} grid values x {samples} draw(s): too many runs (at most {MAX_RUNS})",
                        sizes.join(" x ")
                    )));
                }
                let mut pts: Vec<Vec<toml::Value>> = vec![Vec::new()];
                for axis in &axes {
                    pts = pts
                        .iter()
                        .flat_map(|pt| {
                            axis.iter().map(move |v| {
                                let mut q = pt.clone();
                                q.push(v.clone());
                                q
                            })
                        })
                        .collect();
                }
                pts
            }
            Method::Lhs | Method::Sobol | Method::Saltelli => {
                let s = p.sample.as_ref().expect("method given");
                let n =
                    s.count.filter(|&n| n > 0).ok_or_else(|| err("sample.count: give the number of points".into()))?;
                let samples = p.monte_carlo.as_ref().map_or(1, |mc| mc.samples.max(1));
                let per_point = if method == Method::Saltelli { p.parameter.len() + 2 } else { 1 };
                if n.saturating_mul(per_point).saturating_mul(samples).saturating_mul(p.case.len().max(1)) > MAX_RUNS {
                    return Err(err(format!("sample.count = {n}: too many runs (at most {MAX_RUNS})")));
                }
                if method == Method::Saltelli && n < 2 {
                    return Err(err(format!(
                        "sample.count = {n}: a saltelli sample needs at least 2 base points (the indices are \
                         ratios to the variance of the outputs at the base points, which one point does not have)"
                    )));
                }
                if method == Method::Saltelli && !p.case.is_empty() {
                    return Err(err(
                        "[sample]: a saltelli sample takes no [[case]] (its runs are its own design)".into()
                    ));
                }
                let mut boxes = Vec::new();
                for (i, q) in p.parameter.iter().enumerate() {
                    match (q.min, q.max, &q.values, q.count, q.step) {
                        (Some(lo), Some(hi), None, None, None) if lo.is_finite() && hi.is_finite() && lo < hi => {
                            boxes.push((lo, hi))
                        }
                        _ => {
                            return Err(err(format!(
                            "parameter[{i}] (`{}`): a {} sample needs `min` < `max` only (no values, count or step)",
                            q.key,
                            match method {
                                Method::Lhs => "lhs",
                                Method::Sobol => "sobol",
                                _ => "saltelli",
                            }
                        )))
                        }
                    }
                }
                if boxes.is_empty() {
                    return Err(err("[sample]: an lhs or sobol sample needs at least one [[parameter]]".into()));
                }
                let unit = match method {
                    Method::Lhs => latin_hypercube(n, boxes.len(), s.seed()),
                    Method::Sobol => sobol::sobol(n, boxes.len()).map_err(|m| err(format!("[sample]: {m}")))?,
                    _ => crate::sensitivity::saltelli_points(n, boxes.len())
                        .map_err(|m| err(format!("[sample]: {m}")))?,
                };
                unit.iter()
                    .map(|u| {
                        u.iter().zip(&boxes).map(|(&x, &(lo, hi))| toml::Value::Float(lo + (hi - lo) * x)).collect()
                    })
                    .collect()
            }
        };
        let grid2 = if method == Method::Grid && p.parameter.len() == 2 && p.case.is_empty() {
            let a = p.parameter[0].grid_values().ok().map(|v| v.iter().filter_map(numeric).collect::<Vec<_>>());
            let b = p.parameter[1].grid_values().ok().map(|v| v.iter().filter_map(numeric).collect::<Vec<_>>());
            match (a, b) {
                (Some(a), Some(b))
                    if a.len() > 1
                        && b.len() > 1
                        && Some(a.len()) == p.parameter[0].grid_values().ok().map(|v| v.len())
                        && Some(b.len()) == p.parameter[1].grid_values().ok().map(|v| v.len()) =>
                {
                    Some((p.parameter[0].key.clone(), a, p.parameter[1].key.clone(), b))
                }
                _ => None,
            }
        } else {
            None
        };
        let (samples, draw_keys, draws) = self.draws();
        let cases: Vec<Option<&Case>> = if p.case.is_empty() { vec![None] } else { p.case.iter().map(Some).collect() };
        let mut columns = Vec::new();
        if !p.case.is_empty() {
            columns.push("case".to_string());
        }
        let parameter_columns: Vec<String> = p.parameter.iter().map(|q| q.key.clone()).collect();
        columns.extend(parameter_columns.iter().cloned());
        // A draw of a swept key is named `KEY (drawn)`: the key's column holds the swept value.
        let head = columns.len();
        columns.extend(draw_keys.iter().cloned());
        let columns = crate::record::column_names(columns.iter().map(String::as_str));
        let dispersion_columns = columns[head..].to_vec();
        let mut runs = Vec::new();
        let mut point = 0;
        for case in &cases {
            for values in &points {
                let mut nominal = self.base.clone();
                let mut head = Vec::new();
                let mut overrides = Vec::new();
                if let Some(c) = case {
                    head.push(Assignment { key: "case".into(), value: toml::Value::String(c.name.clone()) });
                    for (k, v) in flatten(&c.set) {
                        nominal.set(&k, &toml_text(&v)).expect("checked at load");
                        overrides.push(Assignment { key: k, value: v });
                    }
                }
                for (q, v) in p.parameter.iter().zip(values) {
                    head.push(Assignment { key: q.key.clone(), value: v.clone() });
                    // A value of the wrong type is a failed run later, not a plan error.
                    let _ = nominal.set(&q.key, &toml_text(v));
                }
                for inputs in self.draw_inputs(&nominal, &draw_keys, &draws).into_iter().take(samples) {
                    let mut assignments = head.clone();
                    assignments.extend(inputs);
                    runs.push(RunSpec { index: runs.len(), point, assignments, overrides: overrides.clone() });
                }
                point += 1;
            }
        }
        Ok(RunList { runs, columns, parameter_columns, dispersion_columns, points: point, samples, grid2 })
    }

    /// The inputs of each Monte Carlo draw about the point `nominal` (one list of
    /// assignments per draw, in the order of `keys`; one empty list without
    /// `[monte_carlo]`), from [`LoadedPlan::draws`]. Draw s of every point is the
    /// same draw (common random numbers). Without `[[dispersion]]` it is
    /// [`Scenario::draw`]`(seed, s)` of the point's own scenario: its launch
    /// scattered by its `[dispersion]` table.
    pub fn draw_inputs(&self, nominal: &Scenario, keys: &[String], draws: &Draws) -> Vec<Vec<Assignment>> {
        let p = &self.plan;
        match &p.monte_carlo {
            Some(mc) if p.dispersion.is_empty() => (0..mc.samples)
                .map(|s| {
                    nominal
                        .draw(mc.seed, s)
                        .launch_inputs()
                        .into_iter()
                        .map(|(key, value)| Assignment { key, value: toml::Value::Float(value) })
                        .collect()
                })
                .collect(),
            _ => draws
                .iter()
                .map(|row| {
                    keys.iter()
                        .zip(row)
                        .map(|(key, (d, z))| {
                            let nominal_value = get(nominal, key).as_ref().and_then(numeric).unwrap_or(0.0);
                            Assignment { key: key.clone(), value: toml::Value::Float(d.value(nominal_value, *z)) }
                        })
                        .collect()
                })
                .collect(),
        }
    }

    /// The Monte Carlo draws: `(samples, keys, draws[sample][key])`, each draw a unit
    /// variate (standard normal or uniform in [0, 1)) with its dispersion; all drawn
    /// at once, in run order, from the seed alone. Without `[[dispersion]]` the
    /// scenario's own table is drawn per point by [`LoadedPlan::draw_inputs`].
    pub fn draws(&self) -> (usize, Vec<String>, Draws) {
        let p = &self.plan;
        let Some(mc) = &p.monte_carlo else { return (1, Vec::new(), vec![Vec::new()]) };
        if p.dispersion.is_empty() {
            // The scenario's [dispersion] table: drawn per point in `sweep_runs`.
            let keys = self.base.launch_inputs().into_iter().map(|(k, _)| k).collect();
            return (mc.samples, keys, vec![Vec::new(); mc.samples]);
        }
        let mut keys = Vec::new();
        let mut which = Vec::new();
        for d in &p.dispersion {
            for k in dispersion_keys(&d.key) {
                keys.push(k);
                which.push(d.clone());
            }
        }
        let mut rng = Rng::new(mc.seed);
        let draws = (0..mc.samples)
            .map(|_| {
                which
                    .iter()
                    .map(|d| {
                        let z = match d.distribution {
                            Distribution::Normal => rng.normal(),
                            Distribution::Uniform => rng.uniform(),
                        };
                        (d.clone(), z)
                    })
                    .collect()
            })
            .collect();
        (mc.samples, keys, draws)
    }
}

/// Monte Carlo draws, `[sample][key]`: each a unit variate with its dispersion.
pub type Draws = Vec<Vec<(Dispersion, f64)>>;

/// Expands `pilots.speed.*` into the four pilot keys.
pub fn dispersion_keys(key: &str) -> Vec<String> {
    match key.strip_suffix(".*") {
        Some(stem) => (0..netcast_core::scenario::PILOT_COUNT).map(|i| format!("{stem}.{i}")).collect(),
        None => vec![key.to_string()],
    }
}

/// Whether a value set at `set` (a key of `[set]` or of a case's `set`, which may
/// be a whole array: `pilots.speed`) is one that `key` (a swept or varied key,
/// which may be `pilots.speed.*`) sets too.
fn set_overlaps(set: &str, key: &str) -> bool {
    let (set, key) = (canonical(set), canonical(key));
    let within = |a: &str, b: &str| b.strip_prefix(a).is_some_and(|rest| rest.starts_with('.'));
    keys_overlap(&key, &set) || within(&set, &key) || within(&key, &set)
}

/// Whether two dotted keys set the same value (`pilots.speed.*` stands for every
/// pilot; `pilots.speed.00` is `pilots.speed.0`, as [`Scenario::set`] reads it).
pub fn keys_overlap(a: &str, b: &str) -> bool {
    let b = dispersion_keys(&canonical(b));
    dispersion_keys(&canonical(a)).iter().any(|k| b.contains(k))
}

/// A dotted key with each list index as [`Scenario::set`] reads it (`00` and `+0`
/// are `0`), so that two spellings of one value compare equal.
pub(crate) fn canonical(key: &str) -> String {
    let part = |s: &str| s.parse::<usize>().map_or_else(|_| s.to_string(), |i| i.to_string());
    key.split('.').map(part).collect::<Vec<_>>().join(".")
}

/// A method's name in plans.
fn method_name(method: Method) -> &'static str {
    match method {
        Method::Grid => "grid",
        Method::Lhs => "lhs",
        Method::Sobol => "sobol",
        Method::Saltelli => "saltelli",
    }
}

/// What a key's value is, for messages.
fn kind(v: Option<&toml::Value>) -> &'static str {
    match v {
        Some(toml::Value::Float(_)) => "it takes real numbers",
        Some(toml::Value::Integer(_)) => "it takes whole numbers",
        Some(toml::Value::Boolean(_)) => "it takes true or false",
        Some(toml::Value::String(_)) => "it takes text",
        Some(toml::Value::Array(_)) => "it takes a list",
        _ => "it has no value to read",
    }
}

/// The values of a grid axis as the key takes them: [`Parameter::grid_values`];
/// a range (`min`, `max`) over a key that takes whole numbers gives whole numbers,
/// and is refused where one of its values is not whole.
pub fn axis_values(base: &Scenario, q: &Parameter) -> std::result::Result<Vec<toml::Value>, String> {
    let values = q.grid_values()?;
    if q.values.is_some() || !matches!(get(base, &q.key), Some(toml::Value::Integer(_))) {
        return Ok(values);
    }
    values
        .into_iter()
        .map(|v| match v {
            toml::Value::Float(x) => {
                let r = x.round();
                if (x - r).abs() <= 1e-9 * r.abs().max(1.0) && r.abs() < 9.0e15 {
                    Ok(toml::Value::Integer(r as i64))
                } else {
                    Err(format!(
                        "`{}` takes whole numbers, and this range gives {x}: give a whole `min`, `max` and `step` \
                         (or a `count` that lands on whole numbers), or list the `values`",
                        q.key
                    ))
                }
            }
            other => Ok(other),
        })
        .collect()
}

/// Checks that a key names a scenario field (with a sample value where one is known).
fn check_key(base: &Scenario, key: &str, value: &Option<toml::Value>) -> std::result::Result<(), String> {
    let mut s = base.clone();
    let current = get(base, key).ok_or_else(|| {
        let e = s.set(key, "0").err().map(|e| e.to_string()).unwrap_or_else(|| format!("unknown key `{key}`"));
        format!("`{key}`: {e}")
    })?;
    if matches!(current, toml::Value::Table(_)) {
        return Err(format!("`{key}` is a table of settings, not one setting"));
    }
    if let Some(v) = value {
        s.set(key, &toml_text(v)).map_err(|e| format!("`{key}` = {}: {e}", toml_text(v)))?;
    }
    Ok(())
}

impl Parameter {
    /// The values of a grid axis: `values`, or `min..max` by `count` or `step`.
    pub fn grid_values(&self) -> std::result::Result<Vec<toml::Value>, String> {
        match (&self.values, self.min, self.max, self.count, self.step) {
            (Some(v), None, None, None, None) => {
                if v.is_empty() {
                    Err("`values` is empty".into())
                } else {
                    Ok(v.clone())
                }
            }
            (None, Some(lo), Some(hi), Some(n), None) => {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) || n == 0 || (n == 1 && lo != hi) {
                    return Err("needs finite `min` <= `max` and `count` >= 2 (or 1 with min = max)".into());
                }
                if n > MAX_RUNS {
                    return Err(format!("`count` = {n}: too many values (at most {MAX_RUNS})"));
                }
                Ok((0..n)
                    .map(|i| {
                        let x = if n == 1 {
                            lo
                        } else if i == n - 1 {
                            hi
                        } else {
                            lo + (hi - lo) * i as f64 / (n - 1) as f64
                        };
                        toml::Value::Float(x)
                    })
                    .collect())
            }
            (None, Some(lo), Some(hi), None, Some(step)) => {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi && step.is_finite() && step > 0.0) {
                    return Err("needs finite `min` <= `max` and `step` > 0".into());
                }
                // Counted as a float first: a tiny step gives more values than a usize
                // holds (the cast saturates, and the + 1 would wrap to no values).
                let steps = ((hi - lo) / step + 1e-9).floor();
                if steps >= MAX_RUNS as f64 {
                    return Err(format!(
                        "`step` = {step:e}: {} values from min to max: too many values (at most {MAX_RUNS})",
                        if steps.is_finite() { format!("{:e}", steps + 1.0) } else { "infinitely many".into() }
                    ));
                }
                let n = steps as usize + 1;
                Ok((0..n).map(|i| toml::Value::Float(lo + step * i as f64)).collect())
            }
            _ => Err("give either `values = [...]`, or `min`, `max` and one of `count` or `step`".into()),
        }
    }
}

impl Dispersion {
    fn check(&self) -> std::result::Result<(), String> {
        let finite = |x: Option<f64>| x.is_none_or(|v| v.is_finite());
        if !(finite(self.sd) && finite(self.mean) && finite(self.min) && finite(self.max) && finite(self.half_width)) {
            return Err("values must be finite".into());
        }
        match self.distribution {
            Distribution::Normal => match (self.sd, self.min, self.max, self.half_width) {
                (Some(sd), None, None, None) if sd >= 0.0 => Ok(()),
                _ => Err("a normal dispersion takes `sd` >= 0 and optionally `mean`".into()),
            },
            Distribution::Uniform => match (self.sd, self.mean, self.min, self.max, self.half_width) {
                (None, None, Some(lo), Some(hi), None) if lo <= hi => Ok(()),
                (None, None, None, None, Some(h)) if h >= 0.0 => Ok(()),
                _ => Err("a uniform dispersion takes `min` <= `max`, or `half_width` >= 0".into()),
            },
        }
    }

    /// The drawn value from a unit variate `z` (standard normal, or uniform in [0, 1)).
    pub fn value(&self, nominal: f64, z: f64) -> f64 {
        match self.distribution {
            Distribution::Normal => self.mean.unwrap_or(nominal) + self.sd.unwrap_or(0.0) * z,
            Distribution::Uniform => match (self.min, self.max) {
                (Some(lo), Some(hi)) => lo + (hi - lo) * z,
                _ => {
                    let h = self.half_width.unwrap_or(0.0);
                    nominal - h + 2.0 * h * z
                }
            },
        }
    }
}

/// A Latin-hypercube sample of `n` points in [0, 1)^d: in each dimension every one of
/// the n strata holds exactly one point, placed at random within it.
pub fn latin_hypercube(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed);
    let perms: Vec<Vec<usize>> = (0..d).map(|_| rng.permutation(n)).collect();
    (0..n).map(|i| (0..d).map(|j| (perms[j][i] as f64 + rng.uniform()) / n as f64).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<LoadedPlan> {
        LoadedPlan::from_plan(Plan::parse(text, Path::new("t.toml"))?, Path::new("t.toml"))
    }

    #[test]
    fn unknown_keys_are_named() {
        let e = load("[[parameter]]\nkey = \"belts.force\"\nvaluez = [1]\n").unwrap_err().to_string();
        assert!(e.contains("valuez") && e.contains("line 3"), "{e}");
        let e = load("[[parameter]]\nkey = \"belts.forse\"\nvalues = [1]\n").unwrap_err().to_string();
        assert!(e.contains("parameter[0].key") && e.contains("belts.forse"), "{e}");
        let e = load("[set]\n\"net.nodes_per_edgee\" = 4\n").unwrap_err().to_string();
        assert!(e.contains("[set] `net.nodes_per_edgee`"), "{e}");
        let e = load("metrics = [\"efective_time_s\"]\n").unwrap_err().to_string();
        assert!(e.contains("efective_time_s"), "{e}");
        let e = load("[optimizer]\npopulaton = 4\n").unwrap_err().to_string();
        assert!(e.contains("populaton"), "{e}");
    }

    #[test]
    fn grid_is_the_product_first_parameter_outermost() {
        let p = load(
            "[set]\nnet.nodes_per_edge = 4\n[[parameter]]\nkey = \"belts.force\"\nvalues = [5, 10]\n\
             [[parameter]]\nkey = \"brake.force\"\nmin = 0.0\nmax = 1.0\ncount = 3\n",
        )
        .unwrap();
        assert_eq!(p.base.net.nodes_per_edge, 4);
        let l = p.sweep_runs().unwrap();
        assert_eq!(l.runs.len(), 6);
        let cell = |r: usize, c: usize| display(&l.runs[r].assignments[c].value);
        assert_eq!((cell(0, 0), cell(0, 1)), ("5".into(), "0.0".into()));
        assert_eq!((cell(1, 0), cell(1, 1)), ("5".into(), "0.5".into()));
        assert_eq!((cell(5, 0), cell(5, 1)), ("10".into(), "1.0".into()));
        assert!(l.grid2.is_some());
    }

    #[test]
    fn step_ranges_include_the_end() {
        let q = Parameter { key: "x".into(), min: Some(0.0), max: Some(1.0), step: Some(0.25), ..Default::default() };
        assert_eq!(q.grid_values().unwrap().len(), 5);
    }

    #[test]
    fn latin_hypercube_is_stratified() {
        let p = latin_hypercube(10, 3, 5);
        for j in 0..3 {
            let mut cells: Vec<usize> = p.iter().map(|q| (q[j] * 10.0) as usize).collect();
            cells.sort();
            assert_eq!(cells, (0..10).collect::<Vec<_>>());
        }
        assert_eq!(p, latin_hypercube(10, 3, 5));
        assert_ne!(p, latin_hypercube(10, 3, 6));
    }

    #[test]
    fn dispersions_expand_per_pilot_and_are_seeded() {
        let text = "[monte_carlo]\nsamples = 5\nseed = 9\n[[dispersion]]\nkey = \"pilots.speed.*\"\n\
                    distribution = \"normal\"\nsd = 0.5\n[[dispersion]]\nkey = \"pilots.angle.2\"\n\
                    distribution = \"uniform\"\nhalf_width = 2.0\n";
        let l = load(text).unwrap().sweep_runs().unwrap();
        assert_eq!(l.runs.len(), 5);
        assert_eq!(l.columns.len(), 5);
        assert_eq!(l.columns[0], "pilots.speed.0");
        let again = load(text).unwrap().sweep_runs().unwrap();
        assert_eq!(l.runs, again.runs);
        for r in &l.runs {
            let a = numeric(&r.assignments[4].value).unwrap();
            assert!((43.0..47.0).contains(&a));
        }
        let e = load("[[dispersion]]\nkey = \"pilots.speed.0\"\ndistribution = \"normal\"\nsd = 1\n").unwrap_err();
        assert!(e.to_string().contains("[monte_carlo]"));
    }

    #[test]
    fn monte_carlo_without_dispersions_draws_the_scenarios_table() {
        let text = "[monte_carlo]\nsamples = 3\nseed = 5\n[set]\n\"dispersion.speed_sd\" = 0.4\n\
                    [[case]]\nname = \"both\"\n[[case]]\nname = \"calm\"\n\
                    set = { \"dispersion.speed_sd\" = 0.0, \"dispersion.angle_sd\" = 0.0, \
                    \"dispersion.azimuth_sd\" = 0.0, \"dispersion.mass_sd\" = 0.0, \"dispersion.delay_max\" = 0.0 }\n";
        let p = load(text).unwrap();
        assert_eq!(p.base.dispersion.speed_sd, 0.4);
        let l = p.sweep_runs().unwrap();
        assert_eq!(l.runs.len(), 6);
        let keys: Vec<String> = p.base.launch_inputs().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys.len(), 20);
        assert_eq!(l.dispersion_columns, keys);
        assert_eq!(&l.columns[1..], &keys[..]);
        for s in 0..3 {
            // Draw s of the first case is the scenario's own draw s ...
            let want = p.base.draw(5, s).launch_inputs();
            let got: Vec<(String, f64)> =
                l.runs[s].assignments[1..].iter().map(|a| (a.key.clone(), numeric(&a.value).unwrap())).collect();
            assert_eq!(got, want);
            // ... and the case without scatter flies the nominal launch.
            let calm: Vec<f64> = l.runs[3 + s].assignments[1..].iter().map(|a| numeric(&a.value).unwrap()).collect();
            let nominal: Vec<f64> = p.base.launch_inputs().into_iter().map(|(_, v)| v).collect();
            assert_eq!(calm, nominal);
        }
        assert_ne!(l.runs[0].assignments, l.runs[1].assignments);
        // A plan's own [[dispersion]] replaces the table: only its keys are drawn.
        let own = load(&format!("{text}[[dispersion]]\nkey = \"pilots.speed.1\"\ndistribution = \"normal\"\nsd = 1\n"))
            .unwrap()
            .sweep_runs()
            .unwrap();
        assert_eq!(own.dispersion_columns, vec!["pilots.speed.1"]);
    }

    #[test]
    fn sobol_and_lhs_fill_the_box() {
        let text =
            "[sample]\nmethod = \"sobol\"\ncount = 8\n[[parameter]]\nkey = \"belts.force\"\nmin = 2.0\nmax = 18.0\n";
        let l = load(text).unwrap().sweep_runs().unwrap();
        let xs: Vec<f64> = l.runs.iter().map(|r| numeric(&r.assignments[0].value).unwrap()).collect();
        assert_eq!(xs, vec![2.0, 10.0, 14.0, 6.0, 8.0, 16.0, 12.0, 4.0]);
    }

    #[test]
    fn cases_are_an_axis() {
        let text = "[[case]]\nname = \"no-control\"\nset = { \"belts.enabled\" = false, \"brake.force\" = 0.0 }\n\
                    [[case]]\nname = \"paper\"\n[[parameter]]\nkey = \"duration\"\nvalues = [0.1, 0.2]\n";
        let l = load(text).unwrap().sweep_runs().unwrap();
        assert_eq!(l.runs.len(), 4);
        assert_eq!(l.columns, vec!["case", "duration"]);
        assert_eq!(display(&l.runs[2].assignments[0].value), "paper");
    }

    /// The refusal of a plan: its message.
    fn refused(text: &str) -> String {
        load(&format!("[set]\nduration = 0.3\n{text}")).expect_err("refused").to_string()
    }

    #[test]
    fn keys_that_are_not_real_numbers_are_refused_where_only_numbers_go() {
        let range = "[[parameter]]\nkey = \"belts.enabled\"\nmin = 0.0\nmax = 1.0\ncount = 2\n";
        let e = refused(range);
        assert!(e.contains("parameter[0].key `belts.enabled` is not a number") && e.contains("true or false"), "{e}");
        let e = refused(
            "[sample]\nmethod = \"lhs\"\ncount = 2\n[[parameter]]\nkey = \"belts.enabled\"\nmin = 0.0\nmax = 1.0\n",
        );
        assert!(e.contains("parameter[0].key `belts.enabled` is not a number"), "{e}");
        let e = refused(
            "[[variable]]\nkey = \"belts.enabled\"\nmin = 0.0\nmax = 1.0\n\
             [[objective]]\nmetric = \"effective_time_s\"\nsense = \"max\"\n",
        );
        assert!(e.contains("variable[0].key `belts.enabled` is not a number"), "{e}");
        let e = refused(
            "[monte_carlo]\nsamples = 2\n[[dispersion]]\nkey = \"belts.enabled\"\ndistribution = \"normal\"\nsd = 0.1\n",
        );
        assert!(e.contains("dispersion[0].key `belts.enabled` is not a number"), "{e}");
        let e = refused(
            "[monte_carlo]\nsamples = 2\n[[dispersion]]\nkey = \"net.nodes_per_edge\"\ndistribution = \"normal\"\nsd = 1\n",
        );
        assert!(e.contains("dispersion[0].key `net.nodes_per_edge`") && e.contains("whole numbers"), "{e}");
        // A sample draws real numbers: not for a key of whole numbers.
        let e = refused(
            "[sample]\nmethod = \"sobol\"\ncount = 2\n[[parameter]]\nkey = \"net.nodes_per_edge\"\nmin = 4\nmax = 6\n",
        );
        assert!(e.contains("parameter[0].key `net.nodes_per_edge` takes whole numbers"), "{e}");
    }

    #[test]
    fn a_range_over_a_key_of_whole_numbers_gives_whole_numbers_or_is_refused() {
        let l = load("[[parameter]]\nkey = \"net.nodes_per_edge\"\nmin = 4\nmax = 6\ncount = 3\n")
            .unwrap()
            .sweep_runs()
            .unwrap();
        let v: Vec<toml::Value> = l.runs.iter().map(|r| r.assignments[0].value.clone()).collect();
        assert_eq!(v, vec![toml::Value::Integer(4), toml::Value::Integer(5), toml::Value::Integer(6)]);
        let l = load("[[parameter]]\nkey = \"net.nodes_per_edge\"\nmin = 4\nmax = 8\nstep = 2\n")
            .unwrap()
            .sweep_runs()
            .unwrap();
        assert_eq!(l.runs.iter().map(|r| display(&r.assignments[0].value)).collect::<Vec<_>>(), ["4", "6", "8"]);
        let e = refused("[[parameter]]\nkey = \"net.nodes_per_edge\"\nmin = 4\nmax = 6\nstep = 0.5\n");
        assert!(e.contains("parameter[0] (`net.nodes_per_edge`)") && e.contains("gives 4.5"), "{e}");
    }

    #[test]
    fn a_tiny_step_is_too_many_values_not_none() {
        let text = "[[parameter]]\nkey = \"belts.force\"\nmin = 0.0\nmax = 1.0\nstep = 1e-300\n";
        let e = load(text).unwrap().sweep_runs().expect_err("refused").to_string();
        assert!(e.contains("parameter[0] (`belts.force`)") && e.contains("too many values (at most 1000000)"), "{e}");
        let q = Parameter { key: "x".into(), min: Some(0.0), max: Some(1.0), step: Some(1e-300), ..Default::default() };
        assert!(q.grid_values().is_err());
    }

    #[test]
    fn a_case_that_sets_a_swept_key_is_refused_naming_both() {
        let e = refused(
            "[[case]]\nname = \"a\"\nset = { \"belts.force\" = 3.0 }\n\
             [[parameter]]\nkey = \"belts.force\"\nvalues = [1.0, 2.0]\n",
        );
        assert!(e.contains("case[0] (`a`) set `belts.force`") && e.contains("parameter[0]"), "{e}");
        let e = refused(
            "[[case]]\nname = \"a\"\nset = { pilots = { speed = { \"*\" = 20.0 } } }\n\
             [[parameter]]\nkey = \"pilots.speed.2\"\nvalues = [21.0]\n",
        );
        assert!(e.contains("case[0] (`a`)") && e.contains("`pilots.speed.2`"), "{e}");
        // A case's whole array holds each of its elements.
        let e = refused(
            "[[case]]\nname = \"a\"\nset = { pilots = { speed = [20.0, 20.0, 20.0, 20.0] } }\n\
             [[parameter]]\nkey = \"pilots.speed.2\"\nvalues = [21.0]\n",
        );
        assert!(e.contains("case[0] (`a`) set `pilots.speed`") && e.contains("`pilots.speed.2`"), "{e}");
    }

    /// A `[set]` of a key that a parameter sweeps or a variable varies was taken and
    /// never flown (the parameter's or variable's value replaced it in every run).
    #[test]
    fn a_set_of_a_swept_or_varied_key_is_refused_naming_both() {
        let refused = |text: &str| load(text).expect_err("refused").to_string();
        let e = refused(
            "[set]\nduration = 0.3\n\"belts.force\" = 3.0\n[[parameter]]\nkey = \"belts.force\"\nvalues = [1.0, 2.0]\n",
        );
        assert!(e.contains("[set] `belts.force`") && e.contains("parameter[0] sets `belts.force`"), "{e}");
        let e = refused(
            "[set]\npilots = { speed = [20.0, 20.0, 20.0, 20.0] }\n\
             [[variable]]\nkey = \"pilots.speed.*\"\nmin = 15.0\nmax = 25.0\n\
             [[objective]]\nmetric = \"effective_time_s\"\nsense = \"max\"\n",
        );
        assert!(e.contains("[set] `pilots.speed`") && e.contains("variable[0] sets `pilots.speed.*`"), "{e}");
        // Another key in [set] is the base of every run, as before.
        assert!(load("[set]\n\"brake.force\" = 3.0\n[[parameter]]\nkey = \"belts.force\"\nvalues = [1.0]\n").is_ok());
    }

    #[test]
    fn two_objectives_of_one_column_are_refused() {
        let opt = "[[variable]]\nkey = \"belts.force\"\nmin = 1.0\nmax = 2.0\n\
                   [[objective]]\nmetric = \"max_area_m2\"\nsense = \"max\"\n";
        let e = refused(&format!("{opt}[[objective]]\nmetric = \"max_area_m2\"\nsense = \"target\"\nvalue = 6.0\n"));
        assert!(e.contains("objective[1] (`max_area_m2`): objective[0] ranks by `max_area_m2` too"), "{e}");
        // With [monte_carlo], another statistic of the metric is another column.
        let mc = "[monte_carlo]\nsamples = 2\n";
        let p05 = "[[objective]]\nmetric = \"max_area_m2\"\nsense = \"max\"\nstatistic = \"p05\"\n";
        assert!(load(&format!("[set]\nduration = 0.3\n{mc}{opt}{p05}")).is_ok());
        let mean = "[[objective]]\nmetric = \"max_area_m2\"\nsense = \"min\"\nstatistic = \"mean\"\n";
        let e = refused(&format!("{mc}{opt}{mean}"));
        assert!(e.contains("objective[0] ranks by `max_area_m2.mean` too"), "{e}");
    }

    #[test]
    fn a_saltelli_sample_of_one_base_point_is_refused() {
        let plan = |n: usize| {
            format!(
                "[sample]\nmethod = \"saltelli\"\ncount = {n}\n[[parameter]]\nkey = \"belts.force\"\nmin = 1.0\n\
                 max = 2.0\n"
            )
        };
        let e = load(&plan(1)).unwrap().sweep_runs().expect_err("refused").to_string();
        assert!(e.contains("sample.count = 1: a saltelli sample needs at least 2 base points"), "{e}");
        assert_eq!(load(&plan(2)).unwrap().sweep_runs().unwrap().runs.len(), 2 * 3);
    }

    #[test]
    fn a_value_swept_or_drawn_twice_under_two_spellings_is_refused() {
        let param = |key: &str, v: &str| format!("[[parameter]]\nkey = \"{key}\"\nvalues = [{v}]\n");
        // One value by two spellings of its index, a list and its element, every
        // element and one of them: the later parameter's values replaced the earlier's.
        for (a, b) in [
            ("pilots.speed.0", "pilots.speed.00"),
            ("pilots.speed.+1", "pilots.speed.1"),
            ("pilots.speed", "pilots.speed.0"),
            ("pilots.speed.*", "pilots.speed.2"),
            ("pilots.speed.3", "pilots.speed.*"),
        ] {
            let va = if a == "pilots.speed" { "[18.0, 18.0, 18.0, 18.0]" } else { "18.0, 22.0" };
            let e = refused(&format!("{}{}", param(a, va), param(b, "19.0")));
            assert!(
                e.contains(&format!("parameter[1].key `{b}` is swept twice (also parameter[0], `{a}`")),
                "{a} then {b}: {e}"
            );
        }
        assert!(load(&format!("{}{}", param("pilots.speed.0", "18.0"), param("pilots.speed.1", "19.0"))).is_ok());
        let draw = |key: &str| format!("[[dispersion]]\nkey = \"{key}\"\ndistribution = \"normal\"\nsd = 0.1\n");
        let e = refused(&format!("[monte_carlo]\nsamples = 2\n{}{}", draw("pilots.speed.1"), draw("pilots.speed.01")));
        assert!(e.contains("dispersion[1].key `pilots.speed.01`") && e.contains("drawn twice"), "{e}");
        let e = load(&format!("[set]\n\"pilots.speed.00\" = 19.0\n{}", param("pilots.speed.0", "18.0")))
            .expect_err("refused")
            .to_string();
        assert!(e.contains("[set] `pilots.speed.00`") && e.contains("parameter[0] sets `pilots.speed.0`"), "{e}");
    }

    #[test]
    fn optimizer_and_constraint_numbers_are_checked_naming_the_field() {
        let opt = "[[variable]]\nkey = \"belts.force\"\nmin = 1.0\nmax = 2.0\n\
                   [[objective]]\nmetric = \"effective_time_s\"\nsense = \"max\"\n";
        let e = refused(&format!("{opt}[[constraint]]\nmetric = \"peak_area_m2\"\nmin = 1.0\nmax = -1.0\n"));
        assert!(e.contains("constraint[0].min") && e.contains("min <= max"), "{e}");
        let e = refused(&format!("{opt}[[constraint]]\nmetric = \"peak_area_m2\"\nmax = nan\n"));
        assert!(e.contains("constraint[0].max") && e.contains("finite"), "{e}");
        let e = refused(&format!("{opt}[[constraint]]\nmetric = \"peak_area_m2\"\nmin = -inf\n"));
        assert!(e.contains("constraint[0].min") && e.contains("finite"), "{e}");
        let e = refused(&format!("{opt}[optimizer]\ncrossover_eta = -1.0\n"));
        assert!(e.contains("optimizer.crossover_eta") && e.contains(">= 0"), "{e}");
        let e = refused(&format!("{opt}[optimizer]\nmutation_eta = inf\n"));
        assert!(e.contains("optimizer.mutation_eta") && e.contains("finite"), "{e}");
        let e = refused(&format!("{opt}[optimizer]\npopulation = 5\n"));
        assert!(e.contains("optimizer.population = 5") && e.contains("even"), "{e}");
        let e = refused(&format!("{opt}[optimizer]\nmutation_probability = 1.5\n"));
        assert!(e.contains("optimizer.mutation_probability"), "{e}");
        assert!(load(&format!("{opt}[optimizer]\npopulation = 6\ncrossover_eta = 0.0\n")).is_ok());
    }

    #[test]
    fn metrics_must_be_a_list_of_distinct_metrics() {
        let e = load("metrics = []\n").unwrap_err().to_string();
        assert!(e.contains("`metrics` is empty"), "{e}");
        let e =
            load("metrics = [\"effective_time_s\", \"peak_area_m2\", \"effective_time_s\"]\n").unwrap_err().to_string();
        assert!(e.contains("metrics[2] `effective_time_s` is listed twice"), "{e}");
        let v = "[[objective]]\nmetric = \"effective_time_s\"\nsense = \"max\"\n[[variable]]\nkey = \"belts.force\"\n\
                 min = 1.0\nmax = 2.0\n";
        let e = refused(&format!("{v}{}", &v[v.find("[[variable]]").unwrap()..]));
        assert!(e.contains("variable[1].key `belts.force` is given twice"), "{e}");
        let e = refused(
            "[monte_carlo]\nsamples = 2\n[[dispersion]]\nkey = \"pilots.speed.*\"\ndistribution = \"normal\"\nsd = 0.1\n\
             [[dispersion]]\nkey = \"pilots.speed.1\"\ndistribution = \"normal\"\nsd = 0.2\n",
        );
        assert!(e.contains("dispersion[1].key") && e.contains("drawn twice"), "{e}");
    }

    #[test]
    fn a_sample_refuses_the_keys_its_method_does_not_take() {
        let e = refused("[sample]\nmethod = \"grid\"\ncount = 3\n");
        assert!(e.contains("sample.count") && e.contains("grid"), "{e}");
        let e = refused("[sample]\nmethod = \"grid\"\nseed = 3\n");
        assert!(e.contains("sample.seed") && e.contains("grid"), "{e}");
        let sobol =
            "[sample]\nmethod = \"sobol\"\ncount = 2\n[[parameter]]\nkey = \"belts.force\"\nmin = 1.0\nmax = 2.0\n";
        let e = refused(&sobol.replace("count = 2\n", "count = 2\nseed = 1\n"));
        assert!(e.contains("sample.seed") && e.contains("sobol"), "{e}");
        assert!(load(sobol).is_ok());
        assert!(load(&sobol.replace("sobol\"\ncount = 2\n", "lhs\"\ncount = 2\nseed = 1\n")).is_ok());
    }

    #[test]
    fn a_listed_value_the_key_cannot_take_is_named_by_its_place() {
        let e = refused("[[parameter]]\nkey = \"belts.force\"\nvalues = [\"abc\"]\n");
        assert!(e.contains("parameter[0].values[0]"), "{e}");
        let e = refused("[[parameter]]\nkey = \"belts.force\"\nvalues = [1.0, \"abc\"]\n");
        assert!(e.contains("parameter[0].values[1]"), "{e}");
    }
}
