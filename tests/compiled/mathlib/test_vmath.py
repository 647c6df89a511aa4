"""vmath: accuracy against numpy, special values, and that loops vectorise.

The functions are checked the way the engine uses them: jitted by numba
and called in a loop over a lane axis.  That loop must compile to SIMD
arithmetic (``<N x double>`` instructions in the LLVM IR, no libm call),
which the same loop over ``math.*`` does not.
"""

import math
import re
from decimal import Context, Decimal, localcontext
from fractions import Fraction

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smtrack_blocks.compiled.mathlib import fma, vmath
from smtrack_blocks.compiled.runtime.jitting import JIT_OPTIONS, jitted

BOUND = 1e-13                      # the documented relative bound
NAMES = ["vtanh", "vexp", "vsin", "vcos"]
REFERENCE = {"vtanh": np.tanh, "vexp": np.exp, "vsin": np.sin,
             "vcos": np.cos}
MATH = {"vtanh": math.tanh, "vexp": math.exp, "vsin": math.sin,
        "vcos": math.cos}
SIN_EXACT = 2.0 ** 20 * math.pi / 2.0     # full-accuracy range of sin/cos


def _lane_loop(func):
    """``out[j] = func(x[j])`` over the lanes, compiled as the engine does
    (error_model numpy, no fastmath)."""
    @numba.njit(fastmath=False, error_model="numpy")
    def run(x, out):
        for j in range(x.shape[0]):
            out[j] = func(x[j])
    return run


# As the engine jits them: error_model numpy, inlined by numba (vexp and
# vtanh are beyond LLVM's own inlining threshold, and a call left in the
# loop keeps it scalar).
_JITTED = {name: numba.njit(**JIT_OPTIONS)(getattr(vmath, name))
           for name in NAMES}
_LOOPS = {}


def _loop(name):
    if name not in _LOOPS:
        _LOOPS[name] = _lane_loop(_JITTED[name])
    return _LOOPS[name]


def apply(name, x):
    """The vectorised loop of ``name`` on the array ``x``."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    _loop(name)(x, out)
    return out


def rel_err(got, ref):
    """Relative error, with 0 required to be exact (inf where it is not)."""
    got, ref = np.asarray(got), np.asarray(ref)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(got - ref) / np.abs(ref)
    err = np.where(ref == got, 0.0, err)           # also equal infinities
    return np.where(np.isnan(err), np.inf, err)


# ------------------------------------------------------- coefficients ----

def _round_bits(x: Fraction, bits: int) -> Fraction:
    e = math.floor(math.log2(abs(x)))
    scale = Fraction(2) ** (bits - 1 - e)
    return Fraction(round(x * scale)) / scale


def _atan_inv(n: int) -> Decimal:
    x = Decimal(1) / n
    total, power, k, sign = Decimal(0), x, 1, 1
    while power / k > Decimal(10) ** -110:
        total += sign * power / k
        power, k, sign = power * x * x, k + 2, -sign
    return total


DIGITS = Context(prec=110)      # local contexts: the global one is left alone
with localcontext(DIGITS):
    PI = 16 * _atan_inv(5) - 4 * _atan_inv(239)   # Machin, 100+ digits
    LN2 = Fraction(Decimal(2).ln())


def test_coefficients_are_the_derived_rationals():
    v = vmath
    fact = math.factorial
    assert [getattr(v, f"_E{n}") for n in range(2, 14)] == \
        [float(Fraction(1, fact(n))) for n in range(2, 14)]
    assert [getattr(v, f"_S{j}") for j in range(1, 9)] == \
        [float(Fraction((-1) ** j, fact(2 * j + 1))) for j in range(1, 9)]
    assert [getattr(v, f"_C{j}") for j in range(1, 9)] == \
        [float(Fraction((-1) ** j, fact(2 * j))) for j in range(1, 9)]
    # pi/2 in parts of 33 bits (products with |k| < 2**20 exact) + rest.
    rest, parts = Fraction(PI) / 2, []
    for bits in (33, 33, 33, 53):
        parts.append(_round_bits(rest, bits))
        rest -= parts[-1]
    assert [v._PIO2_1, v._PIO2_2, v._PIO2_3, v._PIO2_4] == \
        [float(p) for p in parts]
    assert abs(rest) < Fraction(1, 2 ** 159)
    assert v._TWO_OVER_PI == float(2 / Fraction(PI))
    assert v._LN2_HI == float(_round_bits(LN2, 32))
    assert v._LN2_LO == float(LN2 - Fraction(v._LN2_HI))
    assert v._LOG2E == float(1 / LN2)
    assert v._SIN_EXACT == pytest.approx(SIN_EXACT, rel=1e-15)


# ---------------------------------------------------------------- fma ----

def _fma_exact(a: float, b: float, c: float) -> float:
    return float(Fraction(a) * Fraction(b) + Fraction(c))   # rounded once


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e150, 1e150), st.floats(-1e150, 1e150),
       st.floats(-1e300, 1e300))
def test_fma_rounds_once_where_fused(a, b, c):
    want = _fma_exact(a, b, c) if fma.FUSED else a * b + c
    got = fma.fma(a, b, c)
    assert got == want           # (a Fraction has no -0.0 to compare signs)


def test_fma_keeps_what_two_roundings_lose():
    a, b = 1.0 + 2.0 ** -30, 1.0 - 2.0 ** -30      # a * b = 1 - 2**-60
    assert a * b - 1.0 == 0.0
    assert fma.fma(a, b, -1.0) == (-(2.0 ** -60) if fma.FUSED else 0.0)


# --------------------------------------------------------- dense grids ----

def test_tanh_dense_over_all_reals():
    # 2|x| = k ln2 + r: where k steps up by one, r jumps from ln(2)/2 to
    # -ln(2)/2 (the polynomial's ends), and from k = 1 on 2**k q + (2**k - 1)
    # cancels most (q < 0)
    steps = (np.arange(59) + 0.5) * math.log(2.0) / 2.0
    x = np.concatenate([
        np.linspace(-25.0, 25.0, 400_001),
        np.linspace(-0.7, 0.7, 200_001),
        (steps[:, None] + np.linspace(-1e-6, 1e-6, 201)).ravel(),
        np.geomspace(5e-324, 1.0, 50_000),          # subnormals up to 1
        np.geomspace(19.0, 1.7e308, 2_000)])
    x = np.concatenate([x, -x])
    err = rel_err(apply("vtanh", x), np.tanh(x))
    assert err.max() <= BOUND
    assert err.max() < 1e-15                        # vtanh's own docstring


def test_exp_dense_on_normal_range():
    x = np.concatenate([np.linspace(-708.0, 709.0, 600_001),
                        np.linspace(-1.0, 1.0, 100_001),
                        np.geomspace(1e-300, 1.0, 2_000)])
    x = np.concatenate([x, -x[x <= 708.0]])
    assert rel_err(apply("vexp", x), np.exp(x)).max() <= BOUND


def test_exp_subnormal_results_within_one_subnormal_ulp():
    x = np.linspace(-746.0, -708.0, 200_001)
    got, ref = apply("vexp", x), np.exp(x)
    assert np.all(np.abs(got - ref) <= 5e-324)      # 1 ulp of subnormals
    assert np.all(got >= 0.0)


@pytest.mark.parametrize("name", ["vsin", "vcos"])
def test_sin_cos_dense_up_to_exact_range(name):
    x = np.concatenate([np.linspace(-10.0, 10.0, 200_001),
                        np.linspace(-1e5, 1e5, 400_001),
                        np.linspace(-SIN_EXACT, SIN_EXACT, 200_001),
                        np.geomspace(1e-310, 1.0, 5_000)])
    x = np.concatenate([x, -x])
    assert rel_err(apply(name, x), REFERENCE[name](x)).max() <= BOUND


# Next to the zeros, numpy is not the reference that can tell: compare with
# sin/cos of the exact double evaluated in 110-digit decimal arithmetic.
def _dsin(x: float, shift: int) -> float:
    """sin(x) (shift 0) or cos(x) = sin(x + pi/2) (shift 1), x exact."""
    with localcontext(DIGITS):
        return _dsin_exact(Decimal(x) + shift * PI / 2)


def _dsin_exact(xd: Decimal) -> float:
    n = (xd / PI).to_integral_value()
    r = xd - n * PI
    total, term, k = Decimal(0), r, 1
    while abs(term) > Decimal(10) ** -100 * max(abs(r), Decimal(10) ** -60):
        total += term
        term = -term * r * r / ((k + 1) * (k + 2))
        k += 2
    return float(total if n % 2 == 0 else -total)


@pytest.mark.parametrize("name,shift", [("vsin", 0), ("vcos", 1)])
def test_sin_cos_relative_next_to_zeros(name, shift):
    rng = np.random.default_rng(13)
    n = np.concatenate([np.arange(1, 60), rng.integers(60, 1_048_000, 300)])
    # the doubles nearest to the zeros and their neighbours
    x = (n + 0.5 * shift) * math.pi
    x = np.concatenate([x, np.nextafter(x, 0), np.nextafter(x, np.inf)])
    x = np.concatenate([x, -x])
    ref = np.array([_dsin(float(v), shift) for v in x])
    assert np.max(np.abs(ref)) < 1e-9                   # really near zeros
    assert rel_err(apply(name, x), ref).max() <= BOUND


@pytest.mark.parametrize("name", ["vsin", "vcos"])
def test_sin_cos_beyond_exact_range_degrade_like_ulp_of_x(name):
    x = np.geomspace(SIN_EXACT, 2.0 ** 49, 20_001)
    x = np.concatenate([x, -x])
    err = np.abs(apply(name, x) - REFERENCE[name](x))
    assert np.all(err <= 2.0 * np.abs(x) * 2.0 ** -53 + 1e-15)


# --------------------------------------------------------- properties ----

finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=400, deadline=None)
@given(st.floats(**finite))
def test_tanh_property_all_reals(x):
    got = _JITTED["vtanh"](x)
    assert rel_err(got, np.tanh(x)) <= BOUND
    assert _JITTED["vtanh"](-x) == -got                      # odd, exactly


@settings(max_examples=400, deadline=None)
@given(st.floats(-708.0, 709.0, **finite))
def test_exp_property(x):
    assert rel_err(_JITTED["vexp"](x), np.exp(x)) <= BOUND


@settings(max_examples=400, deadline=None)
@given(st.floats(-SIN_EXACT, SIN_EXACT, **finite))
def test_sin_cos_property(x):
    s, c = _JITTED["vsin"](x), _JITTED["vcos"](x)
    assert rel_err(s, np.sin(x)) <= BOUND
    assert rel_err(c, np.cos(x)) <= BOUND
    assert _JITTED["vsin"](-x) == -s and _JITTED["vcos"](-x) == c


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-800.0, 800.0, **finite), min_size=1,
                max_size=40))
def test_compiled_loop_is_bitwise_the_interpreted_function(xs):
    # Vectorising must not change the arithmetic (no reassociation, no
    # contraction to fma): the SIMD loop equals plain Python floats.
    for name in NAMES:
        got = apply(name, np.array(xs))
        with np.errstate(all="ignore"):       # numpy scalars, e.g. exp(800)
            want = np.array([getattr(vmath, name)(v) for v in xs])
        np.testing.assert_array_equal(got, want)


# ------------------------------------------------------ special values ----

def _same(a, b):
    """Equal including NaN and the sign of zero."""
    return (math.isnan(a) and math.isnan(b)) or (
        a == b and math.copysign(1.0, a) == math.copysign(1.0, b))


SPECIAL = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324,
           2.2250738585072014e-308, -1e-200, 1.7976931348623157e308,
           -1.7976931348623157e308]


@pytest.mark.parametrize("x", SPECIAL)
def test_tanh_special_values(x):
    want = float(np.tanh(x))
    assert _same(_JITTED["vtanh"](x), want)
    assert _same(apply("vtanh", [x])[0], want)


def test_tanh_saturates_to_exactly_one():
    x = np.concatenate([np.linspace(19.1, 1e3, 10_001), [1e300, math.inf]])
    assert np.all(apply("vtanh", x) == 1.0)
    assert np.all(apply("vtanh", -x) == -1.0)


@pytest.mark.parametrize("x,want", [
    (0.0, 1.0), (-0.0, 1.0), (math.inf, math.inf), (-math.inf, 0.0),
    (709.79, math.inf), (710.0, math.inf), (1e308, math.inf),
    (-745.2, 0.0), (-746.0, 0.0), (-1e308, 0.0), (math.nan, math.nan),
    (-745.1, 5e-324), (709.78, float(np.exp(709.78)))])
def test_exp_special_values(x, want):
    assert _same(_JITTED["vexp"](x), want)
    assert _same(apply("vexp", [x])[0], want)


@pytest.mark.parametrize("x", [0.0, -0.0, 5e-324, -5e-324, -1e-300,
                               math.inf, -math.inf, math.nan])
def test_sin_cos_special_values(x):
    for name in ("vsin", "vcos"):
        with np.errstate(invalid="ignore"):
            want = float(REFERENCE[name](x))
        assert _same(_JITTED[name](x), want), name
        assert _same(apply(name, [x])[0], want), name


@pytest.mark.parametrize("x", [2.0 ** 50, -2.0 ** 50, 1e300])
def test_sin_cos_nan_where_no_phase_is_left(x):
    assert math.isnan(_JITTED["vsin"](x)) and math.isnan(_JITTED["vcos"](x))


# ------------------------------------------------------- vectorisation ----

def _loop_body_ir(dispatcher) -> str:
    """LLVM IR of the compiled loop function itself (not its wrappers)."""
    ir = dispatcher.inspect_llvm(dispatcher.signatures[0])
    for block in re.findall(r"^define .*?^}", ir, re.S | re.M):
        header = block.split("\n", 1)[0]
        if "run" in header and "cpython" not in header \
                and "cfunc" not in header:
            return block
    raise AssertionError("loop function not found in the IR")


VECTOR_ARITH = re.compile(r"= f(?:mul|add|sub|div)\b[^=\n]*<(\d+) x double>")
LIBM_CALL = re.compile(r"call [^\n]*@(?:llvm\.)?(?:tanh|exp|sin|cos)\b")


def _compiled_loop(func):
    run = _lane_loop(func)
    x = np.linspace(-2.0, 2.0, 64)
    run(x, np.empty_like(x))
    return _loop_body_ir(run)


def _assert_vectorised(body):
    widths = {int(w) for w in VECTOR_ARITH.findall(body)}
    assert widths and min(widths) >= 2, widths      # 4 on AVX2, 8 on AVX-512
    assert not LIBM_CALL.search(body)
    calls = set(re.findall(r"call [^\n]*?@([\w.]+)\(", body))
    # what is left are intrinsics that are single instructions (fma only
    # where the CPU has it: elsewhere it would be a libm call)
    single = {"fabs", "copysign"} | ({"fma"} if fma.FUSED else set())
    assert calls <= {f"llvm.{name}.{kind}" for name in single
                     for kind in ("f64", "v2f64", "v4f64", "v8f64")}, calls


@pytest.mark.parametrize("name", NAMES)
def test_vmath_loop_vectorises(name):
    _assert_vectorised(_compiled_loop(_JITTED[name]))


def test_vmath_loop_vectorises_through_the_engines_jit():
    # jitting.jitted is how the engine compiles the swapped-in functions
    _assert_vectorised(_compiled_loop(jitted(vmath.vtanh)))


@pytest.mark.parametrize("name", ["vtanh", "vexp", "vsin"])
def test_math_loop_does_not_vectorise(name):
    # The control: with libm the loop body is a call per lane (LLVM may
    # name it llvm.tanh.v4f64, which the backend splits into 4 calls) and
    # no vector arithmetic; the test above is therefore able to fail.
    body = _compiled_loop(MATH[name])
    assert LIBM_CALL.search(body)
    assert not VECTOR_ARITH.search(body)
