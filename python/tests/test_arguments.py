"""Arguments of the wrong type or out of range are refused by name: a
ScenarioError (a ValueError) naming the argument and its allowed range, or a
TypeError naming the parameter and what it takes."""

import numpy as np
import pytest

import netcast
from conftest import short

PLAN = """
metrics = ["effective_time_s"]

[set]
duration = 0.05

[[parameter]]
key = "brake.force"
values = [0.0]
"""


@pytest.mark.parametrize("threads", [-1, 0, 1025, 65535, 2**64, 10**30])
def test_threads_out_of_range_is_refused_by_name(threads):
    s = short(0.05)
    for fly in (netcast.run, netcast.paper, lambda s, threads: netcast.ensemble(s, flights=1, threads=threads)):
        with pytest.raises(netcast.ScenarioError) as e:
            fly(s, threads=threads)
        assert str(e.value) == f"threads = {threads}: allowed a whole number from 1 to 1024 (None: one per core)"
        assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("seed", [-1, 2**64, 10**30])
def test_seed_out_of_range_is_refused_by_name(seed):
    with pytest.raises(netcast.ScenarioError) as e:
        netcast.ensemble(short(0.05), flights=2, seed=seed)
    assert str(e.value) == f"seed = {seed}: allowed a whole number from 0 to 2**64 - 1"


def test_the_largest_seed_and_a_numpy_seed_are_taken():
    s = short(0.05)
    assert netcast.ensemble(s, flights=1, seed=2**64 - 1).json["seed"] == 2**64 - 1
    assert netcast.ensemble(s, flights=1, seed=np.uint64(5), threads=np.int64(1)).json["seed"] == 5


@pytest.mark.parametrize("flights", [-1, 0, netcast.MAX_FLIGHTS + 1, 2**64, 10**20])
def test_flights_out_of_range_is_refused_by_name(flights):
    with pytest.raises(netcast.ScenarioError) as e:
        netcast.ensemble(short(0.05), flights=flights)
    assert str(e.value) == (
        f"flights = {flights}: allowed a whole number of flights from 1 to {netcast.MAX_FLIGHTS} "
        "(netcast.run flies the nominal flight)"
    )


@pytest.mark.parametrize("name", ["flights", "seed", "threads"])
def test_a_bool_is_not_a_count(name):
    with pytest.raises(TypeError, match=f"^{name} = True: a bool is not a"):
        netcast.ensemble(short(0.05), **{"flights": 1, name: True})
    with pytest.raises(TypeError, match=f"^{name} = 2.0: a float is not a"):
        netcast.ensemble(short(0.05), **{"flights": 1, name: 2.0})


def test_lanes_none_is_refused_and_lanes_takes_its_documented_values():
    s = short(0.05)
    with pytest.raises(TypeError, match=r'^lanes = None: allowed "auto", 1, 2, 4 or 8'):
        netcast.ensemble(s, flights=1, lanes=None)
    with pytest.raises(ValueError, match="lanes must be auto, 1, 2, 4 or 8, not `3`"):
        netcast.ensemble(s, flights=1, lanes=3)
    for lanes in ("auto", 1, np.int64(4)):
        assert netcast.ensemble(s, flights=1, lanes=lanes).json["flights"] == 1


@pytest.mark.parametrize("study", [netcast.sweep, netcast.optimize])
def test_study_arguments_out_of_range_are_refused_by_name(tmp_path, study):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN)
    for limit in (-1, 2**64):
        with pytest.raises(netcast.ScenarioError) as e:
            study(plan, tmp_path / "out", limit=limit)
        assert str(e.value) == f"limit = {limit}: allowed a whole number >= 0 (None: no limit)"
    for threads in (-1, 1025):
        with pytest.raises(netcast.ScenarioError, match=rf"^threads = {threads}: allowed a whole number from 1 to 1024"):
            study(plan, tmp_path / "out", threads=threads)
    with pytest.raises(TypeError, match="^limit = True: a bool is not a run count"):
        study(plan, tmp_path / "out", limit=True)
    with pytest.raises(TypeError, match="^lanes = None: allowed"):
        study(plan, tmp_path / "out", lanes=None)
    assert not (tmp_path / "out").exists(), "a refused argument runs nothing"


@pytest.mark.parametrize("fly", [netcast.run, netcast.paper, netcast.ensemble])
def test_a_non_scenario_is_a_type_error_naming_s(fly, root):
    name = fly.__name__
    with pytest.raises(TypeError, match=rf"^netcast\.{name}\(\): s: expected a netcast\.Scenario .*not int$"):
        fly(3)
    path = "scenarios/capture-sphere.toml"
    with pytest.raises(TypeError) as e:
        fly(path)
    assert str(e.value).startswith(f"netcast.{name}(): s: expected a netcast.Scenario")
    assert f"netcast.{name}(netcast.Scenario.from_toml('{path}'))" in str(e.value)
    with pytest.raises(TypeError, match="from_toml"):
        fly(root / path)


@pytest.mark.parametrize("key, value", [("brake.force", 0.0), ("belts.enabled", False)])
def test_paper_refuses_a_base_whose_cases_would_not_be_what_they_are_named(key, value):
    """The four cases take the belts off and the brake's force to 0 from the base:
    on a base without belts or without a brake two of them were the same flight,
    labelled as different controls."""
    s = short(0.05)
    s.set(key, value)
    with pytest.raises(netcast.ScenarioError) as e:
        netcast.paper(s)
    assert f"`{key}`" in str(e.value) and "paper's four cases" in str(e.value)
