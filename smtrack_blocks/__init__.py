"""smtrack_blocks: sliding-mode target pursuit as python-control blocks.

Blocks, loops, gains and scenarios of "Target tracking using artificial
potentials and sliding mode control"; equation numbers are the paper's.
"""

from . import blocks, gains, loops, potentials, switching
from .blocks import *  # noqa: F401,F403  (the block factories)
from .contract import BlockDefinition, BlockSystem, ParamSpec
from .loops import dynamic_loop, initial_state, kinematic_loop

__version__ = "0.1.0"
from . import metrics, reproduce, scenarios, solvers
from .scenarios import Scenario
from .simulate import simulate
