"""Step responses of the FMU plant against the analytic solution (1e-8)."""

import control as ct
import numpy as np
import pytest

from smtrack_blocks.fmu import fmu_block

CASE = {"mass": 2.0, "damping": 0.3, "disturbance_amplitude[0]": 0.7,
        "disturbance_frequency[0]": 1.3, "disturbance_phase[0]": 0.4}
U = 1.5
T = np.linspace(0.0, 3.0, 301)          # CS: the step points, h = 0.01


def expected(analytic):
    return analytic(T, 0.5, -0.2, U, 2.0, 0.3, 0.7, 1.3, 0.4)


def inputs():
    return np.vstack([np.full_like(T, U), np.zeros_like(T)])


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_step(fmus, version, analytic):
    block = fmu_block(fmus[version], "ME", params=CASE)
    r = ct.input_output_response(
        block, T, inputs(), [0.5, 0.0, -0.2, 0.0], t_eval=T,
        solve_ivp_method="DOP853",
        solve_ivp_kwargs=dict(rtol=1e-13, atol=1e-14))
    x, v = expected(analytic)
    assert np.abs(r.outputs[0] - x).max() < 1e-8
    assert np.abs(r.outputs[2] - v).max() < 1e-8


@pytest.mark.parametrize("version", [2, 3])
def test_co_simulation_step_is_exact_at_step_points(fmus, version, analytic):
    block = fmu_block(fmus[version], "CS", dt=0.01, params=CASE)
    r = ct.input_output_response(block, T, inputs(), [0.5, 0.0, -0.2, 0.0])
    x, v = expected(analytic)
    assert np.abs(r.outputs[0] - x).max() < 1e-8
    assert np.abs(r.outputs[2] - v).max() < 1e-8


@pytest.mark.parametrize("damping, freq", [(0.0, 0.0), (0.0, 1e-6),
                                           (1e-7, 1e-5), (5.0, 1e-4),
                                           (0.0, 200.0), (50.0, 0.2)])
def test_co_simulation_corner_cases_of_the_closed_form(fmus, damping, freq,
                                                     analytic):
    """k = 0, w = 0, both tiny against 1/h, stiff damping, fast forcing."""
    params = {"damping": damping, "disturbance_frequency[0]": freq,
              "disturbance_phase[0]": 0.3}
    t = np.linspace(0.0, 1.0, 11)
    block = fmu_block(fmus[2], "CS", dt=0.1, params=params)
    r = ct.input_output_response(
        block, t, np.vstack([np.full_like(t, U), 0 * t]), [0.1, 0, 0.2, 0])
    x, v = analytic(t, 0.1, 0.2, U, 1.0, damping, 1.0, freq, 0.3)
    assert np.abs(r.outputs[0] - x).max() < 1e-10 * max(1, np.abs(x).max())
    assert np.abs(r.outputs[2] - v).max() < 1e-10 * max(1, np.abs(v).max())


def test_repeated_and_reordered_update_calls_do_not_change_results(fmus):
    """python-control may call update twice per step: results stay put."""
    block = fmu_block(fmus[3], "CS", dt=0.01)
    ct.input_output_response(block, T[:3], 0.0, np.zeros(4))  # initializes
    block._update_params({})
    x0 = np.zeros(4)
    a = block._rhs(0.0, x0, np.array([1.0, 0.0]))
    again = block._rhs(0.0, x0, np.array([1.0, 0.0]))        # cached
    other = block._rhs(0.0, x0, np.array([-1.0, 2.0]))       # restored
    back = block._rhs(0.0, x0, np.array([1.0, 0.0]))         # restored
    np.testing.assert_array_equal(a, again)
    np.testing.assert_array_equal(a, back)
    assert other[0] < 0 < a[0]
    nxt = block._rhs(0.01, back, np.array([1.0, 0.0]))
    assert nxt[0] > back[0]
    with pytest.raises(RuntimeError, match="steps forward from its current"):
        block._rhs(0.5, np.ones(4), np.zeros(2))


def test_params_reach_the_fmu_and_reset_between_runs(fmus, analytic):
    block = fmu_block(fmus[2], "CS", dt=0.01)
    t = np.linspace(0, 1, 101)
    light = ct.input_output_response(block, t, 1.0 * np.ones((2, 101)),
                                     np.zeros(4))
    heavy = ct.input_output_response(block, t, 1.0 * np.ones((2, 101)),
                                     np.zeros(4), params={"mass": 4.0})
    light2 = ct.input_output_response(block, t, 1.0 * np.ones((2, 101)),
                                      np.zeros(4))
    np.testing.assert_array_equal(light.outputs, light2.outputs)
    x, _ = analytic(t, 0, 0, 1.0, 4.0, 0.0, 1.0, 0.2, 0.0)
    assert np.abs(heavy.outputs[0] - x).max() < 1e-10
