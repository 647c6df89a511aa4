"""smtrack_blocks: sliding-mode target pursuit as python-control blocks.

Blocks, loops, gains and scenarios of "Target tracking using artificial
potentials and sliding mode control"; equation numbers are the paper's.

The features that need an extra are imported on first use, so that
``import smtrack_blocks`` needs only the core dependencies:
``sb.compile`` / ``sb.simulate_batch`` (extra ``fast``), ``sb.fmu`` /
``sb.fmu_block`` (extra ``fmu``), ``sb.sweep`` / ``sb.robustness`` (extra
``dist``).
"""

import importlib

from . import blocks, gains, loops, metrics, potentials, scenarios, solvers
from . import switching
from .blocks import *  # noqa: F401,F403  (the block factories)
from .contract import BlockDefinition, BlockSystem, ParamSpec
from .diagram import ordered
from .loops import dynamic_loop, initial_state, kinematic_loop
from .enclosing import enclosing_loop
from .scenarios import Scenario
from .simulate import EngineFallbackWarning, choose_engine, simulate
from .responses import step_response
from .equation import equation_block
from . import plotting, reproduce  # noqa: E402  (reproduce uses simulate)

__version__ = "0.1.0"

# name -> (module, attribute or None for the module itself)
_LAZY = {
    "compiled": ("smtrack_blocks.compiled", None),
    "compile": ("smtrack_blocks.compiled", "compile"),
    "simulate_batch": ("smtrack_blocks.compiled", "simulate_batch"),
    "fmu": ("smtrack_blocks.fmu", None),
    "fmu_block": ("smtrack_blocks.fmu", "fmu_block"),
    "sweep": ("smtrack_blocks.sweep", None),        # callable: sb.sweep(...)
    "robustness": ("smtrack_blocks.sweep", "robustness"),
}


def __getattr__(name):
    try:
        module_name, attribute = _LAZY[name]
    except KeyError:
        raise AttributeError(
            f"module 'smtrack_blocks' has no attribute {name!r}") from None
    module = importlib.import_module(module_name)
    return module if attribute is None else getattr(module, attribute)


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
