//! Ensembles: K flights of a scenario, flight k with draw k of the scenario's launch
//! scatter ([`Scenario::draw`]), flown through [`netcast_core::batch::fly`]; their
//! statistics, `ensemble.json` and `flights.csv`, and the paired comparison of the
//! cases of `netcast paper`. See `docs/ensembles.md`.
//!
//! Statistics are taken over the flights that ended well: the mean (summed in
//! flight order about the first value, x_1 + sum(x_i - x_1) / n, so that equal
//! values give exactly their value and an sd of 0), the sample
//! standard deviation (divisor n - 1), the standard error sd / sqrt(n), the 5 %,
//! 50 % and 95 % quantiles (linear between order statistics: NumPy's default,
//! Hyndman and Fan's type 7) and the 95 % confidence interval of the mean,
//! mean -/+ t(0.975, n - 1) se with Student's t. The same seed gives the same
//! numbers, and the same bytes, on any thread count and lane width.

use crate::error::{Error, Result};
use netcast_core::batch::{self, Lanes};
use netcast_core::scenario::{DispersionConfig, TargetShape};
use netcast_core::{Scenario, SimError, Simulation, Summary};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

/// Flights handed to [`batch::fly`] at once: bounds the memory of the time series
/// held before they are reduced to the spread area (a multiple of every lane width).
pub const CHUNK: usize = 256;

/// The largest ensemble a command accepts.
pub const MAX_FLIGHTS: usize = 100_000;

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// It flew to the end.
    Ok,
    /// Its drawn scenario was refused by [`Scenario::validate`] (say a drawn mass <= 0).
    Invalid,
    /// It stopped: a non-finite state or a broken energy budget.
    Failed,
}

impl Status {
    /// `ok`, `invalid` or `failed`, as in flights.csv (and a study's results.csv).
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Invalid => "invalid",
            Status::Failed => "failed",
        }
    }
}

/// One flight of an ensemble, reduced to what the outputs need.
#[derive(Clone, Debug, PartialEq)]
pub struct Flight {
    /// Its number k in the ensemble (its draw), from 0.
    pub index: usize,
    /// Its drawn launch inputs, [`Scenario::launch_inputs`] of the drawn scenario.
    pub inputs: Vec<(String, f64)>,
    /// How it ended.
    pub status: Status,
    /// The error, when it did not end well.
    pub error: Option<String>,
    /// Its value of each of its ensemble's [`Ensemble::metric_names`] (empty unless
    /// it ended well).
    pub metrics: Vec<f64>,
    /// Spread area against time, (t s, A m^2), one pair per output row.
    pub area: Vec<(f64, f64)>,
}

/// The flights of one case.
#[derive(Clone, Debug)]
pub struct Ensemble {
    /// Case name.
    pub name: String,
    /// The seed of the draws.
    pub seed: u64,
    /// The nominal scenario; its `dispersion` table is the scatter drawn.
    pub scenario: Scenario,
    /// Every flight, in flight order.
    pub flights: Vec<Flight>,
}

/// Refuses an ensemble whose nominal flight of some case is refused before its
/// first step (a target over the folded net, a contact interval too long for the
/// step): every draw, which scatters the launch alone, would be refused the
/// same, so the ensemble is refused as `run` refuses the one flight. Call it
/// before [`fly`].
pub fn preflight(cases: &[(String, Scenario)]) -> crate::Result<()> {
    for (name, scenario) in cases {
        netcast_core::Simulation::new(scenario)
            .map_err(|source| crate::Error::Simulation { case: name.clone(), source })?;
    }
    Ok(())
}

/// Flies `flights` draws of each case (case-major: all of the first case, then the
/// next), flight k of every case with draw k of `seed`: common random numbers, so
/// that cases compare draw by draw. `on_done` is called once per finished flight.
/// `stop` (with the process-wide request) ends the flights not finished with
/// an interruption ([`netcast_core::stop`]).
pub fn fly(
    cases: &[(String, Scenario)],
    flights: usize,
    seed: u64,
    lanes: Lanes,
    on_done: &(dyn Fn() + Sync),
    stop: &netcast_core::stop::Token,
) -> Vec<Ensemble> {
    let jobs: Vec<(usize, usize)> = (0..cases.len()).flat_map(|c| (0..flights).map(move |k| (c, k))).collect();
    let mut out: Vec<Ensemble> = cases
        .iter()
        .map(|(name, s)| Ensemble { name: name.clone(), seed, scenario: s.clone(), flights: Vec::new() })
        .collect();
    for chunk in jobs.chunks(CHUNK) {
        let drawn: Vec<Scenario> = chunk.iter().map(|&(c, k)| cases[c].1.draw(seed, k)).collect();
        if stop.requested().is_some() {
            break;
        }
        let results = batch::fly_with(&drawn, lanes, on_done, stop);
        for ((&(c, k), s), r) in chunk.iter().zip(&drawn).zip(results) {
            out[c].flights.push(flight(k, s, r, metric_names(&cases[c].1)));
        }
    }
    out
}

fn flight(
    index: usize,
    drawn: &Scenario,
    result: std::result::Result<netcast_core::RunOutput, SimError>,
    names: &[String],
) -> Flight {
    let inputs = drawn.launch_inputs();
    match result {
        Ok(out) => {
            let summary = serde_json::to_value(&out.summary).expect("a summary serialises");
            Flight {
                index,
                inputs,
                status: Status::Ok,
                error: None,
                metrics: names.iter().map(|n| metric(&summary, n)).collect(),
                area: out.series.rows.iter().map(|r| (r.t_s, r.spread_area_m2)).collect(),
            }
        }
        Err(e) => Flight {
            index,
            inputs,
            status: if matches!(e, SimError::Scenario(_)) { Status::Invalid } else { Status::Failed },
            error: Some(e.to_string()),
            metrics: Vec::new(),
            area: Vec::new(),
        },
    }
}

/// The value at a dotted path of a serialised summary (`energy.closure_rel`,
/// `final_com.position.2`), a yes or no as 1 or 0; none where the path names no
/// number (a table, a text, a `null`: say a first contact that never came).
///
/// ```
/// use netcast_io::ensemble::value_at;
/// let s = serde_json::json!({"capture": {"captured": true, "first_contact_s": null}, "p": [1.5]});
/// assert_eq!(value_at(&s, "capture.captured"), Some(1.0));
/// assert_eq!(value_at(&s, "capture.first_contact_s"), None);
/// assert_eq!(value_at(&s, "p.0"), Some(1.5));
/// ```
pub fn value_at(summary: &Value, name: &str) -> Option<f64> {
    name.split('.')
        .try_fold(summary, |v, k| match v {
            Value::Object(m) => m.get(k),
            Value::Array(a) => a.get(k.parse::<usize>().ok()?),
            _ => None,
        })
        .and_then(|v| v.as_f64().or_else(|| v.as_bool().map(|b| if b { 1.0 } else { 0.0 })))
}

/// [`value_at`], NaN where there is none.
fn metric(summary: &Value, name: &str) -> f64 {
    value_at(summary, name).unwrap_or(f64::NAN)
}

/// Every numeric field of a summary, dotted (`energy.closure_rel`,
/// `max_tension_n.diagonal`, `final_com.position.2`), in the summary's JSON order
/// (alphabetical), a yes or no (`capture.captured`) counted as 1 or 0 and a value
/// that may be absent (`capture.first_contact_s`, `null` in a miss) as NaN where it
/// is. Lists of varying length (`spells`) and text (`integrator`) are left out.
pub fn numeric_fields(summary: &Summary) -> Vec<String> {
    fn walk(prefix: &str, v: &Value, out: &mut Vec<String>) {
        let join = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        match v {
            Value::Object(m) => m.iter().for_each(|(k, v)| walk(&join(k), v, out)),
            Value::Array(a) if a.iter().all(Value::is_number) => {
                (0..a.len()).for_each(|i| out.push(join(&i.to_string())));
            }
            Value::Number(_) | Value::Bool(_) | Value::Null => out.push(prefix.to_string()),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", &serde_json::to_value(summary).expect("a summary serialises"), &mut out);
    out
}

/// The tiny flight (a 2 x 2 net, for 1e-5 s) that metric names are read from, with
/// a target far away when `target`: its summary, which has the fields of every
/// run's summary of that kind, and their [`numeric_fields`]. Flown once a kind.
fn template(target: bool) -> &'static (Summary, Vec<String>) {
    static TEMPLATES: [OnceLock<(Summary, Vec<String>)>; 2] = [OnceLock::new(), OnceLock::new()];
    TEMPLATES[target as usize].get_or_init(|| {
        let mut s = Scenario::default();
        s.net.nodes_per_edge = 2;
        s.tether.length = s.tether.segment_length;
        s.duration = 1e-5;
        if target {
            s.target.shape = TargetShape::Sphere;
            s.target.position = [0.0, 0.0, 1e3];
        }
        // Deaf to a stop: a report written after one still names its metrics.
        let summary = Simulation::new(&s)
            .and_then(|sim| sim.with_stop(netcast_core::stop::Token::deaf()).run())
            .expect("a tiny flight always works")
            .summary;
        let names = numeric_fields(&summary);
        (summary, names)
    })
}

/// The summary of the tiny flight of [`metric_names`], with a target when `target`
/// (a study's plan checks its metric names against it).
pub fn template_summary(target: bool) -> &'static Summary {
    &template(target).0
}

/// The metrics of an ensemble of `scenario`: the [`numeric_fields`] of a tiny
/// flight's summary, the same for every flight. With a target they take the
/// capture's and the target's too (`capture.captured`, whose mean is the capture
/// rate, `capture.quality`, `target.final_position.0`, ...).
pub fn metric_names(scenario: &Scenario) -> &'static [String] {
    &template(scenario.target.shape != TargetShape::None).1
}

/// The statistics of one metric over the flights that ended well.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Values counted (the flights that ended well, with a finite value).
    pub n: usize,
    /// Mean, x_1 + sum(x_i - x_1) / n in flight order.
    pub mean: f64,
    /// Sample standard deviation (divisor n - 1); NaN (null) below 2 values.
    pub sd: f64,
    /// Standard error of the mean, sd / sqrt(n).
    pub se: f64,
    /// 5 % quantile (linear between order statistics).
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95 % quantile.
    pub p95: f64,
    /// 95 % confidence interval of the mean: mean -/+ t(0.975, n - 1) se.
    pub ci95: [f64; 2],
}

impl Stats {
    /// The statistics of the finite values of `values` (NaN where undefined: the mean
    /// and quantiles of no value, the sd, se and interval of fewer than two).
    pub fn of(values: &[f64]) -> Stats {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let n = v.len();
        // Shifted by the first value: exact when every value is the same.
        let mean = match v.first() {
            None => f64::NAN,
            Some(&x0) => x0 + v.iter().map(|x| x - x0).sum::<f64>() / n as f64,
        };
        let sd = if n < 2 {
            f64::NAN
        } else {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        let se = sd / (n as f64).sqrt();
        let half = if n < 2 { f64::NAN } else { t_quantile_975(n - 1) * se };
        v.sort_by(f64::total_cmp);
        Stats {
            n,
            mean,
            sd,
            se,
            p05: quantile(&v, 0.05),
            p50: quantile(&v, 0.5),
            p95: quantile(&v, 0.95),
            ci95: [mean - half, mean + half],
        }
    }

    /// Half the width of the 95 % interval.
    pub fn half_width(&self) -> f64 {
        (self.ci95[1] - self.ci95[0]) / 2.0
    }
}

/// Quantile `q` of sorted values, linear between order statistics (NumPy's default,
/// type 7): the value at position (n - 1) q. NaN for no values.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// P(|T| <= t) for Student's t with `nu` degrees of freedom, from the closed forms
/// of Abramowitz and Stegun 26.7.3 and 26.7.4 (exact for whole `nu`).
fn t_central(t: f64, nu: usize) -> f64 {
    let theta = (t / (nu as f64).sqrt()).atan();
    let (s, c) = theta.sin_cos();
    let c2 = c * c;
    let series = |first: f64, from: usize| {
        let (mut term, mut sum, mut k) = (first, first, from);
        while k + 2 <= nu {
            term *= (k - 1) as f64 / k as f64 * c2;
            sum += term;
            k += 2;
        }
        sum
    };
    if nu.is_multiple_of(2) {
        s * series(1.0, 2)
    } else if nu == 1 {
        2.0 * theta / std::f64::consts::PI
    } else {
        2.0 / std::f64::consts::PI * (theta + s * series(c, 3))
    }
}

/// The 97.5 % quantile of Student's t with `nu` >= 1 degrees of freedom (12.706 at
/// 1, 2.045 at 29, 1.960 in the limit), by bisection of its distribution function.
pub fn t_quantile_975(nu: usize) -> f64 {
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_central(mid, nu.max(1)) < 0.95 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Ensemble {
    /// Flights that did not end well (invalid draws included).
    pub fn failed(&self) -> usize {
        self.flights.iter().filter(|f| f.status != Status::Ok).count()
    }

    /// Its metrics' names: [`metric_names`] of its scenario.
    pub fn metric_names(&self) -> &'static [String] {
        metric_names(&self.scenario)
    }

    /// The values of metric `m` (an index into [`Ensemble::metric_names`]) over the
    /// flights that ended well, in flight order.
    pub fn values(&self, m: usize) -> Vec<f64> {
        self.flights.iter().filter(|f| f.status == Status::Ok).map(|f| f.metrics[m]).collect()
    }

    /// The values of a metric by name (empty for an unknown name).
    pub fn values_of(&self, name: &str) -> Vec<f64> {
        self.metric_names().iter().position(|n| n == name).map_or_else(Vec::new, |m| self.values(m))
    }

    /// The statistics of every metric, by name.
    pub fn stats(&self) -> BTreeMap<String, Stats> {
        self.metric_names().iter().enumerate().map(|(m, name)| (name.clone(), Stats::of(&self.values(m)))).collect()
    }

    /// The statistics of one metric.
    pub fn stats_of(&self, name: &str) -> Stats {
        Stats::of(&self.values_of(name))
    }

    /// Per output row, the 5 %, 50 % and 95 % quantiles of the spread area over the
    /// flights that ended well: (t, p05, p50, p95), over the rows they all have.
    pub fn area_band(&self) -> Vec<(f64, f64, f64, f64)> {
        let ok: Vec<&Flight> = self.flights.iter().filter(|f| f.status == Status::Ok).collect();
        let rows = ok.iter().map(|f| f.area.len()).min().unwrap_or(0);
        (0..rows)
            .map(|r| {
                let mut a: Vec<f64> = ok.iter().map(|f| f.area[r].1).collect();
                a.sort_by(f64::total_cmp);
                (ok[0].area[r].0, quantile(&a, 0.05), quantile(&a, 0.5), quantile(&a, 0.95))
            })
            .collect()
    }
}

/// The per-draw difference `case - reference` of one metric: flight k of `case`
/// minus flight k of `reference`, over the draws where both ended well.
pub fn paired(case: &Ensemble, reference: &Ensemble, name: &str) -> Vec<f64> {
    let at = |e: &Ensemble| e.metric_names().iter().position(|n| n == name);
    let (Some(m), Some(r)) = (at(case), at(reference)) else { return Vec::new() };
    case.flights
        .iter()
        .zip(&reference.flights)
        .filter(|(a, b)| a.status == Status::Ok && b.status == Status::Ok)
        .map(|(a, b)| a.metrics[m] - b.metrics[r])
        .collect()
}

/// The statistics of a paired difference, with the share of draws above zero.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Difference {
    /// Statistics of the per-draw differences (`n` is the number of pairs).
    #[serde(flatten)]
    pub stats: Stats,
    /// Fraction of the pairs whose difference is above zero (the case is higher).
    pub above_zero: f64,
}

impl Difference {
    /// The difference `case - reference` of metric `name`, draw by draw.
    pub fn of(case: &Ensemble, reference: &Ensemble, name: &str) -> Difference {
        let d = paired(case, reference, name);
        let stats = Stats::of(&d);
        let above = d.iter().filter(|x| **x > 0.0).count();
        Difference { stats, above_zero: if d.is_empty() { f64::NAN } else { above as f64 / d.len() as f64 } }
    }

    /// Whether the 95 % interval excludes zero.
    pub fn resolved(&self) -> bool {
        self.stats.ci95[0] > 0.0 || self.stats.ci95[1] < 0.0
    }

    /// Whether the mean difference exceeds the scatter of the per-draw differences
    /// (their sd): then most draws, not only the mean, go the same way.
    pub fn beyond_scatter(&self) -> bool {
        self.stats.mean.abs() > self.stats.sd
    }

    /// In words: `higher`/`lower`, and whether beyond the scatter; or not resolved.
    pub fn verdict(&self) -> String {
        if !self.stats.mean.is_finite() || !self.stats.sd.is_finite() {
            return "too few flights".into();
        }
        if !self.resolved() {
            return "not resolved (the interval holds 0)".into();
        }
        let way = if self.stats.mean > 0.0 { "higher" } else { "lower" };
        if self.beyond_scatter() {
            format!("{way}, beyond the scatter")
        } else {
            format!("{way} on average, within the scatter")
        }
    }
}

/// `ensemble.json` of one case.
#[derive(Serialize)]
struct EnsembleFile<'a> {
    version: &'a str,
    case: &'a str,
    flights: usize,
    seed: u64,
    failed: usize,
    dispersion: &'a DispersionConfig,
    statistics: &'a str,
    metrics: BTreeMap<String, Stats>,
}

/// How the statistics are taken, in words (written into ensemble.json).
pub const STATISTICS: &str = "over the flights that ended well: mean; sd with divisor n - 1; se = sd / sqrt(n); \
     p05, p50, p95 linear between order statistics (type 7); ci95 = mean -/+ t(0.975, n - 1) se (Student)";

fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| Error::write(path, e))?;
    text.push('\n');
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// Writes `ensemble.json`: flights, seed, failed, the dispersion table and the
/// statistics of every metric.
pub fn write_ensemble_json(path: &Path, e: &Ensemble) -> Result<()> {
    let mut text = ensemble_json(e);
    text.push('\n');
    std::fs::write(path, text).map_err(|err| Error::write(path, err))
}

/// The text of `ensemble.json` (without its final newline): what the file holds,
/// and what the Python module's ensemble statistics are read from.
pub fn ensemble_json(e: &Ensemble) -> String {
    let file = EnsembleFile {
        version: netcast_core::VERSION,
        case: &e.name,
        flights: e.flights.len(),
        seed: e.seed,
        failed: e.failed(),
        dispersion: &e.scenario.dispersion,
        statistics: STATISTICS,
        metrics: e.stats(),
    };
    serde_json::to_string_pretty(&file).expect("the statistics serialise")
}

/// The columns of `flights.csv`: `flight`, the drawn inputs, `status`, the
/// metrics, `error`.
pub fn flights_columns(e: &Ensemble) -> Vec<String> {
    let mut head = vec!["flight".to_string()];
    head.extend(e.scenario.launch_inputs().into_iter().map(|(k, _)| k));
    head.push("status".into());
    head.extend(e.metric_names().iter().cloned());
    head.push("error".into());
    head
}

/// Writes `flights.csv`: one row per flight in flight order, with its drawn inputs,
/// its status, its metrics (empty when it did not end well) and its error.
pub fn write_flights_csv(path: &Path, e: &Ensemble) -> Result<()> {
    let err = |x: csv::Error| Error::write(path, x);
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(flights_columns(e)).map_err(err)?;
    for row in flights_rows(e) {
        w.write_record(&row).map_err(err)?;
    }
    w.flush().map_err(|e| Error::write(path, e))
}

/// The rows of `flights.csv` under [`flights_columns`], as the file's cells: what
/// the file holds, and what the Python module's per-flight table is read from.
pub fn flights_rows(e: &Ensemble) -> Vec<Vec<String>> {
    let mut rows = Vec::with_capacity(e.flights.len());
    for f in &e.flights {
        let mut row = vec![f.index.to_string()];
        row.extend(f.inputs.iter().map(|(_, v)| v.to_string()));
        row.push(f.status.name().into());
        if f.status == Status::Ok {
            row.extend(f.metrics.iter().map(|v| v.to_string()));
        } else {
            row.extend(e.metric_names().iter().map(|_| String::new()));
        }
        row.push(f.error.as_deref().unwrap_or("").replace(['\n', '\r'], " "));
        rows.push(row);
    }
    rows
}

/// The case of a comparison against which the others are differenced.
pub const REFERENCE_CASE: &str = "no-control";

/// `ensemble.json` at the top of a comparison.
#[derive(Serialize)]
struct ComparisonFile<'a> {
    version: &'a str,
    flights: usize,
    seed: u64,
    dispersion: &'a DispersionConfig,
    statistics: &'a str,
    reference: &'a str,
    pairing: &'a str,
    cases: BTreeMap<String, CaseEntry>,
    differences: BTreeMap<String, BTreeMap<String, Difference>>,
}

#[derive(Serialize)]
struct CaseEntry {
    failed: usize,
    metrics: BTreeMap<String, Stats>,
}

/// Writes the `ensemble.json` of a comparison: every case's statistics, and the
/// paired difference of every other case against `reference` for every metric.
pub fn write_comparison_json(path: &Path, ensembles: &[Ensemble], reference: &Ensemble) -> Result<()> {
    let first = ensembles.first().unwrap_or(reference);
    let file = ComparisonFile {
        version: netcast_core::VERSION,
        flights: first.flights.len(),
        seed: first.seed,
        dispersion: &first.scenario.dispersion,
        statistics: STATISTICS,
        reference: &reference.name,
        pairing: "difference = case - reference, flight k against flight k (the same draw k), \
                  over the draws where both ended well",
        cases: ensembles
            .iter()
            .map(|e| (e.name.clone(), CaseEntry { failed: e.failed(), metrics: e.stats() }))
            .collect(),
        differences: ensembles
            .iter()
            .filter(|e| e.name != reference.name)
            .map(|e| {
                let d = e.metric_names().iter().map(|m| (m.clone(), Difference::of(e, reference, m))).collect();
                (e.name.clone(), d)
            })
            .collect(),
    };
    write_json(path, &file)
}

/// The dispersion in words, for reports and the terminal.
pub fn describe(e: &Ensemble) -> String {
    let d = &e.scenario.dispersion;
    format!(
        "{} flights, seed {}; launch scatter per pilot mass, independent draws: speed sd {} m/s, angle sd {} deg, \
         azimuth sd {} deg, mass sd {} kg, extra firing delay uniform on [0, {} s)",
        e.flights.len(),
        e.seed,
        d.speed_sd,
        d.angle_sd,
        d.azimuth_sd,
        d.mass_sd,
        d.delay_max
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles() {
        // Closed forms at 1 and 2 degrees of freedom, tables beyond.
        assert!((t_quantile_975(1) - (0.475 * std::f64::consts::PI).tan()).abs() < 1e-9);
        assert!((t_quantile_975(2) - (2.0 * 0.9025 / (1.0 - 0.9025f64)).sqrt()).abs() < 1e-9);
        for (nu, t) in [(3, 3.182446), (10, 2.228139), (15, 2.131450), (30, 2.042272), (63, 1.998341), (100, 1.983972)]
        {
            assert!((t_quantile_975(nu) - t).abs() < 1e-6, "nu {nu}: {}", t_quantile_975(nu));
        }
        assert!((t_quantile_975(100_000) - 1.959987).abs() < 1e-5);
    }

    #[test]
    fn stats_by_hand() {
        let s = Stats::of(&[4.0, 1.0, f64::NAN, 3.0, 2.0]);
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, 2.5);
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((s.se - s.sd / 2.0).abs() < 1e-15);
        // Type 7: position (n - 1) q = 0.15, 1.5, 2.85 in 1, 2, 3, 4.
        assert!((s.p05 - 1.15).abs() < 1e-12 && s.p50 == 2.5 && (s.p95 - 3.85).abs() < 1e-12);
        let h = 3.182446305284263 * s.se;
        assert!((s.ci95[0] - (2.5 - h)).abs() < 1e-9 && (s.ci95[1] - (2.5 + h)).abs() < 1e-9);
        let one = Stats::of(&[7.0]);
        assert_eq!((one.mean, one.p05, one.p95), (7.0, 7.0, 7.0));
        assert!(one.sd.is_nan() && one.ci95[0].is_nan());
        assert!(Stats::of(&[]).mean.is_nan());
    }

    /// An ensemble of a capture scenario carries the capture's metrics, a yes or no
    /// as 1 or 0 (the mean of `capture.captured` is the capture rate) and the first
    /// contact as NaN in a miss; one without a target keeps its columns as they
    /// were (no capture key).
    #[test]
    fn capture_metrics_are_in_an_ensemble_of_a_capture() {
        let plain = metric_names(&Scenario::default());
        assert!(!plain.iter().any(|n| n.starts_with("capture") || n.starts_with("target")), "{plain:?}");
        let mut s = Scenario::default();
        s.target.shape = TargetShape::Sphere;
        let names = metric_names(&s);
        for want in [
            "capture.captured",
            "capture.enclosed",
            "capture.quality",
            "capture.first_contact_s",
            "target.final_position.2",
        ] {
            assert!(names.iter().any(|n| n == want), "{want} missing from {names:?}");
        }
        assert!(plain.iter().all(|n| names.contains(n)), "{names:?}");
        // Two flights of the sphere's catch, to 1.2 s (the first contact at 0.92 s).
        s.duration = 1.2;
        let lanes = netcast_core::batch::Lanes::default();
        let e = fly(&[("catch".into(), s)], 2, 7, lanes, &|| {}, &netcast_core::stop::Token::default()).remove(0);
        let (captured, first) = (e.values_of("capture.captured"), e.values_of("capture.first_contact_s"));
        assert_eq!(captured.len(), 2);
        assert!(captured.iter().all(|&c| c == 0.0 || c == 1.0), "{captured:?}");
        assert!(first.iter().all(|&t| t > 0.85 && t < 1.0), "{first:?}");
        assert_eq!(e.stats_of("capture.first_contact_s").n, 2);
        assert_eq!(flights_columns(&e).len(), flights_rows(&e)[0].len());
        let summary = serde_json::json!({"capture": {"captured": true, "enclosed": false, "first_contact_s": null, "quality": 0.5}});
        assert_eq!(metric(&summary, "capture.captured"), 1.0);
        assert_eq!(metric(&summary, "capture.enclosed"), 0.0);
        assert!(metric(&summary, "capture.first_contact_s").is_nan());
        assert_eq!(metric(&summary, "capture.quality"), 0.5);
    }

    #[test]
    fn metric_names_are_flat_numbers() {
        let names = metric_names(&Scenario::default());
        for want in
            ["effective_time_s", "peak_area_m2", "energy.closure_rel", "max_tension_n.diagonal", "final_com.position.2"]
        {
            assert!(names.iter().any(|n| n == want), "{want} missing from {names:?}");
        }
        assert!(!names.iter().any(|n| n.starts_with("spells") || n == "integrator"), "{names:?}");
    }
}
