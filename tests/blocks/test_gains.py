"""The paper's bounds and gain formulas: (12), (13), (15), u0, t_max, (16)."""

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.blocks import gains

pos = st.floats(1e-3, 1e3, allow_nan=False, allow_infinity=False)
nonneg = st.floats(0.0, 1e3, allow_nan=False, allow_infinity=False)


def test_jbar_s_paper_values():
    # Section 4: "J_s = 8 (found by evaluating equation (15))" for mu = 0.5,
    # "J_s = 40 from (15)" for mu = 0.1, with beta = 2.
    assert gains.jbar_s(2.0, 0.5) == pytest.approx(8.0)
    assert gains.jbar_s(2.0, 0.1) == pytest.approx(40.0)


def test_jbar_s_bounds_zdot_for_every_bounded_filter_state(rng):
    # (15): ||z'|| = ||(-z + beta sign(g))/mu|| <= 2 beta / mu when
    # ||z|| <= beta (per component |z_i| <= beta, the filter's invariant set).
    beta, mu = 2.0, 0.1
    for _ in range(200):
        z = rng.uniform(-beta, beta, 2)
        g = rng.normal(size=2)
        zdot = (-z + beta * np.sign(g)) / mu
        assert np.max(np.abs(zdot)) <= gains.jbar_s(beta, mu) + 1e-12


def test_jbar_s_is_a_per_component_bound_not_a_euclidean_one():
    # (15) says ||z'|| <= 2 beta / mu "since ||z|| <= beta".  The filter keeps
    # |z_i| <= beta per component, so (15) holds in the max-norm; in the
    # 2-norm it fails for n >= 2: z = -beta [1, 1], sign(g) = [1, 1] gives
    # ||z'||_2 = 2 sqrt(2) beta / mu.  The elementwise law only needs the
    # per-component bound, which is why the gain u0 built on it still works.
    beta, mu = 2.0, 0.5
    zdot = (-(-beta * np.ones(2)) + beta * np.sign(np.ones(2))) / mu
    assert np.max(np.abs(zdot)) == pytest.approx(gains.jbar_s(beta, mu))
    assert np.linalg.norm(zdot) == pytest.approx(
        math.sqrt(2) * gains.jbar_s(beta, mu))


def test_jbar_velocity_12():
    # (12): alpha ||x_p'|| + alpha gamma_t
    assert gains.jbar_velocity(0.01, 3.0, 2.0) == pytest.approx(0.05)
    assert gains.jbar_velocity(10.0, 0.0, 2.0) == pytest.approx(20.0)


def test_jbar_distance_13():
    # (13): alpha^2 ||x_p - x_t|| + alpha (||s|| + beta + gamma_t)
    assert gains.jbar_distance(0.01, 2.0, 2.0, 1.5, 0.5) == pytest.approx(
        1e-4 * 1.5 + 0.01 * 4.5)
    assert gains.jbar_distance(10.0, 2.0, 2.0, 0.0, 0.0) == pytest.approx(40.0)


@given(alpha=pos, beta=pos, gamma=nonneg, dist=nonneg, s=nonneg)
def test_13_is_12_with_the_appendix_speed_bound(alpha, beta, gamma, dist, s):
    # Appendix: ||x_p'|| <= ||s|| + alpha ||grad J|| + beta turns (12) into (13).
    speed = s + alpha * dist + beta
    assert gains.jbar_distance(alpha, beta, gamma, dist, s) == pytest.approx(
        gains.jbar_velocity(alpha, speed, gamma), rel=1e-12)


def test_switching_gain_conservative_and_paper_rules():
    # Paper's set-up: M in [0.5, 1.5], fbar = 1, eps = 1, J_s = 8, J = 0.05.
    kw = dict(mass_min=0.5, mass_max=1.5, fbar=1.0, jbar=0.05,
              jbar_s_value=8.0, eps=1.0)
    conservative = gains.switching_gain(**kw)
    paper = gains.switching_gain(**kw, rule=gains.PAPER)
    assert conservative == pytest.approx(1.5 * (1.0 / 0.5 + 0.05 + 8 + 1))
    assert paper == pytest.approx(1.5 * (1.0 / 1.5 + 0.05 + 8 + 1))
    # The default is the conservative rule.
    assert gains.switching_gain(**kw, rule=gains.CONSERVATIVE) == conservative
    # They differ by exactly M^ fbar (1/M_ - 1/M^).
    assert conservative - paper == pytest.approx(1.5 * (2.0 - 1.0 / 1.5))


@given(mlo=st.floats(0.05, 5), span=st.floats(0, 5), fbar=nonneg, jbar=nonneg,
       js=nonneg, eps=pos)
def test_conservative_gain_dominates_paper_gain(mlo, span, fbar, jbar, js, eps):
    mhi = mlo + span
    c = gains.switching_gain(mlo, mhi, fbar, jbar, js, eps, gains.CONSERVATIVE)
    p = gains.switching_gain(mlo, mhi, fbar, jbar, js, eps, gains.PAPER)
    assert c >= p - 1e-9 * max(1.0, abs(p))
    if span == 0:
        assert c == pytest.approx(p)


@settings(max_examples=200)
@given(mlo=st.floats(0.05, 5), span=st.floats(0, 5), frac=st.floats(0, 1),
       fbar=st.floats(0, 10), jbar=st.floats(0, 10), js=st.floats(0, 50),
       eps=st.floats(0.01, 10), rule=st.sampled_from([gains.CONSERVATIVE,
                                                       gains.PAPER]))
def test_gain_gives_reaching_margin_eps_for_every_mass_in_bounds(
        mlo, span, frac, fbar, jbar, js, eps, rule):
    # Per component of s (the law switches elementwise), with the true scalar
    # mass M in [M_, M^]:  s_i s_i' <= -|s_i| [(u0 - fbar)/M - J - J_s].
    # The margin (u0 - fbar)/M - J - J_s must be >= eps.  Note: for a scalar
    # or diagonal mass this holds for the paper's rule too (u0 and the
    # disturbance are divided by the same M); the conservative rule is what
    # a coupled (non-diagonal) inertia needs.
    mhi = mlo + span
    mass = mlo + frac * span
    u0 = gains.switching_gain(mlo, mhi, fbar, jbar, js, eps, rule)
    margin = (u0 - fbar) / mass - jbar - js
    assert margin >= eps * (1 - 1e-9) - 1e-9


def test_reaching_time_bound():
    # t_max = 2 ||s(0)|| / eps
    assert gains.reaching_time_bound([3.0, 4.0], 2.0) == pytest.approx(5.0)
    assert gains.reaching_time_bound([0.0, 0.0, 0.0], 1.0) == 0.0
    assert gains.reaching_time_bound(-1.5, 1.0) == pytest.approx(3.0)


def test_tracking_bound_16_paper_values():
    # Section 4: bound (16) "we obtain 400" (alpha = 0.01) and "at most 0.4"
    # for alpha = 10, with beta = gamma_t = 2.
    assert gains.tracking_bound(0.01, 2.0, 2.0) == pytest.approx(400.0)
    assert gains.tracking_bound(10.0, 2.0, 2.0) == pytest.approx(0.4)


def test_alpha_for_accuracy():
    assert gains.alpha_for_accuracy(2.0, 0.4) == pytest.approx(10.0)
    assert gains.alpha_for_accuracy(2.0, 400.0) == pytest.approx(0.01)
    with pytest.raises(ValueError, match=r"'delta' = 0.*> 0"):
        gains.alpha_for_accuracy(2.0, 0.0)
    with pytest.raises(ValueError, match=r"'delta' = -1.*> 0"):
        gains.alpha_for_accuracy(2.0, -1.0)


@given(beta=pos, delta=pos)
def test_alpha_for_accuracy_meets_bound_16(beta, delta):
    # alpha = 2 beta / delta makes (16) equal delta when gamma_t = beta, and
    # at most delta for any gamma_t <= beta.
    alpha = gains.alpha_for_accuracy(beta, delta)
    assert gains.tracking_bound(alpha, beta, beta) == pytest.approx(delta)
    assert gains.tracking_bound(alpha, beta, 0.5 * beta) <= delta * (1 + 1e-12)


def test_scenarios_quote_what_the_formulas_give():
    for key in ("fig3", "fig5"):
        sc = sb.scenarios.get(key)
        opt = sc.options
        assert gains.jbar_s(opt["beta"], opt["mu"]) == pytest.approx(
            sc.paper["jbar_s"])
    for key in ("fig3", "alpha10"):
        sc = sb.scenarios.get(key)
        opt = sc.options
        assert gains.tracking_bound(opt["alpha"], opt["beta"],
                                    opt["gamma_t"]) == pytest.approx(
            sc.paper["tracking_bound"])
    assert math.isclose(sb.scenarios.get("fig5").paper["jbar_s"]
                        / sb.scenarios.get("fig3").paper["jbar_s"], 5.0)


@pytest.mark.parametrize("call, message", [
    (lambda: gains.jbar_s(2.0, 0.0), "'mu' = 0.0 must be finite and > 0"),
    (lambda: gains.jbar_s(-2.0, 0.5), "'beta' = -2.0 must be finite and >= 0"),
    (lambda: gains.tracking_bound(0.0, 2.0, 2.0),
     "'alpha' = 0.0 must be finite and > 0"),
    (lambda: gains.tracking_bound(0.01, -1.0, 2.0),
     "'beta' = -1.0 must be finite and >= 0"),
    (lambda: gains.jbar_distance(0.01, 2.0, 2.0, float("nan"), 0.0),
     "'distance' = nan must be finite and >= 0"),
    (lambda: gains.jbar_velocity(-0.01, 1.0, 2.0),
     "'alpha' = -0.01 must be finite and > 0"),
    (lambda: gains.alpha_for_accuracy(2.0, float("inf")),
     "'delta' = inf must be finite and > 0"),
    (lambda: gains.alpha_for_accuracy(-2.0, 0.1),
     "'beta' = -2.0 must be finite and > 0"),
    (lambda: gains.reaching_time_bound([1.0, 0.0], 0.0),
     "'eps' = 0.0 must be finite and > 0"),
    (lambda: gains.switching_gain(0.5, 1.5, 1.0, 1.0, 8.0, -1.0),
     "'eps' = -1.0 must be finite and > 0"),
])
def test_bad_gain_arguments_are_named_not_divided_by(call, message):
    # they used to return negative bounds or raise ZeroDivisionError
    with pytest.raises(ValueError, match=re.escape(message)):
        call()


def test_the_formulas_the_kernels_call_are_the_checked_ones_unchecked():
    assert gains.jbar_s_formula(2.0, 0.5) == gains.jbar_s(2.0, 0.5)
    assert gains.jbar_distance_formula(0.01, 2.0, 2.0, 1.0, 0.5) == \
        gains.jbar_distance(0.01, 2.0, 2.0, 1.0, 0.5)
    assert gains.jbar_velocity_formula(0.01, 1.0, 2.0) == \
        gains.jbar_velocity(0.01, 1.0, 2.0)
