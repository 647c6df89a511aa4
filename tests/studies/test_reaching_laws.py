"""The super-twisting block, its gains and reaching-time bound, the dynamic
loop with it, and the ``reaching-laws`` study (small settings)."""

import json
import math

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.blocks.super_twisting import (
    _lyapunov_matrices, sta_condition, sta_lyapunov, sta_reaching_time_bound,
    super_twisting_gains)
from smtrack_blocks.studies.reaching_laws import reaching_laws


def _out(block, x, u, params=None):
    block._update_params(params or {})
    return block._out(0.0, np.asarray(x, float), np.asarray(u, float))


def _rhs(block, x, u, params=None):
    block._update_params(params or {})
    return block._rhs(0.0, np.asarray(x, float), np.asarray(u, float))


def test_super_twisting_outputs_and_derivative():
    sta = sb.super_twisting(2, k1=2.0, k2=3.0)
    assert list(sta.input_labels) == ["s[0]", "s[1]"]
    assert list(sta.output_labels) == ["u[0]", "u[1]", "w[0]", "w[1]"]
    assert list(sta.state_labels) == ["w[0]", "w[1]"]
    assert sta.definition.switches == (0, 1)
    assert sta.definition.feedthrough
    # u = -k1 |s|^(1/2) sign(s) + w; the outputs also give w
    np.testing.assert_allclose(_out(sta, [0.5, -1.0], [4.0, -0.25]),
                               [-3.5, 0.0, 0.5, -1.0])
    # w' = -k2 sign(s), sign(0) = 0
    np.testing.assert_array_equal(_rhs(sta, [0.5, -1.0], [4.0, -0.25]),
                                  [-3.0, 3.0])
    np.testing.assert_array_equal(_rhs(sta, [0.0, 0.0], [0.0, 0.0]),
                                  [0.0, 0.0])
    # params override the gains
    np.testing.assert_allclose(
        _out(sta, [0.0, 0.0], [1.0, 9.0], {"k1": 1.0}), [-1.0, -3.0, 0, 0])


def test_gains_from_the_bounds_follow_the_documented_rule():
    sta = sb.super_twisting(1, lipschitz=4.0, mass_max=1.5)
    k1, k2 = super_twisting_gains(4.0, 1.5)
    assert k1 == pytest.approx(1.5 * 1.5 * 2.0)
    assert k2 == pytest.approx(1.1 * 1.5 * 4.0 * (3.0 + 2.0 / 1.5 ** 2))
    np.testing.assert_allclose(_out(sta, [0.0], [1.0]), [-k1, 0.0])
    np.testing.assert_allclose(_rhs(sta, [0.0], [1.0]), [-k2])
    # on line: a new bound changes the gains without a new block
    k1b, k2b = super_twisting_gains(9.0, 1.5)
    np.testing.assert_allclose(_out(sta, [0.0], [1.0], {"lipschitz": 9.0}),
                               [-k1b, 0.0])


@settings(max_examples=30, deadline=None, derandomize=True)
@given(L=st.floats(1e-3, 1e4), mass_max=st.floats(0.1, 10.0),
       scale=st.floats(0.2, 5.0), margin=st.floats(1.001, 3.0))
def test_gains_from_the_bounds_meet_the_sufficient_condition(
        L, mass_max, scale, margin):
    k1, k2 = super_twisting_gains(L, mass_max, scale, margin)
    assert sta_condition(k1, k2, L, mass_max)
    # and the condition is tight at margin 1: a little less k2 breaks it
    assert not sta_condition(k1, k2 / margin * 0.999, L, mass_max)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="'k1' = 1.0 and 'k2' = None"):
        sb.super_twisting(2, k1=1.0)
    with pytest.raises(ValueError, match="'k1'.*must be finite and > 0"):
        sb.super_twisting(2, k1=-1.0, k2=1.0)
    with pytest.raises(ValueError, match="'lipschitz'.*> 0"):
        sb.super_twisting(2, lipschitz=0.0)
    with pytest.raises(ValueError, match="'k2_margin' = 1.0 must be > 1"):
        sb.super_twisting(2, k2_margin=1.0)
    with pytest.raises(ValueError, match="'k2_margin' = 0.5 must be > 1"):
        super_twisting_gains(1.0, k2_margin=0.5)
    with pytest.raises(ValueError, match="dimension n = 0"):
        sb.super_twisting(0)
    sta = sb.super_twisting(2, k1=1.0, k2=1.0)
    with pytest.raises(ValueError, match="'k2'"):
        _out(sta, [0, 0], [0, 0], {"k2": float("nan")})


def test_lyapunov_matrices_solve_the_lyapunov_equation():
    for k1, k2 in ((0.3, 5.0), (2.0, 1.0), (10.0, 0.2)):
        A = np.array([[-k1 / 2, 0.5], [-k2, 0.0]])
        P, Q = _lyapunov_matrices(k1, k2)
        np.testing.assert_allclose(A.T @ P + P @ A, -Q, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(P) > 0)
        assert np.all(np.linalg.eigvalsh(Q) > 0)


def _sta_on_an_integrator():
    """The unperturbed s-dynamics ``s' = u`` closed by the law."""
    sta = sb.super_twisting(1, k1=1.0, k2=1.0)
    plant = ct.ss(0, 1, 1, 0, inputs="u", outputs="s", states="x",
                  name="int")
    return ct.interconnect(
        [sta, plant], connections=[["sta.s[0]", "int.s"],
                                   ["int.u", "sta.u[0]"]],
        inplist=[], outlist=["int.s", "sta.w[0]"], outputs=["s", "w"],
        name="sta_integrator")


_LOOP = _sta_on_an_integrator()
H = 1e-3


@settings(max_examples=8, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(s0=st.floats(-3.0, 3.0), w0=st.floats(-3.0, 3.0),
       k1=st.floats(0.3, 5.0), k2=st.floats(0.3, 5.0))
def test_super_twisting_reaches_zero_within_the_lyapunov_bound(s0, w0, k1,
                                                               k2):
    bound = sta_reaching_time_bound(s0, w0, k1, k2)
    r = sb.simulate(_LOOP, math.ceil(bound + H), initial_state=[w0, s0],
                    params={"k1": k1, "k2": k2}, method="rk4", dt=H,
                    error_estimate=False)
    t, (s, w) = r.time, r.outputs
    # The discrete loop settles in a band: the relay moves w by k2 h per
    # step and s by w h, so |w| = O(c h) and |s| = O(c h^2), halving with h
    # (w) and quartering (s).  c is k2, and grows like k1^2 when k1^2 >> k2
    # (the root term's jitter): over 60 random draws of the ranges below
    # the band was at most 2.7 h (|w|) and 2.7 h^2 (|s|) at k1 = 5,
    # k2 = 0.3, where this bound is 12.5 h.
    c = max(k2, k1 * k1 / 4.0)
    s_tol, w_tol = 2.0 * c * H * H, 2.0 * c * H
    P, Q = _lyapunov_matrices(k1, k2)
    gamma = np.linalg.eigvalsh(Q)[0] / math.sqrt(np.linalg.eigvalsh(P)[-1])
    v_tol = math.sqrt(np.linalg.eigvalsh(P)[-1] * (s_tol + w_tol ** 2))
    root_v = np.sqrt(sta_lyapunov(s, w, k1, k2))
    # the proven decay V^(1/2)(t) <= V^(1/2)(0) - gamma t / 2, in the band
    assert np.all(root_v <= np.maximum(root_v[0] - gamma * t / 2, 0.0)
                  + v_tol)
    after = t >= bound
    assert after.any()
    assert np.all(np.abs(s[after]) <= s_tol)
    assert np.all(np.abs(w[after]) <= w_tol)


def test_both_engines_agree_on_the_super_twisting_block():
    x0, params = [0.4, -1.0], {"k1": 1.5, "k2": 2.0}
    a = sb.simulate(_LOOP, 2.0, initial_state=x0, params=params, method="rk4", dt=H,
                    engine="compiled", error_estimate=False)
    b = sb.simulate(_LOOP, 2.0, initial_state=x0, params=params, method="rk4", dt=H,
                    engine="python-control", error_estimate=False)
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-9, atol=1e-12)


def test_dynamic_loop_with_the_super_twisting_law():
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, law="super_twisting",
                           k1=30.0, k2=1000.0)
    labels = list(loop.output_labels)
    assert "w[0]" in labels and "u0" not in labels
    assert {"distance", "s[0]", "s[1]", "u[0]", "u[1]"} <= set(labels)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    r = sb.simulate(loop, 4.0, initial_state=x0, method="rk4", dt=2.5e-4)
    f = sb.metrics.summary(r, window=2.0, warn=False)
    assert all(np.isfinite(f[k]) for k in ("steady_state_max_distance",
                                           "s_rms", "control_energy"))
    assert f["steady_state_max_distance"] < 0.5


def test_dynamic_loop_names_a_bad_law_or_stray_gains():
    with pytest.raises(ValueError, match="'law' = 'twisting'"):
        sb.dynamic_loop(law="twisting")
    with pytest.raises(ValueError, match="'k1' = 3.0.*law='super_twisting'"):
        sb.dynamic_loop(k1=3.0, k2=4.0)
    with pytest.raises(ValueError, match="'k2' = None"):
        sb.dynamic_loop(law="super_twisting", k1=3.0)


def test_the_study_writes_its_table_figure_and_notes(tmp_path):
    result = reaching_laws(tmp_path, etas=(10.0,), phis=(0.1,),
                           lipschitz=(200.0,), horizon=3.0, window=1.0,
                           dt_start=2.5e-4)
    data = json.loads((tmp_path / "reaching_laws.json").read_text())
    assert data["study"] == "reaching-laws"
    assert [r["label"] for r in data["rows"]] == [
        "sign", "tanh eta=10.0", "sat phi=0.1", "STA L=200"]
    for row in data["rows"]:
        for key in ("steady_state_max_distance", "switch_rate",
                    "u_switch_rate", "s_rms", "control_energy"):
            assert key in row and f"{key}_error" in row
    sta = data["rows"][-1]
    assert (sta["k1"], sta["k2"]) == pytest.approx(
        super_twisting_gains(200.0, 1.5))
    assert data["step_halving"]["levels"][0]["dt"] == 2.5e-4
    assert data["wall_seconds"] > 0 and result["rows"] == data["rows"]
    assert (tmp_path / "reaching_laws.png").stat().st_size > 0
    md = (tmp_path / "reaching_laws.md").read_text()
    assert "| STA L=200 |" in md and "reaching_laws.png" in md


@pytest.mark.parametrize("kwargs, words", [
    ({"etas": (0.0,)}, "'etas' = \\[0.0\\] must hold numbers > 0"),
    ({"lipschitz": "a"}, "'lipschitz' = 'a' must be a sequence"),
    ({"window": 5.0, "horizon": 5.0}, "'window' = 5.0 must be shorter"),
    ({"dt_start": 3e-4}, "'dt_start' = 0.0003 and 'horizon'"),
    ({"dt_start": 1e-5}, "dt_min <= dt_start"),
    ({"step_rtol": -1.0}, "'step_rtol' = -1.0 must be a finite number"),
])
def test_the_study_names_bad_arguments(tmp_path, kwargs, words):
    with pytest.raises((ValueError, TypeError), match=words):
        reaching_laws(tmp_path, **kwargs)
