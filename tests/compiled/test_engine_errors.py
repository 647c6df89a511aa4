"""Diagrams the compiled engine refuses, with errors that name the cause."""

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import (AlgebraicLoopError, UnsupportedBlockError,
                                     compile)


def test_algebraic_loop_of_gains_named():
    a = ct.tf(0.5, 1, inputs="u", outputs="y", name="ga")
    b = ct.tf(0.5, 1, inputs="u", outputs="y", name="gb")
    tail = sb.lowpass_filter(1, switch=None, name="after")
    sys = ct.interconnect([a, b, tail],
                          connections=[["ga.u", "gb.y"], ["gb.u", "ga.y"],
                                       ["after.w[0]", "ga.y"]],
                          inplist=[], outlist=["after.z[0]"], name="loopy")
    with pytest.raises(AlgebraicLoopError) as err:
        compile(sys)
    msg = str(err.value)
    assert "'ga'" in msg and "'gb'" in msg and "after" not in msg


def test_algebraic_loop_of_blocks_named():
    s1 = sb.switching_block(2, "tanh", name="s1", input="v", output="w")
    s2 = sb.switching_block(2, "tanh", name="s2", input="v", output="w")
    sys = ct.interconnect([s1, s2], connections=[["s1.v", "s2.w"],
                                                 ["s2.v", "s1.w"]],
                          inplist=[], outlist=["s1.w"], name="cycle")
    with pytest.raises(AlgebraicLoopError, match=r"s1.*s2"):
        compile(sys)


def _pass_on(params):
    return params["k"]


def test_unknown_block_named_with_engine():
    # params handed on to another function: no packed form to give it
    custom = ct.nlsys(lambda t, x, u, params: -_pass_on(params) * x,
                      lambda t, x, u, params: x, states=1, inputs=0,
                      outputs=1, name="mine", params={"k": 1.0})
    sys = ct.interconnect([custom, ct.tf(1, 1, inputs="u", outputs="y",
                                         name="k")],
                          connections=[["k.u", "mine.y[0]"]], inplist=[],
                          outlist=["k.y"], name="with_custom")
    with pytest.raises(UnsupportedBlockError,
                       match=r"'mine'.*update function '.*<lambda>' uses params "
                             r"other than.*python-control"):
        compile(sys)


def test_python_callable_target_refused():
    target = sb.function_target(lambda t: np.array([1.0, 0.0]), 2, 1.0)
    with pytest.raises(UnsupportedBlockError, match=r"'target'.*compilable"):
        compile(sb.kinematic_loop(target=target, beta=2.0))


def _gain_block(output, name):
    from smtrack_blocks.framework.contract import BlockDefinition, BlockSystem, ParamSpec

    definition = BlockDefinition(
        kind="scaled", update=None, output=output, inputs=("u[0]", "u[1]"),
        outputs=("y[0]", "y[1]"), states=(),
        params=(ParamSpec("scale", (2,), 2.0),), feedthrough=True)
    return BlockSystem(definition, name=name)


def test_kernel_slicing_params_refused_by_name():
    def sliced(t, x, u, p, y):
        y[:] = p[0:2] * u

    sys = _gain_block(sliced, "sliced")
    with pytest.raises(UnsupportedBlockError,
                       match=r"'sliced': output\(\) uses p\[slice\(0, 2.*"
                             r"integer index.*python-control"):
        compile(sys)
    # The python-control face runs it.
    resp = sb.simulate(sys, [0.0, 1.0], inputs=np.ones((2, 2)),
                       engine="python-control")
    assert np.allclose(resp.outputs, 2.0)


def test_kernel_with_array_operation_on_params_refused():
    def summed(t, x, u, p, y):
        y[0] = np.sum(p) * u[0]
        y[1] = u[1]

    with pytest.raises(UnsupportedBlockError, match=r"array operation on p"):
        compile(_gain_block(summed, "summed"))


def test_kernel_indexing_params_runs():
    def indexed(t, x, u, p, y):
        for i in range(2):
            y[i] = p[i] * u[i]

    # A static diagram (no states): its external inputs are held at zero.
    resp = compile(_gain_block(indexed, "alone")).run([0.0, 0.5, 1.0])
    assert resp.outputs.shape == (2, 3) and np.all(resp.outputs == 0.0)
    # Fed by a target moving at [1, -3]: y = p * xt exactly.
    target = sb.constant_velocity_target([1.0, -3.0])
    sys = ct.interconnect(
        [target, _gain_block(indexed, "indexed")],
        connections=[["indexed.u[0]", "target.xt[0]"],
                     ["indexed.u[1]", "target.xt[1]"]],
        inplist=[], outlist=["indexed.y[0]", "indexed.y[1]"], name="scaled")
    T = np.linspace(0.0, 1.0, 11)
    resp = compile(sys).run(T, [0.5, 0.0], params={"scale": [2.0, 5.0]})
    assert np.allclose(resp.outputs[0], 2.0 * (0.5 + T), atol=1e-12)
    assert np.allclose(resp.outputs[1], 5.0 * (-3.0 * T), atol=1e-12)


def test_a_sampled_block_with_a_python_step_is_refused():
    # discrete time compiles (tests/compiled/test_discrete.py); a step
    # function in Python (scipy's expm) does not
    from smtrack_blocks.blocks.sampled import (point_mass_exact_step,
                                               sampled_block)

    exact = sampled_block(sb.point_mass_plant(2), 0.01,
                          step=point_mass_exact_step)
    with pytest.raises(UnsupportedBlockError,
                       match=r"'plant'.*calls back into Python"):
        compile(exact)


def test_unknown_method_and_param(tanh_compiled):
    with pytest.raises(ValueError, match=r"'LSODA'.*python-control"):
        tanh_compiled.run(0.01, None, method="LSODA")
    with pytest.raises(ValueError, match=r"musketeer"):
        tanh_compiled.run(0.01, None, params={"musketeer": 1.0})


def test_validation_is_the_blocks_own(tanh_compiled, tanh_loop):
    with pytest.raises(ValueError) as compiled_err:
        tanh_compiled.run(0.01, None, params={"mu": -1.0})
    with pytest.raises(ValueError) as python_err:
        sb.simulate(tanh_loop, 0.01, initial_state=None, params={"mu": -1.0})
    assert str(compiled_err.value) == str(python_err.value)
