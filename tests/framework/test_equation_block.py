"""sb.equation_block: one function that reads like the equation, two faces."""

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb


@sb.equation_block(states=["x", "v"], inputs=["f"], outputs=["y"],
                   params={"m": 1.0, "c": 0.5, "K": [0.0, 3.0]},
                   output=lambda t, x, u, K: x[0:1],
                   rules={"m": "positive"})
def mass(t, x, u, m, c, K):
    return np.array([x[1], (u[0] - c * x[1] - K[1] * x[0]) / m])


@sb.equation_block(inputs=["r", "y"], outputs=["f"], params={"k": 4.0})
def proportional(t, x, u, k):
    return k * (u[0] - u[1])


@sb.equation_block(states=1, inputs=1, params={"tau": 0.5})
def lag(t, x, u, tau):
    return (u[0] - x[0]) / tau


def test_both_faces_give_the_same_closed_loop():
    loop = ct.interconnect([mass(m=2.0), proportional()], inputs="r",
                           outputs="y", name="loop")
    kwargs = dict(method="rk4", error_estimate=False)
    a = sb.step_response(loop, 5.0, engine="compiled", **kwargs)
    b = sb.step_response(loop, 5.0, engine="python-control", **kwargs)
    assert np.max(np.abs(a.outputs - b.outputs)) <= 1e-12
    # the static gain of the loop, k / (K1 + k); the decay e^(-t/8) leaves
    # 6e-4 of the transient at 60 s
    long = sb.step_response(loop, 60.0)
    assert np.asarray(long.outputs)[-1] == pytest.approx(4.0 / 7.0, rel=2e-3)


def test_a_lag_is_analytic_and_its_parameter_is_a_python_control_param():
    blk = lag(tau=0.2)
    assert blk.params == {"tau": 0.2}
    r = sb.step_response(blk, 1.0)
    np.testing.assert_allclose(r.outputs, 1.0 - np.exp(-r.time / 0.2),
                               atol=1e-7)
    r = sb.step_response(blk, 1.0, params={"tau": 0.1})
    np.testing.assert_allclose(r.outputs, 1.0 - np.exp(-r.time / 0.1),
                               atol=1e-7)


def test_feedthrough_follows_what_the_output_reads():
    assert proportional.definition.feedthrough
    assert not mass.definition.feedthrough
    assert not lag.definition.feedthrough


def test_rules_are_checked_before_a_run():
    with pytest.raises(ValueError, match=r"'m' = .*-1.* must be finite and > 0"):
        mass(m=-1.0)


def test_argument_names_must_be_the_params():
    with pytest.raises(TypeError, match=r"takes \['gain'\], which params= "
                                        r"does not give"):
        @sb.equation_block(inputs=1, outputs=1, params={"k": 1.0})
        def wrong(t, x, u, gain):
            return gain * u[0]
