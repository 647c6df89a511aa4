"""Diagrams of several rates with continuous parts (sampled_interconnect,
multirate_block): python-control refuses to interconnect them directly;
built at the fastest period they run on both engines as the same map, and
match a loop written out by hand."""

import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import UnsupportedBlockError

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

EXACT = 1e-12
H = 0.01


def _pi(period, kp=1.5, ki=2.0, name="ctrl"):
    """Discrete PI controller: x+ = x + Ts e, u = ki x + kp e."""
    return ct.ss([[1.0]], [[period]], [[ki]], [[kp]], dt=period, inputs="e",
                 outputs="u", name=name)


def _servo(period):
    plant = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="plant")
    return sb.sampled_interconnect(
        [plant, _pi(period)], H, inplist=["ctrl.e"], inputs="r",
        connections=[["plant.u", "ctrl.u"], ["ctrl.e", "-plant.y"]],
        outlist=["plant.y"], outputs="y", name="servo")


def _by_hand(T, every, period, kp=1.5, ki=2.0):
    """The same loop written out: exact ZOH of 1/(s+1) at H, the PI updated
    at every ``every``-th instant and its output held."""
    ad, bd = np.exp(-H), 1.0 - np.exp(-H)
    xp = xc = held = 0.0
    out = []
    for n in range(len(T)):
        if n % every == 0:
            e = 1.0 - xp
            held = ki * xc + kp * e
            xc += period * e
        out.append(xp)
        xp = ad * xp + bd * held
    return np.array(out)


def test_python_control_refuses_the_diagram_sampled_interconnect_builds():
    plant = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="plant")
    with pytest.raises(ValueError, match="incompatible timebase"):
        ct.interconnect([plant, _pi(0.03)], inplist=["ctrl.e"],
                        connections=[["plant.u", "ctrl.u"],
                                     ["ctrl.e", "-plant.y"]],
                        outlist=["plant.y"])


@pytest.mark.parametrize("every", [1, 3])
def test_a_slow_controller_on_a_continuous_plant_matches_the_loop_by_hand(
        every):
    loop = _servo(every * H)
    assert loop.dt == H
    T = np.arange(0.0, 3.0 + 1e-9, H)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sb.EngineFallbackWarning)
        ours = sb.step_response(loop, 3.0, engine="compiled")
        # engine="auto": whichever answers first, the same map
        auto = sb.step_response(loop, 3.0)
    assert ours.solver["engine"] == "compiled"
    theirs = ct.input_output_response(loop, T, np.ones_like(T))
    hand = _by_hand(T, every, every * H)
    for run in (ours, auto):
        assert np.max(np.abs(np.squeeze(run.outputs)
                             - np.squeeze(theirs.outputs))) <= EXACT
        assert np.max(np.abs(np.squeeze(run.outputs) - hand)) <= EXACT
    # integral action: the slow loop still settles on the reference
    assert np.squeeze(sb.step_response(loop, 30.0).outputs)[-1] == \
        pytest.approx(1.0, abs=1e-6)


def test_three_rates_with_nonlinear_user_blocks_agree_on_both_engines():
    def cart(t, x, u, params):
        return np.array([x[1], (u[0] - params["c"] * x[1] * abs(x[1])
                                - x[0]) / params["m"]])

    plant = ct.nlsys(cart, lambda t, x, u, params: x[0:1], inputs=["f"],
                     outputs=["y"], states=["y", "v"], name="cart",
                     params={"m": 1.0, "c": 0.4})
    lag = ct.tf([1.0], [0.05, 1.0], inputs="u", outputs="f", name="lag")
    actuated = ct.interconnect([lag, plant], inputs="u", outputs="y",
                               name="actuated")
    sensor = ct.ss(ct.c2d(ct.tf([1.0], [0.02, 1.0]), 2 * H), inputs="y",
                   outputs="ym", name="sensor")
    loop = sb.sampled_interconnect(
        [actuated, sensor, _pi(6 * H)], H, substeps=4,
        connections=[["actuated.u", "ctrl.u"], ["sensor.y", "actuated.y"],
                     ["ctrl.e", "-sensor.ym"]],
        inplist=["ctrl.e"], inputs="r", outlist=["actuated.y"], outputs="y")
    T = np.arange(0.0, 4.0 + 1e-9, H)
    U = np.where(T < 2.0, 1.0, -0.5)
    for params in ({}, {"m": 2.0}):
        a = sb.simulate(loop, T, inputs=U, params=params, engine="compiled")
        b = sb.simulate(loop, T, inputs=U, params=params,
                        engine="python-control")
        assert np.max(np.abs(a.outputs - b.outputs)) <= EXACT
    heavier = np.squeeze(a.outputs)
    lighter = np.squeeze(sb.simulate(loop, T, inputs=U).outputs)
    assert np.max(np.abs(heavier - lighter)) > 1e-2     # params reach it


def test_a_slow_static_block_samples_and_holds():
    gain = ct.ss([], [], [], [[2.0]], dt=4 * H, inputs="u", outputs="y",
                 name="gain")
    held = sb.multirate_block(gain, H)
    assert held.state_labels == ["y held"]
    T = np.arange(0.0, 0.2 + 1e-9, H)
    U = np.arange(len(T), dtype=float)
    y = np.squeeze(sb.simulate(held, T, inputs=U, engine="compiled").outputs)
    np.testing.assert_array_equal(y, 2.0 * (np.arange(len(T)) // 4 * 4))


def test_a_multirate_block_of_its_own_period_is_the_block():
    ctrl = _pi(H)
    T = np.arange(0.0, 1.0 + 1e-9, H)
    U = np.sin(7 * T)
    same = sb.multirate_block(ctrl, H)
    a = sb.simulate(same, T, inputs=U)
    b = ct.input_output_response(ctrl, T, U)
    assert np.max(np.abs(np.squeeze(a.outputs) - np.squeeze(b.outputs))) \
        <= EXACT


def test_a_sampled_loop_keeps_gains_and_external_inputs():
    lag = sb.lowpass_filter(1, 0.3, switch=None, name="lag")
    loop = ct.interconnect(
        [lag, ct.ss([], [], [], [[1.0]], inputs="a", outputs="b", name="g")],
        connections=[["lag.w[0]", ("g", "b", -2.5)]], inplist=["g.a"],
        inputs="r", outlist=["lag.z[0]"], outputs="y", name="loop")
    sampled = sb.sampled_loop(loop, H)
    assert sampled.ninputs == 1 and sampled.dt == H
    np.testing.assert_array_equal(sampled.connect_map, loop.connect_map)
    T = np.arange(0.0, 2.0 + 1e-9, H)
    y = np.squeeze(sb.simulate(sampled, T, inputs=np.ones_like(T)).outputs)
    # lag 1/(0.3 s + 1) driven by -2.5, held: its RK4 step of one period
    assert y[-1] == pytest.approx(-2.5 * (1 - np.exp(-2.0 / 0.3)), rel=1e-6)


@pytest.mark.parametrize("call, match", [
    (lambda: sb.multirate_block(_pi(0.025), H), r"dt = 0\.025.*whole "
     r"multiple of dt = 0\.01"),
    (lambda: sb.multirate_block(ct.tf([1.0], [1.0, 1.0]), H),
     r"has dt = 0; it must be one discrete block"),
    (lambda: sb.multirate_block(_pi(0.02), 0.0), r"dt = 0\.0 must be"),
    (lambda: sb.sampled_interconnect([_pi(0.02)], -1.0), r"dt = -1\.0"),
    (lambda: sb.sampled_interconnect([_pi(0.02)], H, substeps=0),
     r"substeps = 0"),
])
def test_bad_rates_are_named_before_work_starts(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


TABLE = {"c": 0.4}       # a dict: numba cannot compile a function reading it


def test_user_blocks_numba_refuses_are_resampled_in_python():
    def cart(t, x, u, params):
        return np.array([x[1], (u[0] - TABLE["c"] * x[1] - x[0])
                         / params["m"]])

    def ctrl(t, x, u, params):
        return x + TABLE["c"] * u

    plant = ct.nlsys(cart, lambda t, x, u, params: x[0:1], inputs=["f"],
                     outputs=["y"], states=["y", "v"], name="cart",
                     params={"m": 2.0})
    slow = ct.nlsys(ctrl, lambda t, x, u, params: 3.0 * (x + u), inputs=["e"],
                    outputs=["f"], states=1, dt=3 * H, name="ctrl")
    loop = sb.sampled_interconnect(
        [plant, slow], H, connections=[["cart.f", "ctrl.f"],
                                       ["ctrl.e", "-cart.y"]],
        inplist=["ctrl.e"], inputs="r", outlist=["cart.y"], outputs="y")
    # numba's refusal shows when the kernel compiles, not before:
    # choose_engine compiles nothing
    assert sb.choose_engine(loop) == "compiled"
    with pytest.raises(UnsupportedBlockError, match="'cart'|'ctrl'"):
        sb.compile(loop)
    T = np.arange(0.0, 2.0 + 1e-9, H)
    y = np.squeeze(sb.simulate(loop, T, inputs=np.ones_like(T)).outputs)
    # by hand: RK4 (one sub-step) of the cart with f held, the controller
    # updated every third instant and its output held
    xc, xs, held = 0.0, np.zeros(2), 0.0
    out = []
    for n, t in enumerate(T):
        if n % 3 == 0:
            e = 1.0 - xs[0]
            held = 3.0 * (xc + e)
            xc = xc + TABLE["c"] * e
        out.append(xs[0])

        def f(z):
            return np.array([z[1], (held - 0.4 * z[1] - z[0]) / 2.0])
        k1 = f(xs)
        k2 = f(xs + H / 2 * k1)
        k3 = f(xs + H / 2 * k2)
        k4 = f(xs + H * k3)
        xs = xs + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.max(np.abs(y - np.array(out))) <= EXACT
