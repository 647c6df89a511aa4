"""Loop builders and blocks inside a user's ct.interconnect; parameter
overrides through sb.simulate; python-control evaluation order."""

import math

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks import metrics
from smtrack_blocks.framework.fixed_step_solvers import FixedStepRK4


def labels(base, n):
    """``['base[0]', ..., 'base[n-1]']``."""
    return [f"{base}[{i}]" for i in range(n)]


@pytest.mark.parametrize("n", [1, 2, 3])
def test_loop_signal_names(n):
    target = (sb.constant_velocity_target(np.full(n, 0.3)) if n == 1
              else sb.paper_target(n))
    kin = sb.kinematic_loop(n, target=target)
    assert list(kin.output_labels) == (labels("xp", n) + labels("xt", n)
                                       + ["distance"] + labels("grad", n) + ["J"]
                                       + labels("s", n) + labels("u", n))
    assert kin.ninputs == 0
    assert kin.nstates == 2 * n
    dyn = sb.dynamic_loop(n, target=target, gamma_t=2.0)
    assert list(dyn.output_labels) == (
        labels("xp", n) + labels("xt", n) + ["distance"] + labels("grad", n)
        + ["J"] + labels("s", n) + labels("u", n) + labels("z", n)
        + labels("vp", n) + labels("s_ideal", n) + ["u0"])
    assert dyn.nstates == 4 * n
    x0 = sb.initial_state(dyn, xt=np.ones(n), vp=np.full(n, 0.5))
    assert x0.sum() == pytest.approx(1.5 * n)


def test_kinematic_loop_n1_against_analytic_law_7():
    # 1-D, constant target speed vt: e = xp - xt obeys e' = -alpha e + beta - vt
    # while e < 0, so e(t) = e* + (e0 - e*) exp(-alpha t), e* = (beta - vt)/alpha,
    # until e reaches 0; then it chatters within one step of the law.
    alpha, beta, vt, h = 1.0, 2.0, 0.5, 1e-2
    loop = sb.kinematic_loop(1, alpha=alpha, beta=beta,
                             target=sb.constant_velocity_target([vt]))
    r = sb.simulate(loop, 1.0, initial_state=sb.initial_state(loop, xt=[1.0]), dt=h,
                    engine="python-control")
    t = r.time
    e = metrics.signal(r, "xp")[0] - metrics.signal(r, "xt")[0]
    e_star = (beta - vt) / alpha
    t_hit = math.log((e_star + 1.0) / e_star) / alpha
    exact = e_star + (-1.0 - e_star) * np.exp(-alpha * t)
    smooth = t < t_hit - h
    N = smooth.sum()
    tol = 2.5 * N * (alpha * h) ** 5 / 120 + 1e-12   # RK4, one decaying mode
    np.testing.assert_allclose(e[smooth], exact[smooth], atol=tol, rtol=0)
    band = h * (alpha * h * (beta + vt) + beta + vt)
    assert np.max(np.abs(e[t > t_hit + h])) <= band
    # The outputs are consistent with each other.
    np.testing.assert_allclose(metrics.signal(r, "distance")[0], np.abs(e))
    np.testing.assert_allclose(metrics.signal(r, "grad")[0], e)
    np.testing.assert_allclose(metrics.signal(r, "s")[0], e)
    np.testing.assert_allclose(metrics.signal(r, "J")[0], 0.5 * e ** 2)
    np.testing.assert_allclose(metrics.signal(r, "u")[0],
                               -alpha * e - beta * np.sign(e))


def test_blocks_with_a_user_lti_pursuer_match_the_builder():
    # A user's python-control integrator x_p' = u as the pursuer, our law,
    # potential and target blocks, assembled with ct.interconnect.
    n, alpha, beta, h = 2, 1.0, 2.0, 1e-2
    target = sb.constant_velocity_target([0.5, -0.2])
    integrator = ct.ss(np.zeros((n, n)), np.eye(n), np.eye(n), np.zeros((n, n)),
                       inputs=labels("u", n), outputs=labels("xp", n),
                       states=labels("q", n), name="user_pursuer")
    user = ct.interconnect(
        [target, sb.potential_gradient(n), sb.kinematic_law(n, 7, alpha, beta),
         integrator],
        connections=[["potential.xp", "user_pursuer.xp"],
                     ["potential.xt", "target.xt"],
                     ["law.grad", "potential.grad"],
                     ["user_pursuer.u", "law.u"]],
        inplist=[], outlist=["user_pursuer.xp", "target.xt"],
        outputs=labels("xp", n) + labels("xt", n))
    ours = sb.kinematic_loop(n, alpha=alpha, beta=beta, target=target)
    x0_user = sb.initial_state(user, xt=[1.0, 1.0], q=[0.0, 0.0])
    x0_ours = sb.initial_state(ours, xt=[1.0, 1.0])
    r_user = sb.simulate(user, 1.0, initial_state=x0_user, dt=h)
    r_ours = sb.simulate(ours, 1.0, initial_state=x0_ours, dt=h)
    # Same arithmetic; the sign chattering after capture can only differ by
    # one step of the law.
    np.testing.assert_allclose(r_user.outputs[:2], metrics.signal(r_ours, "xp"),
                               atol=2 * beta * h, rtol=0)
    # Captured in 1 s (distance ~1.4 closed at speed >= beta - |vt|).
    d = np.linalg.norm(r_user.outputs[:2] - r_user.outputs[2:], axis=0)
    assert d[-1] <= 2 * beta * h * math.sqrt(n)


def test_dynamic_loop_with_a_user_lti_plant():
    # The paper's point mass without disturbance, as a python-control
    # StateSpace, replaces our plant block.
    n, h = 2, 2e-3
    A = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, 2 * n))]])
    B = np.vstack([np.zeros((n, n)), np.eye(n) / 2.0])       # M = 2
    lti = ct.ss(A, B, np.eye(2 * n), np.zeros((2 * n, n)), inputs=labels("f", n),
                outputs=labels("pos", n) + labels("vel", n), name="user_plant")
    user = sb.dynamic_loop(plant=lti, plant_signals={"u": "f", "xp": "pos",
                                                     "vp": "vel"}, gamma_t=2.0)
    ours = sb.dynamic_loop(mass=2.0, disturbance_amplitude=0.0, gamma_t=2.0)
    assert list(user.output_labels) == list(ours.output_labels)
    r_user = sb.simulate(user, 0.5, initial_state=sb.initial_state(user, xt=[1, 1]), dt=h)
    r_ours = sb.simulate(ours, 0.5, initial_state=sb.initial_state(ours, xt=[1, 1]), dt=h)
    np.testing.assert_allclose(r_user.outputs, r_ours.outputs, rtol=1e-9,
                               atol=1e-9)
    with pytest.raises(TypeError, match=r"plant parameters \['mass'\]"):
        sb.dynamic_loop(plant=lti, mass=2.0, gamma_t=2.0)


def test_params_overrides_reach_every_block_of_the_dynamic_loop():
    loop = sb.dynamic_loop(gamma_t=2.0)            # alpha 0.01, beta 2, mu 0.5
    v0 = np.array([0.3, -0.1])
    x0 = sb.initial_state(loop, xt=[1.0, 1.0], vp=v0)
    h = 1e-3
    params = {"alpha": 0.5, "beta": 3.0, "mu": 0.1, "mass_max": 2.0}
    r = sb.simulate(loop, [0.0, h], initial_state=x0, params=params, dt=h)
    g = np.array([-1.0, -1.0])                     # xp - xt at t = 0
    s0 = metrics.signal(r, "s")[:, 0]
    np.testing.assert_allclose(s0, v0 + 0.5 * g)                  # z(0) = 0
    np.testing.assert_allclose(metrics.signal(r, "s_ideal")[:, 0],
                               v0 + 0.5 * g + 3.0 * np.sign(g))
    jbar = 0.5 ** 2 * math.sqrt(2) + 0.5 * (np.linalg.norm(s0) + 3.0 + 2.0)
    u0 = 2.0 * (1.0 / 0.5 + jbar + 2 * 3.0 / 0.1 + 1.0)
    assert metrics.signal(r, "u0")[0, 0] == pytest.approx(u0)
    # z' = (beta sign(g) - z)/mu: after one step z ~ h beta sign(g) / mu.
    np.testing.assert_allclose(metrics.signal(r, "z")[:, 1],
                               h * 3.0 * np.sign(g) / 0.1, rtol=1e-2)
    assert r.params == params
    # Defaults again without params.
    r = sb.simulate(loop, [0.0, h], initial_state=x0, dt=h)
    np.testing.assert_allclose(metrics.signal(r, "s")[:, 0], v0 + 0.01 * g)


def test_params_overrides_through_input_output_response():
    loop = sb.kinematic_loop(alpha=0.01, beta=2.0)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    T = [0.0, 0.01]
    r = ct.input_output_response(loop, T, 0.0, x0, params={"alpha": 1.0,
                                                           "beta": 3.0},
                                 solve_ivp_method=FixedStepRK4,
                                 solve_ivp_kwargs={"first_step": 0.01})
    g = np.array([-1.0, -1.0])
    np.testing.assert_allclose(r.outputs[-2:, 0], -1.0 * g - 3.0 * np.sign(g))


def test_simulate_evaluates_like_python_control_itself():
    # sb.simulate reorders the interconnection's evaluation (one sweep); the
    # answers must be python-control's own.
    loop = sb.dynamic_loop(gamma_t=2.0, switch="sign")
    x0 = sb.initial_state(loop, xt=[1.0, 1.0], vp=[0.2, 0.4])
    h = 2e-3
    T = np.arange(0.0, 0.2 + h / 2, h)
    ref = ct.input_output_response(loop, T, 0.0, x0, return_states=True,
                                   solve_ivp_method=FixedStepRK4,
                                   solve_ivp_kwargs={"first_step": h})
    r = sb.simulate(loop, 0.2, initial_state=x0, dt=h, engine="python-control")
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.states, ref.states, rtol=0, atol=1e-12)


def test_simulate_result_and_scenario():
    sc = sb.scenarios.get("fig3")
    r = sb.simulate(sc, 0.01, engine="python-control")
    assert isinstance(r, ct.TimeResponseData)
    np.testing.assert_allclose(r.time, np.arange(0, 0.0105, sc.dt))
    assert r.solver["method"] == "rk4" and r.solver["dt"] == sc.dt
    assert r.solver["engine"] == "python-control"
    # the default engine ('auto') compiles every paper scenario
    auto = sb.simulate(sc, 0.01, error_estimate=False)
    assert auto.solver["engine"] == "compiled"
    assert auto.solver["method"] == "RK45"
    np.testing.assert_allclose(auto.time, r.time)
    np.testing.assert_allclose(metrics.signal(r, "xt")[:, 0], [1.0, 1.0])
    np.testing.assert_allclose(metrics.signal(r, "xp")[:, 0], [0.0, 0.0])
    df = r.to_pandas()
    assert "distance" in df.columns and "xp[0]" in df.columns


def test_parameter_names_are_global_in_an_interconnection():
    # python-control merges the subsystems' params into the interconnection
    # (the last block wins) and hands every key to every block, so two
    # blocks built with different defaults for the same name share one value
    # (documented in ParamSpec).  Renaming keeps them apart.
    T, U = np.array([0.0, 1.0]), np.array([1.0, 1.0])

    def chain(rename):
        a = sb.switching_block(1, kind="sign", gain=2.0, input="v", output="w",
                               name="a",
                               param_names={"gain": "gain_a"} if rename else None)
        b = sb.switching_block(1, kind="sign", gain=5.0, input="w", output="y",
                               name="b")
        return ct.interconnect([a, b], inplist=["a.v"], outlist=["a.w"],
                               inputs=["v"], outputs=["w"])

    shared = ct.input_output_response(chain(False), T, U)
    np.testing.assert_allclose(shared.outputs, 5.0)        # not 2.0
    renamed = ct.input_output_response(chain(True), T, U)
    np.testing.assert_allclose(renamed.outputs, 2.0)
    r = ct.input_output_response(chain(True), T, U, params={"gain_a": -1.0})
    np.testing.assert_allclose(r.outputs, -1.0)
