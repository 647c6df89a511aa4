"""Study ``environments``: capture and local minima among many obstacles.

The paper closes Fig. 7 (one Gaussian obstacle) by saying the law "might"
capture targets "in a structured environment".  Measured here, on the
Fig. 7 set-up (dynamic loop, mu = 0.1, the paper's target starting at
[10, 10], the pursuer at the origin at rest) for 50 s instead of 300 s
(in free space and around the paper's obstacle it captures at 8.9 s; a
pursuer that the moving target releases from a trap by 35 s can still
count as captured over the 15 s window):

* **random** fields (:func:`~smtrack_blocks.blocks.obstacle_fields.random_environment`)
  of 10-30 Gaussian obstacles, magnitudes uniform in [10, 50] (the paper's
  is 50) and spreads in [0.5, 1.5], centres uniform in the bounding box of
  the pursuer's start and the target's path, 2 wider on each side, and at
  least 5 spreads from the pursuer's start and from every point of the
  target's path over the run (its path is known in advance).  So a run
  that fails fails on the way there: no obstacle sits on the target and
  offsets the minimum of J from it.  Rows are bands of the count (10-16,
  17-23, 24-30, the count uniform within each), so the bands together
  draw the count uniformly from 10-30.
* **corridor** (:func:`~smtrack_blocks.blocks.obstacle_fields.corridor`): the pursuer
  starts in the middle of a corridor of random length (10-16) and width
  (2-3), walls of 15 Gaussians each (magnitude 20, spread 0.8, so the
  walls are smooth and stop a pursuer pulled at them from 20 away), its
  axis at a random angle to the bearing of the target's start, either
  side; rows are bands of that angle.  While the target's projection on
  the axis lies between the ends of the walls, J has a local minimum at
  the wall facing the target; the target's motion moves it along the wall
  and may carry it past an end, which releases the pursuer.
* two single runs as references: free space, and the paper's Fig. 7
  obstacle.

One loop with 30 obstacle slots serves every run (unused slots have
magnitude 0; :func:`~smtrack_blocks.blocks.obstacle_fields.pad_obstacles`), so all of
them go in one :func:`~smtrack_blocks.simulate_batch` on the default
engine, with trajectories on a 0.05 s grid for the detector, and without
the companion runs that give every figure its error estimate
(``error_estimate=False``; pass True for them, at twice the time): the
figures here are verdicts with wide margins (a captured run stays within
0.01 of the target against ``delta`` = 0.1, a trapped one ~10 away), and
the JSON keeps every run's steady-state distance and each row's largest
among its captured runs.  The rates carry their sampling error instead:
a 95 % Wilson interval over the row's runs.  A run
*captures* when the distance stays within ``delta`` over the last
``window`` seconds; its capture time is the batch's (first time after which
the distance stays within ``delta``).  A run is *trapped* over every
episode of at least ``min_duration`` seconds with ``||grad J|| <
grad_tol`` and the distance above ``delta``
(:func:`~smtrack_blocks.blocks.obstacle_fields.local_minimum_episodes`): "ever
trapped" if it has one, "trapped at the end" if the last one lasts to the
end of the run.  ``grad_tol`` = 0.5 sits above the ripple of the sampled
``||grad J||`` of a pursuer held in a minimum (the law chatters about
``grad J = 0``: up to ~0.2 here) and far below the distance of a trap
(~10); a pursuer moving in free space has ``||grad J||`` equal to its
distance, and the captured ones stay within 0.01.  A pursuer crawling
along a corridor wall sits at 0.1-0.6, so only parts of such a crawl
count.

Written to ``out``: ``environments.json`` (one row per configuration:
capture rate, median capture time over the captured runs, the two trapped
rates, the settings, every run's facts and the wall time),
``environments.png`` (the rates and times), ``environments_maps.png`` (one
run of each configuration: obstacles, paths, trap episodes) and
``environments.md``.  ``wall_seconds`` is the batch's time;
``compile_seconds``, before it, what compiling the loop cost (or loading it
from the kernel cache: about a second once compiled on this machine).
"""

from __future__ import annotations

import json
import math
import numbers
import time
from pathlib import Path

import numpy as np

from ..framework.checks import check_integer
from ..blocks import obstacle_fields as envs

__all__ = ["environments", "target_path", "wilson_interval", "COUNT_BANDS",
           "ANGLE_BANDS", "SLOTS", "QUICK"]

# ``smtrack study environments --quick``: a first look in seconds
QUICK = {"counts": ((10, 16),), "angles": ((0.0, 30.0),),
         "per_configuration": 3, "horizon": 30.0, "window": 10.0}

SLOTS = 30
COUNT_BANDS = ((10, 16), (17, 23), (24, 30))
ANGLE_BANDS = ((0.0, 30.0), (30.0, 60.0), (60.0, 90.0))
PURSUER = np.zeros(2)
TARGET_START = np.array([10.0, 10.0])
# random fields
MAGNITUDES = (10.0, 50.0)
SPREADS = (0.5, 1.5)
CLEARANCE = 5.0
MARGIN = 2.0
# corridors: 15 obstacles per wall fill the 30 slots
CORRIDOR_LENGTHS = (10.0, 16.0)
CORRIDOR_WIDTHS = (2.0, 3.0)
CORRIDOR_MAGNITUDE = 20.0
CORRIDOR_SPREAD = 0.8
PER_WALL = 15        # at most 16 / 14 = 1.14 apart: 1.43 spreads


def target_path(target, start, times) -> np.ndarray:
    """Positions, shape (len(times), n), of a sum-of-sinusoids target.

    Its velocity ``a + sum_k b_k sin(w_k t + phi_k)`` integrates to ``start
    + a t + sum_k b_k / w_k (cos phi_k - cos(w_k t + phi_k))`` (a mode of
    zero frequency contributes ``b_k sin(phi_k) t``).
    """
    p = target.params
    t = np.asarray(times, float)[:, None, None]
    a, b = np.asarray(p["target_offset"]), np.asarray(p["target_amplitude"])
    w, ph = np.asarray(p["target_frequency"]), np.asarray(p["target_phase"])
    safe = np.where(w == 0, 1.0, w)
    modes = np.where(w == 0, b * np.sin(ph) * t,
                     b / safe * (np.cos(ph) - np.cos(w * t + ph)))
    return np.asarray(start, float) + a * t[:, :, 0] + modes.sum(axis=2)


def _configurations(counts, angles) -> list[dict]:
    rows = [{"name": "free space", "family": "none"},
            {"name": "paper Fig. 7 obstacle", "family": "paper"}]
    rows += [{"name": f"random {lo}-{hi}", "family": "random",
              "count": [lo, hi]} for lo, hi in counts]
    rows += [{"name": f"corridor {lo:g}-{hi:g} deg", "family": "corridor",
              "angle_deg": [lo, hi]} for lo, hi in angles]
    return rows


def _draw(config: dict, rng, box, clear) -> tuple[list, dict]:
    """One environment of a configuration and its drawn facts."""
    family = config["family"]
    if family == "none":
        return [], {}
    if family == "paper":
        return [(np.array([5.0, 5.0]), 50.0, 2.0)], {}
    if family == "random":
        obstacles = envs.random_environment(
            rng, box, count=config["count"], magnitude=MAGNITUDES,
            spread=SPREADS, clear_of=clear, clearance=CLEARANCE)
        return obstacles, {}
    # a corridor centred on the pursuer's start, either side of the bearing
    angle = rng.uniform(*config["angle_deg"]) * rng.choice([-1.0, 1.0])
    length = rng.uniform(*CORRIDOR_LENGTHS)
    width = rng.uniform(*CORRIDOR_WIDTHS)
    bearing = math.atan2(*(TARGET_START - PURSUER)[::-1])
    axis = np.array([math.cos(bearing + math.radians(angle)),
                     math.sin(bearing + math.radians(angle))])
    obstacles = envs.corridor(
        PURSUER - 0.5 * length * axis, axis, length, width,
        magnitude=CORRIDOR_MAGNITUDE, spread=CORRIDOR_SPREAD,
        spacing=length / (PER_WALL - 1))
    return obstacles, {"angle_deg": float(angle), "length": float(length),
                       "width": float(width)}


def _check(counts, angles, per_configuration, horizon, window, dt,
           grad_tol, delta, min_duration):
    """Raise naming the first bad argument of :func:`environments`."""
    from ..framework.checks import check_number, check_positive, check_window

    for lo_hi in counts:
        if len(lo_hi) != 2 or not all(isinstance(c, numbers.Integral) and
                                      not isinstance(c, bool) for c in lo_hi) \
                or not 1 <= lo_hi[0] <= lo_hi[1] <= SLOTS:
            raise ValueError(f"parameter 'counts' = {counts!r} must be pairs "
                             f"(low, high) of integers with 1 <= low <= "
                             f"high <= {SLOTS} (the loop's obstacle slots)")
    for lo_hi in angles:
        if len(lo_hi) != 2 or not 0 <= check_number("angles", lo_hi[0]) \
                <= check_number("angles", lo_hi[1]) <= 180:
            raise ValueError(f"parameter 'angles' = {angles!r} must be pairs "
                             f"(low, high) of degrees with 0 <= low <= high "
                             f"<= 180")
    per_configuration = check_integer("per_configuration", per_configuration, 1)
    check_window(window, horizon)
    check_positive("dt", dt)
    check_positive("grad_tol", grad_tol)
    if not check_number("delta", delta) > 0:
        raise ValueError(f"parameter 'delta' = {delta!r} must be > 0")
    if not 0 <= check_number("min_duration", min_duration) < horizon:
        raise ValueError(f"parameter 'min_duration' = {min_duration!r} must "
                         f"be >= 0 and shorter than 'horizon' = {horizon!r}")


def environments(out="smtrack-studies", *, counts=COUNT_BANDS,
                 angles=ANGLE_BANDS, per_configuration: int = 12,
                 seed: int = 0, horizon: float = 50.0, window: float = 15.0,
                 delta: float = 0.1, grad_tol: float = 0.5,
                 min_duration: float = 3.0, dt: float = 0.05,
                 error_estimate: bool = False,
                 progress: bool = False) -> dict:
    """Capture rate, capture time and local-minimum traps per environment.

    Parameters
    ----------
    out : path-like
        Folder for ``environments.json``, the PNGs and ``.md`` (created).
    counts : sequence of (int, int)
        Bands of the obstacle count of the random fields (within 1..30,
        the loop's slots), one row each.
    angles : sequence of (float, float)
        Bands of the angle, degrees, between a corridor's axis and the
        bearing of the target's start (within 0..180), one row each.
    per_configuration : int
        Environments per random or corridor row (the two reference rows
        are one run each: the target is deterministic).
    seed : int
        Seed of the environments: run j of row i draws from
        ``SeedSequence([seed, i, j])``.
    horizon, window, delta : float
        Run length, steady-state window and capture radius.
    grad_tol, min_duration : float
        The trap detector's gradient tolerance and least duration.
    dt : float
        Output spacing of the trajectories the detector reads (not the
        solver's step: the default engine is adaptive).
    error_estimate : bool
        Also run the companions (twice the time); the rows then have
        ``within_tolerance_rate`` and the runs ``within_tolerance``.
    progress : bool
        tqdm progress bar of the batch.

    Returns
    -------
    dict
        What ``environments.json`` holds.
    """
    import smtrack_blocks as sb
    from ..blocks import paper_target
    from ..paper.scenarios import get

    counts = [tuple(c) for c in counts]
    angles = [tuple(a) for a in angles]
    _check(counts, angles, per_configuration, horizon, window, dt, grad_tol,
           delta, min_duration)
    # numpy integers are not JSON
    counts = [(int(lo), int(hi)) for lo, hi in counts]
    angles = [(float(lo), float(hi)) for lo, hi in angles]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    clear = np.vstack([PURSUER, target_path(
        paper_target(2), TARGET_START, np.arange(0.0, horizon + dt, 0.1))])
    box = np.array([clear.min(axis=0) - MARGIN, clear.max(axis=0) + MARGIN])
    configs = _configurations(counts, angles)
    draws = []           # (config index, obstacles, facts)
    for i, config in enumerate(configs):
        runs = 1 if config["family"] in ("none", "paper") \
            else per_configuration
        for j in range(runs):
            rng = np.random.default_rng(np.random.SeedSequence([seed, i, j]))
            draws.append((i, *_draw(config, rng, box, clear)))
    scenario = get("fig7")
    loop = scenario.with_options(obstacles=envs.pad_obstacles(
        scenario.options["obstacles"], SLOTS)).build()
    rows = [envs.obstacle_params(obs, SLOTS, n=2) for _, obs, _ in draws]
    x0 = scenario.initial_state(loop)
    start = time.perf_counter()
    # compiled (or loaded from the disk cache) apart, so that the wall
    # time is the runs'
    compiled = sb.compile(loop)
    compiled.kernel("adaptive_batch")
    compile_seconds = time.perf_counter() - start
    start = time.perf_counter()
    table, traj = sb.simulate_batch(
        compiled, rows, x0, horizon=horizon, dt=dt, window=window, delta=delta,
        error_estimate=error_estimate, return_trajectories=True,
        progress=progress)
    wall = time.perf_counter() - start
    runs = _run_facts(draws, configs, table, traj, delta, grad_tol,
                      min_duration)
    summary = [_summarise(config, [r for r in runs
                                   if r["configuration"] == config["name"]])
               for config in configs]
    result = {"study": "environments", "rows": summary,
              "settings": {
                  "loop": "dynamic_loop of Fig. 7 (mu=0.1), 30 obstacle "
                          "slots", "target": "paper's, from [10, 10]",
                  "pursuer_start": PURSUER.tolist(), "seed": seed,
                  "per_configuration": per_configuration,
                  "horizon": horizon, "window": window, "delta": delta,
                  "grad_tol": grad_tol, "min_duration": min_duration,
                  "output_dt": dt, "error_estimate": error_estimate,
                  "random": {
                      "magnitudes": MAGNITUDES, "spreads": SPREADS,
                      "clearance_spreads": CLEARANCE,
                      "box": box.tolist()},
                  "corridor": {"lengths": CORRIDOR_LENGTHS,
                               "widths": CORRIDOR_WIDTHS,
                               "magnitude": CORRIDOR_MAGNITUDE,
                               "spread": CORRIDOR_SPREAD,
                               "per_wall": PER_WALL},
                  "engine": "default (simulate_batch)"},
              "runs": runs, "wall_seconds": wall,
              "compile_seconds": compile_seconds}
    (out / "environments.json").write_text(json.dumps(result, indent=2))
    _plot_rates(out, summary, horizon)
    _plot_maps(out, configs, draws, traj, runs)
    _write_md(out, result, len(table))
    return result


def _run_facts(draws, configs, table, traj, delta, grad_tol,
               min_duration) -> list[dict]:
    labels = list(traj.compiled.output_labels)
    grad = [labels.index("grad[0]"), labels.index("grad[1]")]
    dist = labels.index("distance")
    t = traj.time
    facts = []
    for r, (i, obstacles, drawn) in enumerate(draws):
        y = traj.outputs[r]
        episodes = envs.local_minimum_episodes(
            t, np.hypot(*y[grad]), y[dist], grad_tol=grad_tol, delta=delta,
            min_duration=min_duration)
        ever, at_end = envs.trapped(episodes, float(t[-1]))
        row = table.iloc[r]
        captured = bool(row["success"]) and bool(
            row["steady_state_max_distance"] <= delta)
        facts.append({
            "configuration": configs[i]["name"], "obstacles": len(obstacles),
            **drawn, "captured": captured,
            "capture_time": round(float(row["capture_time"]), 9)
            if captured else None,
            "steady_state_max_distance": _finite(
                row["steady_state_max_distance"]),
            # rounded: times on the output grid carry float noise
            "episodes": [[round(a, 9), round(b, 9)] for a, b in episodes],
            "trapped_ever": ever, "trapped_at_end": at_end})
        if "within_tolerance" in row:
            facts[-1]["within_tolerance"] = bool(row["within_tolerance"])
    return facts


def _finite(value) -> float | None:
    """``value`` as a float, or None (JSON has no NaN) when not finite."""
    value = float(value)
    return value if math.isfinite(value) else None


def wilson_interval(hits: int, runs: int, z: float = 1.96) -> list:
    """95 % Wilson score interval ``[low, high]`` of a rate ``hits / runs``
    (it stays inside [0, 1] and is not empty at 0 or 1 hits, unlike the
    normal approximation)."""
    p = hits / runs
    centre = (p + z * z / (2 * runs)) / (1 + z * z / runs)
    half = z / (1 + z * z / runs) * math.sqrt(
        p * (1 - p) / runs + z * z / (4 * runs * runs))
    return [max(0.0, centre - half), min(1.0, centre + half)]


def _summarise(config: dict, runs: list[dict]) -> dict:
    captured = [r for r in runs if r["captured"]]
    row = {"configuration": config["name"], "family": config["family"],
           **{k: config[k] for k in ("count", "angle_deg") if k in config},
           "runs": len(runs)}
    for key, fact in (("capture", "captured"),
                      ("trapped_ever", "trapped_ever"),
                      ("trapped_at_end", "trapped_at_end")):
        hits = sum(r[fact] for r in runs)
        row[f"{key}_rate"] = hits / len(runs)
        row[f"{key}_rate_interval"] = wilson_interval(hits, len(runs))
    row["capture_time_median"] = float(np.median(
        [r["capture_time"] for r in captured])) if captured else None
    row["captured_steady_state_max_distance"] = max(
        (r["steady_state_max_distance"] for r in captured), default=None)
    if runs and "within_tolerance" in runs[0]:
        row["within_tolerance_rate"] = float(np.mean(
            [r["within_tolerance"] for r in runs]))
    return row


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _plot_rates(out: Path, summary: list[dict], horizon: float) -> None:
    plt = _pyplot()
    names = [row["configuration"] for row in summary]
    x = np.arange(len(names))
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    for k, (key, label) in enumerate((
            ("capture_rate", "captured"), ("trapped_ever_rate", "ever trapped"),
            ("trapped_at_end_rate", "trapped at the end"))):
        a.bar(x + (k - 1) * 0.27, [row[key] for row in summary], 0.27,
              label=label)
    a.set_ylabel("fraction of runs"); a.set_ylim(0, 1.05)
    a.legend(fontsize=8)
    times = [row["capture_time_median"] for row in summary]
    b.bar(x, [np.nan if v is None else v for v in times], 0.6)
    b.set_ylabel("capture time, s (median of captured runs)")
    for ax in (a, b):
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    fig.suptitle(f"Fig. 7 loop in structured environments ({horizon:g} s "
                 f"runs)")
    fig.tight_layout()
    fig.savefig(out / "environments.png", dpi=110)
    plt.close(fig)


def _plot_maps(out: Path, configs, draws, traj, runs) -> None:
    """One run of each configuration (its first trapped one, else its
    first): J's obstacle part, the paths and where the pursuer was
    trapped."""
    plt = _pyplot()
    labels = list(traj.compiled.output_labels)
    rows = [labels.index(k) for k in ("xp[0]", "xp[1]", "xt[0]", "xt[1]")]
    first = {}
    for r, (i, _, _) in enumerate(draws):
        if i not in first or (runs[r]["trapped_ever"]
                              and not runs[first[i]]["trapped_ever"]):
            first[i] = r
    cols = 4
    fig, axes = plt.subplots(math.ceil(len(configs) / cols), cols,
                             figsize=(3.6 * cols, 3.6 * math.ceil(
                                 len(configs) / cols)), squeeze=False)
    gx, gy = np.meshgrid(np.linspace(-8, 18, 200), np.linspace(-8, 22, 230))
    for ax, (i, r) in zip(axes.flat, sorted(first.items())):
        bumps = np.zeros_like(gx)
        for c, a, s in draws[r][1]:
            bumps += a * np.exp(-((gx - c[0]) ** 2 + (gy - c[1]) ** 2)
                                / (2 * s * s))
        # explicit greys: a colormap would spread them over the top level
        ax.contourf(gx, gy, bumps, levels=[1, 5, 10, 20, 40, 1e9],
                    colors=["0.92", "0.82", "0.7", "0.55", "0.4"])
        xp0, xp1, xt0, xt1 = traj.outputs[r][rows]
        ax.plot(xt0, xt1, color="tab:red", lw=0.8)
        ax.plot(xp0, xp1, color="tab:blue", lw=0.9)
        for a, b in runs[r]["episodes"]:
            k = np.searchsorted(traj.time, a)
            ax.plot(xp0[k], xp1[k], "x", color="tab:orange", ms=7)
        state = "captured" if runs[r]["captured"] else (
            "trapped at end" if runs[r]["trapped_at_end"] else "not captured")
        ax.set_title(f"{configs[i]['name']}: {state}", fontsize=9)
        ax.set_aspect("equal"); ax.set_xlim(-8, 18); ax.set_ylim(-8, 22)
    for ax in list(axes.flat)[len(first):]:
        ax.axis("off")
    fig.suptitle("one run per configuration, its first trapped one if any "
                 "(blue: pursuer, red: target, x: start of a trap episode)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "environments_maps.png", dpi=90)
    plt.close(fig)


def _write_md(out: Path, result: dict, nruns: int) -> None:
    s = result["settings"]
    lines = ["# Study: structured environments", "",
             f"Fig. 7 loop (mu = 0.1, the paper's target from [10, 10]) in "
             f"seeded random fields of Gaussian obstacles and corridors, "
             f"{s['horizon']:g} s runs; captured = distance <= "
             f"{s['delta']:g} over the last {s['window']:g} s; trapped = "
             f"||grad J|| < {s['grad_tol']:g} with the distance above "
             f"{s['delta']:g} for >= {s['min_duration']:g} s.", "",
             "Rates with their 95 % Wilson interval over the runs.", "",
             "| configuration | runs | capture rate | capture time (median) "
             "| ever trapped | trapped at end |", "|---|---|---|---|---|---|"]

    def rate(row, key):
        low, high = row[f"{key}_rate_interval"]
        return f"{row[f'{key}_rate']:.2f} [{low:.2f}, {high:.2f}]"

    for row in result["rows"]:
        t = row["capture_time_median"]
        lines.append(f"| {row['configuration']} | {row['runs']} | "
                     f"{rate(row, 'capture')} | "
                     f"{'-' if t is None else f'{t:.1f} s'} | "
                     f"{rate(row, 'trapped_ever')} | "
                     f"{rate(row, 'trapped_at_end')} |")
    lines += ["", f"{nruns} runs in {result['wall_seconds']:.1f} s, after "
              f"{result['compile_seconds']:.1f} s compiling or loading the "
              f"kernels (`smtrack study environments`).", "",
              "![environments](environments.png)", "",
              "![maps](environments_maps.png)", ""]
    (out / "environments.md").write_text("\n".join(lines))
