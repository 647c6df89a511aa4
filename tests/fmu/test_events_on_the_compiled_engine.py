"""Model Exchange FMUs with events as continuous blocks: the compiled
engine's adaptive methods locate their event indicators like the switches,
stop at their time events and make their event iteration.  The test FMUs
of ``testmodels`` against their analytic answers and ``fmpy.simulate_fmu``.
"""

import warnings

import control as ct
import numpy as np
import pytest
from conftest import bounce_times

import smtrack_blocks as sb
from smtrack_blocks.fmu import FMUError, fmu_block

fmpy = pytest.importorskip("fmpy")

# FMU kernels compile anew in each process (they call their instance by
# address): seconds each
pytestmark = pytest.mark.slow

VERSIONS = [2, 3]
TIGHT = dict(rtol=1e-10, atol=1e-12)


def _grid(stop, h):
    return np.arange(0.0, stop + 1e-9, h)


def _outputs(block, response):
    return dict(zip(block.output_labels, np.asarray(response.outputs)))


def _fmu_events(response, kind="FMU event, states re-initialised"):
    return np.array([t for t, _, k in response.switching.events if k == kind])


def _fmpy_on_grid(result, T):
    """fmpy's rows at the times of ``T`` (it records an event's time twice,
    before and after: the last of each)."""
    keep = np.r_[np.diff(result["time"]) > 0, True]
    rows = result[keep]
    on_grid = np.isin(np.round(rows["time"], 9), np.round(T, 9))
    return rows[on_grid]


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("e", [0.7, 0.5])
def test_the_ball_bounces_at_the_analytic_times(test_fmus, version, e):
    ball = fmu_block(test_fmus["bouncing_ball", version], "ME",
                     params={"e": e})
    T = _grid(3.0, 0.01)
    r = sb.simulate(ball, T)
    assert r.solver["engine"] == "compiled"
    assert r.solver["choice"].startswith("auto: compiled, to locate")
    impacts = _fmu_events(r)
    expected = bounce_times(e=e)
    assert len(impacts) == len(expected)
    # located to 1e-12 relative in time; the trajectory between impacts
    # is a parabola, which RK45 follows exactly
    assert np.max(np.abs(impacts - expected)) < 1e-9
    y = _outputs(ball, r)
    assert y["bounces"][-1] == len(expected)
    assert y["h"][-1] == 0.0 and y["v"][-1] == 0.0          # at rest
    fall = T < expected[0]
    np.testing.assert_allclose(y["h"][fall], 1.0 - 0.5 * 9.81 * T[fall] ** 2,
                               atol=1e-12)
    assert np.all(y["h"] >= 0.0)


@pytest.mark.parametrize("version", VERSIONS)
def test_the_ball_agrees_with_fmpy(test_fmus, version):
    path = test_fmus["bouncing_ball", version]
    ball = fmu_block(path, "ME")
    T = _grid(3.0, 0.01)
    r = sb.simulate(ball, T, **TIGHT)
    # (CVode's impacts at its rtol 1e-10 are 1.5e-9 s off the analytic ones
    # by the seventh; at 1e-12, 2e-11)
    ref = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange",
                            stop_time=3.0, output_interval=0.01,
                            relative_tolerance=1e-12)
    # fmpy's event times: the times it records twice
    twice = ref["time"][:-1][np.diff(ref["time"]) == 0]
    theirs = twice[ref["bounces"][1:][np.diff(ref["time"]) == 0]
                   > ref["bounces"][:-1][np.diff(ref["time"]) == 0]]
    assert np.max(np.abs(_fmu_events(r) - theirs)) < 1e-9
    on_grid = _fmpy_on_grid(ref, T)
    y = _outputs(ball, r)
    for name in ("h", "v"):
        assert np.max(np.abs(y[name] - on_grid[name])) < 1e-8, name
    np.testing.assert_array_equal(y["bounces"], on_grid["bounces"])


@pytest.mark.parametrize("version", VERSIONS)
def test_the_staircase_steps_at_its_time_events(test_fmus, version):
    path = test_fmus["staircase", version]
    stairs = fmu_block(path, "ME", params={"period": 0.3})
    T = _grid(2.0, 0.1)
    r = sb.simulate(stairs, T)
    times = [t for t, cause, _ in r.switching.events
             if cause == "FMU time event"]
    # the steps end exactly at the FMU's nextEventTime
    np.testing.assert_allclose(times, 0.3 * np.arange(1, 7), rtol=1e-15)
    y = _outputs(stairs, r)
    # an output at an event's time is the value after it
    k = np.floor(T / 0.3 + 1e-9)
    np.testing.assert_array_equal(y["count"], k)
    x = 0.3 * k * (k - 1) / 2 + k * (T - 0.3 * k)
    assert np.max(np.abs(y["x"] - x)) < 1e-12
    ref = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange",
                            stop_time=2.0, output_interval=0.1,
                            start_values={"period": 0.3})
    assert np.max(np.abs(_fmpy_on_grid(ref, T)["x"] - y["x"])) < 1e-8


@pytest.mark.parametrize("version", VERSIONS)
def test_a_discrete_input_is_set_in_event_mode_where_it_changes(test_fmus,
                                                                 version):
    """The staircase's count drives the counter's Int32 input k, which the
    counter takes in event mode only: x' = k steps at the staircase's
    time events, and the counter's event follows at the same instant."""
    stairs = fmu_block(test_fmus["staircase", version], "ME", name="stairs",
                       params={"period": 0.25})
    counter = fmu_block(test_fmus["counter", version], "ME", name="counter")
    loop = ct.interconnect(
        [stairs, counter], connections=[["counter.k", "stairs.count"]],
        inplist=["counter.r"], inputs=["r"],
        outlist=["counter.x", "stairs.count"], outputs=["x", "count"])
    T = _grid(1.0, 0.05)
    r = sb.simulate(loop, T, inputs=0.5)
    k = np.floor(T / 0.25 + 1e-9)
    x = 0.25 * k * (k - 1) / 2 + k * (T - 0.25 * k) + 0.5 * T
    assert np.max(np.abs(np.asarray(r.outputs)[0] - x)) < 1e-12
    # the staircase's time events; the counter's input, changed by each,
    # is set in the same event (the diagram's event iteration)
    causes = [(round(t, 12), cause) for t, cause, _ in r.switching.events]
    assert causes == [(0.0, "FMU discrete inputs at the start")] + [
        (round(step, 12), "FMU time event") for step in (0.25, 0.5, 0.75)]


@pytest.mark.parametrize("version", VERSIONS)
def test_an_fmu_that_terminates_ends_the_response_there(test_fmus, version):
    counter = fmu_block(test_fmus["counter", version], "ME",
                        params={"x_stop": 0.45})
    T = _grid(1.0, 0.01)
    # asked for after a step (completedIntegratorStep), ended in the event:
    # at the end of the first step past x = 0.45, which max_step bounds
    r = sb.simulate(counter, T, inputs=np.vstack([np.ones_like(T), 0 * T]),
                    max_step=0.01)
    assert r.success and "ended the simulation at t = " in r.message
    assert 0.45 <= r.terminated_at <= 0.46 + 1e-12
    assert r.time[-1] <= r.terminated_at
    assert r.time.shape[0] < T.shape[0]
    x = np.asarray(r.outputs)[0]
    assert np.all(np.isfinite(x))
    np.testing.assert_allclose(x, r.time, atol=1e-12)


def test_two_instances_run_with_their_own_parameters(test_fmus):
    path = test_fmus["bouncing_ball", 3]
    a = fmu_block(path, "ME", name="a", param_names="a.")
    b = fmu_block(path, "ME", name="b", param_names="b.")
    both = ct.interconnect([a, b], inplist=[], outlist=["a.h", "b.h"],
                           outputs=["ha", "hb"])
    T = _grid(2.0, 0.01)
    r = sb.simulate(both, T, params={"a.e": 0.5, "b.e": 0.7}, **TIGHT)
    impacts = _fmu_events(r)
    # both balls fall from h = 1: their first impacts are one event
    expected = np.unique(np.r_[bounce_times(e=0.5), bounce_times(e=0.7)])
    expected = expected[expected < 2.0]
    assert np.max(np.abs(impacts - expected)) < 1e-9
    for block, e, row in ((a, 0.5, 0), (b, 0.7, 1)):
        alone = fmu_block(path, "ME", params={"e": e})
        h = _outputs(alone, sb.simulate(alone, T, **TIGHT))["h"]
        assert np.max(np.abs(np.asarray(r.outputs)[row] - h)) < 1e-8


@pytest.mark.parametrize("version", VERSIONS)
def test_python_control_refuses_and_names_the_ways(test_fmus,
                                                               version):
    ball = fmu_block(test_fmus["bouncing_ball", version], "ME")
    T = _grid(0.5, 0.01)
    ways = r"engine='compiled'.*dt="
    with pytest.raises(FMUError, match=r"1 event indicator\(s\); python-"
                                       r"control's solvers cannot stop.*"
                                       + ways):
        ct.input_output_response(ball, T, 0, ball.initial_state())
    with pytest.raises(FMUError, match=ways):
        sb.simulate(ball, T, engine="python-control")
    # the sampled block still runs on python-control
    sampled = fmu_block(test_fmus["bouncing_ball", version], "ME", dt=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sb.EngineFallbackWarning)
        assert sb.simulate(sampled, T).success


@pytest.mark.parametrize("version", VERSIONS)
def test_the_pursuer_meets_an_end_stop_in_the_continuous_loop(tmp_path,
                                                               version):
    """The exported plant with a wall in the way of the Fig. 5 pursuer, as
    a continuous ME block: its impacts are located with the loop's sign
    switches, and until the first one the loop is the Python loop's."""
    from smtrack_blocks.fmu import export_plant
    from smtrack_blocks.fmu.crosscheck import SETUPS, SIGNALS

    path = export_plant(tmp_path / f"wall{version}.fmu", fmi_version=version,
                        wall=0.6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        base = sb.dynamic_loop(**SETUPS["fig5"])
        plant = fmu_block(path, "ME", name="plant")
        loop = sb.dynamic_loop(**SETUPS["fig5"], plant=plant,
                               plant_signals=SIGNALS)
    x0 = sb.initial_state(base, xt=[1, 1])
    T = _grid(4.0, 0.01)
    ours, python = (sb.simulate(sys, T, initial_state=x0)
                    for sys in (loop, base))
    i = list(ours.output_labels).index("xp[0]")
    xp, free = np.asarray(ours.outputs)[i], np.asarray(python.outputs)[i]
    assert xp.max() <= 0.6 + 1e-9 < free.max()
    impacts = _fmu_events(ours)
    assert len(impacts) >= 2
    before = T < impacts[0]
    assert np.max(np.abs(xp[before] - free[before])) < 1e-7


@pytest.mark.parametrize("version", VERSIONS)
def test_fixed_steps_are_cut_at_the_ball_s_impacts(test_fmus, version):
    """RK4 on its grid, each step an impact falls in cut there, the
    impact located on the step's Hermite interpolant."""
    ball = fmu_block(test_fmus["bouncing_ball", version], "ME")
    T = _grid(3.0, 0.01)
    r = sb.simulate(ball, T, method="rk4", dt=1e-3)
    assert r.solver["method"] == "rk4"
    # between impacts the fall is a parabola, which RK4 follows exactly
    assert np.max(np.abs(_fmu_events(r) - bounce_times())) < 1e-9
    y = _outputs(ball, r)
    assert y["bounces"][-1] == 7 and y["h"][-1] == 0.0


def test_fixed_steps_end_at_time_events_and_at_the_end(test_fmus):
    """RK4 with the staircase's time events ending steps, and the counter
    it drives (x' = k + r) ending the run after the step that reaches
    x_stop.  (One diagram, FMI 3: each FMU diagram's event loop compiles
    anew, ~12 s; the loop is the same for both versions.)"""
    stairs = fmu_block(test_fmus["staircase", 3], "ME", name="stairs",
                       params={"period": 0.3})
    counter = fmu_block(test_fmus["counter", 3], "ME", name="counter",
                        params={"x_stop": 1.01})
    loop = ct.interconnect(
        [stairs, counter], connections=[["counter.k", "stairs.count"]],
        inplist=["counter.r"], inputs=["r"],
        outlist=["stairs.x", "counter.x"], outputs=["xs", "xc"])
    def analytic(t):
        k = np.floor(t / 0.3 + 1e-9)
        stairs_x = 0.3 * k * (k - 1) / 2 + k * (t - 0.3 * k)
        return stairs_x, stairs_x + 0.5 * t

    T = _grid(2.0, 0.1)
    r = sb.simulate(loop, T, method="rk4", dt=0.01, inputs=0.5)
    # the run ends at the end of the first step where the counter's x
    # reaches x_stop (a step event); the outputs before it stay
    steps = _grid(2.0, 0.01)
    t_stop = steps[np.argmax(analytic(steps)[1] >= 1.01)]
    assert r.success and r.terminated_at == pytest.approx(t_stop, abs=1e-12)
    times = [t for t, cause, _ in r.switching.events
             if cause == "FMU time event"]
    np.testing.assert_allclose(times, 0.3 * np.arange(1, 3), rtol=1e-15)
    kept = T < t_stop - 1e-12
    np.testing.assert_allclose(r.time, T[kept])
    y = np.asarray(r.outputs)
    for row, expected in enumerate(analytic(T[kept])):
        assert np.max(np.abs(y[row] - expected)) < 1e-12


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model, params", [("bouncing_ball", {}),
                                           ("staircase", {"period": 0.3})])
def test_the_co_simulation_face_agrees_with_the_continuous_block(
        test_fmus, version, model, params):
    """The same events inside the FMU's doStep (an exact step): on the
    communication grid, the CS block equals fmpy's CS run and the ME
    block's located events."""
    path = test_fmus[model, version]
    cs = fmu_block(path, "CS", dt=0.01, params=params)
    me = fmu_block(path, "ME", params=params)
    T = _grid(2.0, 0.01)
    ours = _outputs(cs, sb.simulate(cs, T, initial_state=cs.initial_state()))
    continuous = _outputs(me, sb.simulate(me, T, **TIGHT))
    ref = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=2.0,
                            output_interval=0.01, start_values=params)
    for name in ("h", "v") if model == "bouncing_ball" else ("x", "y"):
        assert np.max(np.abs(ours[name] - continuous[name])) < 1e-8, name
        assert np.max(np.abs(ours[name] - ref[name])) < 1e-12, name
    counter = "bounces" if model == "bouncing_ball" else "count"
    np.testing.assert_array_equal(ours[counter], continuous[counter])


@pytest.mark.parametrize("version", VERSIONS)
def test_discrete_inputs_of_every_type_match_the_sampled_block(test_fmus,
                                                               version):
    """Integer, Enumeration and Boolean inputs (set in event mode only) on
    the continuous block give the sampled block's outputs (the same FMU,
    ``dt=``) wherever both have set them (after t = 0)."""
    path = test_fmus["types", version]
    continuous = fmu_block(path, "ME", params={"offset": 5, "gain": 3.0})
    sampled = fmu_block(path, "ME", dt=0.1, params={"offset": 5, "gain": 3.0})
    labels = list(continuous.input_labels)
    # no value at a rounding tie: python-control's interpolation of U
    # rounds a hair off it, and the rounded input then changes
    values = {label: 2.2 + 0.27 * i for i, label in enumerate(labels)}
    values.update({"b": 1.0, "mode": 3.0})
    T = _grid(0.3, 0.1)
    U = np.array([np.full_like(T, values[label]) for label in labels])
    ours = sb.simulate(continuous, T, inputs=U)
    assert [cause for _, cause, _ in ours.switching.events] == [
        "FMU discrete inputs at the start"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sb.EngineFallbackWarning)
        theirs = sb.simulate(sampled, T, inputs=U,
                             initial_state=sampled.initial_state())
    np.testing.assert_array_equal(np.asarray(ours.outputs)[:, 1:],
                                  np.asarray(theirs.outputs)[:, 1:])
