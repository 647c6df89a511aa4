"""Step responses against analytic solutions, with RK4 error bounds.

Error bounds used (classical RK4, fixed step h, N steps):

* Linear mode y' = lambda y: one step multiplies by the degree-4 Taylor
  polynomial R(h lambda) of exp, so |R - e^{h lambda}| <= |h lambda|^5 / 120
  (lambda < 0) and after N steps |R^N - e^{N h lambda}| <= N |h lambda|^5 / 120.
* Forcing f(t) in x'' = f(t): RK4 is Simpson's rule for v (local error
  h^5 max|f''''| / 2880) and a quadrature exact to degree 2 for x (local error
  h^5 max|f'''| / 720); summed over N = T / h steps.
* Polynomial solutions of degree <= 4 are integrated exactly (rounding only).
"""

import math

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.framework.fixed_step_solvers import FixedStepRK4

ROUND = 1e-12


def rk4_response(sys, T, U, x0, params=None, h=None):
    h = T[1] - T[0] if h is None else h
    return ct.input_output_response(
        sys, T, U, x0, params=params, return_states=True,
        solve_ivp_method=FixedStepRK4, solve_ivp_kwargs={"first_step": h})


def lin_mode_bound(N, h, rate):
    """Bound on |R(-h rate)^N - exp(-N h rate)| for classical RK4."""
    return N * (h * rate) ** 5 / 120.0


# ------------------------------------------------------------------ filter


@pytest.mark.parametrize("mu,beta", [(0.5, 2.0), (0.1, 2.0), (0.25, -1.5)])
def test_linear_filter_step_matches_exponential_and_ct_step_response(mu, beta):
    h, horizon = 0.01, 5 * mu
    T = np.arange(0.0, horizon + h / 2, h)
    N = T.size - 1
    filt = sb.lowpass_filter(2, mu=mu, switch=None)
    r = rk4_response(filt, T, np.full((2, T.size), beta), [0.0, 0.0])
    exact = beta * (1.0 - np.exp(-T / mu))
    tol = abs(beta) * lin_mode_bound(N, h, 1.0 / mu) + ROUND
    np.testing.assert_allclose(r.outputs[0], exact, rtol=0, atol=tol)
    np.testing.assert_allclose(r.outputs[1], exact, rtol=0, atol=tol)
    # The same lag as a python-control transfer function 1 / (mu s + 1);
    # ct.step_response is exact for a step (matrix exponential).
    ref = ct.step_response(ct.tf(1, [mu, 1]), T)
    np.testing.assert_allclose(r.outputs[0], beta * ref.outputs, rtol=0,
                               atol=tol + ROUND)
    # RK4 is not exact here: the test would see a wrong time constant.
    assert np.max(np.abs(r.outputs[0] - beta * (1 - np.exp(-T / (1.01 * mu))))) > 100 * tol


def test_filter_with_internal_sign_switching():
    mu, beta, h = 0.5, 2.0, 0.01
    T = np.arange(0.0, 2.5 + h / 2, h)
    filt = sb.lowpass_filter(3, mu=mu, beta=beta, switch="sign")
    g = np.array([0.3, -40.0, 0.0])         # sign(0) = 0 on the last axis
    r = rk4_response(filt, T, np.tile(g[:, None], (1, T.size)), np.zeros(3))
    tol = beta * lin_mode_bound(T.size - 1, h, 1 / mu) + ROUND
    lag = 1.0 - np.exp(-T / mu)
    np.testing.assert_allclose(r.outputs[0], beta * lag, atol=tol, rtol=0)
    np.testing.assert_allclose(r.outputs[1], -beta * lag, atol=tol, rtol=0)
    np.testing.assert_array_equal(r.outputs[2], 0.0)
    ref = ct.step_response(ct.tf(1, [mu, 1]), T).outputs
    np.testing.assert_allclose(r.outputs[0], beta * ref, atol=tol + ROUND, rtol=0)


def test_filter_step_with_mu_and_beta_overrides_through_params():
    h = 0.01
    T = np.arange(0.0, 1.0 + h / 2, h)
    filt = sb.lowpass_filter(2, mu=0.5, beta=2.0)
    g = np.ones((2, T.size))
    r = rk4_response(filt, T, g, [0, 0], params={"mu": 0.2, "beta": 3.0})
    tol = 3.0 * lin_mode_bound(T.size - 1, h, 1 / 0.2) + ROUND
    np.testing.assert_allclose(r.outputs[0], 3.0 * (1 - np.exp(-T / 0.2)),
                               atol=tol, rtol=0)
    # The same through sb.simulate (RK4, on each engine).
    for engine in ("python-control", "compiled"):
        r2 = sb.simulate(filt, 1.0, initial_state=[0, 0], params={"mu": 0.2, "beta": 3.0},
                         dt=h, inputs=g, method="rk4", engine=engine)
        np.testing.assert_allclose(r2.outputs, r.outputs, atol=ROUND, rtol=0)
    # And the defaults come back when no params are given.
    r3 = sb.simulate(filt, 1.0, initial_state=[0, 0], dt=h, inputs=g, method="rk4")
    np.testing.assert_allclose(r3.outputs[0], 2.0 * (1 - np.exp(-T / 0.5)),
                               atol=2.0 * lin_mode_bound(T.size - 1, h, 2) + ROUND)


def test_filter_fed_by_the_switching_block_equals_internal_switching():
    # The filter's switching input can come from the switching block.
    mu, beta, h = 0.3, 2.0, 0.01
    T = np.arange(0.0, 1.0 + h / 2, h)
    sw = sb.switching_block(2, kind="sign", gain=beta, input="grad",
                            output="w", param_names={"gain": "beta"})
    lin = sb.lowpass_filter(2, mu=mu, switch=None)
    chain = ct.interconnect([sw, lin], connections=[["filter.w", "switch.w"]],
                            inplist=["switch.grad"], outlist=["filter.z"],
                            inputs=sb.contract.vector_labels("grad", 2),
                            outputs=sb.contract.vector_labels("z", 2))
    g = np.vstack([np.full(T.size, -0.5), np.zeros(T.size)])
    r_chain = rk4_response(chain, T, g, [0, 0], params={"beta": 1.5})
    r_int = rk4_response(sb.lowpass_filter(2, mu=mu, beta=1.5), T, g, [0, 0])
    np.testing.assert_allclose(r_chain.outputs, r_int.outputs, atol=ROUND, rtol=0)
    np.testing.assert_allclose(r_chain.outputs[0], -1.5 * (1 - np.exp(-T / mu)),
                               atol=1.5 * lin_mode_bound(T.size - 1, h, 1 / mu) + ROUND)


# ------------------------------------------------------------------- plant


@pytest.mark.parametrize("mass", [1.0, 2.5, [0.5, 1.5]])
def test_plant_double_integrator_with_mass(mass):
    h = 0.01
    T = np.arange(0.0, 2.0 + h / 2, h)
    plant = sb.point_mass_plant(2, mass=1.0, disturbance_amplitude=0.0)
    F = np.array([1.0, -2.0])
    x0 = np.array([0.5, -1.0, 0.2, 0.3])
    r = rk4_response(plant, T, np.tile(F[:, None], (1, T.size)), x0,
                     params={"mass": mass})
    M = np.broadcast_to(np.asarray(mass, float), (2,))[:, None]
    xp = x0[:2, None] + x0[2:, None] * T + F[:, None] * T ** 2 / (2 * M)
    vp = x0[2:, None] + F[:, None] * T / M
    # Quadratic in t: RK4 is exact up to rounding.
    np.testing.assert_allclose(r.outputs[:2], xp, atol=1e-11, rtol=0)
    np.testing.assert_allclose(r.outputs[2:], vp, atol=1e-11, rtol=0)


def test_plant_with_damping():
    h, horizon = 0.02, 2.0
    T = np.arange(0.0, horizon + h / 2, h)
    M, c, F, v0, x0 = 0.5, 2.0, 3.0, -1.0, 0.4
    plant = sb.point_mass_plant(1, mass=M, damping=c, disturbance_amplitude=0.0)
    r = sb.simulate(plant, horizon, initial_state=[x0, v0], dt=h, inputs=np.full(T.size, F))
    vinf = F / c
    decay = np.exp(-c * T / M)
    v = vinf + (v0 - vinf) * decay
    x = x0 + vinf * T + (v0 - vinf) * (M / c) * (1 - decay)
    # One decaying mode lambda = -c/M of amplitude (v0 - F/c) in v and
    # (v0 - F/c) M / c in x; the rest is linear in t (exact).
    tol_v = abs(v0 - vinf) * lin_mode_bound(T.size - 1, h, c / M) + ROUND
    tol_x = tol_v * M / c + ROUND
    np.testing.assert_allclose(r.outputs[1], v, atol=tol_v, rtol=0)
    np.testing.assert_allclose(r.outputs[0], x, atol=tol_x, rtol=0)
    # Sanity of the bound: the error is resolved (not exact), so a damping
    # 1 % off would be seen.
    wrong = vinf * 1.0 + (v0 - vinf) * np.exp(-1.01 * c * T / M)
    assert np.max(np.abs(r.outputs[1] - wrong)) > 100 * tol_v


def test_plant_with_sinusoidal_disturbance():
    h, horizon = 0.05, 2.0
    T = np.arange(0.0, horizon + h / 2, h)
    M, F, a, w, phi = 0.5, 1.0, 1.0, 2.0, 0.3
    x0, v0 = 0.1, -0.2
    plant = sb.point_mass_plant(1, mass=1.0, disturbance_amplitude=0.0)
    params = {"mass": M, "disturbance_amplitude": a,
              "disturbance_frequency": w, "disturbance_phase": phi}
    r = rk4_response(plant, T, np.full(T.size, F), [x0, v0], params=params)
    # M x'' = F - a sin(w t + phi)
    k = a / (M * w)
    v = v0 + F * T / M + k * (np.cos(w * T + phi) - math.cos(phi))
    x = (x0 + v0 * T + F * T ** 2 / (2 * M)
         + k * ((np.sin(w * T + phi) - math.sin(phi)) / w - T * math.cos(phi)))
    f3, f4 = a * w ** 3 / M, a * w ** 4 / M     # max |f'''|, |f''''|
    tol_v = horizon * h ** 4 * f4 / 2880 + ROUND
    tol_x = horizon * h ** 4 * f3 / 720 + horizon * tol_v + ROUND
    np.testing.assert_allclose(r.outputs[1], v, atol=tol_v, rtol=0)
    np.testing.assert_allclose(r.outputs[0], x, atol=tol_x, rtol=0)
    # The paper's default disturbance is sin(0.2 t) with amplitude 1.
    r0 = rk4_response(sb.point_mass_plant(1), T, np.zeros(T.size), [0.0, 0.0])
    v_paper = (np.cos(0.2 * T) - 1.0) / 0.2
    np.testing.assert_allclose(r0.outputs[1], v_paper, atol=1e-9, rtol=0)
