"""Switches in blocks users write: located like the project's own.

Each case is a ``ct.nlsys`` (or an ``equation_block``) written as a
python-control user writes it, checked against its closed form: the
instants where it switches, and the state after.  The translator itself
is checked on random points: with every mode NaN the kernel is the user's
function, and locked to the side each surface is on, it is too.
"""

from __future__ import annotations

import ast
import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.framework import discontinuities
from smtrack_blocks.paper import examples
from smtrack_blocks import metrics
from smtrack_blocks.framework.translate.nlsys import definition_from_nlsys

TIGHT = dict(rtol=1e-12, atol=1e-14, error_estimate=False)


def _events(response, kind=None):
    return [(t, label) for t, label, k in response.switching.events
            if kind is None or k == kind]


# -- a relay ------------------------------------------------------------------

def _relay_of_time(t, x, u, params):
    return [-x[0] + np.sign(math.cos(t))]


def test_a_relay_switches_at_its_closed_form_instants():
    # x' = -x + sign(cos t): switches at pi/2 + k pi, x piecewise exponential
    blk = ct.nlsys(_relay_of_time, None, inputs=0, states=1, outputs=1,
                   name="relay")
    r = sb.simulate(blk, 10.0, initial_state=[0.0], **TIGHT)
    times = [t for t, _ in _events(r, "crossing")]
    expected = [math.pi / 2 + k * math.pi for k in range(3)]
    np.testing.assert_allclose(times, expected, rtol=0, atol=1e-10)
    x, t0, sigma = 0.0, 0.0, 1.0
    for edge in expected + [10.0]:
        x = sigma + (x - sigma) * math.exp(-(edge - t0))
        t0, sigma = edge, -sigma
    assert np.asarray(r.states)[0, -1] == pytest.approx(x, abs=1e-10)


def test_a_relay_closing_a_loop_slides_at_its_set_point():
    # u = sign(0.5 - y) on y' = -y + u: y = 1 - exp(-t) reaches 0.5 at ln 2,
    # where both sides push back: it slides there with u = 0.5 (Filippov)
    relay = ct.nlsys(None, lambda t, x, u, params: [np.sign(0.5 - u[0])],
                     inputs=["y"], outputs=["u"], name="relay")
    plant = ct.nlsys(lambda t, x, u, params: [-x[0] + u[0]], None,
                     inputs=["u"], outputs=["y"], states=1, name="plant")
    loop = ct.interconnect([relay, plant], inputs=[], outputs=["y", "u"],
                           name="relay_loop")
    r = sb.simulate(loop, 3.0, initial_state=[0.0], **TIGHT)
    (start, label), = _events(r, "sliding starts")
    assert start == pytest.approx(math.log(2.0), abs=1e-10)
    assert "relay" in label
    t = np.asarray(r.time)
    y, u = np.asarray(r.outputs)
    after = t > start + 1e-6
    np.testing.assert_allclose(y[after], 0.5, atol=1e-10)
    np.testing.assert_allclose(u[after], 0.5, atol=1e-8)


# -- a saturation corner --------------------------------------------------------

def _saturated(t, x, u, params):
    limit = params["limit"]
    return [np.clip(1.0 - x[0], -limit, limit)]


@sb.equation_block(states=["x"], inputs=0, params={"limit": 0.25})
def saturated_lag(t, x, u, limit):
    return np.clip(1.0 - x[0], -limit, limit)


@pytest.mark.parametrize("make", [
    lambda: ct.nlsys(_saturated, None, inputs=0, states=1, outputs=1,
                     name="sat", params={"limit": 0.25}),
    lambda: saturated_lag(name="sat")], ids=["nlsys", "equation_block"])
def test_a_saturation_corner_is_located(make):
    # x' = clip(1 - x, -0.25, 0.25) from 0: x = t/4 up to the corner at t = 3
    # (x = 0.75), then x = 1 - exp(-(t - 3)) / 4
    r = sb.simulate(make(), 6.0, initial_state=[0.0], **TIGHT)
    (when, label), = _events(r)
    assert when == pytest.approx(3.0, abs=1e-10)
    assert "high bound" in label
    t = np.asarray(r.time)
    x = np.asarray(r.states)[0]
    exact = np.where(t <= 3.0, t / 4.0, 1.0 - 0.25 * np.exp(-(t - 3.0)))
    np.testing.assert_allclose(x, exact, atol=1e-10)


# -- a dead zone ------------------------------------------------------------------

def _dead_zone_drift(t, x, u, params):
    # its input does not act (the sampled test feeds one back)
    width = params["width"]
    if x[0] > width:
        zone = x[0] - width
    elif x[0] < -width:
        zone = x[0] + width
    else:
        zone = 0.0
    return [-zone - 0.2 + 0.0 * u[0]]


def test_a_dead_zone_written_with_if_is_located():
    # x' = -dz(x) - 0.2, dz the dead zone of half-width 0.5, x(0) = 2:
    # x = 0.3 + 1.7 e^-t down to 0.5 at t1 = ln 8.5; x' = -0.2 to -0.5 at
    # t2 = t1 + 5; then x = -0.7 + 0.2 e^-(t - t2)
    blk = ct.nlsys(_dead_zone_drift, None, inputs=1, states=1, outputs=1,
                   name="dz", params={"width": 0.5})
    definition = definition_from_nlsys(blk, "dz")
    assert len(definition.surface_labels) == 2 and not definition.undeclared
    r = sb.simulate(blk, 10.0, initial_state=[2.0], inputs=0.0, **TIGHT)
    t1 = math.log(8.5)
    t2 = t1 + 5.0
    np.testing.assert_allclose([t for t, _ in _events(r)], [t1, t2],
                               atol=1e-10)
    t = np.asarray(r.time)
    exact = np.where(t <= t1, 0.3 + 1.7 * np.exp(-t),
                     np.where(t <= t2, 0.5 - 0.2 * (t - t1),
                              -0.7 + 0.2 * np.exp(-(t - t2))))
    np.testing.assert_allclose(np.asarray(r.states)[0], exact, atol=1e-10)


# -- np.abs in a Lyapunov-like output -----------------------------------------------

def test_abs_in_an_output_that_feeds_back_is_located_and_one_only_recorded_is_not():
    # an oscillator s = sin t; V = |s| integrated: z(T) = 2k + 1 - cos(T - k pi)
    osc = ct.nlsys(lambda t, x, u, params: [-x[1], x[0]],
                   lambda t, x, u, params: [x[1]], inputs=0, states=2,
                   outputs=["s"], name="osc")
    lyapunov = ct.nlsys(None, lambda t, x, u, params: [np.abs(u[0])],
                        inputs=["s"], outputs=["V"], name="lyapunov")
    total = ct.nlsys(lambda t, x, u, params: [u[0]], None, inputs=["V"],
                     outputs=["z"], states=1, name="total")
    shown = ct.nlsys(None, lambda t, x, u, params: [np.abs(u[0] - 0.3)],
                     inputs=["s"], outputs=["shown"], name="monitor")
    loop = ct.interconnect([osc, lyapunov, total, shown], inputs=[],
                           outputs=["z", "shown"], name="lyapunov_loop")
    T = 7.0
    r = sb.simulate(loop, T, initial_state=[1.0, 0.0, 0.0], **TIGHT)
    labels = r.switching.labels
    assert labels == ["lyapunov.s"]       # the input switch; not the monitor
    # s starts on zero (the first event, at t = 0), then crosses at k pi
    np.testing.assert_allclose([t for t, _ in _events(r)],
                               [0.0, math.pi, 2 * math.pi], atol=1e-10)
    k = int(T // math.pi)
    z, shown_out = np.asarray(r.outputs)[:, -1]
    assert z == pytest.approx(2 * k + 1 - math.cos(T - k * math.pi),
                              abs=1e-10)
    assert shown_out == pytest.approx(abs(math.sin(T) - 0.3), abs=1e-10)


# -- what cannot be located is said --------------------------------------------------

def _stepped(v):
    return 1.0 if v > 0.0 else -1.0          # a helper the kernel calls


def _looked_up(t, x, u, params):
    return [_stepped(math.cos(t)), 0.0]


def test_an_opaque_discontinuity_is_flagged_and_its_estimate_covers_it():
    # the helper's switch is not located: the result says so, summary notes
    # it, and the companion run's gap bounds the error of the distance
    blk = ct.nlsys(_looked_up, lambda t, x, u, params: [x[0], x[1],
                                                        abs(x[0])],
                   inputs=0, states=2, outputs=["x", "y", "distance"],
                   name="lookup")
    definition = definition_from_nlsys(blk, "lookup")
    assert any("_stepped" in why for why in definition.undeclared)
    r = sb.simulate(blk, 30.0, initial_state=[0.0, 0.0], rtol=1e-5)
    assert any("_stepped" in why for why in r.solver["undeclared"])
    figures = metrics.summary(r, window=10.0, warn=False)
    assert "cannot locate" in figures.note["final_distance"]
    # the triangle wave x = integral of sign(cos t), |x| <= 1
    exact = abs(math.asin(math.sin(30.0)))
    assert figures["final_distance"] != exact
    assert abs(figures["final_distance"] - exact) <= \
        figures.error["final_distance"]


@pytest.mark.parametrize("source, why", [
    ("return [np.floor(x[0])]", "cannot lock"),
    ("return [1.0 if x[0] == 0.0 else 0.0]", "equality"),
    ("return [np.array([1.0, 2.0])[int(x[0])]]", "cannot lock"),
    ("v = 0.0\n    for k in range(int(x[0])):\n        v = v + np.sign(x[0])"
     "\n    return [v]", "loops over a signal"),
])
def test_what_cannot_be_locked_is_listed_with_why(source, why):
    text = f"def f(t, x, u, params):\n    {source}\n"
    node = ast.parse(text).body[0]
    found = discontinuities.locate(node.body, ("t", "x", "u", "params"),
                                   {"x": 1, "u": 0}, {"np": np}, "f")
    assert any(why in line for line in found.undeclared), found.undeclared


# -- the located kernel is the user's function ---------------------------------------

def _mixed(t, x, u, params):
    e = u[0] - x[1]
    if e > params["band"] and x[0] < 2.0:
        k = 2.0
    elif e < -params["band"]:
        k = -1.5
    else:
        k = 0.25
    w = np.clip(u[1], -1.0, 1.0) + max(x[0], 0.0) + abs(e)
    return [k * np.sign(e) + w, np.where(u[0] >= 0.0, 1.0, 2.0) * x[0]
            + (x[1] > 1.0) * 3.0]


_MIXED = ct.nlsys(_mixed, None, inputs=2, states=2, outputs=2, name="mixed",
                  params={"band": 0.5})
_DEFINITION = definition_from_nlsys(_MIXED, "mixed")
_SURFACES = _DEFINITION.surfaces[0][0]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4))
def test_locked_at_the_side_of_each_surface_the_kernel_is_the_function(v):
    x, u = np.array(v[:2]), np.array(v[2:])
    packed = _DEFINITION.pack({"band": 0.5})
    expected = np.asarray(_mixed(0.0, x, u, {"band": 0.5}), dtype=float)
    out = np.empty(2)
    _DEFINITION.update(0.0, x, u, tuple(packed), out)
    np.testing.assert_array_equal(out, expected)      # modes NaN
    # every switch locked to the side its signal is on
    g = np.empty(len(_DEFINITION.surface_labels))
    _SURFACES(0.0, x, u, tuple(packed), g)
    base = _DEFINITION.mode_offset
    signals = [u[i] for i in _DEFINITION.switches] + list(g)
    if min(abs(s) for s in signals) < 1e-9:
        return                                       # on a surface
    packed[base:] = np.sign(signals)
    _DEFINITION.update(0.0, x, u, tuple(packed), out)
    np.testing.assert_allclose(out, expected, rtol=1e-15, atol=1e-15)


# -- the Fig. 3 loop written as plain ct.nlsys blocks ---------------------------------

DISTANCE_FIGURES = ("final_distance", "steady_state_max_distance",
                    "steady_state_mean_distance", "capture_time")


@pytest.fixture(scope="module")
def fig3_pair():
    loop = examples.fig3_nlsys_loop()
    return loop, examples.fig3_initial_state(loop), sb.scenarios.get("fig3")


@pytest.mark.parametrize("mass", [0.5, 0.75, 1.0, 1.25, 1.5])
def test_the_users_fig3_loop_equals_the_projects_when_converged(fig3_pair,
                                                                mass):
    loop, x0, fig3 = fig3_pair
    ref = dict(rtol=1e-10, atol=1e-12, error_estimate=False)
    ours = sb.simulate(loop, 60.0, initial_state=x0, params={"mass": mass}, **ref)
    theirs = sb.simulate(fig3, params={"mass": mass}, **ref)
    a = metrics.summary(ours, warn=False)
    b = metrics.summary(theirs, warn=False)
    for name in DISTANCE_FIGURES:
        assert a[name] == pytest.approx(b[name], rel=1e-6, abs=1e-9), name
    # as many switches, the filter's sign of the gradient
    assert ours.switching.nevents == theirs.switching.nevents


def test_the_users_fig3_loop_at_the_defaults_is_converged_and_estimated(
        fig3_pair):
    # the case: +3.1 % off at a mass of 0.75 before the switches
    # were located, with no estimate at all
    loop, x0, fig3 = fig3_pair
    params = {"mass": 0.75}
    default = sb.simulate(loop, 60.0, initial_state=x0, params=params)
    assert default.solver["engine"] == "compiled"
    converged = sb.simulate(fig3, params=params, rtol=1e-10, atol=1e-12,
                            error_estimate=False)
    a = metrics.summary(default, warn=False)
    b = metrics.summary(converged, warn=False)
    for name in DISTANCE_FIGURES:
        error = abs(a[name] - b[name])
        assert error <= 0.02 * abs(b[name]), name
        assert error <= max(a.error[name], a.resolution[name]), name
    for name in ("reaching_time", "switch_rate", "s_rms", "control_energy"):
        assert np.isnan(a[name]) and a.within_tolerance[name] is None
        assert "not computed" in a.note[name]


@pytest.mark.parametrize("lanes", [False, True], ids=["one per thread",
                                                      "lanes"])
def test_batch_rows_of_the_users_loop_equal_single_runs(fig3_pair, lanes):
    loop, x0, _ = fig3_pair
    rows = [{"mass": m} for m in (0.6, 0.95, 1.4)]
    run = dict(horizon=60.0, window=20.0, error_estimate=False,
               progress=False)
    batch = sb.simulate_batch(loop, rows, x0, lanes=lanes, **run)
    assert batch["success"].all()
    for i, row in enumerate(rows):
        single = sb.simulate(loop, 60.0, initial_state=x0, params=row,
                             error_estimate=False)
        figures = metrics.summary(single, warn=False)
        for name in DISTANCE_FIGURES:
            assert batch[name].iloc[i] == pytest.approx(
                figures[name], rel=1e-9, abs=1e-12), (name, row)
        assert np.isnan(batch["s_rms"].iloc[i])


# -- sampled_interconnect's continuous parts ---------------------------------------

def test_a_sampled_continuous_block_steps_onto_its_switches_inside_a_period():
    # the dead zone above, its plant sampled at 0.1 s beside a discrete
    # block: the corners fall inside periods, and each RK4 sub-step stops at
    # them (the input is held, so only the state's switches can cross)
    from smtrack_blocks.blocks.sampled import _rk4_update

    plant = ct.nlsys(_dead_zone_drift, None, inputs=["r"], states=1,
                     outputs=["y"], name="dz", params={"width": 0.5})
    hold = ct.ss([[0.0]], [[0.0]], [[0.0]], [[0.0]], dt=0.1, inputs="y",
                 outputs="r", name="hold")
    loop = sb.sampled_interconnect([plant, hold], 0.1, inputs=[],
                                   outputs="y")
    t1 = math.log(8.5)
    t2 = t1 + 5.0
    for engine in ("compiled", "python-control"):
        r = sb.simulate(loop, 10.0, initial_state=[2.0, 0.0], engine=engine,
                        error_estimate=False)
        t = np.asarray(r.time)
        exact = np.where(t <= t1, 0.3 + 1.7 * np.exp(-t),
                         np.where(t <= t2, 0.5 - 0.2 * (t - t1),
                                  -0.7 + 0.2 * np.exp(-(t - t2))))
        error = np.max(np.abs(np.asarray(r.outputs).reshape(-1) - exact))
        assert error < 1e-6, engine         # RK4's own error at h = 0.1
    # the same sub-steps across the corners, not stopping at them
    definition = definition_from_nlsys(plant, "dz")
    crossing = _rk4_update(definition.update, 1, 0.1, 1)
    x, packed = np.array([2.0]), tuple(definition.pack({"width": 0.5}))
    worst = 0.0
    for i in range(100):
        out = np.empty(1)
        crossing(0.1 * i, x, np.zeros(1), packed, out)
        x = out
        ti = 0.1 * (i + 1)
        exact = (0.3 + 1.7 * math.exp(-ti) if ti <= t1 else
                 0.5 - 0.2 * (ti - t1) if ti <= t2 else
                 -0.7 + 0.2 * math.exp(-(ti - t2)))
        worst = max(worst, abs(x[0] - exact))
    assert worst > 20 * error            # 2.7e-5 against 5.7e-7


def test_declare_switches_refuses_a_block_that_already_has_surfaces():
    # new input switches would move the slots its surfaces' kernels read
    saturation = sb.actuator_saturation(2, 1.0).definition
    assert saturation.surfaces
    with pytest.raises(ValueError, match="block 'actuator_saturation' "
                                         "already has surfaces; declare all "
                                         "its switches in one call"):
        discontinuities.declare_switches(saturation)


def test_a_batch_needs_a_distance_output_and_says_so():
    lag = ct.nlsys(lambda t, x, u, params: [-x[0]], None, inputs=0,
                   states=1, outputs=["y"], name="lag")
    with pytest.raises(ValueError, match="system 'lag' has no output "
                                         "'distance', which the batch "
                                         "metrics need"):
        sb.simulate_batch(lag, [{}], [1.0], horizon=2.0, window=1.0,
                          error_estimate=False, progress=False)
