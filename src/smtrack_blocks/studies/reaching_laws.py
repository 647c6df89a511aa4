"""Study ``reaching-laws``: chattering-free laws on the paper's dynamic loop.

The Fig. 5 loop (mu = 0.1, the filter's relay ``sign(grad J)``, 60 s, the
last 20 s as steady state) with four laws on ``s_new``: the paper's (14)
with ``sign``, with ``tanh(eta s)`` (several eta) and with the saturation
``sat(s / phi)`` (several phi), and the super-twisting law
(:func:`~smtrack_blocks.super_twisting`) with gains from the bounds
(:func:`~smtrack_blocks.blocks.super_twisting.super_twisting_gains`,
``mass_max`` = 1.5) for a few assumed rate bounds L.  Figures per row:
steady-state maximum distance, sign switches per second (of ``s``, the
relays' argument, and of ``u``), RMS of ``s`` and the control energy.

How each family is integrated, and why (measured here):

* The laws (14) run on the default engine (adaptive RK45 with located
  switches): 1-3 s per diagram.
* The super-twisting rows run on the compiled engine with fixed-step RK4,
  its step chosen by halving (from 1 ms until twice the gap of every
  row's steady-state maximum distance, RMS of s and control energy to the
  half step is within 2 %; the levels are in the JSON and the md).  The
  adaptive method does take the super-twisting law (its sign, on ``w'``,
  has relative degree two), but on this loop the filter's relay makes
  ``s'`` jump, and law and relay settle on a ~5 Hz limit cycle whose
  crossings of ``s`` it locates one by one, ~1,500 per second: 41 s for
  one 60 s run with its companion (L = 200, on this machine's two shared
  cores), 160 s for six gain pairs.  RK4 needs no location (``u`` is
  continuous; the sign enters ``w'`` only).  At the accepted step
  (3.125e-5 s) the L = 200 row agrees with that adaptive run to 0.04 %
  (steady-state maximum distance), 0.02 % (RMS of s) and 0.001 % (control
  energy).  The switch rate of ``s`` under a fixed step has no converged
  value where ``s`` slides (it grows with every halving), so it is left
  out of the halving's rule.

Written to ``out``: ``reaching_laws.json`` (one row per configuration, the
step halving of the super-twisting rows, the settings and the wall time),
``reaching_laws.png`` and ``reaching_laws.md``.
"""

from __future__ import annotations

import functools
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np

__all__ = ["reaching_laws", "ETAS", "PHIS", "LIPSCHITZ", "STEP_FIGURES",
           "QUICK"]

# ``smtrack study reaching-laws --quick``: a first look in seconds
QUICK = {"etas": (10.0,), "phis": (0.1,), "lipschitz": (200.0,),
         "horizon": 30.0, "window": 10.0}

ETAS = (1.0, 10.0, 100.0)
PHIS = (1.0, 0.1, 0.01)
LIPSCHITZ = (40.0, 200.0, 800.0)
# the figures whose step-halving gap decides the super-twisting step
STEP_FIGURES = ("steady_state_max_distance", "s_rms", "control_energy")
FIGURES = ("steady_state_max_distance", "steady_state_mean_distance",
           "switch_rate", "u_switch_rate", "s_rms", "control_energy")
OUTPUT_DT = 1e-3


def _positive_numbers(name: str, values) -> list[float]:
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError):
        raise TypeError(f"parameter {name!r} = {values!r} must be a sequence "
                        f"of numbers") from None
    if not all(math.isfinite(v) and v > 0 for v in out):
        raise ValueError(f"parameter {name!r} = {out!r} must hold numbers "
                         f"> 0")
    return out


def _check(etas, phis, lipschitz, horizon, window, dt_start, dt_min,
           step_rtol):
    etas = _positive_numbers("etas", etas)
    phis = _positive_numbers("phis", phis)
    lipschitz = _positive_numbers("lipschitz", lipschitz)
    for name, value in (("horizon", horizon), ("window", window),
                        ("dt_start", dt_start), ("dt_min", dt_min),
                        ("step_rtol", step_rtol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not (math.isfinite(value) and value > 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be a "
                             f"finite number > 0")
    if not window < horizon:
        raise ValueError(f"parameter 'window' = {window!r} must be shorter "
                         f"than 'horizon' = {horizon!r}")
    if not dt_min <= dt_start <= OUTPUT_DT:
        raise ValueError(f"parameters 'dt_min' = {dt_min!r} and 'dt_start' "
                         f"= {dt_start!r} must satisfy dt_min <= dt_start "
                         f"<= {OUTPUT_DT} (the output spacing)")
    if not (OUTPUT_DT / dt_start).is_integer() \
            or not math.isclose(horizon / OUTPUT_DT,
                                round(horizon / OUTPUT_DT)):
        raise ValueError(f"parameters 'dt_start' = {dt_start!r} and "
                         f"'horizon' = {horizon!r} must divide into the "
                         f"{OUTPUT_DT} s output grid")
    return etas, phis, lipschitz


def _first_order_rows(sb, options, initial, etas, phis, grid, window,
                      progress):
    """The law (14) with sign, tanh and saturation, default engine."""
    rows = []
    for switch, runs in (("sign", [{}]),
                         ("tanh", [{"eta": e} for e in etas]),
                         ("saturation", [{"phi": p} for p in phis])):
        loop = sb.dynamic_loop(**{**options, "switch": switch})
        x0 = sb.initial_state(loop, **initial)
        table = sb.simulate_batch(loop, runs, x0, timepts=grid,
                                  window=window, progress=progress)
        for run, record in zip(runs, table.to_dict("records")):
            # u = -u0 switch(s) with u0 > 0 and no known damping: u changes
            # sign exactly where s does
            record["u_switch_rate"] = record["switch_rate"]
            record["u_switch_rate_error"] = record["switch_rate_error"]
            label = {"sign": "sign", "tanh": f"tanh eta={run.get('eta')}",
                     "saturation": f"sat phi={run.get('phi')}"}[switch]
            rows.append(_row("smc", switch, label, record, {
                "eta": run.get("eta"), "phi": run.get("phi")},
                "default (adaptive RK45, located switches)"))
    return rows


def _sta_run(sb, loop, runs, x0, grid, window, dt, progress=False):
    """One RK4 batch; adds the sign switches of u counted on the grid."""
    from ..metrics import sign_switch_rate

    table, paths = sb.simulate_batch(loop, runs, x0, timepts=grid,
                                     window=window, method="rk4", dt=dt,
                                     error_estimate=False,
                                     return_trajectories=True,
                                     progress=progress)
    u_rows = [i for i, label in enumerate(loop.output_labels)
              if label.startswith("u[")]
    records = table.to_dict("records")
    for r, record in enumerate(records):
        record["u_switch_rate"] = sign_switch_rate(
            paths.time, paths.outputs[r][u_rows], window)
    return records


def _gap(a: float, b: float) -> float:
    return abs(a - b) if np.isfinite(a) and np.isfinite(b) else np.inf


def _halve(sb, loop, runs, x0, grid, window, dt_start, dt_min, rtol,
          progress):
    """Halve the RK4 step until every row's STEP_FIGURES agree with the
    half step's to ``rtol`` (the gap doubled, as metrics does for a fixed
    step).  Returns (records at the accepted step with ``_error`` from the
    gap, the accepted step, the halving log, converged)."""
    dt = dt_start
    coarse = _sta_run(sb, loop, runs, x0, grid, window, dt, progress)
    log = [{"dt": dt, "figures": [{k: rec[k] for k in FIGURES}
                                  for rec in coarse]}]
    while True:
        fine = _sta_run(sb, loop, runs, x0, grid, window, dt / 2.0,
                        progress)
        log.append({"dt": dt / 2.0, "figures": [
            {k: rec[k] for k in FIGURES} for rec in fine]})
        worst = max(2.0 * _gap(c[k], f[k]) / max(abs(c[k]), 1e-300)
                    for c, f in zip(coarse, fine) for k in STEP_FIGURES)
        log[-2]["worst_relative_error"] = worst
        if worst <= rtol or dt / 2.0 < dt_min:
            for c, f in zip(coarse, fine):
                for k in FIGURES:
                    c[f"{k}_error"] = 2.0 * _gap(c[k], f[k])
            return coarse, dt, log, worst <= rtol
        coarse, dt = fine, dt / 2.0


def _sta_rows(sb, options, initial, lipschitz, grid, window, dt_start,
              dt_min, rtol, progress):
    from ..blocks.super_twisting import super_twisting_gains

    loop = sb.dynamic_loop(**{**options, "law": "super_twisting"})
    x0 = sb.initial_state(loop, **initial)
    runs = [{"lipschitz": L} for L in lipschitz]
    records, dt, log, converged = _halve(sb, loop, runs, x0, grid, window,
                                         dt_start, dt_min, rtol, progress)
    rows = []
    for L, record in zip(lipschitz, records):
        k1, k2 = super_twisting_gains(L, options["mass_max"])
        rows.append(_row("super_twisting", None, f"STA L={L:g}", record, {
            "lipschitz": L, "k1": k1, "k2": k2},
            f"fixed-step RK4, dt = {dt:g} s (step halving)"))
    halving = {"accepted_dt": dt, "converged": converged,
               "rtol": rtol, "figures": list(STEP_FIGURES), "levels": log}
    return rows, halving


def _row(law, switch, label, record, tuning, integration) -> dict:
    row = {"law": law, "switch": switch, "label": label,
           "eta": None, "phi": None, "lipschitz": None, "k1": None,
           "k2": None}
    row.update(tuning)
    for k in FIGURES:
        row[k] = _plain(record.get(k))
        row[f"{k}_error"] = _plain(record.get(f"{k}_error"))
    row["integration"] = integration
    return row


def _plain(value):
    """JSON-safe float (inf/nan as strings, json has neither)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else repr(value)


def _number(value) -> float:
    """A figure back from :func:`_plain` ('inf' and 'nan' included)."""
    return float(value)


def _figure(rows, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = [("tanh", "eta", "tanh(eta s), by eta"),
                ("saturation", "phi", "sat(s/phi), by 1/phi"),
                ("super_twisting", "lipschitz", "super-twisting, by L")]
    panels = [("steady_state_max_distance", "steady-state max distance"),
              ("u_switch_rate", "sign switches of u per second"),
              ("s_rms", "RMS of s (last window)"),
              ("control_energy", "control energy")]
    sign = next(r for r in rows if r["switch"] == "sign")
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.9))
    for ax, (key, title) in zip(axes, panels):
        for family, knob, label in families:
            group = [r for r in rows if (r["switch"] or r["law"]) == family]
            x = [(1.0 / r[knob]) if knob == "phi" else r[knob]
                 for r in group]
            ax.loglog(x, [_number(r[key]) for r in group], "o-",
                      label=label)
        value = _number(sign[key])
        if np.isfinite(value) and value > 0:
            ax.axhline(value, color="k", lw=0.8, ls="--", label="sign")
        elif not np.isfinite(value):
            ax.text(0.02, 0.95, "sign: infinite (s slides)",
                    transform=ax.transAxes, fontsize=8, va="top")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("tuning parameter (eta, 1/phi, L)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Fig. 5 loop (mu = 0.1): the law (14) with sign, tanh and "
                 "saturation, and the super-twisting law")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(value) -> str:
    value = _number(value) if value is not None else float("nan")
    if math.isinf(value):
        return "inf"
    return f"{value:.4g}"


def _markdown(rows, halving, settings, wall) -> str:
    lines = [
        "# Study: chattering-free reaching laws", "",
        f"Fig. 5 loop (mu = 0.1, the filter's relay sign(grad J)), "
        f"{settings['horizon']:g} s, figures over the last "
        f"{settings['window']:g} s; the law (14) with u0 from (13), and the "
        f"super-twisting law with gains from the bounds (k1 = 1.5 M^ "
        f"sqrt(L), k2 = 1.1 M^ L (3 + 2/1.5^2), M^ = "
        f"{settings['mass_max']:g}).", "",
        "| law | k1 | k2 | steady-state max distance | switches of s /s | "
        "switches of u /s | RMS of s | control energy |",
        "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['label']} | {_fmt(r['k1']) if r['k1'] else ''} | "
            f"{_fmt(r['k2']) if r['k2'] else ''} | "
            f"{_fmt(r['steady_state_max_distance'])} | "
            f"{_fmt(r['switch_rate'])}{' (a)' if r['k1'] else ''} | "
            f"{_fmt(r['u_switch_rate'])} | "
            f"{_fmt(r['s_rms'])} | {_fmt(r['control_energy'])} |")
    steps = ", ".join(f"{level['dt']:g} s" for level in halving["levels"])
    lines += [
        "", "Integration: the law (14) on the default engine (adaptive "
        "RK45, switches located; inf = s slides, an ideal relay switches "
        "infinitely often, and its ripple is in the RMS and energy).  The "
        "super-twisting rows on fixed-step RK4 at "
        f"{halving['accepted_dt']:g} s, chosen by step halving ({steps}) "
        f"until steady-state max distance, RMS of s and control energy "
        f"moved by less than {halving['rtol']:.0%} (twice the gap) "
        f"{'(reached)' if halving['converged'] else '(NOT reached)'}: the "
        "adaptive method takes this law but locates each of its ~1,500 "
        "crossings per second here (with the default settings, measured: "
        "41 s for one run and its companion at L = 200, which agreed with "
        "RK4 at 3.125e-5 s to 0.04 %).  "
        "(a) Their switch rate of s has no converged value on a fixed step "
        "where s slides (it grows with each halving).", "",
        "Sign switches of u: for (14), u = -u0 switch(s) changes sign with "
        "s; the super-twisting u is continuous and is counted on the "
        "1 ms output grid.  The super-twisting gains assume a bounded "
        "rate of the perturbation of s'; in this loop the filter's relay "
        "makes s' jump (by up to 2 beta / mu), which no L bounds: law "
        "and relay settle on a limit cycle instead of sliding, and the "
        "gains from the bounds are a heuristic here.", "",
        "Step halving of the super-twisting rows (worst relative change of "
        "the three figures, doubled, against the half step):", "",
        "| dt (s) | worst relative error |", "|---|---|"]
    lines += [f"| {level['dt']:g} | {level['worst_relative_error']:.3g} |"
              for level in halving["levels"]
              if "worst_relative_error" in level]
    lines += [
        "", f"{len(rows)} configurations in {wall:.1f} s "
        "(`smtrack study reaching-laws`).", "",
        "![reaching laws](reaching_laws.png)", ""]
    return "\n".join(lines)


def reaching_laws(out="smtrack-studies", *, etas=ETAS, phis=PHIS,
                  lipschitz=LIPSCHITZ, horizon: float = 60.0,
                  window: float = 20.0, dt_start: float = 1e-3,
                  dt_min: float = 3e-5, step_rtol: float = 0.02,
                  progress: bool = False) -> dict:
    """The law (14) with sign, tanh and saturation beside the super-twisting
    law, on the Fig. 5 loop.

    Parameters
    ----------
    out : path-like
        Folder for ``reaching_laws.json``, ``.png`` and ``.md`` (created).
    etas : sequence of float
        Slopes of ``tanh(eta s)`` (each > 0).
    phis : sequence of float
        Boundary layers of ``sat(s / phi)`` (each > 0).
    lipschitz : sequence of float
        Assumed rate bounds L of the super-twisting gains (each > 0).
    horizon, window : float
        Run length and steady-state window, seconds (``window <
        horizon``; the horizon a multiple of the 1 ms output grid).
    dt_start, dt_min : float
        First and smallest RK4 step of the super-twisting rows' halving
        (``dt_min <= dt_start <= 1e-3``, ``dt_start`` dividing 1 ms).
    step_rtol : float
        Halving stops once twice the gap of each of ``STEP_FIGURES`` to the
        half step is within ``step_rtol`` of its value.
    progress : bool
        tqdm progress bars of the batches.

    Returns
    -------
    dict
        What ``reaching_laws.json`` holds: ``rows`` (one per
        configuration: law, tuning, the figures and their ``_error``),
        ``step_halving``, ``settings``, ``wall_seconds``.
    """
    import smtrack_blocks as sb

    from ..paper.scenarios import get

    etas, phis, lipschitz = _check(etas, phis, lipschitz, horizon, window,
                                   dt_start, dt_min, step_rtol)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scenario = get("fig5")
    options = dict(scenario.options)
    grid = np.linspace(0.0, horizon, int(round(horizon / OUTPUT_DT)) + 1)
    start = time.perf_counter()
    # the four laws' diagrams, compiled side by side first
    from ..paper.warmup import compile_systems

    compile_systems([functools.partial(sb.dynamic_loop, **{**options, **law})
                     for law in ({"switch": "sign"}, {"switch": "tanh"},
                                 {"switch": "saturation"},
                                 {"law": "super_twisting"})])
    with warnings.catch_warnings():
        # the sliding rows' infinite switch rates and the fixed step's
        # chattering are reported in the table, not as warnings
        warnings.simplefilter("ignore", sb.metrics.ConvergenceWarning)
        rows = _first_order_rows(sb, options, scenario.initial, etas, phis,
                                 grid, window, progress)
        sta, halving = _sta_rows(sb, options, scenario.initial, lipschitz,
                                 grid, window, dt_start, dt_min, step_rtol,
                                 progress)
    rows += sta
    wall = time.perf_counter() - start
    settings = {"loop": "dynamic_loop, scenario fig5 (mu = 0.1)",
                "horizon": horizon, "window": window,
                "output_dt": OUTPUT_DT, "mass_max": options["mass_max"],
                "etas": etas, "phis": phis, "lipschitz": lipschitz,
                "engine": "default (compiled)", "step_rtol": step_rtol}
    result = {"study": "reaching-laws", "rows": rows,
              "step_halving": halving, "settings": settings,
              "wall_seconds": wall}
    (out / "reaching_laws.json").write_text(json.dumps(result, indent=2))
    _figure(rows, out / "reaching_laws.png")
    (out / "reaching_laws.md").write_text(
        _markdown(rows, halving, settings, wall))
    return result
