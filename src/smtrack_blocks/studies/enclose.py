"""Study ``enclose``: N dynamic pursuers surround the paper's target.

The goal (N = 4, R = 1, 60 s, figures over the last 20 s): every distance
to the target within R +- 0.1, neighbour angle gaps within 90 +- 20
degrees, no two pursuers closer than 0.3 at any time.  Then N from 2 to 8,
several seeded random starts each.

Every run is :func:`~smtrack_blocks.paper.enclosing.enclosing_loop` (the
paper's dynamic pursuer per agent, its masses spread over the law's bounds
and its disturbance phases over the circle) against the paper's target,
started from :func:`~smtrack_blocks.paper.enclosing.random_placements` (annulus
2..4 around the target, pursuers at least 0.5 apart), on the default
engine.  The main run's figures carry their error estimate: the same
figure from the companion run at a ten times looser tolerance.

Written to ``out``: ``enclose.json``, ``enclose.png`` (the main run's
paths and the sweep's figures) and ``enclose.md``.
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import numpy as np

from ..framework.checks import check_integer

__all__ = ["enclose", "GOAL", "QUICK"]

# ``smtrack study enclose --quick``: a first look in seconds
QUICK = {"sweep": (2, 3), "seeds": 1, "horizon": 30.0, "window": 10.0}

GOAL = {"radius_error_max": 0.1, "angle_gap_error_max_deg": 20.0,
        "min_pair_distance": 0.3}

_START = (1.0, 1.0)     # the paper's target start


def _meets(figures: dict) -> bool:
    """Whether one run's figures meet the goal (2-D)."""
    return (figures["radius_error_max"] <= GOAL["radius_error_max"]
            and figures["angle_gap_error_max_deg"]
            <= GOAL["angle_gap_error_max_deg"]
            and figures["min_pair_distance"] >= GOAL["min_pair_distance"])


def _check_study_args(pursuers, sweep, seeds, horizon, window, radius):
    pursuers = check_integer("pursuers", pursuers, 2)
    sweep = [int(k) for k in sweep]
    if not sweep or min(sweep) < 2:
        raise ValueError(f"parameter 'sweep' = {sweep!r} must be pursuer "
                         f"counts >= 2")
    seeds = check_integer("seeds", seeds, 1)
    if not 0 < window < horizon:
        raise ValueError(f"parameters 'window' = {window!r} and 'horizon' = "
                         f"{horizon!r} must satisfy 0 < window < horizon")
    if not radius > 0:
        raise ValueError(f"parameter 'radius' = {radius!r} must be > 0")
    return sweep


def _sweep_row(count, radius, seeds, horizon, window, dt, progress):
    """One batch of ``seeds`` random starts with ``count`` pursuers."""
    import smtrack_blocks as sb
    from ..paper.enclosing import (enclosing_figures, enclosing_initial_state,
                                   enclosing_loop, random_placements)

    loop = enclosing_loop(count, radius=radius)
    x0 = np.array([enclosing_initial_state(
        loop, random_placements(count, _START, seed=seed), xt=_START)
        for seed in range(seeds)])
    start = time.perf_counter()
    table, paths = sb.simulate_batch(
        loop, None, x0, horizon=horizon, dt=dt, window=window,
        error_estimate=False, return_trajectories=True, progress=progress)
    wall = time.perf_counter() - start
    runs = [enclosing_figures(paths.response(r), radius, window)
            for r in range(seeds)]
    return {"pursuers": count, "runs": seeds,
            "goal_rate": float(np.mean([_meets(f) for f in runs])),
            "radius_error_max": max(f["radius_error_max"] for f in runs),
            "angle_gap_error_max_deg": max(f["angle_gap_error_max_deg"]
                                           for f in runs),
            "min_pair_distance": min(f["min_pair_distance"] for f in runs),
            "s_rms_median": float(np.median(table["s_rms"])),
            "wall_seconds": wall}


def _main_run(pursuers, radius, horizon, window, dt):
    """The goal's run, with the companion's figures as error estimates."""
    import smtrack_blocks as sb
    from ..paper.enclosing import (enclosing_figures, enclosing_initial_state,
                                   enclosing_loop, random_placements)

    loop = enclosing_loop(pursuers, radius=radius)
    x0 = enclosing_initial_state(
        loop, random_placements(pursuers, _START, seed=0), xt=_START)
    start = time.perf_counter()
    response = sb.simulate(loop, horizon, initial_state=x0, dt=dt)
    wall = time.perf_counter() - start
    figures = enclosing_figures(response, radius, window)
    twin = enclosing_figures(response.companion, radius, window)
    errors = {f"{key}_error": abs(figures[key] - twin[key])
              for key in GOAL}
    solver = {key: response.solver.get(key) for key in
              ("engine", "method", "rtol", "atol")}
    solver["companion"] = {key: response.solver["companion"].get(key)
                           for key in ("method", "rtol", "atol")}
    return response, figures, errors, solver, wall


def _plot(path, response, rows, radius):
    from ..paper.enclosing import pursuer_count

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(response.output_labels)
    y = np.asarray(response.outputs)
    count = pursuer_count(labels)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    # in the target's frame: the ring is still, the target's sway is not
    xt = y[[labels.index("xt[0]"), labels.index("xt[1]")]]
    for k in range(count):
        rel = y[[labels.index(f"xp{k}[0]"), labels.index(f"xp{k}[1]")]] - xt
        line, = a.plot(*rel, lw=0.8, label=f"pursuer {k}")
        a.plot(*rel[:, -1], "o", ms=5, color=line.get_color())
    a.plot(0.0, 0.0, "k*", ms=9, label="target")
    a.add_patch(plt.Circle((0.0, 0.0), radius, fill=False, ls="--",
                           color="grey"))
    a.set_aspect("equal"); a.set_xlabel("x1 - xt1"); a.set_ylabel("x2 - xt2")
    a.legend(fontsize=7, loc="upper right")
    a.set_title(f"{count} pursuers relative to the target (dots: end)")
    counts = [row["pursuers"] for row in rows]
    b.plot(counts, [row["radius_error_max"] for row in rows], "o-",
           label="max |d - R|")
    b.plot(counts, [row["angle_gap_error_max_deg"] / 100.0 for row in rows],
           "s-", label="max angle gap error / 100 deg")
    b.plot(counts, [row["min_pair_distance"] for row in rows], "^-",
           label="min pair distance")
    for value in (GOAL["radius_error_max"], GOAL["min_pair_distance"]):
        b.axhline(value, color="grey", lw=0.8)
    b.set_xlabel("pursuers N"); b.legend(fontsize=7)
    b.set_title("worst over the seeded starts")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def enclose(out="smtrack-studies", *, pursuers: int = 4,
            radius: float = 1.0, sweep=range(2, 9), seeds: int = 4,
            horizon: float = 60.0, window: float = 20.0, dt: float = 0.01,
            progress: bool = False) -> dict:
    """The enclosing goal for ``pursuers`` and a sweep over N.

    Parameters
    ----------
    out : path-like
        Folder for ``enclose.json``, ``.png`` and ``.md`` (created).
    pursuers : int
        N of the goal's run.
    radius : float
        R.
    sweep : iterable of int
        Pursuer counts of the sweep.
    seeds : int
        Random starts per count (seeds 0 .. seeds-1).
    horizon, window : float
        Run length and the window of the steady-state figures (s).
    dt : float
        Output spacing (the pair distance is checked at every output).
    progress : bool
        tqdm progress bars.

    Returns
    -------
    dict
        What ``enclose.json`` holds: the goal run's figures at the top
        level (``pursuers``, ``radius``, ``radius_error_max``,
        ``angle_gap_error_max_deg``, ``min_pair_distance`` and their
        ``_error``), ``solver``, ``rows`` (the sweep) and
        ``wall_seconds``.
    """
    sweep = _check_study_args(pursuers, sweep, seeds, horizon, window,
                              radius)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    # one diagram per pursuer count: compiled side by side first
    from ..paper.enclosing import enclosing_loop
    from ..paper.warmup import compile_systems

    compile_systems([functools.partial(enclosing_loop, count, radius=radius)
                     for count in sorted({pursuers, *sweep})])
    response, figures, errors, solver, main_wall = _main_run(
        pursuers, radius, horizon, window, dt)
    rows = [_sweep_row(count, radius, seeds, horizon, window, dt, progress)
            for count in sweep]
    wall = time.perf_counter() - start
    result = {"study": "enclose", **figures, "radius": radius, **errors,
              "goal": GOAL, "goal_met": _meets(figures),
              "main_run_seconds": main_wall, "solver": solver,
              "settings": {"target": "paper_target", "horizon": horizon,
                           "window": window, "dt": dt, "seeds": seeds,
                           "starts": "random_placements(annulus 2..4, "
                                     "0.5 apart)",
                           "potential": "enclosing_potential (repulsion 1, "
                                        "spread 2 R sin(pi/N) / 3)"},
              "rows": rows, "wall_seconds": wall}
    (out / "enclose.json").write_text(json.dumps(result, indent=2))
    _plot(out / "enclose.png", response, rows, radius)
    lines = [
        "# Study: enclosing the paper's target", "",
        f"{pursuers} dynamic pursuers, R = {radius:g}, {horizon:g} s, "
        f"figures over the last {window:g} s "
        f"({solver['method']} at rtol {solver['rtol']:g}; error = gap to "
        f"the companion at rtol {solver['companion']['rtol']:g}):", "",
        "| figure | goal | measured | error |", "|---|---|---|---|",
        f"| max distance error to R | <= {GOAL['radius_error_max']:g} | "
        f"{figures['radius_error_max']:.4f} | "
        f"{errors['radius_error_max_error']:.1e} |",
        f"| max angle gap error (deg) | <= "
        f"{GOAL['angle_gap_error_max_deg']:g} | "
        f"{figures['angle_gap_error_max_deg']:.2f} | "
        f"{errors['angle_gap_error_max_deg_error']:.1e} |",
        f"| min pair distance (whole run) | >= "
        f"{GOAL['min_pair_distance']:g} | "
        f"{figures['min_pair_distance']:.3f} | "
        f"{errors['min_pair_distance_error']:.1e} |", "",
        f"Sweep, {seeds} seeded starts per N (worst over the starts):", "",
        "| N | goal met | max distance error | max angle gap error (deg) | "
        "min pair distance | batch s |", "|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['pursuers']} | {row['goal_rate']:.2f} | "
                     f"{row['radius_error_max']:.4f} | "
                     f"{row['angle_gap_error_max_deg']:.2f} | "
                     f"{row['min_pair_distance']:.3f} | "
                     f"{row['wall_seconds']:.1f} |")
    lines += ["", f"{wall:.1f} s in all (`smtrack study enclose`).", "",
              "![enclose](enclose.png)", ""]
    (out / "enclose.md").write_text("\n".join(lines))
    return result
