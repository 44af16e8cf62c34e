"""The package: stubs, py.typed, docstrings, pandas and the progress bar."""

import ast
import pathlib

import numpy as np
import pytest

import netcast
from conftest import short


def test_stubs_and_py_typed_are_installed_and_name_every_public_name():
    here = pathlib.Path(netcast.__file__).parent
    assert (here / "py.typed").exists()
    stubs = ast.parse((here / "__init__.pyi").read_text())
    named = {n.name for n in stubs.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    named |= {t.id for n in stubs.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    for name in netcast.__all__:
        assert name in named, f"{name} is not in __init__.pyi"


def test_every_public_name_has_a_docstring():
    for name in netcast.__all__:
        obj = getattr(netcast, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
    for method in ["from_toml", "set", "update", "get", "keys", "doc", "to_toml", "paper_cases"]:
        assert getattr(netcast.Scenario, method).__doc__, method


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    r = netcast.run(short(0.05))
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(netcast.TIMESERIES_COLUMNS)
    assert np.array_equal(df["spread_area_m2"].to_numpy(), r.timeseries["spread_area_m2"])


def test_progress_bar_on_stderr(capsys):
    netcast.run(short(0.05), progress=True)
    err = capsys.readouterr().err
    assert err.endswith("reference 100%\n") and "\rreference   0%" in err
