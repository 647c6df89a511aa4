"""A property of the front doors: for arguments drawn at random, good and
bad mixed, ``simulate`` either runs or raises ValueError / TypeError naming
one of the arguments it was given.  Nothing hangs, and nothing answers a
bad argument silently with NaN."""

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import smtrack_blocks as sb

LAG = ct.nlsys(lambda t, x, u, p: -p["k"] * x + u, None, inputs=1, states=1,
               outputs=1, name="lag", params={"k": 1.0})

WEIRD = st.sampled_from([None, 0, -1, 0.0, -0.5, float("nan"), float("inf"),
                         "1.0", True, [], [1.0, 2.0], np.zeros((2, 2)),
                         1e-300, 1e300, object()])


def _maybe(good):
    return st.one_of(good, WEIRD)


ARGUMENTS = {
    "timepts": _maybe(st.sampled_from([0.2, 0.5, [0.0, 0.1, 0.2]])),
    "inputs": _maybe(st.sampled_from([0.0, 1.0, [1.0]])),
    "initial_state": _maybe(st.sampled_from([None, 0.5, [0.5]])),
    "params": _maybe(st.sampled_from([None, {"k": 2.0}, {"k": "2"},
                                      {"kk": 1.0}])),
    "method": _maybe(st.sampled_from(["RK45", "RK23", "rk4", "LSODA", "x"])),
    "dt": _maybe(st.sampled_from([None, 0.01, 0.05])),
    "rtol": _maybe(st.sampled_from([None, 1e-6, 1e-9])),
    "atol": _maybe(st.sampled_from([None, 1e-9])),
    "max_step": _maybe(st.sampled_from([None, 0.01])),
    "error_estimate": _maybe(st.sampled_from([True, False])),
    "engine": _maybe(st.sampled_from(["python-control", "auto"])),
}


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.fixed_dictionaries({}, optional=ARGUMENTS))
def test_simulate_runs_or_names_an_argument(kwargs):
    try:
        response = sb.simulate(LAG, **kwargs)
    except (ValueError, TypeError) as err:
        message = str(err)
        named = [name for name in kwargs if name in message] + \
            [alias for alias in ("T", "U", "X0", "horizon", "timepts")
             if f"'{alias}'" in message]
        assert named, f"{kwargs} -> {message}"
        return
    # a run: finite (this system does not diverge), from its first time
    assert np.all(np.isfinite(response.outputs)), kwargs
    first = kwargs.get("timepts")
    assert response.time[0] == (first[0] if np.ndim(first) else 0.0)
