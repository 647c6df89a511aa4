"""The paper's numbers, with tolerances justified by a step-halving study.

Every scenario runs at its default step and at one half and one quarter of
it (full 60 s / 300 s horizons, on the compiled engine; the python-control
engine gives the same numbers, see tests/compiled).  The study asserts two
kinds of behaviour:

* smooth (filtered) loops: the figures stay put when the step is halved,
  within a measured spread that the paper comparisons then allow for;
* the sign-switched kinematic loop: the steady-state band is a chattering
  band proportional to the step (its converged value is zero).

The paper's values are read off its plots ("about 0.06"), so they are
compared within their one significant digit plus the measured spread, or as
the inequalities the paper states.
"""

import math

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks import gains, scenarios

pytest.importorskip("numba")

HALVINGS = (1.0, 0.5, 0.25)
SS = "steady_state_max_distance"
MEAN = "steady_state_mean_distance"


@pytest.fixture(scope="module")
def study():
    """metrics[key][k] at step dt * HALVINGS[k] for every scenario."""
    out = {}
    for key, scenario in scenarios.SCENARIOS.items():
        runs = []
        for factor in HALVINGS:
            resp = sb.simulate(scenario, engine="compiled",
                               dt=scenario.dt * factor)
            runs.append(sb.metrics.summary(resp, window=scenario.window))
        out[key] = runs
    return out


def spread(runs, name):
    """(max - min) / median of a figure over the step sizes."""
    values = np.array([r[name] for r in runs])
    return float((values.max() - values.min()) / np.median(values))


def test_sign_chattering_band_is_proportional_to_the_step(study):
    runs = study["fig1"]
    for coarse, fine in zip(runs, runs[1:]):
        assert coarse[SS] / fine[SS] == pytest.approx(2.0, rel=0.15)
        assert coarse["switch_rate"] / fine["switch_rate"] == pytest.approx(
            0.5, rel=0.15)
    # The band is the step's doing: about beta * dt per axis.
    dt = scenarios.get("fig1").dt
    assert runs[0][SS] <= 2.0 * math.sqrt(2) * 2.0 * dt
    # Capture itself does not depend on the step.
    assert spread(runs, "capture_time") < 0.01


@pytest.mark.parametrize("key", ["fig3", "fig5", "fig7", "alpha10"])
def test_filtered_loops_converge_when_the_step_is_halved(study, key):
    runs = study[key]
    assert spread(runs, MEAN) < 0.05
    assert spread(runs, SS) < 0.25
    assert spread(runs, "s_rms") < 0.01
    assert spread(runs, "capture_time") < 0.01


def within_paper(ours_runs, name, paper, digit):
    """|ours - paper| <= half a unit of the paper's digit + our spread."""
    ours = ours_runs[0][name]
    allowance = digit / 2 + spread(ours_runs, name) * ours
    return abs(ours - paper) <= allowance, ours, allowance


def test_fig5_steady_state_is_about_0_01(study):
    ok, ours, allowance = within_paper(study["fig5"], SS, 0.01, 0.01)
    assert ok, (ours, allowance)


def test_fig3_steady_state_is_of_the_order_0_06(study):
    # Ours is ~0.045-0.054 (max over the last 20 s), below the paper's
    # "about 0.06": the paper's variable-step Matlab solver rides the
    # chattering of the sign at the filter input, which widens the band.
    # Asserted: same order (within a factor 1.5), and below the paper's.
    ours = study["fig3"][0][SS]
    assert 0.06 / 1.5 <= ours <= 0.06 * 1.5
    assert max(r[SS] for r in study["fig3"]) < 0.06


def test_smaller_filter_constant_tracks_several_times_better(study):
    # The paper: "about 0.01 ..., which is six times less".  We measure a
    # ratio of 4-5.5 over the step sizes; asserted: more than three times.
    ratios = [a[SS] / b[SS] for a, b in zip(study["fig3"], study["fig5"])]
    assert min(ratios) > 3.0
    assert max(ratios) < 9.0


def test_alpha_10_is_at_most_0_0015(study):
    runs = study["alpha10"]
    assert max(r[SS] for r in runs) <= 0.0015


def test_obstacle_case_captures_within_300_s(study):
    runs = study["fig7"]
    assert all(r["capture_time"] < 300.0 for r in runs)
    assert runs[0]["final_distance"] < 0.1


@pytest.mark.parametrize("key,alpha", [("fig3", 0.01), ("fig5", 0.01),
                                       ("alpha10", 10.0)])
def test_steady_state_is_within_bound_16(study, key, alpha):
    bound = gains.tracking_bound(alpha, 2.0, scenarios.PAPER_GAMMA_T)
    assert bound == pytest.approx({0.01: 400.0, 10.0: 0.4}[alpha])
    assert all(r[SS] <= bound for r in study[key])


def test_default_settings_beat_the_adaptive_solver_on_the_sign_law(study):
    # The reason for the fixed-step default: scipy's RK45 at its default
    # tolerances rides the chattering of law (7) and settles on a band about
    # a hundred times wider (~0.40 here) than the converged one.
    adaptive = sb.simulate(scenarios.get("fig1"), method="RK45", dt=1e-2)
    band = sb.metrics.summary(adaptive, window=20.0)[SS]
    assert band > 50 * study["fig1"][0][SS]
