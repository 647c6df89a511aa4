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


@pytest.fixture(scope="session")
def saturating_loop():
    """A servo whose force saturates: ``y/u = 1/(s(s+1))``, gain 4, force
    limited to 0.5 (``sb.actuator_saturation``); input ``r``, output
    ``y``.  Its switches (the saturation's corners) are located on the
    compiled engine."""
    pytest.importorskip("numba")
    import control as ct

    plant = ct.ss(ct.tf([1.0], [1.0, 1.0, 0.0]), inputs="u[0]",
                  outputs="y", name="plant")
    saturation = sb.actuator_saturation(1, 0.5)
    gain = ct.ss([], [], [], [[4.0]], inputs="e", outputs="v", name="gain")
    error = ct.summing_junction(["r", "-y"], "e", name="error")
    return ct.interconnect(
        [error, gain, saturation, plant],
        connections=[["gain.e", "error.e"], ["saturation.u[0]", "gain.v"],
                     ["plant.u[0]", "saturation.u_sat[0]"],
                     ["error.y", "plant.y"]],
        inplist=["error.r"], inputs="r", outlist=["plant.y"], outputs="y",
        name="saturating_loop")
