"""Study ``constraints``: capture against the pursuer's speed and force
limits.

The paper's guarantees assume an unconstrained pursuer.  Two limits go
between the law and the plant of the Fig. 5 loop (mu = 0.1):

* :func:`~smtrack_blocks.speed_limit`, ``||v|| <= v_max``.  A pursuer
  slower than the target cannot stay with it whenever the target moves at
  its top speed ``gamma_t`` for long; where between that and
  ``v_max = gamma_t`` capture is lost is measured, not derived.
* :func:`~smtrack_blocks.actuator_saturation`, ``|u_i| <= u_max``, against
  the law's gain ``u0`` ((13) at capture, ``s = 0``, distance 0).  Derived:
  the law's force is ``-u0 switch(s_i)`` with ``|switch| <= 1`` (no known
  damping), so for ``u_max >= u0`` the saturation never acts and the
  paper's guarantees hold unchanged.  Below that the boundary is measured.
  Holding ``s_new = v + alpha grad J + z`` at zero takes a force of about
  ``M |z'|`` beyond the disturbance and the target's acceleration, and the
  filter's output moves fast (``|z'| <= 2 beta / mu = 40``, the bound
  (15) that dominates u0): so the boundary sits at a sizeable fraction of
  u0, not at the few units of force the target's motion itself needs.

Both against the same seeded random smooth targets whose speed bound is
``gamma_t`` (``sinusoidal_target`` with random modes, scaled as
:func:`~smtrack_blocks.random_target` scales them), one batch per limit over
ratio x targets on the default engine.  A run *captures* when the distance
stays within ``delta`` over the last ``window`` seconds (steady-state
maximum distance <= delta).

Written to ``out``: ``constraints.json`` (one row per limit and ratio:
capture rate and steady-state distances, with the settings and the wall
time), ``constraints.png`` and ``constraints.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..framework.checks import check_integer, check_seed

__all__ = ["constraints", "RATIOS", "FORCE_RATIOS", "capture_gain",
           "QUICK"]

# ``smtrack study constraints --quick``: a first look in seconds
QUICK = {"ratios": (0.5, 1.0, 2.0), "force_ratios": (0.1, 1.0),
         "targets": 4, "horizon": 30.0, "window": 10.0}

RATIOS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0)
FORCE_RATIOS = (0.01, 0.03, 0.1, 0.15, 0.2, 0.3, 1.0)


def capture_gain(gamma_t: float, mu: float = 0.1, alpha: float = 0.01,
                 beta: float = 2.0, mass_min: float = 0.5,
                 mass_max: float = 1.5, fbar: float = 1.0,
                 eps: float = 1.0) -> float:
    """u0 of law (14) with J-bar by (13) at capture (``s = 0``, distance 0).

    The loop's u0 moves with ``||s||`` and the distance only through
    ``alpha`` terms (0.01 here): it is this value to 4 digits once the
    pursuer has caught up.
    """
    from ..blocks.gains import jbar_distance, jbar_s, switching_gain

    return switching_gain(mass_min, mass_max, fbar,
                          jbar_distance(alpha, beta, gamma_t, 0.0, 0.0),
                          jbar_s(beta, mu), eps)


def _target_draws(targets: int, seed: int, n: int, modes: int,
                  gamma_t: float) -> list[dict]:
    """Seeded random target modes with speed bound ``gamma_t``."""
    from ..blocks.targets import speed_bound

    check_seed("seed", seed)
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(targets):
        b = rng.uniform(0.1, 1.0, (n, modes)) * rng.choice([-1, 1], (n, modes))
        b *= gamma_t / speed_bound(np.zeros(n), b)
        draws.append({"target_amplitude": b,
                      "target_frequency": rng.uniform(0.05, 1.0, (n, modes)),
                      "target_phase": rng.uniform(0.0, 2 * np.pi, (n, modes))})
    return draws


def _check_ratios(name: str, values, meaning: str) -> list[float]:
    values = [float(r) for r in values]
    if any(not (np.isfinite(r) and r > 0) for r in values):
        raise ValueError(f"parameter {name!r} = {values!r} must be numbers "
                         f"> 0 ({meaning})")
    return values


def _capture(group, delta: float) -> dict:
    """Capture figures of the runs of one ratio."""
    ss_max = group["steady_state_max_distance"].to_numpy()
    return {"runs": int(len(group)),
            "capture_rate": float(np.mean(ss_max <= delta)),
            "steady_state_max_distance_median": float(np.median(ss_max)),
            "steady_state_mean_distance_median": float(np.median(
                group["steady_state_mean_distance"])),
            "within_tolerance_rate": float(group["within_tolerance"].mean())}


def _plot(path, summary, targets, gamma_t, delta) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for constraint, key, axis, line in (
            ("speed", "v_max_over_gamma_t", "v_max / gamma_t", 1.0),
            ("force", "u_max_over_u0", "u_max / u0", 1.0)):
        rows = [row for row in summary if row["constraint"] == constraint]
        if not rows:
            continue
        ax = axes[0 if constraint == "speed" else 1]
        x = [row[key] for row in rows]
        ax.semilogx(x, [row["capture_rate"] for row in rows], "o-",
                    label="capture rate")
        ax.semilogx(x, [min(row["steady_state_max_distance_median"], 1.0)
                        for row in rows], "s--",
                    label="steady-state max distance (median, cut at 1)")
        ax.axhline(delta, color="grey", lw=0.8)
        ax.axvline(line, color="grey", lw=0.8)
        ax.set_xlabel(axis); ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7)
    axes[0].set_title("speed limit", fontsize=9)
    axes[1].set_title("actuator saturation", fontsize=9)
    fig.suptitle(f"constrained pursuer, {targets} random targets "
                 f"(speed bound {gamma_t:g})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def constraints(out="smtrack-studies", *, ratios=RATIOS,
                force_ratios=FORCE_RATIOS, targets: int = 16,
                seed: int = 0, horizon: float = 60.0, window: float = 20.0,
                delta: float = 0.1, gamma_t: float = 2.0, modes: int = 3,
                progress: bool = False) -> dict:
    """Capture rate and steady-state distance against the limits.

    Parameters
    ----------
    out : path-like
        Folder for ``constraints.json``, ``.png`` and ``.md`` (created).
    ratios : sequence of float
        The values of ``v_max / gamma_t`` (each > 0; empty: no speed
        limit runs).
    force_ratios : sequence of float
        The values of ``u_max / u0`` (each > 0; empty: no saturation runs),
        u0 from :func:`capture_gain`.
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
    import smtrack_blocks as sb

    ratios = _check_ratios("ratios", ratios, "v_max / gamma_t")
    force_ratios = _check_ratios("force_ratios", force_ratios, "u_max / u0")
    if not ratios and not force_ratios:
        raise ValueError("parameters 'ratios' and 'force_ratios' are both "
                         "empty: give at least one ratio")
    targets = check_integer("targets", targets, 1)
    if not window < horizon:
        raise ValueError(f"parameter 'window' = {window!r} must be shorter "
                         f"than 'horizon' = {horizon!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n = 2
    draws = _target_draws(targets, seed, n, modes, gamma_t)
    target = sb.sinusoidal_target(n, 0.0, **{
        k.replace("target_", ""): v for k, v in draws[0].items()})
    u0 = capture_gain(gamma_t)
    limits = (("speed", "v_max", "v_max_over_gamma_t", ratios, gamma_t),
              ("force", "u_max", "u_max_over_u0", force_ratios, u0))
    start = time.perf_counter()
    summary, runs = [], 0
    for constraint, param, key, values, scale in limits:
        if not values:
            continue
        loop = sb.dynamic_loop(mu=0.1, gamma_t=gamma_t, target=target,
                               **{param: scale})
        x0 = sb.initial_state(loop, xt=[1.0, 1.0])
        rows = [{param: r * scale, **draw} for r in values for draw in draws]
        table = sb.simulate_batch(loop, rows, x0, horizon=horizon,
                                  window=window, delta=delta,
                                  progress=progress)
        table["ratio"] = np.repeat(values, targets)
        runs += len(table)
        summary += [{"constraint": constraint, key: float(r),
                     param: float(r * scale), **_capture(group, delta)}
                    for r, group in table.groupby("ratio", sort=True)]
    wall = time.perf_counter() - start
    result = {"study": "constraints", "rows": summary, "u0": u0,
              "settings": {"loop": "dynamic_loop(mu=0.1) with speed_limit "
                                   "or actuator_saturation",
                           "gamma_t": gamma_t, "targets": targets,
                           "seed": seed, "modes": modes, "horizon": horizon,
                           "window": window, "delta": delta,
                           "engine": "default (simulate_batch)"},
              "runs": runs, "wall_seconds": wall}
    (out / "constraints.json").write_text(json.dumps(result, indent=2))
    _plot(out / "constraints.png", summary, targets, gamma_t, delta)
    lines = ["# Study: capture against the speed and force limits", "",
             f"Fig. 5 loop with `speed_limit` or `actuator_saturation`, "
             f"{targets} seeded random targets with speed bound "
             f"{gamma_t:g}, {horizon:g} s runs; captured = distance <= "
             f"{delta:g} over the last {window:g} s.  u0 = {u0:.2f} (law "
             f"(14), (13) at capture): for u_max >= u0 the saturation "
             f"never acts (derived).", "",
             "| limit | ratio | capture rate | steady-state max distance "
             "(median) | mean (median) |", "|---|---|---|---|---|"]
    for row in summary:
        ratio = row.get("v_max_over_gamma_t", row.get("u_max_over_u0"))
        name = ("v_max / gamma_t" if row["constraint"] == "speed"
                else "u_max / u0")
        lines.append(f"| {name} | {ratio:g} | {row['capture_rate']:.2f} | "
                     f"{row['steady_state_max_distance_median']:.4g} | "
                     f"{row['steady_state_mean_distance_median']:.4g} |")
    lines += ["", f"{runs} runs in {wall:.1f} s "
              f"(`smtrack study constraints`).", "",
              "![constraints](constraints.png)", ""]
    (out / "constraints.md").write_text("\n".join(lines))
    return result
