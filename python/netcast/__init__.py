"""netcast: the simulator of space tether-net deployment, from Python.

A square net folded in a canister is shot out by four pilot masses and modelled
as lumped masses joined by tension-only spring-dampers, with the paper's two
controls: tear belts on the diagonals and a friction brake on the tether. Units
are SI (m, s, kg, N, J; angles in degrees); every column name carries its unit.

    >>> import netcast
    >>> s = netcast.Scenario()               # the reference, both controls on
    >>> s.set("brake.force", 4.0)            # any key by its dotted path, N
    >>> r = netcast.run(s)                   # one flight, the GIL released
    >>> r.summary["effective_time_s"]        # exactly summary.json's value
    >>> r.timeseries["spread_area_m2"]       # numpy float64, one per output row

The model, the writers and the studies are netcast's Rust crates: this package
returns, in memory, what the command line writes (``summary.json``,
``timeseries.csv``, ``snapshots.csv``, ``ensemble.json``, ``flights.csv``,
``results.csv``), from the same code. See docs/python.md and docs/outputs.md.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _netcast
from ._netcast import (
    MAX_FLIGHTS,
    TIMESERIES_COLUMNS,
    Scenario,
    ScenarioError,
    SimulationError,
    __version__,
)

__all__ = [
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "Run",
    "Ensemble",
    "run",
    "paper",
    "ensemble",
    "sweep",
    "optimize",
    "TIMESERIES_COLUMNS",
    "MAX_FLIGHTS",
    "__version__",
]

Progress = Union[bool, Callable[[float], Any], None]


def _progress(progress: Progress, label: str) -> Optional[Callable[[float], Any]]:
    """The callback of a ``progress`` argument: None, a callable told the
    fraction done (0 to 1), or True for a percentage on sys.stderr."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    if progress is True:
        shown = [-1]

        def bar(fraction: float) -> None:
            percent = int(fraction * 100)
            if percent != shown[0]:
                shown[0] = percent
                end = "\n" if percent >= 100 else ""
                sys.stderr.write(f"\r{label} {percent:3d}%{end}")
                sys.stderr.flush()

        return bar
    raise TypeError(f"progress: expected a bool or a callable taking the fraction done, not {type(progress).__name__}")


def _scenario(s: Optional[Scenario], function: str) -> Scenario:
    """The scenario argument ``s`` of ``function``: a Scenario, or None for the
    reference; anything else is a TypeError naming ``s``."""
    if s is None:
        return Scenario()
    if isinstance(s, Scenario):
        return s
    hint = ""
    if isinstance(s, (str, os.PathLike)):
        hint = f" (to fly a scenario file: netcast.{function}(netcast.Scenario.from_toml({os.fspath(s)!r})))"
    what = f"expected a netcast.Scenario (or None: the reference), not {type(s).__name__}"
    raise TypeError(f"netcast.{function}(): s: {what}{hint}")


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pandas


_INTEGER_COLUMNS = ("run", "flight", "generation")
_TEXT_COLUMNS = ("status", "error", "case")


def _table(columns: Sequence[str], rows: Sequence[Sequence[str]]) -> Dict[str, np.ndarray]:
    """The cells of a CSV table (results.csv, flights.csv) as one numpy array per
    column: ``run``, ``flight`` and ``generation`` as int64; ``status``, ``error``
    and ``case`` as str; any other column as float64 when every cell is a number
    or empty (empty: NaN, a run that did not end well), else as str."""
    out: Dict[str, np.ndarray] = {}
    for c, name in enumerate(columns):
        cells = [r[c] for r in rows]
        if name in _INTEGER_COLUMNS:
            out[name] = np.array([int(x) for x in cells], dtype=np.int64)
            continue
        if name not in _TEXT_COLUMNS:
            try:
                out[name] = np.array([float(x) if x != "" else np.nan for x in cells], dtype=np.float64)
                continue
            except ValueError:
                pass
        out[name] = np.array(cells, dtype=str)
    return out


class Run:
    """One finished flight: what ``netcast run`` writes, in memory.

    Attributes:
        name: the case name (``summary["case"]``).
        scenario: the scenario flown (a copy).
        summary: a dict with exactly the keys and values of ``summary.json``
            (``wall_s`` is this flight's wall time, s). See docs/outputs.md.
        timeseries: a dict of 1-D numpy float64 arrays, one per column of
            ``timeseries.csv`` (``t_s`` in s, ``spread_area_m2`` in m^2, ...), one
            value per output row (every ``output.interval`` s).
        positions: numpy float64 array of shape (frames, nodes, 3), m: every
            node's position at each snapshot time (``output.snapshots + 1``
            frames, from launch to the end).
        snapshot_times: numpy float64 array (frames,), s.
        visible: numpy bool array (frames, nodes): the nodes out of the mechanism
            at each snapshot (net, pilots, released tether), the rows of
            ``snapshots.csv``.
        released: numpy int64 array (frames,): tether nodes released.
        topology: a dict: ``segments`` (n, 2) int64 node pairs of the thread
            segments, ``segment_class`` (n,) str (mesh, edge, diagonal, riser,
            tether), ``belts`` (m, 2) int64, ``node_kind`` (nodes,) str as in
            ``snapshots.csv``, ``tether`` the tether's nodes from the net's centre,
            ``design_area_m2`` (m^2).
    """

    def __init__(self, scenario: Scenario, parts: Mapping[str, Any]):
        self.name: str = parts["name"]
        self.scenario: Scenario = scenario.copy()
        self.summary: Dict[str, Any] = json.loads(parts["summary_json"])
        self.timeseries: Dict[str, np.ndarray] = dict(parts["timeseries"])
        self.positions: np.ndarray = parts["positions"]
        self.snapshot_times: np.ndarray = parts["snapshot_times"]
        self.visible: np.ndarray = parts["visible"]
        self.released: np.ndarray = parts["released"]
        topo = dict(parts["topology"])
        topo["segment_class"] = np.array(topo["segment_class"], dtype=str)
        topo["node_kind"] = np.array(topo["node_kind"], dtype=str)
        topo["tether"] = np.array(topo["tether"], dtype=np.int64)
        self.topology: Dict[str, Any] = topo

    def to_pandas(self):
        """The time series as a pandas DataFrame (needs pandas), one column per
        ``timeseries.csv`` column, in its order."""
        return _pandas().DataFrame(self.timeseries, columns=list(self.timeseries))

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"netcast.Run({self.name!r}: open {s['effective_time_s']:.3f} s over "
            f"{s['effective_distance_m']:.3f} m, peak {s['peak_area_m2']:.3f} m^2, {s['steps']} steps)"
        )


class Ensemble:
    """The flights of an ensemble: what ``netcast run --ensemble K`` writes, in memory.

    Attributes:
        name: the case name.
        flights: a dict of numpy arrays, one per column of ``flights.csv``:
            ``flight`` (int64), the drawn launch inputs (``pilots.speed.0`` m/s, ...,
            float64), ``status`` (str: ok, invalid, failed), every numeric summary
            metric (float64, NaN for a flight that did not end well), ``error`` (str).
        statistics: per metric, a dict of ``n``, ``mean``, ``sd``, ``se``, ``p05``,
            ``p50``, ``p95`` and ``ci95`` over the flights that ended well (None
            where undefined), as in ``ensemble.json``.
        json: the whole of ``ensemble.json`` (flights, seed, failed, dispersion,
            statistics, metrics).
        area_band: (t_s, p05, p50, p95) numpy arrays: the spread area's quantiles
            over the flights at each output row, m^2.
    """

    def __init__(self, parts: Mapping[str, Any]):
        self.name: str = parts["name"]
        self.json: Dict[str, Any] = json.loads(parts["ensemble_json"])
        self.statistics: Dict[str, Dict[str, Any]] = self.json["metrics"]
        self.flights: Dict[str, np.ndarray] = _table(parts["columns"], parts["rows"])
        self.area_band = tuple(parts["area_band"])

    def to_pandas(self):
        """The flights as a pandas DataFrame (needs pandas), as ``flights.csv``."""
        return _pandas().DataFrame(self.flights)

    def __repr__(self) -> str:
        return f"netcast.Ensemble({self.name!r}: {self.json['flights']} flights, seed {self.json['seed']}, {self.json['failed']} failed)"


def run(s: Optional[Scenario] = None, *, threads: Optional[int] = None, progress: Progress = False) -> Run:
    """Flies one scenario (default: the reference) as ``netcast run`` does and
    returns its :class:`Run`.

    Args:
        s: the scenario; None is ``Scenario()`` (anything else than a Scenario
            or None: TypeError).
        threads: worker threads that split a large net's force passes (None: one
            per core; else 1 to 1024). Results are the same bits on any count.
        progress: True shows a percentage on sys.stderr; a callable is told the
            fraction done (0 to 1) at every output row, from the flight's thread
            (an exception it raises stops the flight and is raised here).

    The GIL is released while the flight runs; Ctrl-C stops it within a second
    (KeyboardInterrupt) and the interpreter goes on.

    Raises:
        ScenarioError: ``threads`` out of range (a bool or a float: TypeError).
        SimulationError: the state became non-finite or the energy budget broke
            (``time_s``, ``element``, ``suggested_dt_s`` say when, where and what
            step to try).
    """
    s = _scenario(s, "run")
    return Run(s, _netcast.run(s, threads, _progress(progress, s.name)))


def paper(s: Optional[Scenario] = None, *, threads: Optional[int] = None, progress: Progress = False) -> Dict[str, Run]:
    """Flies the paper's four cases built on ``s`` (default: the reference) side by
    side, as ``netcast paper --ensemble 0`` does, and returns their :class:`Run`
    keyed by case name, in order: ``no-control``, ``belts``, ``brake``, ``both``.
    ``threads`` and ``progress`` (told the mean fraction done) as for :func:`run`.
    """
    s = _scenario(s, "paper")
    cases = dict(s.paper_cases())
    parts = _netcast.paper(s, threads, _progress(progress, "paper"))
    return {name: Run(cases[name], p) for name, p in parts.items()}


def ensemble(
    s: Optional[Scenario] = None,
    *,
    flights: int = 16,
    seed: int = 0,
    lanes: Union[str, int] = "auto",
    threads: Optional[int] = None,
    progress: Progress = False,
) -> Ensemble:
    """Flies ``flights`` draws of the scenario's launch scatter (``[dispersion]``),
    as ``netcast run --ensemble K --seed S`` does, and returns the per-flight
    metrics and their statistics (:class:`Ensemble`).

    Args:
        flights: draws, 1 to MAX_FLIGHTS (100,000); flight k flies draw k of
            ``seed``, the same in an ensemble of any size.
        seed: the seed of the draws, 0 to 2**64 - 1.
        lanes: flights per SIMD vector: "auto", 1, 2, 4 or 8 (the same bits at
            every width; None is refused).
        threads, progress: as for :func:`run` (progress is told the fraction of
            the flights done).

    A whole-number argument out of its range raises ScenarioError naming it (a
    bool or a float: TypeError).
    """
    s = _scenario(s, "ensemble")
    return Ensemble(_netcast.ensemble(s, flights, seed, lanes, threads, _progress(progress, "ensemble")))


def _study(parts: Mapping[str, Any], as_frame: bool):
    table = _table(parts["columns"], parts["rows"])
    if not parts["complete"]:
        import warnings

        warnings.warn("the study stopped before its end (limit): the table holds the runs done so far; the same call resumes")
    return _pandas().DataFrame(table) if as_frame else table


def sweep(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: bool = False,
):
    """Runs a sweep plan (docs/design-study.md) into the folder ``out``, as
    ``netcast sweep PLAN --out DIR`` does, and returns its ``results.csv``: a dict
    of numpy arrays by column (``run`` int64, the inputs, ``status`` str, the
    metrics float64 with NaN for runs that did not end well, ``error`` str), or a
    pandas DataFrame when ``as_frame``.

    Args:
        threads: worker threads (None: one per core, else 1 to 1024).
        lanes: flights per SIMD vector: "auto", 1, 2, 4 or 8 (not None).
        limit: run at most this many new runs, >= 0 (None: no limit; the same
            call resumes).
        figures: write the study's figures.
        quiet: print no line per run on stderr.

    The same call again reuses the runs already in ``out``. Ctrl-C stops it
    (KeyboardInterrupt), keeping the finished runs.
    """
    parts = _netcast.sweep(os.fspath(plan), os.fspath(out), threads, lanes, limit, figures, quiet)
    return _study(parts, as_frame)


def optimize(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: bool = False,
):
    """Runs an optimisation plan (NSGA-II, docs/design-study.md) into ``out``, as
    ``netcast optimize PLAN --out DIR`` does (``pareto.csv``, ``best_*.toml``), and
    returns its ``results.csv`` (every evaluation, with its ``generation``) as
    :func:`sweep` does. Same keyword arguments as :func:`sweep`."""
    parts = _netcast.optimize(os.fspath(plan), os.fspath(out), threads, lanes, limit, figures, quiet)
    return _study(parts, as_frame)
