"""Shared helpers of the foundation test suite."""

import numpy as np
import pytest


def pytest_configure(config):
    # python-control reports every loop output nobody reads (the target's
    # velocity vt[i]); that is expected for the paper's loops, not a failure.
    config.addinivalue_line(
        "filterwarnings", "ignore:Unused output\\(s\\) in InterconnectedSystem")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
