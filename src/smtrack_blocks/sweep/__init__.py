"""Sweeps, Monte Carlo and scale-out on Dask for the paper's loops.

:func:`sweep` runs a grid or seeded random draws over block parameters on
the compiled batch engine, in this process or on a Dask cluster, saving
chunks as they finish so an interrupted sweep resumes;
:func:`robustness` is the Monte Carlo of the paper's uncertain plant.

The package itself is callable: ``smtrack_blocks.sweep(...)`` is
:func:`sweep` (so ``sb.sweep(...)`` works without the function shadowing
the package and its submodules).  Its names are imported on first use.
"""

import sys as _sys
import types as _types

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "core": ["DEFAULT_CHUNK_SIZE", "sweep"],
    "execute": ["SweepError"],
    "grid_plots": ["plot_sweep"],
    "robustness": ["RobustnessResult", "plot_robustness", "robustness"],
    "space": ["Distribution", "run_rng"],
    "trajectories": ["read_trajectories"],
})


class _CallableModule(_types.ModuleType):
    """This package, callable as :func:`sweep` (imported on first call)."""

    def __call__(self, *args, **kwargs):
        from .core import sweep

        return sweep(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallableModule
