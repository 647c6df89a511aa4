"""Ctrl-C stops a compiled run, as it stops python-control's loop: SIGINT
to a process in the middle of a long run ends the run with
KeyboardInterrupt (an adaptive run at its next step, a fixed-step kernel
within 1024 steps), minutes before it would end."""

import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow

SCRIPT = """
import numpy as np
import smtrack_blocks as sb

scenario = sb.scenarios.get("fig3")
sb.{short}                          # compiled (or loaded)
print("ready", flush=True)
try:
    sb.{long}                       # a minute or more on this machine
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""

FIXED = "error_estimate=False, method='rk4', dt=1e-3"
RUNS = {
    "adaptive run": ("simulate(scenario, 1.0, error_estimate=False)",
                     "simulate(scenario, 1e6, dt=10.0, error_estimate=False)"),
    # 3e7 steps of 1 ms, two output rows
    "fixed-step run": (f"simulate(scenario, np.array([0.0, 1.0]), {FIXED})",
                       f"simulate(scenario, np.array([0.0, 3e4]), {FIXED})"),
    "fixed-step batch": (
        f"simulate_batch(scenario, [{{}}] * 2, horizon=25.0, {FIXED}, "
        f"lanes=False)",
        f"simulate_batch(scenario, [{{}}] * 2, horizon=3e4, {FIXED}, "
        f"lanes=False)"),
}


@pytest.mark.parametrize("run", RUNS)
def test_ctrl_c_stops_a_long_compiled_run(run):
    pytest.importorskip("numba")
    short, long = RUNS[run]
    script = SCRIPT.format(short=short, long=long)
    process = subprocess.Popen([sys.executable, "-c", script],
                               stdout=subprocess.PIPE, text=True)
    try:
        for line in process.stdout:          # past the compile notices
            if line.strip() == "ready":
                break
        time.sleep(1.0)                      # well inside the long run
        assert process.poll() is None
        process.send_signal(signal.SIGINT)
        rest, _ = process.communicate(timeout=60)
    finally:
        process.kill()
    assert rest.split() == ["interrupted"]
