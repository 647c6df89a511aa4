"""Actuator saturation and the speed limit: their outputs, their rules, and
on simulated loops the bounds they promise (property tests)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import smtrack_blocks as sb


def _out(block, u, params=None):
    block._update_params(params or {})
    return block._out(0.0, np.zeros(0), np.asarray(u, float))


def test_saturation_clips_each_axis():
    sat = sb.actuator_saturation(3, u_max=2.0)
    np.testing.assert_array_equal(_out(sat, [3.5, -7.0, 1.25]),
                                  [2.0, -2.0, 1.25])
    np.testing.assert_array_equal(_out(sat, [3.5, -7.0, 1.25],
                                       {"u_max": 0.5}), [0.5, -0.5, 0.5])
    assert list(sat.output_labels) == ["u_sat[0]", "u_sat[1]", "u_sat[2]"]
    with pytest.raises(ValueError, match="u_max"):
        sb.actuator_saturation(2, u_max=-1.0)


def test_the_speed_limit_brakes_along_the_velocity_at_the_limit():
    lim = sb.speed_limit(2, v_max=2.0, fbar=0.5, band=0.1)
    u = np.array([3.0, -1.0])
    # well below the band: passed through
    np.testing.assert_array_equal(_out(lim, np.r_[u, 1.0, 0.0]), u)
    # at the limit, moving along +x: the force along v is -fbar, the rest
    # kept
    np.testing.assert_allclose(_out(lim, np.r_[u, 2.0, 0.0]), [-0.5, -1.0])
    # a force that already brakes harder is left alone
    np.testing.assert_allclose(_out(lim, np.r_[-3.0, 1.0, 2.5, 0.0]),
                               [-3.0, 1.0])
    # halfway into the band: half of the cut
    np.testing.assert_allclose(_out(lim, np.r_[u, 1.9, 0.0]), [1.25, -1.0])
    with pytest.raises(ValueError, match="'band' = 1.5 must be in"):
        sb.speed_limit(2, band=1.5)
    with pytest.raises(ValueError, match="v_max"):
        sb.speed_limit(2, v_max=0.0)


def _max_speed(response):
    vp = sb.metrics.signal(response, "vp")
    return float(np.max(np.hypot(vp[0], vp[1])))


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(v_max=st.floats(0.5, 3.0), amplitude=st.floats(0.0, 1.0),
       frequency=st.floats(0.1, 3.0), phase=st.floats(0.0, 2 * math.pi),
       mass=st.floats(0.5, 1.5))
def test_a_speed_limited_loop_never_passes_its_limit(v_max, amplitude,
                                                     frequency, phase, mass):
    # the target moves at speed 2; any disturbance within fbar = 1
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, v_max=v_max, mass=mass,
                           disturbance_amplitude=amplitude,
                           disturbance_frequency=frequency,
                           disturbance_phase=phase)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 15.0, x0, error_estimate=False)
    assert _max_speed(r) <= v_max * (1 + 1e-6)
    # and the limit is what holds it: without it the pursuer goes faster
    if v_max < 1.0:
        free = sb.simulate(sb.dynamic_loop(mu=0.1, gamma_t=2.0, mass=mass),
                           15.0, x0, error_estimate=False)
        assert _max_speed(free) > 1.5 * v_max


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(u_max=st.floats(0.2, 3.0))
def test_a_saturated_loop_never_exceeds_its_force_limit(u_max):
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, u_max=u_max)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 10.0, x0, error_estimate=False)
    u = sb.metrics.signal(r, "u")
    assert np.max(np.abs(u)) <= u_max
    assert np.max(np.abs(u)) == pytest.approx(u_max)     # it does saturate


def test_a_pursuer_slower_than_the_target_does_not_capture():
    # a target at constant speed 2, a pursuer limited to 1: the gap opens
    # at >= 1 per second once the pursuer is at its limit
    target = sb.constant_velocity_target([1.6, 1.2])
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, target=target, v_max=1.0)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 20.0, x0, error_estimate=False)
    d = sb.metrics.signal(r, "distance")[0]
    figures = sb.metrics.summary(r, window=5.0, warn=False)
    assert math.isnan(figures["capture_time"])
    assert d[-1] >= d[0] + (2.0 - 1.0) * 20.0 - 2.0 * 1.0   # 2 s to speed up


def test_the_constraints_study_writes_its_table_figure_and_summary(tmp_path):
    import json

    from smtrack_blocks.studies import constraints

    result = constraints(tmp_path, ratios=(0.5, 2.0), targets=2,
                         horizon=20.0, window=5.0)
    saved = json.loads((tmp_path / "constraints.json").read_text())
    assert saved["rows"] == result["rows"]
    assert [row["v_max_over_gamma_t"] for row in saved["rows"]] == [0.5, 2.0]
    slow, fast = saved["rows"]
    assert slow["capture_rate"] == 0.0 and fast["capture_rate"] == 1.0
    assert slow["steady_state_max_distance_median"] > 0.1 > \
        fast["steady_state_max_distance_median"]
    assert (tmp_path / "constraints.png").stat().st_size > 0
    assert "| 2 | 1.00 |" in (tmp_path / "constraints.md").read_text()
    with pytest.raises(ValueError, match="'ratios'"):
        constraints(tmp_path, ratios=(0.0,))


def test_smtrack_study_runs_the_named_study(tmp_path, monkeypatch, capsys):
    import functools

    from smtrack_blocks import cli, studies

    small = functools.partial(studies.constraints, ratios=(2.0,), targets=1,
                              horizon=10.0, window=2.0)
    monkeypatch.setitem(studies.STUDIES, "constraints", small)
    assert cli.main(["study", "constraints", "--out", str(tmp_path)]) == 0
    assert "wrote constraints.json" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["study", "swarm"])          # no such study: argparse refuses
