"""The fused lane body (issue 13): block kernels specialised into
straight-line statements, checked in plain Python against the kernels
themselves (no numba compile here), and the cases it refuses.
"""

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smtrack_blocks as sb
from smtrack_blocks.compiled.lanes.fuse import BlockRefs, specialise_kernel
from smtrack_blocks.compiled.lanes.block_lanes import LaneUnsupported


def _specialised(func, nx, nu, ny, p):
    """Run ``func`` specialised, in Python, for one lane; parameters with
    an odd index are read as shared values (PU), the others per lane."""
    namespace = {}
    refs = BlockRefs("b", x=lambda i: f"X[{i}, _l]", u=lambda i: f"_u{i}",
                     p=lambda i: f"PU[{i}]" if i % 2 else f"P[{i}, _l]",
                     y=lambda i: f"_y{i}")
    lines = specialise_kernel(func, refs, namespace)
    for line in lines:            # straight-line: no loop, no branch left
        assert not line.startswith(("for ", "if ", "while "))

    def run(t, x, u):
        scope = dict(namespace, t=t, X=x[:, None], P=p[:, None],
                     PU=tuple(p), _l=0)
        scope.update({f"_u{i}": value for i, value in enumerate(u)})
        exec("\n".join(lines), scope)
        return np.array([scope[f"_y{i}"] for i in range(ny)])
    return run


def _agree(block, which, seed, t=0.7):
    """The specialised kernel equals the block's own kernel on random
    states and inputs (to the bound of the lane math, 1e-13)."""
    func = getattr(block.definition, which)
    nx, nu = block.nstates, block.ninputs
    ny = nx if which == "update" else block.noutputs
    if not ny:
        return
    p = np.asarray(block.packed_params, dtype=float)
    run = _specialised(func, nx, nu, ny, p)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        x = rng.normal(size=nx) * 3
        u = rng.normal(size=nu) * 3
        want = np.zeros(ny)
        func(t, x.copy(), u.copy(), p.copy(), want)
        got = run(t, x, u)
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-14,
                                   err_msg=f"{block.name}.{which}")


LOOPS = {
    "fig3": lambda: sb.scenarios.get("fig3").system(),
    "fig7": lambda: sb.scenarios.get("fig7").system(),
    "kinematic 7": lambda: sb.kinematic_loop(law=7),
    "kinematic 8": lambda: sb.kinematic_loop(law=8),
    "constrained": lambda: sb.dynamic_loop(u_max=20.0, v_max=3.0),
    "super-twisting": lambda: sb.dynamic_loop(law="super_twisting"),
    "saturation law": lambda: sb.dynamic_loop(switch="sat",
                                              filter_switch="tanh", u0="12"),
    "enclosing": lambda: sb.enclosing_loop(3),
}


@pytest.mark.parametrize("name", LOOPS)
def test_every_shipped_block_specialises_to_its_own_kernel(name):
    loop = LOOPS[name]()
    for k, block in enumerate(loop.syslist):
        for which in ("output", "update"):
            _agree(block, which, seed=k)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 3),
       switch=st.sampled_from(["tanh", "sat", "sign"]),
       u0=st.sampled_from(["12", "13", 40.0]),
       seed=st.integers(0, 2**16))
def test_the_law_specialises_for_any_structure(n, switch, u0, seed):
    _agree(sb.smc_law(n, u0=u0, switch=switch), "output", seed)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 3), count=st.integers(0, 3),
       seed=st.integers(0, 2**16))
def test_the_potential_specialises_for_any_obstacles(n, count, seed):
    rng = np.random.default_rng(seed)
    obstacles = [(rng.normal(size=n), float(rng.uniform(0.5, 5)),
                  float(rng.uniform(0.3, 2))) for _ in range(count)]
    _agree(sb.potential_gradient(n, obstacles), "output", seed)


def _branchy(t, x, u, p, y):
    total = 0.0
    for i in range(3):
        if u[i] > p[0]:
            w = u[i] * 2.0
            if u[i] > p[1]:
                w -= 1.0
                only = 5.0
            else:
                only = -5.0
            total += only
        else:
            w = -u[i]
        a, b = w, total
        y[i] = a + b
    y[3] = total
    k = 1 + 2
    y[k + 1] = x[0] if p[0] < 0.0 else x[1]


@settings(max_examples=50, deadline=None)
@given(u=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
       x=st.lists(st.floats(-3, 3), min_size=2, max_size=2),
       p0=st.floats(-1, 1), p1=st.floats(-1, 2))
def test_branches_on_lane_values_become_selects(u, x, p0, p1):
    # nested ifs, a name only some branches assign, augmented and tuple
    # assignments, an index from a local literal
    p = np.array([p0, p1])
    run = _specialised(_branchy, 2, 3, 5, p)
    want = np.zeros(5)
    _branchy(0.0, np.array(x), np.array(u), p, want)
    np.testing.assert_array_equal(run(0.0, np.array(x), np.array(u)), want)


def _while(t, x, u, p, y):
    while y[0] < 1.0:
        y[0] += 1.0


def _returns(t, x, u, p, y):
    y[0] = 1.0
    return


def _counted(t, x, u, p, y):
    for i in range(int(p[0])):
        y[i] = 0.0


def _passes_on(t, x, u, p, y):
    y[0] = math.fsum(x)


def _slices(t, x, u, p, y):
    y[0] = x[0:2].sum()


def _writes_input(t, x, u, p, y):
    u[0] = 1.0


@pytest.mark.parametrize("func, reason", [
    (_while, "a While statement"),
    (_returns, "a Return statement"),
    (_counted, "range bounds range(int(p[0])) are not literals"),
    (_passes_on, "uses the array 'x' as a whole"),
    (_slices, "x[0:2] has an index that is not a literal"),
    (_writes_input, "writes to its input array u"),
])
def test_kernels_that_cannot_be_specialised_say_why(func, reason):
    refs = BlockRefs("b", x=str, u=str, p=str, y=lambda i: f"_y{i}")
    with pytest.raises(LaneUnsupported, match=re.escape(reason)) as info:
        specialise_kernel(func, refs, {})
    assert func.__qualname__ in str(info.value)
