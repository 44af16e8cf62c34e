"""Scenarios: the command line's keys, validation and messages."""

import pathlib

import numpy as np
import pytest

import netcast
from conftest import cli


def test_reference_and_keys():
    s = netcast.Scenario()
    assert s["belts.force"] == 10.0 and s["pilots.speed"] == [20.0] * 4 and s["pilots.speed.2"] == 20.0
    assert s["belts.law"] == "elastic-plastic" and s["belts.enabled"] is True
    keys = s.keys()
    assert keys[0] == "duration" and "brake.force" in keys and len(keys) == len(set(keys))
    for k in keys:
        s[k]  # every listed key reads
    assert netcast.Scenario.doc("brake.force")["unit"] == "N"


def test_set_and_get_round_trip():
    s = netcast.Scenario()
    s.set("belts.force", 12)
    s["brake.force"] = 4.5
    s.set("belts.law", "paper")
    s.set("pilots.speed", [21.0, 20, 20, 20])
    s.set("tether.enabled", False)
    assert (s["belts.force"], s["brake.force"], s["belts.law"]) == (12.0, 4.5, "paper")
    assert s["pilots.speed"] == [21.0, 20.0, 20.0, 20.0] and s["tether.enabled"] is False
    back = netcast.Scenario.from_toml(s.to_toml())
    assert back == s and back != netcast.Scenario()


def test_bad_key_names_the_key_as_the_command_line_does(netcast_bin):
    s = netcast.Scenario()
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("belts.forse", 1)
    assert isinstance(e.value, ValueError)
    p = cli(netcast_bin, "check", "scenarios/paper.toml", "--set", "belts.forse=1", check=False)
    assert p.returncode != 0
    assert p.stderr.strip() == f"error: {e.value}"
    assert "unknown key `belts.forse`" in str(e.value) and "force" in str(e.value)
    with pytest.raises(netcast.ScenarioError, match="unknown key `net.sides`"):
        s["net.sides"]
    assert "net.sides" not in s and "net.fold_factor" in s


def test_bad_value_names_the_key_and_the_range_and_changes_nothing(netcast_bin):
    s = netcast.Scenario()
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("belts.force", -1)
    p = cli(netcast_bin, "check", "scenarios/paper.toml", "--set", "belts.force=-1", check=False)
    assert p.stderr.strip() == f"error: {e.value}"
    assert "`belts.force` = -1: allowed a finite number > 0 (unit N)" in str(e.value)
    assert s["belts.force"] == 10.0, "a refused value leaves the scenario as it was"
    with pytest.raises(netcast.ScenarioError, match="`net.fold_factor`"):
        s.set("net.fold_factor", "big")
    # Keys that must change together change together.
    with pytest.raises(netcast.ScenarioError, match="brake.area_min"):
        s.set("brake.area_min", 1.5)
    s.update({"brake.area_max": 2.0, "brake.area_min": 1.5})
    assert (s["brake.area_min"], s["brake.area_max"]) == (1.5, 2.0)


def test_bad_file_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[net]\nfold_factor = \"big\"\n")
    with pytest.raises(netcast.ScenarioError) as e:
        netcast.Scenario.from_toml(bad)
    assert f"{bad}:2:15: key `net.fold_factor`" in str(e.value)
    with pytest.raises(netcast.ScenarioError) as e:
        netcast.Scenario.from_toml(str(tmp_path / "missing.toml"))
    assert f"cannot read {tmp_path / 'missing.toml'}" in str(e.value)
    out_of_range = tmp_path / "range.toml"
    out_of_range.write_text("duration = 1.0\n[pilots]\nmass = [1.0, 1.0, -2.0, 1.0]\n")
    with pytest.raises(netcast.ScenarioError, match=r"range.toml:3:19: `pilots.mass.2`"):
        netcast.Scenario.from_toml(out_of_range)
    with pytest.raises(netcast.ScenarioError, match=r"<toml text>:1:1: key `nett`"):
        netcast.Scenario.from_toml("nett = 1\n")


def test_from_toml_reads_a_file_or_text(root):
    paper = netcast.Scenario.from_toml(root / "scenarios" / "paper.toml")
    assert paper == netcast.Scenario() and paper.name == "paper"
    strong = netcast.Scenario.from_toml(str(root / "scenarios" / "strong-brake.toml"))
    assert strong.name == "strong-brake" and strong["brake.force"] == 5.0
    text = netcast.Scenario.from_toml("duration = 2.0\n[brake]\nforce = 1.5\n")
    assert (text["duration"], text["brake.force"], text["belts.force"]) == (2.0, 1.5, 10.0)


def test_simulation_error_carries_time_element_and_step():
    s = netcast.Scenario()
    s.update({"duration": 1.0, "integrator.dt": 2e-3})  # far above the stable step
    with pytest.raises(netcast.SimulationError) as e:
        netcast.run(s)
    err = e.value
    assert isinstance(err, RuntimeError)
    assert str(err).startswith("case `reference`: ")
    assert 0 < err.time_s <= 1.0 and err.dt_s == 2e-3 and 0 < err.suggested_dt_s < 2e-3
    assert err.element and err.element in str(err) and "try integrator.dt = " in str(err)
    # The step it suggests flies.
    s.update({"integrator.dt": err.suggested_dt_s, "duration": 0.05})
    assert netcast.run(s).summary["steps"] > 0


def test_a_flight_refused_before_it_starts_is_refused_alone_and_as_an_ensemble():
    # A 2 m sphere 0.5 m from the folded net's plane overlaps it at launch: the
    # single flight and the ensemble are refused alike, naming the pose's key
    # (the ensemble flew every draw and reported each one failed).
    s = netcast.Scenario()
    s.update({"target.shape": "sphere", "target.radius": 2.0, "target.position": [0.0, 0.0, 0.5], "duration": 0.05})
    for fly in (lambda: netcast.run(s), lambda: netcast.ensemble(s, flights=2)):
        with pytest.raises(netcast.ScenarioError, match="`target.position`.*clears the folded net"):
            fly()


def test_a_big_int_is_a_float_for_a_float_key_and_refused_by_name_for_an_integer_key():
    s = netcast.Scenario()
    s.set("belts.force", 10**30)
    assert s["belts.force"] == 1e30
    s.set("pilots.mass", [2**70, 1, 1, 1])
    assert s["pilots.mass"] == [float(2**70), 1.0, 1.0, 1.0]
    s["belts.force"] = 2**64
    assert s["belts.force"] == float(2**64)
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("belts.force", 10**400)
    assert str(e.value).startswith(f"`belts.force` = {10**400}: too large for a float")
    with pytest.raises(netcast.ScenarioError) as e:
        s.update({"net.nodes_per_edge": 10**30})
    assert str(e.value).startswith(f"`net.nodes_per_edge` = {10**30}: allowed integer 2..=1000")
    assert s["belts.force"] == float(2**64) and s["net.nodes_per_edge"] == 10, "a refused value changes nothing"


def test_a_value_without_a_toml_form_is_refused_naming_the_key():
    s = netcast.Scenario()
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("belts.force", None)
    assert str(e.value).startswith("`belts.force` = None: a value of type NoneType has no TOML form")
    with pytest.raises(netcast.ScenarioError) as e:
        s.update({"brake.force": 3.0, "pilots.speed": [20.0, None, 20.0, 20.0]})
    assert str(e.value).startswith("`pilots.speed` = [20.0, None, 20.0, 20.0]: element 1: a value of type NoneType")
    assert s["belts.force"] == 10.0 and s["brake.force"] == 2.0


def test_a_dict_is_not_a_value():
    # A key holds one value: a dict (a TOML table) is refused naming the key.
    s = netcast.Scenario()
    for value in ({"a": 1}, {}):
        with pytest.raises(netcast.ScenarioError) as e:
            s.set("belts.force", value)
        assert str(e.value) == (
            f"`belts.force` = {value!r}: a dict is not a value: give a number, a bool, a str or a list"
        )
    with pytest.raises(netcast.ScenarioError) as e:
        s.update({"net": {"nodes_per_edge": 12}})
    message = "`net` = {'nodes_per_edge': 12}: a dict is not a value: set each key of `net` by its dotted path"
    assert str(e.value).startswith(message)
    assert s == netcast.Scenario()


def test_numpy_values_keep_their_kind():
    s = netcast.Scenario()
    s.set("net.nodes_per_edge", np.int64(12))
    s.set("belts.enabled", np.bool_(False))
    s["output.snapshots"] = np.uint32(6)
    s.set("brake.force", np.float32(2.5))
    s.set("pilots.speed", np.array([21.0, 20.0, 20.0, 19.0]))
    s.set("pilots.mass", np.array([1, 1, 2, 1], dtype=np.int64))
    assert (s["net.nodes_per_edge"], s["belts.enabled"], s["output.snapshots"]) == (12, False, 6)
    assert s["brake.force"] == 2.5 and s["pilots.speed"] == [21.0, 20.0, 20.0, 19.0]
    assert s["pilots.mass"] == [1.0, 1.0, 2.0, 1.0]
    # A refused value is quoted as given.
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("net.nodes_per_edge", np.int64(1))
    assert str(e.value).startswith("--set net.nodes_per_edge=1: ")
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("belts.force", np.int64(-3))
    assert "--set belts.force=-3: `belts.force` = -3: allowed a finite number > 0" in str(e.value)
    with pytest.raises(netcast.ScenarioError) as e:
        s.set("net.fold_factor", np.bool_(True))
    assert str(e.value).startswith("--set net.fold_factor=true: ")
