"""The GIL is released while a flight runs: two Python threads fly at once."""

import threading

import numpy as np

import netcast
from conftest import short


def same(a, b):
    sa, sb = dict(a.summary), dict(b.summary)
    sa.pop("wall_s"), sb.pop("wall_s")
    return sa == sb and all(np.array_equal(a.timeseries[k], b.timeseries[k]) for k in a.timeseries)


def test_a_second_threads_flight_progresses_while_the_first_computes():
    # Flight Y (2 s of flight, no observer) runs in one thread; flight X (0.1 s,
    # with an observer) starts in another once Y is under way. X's observer notes
    # at each row whether Y is still flying. Were the GIL held during a flight,
    # nothing else could run while Y computes (Y calls no Python code): X could
    # fly only before Y's call takes the GIL or after it returns, never from its
    # first row to its last while Y flies.
    y, x = short(2.0), short(0.1)
    x.set("brake.force", 3.0)
    state = {"y": "not started"}
    y_flying = threading.Event()
    seen = []
    results = {}

    def fly_y():
        state["y"] = "flying"
        y_flying.set()
        results["y"] = netcast.run(y)
        state["y"] = "done"

    def fly_x():
        assert y_flying.wait(120)
        results["x"] = netcast.run(x, progress=lambda f: seen.append((f, state["y"])))

    threads = [threading.Thread(target=fly_y), threading.Thread(target=fly_x)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert set(results) == {"x", "y"}
    assert [f for f, _ in seen][0] == 0.0 and seen[-1][0] == 1.0 and len(seen) >= 11
    assert all(where == "flying" for _, where in seen), seen
    # Both give the same results as alone.
    assert same(results["y"], netcast.run(y))
    assert same(results["x"], netcast.run(x))


def test_threads_do_not_change_the_results():
    s = short(0.1)
    s.set("net.nodes_per_edge", 30)
    assert same(netcast.run(s, threads=1), netcast.run(s, threads=2))


def test_a_raising_observer_stops_its_flight():
    calls = []

    def stop(f):
        calls.append(f)
        if f > 0.1:
            raise ZeroDivisionError("stop here")

    try:
        netcast.run(short(2.0), progress=stop)
    except ZeroDivisionError as e:
        assert str(e) == "stop here"
    else:
        raise AssertionError("the observer's exception was not raised")
    assert 0.1 < calls[-1] < 0.2
    assert netcast.run(short(0.05)).summary["steps"] > 0, "the next flight is not stopped"
