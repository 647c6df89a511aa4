"""External inputs on the compiled engine, step responses, engine='auto',
and blocks written python-control's way (ct.nlsys) fused into the kernel.

Agreement is checked on a fixed step (RK4), where the two engines do the
same arithmetic: to 1e-9 (they differ by rounding only), against analytic
responses where there is one.
"""

import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import UnsupportedBlockError, compile
from smtrack_blocks.simulation.engine_choice import EngineFallbackWarning, choose_engine

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

AGREE = 1e-9
H = 1e-3


def _both(sys, T, **kwargs):
    kwargs.setdefault("method", "rk4")
    kwargs.setdefault("error_estimate", False)
    return (sb.simulate(sys, T, engine="compiled", **kwargs),
            sb.simulate(sys, T, engine="python-control", **kwargs))


def _gap(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a.outputs) - np.asarray(b.outputs))))


# -- external inputs ---------------------------------------------------------

LINEAR = {
    "first order tf": ct.tf([2.0], [0.5, 1.0], name="lag"),
    "second order tf": ct.tf([1.0, 0.5], [1.0, 0.6, 4.0], name="res"),
    "MIMO ss": ct.ss([[-1.0, 2.0], [-2.0, -1.0]], [[1.0, 0.0], [0.0, 2.0]],
                     [[1.0, 1.0]], [[0.0, 0.5]], name="mimo"),
    "static gain": ct.ss([], [], [], [[3.0, -1.0]], name="gain"),
}


@pytest.mark.parametrize("name", sorted(LINEAR))
def test_linear_blocks_driven_by_inputs_agree(name):
    sys = LINEAR[name]
    T = H * np.arange(2001)
    nin = sys.ninputs
    U = np.vstack([np.sin((k + 1) * 3.0 * T) + 0.2 * k for k in range(nin)])
    a, b = _both(sys, T, inputs=U if nin > 1 else U[0])
    assert _gap(a, b) <= AGREE
    np.testing.assert_allclose(np.asarray(a.inputs).reshape(nin, -1), U)
    a, b = _both(sys, T, inputs=0.7)           # a scalar: every input, always
    assert _gap(a, b) <= AGREE


def test_filter_and_plant_blocks_driven_by_inputs_agree():
    filt = sb.lowpass_filter(2, mu=0.2, beta=3.0)
    plant = sb.point_mass_plant(2, mass=2.0)
    T = H * np.arange(1501)
    for sys in (filt, plant):
        U = np.vstack([np.cos(2.0 * T + k) for k in range(sys.ninputs)])
        a, b = _both(sys, T, inputs=U)
        assert _gap(a, b) <= AGREE, sys.name


def test_inputs_between_time_points_are_interpolated_as_python_control_does():
    # U given on a coarse grid: both engines integrate the same ramps.
    lag = ct.tf([1.0], [1.0, 1.0], name="lag")
    T = np.linspace(0.0, 2.0, 21)
    U = np.where(T < 1.0, T, 2.0 - T)
    a = sb.simulate(lag, T, inputs=U, error_estimate=False, rtol=1e-10,
                    atol=1e-12, engine="compiled")
    b = sb.simulate(lag, T, inputs=U, error_estimate=False, rtol=1e-10,
                    atol=1e-12, method="RK45", engine="python-control")
    assert _gap(a, b) <= 1e-7


def test_step_of_a_lag_is_analytic_on_the_compiled_and_the_default_engine():
    lag = ct.tf([1.0], [0.5, 1.0], name="lag")
    compiled = sb.step_response(lag, 3.0, engine="compiled")
    assert compiled.solver["engine"] == "compiled"
    exact = 1.0 - np.exp(-compiled.time / 0.5)
    np.testing.assert_allclose(compiled.outputs, exact, atol=1e-7)
    # engine='auto' solves an LTI system exactly (forced_response)
    auto = sb.step_response(lag, 3.0)
    assert auto.solver["method"] == "exact"
    np.testing.assert_allclose(auto.outputs, exact, atol=1e-12)


def test_step_response_of_a_mimo_system_has_one_trace_per_input():
    sys = LINEAR["MIMO ss"]
    T = H * np.arange(3001)
    ours = sb.step_response(sys, T, method="rk4", error_estimate=False)
    theirs = ct.step_response(sys, T)
    assert ours.outputs.shape == theirs.outputs.shape == (1, 2, T.size) or \
        np.squeeze(ours.outputs).shape == np.squeeze(theirs.outputs).shape
    np.testing.assert_allclose(np.squeeze(ours.outputs),
                               np.squeeze(theirs.outputs), atol=1e-9)
    assert ours.trace_labels == ["From u[0]", "From u[1]"]
    one = sb.step_response(sys, T, input=1, method="rk4",
                           error_estimate=False, amplitude=2.0)
    np.testing.assert_allclose(np.squeeze(one.outputs),
                               2.0 * np.squeeze(theirs.outputs)[1], atol=1e-9)


def test_step_response_of_the_filter_holds_the_other_input():
    filt = sb.lowpass_filter(2, mu=0.5, beta=2.0)
    r = sb.step_response(filt, 2.0, input="grad[1]", held=-1.0)
    # the held input is -1 (switch -1 through the filter), the stepped
    # one goes 0 -> +1 at t = 0: outputs -beta and +beta in the limit
    labels = list(filt.output_labels)
    y = np.asarray(r.outputs).reshape(len(labels), -1)
    assert y[0, -1] == pytest.approx(-2.0 * (1 - np.exp(-4.0)), rel=1e-6)
    assert abs(y[1, -1]) < 1e-6            # 0 -> held -1 + 1 = 0


@pytest.mark.parametrize("bad, match", [
    (np.ones((2, 11)), r"'inputs' has shape \(2, 11\); system 'lag' has 1 "
                       r"input.*\(1, 11\) or \(11,\)"),
    (np.full(11, np.nan), r"'inputs' must be finite; input 'u\[0\]' is nan "
                          r"at t = 0"),
    ("1.0", r"'inputs' = '1.0' must be a number"),
])
def test_bad_inputs_are_named_before_any_run(bad, match):
    lag = ct.tf([1.0], [1.0, 1.0], name="lag")
    with pytest.raises((ValueError, TypeError), match=match):
        sb.simulate(lag, np.linspace(0.0, 1.0, 11), inputs=bad)


# -- engine='auto' -----------------------------------------------------------

@pytest.mark.parametrize("name", sorted(sb.scenarios.SCENARIOS))
def test_auto_compiles_every_paper_scenario(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error", EngineFallbackWarning)
        assert choose_engine(sb.scenarios.get(name).system()) == "compiled"


TABLE = {"a": 1.0}


def _lag_with_a_dict(t, x, u, params):
    return -TABLE["a"] * x + u          # a dict: numba cannot type it


def test_auto_falls_back_with_one_line_naming_block_function_and_reason():
    blk = ct.nlsys(_lag_with_a_dict, None, inputs=1, states=1, outputs=1,
                   name="dicty")
    with pytest.warns(EngineFallbackWarning) as record:
        r = sb.simulate(blk, 1.0, inputs=1.0, method="rk4",
                        error_estimate=False)
    message = str(record[0].message)
    assert r.solver["engine"] == "python-control"
    assert "\n" not in message
    assert "'dicty'" in message and "_lag_with_a_dict" in message
    assert "TABLE" in message
    ref = sb.simulate(blk, 1.0, inputs=1.0, method="rk4",
                      error_estimate=False, engine="python-control")
    assert _gap(r, ref) == 0.0
    with pytest.raises(UnsupportedBlockError) as info:
        sb.simulate(blk, 1.0, engine="compiled")
    text = str(info.value)
    assert len(text.splitlines()) <= 2 and "update()" in text \
        and "_lag_with_a_dict" in text and "python-control" in text


# -- blocks written python-control's way -------------------------------------

STIFFNESS = 3.0


def _mass_update(t, x, u, params):
    m = params["m"]
    c = params.get("c", 2.0)
    return np.array([x[1], (u[0] - c * x[1] - STIFFNESS * x[0]) / m])


def _user_loop():
    plant = ct.nlsys(_mass_update, lambda t, x, u, params: x[0:1],
                     inputs=["f"], outputs=["y"], states=2, name="plant",
                     params={"m": 2.0})
    pi = ct.nlsys(lambda t, x, u, p: p["ki"] * (u[0] - u[1]),
                  lambda t, x, u, p: np.array([x[0] + p["kp"] * (u[0] - u[1])]),
                  inputs=["r", "y"], outputs=["f"], states=1, name="pi",
                  params={"kp": 4.0, "ki": 2.0})
    return ct.interconnect([plant, pi], inputs="r", outputs="y", name="loop")


def test_a_user_style_nlsys_loop_is_fused_and_agrees():
    loop = _user_loop()
    with warnings.catch_warnings():
        warnings.simplefilter("error", EngineFallbackWarning)
        assert choose_engine(loop) == "compiled"
    graph_kinds = [leaf.kind for leaf in compile(loop).graph.leaves]
    assert graph_kinds == ["block", "block"]
    for params in ({}, {"m": 1.0, "c": 1.0, "kp": 1.0}):
        a, b = _both(loop, 10.0, inputs=1.0, params=params)
        assert _gap(a, b) <= AGREE, params
    # the PI loop's static gain: y -> r for a step (integral action)
    r = sb.step_response(loop, 40.0)
    assert np.asarray(r.outputs)[-1] == pytest.approx(1.0, abs=1e-3)


def test_a_block_saturating_a_scalar_with_np_clip_is_compiled():
    # x' = -x + clip(u, -0.5, 0.5), u = 1: x = 0.5 (1 - exp(-t)), on both
    # engines (numba itself has np.clip for arrays only)
    blk = ct.nlsys(lambda t, x, u, params: [-x[0] + np.clip(
        u[0], -params["limit"], params["limit"])], None, inputs=1, states=1,
        outputs=1, name="sat", params={"limit": 0.5})
    with warnings.catch_warnings():
        warnings.simplefilter("error", EngineFallbackWarning)
        assert choose_engine(blk) == "compiled"
    a, b = _both(blk, 3.0, inputs=1.0)
    assert a.solver["engine"] == "compiled" and _gap(a, b) <= AGREE
    t = np.asarray(a.time)
    np.testing.assert_allclose(np.asarray(a.outputs).reshape(-1),
                               0.5 * (1.0 - np.exp(-t)), atol=1e-12)


def test_a_get_default_is_a_parameter_python_control_would_take():
    loop = _user_loop()
    a = sb.simulate(loop, 5.0, inputs=1.0, params={"c": 0.5},
                    error_estimate=False)
    b = sb.simulate(loop, 5.0, inputs=1.0, error_estimate=False)
    assert _gap(a, b) > 1e-3


def test_vector_parameters_and_closure_constants_are_packed():
    def make(gain):
        def update(t, x, u, params):
            return params["A"] @ x + gain * u[0]
        return update

    blk = ct.nlsys(make(np.array([0.0, 1.0])), None, inputs=1, states=2,
                   outputs=2, name="vec",
                   params={"A": np.array([[0.0, 1.0], [-2.0, -3.0]])})
    a, b = _both(blk, 3.0, inputs=1.0)
    assert a.solver["engine"] == "compiled" and _gap(a, b) <= AGREE
    A2 = np.array([[0.0, 1.0], [-5.0, -1.0]])
    a, b = _both(blk, 3.0, inputs=1.0, params={"A": A2})
    assert _gap(a, b) <= AGREE


@pytest.mark.parametrize("update, why", [
    (lambda t, x, u, params: -params[list(params)[0]] * x,
     "key that is not a string literal"),
    (lambda t, x, u, params: -len(params) * x, "uses params other than"),
])
def test_params_used_otherwise_are_refused_by_name(update, why):
    blk = ct.nlsys(update, None, inputs=1, states=1, outputs=1, name="odd",
                   params={"k": 1.0})
    with pytest.raises(UnsupportedBlockError, match=f"'odd'.*{why}"):
        compile(blk)


def test_a_switch_at_rest_on_zero_stays_zero_until_its_input_leaves():
    # sign(0) = 0 while the filter's input is held at 0 (python-control's
    # value), then the switch locks at +1 when the input steps up.
    filt = sb.lowpass_filter(1, mu=0.5, beta=2.0)
    T = np.linspace(0.0, 3.0, 3001)
    U = np.where(T >= 1.0, 1.0, 0.0)
    r = sb.simulate(filt, T, initial_state=[0.0], inputs=U, error_estimate=False)
    assert r.solver["engine"] == "compiled"
    y = np.asarray(r.outputs).reshape(-1)
    assert np.all(y[T < 0.999] == 0.0)
    assert y[-1] == pytest.approx(2.0 * (1.0 - np.exp(-2.0 / 0.5)), rel=1e-2)
