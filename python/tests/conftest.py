"""Fixtures of the Python module's tests: the repository, the command line to
compare against, and short flights."""

import os
import pathlib
import subprocess

import pytest

import netcast

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def netcast_bin() -> pathlib.Path:
    """The `netcast` program of this checkout (NETCAST_BIN, else built here with
    cargo: a no-op when scripts/test has built it already)."""
    given = os.environ.get("NETCAST_BIN")
    if given:
        return pathlib.Path(given)
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "netcast-cli"], cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "netcast"


def short(duration: float = 0.3) -> netcast.Scenario:
    """The reference scenario, flown for `duration` s."""
    s = netcast.Scenario()
    s.set("duration", duration)
    return s


def cli(netcast_bin, *args, check=True):
    """Runs the command line; returns the finished process."""
    p = subprocess.run([str(netcast_bin), "--quiet", *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"netcast {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
    return p
