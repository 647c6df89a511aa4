"""A user's ``ct.nlsys`` in lanes (issue 13): the direct kernels of
:mod:`smtrack_blocks.framework.translate.direct_kernels`, numpy's transcendental
functions in lane code, and a batch of the Fig. 3 loop with a user's plant.

One lane module is compiled here (the Fig. 3 loop with a user's plant, RK4:
~15 s on this machine, then cached).
"""

import math
import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled.mathlib import vmath
from smtrack_blocks.compiled.mathlib.kernel_math import kernel_globals
from smtrack_blocks.compiled.lanes.block_lanes import lane_kernel
from smtrack_blocks.framework.translate.nlsys import definition_from_nlsys

FIGURES = list(sb.metrics.FIGURE_NAMES)


def _plant_update(t, x, u, params):
    # the paper's point mass, written the python-control way (with an
    # actuator limit far above the forces the law asks for)
    px, py, vx, vy = x
    m, a, w = params["mass"], params.get("amplitude", 1.0), \
        params.get("frequency", 0.2)
    limit = params.get("limit", 1e9)
    d = a * np.sin(w * t)
    fx, fy = np.clip(u[0], -limit, limit), np.clip(u[1], -limit, limit)
    # times 1/m, as the point-mass block writes it (the same bits)
    return np.array([vx, vy, (fx - d) * (1.0 / m), (fy - d) * (1.0 / m)])


def _user_plant():
    return ct.nlsys(_plant_update, lambda t, x, u, params: x,
                    inputs=["u[0]", "u[1]"],
                    states=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                    outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                    name="plant", params={"mass": 1.0})


def _unpacked(t, x, u, params):
    p, v = x
    return [v, -params["k"] * p + u[0]]


def _branchy(t, x, u, params):
    if x[0] > 0.0:
        return np.array([x[1], -params["k"] * x[0]])
    return np.array([x[1], -2.0 * params["k"] * x[0] + u[0]])


def _built(t, x, u, params):
    r = np.zeros(2)
    r[0] = x[1]
    r[1] = -params["k"] * x[0] + u[0]
    return r


def _reassigned(t, x, u, params):
    x = np.array([x[1], -params["k"] * x[0]])
    return x


def _numbers_of_numbers(t, x, u, params):
    gain = params["k"] * 2.0
    return math.tanh(t) + abs(u[0]) * gain + max(x[0], np.sin(x[1]))


GAIN = 2.0


def _shadowing_a_number(t, x, u, params):
    GAIN = np.ones(1) * u[0]       # a local array, not the global number
    return GAIN


def _reassigned_in_a_loop(t, x, u, params):
    y = u[0]
    for _ in range(2):
        y = y + x[0]
    return y


# (update, output, direct update?, direct output?)
FORMS = [
    (lambda t, x, u, params: np.array([x[1], -params["k"] * x[0] + u[0]]),
     lambda t, x, u, params: x[0:1], True, True),
    (lambda t, x, u, params: (x[1], -params["k"] * x[0] + u[0]),
     lambda t, x, u, params: np.asarray([x[0] + u[0]]), True, True),
    (_unpacked, lambda t, x, u, params: x[1:], True, True),
    # an if on a signal is blended into one expression per element
    (_branchy, lambda t, x, u, params: x[:1], True, True),
    (_built, lambda t, x, u, params: -params["k"] * x[0:1], False, False),
    (_reassigned, lambda t, x, u, params: x[0:5], False, False),
    (lambda t, x, u, params: np.array([x[1:2], -params["k"] * x[0:1]]),
     lambda t, x, u, params: np.array([x[0:1]]), False, False),
    # one output as an expression: direct where it is a number for certain
    (_unpacked, lambda t, x, u, params: params["k"] * (u[0] - x[0]), True,
     True),
    (_unpacked, _numbers_of_numbers, True, True),
    (_unpacked, lambda t, x, u, params: 2.0 * x, True, False),
    (_unpacked, _reassigned_in_a_loop, True, False),
    (_unpacked, _shadowing_a_number, True, False),
    (_unpacked, lambda t, x, u, params: GAIN * u[0], True, True),
]


@pytest.mark.parametrize("update, output, direct_update, direct_output",
                         FORMS)
def test_kernels_compute_what_the_user_functions_return(
        update, output, direct_update, direct_output):
    # the kernels are plain Python: called here without numba, against the
    # user's functions on the same arguments
    sys = ct.nlsys(update, output, inputs=1, states=2, outputs=1,
                   name="blk", params={"k": 3.0})
    definition = definition_from_nlsys(sys, "blk")
    assert hasattr(definition.update, "kernel_source") == direct_update
    assert hasattr(definition.output, "kernel_source") == direct_output
    rng = np.random.default_rng(1)
    for _ in range(5):
        t, x, u = rng.normal(), rng.normal(size=2), rng.normal(size=1)
        for kernel, user, size in ((definition.update, update, 2),
                                   (definition.output, output, 1)):
            out = np.full(size, np.nan)
            kernel(t, x.copy(), u.copy(),
                   tuple(definition.pack({"k": 3.0})), out)
            np.testing.assert_array_equal(
                out, np.asarray(user(t, x.copy(), u, {"k": 3.0}),
                                dtype=float).reshape(-1)[:size])


def test_a_single_returned_expression_has_a_direct_lane_form():
    # `return x[0] + u[0]` may be a number or a one-element array: the
    # scalar kernel copies, the lane rewrite takes the direct form
    sys = ct.nlsys(lambda t, x, u, params: [-params["k"] * x[0]],
                   lambda t, x, u, params: np.sum(x) + u[0], inputs=1,
                   states=1, outputs=1, name="blk", params={"k": 2.0})
    definition = definition_from_nlsys(sys, "blk")
    assert not hasattr(definition.output, "kernel_source")
    assert "_smtrack_out[0] = np.sum(x) + u[0]" in \
        definition.output.lane_form.kernel_source
    assert not hasattr(definition.update, "lane_form")     # direct itself
    out = np.zeros(1)
    definition.output.lane_form(0.0, np.array([1.5]), np.array([0.25]),
                                (2.0,), out)
    assert out[0] == 1.75


@sb.equation_block(states=["x[0]", "x[1]"], inputs=["u"],
                   params={"k": 3.0, "c": 0.5})
def _oscillator(t, x, u, k, c):
    return np.array([x[1], -k * x[0] - c * x[1] + u[0]])


@sb.equation_block(inputs=["r", "y"], outputs=["f"], params={"kp": 4.0})
def _proportional(t, x, u, kp):
    return kp * (u[0] - u[1])


@sb.equation_block(inputs=["r", "y"], outputs=["f"], params={"kp": 4.0})
def _summed(t, x, u, kp):
    return kp * np.sum(u) - 2.0 * kp * u[1]


def test_equation_blocks_get_the_direct_form_too():
    definition = _oscillator.definition
    assert "_smtrack_out[1] = -k * x[0] - c * x[1] + u[0]" in \
        definition.update.kernel_source
    dx = np.zeros(2)
    definition.update(0.0, np.array([1.0, 2.0]), np.array([0.5]),
                      (3.0, 0.5), dx)
    np.testing.assert_array_equal(dx, [2.0, -3.0 - 1.0 + 0.5])
    # one returned number: direct too; one returned expression that may be
    # an array: copied by the kernel, direct in lanes
    law = _proportional.definition.output
    assert "_smtrack_out[0] = kp * (u[0] - u[1])" in law.kernel_source
    summed = _summed.definition.output
    assert not hasattr(summed, "kernel_source")
    for kernel in (law, summed, summed.lane_form):
        y = np.zeros(1)
        kernel(0.0, np.zeros(0), np.array([1.0, 0.25]), (4.0,), y)
        assert y[0] == 3.0
    lanes = lane_kernel(law, (False,))
    Y, U = np.zeros((1, 3)), np.array([[1.0, 2.0, 3.0], [0.0, 1.0, 1.0]])
    lanes(0.0, np.zeros((1, 3)), 0, U, 0, np.array([[1.0, 2.0, 4.0]]),
          (0.0,), 0, Y, 0, 3)
    np.testing.assert_array_equal(Y[0], [1.0, 2.0, 8.0])


def test_lane_code_of_a_user_block_gets_the_lane_math():
    # numpy's sin in a user's module is vmath's in lane code; the
    # package's own modules keep numpy (vmath is written with it)
    user = kernel_globals({"__name__": "__main__", "np": np, "sin": np.sin,
                           "math": math}, lanes=True)
    assert user["np"].sin is vmath.vsin and user["np"].tanh is vmath.vtanh
    assert user["sin"] is vmath.vsin and user["math"].exp is vmath.vexp
    assert user["np"].clip is np.clip
    own = kernel_globals(vars(vmath), lanes=True)
    assert own["np"] is np and own["math"].cos is vmath.vcos


def _first_difference(vfunc, reference) -> float:
    """The first of 2,001 points in [0.1, 0.6] where ``vfunc`` and numpy's
    ``reference`` differ (2-40 % of them do, by the function)."""
    for x in np.linspace(0.1, 0.6, 2001):
        if vfunc(float(x)) != reference(x):
            return float(x)
    raise AssertionError(f"{vfunc.__name__} equals numpy on all 2,001 "
                         f"points; pick others")


def test_scalar_kernels_get_the_lane_math_on_numbers_only():
    # a scalar kernel may call np.sin on an array: vmath's on a number
    # (the bits of the lanes), numpy's own on an array or a complex number
    from smtrack_blocks.compiled.runtime.jitting import jitted, numpy_functions

    scalar = kernel_globals({"__name__": "__main__", "np": np,
                             "math": math}, lanes=False,
                            numpy_functions=numpy_functions)
    assert scalar["math"].tanh is vmath.vtanh
    assert scalar["np"].sin is not vmath.vsin and scalar["np"].clip is np.clip

    # arguments at which vmath and numpy differ by an ulp
    s, th, e = (_first_difference(getattr(vmath, f"v{name}"),
                                  getattr(np, name))
                for name in ("sin", "tanh", "exp"))

    def kernel(t, x, u, p, out):
        a = np.sin(x)
        out[0] = np.sin(x[0])
        out[1] = np.tanh(u[0])
        out[2] = np.exp(p[0])
        out[3] = a[1]
        out[4] = np.cos(np.int64(3))
        out[5] = np.exp(1j * t).real
        b = np.zeros(2)
        np.sin(x, b)                    # numpy's, into an out array
        out[6] = b[0]

    out = np.zeros(7)
    jitted(kernel)(0.4, np.array([s, s]), np.array([th]), (e,), out)
    assert out[0] == vmath.vsin(s) and out[1] == vmath.vtanh(th)
    assert out[2] == vmath.vexp(e) and out[4] == vmath.vcos(3.0)
    assert out[3] == out[6] == np.sin(np.array([s]))[0]
    assert out[5] == pytest.approx(math.cos(0.4), rel=1e-15)


def test_the_lane_kernel_of_a_user_block_equals_its_kernel_lane_by_lane():
    # the per-block lane loop (lanes.lane_kernel), in plain Python
    definition = definition_from_nlsys(_user_plant(), "plant")
    # its parameters, then the mode slots of its clips (NaN: not locked)
    p = tuple(definition.pack({"mass": 0.8, "amplitude": 1.0,
                               "frequency": 0.2, "limit": 1.5}))
    kernel = lane_kernel(definition.update, (False,) + (True,) * (len(p) - 1))
    rng = np.random.default_rng(2)
    lanes = 5
    X, U = rng.normal(size=(4, lanes)), rng.normal(size=(2, lanes))
    P = np.repeat(np.array(p)[:, None], lanes, axis=1)
    P[0] = np.linspace(0.5, 1.5, lanes)            # the mass per lane
    DX = np.zeros((4, lanes))
    kernel(3.7, X, 0, U, 0, P, p, 0, DX, 0, lanes)
    for lane in range(lanes):
        dx = np.zeros(4)
        definition.update(3.7, X[:, lane].copy(), U[:, lane].copy(),
                          (P[0, lane], *p[1:]), dx)
        np.testing.assert_allclose(DX[:, lane], dx, rtol=1e-14, atol=0.0)


def test_np_clip_on_numbers_is_numpys():
    # numba implements np.clip for arrays only; users saturate scalars
    numba = pytest.importorskip("numba")
    from smtrack_blocks.compiled.runtime.jitting import scalar_overloads

    scalar_overloads()
    clip = numba.njit(lambda a, lo, hi: np.clip(a, lo, hi))
    values = [-np.inf, -2.0, -0.0, 0.0, 0.5, 1.0, 3.0, np.inf, np.nan]
    for a in values:
        for lo in values:
            for hi in values:
                expected = np.clip(a, lo, hi)
                got = clip(a, lo, hi)
                assert got == expected or (np.isnan(got) and
                                           np.isnan(expected)), (a, lo, hi)
                if got == 0.0:
                    assert np.signbit(got) == np.signbit(expected)
    assert clip(3, 0, 2) == 2
    np.testing.assert_array_equal(clip(np.arange(5.0), 1.0, 3.0),
                                  [1.0, 1.0, 2.0, 3.0, 3.0])     # numba's


@pytest.fixture(scope="module")
def user_plant_batches():
    pytest.importorskip("numba")
    from smtrack_blocks.simulation.batches import LANE_MIN_RUNS

    loop = sb.dynamic_loop(plant=_user_plant())
    rows = [{"mass": m} for m in np.linspace(0.6, 1.4, LANE_MIN_RUNS)]
    settings = dict(horizon=12.0, method="rk4", dt=1e-3, window=5.0,
                    error_estimate=False, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sb.EngineFallbackWarning)
        lanes = sb.simulate_batch(loop, rows, **settings)   # lanes=None
    scalar = sb.simulate_batch(loop, rows, lanes=False, **settings)
    own = sb.simulate_batch(sb.dynamic_loop(), rows, lanes=False, **settings)
    return loop, lanes, scalar, own


def _gap(a, b):
    x, y = a[FIGURES].to_numpy(float), b[FIGURES].to_numpy(float)
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(np.nanmax(np.where(same, 0.0, np.abs(x - y) / abs(y))))


def test_a_loop_with_a_user_plant_runs_in_lanes(user_plant_batches):
    loop, lanes, scalar, own = user_plant_batches
    compiled = sb.compile(loop)
    assert compiled.batch_kernel("rk4") is not None
    assert compiled.lane_note is None
    # the batch took the lanes by default and equals one run per thread
    assert _gap(lanes, scalar) == 0.0
    assert np.isfinite(lanes[FIGURES].to_numpy(float)).all()


def test_a_user_plant_does_the_arithmetic_of_the_project_plant(
        user_plant_batches):
    # the same equations as the point-mass block, so the same rows; the
    # masses move the figures, so the comparison is not between constants
    _, _, scalar, own = user_plant_batches
    assert _gap(scalar, own) == 0.0
    assert scalar["steady_state_mean_distance"].std() > 0.0


def test_a_scalar_kernel_outside_the_package_needs_the_numpy_stand_ins():
    with pytest.raises(ValueError, match="a scalar kernel outside the "
                                         "package needs numpy_functions"):
        kernel_globals({"__name__": "__main__", "np": np}, lanes=False)
