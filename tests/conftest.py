"""Shared helpers of the foundation test suite."""

import numpy as np
import pytest


def pytest_configure(config):
    # python-control reports every loop output nobody reads (the target's
    # velocity vt[i]); that is expected for the paper's loops, not a failure.
    config.addinivalue_line(
        "filterwarnings", "ignore:Unused output\\(s\\) in InterconnectedSystem")


def labels(base, n):
    """``['base[0]', ..., 'base[n-1]']``."""
    return [f"{base}[{i}]" for i in range(n)]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
