"""Structured environments: random Gaussian obstacle fields, corridors, and
the detection of a pursuer caught in a local minimum of J.

An environment is a list of obstacle tuples ``(centre, magnitude, spread)``,
the form :func:`~smtrack_blocks.dynamic_loop` and
:func:`~smtrack_blocks.kinematic_loop` take as ``obstacles=``.

The obstacle count ``m`` of a loop is fixed in its compiled kernel, but the
centres, magnitudes and spreads are parameters (``obstacle_centres`` (m, n),
``obstacle_magnitudes`` (m,), ``obstacle_spreads`` (m,)).  So one loop built
with ``m`` slots runs every environment of up to ``m`` obstacles in one
batch: :func:`pad_obstacles` fills the unused slots with magnitude-0
obstacles (the rule of the magnitudes is ``>= 0``, and a zero bump adds
nothing to J or its gradient), and :func:`obstacle_params` turns an
environment into the parameters of one batch row.

A pursuer is *caught in a local minimum* when ``||grad J||`` stays below a
tolerance while the distance to the target stays above the capture radius
``delta`` for at least a set time (:func:`local_minimum_episodes`): the law
drives ``grad J`` to zero, which away from the target can only be a
critical point of J other than the target.  Near the target and clear of
obstacles ``grad J = x_p - x_t``, so ``||grad J||`` equals the distance: a
tolerance no larger than ``delta`` never mistakes tracking for a trap.  A
sampled ``||grad J||`` chatters about zero, so a tolerance above that
ripple may exceed ``delta``; then a pursuer lingering between the two
distances from the target for ``min_duration`` would count too.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .potential import split_obstacle
from ..framework.checks import (check_integer, check_number, check_positive,
                                check_seed, number_array)


__all__ = ["random_environment", "corridor", "pad_obstacles",
           "obstacle_params", "local_minimum_episodes", "trapped"]


def _generator(rng_or_seed) -> np.random.Generator:
    if isinstance(rng_or_seed, np.random.Generator):
        return rng_or_seed
    if isinstance(rng_or_seed, (bool, np.bool_)) or not isinstance(
            rng_or_seed, (numbers.Integral, np.random.SeedSequence)):
        raise TypeError(f"parameter 'rng_or_seed' = {rng_or_seed!r} must be "
                        f"a numpy Generator, a SeedSequence or an integer "
                        f"seed")
    check_seed("rng_or_seed", rng_or_seed)
    return np.random.default_rng(rng_or_seed)


def _range(name: str, value, low_rule: float, integer: bool = False):
    """``(low, high)`` from a number or a pair, with ``low_rule <= low <=
    high`` (``low_rule`` itself excluded for the real ranges)."""
    pair = np.atleast_1d(number_array(f"parameter {name!r}", value))
    if pair.shape == (1,):
        pair = np.repeat(pair, 2)
    ok = pair.shape == (2,) and bool(np.all(np.isfinite(pair))) \
        and pair[0] <= pair[1]
    if integer:
        ok = ok and bool(np.all(pair == np.round(pair))) and pair[0] >= low_rule
        rule = f"an integer >= {low_rule:g} or a pair (low, high) of them"
    else:
        ok = ok and pair[0] > low_rule
        rule = f"a number > {low_rule:g} or a pair (low, high) of them"
    if not ok:
        raise ValueError(f"parameter {name!r} = {value!r} must be {rule} "
                         f"with low <= high")
    return (int(pair[0]), int(pair[1])) if integer else \
        (float(pair[0]), float(pair[1]))


def _box(box) -> np.ndarray:
    arr = number_array("parameter 'box'", box)
    if arr.ndim != 2 or arr.shape[0] != 2 or arr.shape[1] < 1 \
            or not np.all(np.isfinite(arr)) or not np.all(arr[0] < arr[1]):
        raise ValueError(f"parameter 'box' = {box!r} must be two finite "
                         f"corners [low, high], each of length n, with "
                         f"low < high on every axis")
    return arr


def random_environment(rng_or_seed, box, *, count=(10, 30),
                       magnitude=(10.0, 50.0), spread=(0.5, 1.5),
                       clear_of=None, clearance: float = 5.0,
                       max_tries: int = 1000) -> list:
    """Seeded random field of Gaussian obstacles.

    The number of obstacles is drawn uniformly from ``count``; each
    obstacle's magnitude and spread uniformly from their ranges, then its
    centre uniformly in ``box`` until it lies at least ``clearance``
    spreads from every point of ``clear_of`` (rejection sampling).

    Parameters
    ----------
    rng_or_seed : numpy.random.Generator, SeedSequence or int
        The random source; the same seed gives the same environment.
    box : array_like, shape (2, n)
        Low and high corners of the region of the centres; n is the
        dimension.
    count : int or (int, int)
        Number of obstacles, or the inclusive range it is drawn from.
    magnitude, spread : float or (float, float)
        Value or range of the magnitudes ``A`` (> 0) and spreads ``sigma``
        (> 0).
    clear_of : array_like, shape (k, n), optional
        Points no obstacle may sit on: the pursuer's start, the target's
        start or its whole path.
    clearance : float
        Least distance from ``clear_of``, in spreads of the obstacle
        (>= 0).  At 5 spreads an obstacle's own gradient is below
        ``2e-5 A / sigma``, so a target on that path is not pushed off its
        capture by an obstacle.
    max_tries : int
        Draws of one centre before giving up (>= 1).

    Returns
    -------
    list of (ndarray, float, float)
        ``(centre, magnitude, spread)`` per obstacle, in draw order.

    Raises
    ------
    ValueError
        For a bad argument (named), or when a centre cannot be placed in
        ``max_tries`` draws (the box has no room at that clearance).
    """
    rng = _generator(rng_or_seed)
    box = _box(box)
    n = box.shape[1]
    count = _range("count", count, 0, integer=True)
    magnitude = _range("magnitude", magnitude, 0.0)
    spread = _range("spread", spread, 0.0)
    clearance = check_number("clearance", clearance)
    if not (math.isfinite(clearance) and clearance >= 0):
        raise ValueError(f"parameter 'clearance' = {clearance!r} must be "
                         f"finite and >= 0 (spreads)")
    max_tries = check_integer("max_tries", max_tries, 1)
    points = np.zeros((0, n)) if clear_of is None else np.atleast_2d(
        number_array("parameter 'clear_of'", clear_of))
    if points.ndim != 2 or points.shape[1] != n \
            or not np.all(np.isfinite(points)):
        raise ValueError(f"parameter 'clear_of' has shape {points.shape}; "
                         f"it must be finite points of shape (k, {n}) (the "
                         f"box's dimension)")
    m = int(rng.integers(count[0], count[1] + 1))
    obstacles = []
    for k in range(m):
        a = float(rng.uniform(*magnitude))
        s = float(rng.uniform(*spread))
        obstacles.append((_place(rng, box, points, clearance * s, max_tries,
                                 k), a, s))
    return obstacles


def _place(rng, box, points, radius, max_tries, k) -> np.ndarray:
    """A centre in ``box`` at least ``radius`` from every point."""
    for _ in range(max_tries):
        c = rng.uniform(box[0], box[1])
        if points.shape[0] == 0 or np.min(
                np.sum((points - c) ** 2, axis=1)) >= radius * radius:
            return c
    raise ValueError(f"obstacle {k}: no centre in box {box.tolist()} lies "
                     f"{radius:g} from the points to keep clear after "
                     f"{max_tries} draws; enlarge the box or lower "
                     f"'clearance' or 'spread'")


def corridor(start, direction, length: float, width: float, *,
             magnitude: float = 20.0, spread: float = 0.5,
             spacing: float | None = None) -> list:
    """A straight 2-D corridor: two walls of overlapping Gaussians.

    The walls run parallel to the axis from ``start`` along ``direction``
    for ``length``, at ``width / 2`` on either side of it.  Each wall is a
    row of equal obstacles at most ``spacing`` apart.  Along a row of
    Gaussians the sum ripples by ``2 exp(-2 pi^2 sigma^2 / spacing^2)`` of
    its mean (Poisson summation): 3e-4 at 1.5 spreads, 6e-9 at one, so
    such a wall has no dips for the pursuer to slip through.

    Parameters
    ----------
    start : array_like, shape (2,)
        A point on the axis where the walls begin.
    direction : array_like, shape (2,)
        Direction of the axis (any length > 0).
    length : float
        Length of the walls (> 0).
    width : float
        Distance between the walls (> 0).
    magnitude, spread : float
        Magnitude ``A`` and spread ``sigma`` of every wall obstacle (> 0).
    spacing : float, optional
        Largest distance between neighbours on a wall (> 0; default one
        spread).

    Returns
    -------
    list of (ndarray, float, float)
        The left wall then the right wall, each from ``start`` on; ``2 *
        (ceil(length / spacing) + 1)`` obstacles.
    """
    start = _vector2("start", start)
    direction = _vector2("direction", direction)
    norm = float(np.hypot(*direction))
    if norm == 0:
        raise ValueError(f"parameter 'direction' = {direction.tolist()} must "
                         f"not be zero")
    axis = direction / norm
    normal = np.array([-axis[1], axis[0]])
    length = check_positive("length", length)
    width = check_positive("width", width)
    magnitude = check_positive("magnitude", magnitude)
    spread = check_positive("spread", spread)
    spacing = spread if spacing is None else check_positive("spacing",
                                                            spacing)
    # 1e-9: a length that is a whole number of spacings in floating point
    per_wall = int(math.ceil(length / spacing - 1e-9)) + 1
    along = np.linspace(0.0, length, per_wall)
    return [(start + a * axis + side * 0.5 * width * normal, magnitude,
             spread) for side in (1.0, -1.0) for a in along]


def _vector2(name: str, value) -> np.ndarray:
    arr = number_array(f"parameter {name!r}", value).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"parameter {name!r} = {value!r} must be a finite "
                         f"2-vector (a corridor is planar)")
    return arr


def pad_obstacles(obstacles, m: int, spread: float = 1.0) -> list:
    """``obstacles`` filled up to ``m`` with magnitude-0 obstacles.

    A loop built with the result has ``m`` obstacle slots; any environment
    of up to ``m`` obstacles then runs on it through
    :func:`obstacle_params`, without a new compile.

    Parameters
    ----------
    obstacles : sequence of (centre, magnitude, spread)
        At least one obstacle (its centre gives the dimension).
    m : int
        Number of slots (>= ``len(obstacles)``).
    spread : float
        Spread of the empty slots (> 0: the rule of the spreads; it does
        not matter otherwise).

    Returns
    -------
    list of (ndarray, float, float)
    """
    obstacles = _checked(obstacles)
    if isinstance(m, bool) or not isinstance(m, numbers.Integral) \
            or m < len(obstacles) or m < 1:
        raise ValueError(f"parameter 'm' = {m!r} must be an integer >= 1 "
                         f"and >= the {len(obstacles)} obstacles given")
    spread = check_positive("spread", spread)
    if not obstacles:
        raise ValueError("parameter 'obstacles' is empty; give one obstacle "
                         "(for the dimension) or build the empty slots "
                         "yourself")
    n = obstacles[0][0].shape[0]
    return obstacles + [(np.zeros(n), 0.0, spread)] * (m - len(obstacles))


def obstacle_params(obstacles, m: int | None = None, n: int | None = None,
                    spread: float = 1.0) -> dict:
    """The obstacle parameters of a loop for one batch row.

    Parameters
    ----------
    obstacles : sequence of (centre, magnitude, spread)
        The environment (may be empty when ``n`` is given).
    m : int, optional
        The loop's slots (default ``len(obstacles)``); unused slots get
        magnitude 0.
    n : int, optional
        Dimension (default: from the first centre).
    spread : float
        Spread of the empty slots.

    Returns
    -------
    dict
        ``obstacle_centres`` (m, n), ``obstacle_magnitudes`` (m,),
        ``obstacle_spreads`` (m,).
    """
    obstacles = _checked(obstacles)
    if n is None:
        if not obstacles:
            raise ValueError("parameter 'n' is needed for an empty "
                             "environment")
        n = obstacles[0][0].shape[0]
    m = len(obstacles) if m is None else m
    if isinstance(m, bool) or not isinstance(m, numbers.Integral) \
            or m < len(obstacles):
        raise ValueError(f"parameter 'm' = {m!r} must be an integer >= the "
                         f"{len(obstacles)} obstacles given")
    spread = check_positive("spread", spread)
    centres = np.zeros((m, n))
    magnitudes = np.zeros(m)
    spreads = np.full(m, spread)
    for k, (c, a, s) in enumerate(obstacles):
        if c.shape != (n,):
            raise ValueError(f"obstacle {k} centre {c.tolist()} has length "
                             f"{c.size}; dimension n = {n}")
        centres[k], magnitudes[k], spreads[k] = c, a, s
    return {"obstacle_centres": centres, "obstacle_magnitudes": magnitudes,
            "obstacle_spreads": spreads}


def _checked(obstacles) -> list:
    """Obstacles as ``(centre array, magnitude, spread)`` with the rules of
    the potential block (centres of one length, magnitude >= 0, spread
    > 0)."""
    out = []
    for k, obstacle in enumerate(obstacles):
        centre, magnitude, spread = split_obstacle(k, obstacle)
        centre = number_array(f"obstacle {k} centre", centre).reshape(-1)
        magnitude = check_number(f"obstacle {k} magnitude", magnitude)
        spread = check_number(f"obstacle {k} spread", spread)
        if out and centre.shape != out[0][0].shape:
            raise ValueError(f"obstacle {k} centre {centre.tolist()} has "
                             f"length {centre.size}; obstacle 0's has "
                             f"{out[0][0].size}")
        if not (np.all(np.isfinite(centre)) and math.isfinite(magnitude)
                and magnitude >= 0 and math.isfinite(spread) and spread > 0):
            raise ValueError(f"obstacle {k} = {obstacle!r} must have a "
                             f"finite centre, magnitude >= 0 and spread > 0")
        out.append((centre, magnitude, spread))
    return out


def local_minimum_episodes(t, grad_norm, distance, *, grad_tol: float,
                           delta: float, min_duration: float) -> list:
    """Intervals where the pursuer sits in a local minimum of J.

    An episode is a maximal run of consecutive samples with ``grad_norm <
    grad_tol`` and ``distance > delta`` (a NaN sample is neither) whose
    duration, ``t[last] - t[first]``, is at least ``min_duration``.

    Parameters
    ----------
    t : array_like, shape (k,)
        Sample times, strictly increasing.
    grad_norm, distance : array_like, shape (k,)
        ``||grad_{x_p} J||`` and ``||x_p - x_t||`` at those times.
    grad_tol : float
        Gradient tolerance (> 0): above the ripple of the sampled
        ``||grad J||`` at a minimum, far below the distance of a trap (see
        the module's notes on tolerances above ``delta``).
    delta : float
        Capture radius (>= 0).
    min_duration : float
        Least duration of an episode, seconds (>= 0): the pursuer crosses
        critical points (saddles between obstacles) in passing.

    Returns
    -------
    list of (float, float)
        ``(start, end)`` times of the episodes, in order.  An episode that
        ends on the last sample lasted to the end of the run
        (:func:`trapped`).
    """
    t = number_array("parameter 't'", t).reshape(-1)
    g = number_array("parameter 'grad_norm'", grad_norm).reshape(-1)
    d = number_array("parameter 'distance'", distance).reshape(-1)
    if g.shape != t.shape or d.shape != t.shape:
        raise ValueError(f"parameters 't', 'grad_norm', 'distance' have "
                         f"lengths {t.size}, {g.size}, {d.size}; they must "
                         f"be equal")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError("parameter 't' must be finite and strictly "
                         "increasing")
    grad_tol = check_positive("grad_tol", grad_tol)
    for name, value in (("delta", delta), ("min_duration", min_duration)):
        v = check_number(name, value)
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be finite "
                             f"and >= 0")
    with np.errstate(invalid="ignore"):
        stuck = (g < grad_tol) & (d > delta)
    # run boundaries: +1 where a run starts, -1 after it ends
    edges = np.diff(np.concatenate([[0], stuck.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    # 1e-9: durations made of sums of a float step are not exact
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends)
            if t[b] - t[a] >= min_duration - 1e-9 * max(1.0, min_duration)]


def trapped(episodes, t_end: float) -> tuple[bool, bool]:
    """``(ever, at_end)``: whether there is an episode, and whether the
    last one lasts to ``t_end`` (the run's last sample time).

    A moving target can pull a trapped pursuer out of its minimum later,
    so the two differ.
    """
    episodes = list(episodes)
    return bool(episodes), bool(episodes) and episodes[-1][1] >= t_end
