"""Scenarios: the command line's keys, validation and messages."""

import pathlib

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
