"""Sweeps, Monte Carlo and scale-out on Dask for the paper's loops.

:func:`sweep` runs a grid or seeded random draws over block parameters on
the compiled batch engine, in this process or on a Dask cluster, saving
chunks as they finish so an interrupted sweep resumes;
:func:`robustness` is the Monte Carlo of the paper's uncertain plant.
"""

from .core import DEFAULT_CHUNK_SIZE, sweep
from .space import Distribution, run_rng

__all__ = ["sweep", "Distribution", "run_rng", "DEFAULT_CHUNK_SIZE"]
from .robustness import RobustnessResult, plot_robustness, robustness

__all__ += ["robustness", "RobustnessResult", "plot_robustness"]
