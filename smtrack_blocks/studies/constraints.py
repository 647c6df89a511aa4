"""Study ``constraints``: capture against the pursuer's speed limit.

The paper's guarantees assume an unconstrained pursuer.  With
:func:`~smtrack_blocks.speed_limit` between the law and the plant
(``||v|| <= v_max``), a pursuer slower than the target cannot stay with it
whenever the target moves at its top speed ``gamma_t``.  Measured here, not
derived: the Fig. 5 loop (mu = 0.1) against seeded random smooth targets
whose speed bound is ``gamma_t`` (``sinusoidal_target`` with random modes,
scaled as :func:`~smtrack_blocks.random_target` scales them), one batch over
``v_max / gamma_t`` x targets on the default engine.  A run *captures* when
the distance stays within ``delta`` over the last ``window`` seconds
(steady-state maximum distance <= delta).

Written to ``out``: ``constraints.json`` (one row per ratio: capture rate
and steady-state distances, with the settings and the wall time),
``constraints.png`` and ``constraints.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

__all__ = ["constraints", "RATIOS"]

RATIOS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0)


def _target_draws(targets: int, seed: int, n: int, modes: int,
                  gamma_t: float) -> list[dict]:
    """Seeded random target modes with speed bound ``gamma_t``."""
    from ..blocks.targets import speed_bound

    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(targets):
        b = rng.uniform(0.1, 1.0, (n, modes)) * rng.choice([-1, 1], (n, modes))
        b *= gamma_t / speed_bound(np.zeros(n), b)
        draws.append({"target_amplitude": b,
                      "target_frequency": rng.uniform(0.05, 1.0, (n, modes)),
                      "target_phase": rng.uniform(0.0, 2 * np.pi, (n, modes))})
    return draws


def constraints(out="smtrack-studies", *, ratios=RATIOS, targets: int = 16,
                seed: int = 0, horizon: float = 60.0, window: float = 20.0,
                delta: float = 0.1, gamma_t: float = 2.0, modes: int = 3,
                progress: bool = False) -> dict:
    """Capture rate and steady-state distance against ``v_max / gamma_t``.

    Parameters
    ----------
    out : path-like
        Folder for ``constraints.json``, ``.png`` and ``.md`` (created).
    ratios : sequence of float
        The values of ``v_max / gamma_t`` (each > 0).
    targets : int
        Random targets per ratio (the same targets for every ratio).
    seed : int
        Seed of the target draws.
    horizon, window, delta : float
        Run length, steady-state window and capture radius (seconds,
        seconds, distance).
    gamma_t : float
        The targets' speed bound (and the law's).
    modes : int
        Sinusoidal modes per axis of each target.
    progress : bool
        tqdm progress bar of the batch.

    Returns
    -------
    dict
        What ``constraints.json`` holds.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import smtrack_blocks as sb

    ratios = [float(r) for r in ratios]
    bad = [r for r in ratios if not (np.isfinite(r) and r > 0)]
    if bad or not ratios:
        raise ValueError(f"parameter 'ratios' = {ratios!r} must be numbers "
                         f"> 0 (v_max / gamma_t)")
    if isinstance(targets, bool) or not isinstance(targets, int) \
            or targets < 1:
        raise ValueError(f"parameter 'targets' = {targets!r} must be an "
                         f"integer >= 1")
    if not window < horizon:
        raise ValueError(f"parameter 'window' = {window!r} must be shorter "
                         f"than 'horizon' = {horizon!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n = 2
    draws = _target_draws(targets, seed, n, modes, gamma_t)
    target = sb.sinusoidal_target(n, 0.0, **{
        k.replace("target_", ""): v for k, v in draws[0].items()})
    loop = sb.dynamic_loop(mu=0.1, gamma_t=gamma_t, target=target,
                           v_max=gamma_t)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    rows = [{"v_max": r * gamma_t, **draw} for r in ratios for draw in draws]
    start = time.perf_counter()
    table = sb.simulate_batch(loop, rows, x0, horizon=horizon, window=window,
                              delta=delta, progress=progress)
    wall = time.perf_counter() - start
    table["ratio"] = np.repeat(ratios, targets)
    summary = []
    for r, group in table.groupby("ratio", sort=True):
        ss_max = group["steady_state_max_distance"].to_numpy()
        summary.append({
            "v_max_over_gamma_t": float(r), "runs": int(len(group)),
            "capture_rate": float(np.mean(ss_max <= delta)),
            "steady_state_max_distance_median": float(np.median(ss_max)),
            "steady_state_mean_distance_median": float(np.median(
                group["steady_state_mean_distance"])),
            "within_tolerance_rate": float(group["within_tolerance"].mean()),
        })
    result = {"study": "constraints", "rows": summary,
              "settings": {"loop": "dynamic_loop(mu=0.1) with speed_limit",
                           "gamma_t": gamma_t, "targets": targets,
                           "seed": seed, "modes": modes, "horizon": horizon,
                           "window": window, "delta": delta,
                           "engine": "default (simulate_batch)"},
              "wall_seconds": wall}
    (out / "constraints.json").write_text(json.dumps(result, indent=2))
    x = [row["v_max_over_gamma_t"] for row in summary]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    a.plot(x, [row["capture_rate"] for row in summary], "o-")
    a.set_xlabel("v_max / gamma_t"); a.set_ylabel("capture rate")
    a.set_ylim(-0.05, 1.05); a.axvline(1.0, color="grey", lw=0.8)
    b.semilogy(x, [row["steady_state_max_distance_median"]
                   for row in summary], "o-", label="max (median of runs)")
    b.semilogy(x, [row["steady_state_mean_distance_median"]
                   for row in summary], "s--", label="mean (median of runs)")
    b.axhline(delta, color="grey", lw=0.8, label="delta")
    b.set_xlabel("v_max / gamma_t"); b.set_ylabel("steady-state distance")
    b.legend(fontsize=8)
    fig.suptitle(f"speed-limited pursuer, {targets} random targets "
                 f"(speed bound {gamma_t:g})")
    fig.tight_layout()
    fig.savefig(out / "constraints.png", dpi=110)
    plt.close(fig)
    lines = ["# Study: capture against the speed limit", "",
             f"Fig. 5 loop with `speed_limit`, {targets} seeded random "
             f"targets with speed bound {gamma_t:g}, {horizon:g} s runs; "
             f"captured = distance <= {delta:g} over the last {window:g} s.",
             "", "| v_max / gamma_t | capture rate | steady-state max "
             "distance (median) | mean (median) |", "|---|---|---|---|"]
    for row in summary:
        lines.append(f"| {row['v_max_over_gamma_t']:g} | "
                     f"{row['capture_rate']:.2f} | "
                     f"{row['steady_state_max_distance_median']:.4g} | "
                     f"{row['steady_state_mean_distance_median']:.4g} |")
    lines += ["", f"{len(table)} runs in {wall:.1f} s "
              f"(`smtrack study constraints`).", "",
              "![constraints](constraints.png)", ""]
    (out / "constraints.md").write_text("\n".join(lines))
    return result
