//! `netcast._netcast`: the Rust half of the Python module `netcast`.
//!
//! Everything here calls the library crates (netcast-core, netcast-io,
//! netcast-study): the scenario, its keys and their errors, the flight, the
//! summary's text, the time-series values, the snapshots, the ensembles and the
//! studies' tables are theirs, so that the module and the command line cannot
//! disagree. The Python package (`python/netcast/__init__.py`) wraps the plain
//! values returned here in its `Run`, `Ensemble` and `Study` classes.
//!
//! Every flight runs with the GIL released, on a thread of its own inside a rayon
//! pool, while the calling thread polls Python's signal handlers every
//! `SIGNAL_POLL` (50 ms): a handler that raises (Ctrl-C's KeyboardInterrupt) stops that
//! call's flights through their own stop token ([`netcast_core::stop::Token`]), so
//! flights of other threads, and the next call, go on untouched.

use netcast_core::batch::Lanes;
use netcast_core::model::NodeKind;
use netcast_core::stop::Token;
use netcast_core::{Scenario, SimError, Simulation};
use netcast_io::ensemble;
use netcast_io::record::{Snapshot, Snapshots, Topology};
use netcast_io::scenario_file::{self, ScenarioFile};
use netcast_io::writers::{self, SummaryFile, TIMESERIES_COLUMNS};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use pyo3::IntoPyObjectExt;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;
use std::time::{Duration, Instant};

pyo3::create_exception!(
    netcast,
    ScenarioError,
    PyValueError,
    "A scenario, a key, a value, a scenario file or a study plan was refused, or an argument out of its range (flights, seed, threads, limit); the message is the command line's, naming the key, the file or the argument and what is allowed."
);
pyo3::create_exception!(
    netcast,
    SimulationError,
    PyRuntimeError,
    "A flight stopped: its state became non-finite or its energy budget broke. The message is the command line's; `time_s` (s), `element`, `dt_s` (s) and `suggested_dt_s` (s, a step to try) carry its parts."
);

/// How often the calling thread runs Python's signal handlers while a flight runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);
/// The signal number a Ctrl-C stands for.
const SIGINT: i32 = 2;

// ---------------------------------------------------------------- errors

/// A netcast-io error as the Python exception that carries its message.
fn io_error(e: netcast_io::Error) -> PyErr {
    match e {
        netcast_io::Error::Simulation { case, source } => simulation_error(&case, source),
        netcast_io::Error::Interrupted { .. } => PyKeyboardInterrupt::new_err(e.to_string()),
        netcast_io::Error::Write { .. } => PyOSError::new_err(e.to_string()),
        other => ScenarioError::new_err(other.to_string()),
    }
}

/// A flight's error, with the command line's message `case `name`: ...`.
fn simulation_error(case: &str, source: SimError) -> PyErr {
    let parts = match &source {
        SimError::NonFinite { time_s, element, dt_s, suggested_dt_s, .. }
        | SimError::EnergyBudget { time_s, element, dt_s, suggested_dt_s, .. } => {
            Some((*time_s, element.clone(), *dt_s, *suggested_dt_s))
        }
        _ => None,
    };
    let kind = match &source {
        SimError::Scenario(_) => 0,
        SimError::Interrupted { .. } => 1,
        _ => 2,
    };
    let message = netcast_io::Error::Simulation { case: case.to_string(), source }.to_string();
    match kind {
        0 => ScenarioError::new_err(message),
        1 => PyKeyboardInterrupt::new_err(message),
        _ => Python::attach(|py| {
            let err = SimulationError::new_err(message);
            if let Some((time_s, element, dt_s, suggested_dt_s)) = parts {
                let v = err.value(py);
                let set = || -> PyResult<()> {
                    v.setattr("time_s", time_s)?;
                    v.setattr("element", element)?;
                    v.setattr("dt_s", dt_s)?;
                    v.setattr("suggested_dt_s", suggested_dt_s)
                };
                if let Err(e) = set() {
                    return e;
                }
            }
            err
        }),
    }
}

/// A study's error as the Python exception that carries its message.
fn study_error(e: netcast_study::Error) -> PyErr {
    match e {
        netcast_study::Error::Interrupted { .. } => PyKeyboardInterrupt::new_err(e.to_string()),
        netcast_study::Error::Write { .. } => PyOSError::new_err(e.to_string()),
        other => ScenarioError::new_err(other.to_string()),
    }
}

// ---------------------------------------------------------------- running detached

/// A progress callback from Python (`fraction` in 0..=1), called with the GIL from
/// the flight's threads; the first exception it raises stops the call's flights
/// and is raised in its place.
struct Progress {
    callback: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
    token: Token,
}

impl Progress {
    fn new(callback: Option<Py<PyAny>>, token: &Token) -> Progress {
        Progress { callback, error: Mutex::new(None), token: token.clone() }
    }

    fn tell(&self, fraction: f64) {
        let Some(callback) = &self.callback else { return };
        if self.token.requested().is_some() {
            return;
        }
        if let Err(e) = Python::attach(|py| callback.call1(py, (fraction,)).map(drop)) {
            self.error.lock().expect("the progress lock is never poisoned").get_or_insert(e);
            self.token.request(SIGINT);
        }
    }

    /// The callback's exception, if it raised one.
    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().expect("the progress lock is never poisoned").take()
    }
}

/// Runs `work` with the GIL released, on a thread inside a rayon pool of
/// `threads` workers (None: the global pool, one per core), while this thread runs
/// Python's signal handlers every [`SIGNAL_POLL`]. When a handler raises
/// (KeyboardInterrupt), the token given to `work` is asked to stop, `work` is
/// waited for (its flights stop at their next step) and the handler's exception
/// is returned. The token is this call's own: other calls are not stopped.
fn detached<T, F>(py: Python<'_>, threads: Option<usize>, token: &Token, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Token) -> T + Send,
{
    let pool = match threads {
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} worker threads: {e}")))?,
        ),
        None => None,
    };
    py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let pool = &pool;
            scope.spawn(move || {
                // On a worker of the pool, so that a large net's force passes fork and
                // join inside it (as the command line runs its commands).
                let out = match pool {
                    Some(p) => p.install(|| work(token)),
                    None => rayon::scope(|_| work(token)),
                };
                let _ = tx.send(out);
            });
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(out) => return Ok(out),
                    Err(RecvTimeoutError::Timeout) => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            token.request(SIGINT);
                            let _ = rx.recv();
                            return Err(e);
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(PyRuntimeError::new_err("netcast: the flight's thread ended without a result"))
                    }
                }
            }
        })
    })
}

// ---------------------------------------------------------------- values to Python

/// A TOML value (a scenario key's value) as a Python value.
fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_py_any(py)?,
        toml::Value::Integer(i) => i.into_py_any(py)?,
        toml::Value::Float(f) => f.into_py_any(py)?,
        toml::Value::Boolean(b) => b.into_py_any(py)?,
        toml::Value::Datetime(d) => d.to_string().into_py_any(py)?,
        toml::Value::Array(a) => {
            let items = a.iter().map(|x| toml_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A Python value as the text of a `--set key=value` value: a str is the command
/// line's text as it is (`"paper"`, `"12"`); a bool, int, float or list (numpy's
/// scalars and arrays too) becomes its TOML form. `slot` is the key's present
/// value, which says whether an int too large for TOML's 64 bits can be a float.
/// A refusal names the key and quotes the value given.
fn py_to_set_text(key: &str, v: &Bound<'_, PyAny>, slot: Option<&toml::Value>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return s.extract::<String>();
    }
    toml_text(key, v, slot)?.map_err(|reason| {
        ScenarioError::new_err(format!(
            "`{key}` = {}: {reason}",
            v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    })
}

/// Whether `v` is a bool, Python's or numpy's.
fn is_bool(v: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(v.is_instance_of::<PyBool>() || v.is_instance(&v.py().import("numpy")?.getattr("bool_")?)?)
}

/// Whether `v` is an instance of `module.name` (an abstract base class of the
/// standard library: `numbers.Integral`, `collections.abc.Mapping`).
fn is_a(v: &Bound<'_, PyAny>, module: &str, name: &str) -> PyResult<bool> {
    v.is_instance(&v.py().import(module)?.getattr(name)?)
}

/// The TOML form of a value, or why it has none (Ok(Err(reason))).
fn toml_text(key: &str, v: &Bound<'_, PyAny>, slot: Option<&toml::Value>) -> PyResult<Result<String, String>> {
    let kind = || v.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string());
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Ok(toml::Value::String(s.extract::<String>()?).to_string()));
    }
    if v.is_instance_of::<PyDict>() || is_a(v, "collections.abc", "Mapping")? {
        return Ok(Err(match slot {
            Some(toml::Value::Table(t)) => format!(
                "a {} is not a value: set each key of `{key}` by its dotted path (`{key}.{}`), several at once with update()",
                kind(),
                t.keys().next().map_or("name", |k| k.as_str())
            ),
            _ => format!("a {} is not a value: give a number, a bool, a str or a list", kind()),
        }));
    }
    if is_bool(v)? {
        return Ok(Ok(v.is_truthy()?.to_string()));
    }
    if is_a(v, "numbers", "Integral")? {
        let i = v.py().import("operator")?.getattr("index")?.call1((v,))?;
        if let Ok(n) = i.extract::<i64>() {
            return Ok(Ok(n.to_string()));
        }
        // Beyond TOML's 64-bit integers: a float key takes it as a float.
        return Ok(match slot {
            Some(toml::Value::Float(_)) => match i.extract::<f64>() {
                Ok(f) => Ok(toml::Value::Float(f).to_string()),
                Err(_) => Err("too large for a float (a float is below 1.8e308)".to_string()),
            },
            Some(toml::Value::Integer(_)) => {
                let allowed = netcast_io::keys::doc_of(key).map_or("an integer", |d| d.allowed);
                Err(format!("allowed {allowed} (a whole number this large does not fit in 64 bits)"))
            }
            _ => Ok(i.str()?.to_string()),
        });
    }
    if is_a(v, "numbers", "Real")? {
        return Ok(Ok(toml::Value::Float(v.extract::<f64>()?).to_string()));
    }
    if let Ok(items) = v.try_iter() {
        let mut parts = Vec::new();
        for (n, x) in items.enumerate() {
            let element = match slot {
                Some(toml::Value::Array(a)) => a.get(n).or(a.first()),
                _ => None,
            };
            match toml_text(key, &x?, element)? {
                Ok(t) => parts.push(t),
                Err(reason) => return Ok(Err(format!("element {n}: {reason}"))),
            }
        }
        return Ok(Ok(format!("[{}]", parts.join(", "))));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(Ok(toml::Value::Float(f).to_string()));
    }
    Ok(Err(format!("a value of type {} has no TOML form: give a number, a bool, a str or a list", kind())))
}

// ---------------------------------------------------------------- arguments

/// A whole-number argument (`threads`, `flights`, `seed`, `limit`) from `lo` to
/// `hi`: an int or a numpy integer. A bool or a non-integer is a TypeError, a
/// number out of range a ScenarioError, both naming the argument and `allowed`.
fn whole_arg(name: &str, what: &str, v: &Bound<'_, PyAny>, lo: u64, hi: u64, allowed: &str) -> PyResult<u64> {
    if is_bool(v)? {
        return Err(PyTypeError::new_err(format!("{name} = {}: a bool is not {what}: {allowed}", v.repr()?)));
    }
    if !is_a(v, "numbers", "Integral")? {
        return Err(PyTypeError::new_err(format!(
            "{name} = {}: a {} is not {what}: {allowed}",
            v.repr()?,
            v.get_type().name()?
        )));
    }
    let i = v.py().import("operator")?.getattr("index")?.call1((v,))?;
    match i.extract::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(ScenarioError::new_err(format!("{name} = {}: {allowed}", i.str()?))),
    }
}

/// The `threads` argument: None (one per core) or a whole number from 1 to
/// [`netcast_study::cli::MAX_THREADS`], as the command line's `--threads`.
fn threads_arg(threads: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    const MAX: usize = netcast_study::cli::MAX_THREADS;
    threads
        .map(|t| {
            let allowed = format!("allowed a whole number from 1 to {MAX} (None: one per core)");
            whole_arg("threads", "a thread count", t, 1, MAX as u64, &allowed).map(|n| n as usize)
        })
        .transpose()
}

// ---------------------------------------------------------------- the scenario

/// A scenario: every input of a flight. `Scenario()` is the reference.
#[pyclass(name = "Scenario", module = "netcast", from_py_object)]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
    /// The case name of its flights (`summary["case"]`): the file's stem, or
    /// `reference` as for `netcast run` without a file.
    #[pyo3(get, set)]
    name: String,
}

#[pymethods]
impl PyScenario {
    #[new]
    fn new() -> PyScenario {
        PyScenario { inner: Scenario::default(), name: "reference".into() }
    }

    /// Reads a scenario: a `pathlib.Path` (or any os.PathLike), or a str ending in
    /// `.toml` with no newline, is a file; any other str is TOML text. Keys left out
    /// take the reference defaults.
    #[staticmethod]
    fn from_toml(source: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        let (path, text): (Option<PathBuf>, Option<String>) = match source.cast::<PyString>() {
            Ok(s) => {
                let s: String = s.extract()?;
                if s.ends_with(".toml") && !s.contains('\n') {
                    (Some(PathBuf::from(s)), None)
                } else {
                    (None, Some(s.to_string()))
                }
            }
            Err(_) => (Some(source.extract::<PathBuf>()?), None),
        };
        let (scenario, name) = match (path, text) {
            (Some(p), _) => {
                let s = scenario_file::load(Some(&p), &[]).map_err(io_error)?;
                let stem = p.file_stem().map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
                (s, stem)
            }
            (None, Some(t)) => {
                let file = ScenarioFile::parse(PathBuf::from("<toml text>"), t).map_err(io_error)?;
                file.validate(&[]).map_err(io_error)?;
                (file.scenario, "scenario".to_string())
            }
            (None, None) => unreachable!("a path or a text"),
        };
        Ok(PyScenario { inner: scenario, name })
    }

    /// Sets one key by its dotted path, as `--set key=value` does, and validates the
    /// scenario: on an error (ScenarioError, naming the key and what is allowed) the
    /// scenario is left as it was.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let text = py_to_set_text(key, value, self.inner.get(key).ok().as_ref())?;
        self.update_pairs(&[(key.to_string(), text)])
    }

    /// Sets several keys at once (a dict of key: value), validating once at the end,
    /// as several `--set` do: for keys that must change together
    /// (`brake.area_min` and `brake.area_max`).
    fn update(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut pairs = Vec::new();
        for (k, v) in values.iter() {
            let key = k.extract::<String>()?;
            let text = py_to_set_text(&key, &v, self.inner.get(&key).ok().as_ref())?;
            pairs.push((key, text));
        }
        self.update_pairs(&pairs)
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(key, value)
    }

    /// The value of a dotted key (a float, int, bool, str or list).
    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let v = self.inner.get(key).map_err(|e| ScenarioError::new_err(e.to_string()))?;
        toml_to_py(py, &v)
    }

    fn __getitem__(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        self.get(py, key)
    }

    fn __contains__(&self, key: &str) -> bool {
        self.inner.get(key).is_ok()
    }

    /// Every documented key, in file order (a list key such as `pilots.mass` is one
    /// key; its elements are `pilots.mass.0` ... `pilots.mass.3`).
    #[staticmethod]
    fn keys() -> Vec<&'static str> {
        netcast_io::keys::KEYS.iter().map(|d| d.key).collect()
    }

    /// The documentation of a key: a dict with `unit`, `allowed` and `doc`.
    #[staticmethod]
    fn doc(py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let d = netcast_io::keys::doc_of(key).ok_or_else(|| {
            let e =
                Scenario::default().get(key).err().map_or_else(|| format!("`{key}` has no entry"), |e| e.to_string());
            ScenarioError::new_err(e)
        })?;
        let out = PyDict::new(py);
        out.set_item("key", d.key)?;
        out.set_item("unit", d.unit)?;
        out.set_item("allowed", d.allowed)?;
        out.set_item("doc", d.doc)?;
        Ok(out.into_any().unbind())
    }

    /// The scenario as commented TOML (`netcast scenario`'s form): reading it back
    /// gives the same scenario.
    fn to_toml(&self) -> String {
        netcast_io::keys::commented_toml(&self.inner)
    }

    /// The four cases of the paper built on this scenario, in order: no-control,
    /// belts, brake, both.
    fn paper_cases(&self) -> Vec<(String, PyScenario)> {
        self.inner
            .paper_cases()
            .into_iter()
            .map(|(n, s)| (n.to_string(), PyScenario { inner: s, name: n.to_string() }))
            .collect()
    }

    /// A copy.
    fn copy(&self) -> PyScenario {
        self.clone()
    }

    fn __copy__(&self) -> PyScenario {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyScenario {
        self.clone()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.extract::<PyScenario>().is_ok_and(|o| o.inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "netcast.Scenario(name={:?}: {} x {} net, {} s, belts {}, brake {} N)",
            self.name,
            s.net.nodes_per_edge,
            s.net.nodes_per_edge,
            s.duration,
            if s.belts.enabled { "on" } else { "off" },
            s.brake.force
        )
    }
}

impl PyScenario {
    fn update_pairs(&mut self, pairs: &[(String, String)]) -> PyResult<()> {
        let sets: Vec<String> = pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let s = scenario_file::with_overrides(self.inner.clone(), &sets).map_err(io_error)?;
        self.inner = s;
        Ok(())
    }
}

// ---------------------------------------------------------------- a flight

/// One finished flight, before it becomes Python values.
struct Flight {
    name: String,
    summary_json: String,
    /// The columns of its `timeseries.csv`, and its rows.
    columns: Vec<&'static str>,
    rows: Vec<Vec<f64>>,
    topology: Topology,
    snapshots: Vec<Snapshot>,
}

/// Flies one case as `netcast run` does, keeping in memory what it would write.
fn fly_one(name: &str, scenario: &Scenario, token: &Token, progress: &(dyn Fn(f64) + Sync)) -> PyResult<Flight> {
    let sim = Simulation::new(scenario).map_err(|e| simulation_error(name, e))?.with_stop(token.clone());
    let mut observer = Snapshots::new(progress);
    let start = Instant::now();
    let out = sim.run_with(&mut observer).map_err(|e| simulation_error(name, e))?;
    let wall_s = start.elapsed().as_secs_f64();
    let file = SummaryFile { case: name, version: netcast_core::VERSION, wall_s, summary: &out.summary, scenario };
    Ok(Flight {
        name: name.to_string(),
        summary_json: writers::summary_json(&file),
        columns: writers::timeseries_columns(scenario),
        rows: out.series.rows.iter().map(|r| writers::timeseries_values(scenario, r)).collect(),
        topology: observer.topology,
        snapshots: observer.snapshots,
    })
}

/// A thread class or node kind's name as in the outputs.
fn node_kind(k: &NodeKind) -> String {
    writers::kind_name(k)
}

/// A finished flight as the dict that `netcast.Run` is built from.
fn flight_to_py(py: Python<'_>, f: Flight) -> PyResult<Py<PyAny>> {
    let d = PyDict::new(py);
    d.set_item("name", &f.name)?;
    d.set_item("summary_json", &f.summary_json)?;
    let ts = PyDict::new(py);
    for (c, name) in f.columns.iter().enumerate() {
        let col: Vec<f64> = f.rows.iter().map(|r| r[c]).collect();
        ts.set_item(*name, PyArray1::from_vec(py, col))?;
    }
    d.set_item("timeseries", ts)?;
    let topo = &f.topology;
    let nodes = topo.kinds.len();
    let frames = f.snapshots.len();
    let mut flat = Vec::with_capacity(frames * nodes * 3);
    let mut visible = Vec::with_capacity(frames * nodes);
    for s in &f.snapshots {
        for p in &s.position {
            flat.extend([p.x, p.y, p.z]);
        }
        visible.extend(topo.visible(s.released));
    }
    let positions = Array3::from_shape_vec((frames, nodes, 3), flat).expect("every snapshot holds every node");
    d.set_item("positions", positions.into_pyarray(py))?;
    let visible = Array2::from_shape_vec((frames, nodes), visible).expect("one flag per node");
    d.set_item("visible", visible.into_pyarray(py))?;
    d.set_item("snapshot_times", PyArray1::from_vec(py, f.snapshots.iter().map(|s| s.t_s).collect()))?;
    d.set_item(
        "released",
        PyArray1::from_vec(py, f.snapshots.iter().map(|s| s.released as i64).collect::<Vec<i64>>()),
    )?;
    let t = PyDict::new(py);
    let seg: Vec<i64> = topo.links.iter().flat_map(|&(a, b, _)| [a as i64, b as i64]).collect();
    t.set_item("segments", Array2::from_shape_vec((topo.links.len(), 2), seg).expect("pairs").into_pyarray(py))?;
    let classes: Vec<&str> = topo.links.iter().map(|&(_, _, c)| c.name()).collect();
    t.set_item("segment_class", classes)?;
    let belts: Vec<i64> = topo.belts.iter().flat_map(|&(a, b)| [a as i64, b as i64]).collect();
    t.set_item("belts", Array2::from_shape_vec((topo.belts.len(), 2), belts).expect("pairs").into_pyarray(py))?;
    t.set_item("node_kind", topo.kinds.iter().map(node_kind).collect::<Vec<_>>())?;
    t.set_item("tether", topo.tether.iter().map(|&n| n as i64).collect::<Vec<_>>())?;
    t.set_item("design_area_m2", topo.design_area)?;
    d.set_item("topology", t)?;
    Ok(d.into_any().unbind())
}

/// Flies one scenario; returns the parts of a `netcast.Run`.
#[pyfunction]
#[pyo3(signature = (scenario, threads=None, progress=None))]
fn run(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let threads = threads_arg(threads)?;
    let (name, s) = (scenario.name.clone(), scenario.inner.clone());
    drop(scenario);
    let token = Token::default();
    let progress = Progress::new(progress, &token);
    let result = detached(py, threads, &token, |token| fly_one(&name, &s, token, &|f| progress.tell(f)));
    if let Some(e) = progress.take_error() {
        return Err(e);
    }
    flight_to_py(py, result??)
}

/// Flies the four cases of the paper built on `scenario` side by side; returns
/// their parts keyed by case name, in order.
#[pyfunction]
#[pyo3(signature = (scenario, threads=None, progress=None))]
fn paper(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let threads = threads_arg(threads)?;
    // The four cases are what their names say only on a base with belts and a brake.
    scenario.inner.check_paper_base().map_err(|e| ScenarioError::new_err(format!("netcast.paper: {e}")))?;
    let cases = scenario.inner.paper_cases();
    drop(scenario);
    let token = Token::default();
    let progress = Progress::new(progress, &token);
    // Each case's fraction done (f64 bits); the callback is told their mean.
    let done: Vec<AtomicU64> = cases.iter().map(|_| AtomicU64::new(0)).collect();
    let result = detached(py, threads, &token, |token| {
        cases
            .par_iter()
            .enumerate()
            .map(|(i, (name, s))| {
                let tick = |f: f64| {
                    done[i].store(f.to_bits(), Ordering::Relaxed);
                    let mean =
                        done.iter().map(|d| f64::from_bits(d.load(Ordering::Relaxed))).sum::<f64>() / done.len() as f64;
                    progress.tell(mean);
                };
                fly_one(name, s, token, &tick)
            })
            .collect::<PyResult<Vec<Flight>>>()
    });
    if let Some(e) = progress.take_error() {
        return Err(e);
    }
    let out = PyDict::new(py);
    for f in result?? {
        let name = f.name.clone();
        out.set_item(name, flight_to_py(py, f)?)?;
    }
    Ok(out.into_any().unbind())
}

/// The `lanes` argument: "auto", 1, 2, 4 or 8 (None is refused: the default is "auto").
fn lanes_of(lanes: &Bound<'_, PyAny>) -> PyResult<Lanes> {
    if lanes.is_none() || is_bool(lanes)? {
        return Err(PyTypeError::new_err(format!(
            "lanes = {}: allowed \"auto\", 1, 2, 4 or 8 (the default is \"auto\")",
            lanes.repr()?
        )));
    }
    let text = lanes.str()?.to_string();
    Lanes::parse(&text).map_err(|e| PyValueError::new_err(format!("lanes: {e}")))
}

/// Flies `flights` draws of the scenario's launch scatter, as `netcast run
/// --ensemble K --seed S` does; returns the text of ensemble.json and the table of
/// flights.csv.
#[pyfunction]
#[pyo3(name = "ensemble", signature = (scenario, flights, seed, lanes, threads=None, progress=None))]
fn fly_ensemble(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    flights: &Bound<'_, PyAny>,
    seed: &Bound<'_, PyAny>,
    lanes: &Bound<'_, PyAny>,
    threads: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    let allowed = format!(
        "allowed a whole number of flights from 1 to {} (netcast.run flies the nominal flight)",
        ensemble::MAX_FLIGHTS
    );
    let flights = whole_arg("flights", "a flight count", flights, 1, ensemble::MAX_FLIGHTS as u64, &allowed)? as usize;
    let seed = whole_arg("seed", "a seed", seed, 0, u64::MAX, "allowed a whole number from 0 to 2**64 - 1")?;
    let threads = threads_arg(threads)?;
    let lanes = lanes_of(lanes)?;
    let cases = [(scenario.name.clone(), scenario.inner.clone())];
    drop(scenario);
    ensemble::preflight(&cases).map_err(io_error)?;
    let token = Token::default();
    let progress = Progress::new(progress, &token);
    let count = AtomicUsize::new(0);
    let total = flights as f64;
    let e = detached(py, threads, &token, |token| {
        let on_done = || progress.tell((count.fetch_add(1, Ordering::Relaxed) + 1) as f64 / total);
        ensemble::fly(&cases, flights, seed, lanes, &on_done, token).remove(0)
    })?;
    if let Some(err) = progress.take_error() {
        return Err(err);
    }
    if let Some(signal) = token.requested() {
        return Err(io_error(netcast_io::Error::Interrupted { signal }));
    }
    let out = PyDict::new(py);
    out.set_item("name", &e.name)?;
    out.set_item("ensemble_json", ensemble::ensemble_json(&e))?;
    out.set_item("columns", ensemble::flights_columns(&e))?;
    out.set_item("rows", ensemble::flights_rows(&e))?;
    let band = e.area_band();
    out.set_item(
        "area_band",
        (
            PyArray1::from_vec(py, band.iter().map(|b| b.0).collect()),
            PyArray1::from_vec(py, band.iter().map(|b| b.1).collect()),
            PyArray1::from_vec(py, band.iter().map(|b| b.2).collect()),
            PyArray1::from_vec(py, band.iter().map(|b| b.3).collect()),
        ),
    )?;
    Ok(out.into_any().unbind())
}

/// The options of a study from the keyword arguments.
fn study_options(
    threads: Option<&Bound<'_, PyAny>>,
    lanes: &Bound<'_, PyAny>,
    limit: Option<&Bound<'_, PyAny>>,
    figures: bool,
    quiet: bool,
    token: &Token,
) -> PyResult<netcast_study::Options> {
    let threads = threads_arg(threads)?;
    let lanes = lanes_of(lanes)?;
    let limit = limit
        .map(|l| {
            let allowed = "allowed a whole number >= 0 (None: no limit)";
            whole_arg("limit", "a run count", l, 0, usize::MAX as u64, allowed).map(|n| n as usize)
        })
        .transpose()?;
    Ok(netcast_study::Options { shard: None, threads, limit, quiet, no_figures: !figures, lanes, stop: token.clone() })
}

fn table_to_py(py: Python<'_>, t: netcast_study::runner::ResultsTable, complete: bool) -> PyResult<Py<PyAny>> {
    let out = PyDict::new(py);
    out.set_item("columns", t.columns)?;
    out.set_item("rows", t.rows)?;
    out.set_item("complete", complete)?;
    Ok(out.into_any().unbind())
}

/// Runs a sweep plan into `out`, as `netcast sweep PLAN --out DIR` does; returns
/// the table of its results.csv.
#[pyfunction]
#[pyo3(signature = (plan, out, threads, lanes, limit=None, figures=true, quiet=true))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    plan: PathBuf,
    out: PathBuf,
    threads: Option<&Bound<'_, PyAny>>,
    lanes: &Bound<'_, PyAny>,
    limit: Option<&Bound<'_, PyAny>>,
    figures: bool,
    quiet: bool,
) -> PyResult<Py<PyAny>> {
    let token = Token::default();
    let options = study_options(threads, lanes, limit, figures, quiet, &token)?;
    let plan = netcast_study::LoadedPlan::read(&plan).map_err(study_error)?;
    let o = detached(py, None, &token, |_| netcast_study::run_sweep(&plan, &out, &options))?.map_err(study_error)?;
    table_to_py(py, o.results, o.complete)
}

/// Runs an optimisation plan into `out`, as `netcast optimize PLAN --out DIR`
/// does; returns the table of its results.csv.
#[pyfunction]
#[pyo3(signature = (plan, out, threads, lanes, limit=None, figures=true, quiet=true))]
#[allow(clippy::too_many_arguments)]
fn optimize(
    py: Python<'_>,
    plan: PathBuf,
    out: PathBuf,
    threads: Option<&Bound<'_, PyAny>>,
    lanes: &Bound<'_, PyAny>,
    limit: Option<&Bound<'_, PyAny>>,
    figures: bool,
    quiet: bool,
) -> PyResult<Py<PyAny>> {
    let token = Token::default();
    let options = study_options(threads, lanes, limit, figures, quiet, &token)?;
    let plan = netcast_study::LoadedPlan::read(&plan).map_err(study_error)?;
    let o = detached(py, None, &token, |_| netcast_study::run_optimize(&plan, &out, &options))?.map_err(study_error)?;
    table_to_py(py, o.results, o.complete)
}

/// The module.
#[pymodule]
fn _netcast(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", netcast_core::VERSION)?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("TIMESERIES_COLUMNS", TIMESERIES_COLUMNS.to_vec())?;
    m.add("MAX_FLIGHTS", ensemble::MAX_FLIGHTS)?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(paper, m)?)?;
    m.add_function(wrap_pyfunction!(fly_ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    Ok(())
}
