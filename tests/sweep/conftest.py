"""Shared helpers of the sweep tests: a counting stand-in runner."""

from __future__ import annotations

import functools

import pytest

from smtrack_blocks.sweep.stand_in import formula_runner


class Counting:
    """Wraps :func:`formula_runner`, counting calls and runs; can fail on a
    given call to simulate an interruption."""

    def __init__(self, fail_on_call: int | None = None):
        self.calls = 0
        self.runs = 0
        self.fail_on_call = fail_on_call
        functools.update_wrapper(self, formula_runner)  # same spec name

    def __call__(self, system, params, **kwargs):
        self.calls += 1
        if self.fail_on_call is not None and self.calls == self.fail_on_call:
            raise KeyboardInterrupt("simulated interruption")
        self.runs += len(params)
        return formula_runner(system, params, **kwargs)


@pytest.fixture
def counting():
    return Counting
