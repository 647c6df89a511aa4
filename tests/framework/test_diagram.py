"""Feed-through ordering of interconnections (smtrack_blocks.framework.diagram)."""

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.framework import diagram


def test_order_puts_every_block_after_the_blocks_it_reads():
    loop = sb.scenarios.get("fig3").build()
    order = [loop.syslist[k].name for k in diagram.evaluation_order(loop)]
    for first, then in [("potential", "surface"), ("surface", "smc"),
                        ("potential", "smc"), ("plant", "distance")]:
        assert order.index(first) < order.index(then)


def test_a_cycle_of_feed_through_blocks_is_named():
    a = sb.switching_block(1, input="v", output="w", name="switch_a")
    b = sb.switching_block(1, input="w", output="v", name="switch_b")
    loop = ct.interconnect([a, b], inplist=[], outlist=["switch_a.w"],
                           outputs=["w"])
    with pytest.raises(diagram.AlgebraicLoopError,
                       match=r"algebraic loop among feed-through blocks "
                             r"\['switch_a', 'switch_b'\]"):
        diagram.ordered(loop)


def test_ordered_needs_an_interconnection():
    with pytest.raises(TypeError, match=r"'sys' = .* must be an "
                                        r"InterconnectedSystem"):
        diagram.ordered(sb.point_mass_plant())


def test_ordered_copy_gives_the_same_response_bit_for_bit():
    loop = sb.scenarios.get("fig5").build()
    x0 = sb.initial_state(loop, xt=[1, 1])
    T = np.arange(0, 0.201, 0.001)
    kw = dict(solve_ivp_method=sb.solvers.FixedStepRK4,
              solve_ivp_kwargs={"first_step": 1e-3})
    plain = ct.input_output_response(loop, T, 0, x0, **kw)
    fast = ct.input_output_response(diagram.ordered(loop), T, 0, x0, **kw)
    np.testing.assert_array_equal(fast.outputs, plain.outputs)
