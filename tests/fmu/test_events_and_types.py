"""FMUs with events and every variable type, as blocks: the test FMUs of
``testmodels`` (C, over the project's FMI layer) against their analytic
answers and against ``fmpy.simulate_fmu`` at matched settings."""

import copy
import warnings

import numpy as np
import pytest
from conftest import bounce_times

import smtrack_blocks as sb
from smtrack_blocks.compiled import UnsupportedBlockError
from smtrack_blocks.fmu import FMUError, fmu_block

fmpy = pytest.importorskip("fmpy")

# several seconds each (FMU runs, compiles): pytest -m "not slow" leaves
# them out of the quick loop
pytestmark = [pytest.mark.filterwarnings(
    "ignore::smtrack_blocks.EngineFallbackWarning"), pytest.mark.slow]

VERSIONS = [2, 3]


def _grid(stop, h):
    return np.arange(0.0, stop + 1e-9, h)


def _outputs(block, response):
    return dict(zip(block.output_labels, np.asarray(response.outputs)))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("e", [0.7, 0.5])
def test_the_ball_bounces_at_the_analytic_times(test_fmus, version, e):
    ball = fmu_block(test_fmus["bouncing_ball", version], "ME", dt=0.01,
                     params={"e": e})
    T = _grid(3.0, 0.01)
    r = sb.simulate(ball, T, initial_state=ball.initial_state())
    assert r.solver["engine"] == "python-control"
    # the impacts; leaving the floor (h = 0 -> h > 0) is an event too
    located = np.array([e.time for e in ball.events
                        if e.kind == "state" and e.states_changed])
    expected = bounce_times(e=e)
    assert len(located) == len(expected)
    # bisection to 1e-12 relative; the error of each bounce carries over
    assert np.max(np.abs(located - expected)) < 1e-10
    y = _outputs(ball, r)
    assert y["bounces"][-1] == len(expected)
    assert y["h"][-1] == 0.0 and y["v"][-1] == 0.0          # at rest
    # before the first bounce: the free fall
    fall = T < expected[0]
    np.testing.assert_allclose(y["h"][fall], 1.0 - 0.5 * 9.81 * T[fall] ** 2,
                               atol=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_the_ball_agrees_with_fmpy(test_fmus, version):
    path = test_fmus["bouncing_ball", version]
    ball = fmu_block(path, "ME", dt=0.01)
    T = _grid(3.0, 0.01)
    y = _outputs(ball, sb.simulate(ball, T, initial_state=ball.initial_state()))
    ref = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange",
                            stop_time=3.0, output_interval=0.01,
                            relative_tolerance=1e-10)
    # fmpy records an event's time twice (before and after): keep the
    # samples on the grid, the last of each time
    keep = np.r_[np.diff(ref["time"]) > 0, True]
    t_ref = ref["time"][keep]
    on_grid = np.isin(np.round(t_ref, 9), np.round(T, 9))
    for name in ("h", "v"):
        theirs = ref[name][keep][on_grid]
        assert np.max(np.abs(y[name] - theirs)) < 1e-7, name
    np.testing.assert_array_equal(y["bounces"], ref["bounces"][keep][on_grid])


@pytest.mark.parametrize("version", VERSIONS)
def test_the_staircase_steps_at_its_time_events(test_fmus, version):
    path = test_fmus["staircase", version]
    stairs = fmu_block(path, "ME", dt=0.1, params={"period": 0.3})
    T = _grid(2.0, 0.1)
    y = _outputs(stairs, sb.simulate(stairs, T, initial_state=stairs.initial_state()))
    # (python-control also steps from the last point: to 2.1)
    times = [e.time for e in stairs.events
             if e.kind == "time" and e.time <= 2.0]
    np.testing.assert_allclose(times, 0.3 * np.arange(1, 7), rtol=1e-14)
    k = np.floor(T / 0.3 + 1e-9)
    np.testing.assert_array_equal(y["count"], k)
    x = 0.3 * k * (k - 1) / 2 + k * (T - 0.3 * k)
    assert np.max(np.abs(y["x"] - x)) < 1e-12
    ref = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange",
                            stop_time=2.0, output_interval=0.1,
                            start_values={"period": 0.3})
    keep = np.r_[np.diff(ref["time"]) > 0, True]
    assert np.max(np.abs(ref["x"][keep] - y["x"])) < 1e-9


@pytest.mark.parametrize("version", VERSIONS)
def test_a_discrete_input_is_set_in_event_mode(test_fmus, version):
    counter = fmu_block(test_fmus["counter", version], "ME", dt=0.1)
    T = _grid(1.0, 0.1)
    k = np.where(T < 0.5, 1.0, 3.0)
    r = sb.simulate(counter, T, initial_state=counter.initial_state(),
                    inputs=np.vstack([k, np.full_like(T, 0.25)]))
    x = np.where(T <= 0.5, 1.25 * T, 0.625 + 3.25 * (T - 0.5))
    assert np.max(np.abs(np.asarray(r.outputs)[0] - x)) < 1e-12
    assert [(round(e.time, 9), e.kind) for e in counter.events] == [
        (0.0, "discrete input"), (0.5, "discrete input")]


# the kernel's loop is the same for both versions: FMI 2 there is enough
# (each FMU kernel compiles anew: it calls its instance by address)
@pytest.mark.parametrize("version, interface, engine", [
    (2, "ME", "auto"), (3, "ME", "auto"), (2, "CS", "python-control"),
    (3, "CS", "python-control"), (2, "CS", "compiled")])
def test_an_fmu_that_terminates_ends_the_run_cleanly(test_fmus, version,
                                                     interface, engine):
    counter = fmu_block(test_fmus["counter", version], interface, dt=0.1,
                        params={"x_stop": 0.45})
    T = _grid(1.0, 0.1)
    # FMI 3's terminateSimulation flag lives in the kernel's call: there
    # the run just stops
    says = "terminated the simulation" if engine != "compiled" or \
        version == 2 else "non-finite"
    with pytest.warns(RuntimeWarning, match=says):
        r = sb.simulate(counter, T, initial_state=counter.initial_state(), engine=engine,
                        inputs=np.vstack([np.ones_like(T), 0 * T]))
    x = np.asarray(r.outputs)[0]
    # x = t reaches 0.45 in the step from 0.4 to 0.5: kept up to 0.4
    np.testing.assert_allclose(x[:5], T[:5], atol=1e-12)
    assert np.all(np.isnan(x[5:]))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_every_variable_type_crosses_as_floats(test_fmus, version, interface):
    block = fmu_block(test_fmus["types", version], interface, dt=0.1,
                      params={"offset": 5, "gain": 3.0})
    labels = list(block.input_labels)
    if version == 3:
        assert labels[-5:] == ["vec[0]", "vec[1]", "vec[2]", "ivec[0]",
                               "ivec[1]"]
        assert "uint64_out" in block.output_labels
    values = {label: 2.0 + 0.25 * i for i, label in enumerate(labels)}
    values.update({"b": 1.0, "mode": 3.0})
    T = _grid(0.3, 0.1)
    U = np.array([np.full_like(T, values[label]) for label in labels])
    # (the kernel's typed calls are compared with these in
    # test_typed_signals_run_in_the_kernel_and_events_fall_back)
    y = {k: v[-1] for k, v in _outputs(
        block, sb.simulate(block, T, initial_state=block.initial_state(), inputs=U,
                           engine="python-control")).items()}
    total = 0.0
    for label in labels:
        v = values[label]
        out = label.replace("[", "_out[") if "[" in label else label + "_out"
        name = label.split("[")[0]
        if name in ("x", "vec"):
            assert y[out] == 3.0 * v
        elif name == "f32":
            assert y[out] == pytest.approx(3.0 * v, rel=1e-7)   # Float32
        elif name == "b":
            assert y[out] == 0.0                     # flip: not true
            total += 1.0
        elif name == "mode":
            assert y[out] == 3.0
            total += 3.0
        else:                                        # integers: rounded
            assert y[out] == np.rint(v) + 5
            total += np.rint(v)
    assert y["total"] == total
    # against fmpy with the same (rounded) values as start values
    if interface == "CS":
        start = {}
        for label in labels:
            name = label.split("[")[0]
            if "[" not in label:
                start[name] = values[label] if name in ("x", "f32") else \
                    int(np.rint(values[label]))
        start["b"] = True
        ref = fmpy.simulate_fmu(str(test_fmus["types", version]),
                                fmi_type="CoSimulation", stop_time=0.1,
                                output_interval=0.1, start_values={
                                    **{k: v for k, v in start.items()},
                                    "offset": 5, "gain": 3.0})
        for name in ("x_out", "int32_out", "b_out", "mode_out"):
            assert float(ref[name][-1]) == y[name]


@pytest.mark.parametrize("version", VERSIONS)
def test_values_an_integer_type_cannot_take_are_named(test_fmus, version):
    block = fmu_block(test_fmus["types", version], "CS", dt=0.1)
    T = _grid(0.2, 0.1)
    U = np.zeros((block.ninputs, len(T)))
    U[list(block.input_labels).index("int32")] = 3e9
    with pytest.raises(ValueError, match=r"'int32' = 3000000000.0 is outside "
                                         r"the range of its FMU type int32"):
        sb.simulate(block, T, initial_state=block.initial_state(), inputs=U,
                    engine="python-control")
    if version == 3:
        return        # one kernel compile is enough (FMU kernels are not
        #               cached: they call their instance by address)
    # the kernel stops the run there (NaN) and says why
    with pytest.warns(RuntimeWarning, match="outside its type's range"):
        r = sb.simulate(block, T, initial_state=block.initial_state(), inputs=U,
                        engine="compiled")
    assert np.all(np.isnan(np.asarray(r.outputs)[:, 1:]))


@pytest.mark.parametrize("version", VERSIONS)
def test_string_parameters_go_through_start_and_are_refused_in_params(
        test_fmus, version):
    path = test_fmus["types", version]
    assert "label" not in fmu_block(path, "CS", dt=0.1).params
    fmu_block(path, "CS", dt=0.1, start={"label": "other"})
    with pytest.raises(TypeError, match=r"'label' is a String variable.*"
                                        r"start=\{'label'"):
        fmu_block(path, "CS", dt=0.1, params={"label": "other"})


def test_clocks_are_refused_by_name(test_fmus, tmp_path):
    import zipfile

    source = test_fmus["types", 3]
    target = tmp_path / "clocked.fmu"
    with zipfile.ZipFile(source) as a, zipfile.ZipFile(target, "w") as b:
        for item in a.infolist():
            data = a.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"</ModelVariables>", b'<Clock name="tick"'
                                    b' valueReference="99" causality="input"'
                                    b' intervalVariability="triggered"/>'
                                    b"</ModelVariables>")
            b.writestr(item, data)
    with pytest.raises(FMUError, match=r"Clock variables \['tick'\].*not "
                                       r"supported"):
        fmu_block(target, "CS", dt=0.1)


@pytest.mark.parametrize("version", VERSIONS)
def test_typed_signals_run_in_the_kernel_and_events_fall_back(test_fmus,
                                                              version):
    types = fmu_block(test_fmus["types", version], "CS", dt=0.1,
                      params={"offset": 3})
    T = _grid(0.5, 0.1)
    U = np.array([np.full_like(T, 1.75 + 0.5 * i) * (-1) ** i
                  for i in range(types.ninputs)])
    U[list(types.input_labels).index("mode")] = 2.0
    for name in ("uint8", "uint16", "uint32", "uint64"):
        if name in types.input_labels:
            U[list(types.input_labels).index(name)] = 7.5   # rint: 8
    with warnings.catch_warnings():
        warnings.simplefilter("error", sb.EngineFallbackWarning)
        ours = sb.simulate(types, T, initial_state=types.initial_state(), inputs=U)
    assert ours.solver["engine"] == "compiled"
    theirs = sb.simulate(types, T, initial_state=types.initial_state(), inputs=U,
                         engine="python-control")
    np.testing.assert_array_equal(ours.outputs, theirs.outputs)
    # the event block integrates with scipy: python-control, by name
    ball = fmu_block(test_fmus["bouncing_ball", version], "ME", dt=0.01)
    why = "communication points with scipy"
    with pytest.raises(UnsupportedBlockError, match=why):
        sb.simulate(ball, _grid(0.1, 0.01), initial_state=ball.initial_state(),
                    engine="compiled")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert sb.choose_engine(ball) == "python-control"
    assert any(why in str(w.message) for w in caught)


def test_a_copy_of_a_sampled_me_block_owns_its_instance(test_fmus):
    ball = fmu_block(test_fmus["bouncing_ball", 3], "ME", dt=0.01,
                     params={"e": 0.5}, integrator={"method": "RK45",
                                                    "rtol": 1e-9})
    twin = copy.copy(ball)
    assert twin._inst is not ball._inst and twin.params["e"] == 0.5
    assert twin._stepper_options == ball._stepper_options
    del ball
    T = _grid(1.0, 0.01)
    r = sb.simulate(twin, T, initial_state=twin.initial_state())
    assert np.asarray(r.outputs)[2][-1] == 2          # bounces by t = 1
    with pytest.raises(ValueError, match="method = 'Euler' must name"):
        fmu_block(test_fmus["bouncing_ball", 3], "ME", dt=0.01,
                  integrator={"method": "Euler"})
    with pytest.raises(ValueError, match=r"rtol = -1.0 must be finite and "
                                         r"> 0"):
        fmu_block(test_fmus["bouncing_ball", 3], "ME", dt=0.01,
                  integrator={"rtol": -1.0})
    with pytest.raises(ValueError, match=r"start value for 'vec' has shape "
                                         r"\(2,\); the variable has shape "
                                         r"\(3,\)"):
        fmu_block(test_fmus["types", 3], "CS", dt=0.1,
                  start={"vec": [1.0, 2.0]})


@pytest.mark.parametrize("version", VERSIONS)
def test_the_pursuer_meets_an_end_stop_in_the_closed_loop(tmp_path, version):
    """The exported plant with a wall in the way of the Fig. 5 pursuer, as
    a sampled ME block, against its Python twin (solve_ivp with terminal
    events: ``end_stop_step``) in the same sampled loop."""
    from smtrack_blocks.blocks.rates import sampled_loop
    from smtrack_blocks.blocks.sampled import end_stop_step
    from smtrack_blocks.fmu import export_plant

    path = export_plant(tmp_path / f"wall{version}.fmu", fmi_version=version,
                        wall=0.6)
    with pytest.raises(FMUError, match="Co-Simulation"):
        fmu_block(path, "CS", dt=0.01)
    dt = 0.01
    base = sb.dynamic_loop(mu=0.1, gamma_t=2.0)
    plant = fmu_block(path, "ME", dt=dt, name="plant")
    fmu_loop = sampled_loop(base, dt, replace={"plant": plant})
    python_loop = sampled_loop(base, dt, steps={"plant": end_stop_step(0.6)})
    x0 = sb.initial_state(base, xt=[1, 1])
    T = _grid(4.0, dt)
    a, b = sb.simulate(fmu_loop, T, initial_state=x0), sb.simulate(python_loop, T, initial_state=x0)
    i = list(a.output_labels).index("xp[0]")
    ours, theirs = (np.asarray(r.outputs)[i:i + 2] for r in (a, b))
    assert ours[0].max() <= 0.6 + 1e-12 and theirs[0].max() <= 0.6 + 1e-12
    impacts = [e for e in plant.events if e.kind == "state"
               and e.states_changed]
    assert len(impacts) >= 3                   # it bounces, then rests
    # two integrators and two root finders (bisection to 1e-12 here,
    # brentq there) on one hybrid system: they agree to ~1e-6
    assert np.max(np.abs(ours - theirs)) < 1e-5


def _fmu_time(block) -> float:
    """The instance's own time (the test models report it)."""
    import ctypes

    inst = block._inst
    if inst.version == 3:
        return inst.fmu.getFloat64([0])[0]        # the independent variable
    value = ctypes.c_double()
    inst.fn["fmi2GetRealStatus"](inst.component, 2, ctypes.byref(value))
    return value.value                            # fmi2LastSuccessfulTime


@pytest.mark.parametrize("version, interface, engine", [
    (2, "CS", "python-control"), (3, "CS", "python-control"),
    (2, "ME", "auto"), (3, "ME", "auto"), (3, "CS", "compiled")])
def test_no_step_is_made_past_the_horizon(test_fmus, version, interface,
                                          engine):
    # both engines' loops reach the last point (python-control also
    # updates there and drops it); a step from t = 1.0 would end this
    # FMU's simulation
    counter = fmu_block(test_fmus["counter", version], interface, dt=0.1,
                        params={"x_stop": 1.05})
    T = _grid(1.0, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = sb.simulate(counter, T, initial_state=counter.initial_state(), engine=engine,
                        inputs=np.vstack([np.ones_like(T), 0 * T]))
    np.testing.assert_allclose(np.asarray(r.outputs)[0], T, atol=1e-12)
    if interface == "CS":
        assert _fmu_time(counter) == pytest.approx(1.0, abs=1e-12)
    else:        # python-control's face counts its steps
        assert counter._steps == 10
    assert counter._horizon is None           # only for that run


def test_array_dimensions_and_the_rounding_rules():
    from types import SimpleNamespace as NS

    from smtrack_blocks.fmu.ports import start_value, to_fmi, variable_shape

    size = NS(valueReference=7, start="3", name="n")
    matrix = NS(name="m", start="1 2 3 4 5 6", type="Float64",
                valueReference=8,
                dimensions=[NS(start="2", valueReference=None),
                            NS(start=None, valueReference=7)])
    description = NS(modelVariables=[size, matrix])
    assert variable_shape(description, matrix) == (2, 3)
    np.testing.assert_array_equal(start_value(matrix, (2, 3)),
                                  [[1, 2, 3], [4, 5, 6]])
    assert start_value(NS(start="true", type="Boolean"), ()) == 1.0
    np.testing.assert_array_equal(
        to_fmi([2.5, 3.5, -0.5, 1.2], np.int32, list("abcd")), [2, 4, 0, 1])
    np.testing.assert_array_equal(to_fmi([0.0, -2.0, 1e-300], np.bool_,
                                         list("abc")), [False, True, True])
    with pytest.raises(ValueError, match=r"'b' = nan cannot be written"):
        to_fmi([1.0, np.nan], np.int8, ["a", "b"])
    with pytest.raises(ValueError, match=r"'a' = -1.0 is outside the range "
                                         r"of its FMU type uint8 \[0, 255\]"):
        to_fmi([-1.0], np.uint8, ["a"])
    dangling = NS(name="d", valueReference=9,
                  dimensions=[NS(start=None, valueReference=99)])
    with pytest.raises(FMUError, match="value reference 99, which has no "
                                       "start value"):
        variable_shape(description, dangling)


def test_a_repeated_step_restores_the_steppers_knowledge_with_the_fmu(
        test_fmus):
    # python-control's face may step twice from one point (other inputs):
    # the FMU state is restored, and so must be what the stepper knows
    counter = fmu_block(test_fmus["counter", 3], "ME", dt=0.1)
    counter._update_params({})
    x0 = counter.initial_state()
    counter._update_params({})
    first = counter._rhs(0.0, x0, np.array([1.0, 0.0]))
    again = counter._rhs(0.0, x0, np.array([3.0, 0.0]))     # restored
    then = counter._rhs(0.1, again, np.array([3.0, 0.0]))
    assert (first[0], again[0], then[0]) == pytest.approx((0.1, 0.3, 0.6))
    assert [e.kind for e in counter.events] == ["discrete input"]


@pytest.mark.parametrize("version", VERSIONS)
def test_the_default_initial_state_follows_the_runs_parameters(test_fmus,
                                                               version):
    # the types model's Int32 output starts at its input plus 'offset'
    types = fmu_block(test_fmus["types", version], "CS", dt=0.1)
    T = _grid(0.3, 0.1)
    default = types.initial_state()
    moved = types.initial_state(params={"offset": 7})
    assert np.any(moved != default)
    runs = [sb.simulate(types, T, params={"offset": 7}, engine=engine)
            for engine in ("compiled", "python-control")]
    for run in runs:
        np.testing.assert_array_equal(np.asarray(run.states)[:, 0], moved)
    np.testing.assert_array_equal(runs[0].outputs, runs[1].outputs)
    # what was run before does not count
    np.testing.assert_array_equal(types.initial_state(), default)
    plain = sb.simulate(types, T)
    np.testing.assert_array_equal(np.asarray(plain.states)[:, 0], default)
    # a given initial state of other parameters is refused, with the way
    with pytest.raises(ValueError, match=r"with this run's parameters.*"
                                         r"X0=block.initial_state\(params="):
        sb.simulate(types, T, initial_state=default, params={"offset": 7})


@pytest.mark.parametrize("version", VERSIONS)
def test_an_fmu_that_ends_the_run_early_says_so(test_fmus, version):
    counter = fmu_block(test_fmus["counter", version], "CS", dt=0.1,
                        params={"x_stop": 0.55})
    T = _grid(1.0, 0.1)
    with pytest.warns(RuntimeWarning, match="the FMU terminated"):
        run = sb.simulate(counter, T, [1.0, 0.0], engine="python-control")
    assert not run.success
    assert run.message == ("counter: the FMU terminated the simulation at "
                           "t = 0.5; the rows after that are NaN")
    assert counter.terminated_at == pytest.approx(0.5)
    # the compiled engine says so (FMI 2), or what can stop it (FMI 3)
    with pytest.warns(RuntimeWarning, match="the FMU terminated the "
                                            "simulation|an FMU that asks to "
                                            "terminate"):
        compiled = sb.simulate(counter, T, [1.0, 0.0], engine="compiled")
    assert not compiled.success
    np.testing.assert_array_equal(compiled.outputs, run.outputs)
    # and a run that ends before the FMU does is a success
    short = sb.simulate(counter, _grid(0.5, 0.1), [1.0, 0.0],
                        engine="python-control")
    assert short.success and counter.terminated_at is None
