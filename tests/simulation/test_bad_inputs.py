"""Inputs that used to hang or answer silently: each is refused before any
work, with the parameter, its value and the rule in the message."""

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb

LAG = ct.nlsys(lambda t, x, u, p: -x + u, None, inputs=1, states=1,
               outputs=1, name="lag")


@pytest.mark.parametrize("kwargs, error, message", [
    # a hang: 5e11 steps
    ({"max_step": 1e-12}, ValueError,
     r"'max_step' = 1e-12 asks for 5e\+11 steps over 0.5 s; a run may take "
     r"at most 1e\+09"),
    ({"max_step": float("inf")}, ValueError, "'max_step' = inf must be a "
                                             "finite number > 0"),
    # NaN from t = 0, and a tolerance that accepts any step
    ({"rtol": 1e-300}, ValueError, r"'rtol' = 1e-300 must be in \[1e-14, 1\)"),
    ({"rtol": 5}, ValueError, r"'rtol' = 5 must be in \[1e-14, 1\)"),
    # tolerances no fixed step reads
    ({"method": "rk4", "rtol": 1e-6}, ValueError,
     "'rtol' = 1e-06 has no effect: method 'rk4' is a fixed step"),
    ({"engine": "python-control", "rtol": 1e-10, "atol": 1e-12}, ValueError,
     "'rtol' = 1e-10 has no effect: the default method 'rk4' of engine "
     "'python-control'"),
    # a truthy string
    ({"error_estimate": "no"}, TypeError,
     "'error_estimate' = 'no' must be True or False"),
    # an output spacing of 0.25 for dt = 0.3
    ({"dt": 0.3}, ValueError,
     "'dt' = 0.3 does not divide the horizon 0.5: the output spacing would "
     "be 0.25"),
])
def test_simulate_refuses_before_running(kwargs, error, message):
    with pytest.raises(error, match=message):
        sb.simulate(LAG, 0.5, **kwargs)


def test_a_numpy_integer_step_is_a_step():
    response = sb.simulate(LAG, 2.0, dt=np.int64(1), method="rk4")
    assert response.time.tolist() == [0.0, 1.0, 2.0]


def test_an_initial_state_of_the_wrong_shape_is_not_flattened():
    loop = sb.kinematic_loop()          # 4 states
    with pytest.raises(ValueError, match=r"initial_state has shape \(2, 2\)"):
        sb.simulate(loop, 0.5, initial_state=np.zeros((2, 2)))


def test_a_dimension_is_bounded():
    with pytest.raises(ValueError, match="dimension n = 1000000000 must be "
                                         "an integer from 1 to 10000"):
        sb.distance(n=10**9)


def test_capture_time_needs_one_distance_per_time():
    with pytest.raises(ValueError, match=r"t has shape \(3,\) and d \(2,\)"):
        sb.metrics.capture_time([0.0, 1.0, 2.0], [1.0, 0.0], 0.1)


@pytest.fixture(scope="module")
def run():
    return sb.simulate(sb.kinematic_loop(), 2.0, initial_state=sb.initial_state(
        sb.kinematic_loop(), xt=[1.0, 1.0]), error_estimate=False)


@pytest.mark.parametrize("kwargs, error, message", [
    ({"window": 1e-6}, ValueError, "'window' = 1e-06 is shorter than one "
                                   "output spacing"),
    ({"delta": -1.0}, ValueError, "'delta' = -1.0 must be a finite number"),
    ({"delta": float("nan")}, ValueError, "'delta' = nan must be a finite"),
    ({"s_tol": -1e-2}, ValueError, "'s_tol' = -0.01 must be a finite"),
])
def test_summary_refuses_settings_that_would_answer_silently(run, kwargs,
                                                            error, message):
    with pytest.raises(error, match=message):
        sb.metrics.summary(run, **kwargs)


def test_summary_of_something_else_names_what_it_takes():
    with pytest.raises(TypeError, match="must be a control.TimeResponseData"):
        sb.metrics.summary("not a response")


def test_a_loop_without_inputs_plots_its_outputs(run):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # python-control's plot with its options: no input panels
    plot = run.plot(plot_inputs=False)
    assert len(plot.axes.flat) == run.noutputs
    # without options: a panel per vector signal, the positions together
    grouped = run.plot()
    titles = [ax.get_ylabel() for ax in grouped.axes.flat]
    assert titles[:3] == ["position [m]", "distance [m]", "grad"]
    assert len(grouped.axes[0, 0].lines) == 4       # xp[0..1], xt[0..1]
    assert "kinematic_loop" in grouped.figure.get_suptitle()
    plt.close("all")


def test_a_step_response_plots_its_input_and_output():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    response = sb.simulate(LAG, 1.0, 1.0, error_estimate=False)
    plot = response.plot()
    assert [ax.get_ylabel() for ax in plot.axes.flat] == ["input u", "y"]
    assert isinstance(response, ct.TimeResponseData)
    plt.close("all")


def _user_block(update, name, params=None):
    return ct.nlsys(update, None, inputs=1, states=1, outputs=1, name=name,
                    params=params or {})


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
@pytest.mark.parametrize("update, error, message", [
    # all-NaN outputs and "the loop diverged" before
    (lambda t, x, u, p: None, ValueError,
     r"block 'user': its update function '<lambda>' at t = 0, x = \[0.0\] "
     r"returned None; it must return 1 value"),
    # the extras were dropped
    (lambda t, x, u, p: np.array([1.0, 2.0, 3.0]), ValueError,
     r"returned 3 value\(s\); the block has 1 state derivative"),
    # a bare IndexError
    (lambda t, x, u, p: np.array([u[3]]), IndexError,
     r"block 'user'.*reads past its signals .*it has 1 input\(s\) "
     r"\['u\[0\]'\]"),
    # 'nan must be finite' for a parameter nobody gave
    (lambda t, x, u, p: np.array([-p["k"] * x[0]]), ValueError,
     r"reads parameter 'k', which is missing.*give params=\{'k': \.\.\.\}"),
])
def test_a_users_block_is_named_with_its_mistake(engine, update, error,
                                                 message):
    if engine == "compiled":
        pytest.importorskip("numba")
    with pytest.raises(error, match=message):
        sb.simulate(_user_block(update, "user"), 1.0, engine=engine)


def test_a_block_that_fails_only_on_some_values_is_left_to_the_run():
    # log of a zero input at the probe: the run itself decides
    import math

    block = _user_block(lambda t, x, u, p: np.array(
        [math.log(u[0]) - x[0]]), "logarithm")
    response = sb.simulate(block, 0.1, 1.0, engine="python-control",
                           error_estimate=False)
    assert np.isfinite(response.outputs).all()


def test_a_reference_over_other_times_is_refused(run):
    shorter = sb.simulate(sb.kinematic_loop(), 1.0, X0=sb.initial_state(
        sb.kinematic_loop(), xt=[1.0, 1.0]), error_estimate=False)
    # it used to be the error estimate, and the warning blamed the tolerance
    with pytest.raises(ValueError, match=r"'reference' covers \[0, 1\] s; "
                                         r"the response covers \[0, 2\] s"):
        sb.metrics.summary(run, window=0.5, reference=shorter)


def test_u_max_below_the_braking_force_is_refused():
    with pytest.raises(ValueError, match=r"'u_max' = 0.5 is below the speed "
                                         r"limit's braking force sqrt\(n\) "
                                         r"fbar = 1.41421"):
        sb.dynamic_loop(u_max=0.5, v_max=1.0)


@pytest.mark.parametrize("obstacle, message", [
    ((["a", 0.0], 1.0, 0.5), r"obstacle 0 centre = \['a', 0.0\] must be a "
                             r"number"),
    (([1.0, 0.0], "big", 0.5), r"'obstacle 0 magnitude' = 'big' must be a "
                               r"number, not str"),
])
def test_obstacle_strings_are_named(obstacle, message):
    with pytest.raises(TypeError, match=message):
        sb.dynamic_loop(obstacles=[obstacle])


@pytest.mark.parametrize("seed", ["x", -1, 1.5])
def test_a_seed_numpy_would_refuse_is_named(seed):
    with pytest.raises(ValueError, match=r"parameter 'seed' = .* must be an "
                                         r"integer >= 0"):
        sb.random_target(seed=seed)


def test_batch_rows_without_a_key_show_the_default_they_ran_with():
    loop = sb.kinematic_loop()
    table = sb.simulate_batch(loop, [{"alpha": 0.1}, {"beta": 3.0}],
                              horizon=0.1, window=0.05, progress=False,
                              error_estimate=False)
    # NaN before, although the runs used the defaults
    assert table["alpha"].tolist() == [0.1, loop.params["alpha"]]
    assert table["beta"].tolist() == [loop.params["beta"], 3.0]


def test_a_batch_takes_timepts_or_horizon_not_both():
    with pytest.raises(TypeError, match="give 'timepts' or 'horizon', not "
                                        "both"):
        sb.simulate_batch(sb.kinematic_loop(), [{"alpha": 0.1}],
                          timepts=np.linspace(0.0, 1.0, 11), horizon=1.0)


def test_an_error_inside_a_users_block_says_which_block_when_and_where():
    def update(t, x, u, p):
        if t > 0.5:
            raise RuntimeError("the user's own error")
        return -x + u

    late = ct.nlsys(update, None, inputs=1, states=1, outputs=1,
                    name="fails_late")
    gain = ct.ss([], [], [], [[1.0]], inputs="e", outputs="y", name="gain")
    loop = ct.interconnect([late, gain],
                           connections=[["gain.e", "fails_late.y[0]"]],
                           inplist=["fails_late.u[0]"], outlist=["gain.y"],
                           name="loop")
    with pytest.raises(RuntimeError, match="the user's own error") as err:
        sb.simulate(loop, 1.0, 1.0, engine="python-control",
                    error_estimate=False)
    note, = err.value.__notes__
    assert note.startswith("in block 'fails_late', its update function, at "
                           "t = 0.5")
    assert "with x = [" in note


def _fails_late(t, x, u, p):
    if x[0] > 0.5:
        raise RuntimeError("the user's own error")
    return [1.0]


FAILS_LATE = ct.nlsys(_fails_late, None, states=1, outputs=["distance"],
                      name="fails_late")


@pytest.mark.parametrize("kwargs, where", [
    # a cfunc called from C: numba reports the exception and goes on
    ({}, "raised in the compiled engine's adaptive run, at a time t <= "),
    # an njit kernel: the exception comes out, named by its rewritten copy
    ({"method": "rk4", "dt": 0.01}, None),
])
def test_a_users_exception_on_the_compiled_engine_ends_the_run_named(
        kwargs, where, recwarn):
    with pytest.raises(RuntimeError, match="the user's own error") as err:
        sb.simulate(FAILS_LATE, np.linspace(0.0, 2.0, 21), engine="compiled",
                    error_estimate=False, **kwargs)
    notes = err.value.__notes__
    assert notes[-1] == ("in block 'fails_late', its update function "
                         "'_fails_late', on the compiled engine; "
                         "engine='python-control' names the time and state")
    if where:
        assert notes[0].startswith(where)
        assert 0.5 <= float(notes[0].rsplit("<= ", 1)[1]) <= 2.0
    # nothing was reported as unraisable and left behind
    assert not [w for w in recwarn if "unraisable" in str(w.message).lower()]


def _grows_late(t, x, u, p):
    if x[0] > 0.5:
        raise RuntimeError("the user's own error")
    return [p.get("k", 1.0)]


@pytest.mark.parametrize("method, lanes", [
    ("RK45", False), ("rk4", False),
    # the lanes of a parallel kernel: numba reports a SystemError over it
    ("rk4", True)])
def test_a_users_exception_in_a_batch_is_raised_named(method, lanes):
    grows = ct.nlsys(_grows_late, None, states=1, outputs=["distance"],
                     params={"k": 1.0}, name="grows")
    dt = {"dt": 0.01} if method == "rk4" else {}
    with pytest.raises(RuntimeError, match="the user's own error") as err:
        sb.simulate_batch(grows, [{"k": 1.0 + i / 10} for i in range(20)],
                          horizon=2.0, window=1.0, method=method,
                          error_estimate=False, lanes=lanes, **dt)
    assert err.value.__notes__[-1] == (
        "in block 'grows', its update function '_grows_late', on the "
        "compiled engine; engine='python-control' names the time and state")


def test_obstacle_parameters_on_a_loop_without_obstacles_are_refused():
    # a value broadcast to shape (0,) used to be dropped without a word
    with pytest.raises(sb.errors.ParameterError,
                       match=r"'obstacle_magnitudes' = array\(\[1\.\]\) has "
                             r"no entries to set.*give the builder "
                             r"obstacles="):
        sb.simulate(sb.kinematic_loop(), 0.1,
                    params={"obstacle_magnitudes": [1.0]})


def test_strings_in_an_initial_state_or_a_capture_radius_are_named():
    with pytest.raises(TypeError, match=r"parameter 'xt' = \['a', 1\] must "
                                        r"be a number"):
        sb.initial_state(sb.kinematic_loop(), xt=["a", 1])
    with pytest.raises(TypeError, match=r"parameter 'delta' = '0.1' must be "
                                        r"a number, not str"):
        sb.metrics.capture_time([0.0, 1.0], [1.0, 0.0], "0.1")


@pytest.mark.parametrize("kwargs, error, message", [
    ({"timepts": 1e-4}, ValueError,
     r"'timepts' = 0.0001 is a horizon shorter than one output spacing "
     r"dt = 0.001"),
    ({"timepts": 0.1, "engine": 3}, ValueError,
     r"'engine' = 3 must be one of \['auto', 'python-control', "
     r"'compiled'\]"),
])
def test_a_horizon_below_dt_and_a_non_string_engine_are_named(kwargs, error,
                                                              message):
    with pytest.raises(error, match=message):
        sb.simulate(LAG, **kwargs)


def test_step_response_needs_its_time_points():
    with pytest.raises(TypeError, match=r"step_response\(\) needs timepts "
                                        r"\(or T\)"):
        sb.step_response(LAG)


def test_a_run_setup_that_is_not_one_is_named():
    class Odd:
        def run_setup(self):
            return {"system": LAG}

    with pytest.raises(TypeError, match=r"Odd.run_setup\(\) returned .*; it "
                                        r"must return a RunSetup"):
        sb.simulate(Odd())


def _gain_block(name, k):
    return ct.nlsys(None, lambda t, x, u, p: [p["k"] * u[0]], inputs=1,
                    outputs=1, params={"k": k}, name=name)


def test_two_blocks_with_one_parameter_name_warn_unless_the_run_sets_it():
    chain = ct.interconnect([_gain_block("first", 1.0),
                             _gain_block("second", 2.0)],
                            connections=[["second.u[0]", "first.y[0]"]],
                            inplist=["first.u[0]"], outlist=["second.y[0]"],
                            name="chain")
    with pytest.warns(UserWarning, match=r"parameter 'k' has default 1.0 in "
                                         r"block 'first' and 2.0 in block "
                                         r"'second'"):
        sb.simulate(chain, 0.1, 1.0, engine="python-control",
                    error_estimate=False)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb.simulate(chain, 0.1, 1.0, params={"k": 3.0},
                    engine="python-control", error_estimate=False)
