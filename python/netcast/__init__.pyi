"""Type stubs of netcast, the simulator of space tether-net deployment.

Units are SI (m, s, kg, N, J; angles in degrees); column names carry their unit.
"""

import os
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
#: The columns of every timeseries.csv, in order (docs/outputs.md); a flight with a
#: target or a drawstring has more after them (Run.timeseries holds them all).
TIMESERIES_COLUMNS: List[str]
#: The largest ensemble, flights.
MAX_FLIGHTS: int

Progress = Union[bool, Callable[[float], Any], None]
#: A key's value: numpy scalars and arrays are taken as the int, float, bool or list
#: they hold (None and dicts have no TOML form: refused, naming the key).
Value = Union[float, int, bool, str, List[Any], np.integer[Any], np.floating[Any], np.bool_, npt.NDArray[Any]]

class ScenarioError(ValueError):
    """A scenario, key, value, scenario file or study plan was refused; the
    message is the command line's, naming the key or the file and what is allowed.
    Also an argument out of its range (flights, seed, threads, limit), naming it."""

class SimulationError(RuntimeError):
    """A flight stopped: a non-finite state or a broken energy budget."""

    #: Simulated time of the failure, s.
    time_s: float
    #: The element first found non-finite, or the most strained.
    element: str
    #: The time step in use, s.
    dt_s: float
    #: A step to try, s (the automatic step, or half the step in use).
    suggested_dt_s: float

class Scenario:
    """Every input of a flight; ``Scenario()`` is the reference (both controls on).
    Keys are the dotted paths of docs/scenarios.md, with their units and ranges."""

    #: The case name of its flights (``summary["case"]``): the file's stem, or "reference".
    name: str
    def __init__(self) -> None: ...
    @staticmethod
    def from_toml(source: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """A file (a path, or a str ending in .toml with no newline) or TOML text;
        keys left out take the reference defaults. Raises ScenarioError naming the
        file, line, column and key."""
    def set(self, key: str, value: Value) -> None:
        """Sets a key as ``--set key=value`` does and validates (a str is the
        command line's text; a numpy integer is an int, a numpy bool a bool; an int
        beyond 64 bits is a float for a float key); on an error nothing changes.
        None or a dict raises ScenarioError naming the key."""
    def update(self, values: Mapping[str, Value]) -> None:
        """Sets several keys, validating once at the end."""
    def get(self, key: str) -> Value:
        """The value of a dotted key (``pilots.speed`` or ``pilots.speed.2``)."""
    def __getitem__(self, key: str) -> Value: ...
    def __setitem__(self, key: str, value: Value) -> None: ...
    def __contains__(self, key: str) -> bool: ...
    @staticmethod
    def keys() -> List[str]:
        """Every documented key, in file order."""
    @staticmethod
    def doc(key: str) -> Dict[str, str]:
        """``key``, ``unit``, ``allowed`` and ``doc`` of a key."""
    def to_toml(self) -> str:
        """Commented TOML that reads back to this scenario."""
    def paper_cases(self) -> List[Tuple[str, "Scenario"]]:
        """no-control, belts, brake, both: the paper's cases built on this scenario."""
    def copy(self) -> "Scenario": ...
    def __eq__(self, other: object) -> bool: ...

class Run:
    """One finished flight: what ``netcast run`` writes, in memory."""

    name: str
    scenario: Scenario
    #: Exactly the keys and values of summary.json (wall_s: this flight's wall time, s).
    summary: Dict[str, Any]
    #: One 1-D float64 array per column of timeseries.csv (t_s s, spread_area_m2 m^2, ...).
    timeseries: Dict[str, npt.NDArray[np.float64]]
    #: (frames, nodes, 3) node positions at the snapshot times, m.
    positions: npt.NDArray[np.float64]
    #: (frames,) snapshot times, s.
    snapshot_times: npt.NDArray[np.float64]
    #: (frames, nodes) nodes out of the mechanism (the rows of snapshots.csv).
    visible: npt.NDArray[np.bool_]
    #: (frames,) tether nodes released.
    released: npt.NDArray[np.int64]
    #: segments (n, 2) int64, segment_class (n,) str, belts (m, 2) int64,
    #: node_kind (nodes,) str, tether (k,) int64, design_area_m2 float (m^2).
    topology: Dict[str, Any]
    def to_pandas(self) -> Any:
        """The time series as a pandas DataFrame (needs pandas)."""

class Ensemble:
    """The flights of ``netcast run --ensemble K``, in memory."""

    name: str
    #: The columns of flights.csv: flight int64, drawn inputs and metrics float64
    #: (NaN for a flight that did not end well), status and error str.
    flights: Dict[str, npt.NDArray[Any]]
    #: Per metric: n, mean, sd, se, p05, p50, p95, ci95 (None where undefined).
    statistics: Dict[str, Dict[str, Any]]
    #: The whole of ensemble.json.
    json: Dict[str, Any]
    #: (t_s, p05, p50, p95): quantiles of the spread area at each output row, m^2.
    area_band: Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]
    def to_pandas(self) -> Any:
        """The flights as a pandas DataFrame (needs pandas)."""

def run(s: Optional[Scenario] = None, *, threads: Optional[int] = None, progress: Progress = False) -> Run:
    """Flies one scenario (default the reference; anything but a Scenario or None
    raises TypeError) with the GIL released; Ctrl-C raises KeyboardInterrupt
    within a second. ``threads``: workers (None: one per core, else 1 to 1024: out
    of range, ScenarioError; a bool, TypeError); ``progress``: True for a percentage
    on stderr, or a callable told the fraction done."""

def paper(s: Optional[Scenario] = None, *, threads: Optional[int] = None, progress: Progress = False) -> Dict[str, Run]:
    """The paper's four cases (no-control, belts, brake, both), flown side by side."""

def ensemble(
    s: Optional[Scenario] = None,
    *,
    flights: int = 16,
    seed: int = 0,
    lanes: Union[str, int] = "auto",
    threads: Optional[int] = None,
    progress: Progress = False,
) -> Ensemble:
    """``flights`` draws (1 to 100,000) of the launch scatter of ``seed`` (0 to
    2**64 - 1); out of range, ScenarioError naming the argument; a bool, TypeError.
    ``lanes``: "auto", 1, 2, 4 or 8 (None is refused)."""

@overload
def sweep(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: Literal[False] = False,
) -> Dict[str, npt.NDArray[Any]]: ...
@overload
def sweep(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: Literal[True],
) -> Any: ...
@overload
def optimize(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: Literal[False] = False,
) -> Dict[str, npt.NDArray[Any]]: ...
@overload
def optimize(
    plan: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    threads: Optional[int] = None,
    lanes: Union[str, int] = "auto",
    limit: Optional[int] = None,
    figures: bool = True,
    quiet: bool = True,
    as_frame: Literal[True],
) -> Any: ...
