"""The pytest plugin of smtrack_blocks (entry point ``pytest11``).

* ``--smtrack-cache-dir=PATH``: the kernel cache folder for the session
  (``SMTRACK_CACHE_DIR``), e.g. the folder a CI cache keeps between runs.
* The fixture ``assert_step_response``:
  :func:`smtrack_blocks.testing.assert_step_response` with the PNG of a
  failing response saved in the test's ``tmp_path``.
* At the end of the session, one line: the kernels compiled and loaded
  from the cache, and their time (with ``-n``, summed over the workers).

Loading the plugin imports nothing heavy: numba is imported by the first
compile.
"""

from __future__ import annotations

import functools
import os
from collections import Counter

import pytest

__all__ = ["assert_step_response"]

def pytest_addoption(parser):
    group = parser.getgroup("smtrack_blocks")
    group.addoption("--smtrack-cache-dir", dest="smtrack_cache_dir",
                    default=None, metavar="PATH",
                    help="kernel cache folder of smtrack_blocks for this "
                         "session (sets SMTRACK_CACHE_DIR)")


def pytest_configure(config):
    folder = config.getoption("smtrack_cache_dir", None)
    if folder:
        os.environ["SMTRACK_CACHE_DIR"] = os.path.abspath(folder)
    config._smtrack_totals = Counter()     # the xdist workers' totals


def _this_process() -> dict:
    from ..compiled.runtime.compile_notice import totals

    return totals()


def pytest_sessionfinish(session):
    # an xdist worker hands its totals to the controller
    if hasattr(session.config, "workeroutput"):
        session.config.workeroutput["smtrack_totals"] = _this_process()


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    node.config._smtrack_totals.update(
        getattr(node, "workeroutput", {}).get("smtrack_totals", {}))


def pytest_terminal_summary(terminalreporter, config):
    if hasattr(config, "workeroutput"):
        return
    totals = config._smtrack_totals.copy()
    totals.update(_this_process())
    if not (totals["compiled"] or totals["loaded"]):
        return
    from ..compiled.runtime.cache_location import cache_dir

    terminalreporter.write_line(
        f"smtrack_blocks: compiled {totals['compiled']} kernel(s) in "
        f"{totals['compile_seconds']:.1f} s, loaded {totals['loaded']} from "
        f"the kernel cache in {totals['load_seconds']:.1f} s "
        f"(cache: {cache_dir()})")


@pytest.fixture
def assert_step_response(tmp_path):
    """:func:`smtrack_blocks.testing.assert_step_response`, saving the PNG
    of a failing response in the test's ``tmp_path``."""
    from .step_specs import assert_step_response as check

    return functools.partial(check, save_to=tmp_path)
