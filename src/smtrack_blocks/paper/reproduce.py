"""Reproduce the paper's Figures 1-8 and the numbers it quotes.

:func:`reproduce` simulates the scenarios behind the requested figures
(always also ``alpha10``, which the paper quotes in words) with the
engine's converged defaults and, for every figure's error estimate, the
companion run of :func:`~smtrack_blocks.simulation.runs.simulate`; it writes one
PNG per figure, ``metrics.json`` (rewritten after every scenario, so a
failure later keeps what finished) and ``report.md``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from .. import metrics
from . import plotting, scenarios
from .report import write_report
from ..simulation.runs import simulate

__all__ = ["reproduce", "resolve_engine", "DELTA"]

DELTA = 0.1     # radius of the capture ball, as in metrics.summary


def resolve_engine(engine: str) -> str:
    """``'auto'``: the compiled engine when numba is installed."""
    if engine != "auto":
        return engine
    try:
        import numba  # noqa: F401
        from .. import compiled  # noqa: F401
    except ImportError:
        return "python-control"
    return "compiled"


def _check_figures(figures) -> list[int]:
    figures = sorted(set(figures or range(1, 9)))
    bad = [f for f in figures if f not in scenarios.FIGURE_SCENARIO]
    if bad:
        raise ValueError(f"figure(s) {bad} not in the paper; choose from 1-8")
    return figures


def _run(scenario, engine: str, estimate: bool):
    """The response and the metrics.json record of one scenario: the
    figures (as before), their ``errors``, ``resolution``,
    ``within_tolerance`` verdicts and ``notes``, the solver settings, the
    wall time and what the switches did."""
    response = simulate(scenario, engine=engine, error_estimate=estimate)
    figures = metrics.summary(response, window=scenario.window, delta=DELTA,
                              warn=False)
    record = dict(figures)
    record["errors"] = dict(figures.error)
    record["resolution"] = dict(figures.resolution)
    record["within_tolerance"] = figures.within_tolerance
    record["notes"] = dict(figures.note)
    record["rtol"] = figures.rtol
    solver = dict(response.solver)
    record["wall_seconds"] = solver["wall_seconds"] + solver.get(
        "companion", {}).get("wall_seconds", 0.0)
    record["solver"] = solver
    log = getattr(response, "switching", None)
    if log is not None:
        starts = [t for t, _, kind in log.events if kind == "sliding starts"]
        record["switching"] = {
            "events": log.nevents,
            "first_sliding": min(starts) if starts else None,
            "sliding_seconds": log.sliding_time(response.time)}
    return response, record


def _save_figure(number: int, scenario, response, out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    caption = f"Figure {number}: {scenario.title}"
    if number % 2:
        plotting.plot_trajectories(
            response, ax=ax, title=caption,
            obstacles=scenario.options.get("obstacles", ()))
    else:
        plotting.plot_distance(response, ax=ax, title=caption)
    fig.tight_layout()
    path = out / f"fig{number}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def reproduce(figures=None, out="smtrack-figures", engine: str = "auto",
              convergence: bool = True, progress: bool = True) -> dict:
    """Simulate, plot and report the paper's figures.

    Parameters
    ----------
    figures : iterable of int, optional
        Paper figures 1-8 (default all).
    out : str or Path
        Output folder (created).
    engine : {'auto', 'compiled', 'python-control'}
        Simulation engine; 'auto' takes the compiled one when numba is
        installed.
    convergence : bool
        Also run every scenario's companion, which estimates the error of
        each figure (see :func:`smtrack_blocks.metrics.summary`).
    progress : bool
        Show a progress bar.

    Returns
    -------
    dict
        The content of ``metrics.json``.
    """
    figures = _check_figures(figures)
    engine = resolve_engine(engine)
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"parameter 'out' = {str(out)!r}: cannot create the "
                         f"folder ({exc.strerror})") from None
    keys = sorted({scenarios.FIGURE_SCENARIO[f] for f in figures}) + ["alpha10"]
    started = time.perf_counter()
    if engine == "compiled":
        # the distinct diagrams compile side by side, then load here
        from .warmup import warmup
        warmup(keys)
    results: dict = {}
    per_scenario: dict = {}
    from tqdm.auto import tqdm
    for key in tqdm(keys, desc="scenarios", disable=not progress):
        scenario = scenarios.get(key)
        response, figs = _run(scenario, engine, convergence)
        figs["scenario"] = key
        figs["window"] = scenario.window
        figs["capture_delta"] = DELTA
        per_scenario[key] = figs
        for number in figures:
            if scenarios.FIGURE_SCENARIO[number] == key:
                _save_figure(number, scenario, response, out)
                results[f"fig{number}"] = figs
        if key == "alpha10":
            results["alpha10"] = figs
        _write_json(out / "metrics.json", results)
    total = time.perf_counter() - started
    write_report(out / "report.md", per_scenario, engine=engine,
                 total_seconds=total, figures=figures)
    return results


def _write_json(path: Path, data: dict) -> None:
    # JSON has no inf or NaN: an infinite figure (the switch rate of a
    # sliding law) is written "inf", a missing one null.
    def plain(value):
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, (np.floating, float)):
            if np.isnan(value):
                return None
            if np.isinf(value):
                return "inf" if value > 0 else "-inf"
            return float(value)
        if isinstance(value, np.integer):
            return int(value)
        return value
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(plain(data), indent=2))
    tmp.replace(path)
