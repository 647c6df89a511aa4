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
    # the target moves at speed 2; the disturbance is within fbar = 1 on
    # each axis, which the brake force sqrt(2) fbar covers
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, v_max=v_max, mass=mass,
                           disturbance_amplitude=amplitude,
                           disturbance_frequency=frequency,
                           disturbance_phase=phase)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 15.0, initial_state=x0, error_estimate=False)
    assert _max_speed(r) <= v_max * (1 + 1e-6)
    # and the limit is what holds it: without it the pursuer goes faster
    if v_max < 1.0:
        free = sb.simulate(sb.dynamic_loop(mu=0.1, gamma_t=2.0, mass=mass),
                           15.0, initial_state=x0, error_estimate=False)
        assert _max_speed(free) > 1.5 * v_max


def test_the_default_loop_brakes_with_the_disturbance_norm_not_fbar():
    # sin(0.2 t) on both axes has norm sqrt(2) > fbar = 1: braking with
    # fbar let the paper's loop pass v_max = 1 by 1.2 %
    loop = sb.dynamic_loop(mu=0.1, v_max=1.0)
    assert loop.params["brake_force"] == pytest.approx(math.sqrt(2.0))
    assert loop.params["fbar"] == 1.0          # the law's bound, unchanged
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 60.0, initial_state=x0, error_estimate=False)
    assert _max_speed(r) <= 1.0 * (1 + 1e-6)
    custom = sb.dynamic_loop(n=3, mu=0.1, v_max=1.0, fbar=2.0)
    assert custom.params["brake_force"] == pytest.approx(2.0 * math.sqrt(3))


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(u_max=st.floats(0.2, 3.0))
def test_a_saturated_loop_never_exceeds_its_force_limit(u_max):
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, u_max=u_max)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 10.0, initial_state=x0, error_estimate=False)
    u = sb.metrics.signal(r, "u")
    assert np.max(np.abs(u)) <= u_max
    assert np.max(np.abs(u)) == pytest.approx(u_max)     # it does saturate


def test_a_pursuer_slower_than_the_target_does_not_capture():
    # a target at constant speed 2, a pursuer limited to 1: the gap opens
    # at >= 1 per second once the pursuer is at its limit
    target = sb.constant_velocity_target([1.6, 1.2])
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, target=target, v_max=1.0)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 20.0, initial_state=x0, error_estimate=False)
    d = sb.metrics.signal(r, "distance")[0]
    figures = sb.metrics.summary(r, window=5.0, warn=False)
    assert math.isnan(figures["capture_time"])
    assert d[-1] >= d[0] + (2.0 - 1.0) * 20.0 - 2.0 * 1.0   # 2 s to speed up


def test_the_constraints_study_writes_its_table_figure_and_summary(tmp_path):
    import json

    from smtrack_blocks.studies import constraints
    from smtrack_blocks.studies.constraints import capture_gain

    result = constraints(tmp_path, ratios=(0.5, 2.0), force_ratios=(0.01, 1.0),
                         targets=2, horizon=20.0, window=5.0)
    saved = json.loads((tmp_path / "constraints.json").read_text())
    assert saved["rows"] == result["rows"]
    speed = [row for row in saved["rows"] if row["constraint"] == "speed"]
    force = [row for row in saved["rows"] if row["constraint"] == "force"]
    assert [row["v_max_over_gamma_t"] for row in speed] == [0.5, 2.0]
    assert [row["u_max_over_u0"] for row in force] == [0.01, 1.0]
    slow, fast = speed
    assert slow["capture_rate"] == 0.0 and fast["capture_rate"] == 1.0
    assert slow["steady_state_max_distance_median"] > 0.1 > \
        fast["steady_state_max_distance_median"]
    # u_max = u0: the saturation never acts, so the pursuer captures as the
    # unconstrained one; u_max = 0.01 u0 (0.65) is below the disturbance
    # bound 1: it cannot
    weak, full = force
    assert full["capture_rate"] == 1.0 and weak["capture_rate"] == 0.0
    assert saved["u0"] == pytest.approx(capture_gain(2.0))
    assert (tmp_path / "constraints.png").stat().st_size > 0
    text = (tmp_path / "constraints.md").read_text()
    assert "| v_max / gamma_t | 2 | 1.00 |" in text
    assert "| u_max / u0 | 1 | 1.00 |" in text
    with pytest.raises(ValueError, match="'ratios'"):
        constraints(tmp_path, ratios=(0.0,))
    with pytest.raises(ValueError, match="'force_ratios' = \\[-1.0\\]"):
        constraints(tmp_path, force_ratios=(-1.0,))
    with pytest.raises(ValueError, match="both empty"):
        constraints(tmp_path, ratios=(), force_ratios=())


def test_at_u_max_u0_the_saturation_never_acts():
    # the derived side of the boundary: |u_i| = u0 |tanh| <= u0, so a loop
    # saturated at u0 is the free loop, to the last digit
    from smtrack_blocks.studies.constraints import capture_gain

    u0 = capture_gain(2.0)
    free = sb.dynamic_loop(mu=0.1, gamma_t=2.0)
    saturated = sb.dynamic_loop(mu=0.1, gamma_t=2.0, u_max=u0 * 1.0001)
    x0 = sb.initial_state(free, xt=[1.0, 1.0])
    a = sb.simulate(free, 10.0, initial_state=x0, error_estimate=False)
    b = sb.simulate(saturated, 10.0, initial_state=x0, error_estimate=False)
    np.testing.assert_array_equal(sb.metrics.signal(a, "distance"),
                                  sb.metrics.signal(b, "distance"))
    assert np.max(np.abs(sb.metrics.signal(b, "u"))) <= u0


def test_smtrack_study_runs_the_named_study(tmp_path, monkeypatch, capsys):
    import functools

    from smtrack_blocks.cli import main as cli
    from smtrack_blocks import studies

    small = functools.partial(studies.constraints, ratios=(2.0,),
                              force_ratios=(), targets=1, horizon=10.0,
                              window=2.0)
    monkeypatch.setitem(studies.STUDIES, "constraints", small)
    assert cli.main(["study", "constraints", "--out", str(tmp_path)]) == 0
    assert "wrote constraints.json, constraints.md, constraints.png" in \
        capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["study", "swarm"])          # no such study: argparse refuses
