"""Fixed-step OdeSolvers: convergence order on x' = -x, alone and through
``sb.simulate`` / ``ct.input_output_response``."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import smtrack_blocks as sb
from smtrack_blocks.framework import fixed_step_solvers

T_END = 2.0
# method, step, order
CASES = [("euler", 0.01, 1), ("heun", 0.02, 2), ("rk4", 0.1, 4)]


def _final_error(method_cls, h):
    sol = solve_ivp(lambda t, y: -y, (0.0, T_END), [1.0], method=method_cls,
                    first_step=h, t_eval=[T_END])
    return abs(sol.y[0, -1] - np.exp(-T_END))


@pytest.mark.parametrize("name,h,order", CASES)
def test_error_ratio_when_halving_the_step(name, h, order):
    cls = fixed_step_solvers.METHODS[name]
    assert cls.order == order
    e1, e2 = _final_error(cls, h), _final_error(cls, h / 2)
    ratio = e1 / e2
    # Global error C h^p (1 + O(h)): halving h divides it by ~2^p.
    assert 2 ** order * 0.9 < ratio < 2 ** order * 1.1, ratio


@pytest.mark.parametrize("name,h,order", CASES)
def test_order_through_simulate(name, h, order):
    # The same study through python-control: the OdeSolver really is the
    # integrator input_output_response uses.
    sys = ct.ss([[-1.0]], [[0.0]], [[1.0]], [[0.0]])
    errors = []
    for step in (h, h / 2):
        r = sb.simulate(sys, T_END, initial_state=[1.0], method=name, dt=step)
        np.testing.assert_allclose(r.time, np.arange(0, T_END + step / 2, step),
                                   atol=1e-12)
        errors.append(abs(r.states[0, -1] - np.exp(-T_END)))
    assert 2 ** order * 0.9 < errors[0] / errors[1] < 2 ** order * 1.1


def test_rk4_one_step_is_the_taylor_polynomial():
    # One RK4 step of x' = -x is exactly 1 - h + h^2/2 - h^3/6 + h^4/24.
    h = 0.3
    sol = solve_ivp(lambda t, y: -y, (0.0, h), [1.0],
                    method=fixed_step_solvers.FixedStepRK4, first_step=h, t_eval=[h])
    assert sol.y[0, -1] == pytest.approx(1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24,
                                         rel=1e-14)


def test_steps_on_the_grid_and_last_step_clipped():
    # t_bound not a multiple of h: grid t_k = k h, then one short step.
    sol = solve_ivp(lambda t, y: np.ones_like(y), (0.0, 0.25), [0.0],
                    method=fixed_step_solvers.FixedStepEuler, first_step=0.1)
    np.testing.assert_allclose(sol.t, [0.0, 0.1, 0.2, 0.25], atol=1e-15)
    np.testing.assert_allclose(sol.y[0], sol.t, atol=1e-15)


def test_dense_output_between_steps_is_linear():
    sol = solve_ivp(lambda t, y: 2 * t * np.ones_like(y), (0.0, 1.0), [0.0],
                    method=fixed_step_solvers.FixedStepRK4, first_step=0.5,
                    t_eval=[0.25, 0.5])
    # RK4 is exact for x = t^2 at the grid; between, linear interpolation.
    assert sol.y[0, 1] == pytest.approx(0.25, abs=1e-15)
    assert sol.y[0, 0] == pytest.approx(0.125, abs=1e-15)


@pytest.mark.parametrize("bad", [None, 0.0, -0.1, np.inf, np.nan])
def test_step_is_required(bad):
    with pytest.raises(ValueError, match="first_step"):
        solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0],
                  method=fixed_step_solvers.FixedStepRK4, first_step=bad)
