"""The module returns what the command line writes, float for float."""

import csv
import json

import numpy as np
import pytest

import netcast
from conftest import cli, short


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(scope="module")
def flown(tmp_path_factory, netcast_bin):
    """One flight of a changed reference, by the command line and by the module."""
    d = tmp_path_factory.mktemp("flight")
    s = short(0.4)
    s.update({"brake.force": 3.5, "belts.force": 8.0, "output.snapshots": 8})
    scenario = d / "flight.toml"
    scenario.write_text(s.to_toml())
    cli(netcast_bin, "run", scenario, "--out", d / "out")
    return d / "out", netcast.run(netcast.Scenario.from_toml(scenario))


def test_summary_equals_summary_json_float_for_float(flown):
    out, run = flown
    file = json.loads((out / "summary.json").read_text())
    # Every key, in the file's order; wall_s is each run's own wall time.
    assert list(run.summary) == list(file)
    assert run.summary["wall_s"] > 0
    file.pop("wall_s")
    mine = dict(run.summary)
    mine.pop("wall_s")
    assert mine == file
    assert run.summary["case"] == "flight"
    assert run.summary["scenario"]["brake"]["force"] == 3.5


def test_timeseries_equals_timeseries_csv(flown):
    out, run = flown
    head, rows = read_csv(out / "timeseries.csv")
    assert head == list(run.timeseries) == list(netcast.TIMESERIES_COLUMNS)
    assert len(rows) == 41  # t = 0, 0.01, ..., 0.4
    for c, name in enumerate(head):
        column = run.timeseries[name]
        assert column.dtype == np.float64 and column.shape == (len(rows),)
        assert np.array_equal(column, np.array([float(r[c]) for r in rows])), name


def test_a_capture_flight_s_timeseries_has_every_column_of_its_csv(tmp_path, netcast_bin, root):
    """With a target and a drawstring, `timeseries` holds the ten target columns and
    the budget's five after the common ones, as timeseries.csv does (they were
    left out), and `to_pandas()` keeps them in that order."""
    s = netcast.Scenario.from_toml(root / "scenarios" / "capture-sphere.toml")
    s.update({"duration": 0.5, "target.position": [0.0, 0.0, 4.0], "closing.trigger": "time", "closing.delay": 0.3})
    scenario = tmp_path / "cap.toml"
    scenario.write_text(s.to_toml())
    cli(netcast_bin, "run", scenario, "--no-replay", "--out", tmp_path / "out")
    run = netcast.run(s)
    head, rows = read_csv(tmp_path / "out" / "timeseries.csv")
    assert head == list(run.timeseries)
    assert head[: len(netcast.TIMESERIES_COLUMNS)] == list(netcast.TIMESERIES_COLUMNS)
    assert head[-6:] == ["target_speed_m_s", "target_kinetic_j", "contact_elastic_j", "contact_j", "friction_j", "closing_j"]
    for c, name in enumerate(head):
        assert np.array_equal(run.timeseries[name], np.array([float(r[c]) for r in rows])), name
    assert run.timeseries["contacts"].max() > 0
    pd = pytest.importorskip("pandas")
    df = run.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == head


def test_positions_are_snapshots_csv(flown):
    out, run = flown
    head, rows = read_csv(out / "snapshots.csv")
    assert head == ["t_s", "snapshot", "node", "kind", "x_m", "y_m", "z_m"]
    frames, nodes, three = run.positions.shape
    assert (frames, three) == (9, 3) and run.snapshot_times.shape == (9,)
    assert run.visible.shape == (frames, nodes)
    # snapshots.csv holds the visible nodes of each snapshot, in node order.
    want = [(int(r[1]), int(r[2])) for r in rows]
    have = [(k, i) for k in range(frames) for i in range(nodes) if run.visible[k, i]]
    assert have == want
    for r in rows:
        k, i = int(r[1]), int(r[2])
        assert run.snapshot_times[k] == float(r[0])
        assert run.topology["node_kind"][i] == r[3]
        assert list(run.positions[k, i]) == [float(r[4]), float(r[5]), float(r[6])]


def test_topology_matches_the_summary(flown):
    _, run = flown
    t = run.topology
    assert t["segments"].shape == (run.summary["segments"], 2) and t["segments"].dtype == np.int64
    assert t["segment_class"].shape == (run.summary["segments"],)
    assert set(t["segment_class"]) == {"mesh", "edge", "diagonal", "riser", "tether"}
    assert len(t["node_kind"]) == run.summary["nodes"] == run.positions.shape[1]
    assert t["segments"].min() >= 0 and t["segments"].max() < run.summary["nodes"]
    assert t["design_area_m2"] == run.summary["scenario"]["net"]["design_area"]


def test_paper_equals_netcast_paper(tmp_path, netcast_bin):
    runs = netcast.paper(short(0.2))
    assert list(runs) == ["no-control", "belts", "brake", "both"]
    cli(netcast_bin, "paper", "--ensemble", "0", "--set", "duration=0.2", "--out", tmp_path / "paper")
    for name, run in runs.items():
        file = json.loads((tmp_path / "paper" / name / "summary.json").read_text())
        mine = dict(run.summary)
        file.pop("wall_s"), mine.pop("wall_s")
        assert mine == file, name


def test_ensemble_equals_ensemble_json_and_flights_csv(tmp_path, netcast_bin):
    s = short(0.2)
    scenario = tmp_path / "e.toml"
    scenario.write_text(s.to_toml())
    cli(netcast_bin, "run", scenario, "--ensemble", "6", "--seed", "7", "--out", tmp_path / "e")
    e = netcast.ensemble(netcast.Scenario.from_toml(scenario), flights=6, seed=7)
    assert e.json == json.loads((tmp_path / "e" / "ensemble.json").read_text())
    assert e.statistics["effective_time_s"]["n"] == 6
    head, rows = read_csv(tmp_path / "e" / "flights.csv")
    assert list(e.flights) == head
    assert list(e.flights["flight"]) == list(range(6))
    assert list(e.flights["status"]) == [r[head.index("status")] for r in rows]
    for c, name in enumerate(head):
        if name not in ("flight", "status", "error"):
            assert np.array_equal(e.flights[name], np.array([float(r[c]) for r in rows]), equal_nan=True), name
    # The statistics are those of the per-flight values.
    v = e.flights["peak_area_m2"]
    assert e.statistics["peak_area_m2"]["p50"] == float(np.quantile(v, 0.5))
    t, p05, p50, p95 = e.area_band
    assert t.shape == p50.shape == (21,) and np.all(p05 <= p95)


PLAN = """
name = "python test"
metrics = ["effective_time_s", "peak_area_m2"]

[set]
duration = 0.15

[[parameter]]
key = "brake.force"
values = [0.0, 3.0]

[[parameter]]
key = "belts.law"
values = ["elastic-plastic", "paper"]
"""


def test_sweep_returns_results_csv(tmp_path, netcast_bin):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN)
    table = netcast.sweep(plan, tmp_path / "py", figures=False)
    cli(netcast_bin, "sweep", plan, "--out", tmp_path / "cli", "--no-figures")
    head, rows = read_csv(tmp_path / "cli" / "results.csv")
    assert list(table) == head
    assert list(table["run"]) == [0, 1, 2, 3]
    assert list(table["belts.law"]) == ["elastic-plastic", "paper", "elastic-plastic", "paper"]
    assert table["brake.force"].dtype == np.float64
    for c, name in enumerate(head):
        if table[name].dtype == np.float64:
            assert np.array_equal(table[name], np.array([float(x) for x in (r[c] for r in rows)])), name
        else:
            assert [str(x) for x in table[name]] == [r[c] for r in rows], name
    # The module's folder is the command line's: the same results.csv, byte for byte.
    assert (tmp_path / "py" / "results.csv").read_bytes() == (tmp_path / "cli" / "results.csv").read_bytes()


def test_optimize_returns_results_csv(tmp_path, root):
    plan = tmp_path / "opt.toml"
    plan.write_text(
        """
metrics = ["effective_time_s"]
[set]
duration = 0.1
[[variable]]
key = "brake.force"
min = 0.0
max = 4.0
[[objective]]
metric = "effective_time_s"
sense = "max"
[optimizer]
population = 4
generations = 2
seed = 3
"""
    )
    table = netcast.optimize(plan, tmp_path / "opt", figures=False)
    assert list(table["run"]) == list(range(8))
    assert list(table["generation"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert np.all((table["brake.force"] >= 0) & (table["brake.force"] <= 4))
    assert (tmp_path / "opt" / "pareto.csv").exists()
