"""Fixtures of the compiled-engine tests: each diagram is compiled once."""

import warnings

import pytest

pytest.importorskip("numba")

import smtrack_blocks as sb  # noqa: E402
from smtrack_blocks.compiled import compile as compile_system  # noqa: E402


def _quiet(builder, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return builder(**options)


@pytest.fixture(scope="session")
def fig3_options():
    return dict(sb.scenarios.SCENARIOS["fig3"].options)


@pytest.fixture(scope="session")
def tanh_loop(fig3_options):
    """The Fig. 3 loop with a smooth (tanh) filter input."""
    return _quiet(sb.dynamic_loop, **{**fig3_options, "filter_switch": "tanh"})


@pytest.fixture(scope="session")
def sign_loop(fig3_options):
    """The Fig. 3 loop as in the paper (sign at the filter input)."""
    return _quiet(sb.dynamic_loop, **fig3_options)


@pytest.fixture(scope="session")
def tanh_compiled(tanh_loop):
    return compile_system(tanh_loop)


@pytest.fixture(scope="session")
def sign_compiled(sign_loop):
    return compile_system(sign_loop)
