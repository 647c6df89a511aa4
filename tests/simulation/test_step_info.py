"""step_info: python-control's figures, with their errors, for any diagram.

On LTI systems the values are control.step_info's (the same exact
response on the same time points); against the closed forms of a
second-order system they are within their resolution (the sampled peak
and its time); on a saturating loop (switching at the saturation's
corners) within their error estimates of a reference converged to
rtol 1e-11.
"""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.simulation.step_responses import STEP_FIGURES


def _relative_gap(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def test_siso_figures_equal_python_controls():
    sys = ct.tf([4.0], [1.0, 2.0, 4.0])
    ours, theirs = sb.step_info(sys), ct.step_info(sys)
    assert set(ours) == set(theirs) == set(STEP_FIGURES)
    for name in theirs:
        assert _relative_gap(ours[name], theirs[name]) <= 1e-6 or \
            ours[name] == theirs[name] == 0.0
        assert ours.error[name] == 0.0          # the exact solution


def test_mimo_figures_equal_python_controls_pair_by_pair():
    sys = ct.ss([[-1.0, 0.5], [-0.5, -2.0]], [[1.0, 0.0], [0.3, 1.0]],
                [[1.0, 0.0], [0.2, 1.0]], 0.0)
    ours, theirs = sb.step_info(sys), ct.step_info(sys)
    for i in range(2):
        for j in range(2):
            for name, value in theirs[i][j].items():
                assert math.isclose(ours[i][j][name], value, rel_tol=1e-6,
                                    abs_tol=1e-12), (i, j, name)


@settings(max_examples=15, deadline=None)
@given(zeta=st.floats(0.15, 0.85), wn=st.floats(0.5, 5.0))
def test_second_order_figures_match_the_closed_forms(zeta, wn):
    sys = ct.tf([wn**2], [1.0, 2.0 * zeta * wn, wn**2])
    damped = wn * math.sqrt(1.0 - zeta**2)
    T = np.linspace(0.0, 3.0 * math.pi / damped, 3001)
    info = sb.step_info(sys, T)
    overshoot = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    peak_time = math.pi / damped
    # the sampled peak and its time miss the true ones by at most the
    # figures' resolutions (one spacing; the parabola through the samples)
    assert abs(info["PeakTime"] - peak_time) <= info.resolution["PeakTime"]
    assert abs(info["Overshoot"] - overshoot) <= \
        info.resolution["Overshoot"] + 1e-9
    assert 0.0 < info.resolution["Overshoot"] < 0.05 * overshoot


def test_saturating_loop_figures_are_within_their_errors(saturating_loop):
    info = sb.step_info(saturating_loop, 20.0)
    reference = sb.step_info(saturating_loop, 20.0, rtol=1e-11, atol=1e-13)
    assert info.response.solver["engine"] == "compiled"
    for name in STEP_FIGURES:
        gap = abs(info[name] - reference[name])
        assert gap <= info.error[name] + info.resolution[name] + 1e-12, name
    # the saturation limits the force: a slower rise than the linear loop's
    linear = sb.step_info(ct.feedback(ct.tf([4.0], [1.0, 1.0, 0.0])), 20.0)
    assert info["RiseTime"] > linear["RiseTime"]


def test_a_nonlinear_system_needs_the_horizon(saturating_loop):
    with pytest.raises(ValueError, match=r"parameter 'timepts' \(or T\) is required"):
        sb.step_info(saturating_loop)


@pytest.mark.parametrize("kwargs, message", [
    ({"SettlingTimeThreshold": 0.0}, "'SettlingTimeThreshold' = 0.0"),
    ({"RiseTimeLimits": (0.9, 0.1)}, "'RiseTimeLimits'"),
    ({"input": "nope"}, "'input' = 'nope'"),
])
def test_bad_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sb.step_info(ct.tf([1.0], [1.0, 1.0]), **kwargs)
