"""Fixtures shared by the whole suite: the Fig. 3 loops, each built and
compiled once per session."""

import warnings

import numpy as np
import pytest

import smtrack_blocks as sb


def pytest_configure(config):
    # python-control reports every loop output nobody reads (the target's
    # velocity vt[i]); that is expected for the paper's loops, not a failure.
    config.addinivalue_line(
        "filterwarnings", "ignore:Unused output\\(s\\) in InterconnectedSystem")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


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
    pytest.importorskip("numba")
    return sb.compile(tanh_loop)


@pytest.fixture(scope="session")
def sign_compiled(sign_loop):
    pytest.importorskip("numba")
    return sb.compile(sign_loop)
