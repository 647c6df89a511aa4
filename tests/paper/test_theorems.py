"""The paper's theorems as property tests.

Pointwise (from the block functions): J' = grad J . (x_p' - x_t') along laws
(7) and (8) for random positions and target velocities.  Along runs of the
dynamic loop: reaching of s_new = 0 within t_max = 2 ||s(0)|| / eps, and the
ultimate bound (16) on the distance.

Norms.  The paper uses one symbol for all norms ("from the equivalence of
norms the same inequalities will hold").  What the tests establish:

* (7): J' = -alpha ||g||_2^2 - beta ||g||_1 - g . x_t' exactly, and
  J' <= -alpha ||g||_2^2.  The square is the Euclidean one (it is g^T g);
  with the 1-norm squared the inequality is false (counterexample below).
* (8) with beta = alpha + gamma_t: J' <= -alpha ||g||_1, the largest p-norm,
  so J' <= -alpha ||g|| holds in every p-norm.
* Both hold even when the speed bound is only per component,
  |x_t,i'| <= gamma_t (the weakest p-norm bound), which is what is sampled.
* On s_new = 0 (x_p' = -alpha g - z) the decrease condition behind (16),
  J' <= -alpha ||g|| (||g|| - (beta + gamma_t)/alpha), needs ||z||_2 <= beta;
  the filter only keeps |z_i| <= beta, so pointwise it holds with
  (sqrt(n) beta + gamma_t)/alpha in the 2-norm and fails with the paper's
  constant (counterexample below).  The simulated distance stays far inside
  (16) anyway.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.blocks import gains
from smtrack_blocks import metrics

coord = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)


def vec(n, elements=coord):
    return st.lists(elements, min_size=n, max_size=n).map(np.array)


@st.composite
def pursuit_case(draw):
    n = draw(st.integers(1, 3))
    xp, xt = draw(vec(n)), draw(vec(n))
    alpha = draw(st.floats(1e-3, 10.0))
    gamma = draw(st.floats(0.01, 5.0))        # gamma_t > 0 (Assumption 1)
    # Target velocity: per component within gamma_t (the box contains the
    # Euclidean ball); the worst case of the ball, -gamma_t g / ||g||_2 (the
    # target runs straight away); or the worst case of the box,
    # -gamma_t sign(g).
    kind = draw(st.sampled_from(["box", "worst", "box-corner"]))
    box = draw(vec(n, unit)) * gamma
    return n, xp, xt, alpha, gamma, kind, box


def gradient(n, xp, xt):
    pot = sb.potential_gradient(n)
    return np.asarray(pot.output(0.0, [], np.concatenate([xp, xt])))[:n]


def target_velocity(kind, box, g, gamma):
    if kind == "worst":
        # scaled first: the square of a tiny g (1e-155) loses precision,
        # and g / ||g|| would exceed 1 by thousands of ulps
        scale = np.max(np.abs(g), initial=0.0)
        if scale == 0:
            return np.zeros_like(g)
        unit_g = g / scale
        return -gamma * unit_g / np.linalg.norm(unit_g)
    if kind == "box-corner":
        return -gamma * np.sign(g)
    return box


def law_velocity(n, law, alpha, beta, g):
    blk = sb.kinematic_law(n, law=law)
    return np.asarray(blk.output(0.0, [], g,
                                 params={"alpha": alpha, "beta": beta}))


def tol(*terms):
    return 1e-9 * (1.0 + sum(abs(t) for t in terms))


@settings(max_examples=300)
@given(case=pursuit_case(), extra=st.floats(0.0, 3.0))
def test_law_7_decreases_J_at_least_alpha_grad_squared(case, extra):
    n, xp, xt, alpha, gamma, kind, box = case
    beta = gamma + extra                       # beta >= gamma_t
    g = gradient(n, xp, xt)
    vt = target_velocity(kind, box, g, gamma)
    assert np.max(np.abs(vt), initial=0.0) <= gamma * (1 + 1e-12)
    vp = law_velocity(n, 7, alpha, beta, g)
    jdot = g @ (vp - vt)                       # (5)
    g2, g1 = g @ g, np.sum(np.abs(g))
    # The paper's expression for J' along (7), with the explicit 1-norm.
    assert jdot == pytest.approx(-alpha * g2 - beta * g1 - g @ vt,
                                 abs=tol(alpha * g2, beta * g1))
    assert jdot <= -alpha * g2 + tol(alpha * g2, beta * g1)


def test_law_7_bound_is_false_with_the_one_norm_squared():
    # g = [3, 3], alpha = 1, beta = gamma_t = 2, x_t' = -gamma_t g/||g||_2:
    # J' = -18 - 12 + 2*sqrt(18) = -21.5 > -alpha ||g||_1^2 = -36.
    n, alpha, beta = 2, 1.0, 2.0
    g = gradient(n, np.array([3.0, 3.0]), np.zeros(2))
    vt = -beta * g / np.linalg.norm(g)
    jdot = g @ (law_velocity(n, 7, alpha, beta, g) - vt)
    assert jdot <= -alpha * (g @ g)                  # Euclidean: holds
    assert jdot > -alpha * np.sum(np.abs(g)) ** 2    # 1-norm squared: fails


@settings(max_examples=300)
@given(case=pursuit_case())
def test_law_8_decreases_J_at_least_alpha_grad_norm(case):
    n, xp, xt, alpha, gamma, kind, box = case
    beta = alpha + gamma                       # the paper's choice for (8)
    g = gradient(n, xp, xt)
    vt = target_velocity(kind, box, g, gamma)
    vp = law_velocity(n, 8, alpha, beta, g)
    jdot = g @ (vp - vt)
    g1 = np.sum(np.abs(g))
    slack = tol(beta * g1)
    assert jdot <= -alpha * g1 + slack                        # 1-norm
    assert jdot <= -alpha * np.linalg.norm(g) + slack         # 2-norm
    assert jdot <= -alpha * np.max(np.abs(g), initial=0) + slack  # max-norm


@settings(max_examples=100, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 3), seed=st.integers(0, 2**16), t=st.floats(0, 500),
       speed=st.floats(0.1, 5.0), law=st.sampled_from([7, 8]),
       xp=vec(3), xt=vec(3), alpha=st.floats(1e-3, 10.0))
def test_laws_against_the_random_target_block(n, seed, t, speed, law, xp, xt,
                                              alpha):
    # The seeded random target's velocity at a random time, gamma_t its bound.
    tgt = sb.random_target(n, speed=speed, seed=seed)
    gamma = tgt.speed_bound
    vt = np.asarray(tgt.output(t, xt[:n], []))[n:]
    assert np.linalg.norm(vt) <= gamma * (1 + 1e-12)
    g = gradient(n, xp[:n], xt[:n])
    beta = gamma if law == 7 else alpha + gamma
    jdot = g @ (law_velocity(n, law, alpha, beta, g) - vt)
    bound = -alpha * (g @ g) if law == 7 else -alpha * np.linalg.norm(g)
    assert jdot <= bound + tol(alpha * (g @ g), beta * np.sum(np.abs(g)))


@settings(max_examples=300)
@given(n=st.integers(1, 3), xp=vec(3), xt=vec(3), alpha=st.floats(1e-2, 10.0),
       gamma=st.floats(0.0, 5.0), beta=st.floats(0.1, 5.0), zbox=vec(3, unit),
       vbox=vec(3, unit))
def test_on_s_new_zero_J_decreases_outside_the_filtered_bound(
        n, xp, xt, alpha, gamma, beta, zbox, vbox):
    # On s_new = 0: x_p' = -alpha g - z with the filter state |z_i| <= beta.
    # Target velocity: Euclidean norm <= gamma_t.
    g = gradient(n, xp[:n], xt[:n])
    z = beta * zbox[:n]
    vt = vbox[:n]
    if np.linalg.norm(vt) > 1:
        vt = vt / np.linalg.norm(vt)
    vt = gamma * vt
    jdot = g @ (-alpha * g - z - vt)
    gn = np.linalg.norm(g)
    radius = (math.sqrt(n) * beta + gamma) / alpha
    assert jdot <= -alpha * gn * (gn - radius) + tol(alpha * gn * gn, beta * gn)


def test_on_s_new_zero_paper_radius_needs_euclidean_z():
    # n = 2, z = -beta [1, 1] (a reachable filter state), g along [1, 1],
    # the target running straight away at gamma_t:
    # J' > 0 at a distance between (beta + gamma_t)/alpha and
    # (sqrt(2) beta + gamma_t)/alpha.
    alpha, beta, gamma = 1.0, 2.0, 2.0
    d = 0.5 * ((beta + gamma) / alpha + (math.sqrt(2) * beta + gamma) / alpha)
    g = gradient(2, d * np.ones(2) / math.sqrt(2), np.zeros(2))
    z = -beta * np.ones(2)
    vt = -gamma * g / np.linalg.norm(g)
    jdot = g @ (-alpha * g - z - vt)
    assert np.linalg.norm(g) > gains.tracking_bound(alpha, beta, gamma)
    assert jdot > 0


# ------------------------------------------------------- dynamic-loop runs

REACH_DT = 1e-3


@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(v0=vec(2, st.floats(-0.8, 0.8)), mass=st.floats(0.5, 1.5),
       phase=st.floats(0.0, 2 * math.pi))
def test_reaching_s_new_zero_within_t_max(v0, mass, phase):
    """Sign switching in the law; true mass and disturbance phase unknown to
    the controller (bounds M in [0.5, 1.5], fbar = 1, eps = 1, J by (13))."""
    assume(np.linalg.norm(v0) >= 0.4)
    eps, h = 1.0, REACH_DT
    loop = sb.dynamic_loop(switch="sign", u0="13", mu=0.5, eps=eps,
                           gamma_t=2.0)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0], xp=[0.0, 0.0], vp=v0)
    s0 = v0 + 0.01 * (np.zeros(2) - np.ones(2))       # v + alpha grad + z(0)
    t_max = gains.reaching_time_bound(s0, eps)
    # Per component, s_i s_i' <= -eps |s_i|, so s_i reaches 0 by |s_i(0)|/eps
    # (<= t_max); simulate a little past that, never past t_max.
    t_comp = np.max(np.abs(s0)) / eps
    horizon = h * math.ceil(min(t_max, t_comp + 0.25) / h)
    r = sb.simulate(loop, horizon, initial_state=x0, dt=h, params={
        "mass": mass, "disturbance_phase": phase})
    t = r.time
    s = metrics.signal(r, "s")
    np.testing.assert_allclose(s[:, 0], s0, atol=1e-12)
    # First time each component reaches (or crosses) zero.
    first = []
    for comp in s:
        hit = np.flatnonzero(np.sign(comp) != np.sign(comp[0]))
        assert hit.size, "a component of s_new never reached 0"
        first.append(t[hit[0]])
    t_reach = max(first)
    assert t_reach <= t_max + h
    assert t_reach <= t_comp + h
    # Before that, the comparison principle itself: s^T s' <= -eps ||s||
    # gives d||s||/dt <= -eps, so ||s(t)|| <= ||s(0)|| - eps t.
    norm = np.linalg.norm(s, axis=0)
    before = t <= t_reach
    assert np.all(norm[before] <= np.linalg.norm(s0) - eps * t[before] + 1e-9)
    # Sliding mode afterwards: s stays in the band one step of s' wide,
    # |s_i'| <= (u0 + fbar)/M + J + J_s, with u0 the law's own gain.
    u0 = metrics.signal(r, "u0")[0]
    jbar = gains.jbar_distance(0.01, 2.0, 2.0, np.max(metrics.signal(r, "distance")),
                               np.max(np.linalg.norm(s, axis=0)))
    rate = (u0.max() + 1.0) / mass + jbar + gains.jbar_s(2.0, 0.5)
    after = t > t_reach
    assert np.max(np.abs(s[:, after])) <= 2 * h * rate


@settings(max_examples=3, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 1000), start=vec(2, st.floats(-2.0, 2.0)),
       mass=st.floats(0.5, 1.5), mu=st.sampled_from([0.1, 0.5]))
def test_steady_state_distance_within_bound_16(seed, start, mass, mu):
    """alpha = 10, beta = gamma_t = 2: bound (16) = 0.4, reached in ~0.5 s."""
    assume(np.linalg.norm(start) >= 1.0)      # start well outside the bound
    alpha, beta, gamma, h = 10.0, 2.0, 2.0, 2e-3
    target = sb.random_target(2, speed=gamma, seed=seed)
    loop = sb.dynamic_loop(alpha=alpha, beta=beta, mu=mu, gamma_t=gamma,
                           target=target)
    x0 = sb.initial_state(loop, xt=start, xp=[0.0, 0.0])
    r = sb.simulate(loop, 1.5, initial_state=x0, dt=h, params={"mass": mass})
    d = metrics.signal(r, "distance")[0]
    bound = gains.tracking_bound(alpha, beta, gamma)
    assert d[0] > bound
    ss_max, _ = metrics.steady_state(r.time, d, window=0.5)
    assert ss_max <= bound
    # Captured in the bound's ball and kept there.
    assert metrics.capture_time(r.time, d, bound) <= 1.0
