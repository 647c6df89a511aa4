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

    plot = run.plot()              # python-control's plot, no input panel
    assert len(plot.axes.flat) == run.noutputs
    plt.close("all")
