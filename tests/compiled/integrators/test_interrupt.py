"""Ctrl-C stops a compiled run, as it stops python-control's loop: SIGINT
to a process in the middle of a long adaptive run ends the run with
KeyboardInterrupt at its next step, minutes before it would end."""

import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow

SCRIPT = """
import smtrack_blocks as sb

scenario = sb.scenarios.get("fig3")
sb.simulate(scenario, 1.0, error_estimate=False)     # compiled (or loaded)
print("ready", flush=True)
try:
    # about five minutes of integration on this machine
    sb.simulate(scenario, 1e6, dt=10.0, error_estimate=False)
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def test_ctrl_c_stops_a_long_compiled_run():
    pytest.importorskip("numba")
    process = subprocess.Popen([sys.executable, "-c", SCRIPT],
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
