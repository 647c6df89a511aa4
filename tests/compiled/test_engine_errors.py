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


def test_unknown_block_named_with_engine():
    custom = ct.nlsys(lambda t, x, u, params: -x, lambda t, x, u, params: x,
                      states=1, inputs=0, outputs=1, name="mine")
    sys = ct.interconnect([custom, ct.tf(1, 1, inputs="u", outputs="y",
                                         name="k")],
                          connections=[["k.u", "mine.y[0]"]], inplist=[],
                          outlist=["k.y"], name="with_custom")
    with pytest.raises(UnsupportedBlockError,
                       match=r"'mine'.*NonlinearIOSystem.*python-control"):
        compile(sys)


def test_python_callable_target_refused():
    target = sb.function_target(lambda t: np.array([1.0, 0.0]), 2, 1.0)
    with pytest.raises(UnsupportedBlockError, match=r"'target'.*compilable"):
        compile(sb.kinematic_loop(target=target, beta=2.0))


def test_discrete_time_refused():
    d = ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1, name="disc")
    with pytest.raises(UnsupportedBlockError, match=r"'disc'.*discrete"):
        compile(d)


def test_unknown_method_and_param(tanh_compiled):
    with pytest.raises(ValueError, match=r"'LSODA'.*python-control"):
        tanh_compiled.run(0.01, None, method="LSODA")
    with pytest.raises(ValueError, match=r"musketeer"):
        tanh_compiled.run(0.01, None, params={"musketeer": 1.0})


def test_validation_is_the_blocks_own(tanh_compiled, tanh_loop):
    with pytest.raises(ValueError) as compiled_err:
        tanh_compiled.run(0.01, None, params={"mu": -1.0})
    with pytest.raises(ValueError) as python_err:
        sb.simulate(tanh_loop, 0.01, None, params={"mu": -1.0})
    assert str(compiled_err.value) == str(python_err.value)
