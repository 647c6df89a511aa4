"""The table of runs of a sweep: a full-factorial grid and/or seeded draws.

Seeding
-------
Draw ``r`` of a sweep with seed ``seed`` uses its own generator,
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(r,)))``, and draws
the sampled parameters in sorted name order.  So the numbers depend on
``(seed, r)`` only: not on the scheduler, the chunking, the order in which
chunks finish, nor on how many runs the sweep has (the first 100 draws of a
1000-run sweep are the 100 draws of a 100-run sweep).  With a grid as well,
every grid point sees the same draws (common random numbers), so grid
points are compared on the same random plants.

Distributions
-------------
``(low, high)`` or ``('uniform', low, high)``
    Uniform on ``[low, high]``.
``('loguniform', low, high)``
    ``exp`` of a uniform on ``[log low, log high]``; needs ``0 < low``.
``('choice', [v1, v2, ...])``
    One of the values, equally likely.
"""

from __future__ import annotations

import itertools
import math
import numbers
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from .params import ParameterInfo

__all__ = ["Distribution", "parse_distribution", "run_rng", "check_space",
           "run_table", "RUN_ID"]

RUN_ID = "run_id"
KINDS = ("uniform", "loguniform", "choice")


@dataclass(frozen=True)
class Distribution:
    """A parsed sampling distribution (see the module docs)."""

    kind: str
    args: tuple

    def draw(self, rng: np.random.Generator) -> float:
        if self.kind == "uniform":
            low, high = self.args
            return float(rng.uniform(low, high))
        if self.kind == "loguniform":
            low, high = self.args
            return float(math.exp(rng.uniform(math.log(low), math.log(high))))
        return float(self.args[int(rng.integers(len(self.args)))])

    def support(self) -> tuple[float, ...]:
        """Values whose validity implies every draw's (ends, or choices)."""
        return tuple(self.args)

    def to_json(self) -> list:
        return [self.kind, *self.args]


def _number(name: str, value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real,
                                                          np.floating,
                                                          np.integer)):
        raise ValueError(f"samples: parameter {name!r} {what} = {value!r} "
                         f"must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"samples: parameter {name!r} {what} = {value!r} "
                         f"must be finite (no NaN or inf)")
    return value


def parse_distribution(name: str, spec) -> Distribution:
    """Parse one entry of ``samples`` (raises ``ValueError`` naming it)."""
    if isinstance(spec, Distribution):
        spec = spec.to_json()
    if not isinstance(spec, (tuple, list)) or len(spec) < 2:
        raise ValueError(
            f"samples: parameter {name!r} = {spec!r} must be (low, high), "
            f"('uniform', low, high), ('loguniform', low, high) or "
            f"('choice', [values])")
    if isinstance(spec[0], str):
        kind, rest = spec[0], list(spec[1:])
    else:
        kind, rest = "uniform", list(spec)
    if kind not in KINDS:
        raise ValueError(f"samples: parameter {name!r} has distribution "
                         f"{kind!r}; it must be one of {list(KINDS)}")
    if kind == "choice":
        values = rest[0] if len(rest) == 1 and isinstance(
            rest[0], (list, tuple)) else rest
        if len(values) == 0:
            raise ValueError(f"samples: parameter {name!r} has an empty "
                             f"choice list; give at least one value")
        return Distribution("choice", tuple(_number(name, v, "choice")
                                            for v in values))
    if len(rest) != 2:
        raise ValueError(f"samples: parameter {name!r} = {spec!r} must give "
                         f"exactly two bounds (low, high)")
    low = _number(name, rest[0], "low")
    high = _number(name, rest[1], "high")
    if low > high:
        raise ValueError(f"samples: parameter {name!r} has low = {low} > "
                         f"high = {high}; it must satisfy low <= high")
    if kind == "loguniform" and not low > 0:
        raise ValueError(f"samples: parameter {name!r} has low = {low}; a "
                         f"loguniform distribution needs low > 0")
    return Distribution(kind, (low, high))


def run_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of draw ``index`` of a sweep seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed,
                                                        spawn_key=(index,)))


def _check_count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral,)):
        raise ValueError(f"parameter {name!r} = {value!r} must be an integer "
                         f">= {minimum}")
    if value < minimum:
        raise ValueError(f"parameter {name!r} = {value!r} must be >= "
                         f"{minimum}")
    return int(value)


def check_space(info: ParameterInfo, grid: Mapping | None,
                samples: Mapping | None, runs, seed
                ) -> tuple[dict[str, list[float]], dict[str, Distribution],
                           int, int]:
    """Validate a sweep's space before any work.

    Returns
    -------
    grid : dict of str to list of float
    samples : dict of str to Distribution
    runs : int
        Draws per grid point (1 if there are no samples).
    seed : int
    """
    if grid is None and samples is None:
        raise ValueError("sweep: give a grid (name -> values) or samples "
                         "(name -> distribution) with runs")
    seed = _check_count("seed", seed, 0)
    out_grid: dict[str, list[float]] = {}
    if grid is not None:
        if not isinstance(grid, Mapping):
            raise ValueError(f"parameter 'grid' = {grid!r} must be a dict "
                             f"name -> list of values")
        if len(grid) == 0:
            raise ValueError("parameter 'grid' = {} is empty; give at least "
                             "one name -> values")
        for name, values in grid.items():
            info.check_column(name, "grid")
            if np.ndim(values) == 0:
                values = [values]
            values = list(values)
            if len(values) == 0:
                raise ValueError(f"grid: parameter {name!r} = [] is empty; "
                                 f"give at least one value")
            for value in values:
                info.check_value(name, value, "grid")
            out_grid[name] = [float(v) for v in values]
    out_samples: dict[str, Distribution] = {}
    if samples is not None:
        if not isinstance(samples, Mapping):
            raise ValueError(f"parameter 'samples' = {samples!r} must be a "
                             f"dict name -> (low, high)")
        if len(samples) == 0:
            raise ValueError("parameter 'samples' = {} is empty; give at "
                             "least one name -> (low, high)")
        for name, spec in samples.items():
            info.check_column(name, "samples")
            if name in out_grid:
                raise ValueError(f"samples: parameter {name!r} is also in the "
                                 f"grid; vary it one way only")
            dist = parse_distribution(name, spec)
            for value in dist.support():
                info.check_value(name, value, "samples")
            out_samples[name] = dist
        if runs is None:
            raise ValueError("parameter 'runs' is required with samples: the "
                             "number of random draws (per grid point)")
        runs = _check_count("runs", runs, 1)
    else:
        if runs is not None:
            raise ValueError(f"parameter 'runs' = {runs!r} given without "
                             f"samples; it counts random draws")
        runs = 1
    return out_grid, out_samples, runs, seed


def draws(samples: Mapping[str, Distribution], runs: int,
          seed: int) -> dict[str, np.ndarray]:
    """Seeded draws, one generator per draw index (see module docs)."""
    names = sorted(samples)
    out = {name: np.empty(runs) for name in names}
    for r in range(runs):
        rng = run_rng(seed, r)
        for name in names:
            out[name][r] = samples[name].draw(rng)
    return out


def run_table(grid: Mapping[str, Sequence[float]],
              samples: Mapping[str, Distribution], runs: int,
              seed: int) -> pd.DataFrame:
    """One row per run: ``run_id``, then the grid, then the sampled columns.

    Run ``g * runs + r`` is grid point ``g`` (full factorial, last name
    fastest) with draw ``r``.
    """
    points = list(itertools.product(*grid.values())) if grid else [()]
    drawn = draws(samples, runs, seed) if samples else {}
    total = len(points) * runs
    table = {RUN_ID: np.arange(total, dtype=np.int64)}
    for j, name in enumerate(grid):
        column = np.array([p[j] for p in points], float)
        table[name] = np.repeat(column, runs)
    for name in samples:
        table[name] = np.tile(drawn[name], len(points))
    return pd.DataFrame(table)
