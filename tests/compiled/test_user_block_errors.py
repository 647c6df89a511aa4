"""The messages of the error paths of step_response, equation_block, the
ct.nlsys rewriting and discrete time points."""

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import UnsupportedBlockError, compile

LAG = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="lag")
MIMO = ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0, inputs=["a", "b"],
             outputs=["p", "q"], name="mimo")


@pytest.mark.parametrize("kwargs, match", [
    (dict(input="c"), r"'input' = 'c' is not an input of 'mimo'; its "
                      r"inputs are \['a', 'b'\]"),
    (dict(input=2), r"'input' = 2 must be an index 0..1 or a label"),
    (dict(output=True), r"'output' = True must be an index 0..1"),
    (dict(held=[0.0, 1.0, 2.0]), r"'held' = \[0.0, 1.0, 2.0\] must be one "
                                 r"value or 2 \(one per input\)"),
])
def test_step_response_names_what_is_wrong(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sb.step_response(MIMO, 1.0, **kwargs)


def test_step_response_needs_inputs_and_a_system():
    static = ct.nlsys(lambda t, x, u, p: -x, None, inputs=0, states=1,
                      outputs=1, name="free")
    with pytest.raises(ValueError, match=r"'free' has no inputs to step"):
        sb.step_response(static, 1.0)
    with pytest.raises(TypeError, match=r"'sys' = 3 must be a python-control"):
        sb.step_response(3, 1.0)


def test_equation_block_names_what_is_wrong():
    with pytest.raises(ValueError, match=r"'two': 2 outputs need an output= "
                                         r"function \(the states are 1\)"):
        @sb.equation_block(states=1, inputs=1, outputs=2)
        def two(t, x, u):
            return -x[0]
    with pytest.raises(ValueError, match=r"'static': give outputs="):
        @sb.equation_block(inputs=1)
        def static(t, x, u):
            return u[0]
    with pytest.raises(ValueError, match=r"rules for unknown parameter\(s\) "
                                         r"\['tau'\]"):
        @sb.equation_block(states=1, inputs=1, rules={"tau": "positive"})
        def lag(t, x, u):
            return u[0] - x[0]
    with pytest.raises(TypeError, match=r"'inputs' = 'u' must be a number "
                                        r"of signals or a list of names"):
        sb.equation_block(inputs="u")
    with pytest.raises(TypeError, match=r"must take \(t, x, u, "
                                        r"<params\.\.\.>\)"):
        @sb.equation_block(inputs=1, outputs=1)
        def short(t, x):
            return x


def test_nlsys_rewriting_names_what_it_refuses():
    holder = object()

    def reads_an_object(t, x, u, params):
        return -x + 0 * id(holder)

    blk = ct.nlsys(reads_an_object, None, inputs=1, states=1, outputs=1,
                   name="odd")
    with pytest.raises(UnsupportedBlockError,
                       match=r"'odd'.*reads 'holder' \(object\) from its "
                             r"closure"):
        compile(blk)

    def default_from_a_call(t, x, u, params):
        return -params.get("k", float(len("ab"))) * x

    blk = ct.nlsys(default_from_a_call, None, inputs=1, states=1, outputs=1,
                   name="odd2")
    ok = compile(blk)            # a default that evaluates is a default
    assert ok.graph.leaves[0].definition.params[0].default == 2.0

    def reads_a_string(t, x, u, params):
        return -params["mode"] * x

    blk = ct.nlsys(reads_a_string, None, inputs=1, states=1, outputs=1,
                   name="odd3", params={"mode": "fast"})
    with pytest.raises(UnsupportedBlockError,
                       match=r"'odd3': parameter 'mode' = 'fast' is not a "
                             r"number"):
        compile(blk)
    builtin = ct.nlsys(np.negative, None, inputs=1, states=1, outputs=1,
                       name="odd4")
    with pytest.raises(UnsupportedBlockError,
                       match=r"'odd4'.*is not a Python function"):
        compile(builtin)


def test_discrete_time_points_must_be_equally_spaced():
    loop = ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=True, name="d")
    with pytest.raises(ValueError, match=r"must be equally spaced for "
                                         r"discrete-time system 'd'"):
        sb.simulate(loop, [0.0, 1.0, 3.0])
