"""Ctrl-C (SIGINT) stops a flight within a second, as KeyboardInterrupt, and the
interpreter goes on: a flight in another thread, and the next flight, are not
stopped."""

import os
import signal
import subprocess
import sys
import time

CHILD = r"""
import signal, sys, threading, time
# Python installs its Ctrl-C handler only where SIGINT is not ignored at start,
# and a shell's background job (`cmd &` without job control, nohup) starts with
# it ignored: install it, as an interactive interpreter has it.
signal.signal(signal.SIGINT, signal.default_int_handler)
import netcast

long = netcast.Scenario()
long.set("duration", 10000.0)  # hours: only Ctrl-C ends it
other = netcast.Scenario()
# Long enough (seconds of wall time) to be still flying when the signal comes.
other.set("duration", 10.0)
alone = netcast.run(other)

seen = {"other": 0.0}
def other_progress(f):
    seen["other"] = f
result = {}
def fly_other():
    result["other"] = netcast.run(other, progress=other_progress)
started = threading.Event()
def progress(f):
    if not started.is_set():
        started.set()
        background.start()
        print("started", flush=True)

background = threading.Thread(target=fly_other)
try:
    netcast.run(long, progress=progress)
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", repr(time.time()), seen["other"], flush=True)
background.join()
a, b = dict(result["other"].summary), dict(alone.summary)
a.pop("wall_s"), b.pop("wall_s")
print("other thread", "same" if a == b else "DIFFERENT", flush=True)
after = netcast.Scenario()
after.set("duration", 0.05)
print("next flight", netcast.run(after).summary["steps"], flush=True)
"""


def test_ctrl_c_stops_the_flight_within_a_second_and_the_interpreter_survives():
    p = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        time.sleep(0.2)  # the other thread's flight is under way
        sent = time.time()
        os.kill(p.pid, signal.SIGINT)
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()
    lines = out.splitlines()
    assert p.returncode == 0, err
    word, at, other = lines[0].split()
    assert word == "interrupted", out
    assert float(at) - sent < 1.0, f"stopped {float(at) - sent:.3f} s after SIGINT"
    assert float(other) < 1.0, "the other flight was still flying at the interrupt"
    assert lines[1] == "other thread same", out
    assert lines[2].startswith("next flight ") and int(lines[2].split()[-1]) > 0, out
