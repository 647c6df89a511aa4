"""Discrete-time diagrams in the fused kernel: the map x[k+1] = f(t_k, x_k,
u_k) at the sampling instants, as python-control's input_output_response
iterates it, so the two engines do the same arithmetic (compared to
rounding)."""

import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.blocks.rates import sampled_loop

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

EXACT = 1e-12


def _discrete_servo(h=0.1):
    plant = ct.ss(ct.c2d(ct.tf([1.0], [1.0, 1.0]), h), name="plant")
    gain = ct.ss([], [], [], [[2.0]], dt=h, name="gain")
    return ct.feedback(plant * gain, 1)


@pytest.mark.slow
def test_a_discrete_lti_loop_runs_compiled_and_equals_python_control():
    loop = _discrete_servo()
    T = np.arange(0.0, 5.0 + 1e-9, 0.1)
    U = np.sin(T)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sb.EngineFallbackWarning)
        ours = sb.simulate(loop, T, inputs=U, engine="compiled")
        auto = sb.simulate(loop, T, inputs=U)
    assert ours.solver["engine"] == "compiled"
    assert ours.solver["method"] == "discrete"
    assert ours.companion is None           # a map: no step error
    # engine='auto' takes python-control's forced_response: no compiling
    assert auto.solver["method"] == "exact" and auto.companion is None
    theirs = ct.input_output_response(loop, T, U)
    assert np.max(np.abs(ours.outputs - theirs.outputs)) <= EXACT
    assert np.max(np.abs(auto.outputs - theirs.outputs)) <= EXACT
    # its step response, against python-control's (linear) one
    step = sb.step_response(loop, 3.0)
    ref = ct.step_response(loop, np.arange(0.0, 3.0 + 1e-9, 0.1))
    np.testing.assert_allclose(np.squeeze(step.outputs),
                               np.squeeze(ref.outputs), atol=EXACT)
    # the closed loop's static gain 2 / (1 + 2)
    assert np.squeeze(sb.step_response(loop, 10.0).outputs)[-1] == \
        pytest.approx(2.0 / 3.0, rel=1e-6)


def test_a_discrete_nlsys_with_time_and_params_agrees():
    blk = ct.nlsys(lambda t, x, u, p: p["a"] * x + np.sin(t) * u,
                   lambda t, x, u, p: x + u, inputs=1, states=1, outputs=1,
                   dt=0.05, name="dnl", params={"a": 0.9})
    T = np.arange(0.0, 3.0 + 1e-9, 0.05)
    for params in ({}, {"a": -0.5}):
        a = sb.simulate(blk, T, initial_state=[0.3], inputs=np.cos(T), params=params,
                        engine="compiled")
        b = sb.simulate(blk, T, initial_state=[0.3], inputs=np.cos(T), params=params,
                        engine="python-control")
        assert np.max(np.abs(a.outputs - b.outputs)) <= EXACT


def test_the_projects_sampled_loop_runs_compiled():
    loop = sampled_loop(sb.dynamic_loop(mu=0.1, gamma_t=2.0), 1e-3)
    x0 = sb.initial_state(loop, xt=[1, 1])
    assert sb.choose_engine(loop) == "compiled"
    T = 1e-3 * np.arange(2001)
    ours = sb.simulate(loop, T, initial_state=x0)
    theirs = ct.input_output_response(loop, T, 0, x0)
    assert np.max(np.abs(ours.outputs - theirs.outputs)) <= 1e-10


def test_discrete_time_points_follow_python_controls_rules():
    loop = _discrete_servo()
    with pytest.raises(ValueError, match=r"spacing 0.05; it must be the "
                                         r"sampling period dt = 0.1"):
        sb.simulate(loop, [0.0, 0.05, 0.1])
    with pytest.raises(ValueError, match=r"whole number of sampling "
                                         r"periods dt = 0.1"):
        sb.simulate(loop, 0.25)
    with pytest.raises(ValueError, match=r"'method' = 'RK45' does not apply"):
        sb.simulate(loop, 1.0, method="RK45")
    with pytest.raises(ValueError, match=r"'dt' = 0.01 differs"):
        sb.simulate(loop, 1.0, dt=0.01)
    r = sb.simulate(loop, 1.0)
    np.testing.assert_allclose(r.time, np.arange(0.0, 1.0 + 1e-9, 0.1))
