"""Sweeps, Monte Carlo and scale-out on Dask for the paper's loops.

:func:`sweep` runs a grid or seeded random draws over block parameters on
the compiled batch engine, in this process or on a Dask cluster, saving
chunks as they finish so an interrupted sweep resumes;
:func:`robustness` is the Monte Carlo of the paper's uncertain plant.

The package itself is callable: ``smtrack_blocks.sweep(...)`` is
:func:`sweep` (so ``sb.sweep(...)`` works without the function shadowing
the package and its submodules).
"""

import sys as _sys
import types as _types

from .core import DEFAULT_CHUNK_SIZE, sweep
from .execute import SweepError
from .robustness import RobustnessResult, plot_robustness, robustness
from .space import Distribution, run_rng
from .trajectories import read_trajectories

__all__ = ["sweep", "robustness", "RobustnessResult", "plot_robustness",
           "Distribution", "run_rng", "DEFAULT_CHUNK_SIZE", "SweepError",
           "read_trajectories"]


class _CallableModule(_types.ModuleType):
    """This package, callable as :func:`sweep`."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallableModule
