"""The compiled engine agrees with the python-control engine.

python-control runs are kept to <= 3 s of simulated time (about 1 s of
wall time per simulated second for the dynamic loop).
"""

import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import compile as compile_system
from smtrack_blocks.metrics import summary

HORIZON = 2.0


def _x0(sys):
    return sb.initial_state(sys, xt=[1.0, 1.0])


def _position(response):
    labels = list(response.output_labels)
    rows = [labels.index(f"xp[{i}]") for i in range(2)]
    return response.outputs[rows]


def test_same_labels_shapes_params(tanh_loop, tanh_compiled):
    params = {"mu": 0.4}
    py = sb.simulate(tanh_loop, 0.1, initial_state=_x0(tanh_loop), params=params)
    cc = sb.simulate(tanh_loop, 0.1, initial_state=_x0(tanh_loop), params=params, engine="compiled")
    assert list(cc.output_labels) == list(py.output_labels)
    assert list(cc.state_labels) == list(py.state_labels)
    assert cc.input_labels == py.input_labels
    assert cc.outputs.shape == py.outputs.shape
    assert cc.states.shape == py.states.shape
    assert cc.inputs.shape == py.inputs.shape
    np.testing.assert_array_equal(cc.time, py.time)
    assert cc.params == py.params == params
    assert cc.solver["engine"] == "compiled"
    assert cc.to_pandas().shape == py.to_pandas().shape


def test_tanh_loop_rk4_near_bit_level(tanh_loop, tanh_compiled):
    x0 = _x0(tanh_loop)
    py = sb.simulate(tanh_loop, HORIZON, initial_state=x0, method="rk4", dt=1e-3)
    cc = tanh_compiled.run(HORIZON, x0, method="rk4", dt=1e-3)
    # Same stage arithmetic; only libm ulps (exp/tanh) may differ.
    assert np.max(np.abs(cc.states - py.states)) < 1e-10
    assert np.max(np.abs(_position(cc) - _position(py))) < 1e-10
    assert np.max(np.abs(cc.outputs - py.outputs)) < 1e-8


def test_tanh_loop_adaptive_tight(tanh_loop, tanh_compiled):
    x0 = _x0(tanh_loop)
    T = np.linspace(0.0, HORIZON, 201)
    py = sb.simulate(tanh_loop, T, initial_state=x0, method="RK45", rtol=1e-10, atol=1e-12)
    cc = sb.simulate(tanh_loop, T, initial_state=x0, method="RK45", rtol=1e-10, atol=1e-12,
                     engine="compiled")
    assert cc.success
    assert np.max(np.abs(_position(cc) - _position(py))) <= 1e-6


def test_adaptive_tolerance_is_used(tanh_compiled, tanh_loop):
    # A loose tolerance must give a visibly different answer (the option
    # reaches the kernel).
    x0 = _x0(tanh_loop)
    T = np.linspace(0.0, 1.0, 11)
    tight = tanh_compiled.run(T, x0, method="RK45", rtol=1e-10, atol=1e-12)
    loose = tanh_compiled.run(T, x0, method="RK45", rtol=1e-1, atol=1e-1)
    assert np.max(np.abs(tight.states - loose.states)) > 1e-8


@pytest.mark.parametrize("method", ["heun", "euler"])
def test_other_fixed_methods_follow_solvers(tanh_loop, tanh_compiled, method):
    x0 = _x0(tanh_loop)
    py = sb.simulate(tanh_loop, 0.5, initial_state=x0, method=method, dt=1e-3)
    cc = tanh_compiled.run(0.5, x0, method=method, dt=1e-3)
    assert np.max(np.abs(cc.states - py.states)) < 1e-10


def test_sign_loop_steady_state_band(sign_loop, sign_compiled):
    x0 = _x0(sign_loop)
    horizon, window = 3.0, 1.0
    py = summary(sb.simulate(sign_loop, horizon, initial_state=x0), window=window)
    cc = summary(sign_compiled.run(horizon, x0), window=window)
    for key in ("steady_state_max_distance", "steady_state_mean_distance",
                "final_distance"):
        assert cc[key] == pytest.approx(py[key], rel=0.05, abs=1e-3), key
    assert cc["s_rms"] == pytest.approx(py["s_rms"], rel=0.1, abs=1e-3)


def test_kinematic_sign_law_band_on_rk4_and_sliding_by_default():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sys = sb.kinematic_loop(law=7, alpha=0.01, beta=2.0)
    x0 = _x0(sys)
    cc_sys = compile_system(sys)
    py = summary(sb.simulate(sys, 3.0, initial_state=x0, error_estimate=False,
                             engine="python-control"), window=1.0,
                 warn=False)
    # On the same fixed step both engines chatter in the same band ...
    cc = summary(cc_sys.run(3.0, x0, method="rk4"), window=1.0, warn=False)
    for key in ("steady_state_max_distance", "steady_state_mean_distance"):
        assert cc[key] == pytest.approx(py[key], rel=0.05, abs=2e-3), key
    assert py["steady_state_max_distance"] > 1e-3
    # ... which the default (located, sliding) run does not have: the band
    # is gone, and the energy of the chattering relay is kept as ripple.
    slid = summary(cc_sys.run(3.0, x0), window=1.0, warn=False)
    assert slid["steady_state_max_distance"] < 1e-7
    assert slid["switch_rate"] == np.inf
    assert slid["control_energy"] == pytest.approx(py["control_energy"],
                                                   rel=2e-3)


def _linear_plant():
    """Point mass M = 1, no damping, no disturbance, as a StateSpace."""
    A = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [np.zeros((2, 2)), np.zeros((2, 2))]])
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    return ct.ss(A, B, np.eye(4), np.zeros((4, 2)), name="lin",
                 inputs=["u[0]", "u[1]"],
                 outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                 states=["xp[0]", "xp[1]", "vp[0]", "vp[1]"])


def test_statespace_plant_mixed_with_blocks(fig3_options):
    opts = {**fig3_options, "filter_switch": "tanh"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mixed = sb.dynamic_loop(**opts, plant=_linear_plant())
        ours = sb.dynamic_loop(**opts, disturbance_amplitude=0.0)
    x0 = _x0(mixed)
    np.testing.assert_array_equal(x0, _x0(ours))
    compiled = compile_system(mixed)
    assert {leaf.kind for leaf in compiled.graph.leaves} == {"block", "lti"}
    cc = compiled.run(1.0, x0, method="rk4")
    py = sb.simulate(mixed, 1.0, initial_state=x0, method="rk4", error_estimate=False)
    assert np.max(np.abs(cc.states - py.states)) < 1e-9
    # ... and the same motion as our plant block without disturbance.
    same = sb.simulate(ours, 1.0, initial_state=x0, engine="compiled", method="rk4",
                       error_estimate=False)
    assert np.max(np.abs(_position(cc) - _position(same))) < 1e-9
    # The defaults of the two engines (adaptive, and RK4 at 1 ms) agree to
    # the fixed step's accuracy on this smooth loop (4e-7 measured).
    default = compiled.run(1.0, x0)
    assert np.max(np.abs(default.states - py.states)) < 2e-6


def test_gains_and_summing_junction_nested():
    """Static gains, a summing junction and a nested interconnect."""
    lag = ct.tf([1.0], [0.5, 1.0], inputs="e", outputs="y", name="lag")
    inner = ct.interconnect(
        [lag, ct.summing_junction(["r", "-y"], "e", name="sum")],
        connections=[["lag.e", "sum.e"], ["sum.y", "lag.y"]],
        inplist=["sum.r"], outlist=["lag.y", "sum.e"], inputs="r",
        outputs=["y", "e"], name="inner")
    src = sb.constant_velocity_target([1.0], name="ramp")
    gain = ct.tf(2.0, 1, inputs="v", outputs="w", name="gain")
    sys = ct.interconnect(
        [src, gain, inner],
        connections=[["gain.v", "ramp.xt[0]"], ["inner.r", "gain.w"]],
        inplist=[], outlist=["inner.y", "inner.e", "ramp.xt[0]"],
        outputs=["y", "e", "x"], name="nested")
    compiled = compile_system(sys)
    x0 = np.array([0.5, 0.0])
    cc = compiled.run(1.0, x0, method="rk4")
    py = sb.simulate(sys, 1.0, initial_state=x0, error_estimate=False,
                     engine="python-control")
    assert np.max(np.abs(cc.outputs - py.outputs)) < 1e-12
    assert np.max(np.abs(cc.states - py.states)) < 1e-12
