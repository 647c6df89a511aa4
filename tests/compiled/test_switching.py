"""Located switching instants and sliding, against analytic solutions.

The compiled engine's adaptive methods lock every sign between located
zero crossings of its signal, slide (order 1) where the field pushes the
signal back from both sides, and slide at order 2 where a relay on a
relative-degree-two signal accumulates its crossings at a Zeno point (see
``src/smtrack_blocks/compiled/integrators/c_library.py``).  Each behaviour is checked where
the exact solution is known in closed form.
"""

import math
import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks import metrics
from smtrack_blocks.compiled import compile as compile_system


def _quiet(builder, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return builder(*args, **kwargs)


@pytest.fixture(scope="module")
def relay_clock():
    """z' = sign(c), c' = 1: the sign switches where c crosses zero."""
    clock = sb.constant_velocity_target([1.0], name="clock")
    relay = sb.switching_block(1, "sign", input="v", output="w", name="relay")
    integrator = ct.ss(0.0, 1.0, 1.0, 0.0, inputs="w", outputs="z",
                       states="z", name="integ")
    system = ct.interconnect(
        [clock, relay, integrator],
        connections=[["relay.v[0]", "clock.xt[0]"], ["integ.w", "relay.w[0]"]],
        inplist=[], outlist=["integ.z"], outputs="z", name="relay_clock",
        ignore_outputs=["clock.vt[0]"])
    return compile_system(system)


@pytest.mark.parametrize("t0", [0.3337, 0.5, 1.2345678])
def test_a_crossing_is_located_where_a_fixed_step_misses_it(relay_clock,
                                                             t0):
    # c(0) = -t0: the sign flips at t0, so z(T) = T - 2 t0 exactly.
    T = 2.0
    resp = relay_clock.run(T, [-t0, 0.0])
    assert abs(np.ravel(resp.outputs)[-1] - (T - 2 * t0)) < 1e-9
    (time, label, kind), = resp.switching.events
    assert kind == "crossing" and label == "relay.v[0]"
    assert time == pytest.approx(t0, abs=1e-10)
    fixed = relay_clock.run(T, [-t0, 0.0], method="rk4", dt=1e-3)
    if t0 != 0.5:      # off the step grid: a first-order error
        assert abs(np.ravel(fixed.outputs)[-1] - (T - 2 * t0)) > 1e-5


def _law_8(beta, vt):
    target = sb.constant_velocity_target([vt])
    return _quiet(sb.kinematic_loop, n=1, law=8, beta=beta, target=target)


@settings(max_examples=12, deadline=None)
@given(beta=st.floats(0.5, 3.0), ratio=st.floats(-0.9, 0.9),
       d0=st.floats(0.5, 2.0))
def test_law_8_slides_from_the_analytic_capture_on(beta, ratio, d0):
    # x_p' = -beta sign(x_p - x_t), x_t' = v_t, |v_t| < beta: the gap
    # closes at beta - v_t, then x_p follows x_t with the switch at its
    # equivalent value -v_t / beta.  |u| = beta all along (the relay's
    # chattering while sliding), so the energy is beta^2 T.
    vt = ratio * beta
    loop = _law_8(beta, vt)
    compiled = compile_system(loop)
    t_meet = d0 / (beta - vt)
    T = round(t_meet + 1.0, 3)
    resp = compiled.run(T, sb.initial_state(loop, xt=[d0]))
    starts = [t for t, _, kind in resp.switching.events
              if kind == "sliding starts"]
    assert starts and starts[0] == pytest.approx(t_meet, rel=1e-9)
    after = resp.time > t_meet + 1e-3
    assert np.all(np.abs(resp.switching.values[:, after] + ratio) < 1e-7)
    figs = metrics.summary(resp, window=0.5, warn=False)
    assert figs["steady_state_max_distance"] < 1e-7
    assert figs["control_energy"] == pytest.approx(beta ** 2 * T, rel=1e-7)
    t_capture = (d0 - 0.1) / (beta - vt)
    assert 0.0 <= figs["capture_time"] - t_capture <= 1e-3 + 1e-9


def test_sliding_ends_where_the_target_outruns_the_pursuer():
    # x_t' = A sin(w t) with A > beta: from x_p = x_t the pursuer slides
    # until A sin(w t) = beta, where the equivalent value reaches -1.
    beta, A, w = 1.0, 2.0, 1.5
    target = sb.sinusoidal_target(1, 0.0, [[A]], [[w]], [[0.0]])
    loop = _quiet(sb.kinematic_loop, n=1, law=8, beta=beta, target=target)
    resp = compile_system(loop).run(2.0, sb.initial_state(loop, xt=[0.0]))
    events = [(t, kind) for t, _, kind in resp.switching.events]
    assert events[0] == (0.0, "sliding starts")
    t_end = math.asin(beta / A) / w
    assert events[1][1] == "sliding ends"
    assert events[1][0] == pytest.approx(t_end, abs=1e-9)


def _twisting():
    """x'' = -2 sign(x) - sign(x'): finite-time convergence through
    infinitely many switches."""
    plant = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2),
                  np.zeros((2, 1)), inputs=["u"], outputs=["x", "v"],
                  states=["x", "v"], name="plant")
    sx = sb.switching_block(1, "sign", gain=2.0, input="a", output="b",
                            name="sx")
    sv = sb.switching_block(1, "sign", gain=1.0, input="a", output="b",
                            name="sv", param_names={"gain": "gain_v"})
    return ct.interconnect(
        [plant, sx, sv],
        connections=[["sx.a[0]", "plant.x"], ["sv.a[0]", "plant.v"],
                     ["plant.u", "-sx.b[0]"], ["plant.u", "-sv.b[0]"]],
        inplist=[], outlist=["plant.x", "plant.v"], name="twisting")


def test_twisting_reaches_the_origin_at_its_zeno_time_and_stays():
    # From (1, 0) each half turn shrinks the amplitude by 3 and lasts
    # (4/3) sqrt(2 A): the switches accumulate at 4 sqrt(2) / (3 (1 - 1/sqrt 3)).
    # The engine slides once the turns are below what its tolerance
    # resolves (10 (atol + rtol |x|)): a few turns, milliseconds, early.
    t_zeno = 4 * math.sqrt(2) / (3 * (1 - 1 / math.sqrt(3)))
    resp = compile_system(_twisting()).run(6.0, [1.0, 0.0])
    assert resp.success
    starts = [t for t, label, kind in resp.switching.events
              if kind == "sliding starts" and label == "sx.a[0]"]
    assert starts and t_zeno - 1e-2 < starts[0] <= t_zeno
    later = resp.time > t_zeno + 0.5
    assert np.max(np.abs(resp.outputs[:, later])) < 1e-6


def test_order_two_sliding_has_the_figures_a_fixed_step_tends_to():
    # Sign in the law (14): s_new slides (order 1) and the filter's relay
    # on grad J then accumulates its crossings (order 2).  A fixed step
    # chatters through all of it, converging at first order: its
    # Richardson extrapolation from 0.1 and 0.05 ms is what the located,
    # sliding run gives (measured: energy to 1e-9, capture to 0.4 ms).
    scenario = sb.scenarios.get("fig3").with_options(switch="sign")
    loop = _quiet(scenario.build)
    compiled = compile_system(loop)
    x0 = scenario.initial_state(loop)
    T = np.linspace(0.0, 20.0, 200001)      # on both fixed steps' grids
    slid = metrics.summary(compiled.run(T, x0), window=5.0, warn=False)
    coarse, fine = (metrics.summary(compiled.run(T, x0, method="rk4", dt=h),
                                    window=5.0, warn=False)
                    for h in (1e-4, 5e-5))
    for name, tol in (("control_energy", 1e-8), ("capture_time", 3e-4)):
        extrapolated = 2.0 * fine[name] - coarse[name]
        assert slid[name] == pytest.approx(extrapolated, rel=tol), name
        # and the fixed steps are further off than the located run
        assert abs(coarse[name] - extrapolated) > abs(slid[name]
                                                      - extrapolated)
    assert slid["steady_state_max_distance"] < 1e-5 < \
        fine["steady_state_max_distance"]


def test_the_warning_fires_when_the_settings_cannot_meet_the_tolerance(
        sign_compiled, sign_loop):
    x0 = sb.initial_state(sign_loop, xt=[1.0, 1.0])
    resp = sb.simulate(sign_loop, 3.0, initial_state=x0, engine="compiled")
    with pytest.warns(metrics.ConvergenceWarning, match=r"exceed the "
                      r"tolerance rtol = 1e-12"):
        figs = metrics.summary(resp, window=1.0, rtol=1e-12)
    assert figs.exceeding()
    quiet = metrics.summary(resp, window=1.0)
    assert not quiet.exceeding()
    with pytest.warns(metrics.ConvergenceWarning, match=r"1 of 1 runs"):
        table = sb.simulate_batch(sign_compiled, [{}], x0, horizon=3.0,
                                  window=1.0, figure_rtol=1e-12)
    assert not table["within_tolerance"].iloc[0]


def test_batch_rows_carry_the_errors_of_single_runs(sign_compiled,
                                                    sign_loop):
    x0 = sb.initial_state(sign_loop, xt=[1.0, 1.0])
    rows = [{"mass": 0.6}, {"mass": 1.3, "mu": 0.2}]
    table = sb.simulate_batch(sign_compiled, rows, x0, horizon=3.0,
                              window=1.0)
    for i, row in enumerate(rows):
        single = sb.simulate(sign_loop, 3.0, initial_state=x0, params=row, engine="compiled")
        figs = metrics.summary(single, window=1.0)
        for name, value in figs.items():
            assert table.loc[i, name] == pytest.approx(
                value, rel=1e-12, abs=1e-12, nan_ok=True), name
            # an error is the difference of two figures, each summed in
            # the kernel here and in numpy by summary: their sums' rounding
            # (~1e-15 of the figure; 1.3e-12 of a control energy of 530)
            # is the error's tolerance, not a part of the error's size
            assert table.loc[i, f"{name}_error"] == pytest.approx(
                figs.error[name], rel=1e-9,
                abs=max(1e-12, 1e-13 * abs(value))), name
        assert table.loc[i, "within_tolerance"]


def test_an_equal_diagram_built_again_reuses_the_kernels():
    first = compile_system(_quiet(sb.dynamic_loop, mu=0.5))
    again = compile_system(_quiet(sb.dynamic_loop, mu=0.2))
    assert again.module is first.module
    assert again.compile_seconds < 0.1
    # ... with its own parameter defaults
    x0 = sb.initial_state(again.system, xt=[1.0, 1.0])
    a, b = first.run(2.0, x0), again.run(2.0, x0)
    assert np.max(np.abs(a.states - b.states)) > 1e-3
    other = compile_system(_quiet(sb.dynamic_loop,
                                  obstacles=[([5.0, 5.0], 50.0, 2.0)]))
    assert other.module is not first.module
    # a scenario simulated again reuses its loop and compiled kernel
    scenario = sb.scenarios.get("fig5")
    assert scenario.system() is scenario.system()


def test_a_fixed_step_that_chatters_says_so():
    # Law (7) on RK4 at 1 ms: the band of the step, not a converged value.
    scenario = sb.scenarios.get("fig1")
    chattering = sb.simulate(scenario, engine="compiled", method="rk4")
    figs = metrics.summary(chattering, window=20.0, warn=False)
    assert figs.note["steady_state_max_distance"].startswith("chatters at "
                                                               "the step")
    assert "steady_state_max_distance" in figs.exceeding()
    # the located run slides instead, and its figures are within tolerance
    slid = metrics.summary(sb.simulate(scenario, engine="compiled"),
                           window=20.0, warn=False)
    assert "steady_state_max_distance" not in slid.note
    assert not slid.exceeding()
