"""Step-response specs as test assertions, decided with the numerical error.

:func:`assert_step_response` checks the figures of
:func:`smtrack_blocks.step_info` against specs written as keywords named
after them.  A spec passes only if it holds with the figure's error
estimate and grid resolution taken against it, fails only if it fails
with them taken for it, and is *inconclusive* in between: the run cannot
tell, and the message says which setting would.
"""

from __future__ import annotations

import math
import numbers
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..simulation.step_responses import TIME_FIGURES, step_info

__all__ = ["assert_step_response", "SPEC_FIGURES", "Verdict"]

# spec keyword -> python-control's step_info figure
SPEC_FIGURES = {
    "rise_time": "RiseTime", "settling_time": "SettlingTime",
    "settling_min": "SettlingMin", "settling_max": "SettlingMax",
    "overshoot": "Overshoot", "undershoot": "Undershoot", "peak": "Peak",
    "peak_time": "PeakTime", "steady_state_value": "SteadyStateValue",
    "final_value": "SteadyStateValue",
}
_UNITS = {**dict.fromkeys(TIME_FIGURES, " s"), "Overshoot": " %",
          "Undershoot": " %"}


@dataclass(frozen=True)
class Verdict:
    """One spec's outcome.

    Attributes
    ----------
    spec : str
        The keyword (``'overshoot'``).
    bound : str
        The spec as written (``'<= 10'``, ``'1 ± 0.01'``).
    value, error, resolution : float
        The figure, its numerical error estimate and its grid resolution.
    outcome : {'pass', 'fail', 'inconclusive'}
    why : str
        For an inconclusive spec: the margin, what blurs it and the
        setting that would decide it.
    """

    spec: str
    bound: str
    value: float
    error: float
    resolution: float
    outcome: str
    why: str = ""


def _check_spec(name: str, spec):
    """``(kind, a, b)``: ``('max', bound, None)`` or ``('target', value,
    tolerance)``; TypeError for an unknown spec, ValueError for a bad
    one."""
    if name not in SPEC_FIGURES:
        raise TypeError(f"assert_step_response() got an unknown spec "
                        f"{name!r}; the specs are {sorted(SPEC_FIGURES)}")
    if isinstance(spec, numbers.Real) and not isinstance(spec, bool):
        if not math.isfinite(spec):
            raise ValueError(f"spec {name!r} = {spec!r} must be a finite "
                             f"upper bound")
        return "max", float(spec), None
    if isinstance(spec, (tuple, list)) and len(spec) == 2 and all(
            isinstance(v, numbers.Real) and not isinstance(v, bool)
            and math.isfinite(v) for v in spec) and spec[1] >= 0:
        return "target", float(spec[0]), float(spec[1])
    raise ValueError(f"spec {name!r} = {spec!r} must be a number (an upper "
                     f"bound) or (target, tolerance) with tolerance >= 0")


def _decide(name, kind, a, b, value, error, resolution, settings) -> Verdict:
    bound = f"<= {a:g}" if kind == "max" else f"{a:g} ± {b:g}"
    blur = error + resolution
    # the margin: how far inside the spec the value is (negative: outside)
    margin = a - value if kind == "max" else b - abs(value - a)
    if not math.isfinite(value):
        return Verdict(name, bound, value, error, resolution, "fail",
                       "the figure has no value on this run")
    if not math.isfinite(error):
        return Verdict(name, bound, value, error, resolution, "inconclusive",
                       "no error estimate: run with error_estimate=True")
    if margin - blur >= 0.0:
        return Verdict(name, bound, value, error, resolution, "pass")
    if margin + blur < 0.0:
        return Verdict(name, bound, value, error, resolution, "fail")
    grid = resolution >= error
    return Verdict(name, bound, value, error, resolution, "inconclusive",
                   f"margin {abs(margin):.3g} is within the "
                   f"{'grid resolution' if grid else 'error'} {blur:.3g}; "
                   f"decide it with {_finer(settings, grid)}")


def _finer(settings: dict, grid: bool) -> str:
    """The setting that would shrink what blurs a spec."""
    dt = settings.get("dt")
    if settings.get("exact"):
        # an exact response is as fine as its time points
        return (f"T=np.linspace({settings['t0']:g}, {settings['t1']:g}, "
                f"{10 * (settings['points'] - 1) + 1})")
    if grid or settings.get("fixed"):
        return f"dt={dt / 10:g}" if dt else "a finer time grid"
    rtol, atol = settings.get("rtol"), settings.get("atol")
    if not (rtol and atol):
        return "tighter tolerances"
    return f"rtol={rtol / 100:g}, atol={atol / 100:g}"


def _settings(figures) -> dict:
    from ..framework.numerics import is_fixed

    solver = getattr(figures.response, "solver", {}) or {}
    time = np.asarray(figures.response.time, dtype=float)
    method = str(solver.get("method", ""))
    return {"dt": float(np.max(np.diff(time))) if time.size > 1 else None,
            "rtol": solver.get("rtol"), "atol": solver.get("atol"),
            "fixed": is_fixed(method),
            "exact": bool(solver.get("exact")), "points": time.size,
            "t0": float(time[0]), "t1": float(time[-1])}


def _table(title: str, verdicts) -> str:
    rows = [("spec", "bound", "value ± error", "verdict")]
    for v in verdicts:
        unit = _UNITS.get(SPEC_FIGURES[v.spec], "")
        spread = v.error + v.resolution
        rows.append((v.spec, v.bound + unit, f"{v.value:.6g} ± {spread:.2g}"
                     f"{unit}", v.outcome + (f": {v.why}" if v.why else "")))
    widths = [max(len(r[k]) for r in rows) for k in range(3)]
    lines = [title]
    for r in rows:
        lines.append("  " + "  ".join(c.ljust(w) for c, w in
                                      zip(r[:3], widths)) + "  " + r[3])
    return "\n".join(lines)


_COLOURS = {"pass": "tab:green", "fail": "tab:red",
            "inconclusive": "tab:orange"}


def _bound_line(ax, verdict, kind, a, final):
    """A spec's bound on the response's axes: a vertical line for a time,
    a horizontal one for a level (overshoot and undershoot as levels)."""
    figure = SPEC_FIGURES[verdict.spec]
    label = f"{verdict.spec} {verdict.bound}: {verdict.outcome}"
    style = dict(color=_COLOURS[verdict.outcome], ls="--", lw=1.0,
                 label=label)
    if kind == "target":
        return                      # a target is drawn as its value's line
    if figure in TIME_FIGURES:
        ax.axvline(a, **style)
    elif figure == "Overshoot" and math.isfinite(final):
        ax.axhline(final * (1.0 + a / 100.0), **style)
    elif figure == "Undershoot" and math.isfinite(final):
        ax.axhline(-final * a / 100.0, **style)
    else:
        ax.axhline(a, **style)


def _plot(figures, verdicts, checked, path: Path, threshold: float) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    response = figures.response
    time = np.asarray(response.time, dtype=float)
    y = np.asarray(response.outputs).reshape(-1, time.size)[figures.output]
    final = figures["SteadyStateValue"]
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    ax.plot(time, y, color="tab:blue", label="response")
    if math.isfinite(final):
        band = threshold * abs(final)
        ax.axhspan(final - band, final + band, color="0.88",
                   label=f"settling band ±{threshold:.0%}")
    for verdict in verdicts:
        _bound_line(ax, verdict, *checked[verdict.spec][:2], final)
    ax.set_xlabel("time [s]")
    ax.set_title(f"step response of {response.sysname or 'the system'}")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def assert_step_response(sys, timepts=None, *, input=None, output=None,
                         params=None, save_to=None, T=None,
                         SettlingTimeThreshold: float = 0.02,
                         RiseTimeLimits=(0.1, 0.9), engine: str = "auto",
                         simulate_options=None, **specs) -> list[Verdict]:
    """Assert step-response specs of a diagram, decided with their error.

    Parameters
    ----------
    sys : control.InputOutputSystem
        Any diagram (see :func:`smtrack_blocks.step_info`).
    timepts : float or array_like, optional
        Horizon or time points (required for a nonlinear system); alias
        ``T``.
    input, output : int or str, optional
        The input stepped and the output read; required when the system
        has several.
    params : dict, optional
        Parameter overrides.
    save_to : str or pathlib.Path, optional
        Folder for the PNG of a failing response (the pytest fixture
        passes the test's ``tmp_path``); default a new temporary folder.
    SettlingTimeThreshold, RiseTimeLimits
        As in :func:`control.step_info`.
    engine : {'auto', 'compiled', 'python-control'}
        See :func:`smtrack_blocks.simulate`.
    simulate_options : dict, optional
        ``method``, ``dt``, ``rtol``, ``atol``, ``max_step`` of
        :func:`smtrack_blocks.simulate`.
    **specs
        The specs, each named after a figure of ``step_info`` in snake
        case and in its units: ``rise_time``, ``settling_time``,
        ``settling_min``, ``settling_max``, ``overshoot`` and
        ``undershoot`` (percent), ``peak``, ``peak_time``,
        ``steady_state_value`` (or ``final_value``).  A number is an upper
        bound (``overshoot=10``); ``(target, tolerance)`` a target
        (``final_value=(1.0, 0.01)``).

    Returns
    -------
    list of Verdict
        One per spec, all passed.

    Raises
    ------
    AssertionError
        If a spec fails, or cannot be decided with the figure's error
        (inconclusive).  The message is a table (spec, bound, value ±
        error, verdict) and names the PNG of the response.
    TypeError, ValueError
        For an unknown spec or one that is neither a number nor
        ``(target, tolerance)``, before anything runs.

    Examples
    --------
    >>> import control as ct
    >>> from smtrack_blocks.testing import assert_step_response
    >>> loop = ct.feedback(ct.tf([4.0], [1.0, 2.0, 0.0]))
    >>> verdicts = assert_step_response(loop, overshoot=20,
    ...                                 final_value=(1.0, 1e-3))
    >>> [v.outcome for v in verdicts]
    ['pass', 'pass']
    """
    if not specs:
        raise TypeError("assert_step_response() needs at least one spec, "
                        f"one of {sorted(SPEC_FIGURES)}")
    checked = {name: _check_spec(name, spec) for name, spec in specs.items()}
    for name, given in (("input", input), ("output", output)):
        count = getattr(sys, f"n{name}s", 1)
        if given is None and count > 1:
            raise ValueError(f"parameter {name!r} is required: "
                             f"{getattr(sys, 'name', 'the system')!r} has "
                             f"{count} {name}s")
    figures = step_info(sys, timepts, T=T, input=input, output=output,
                        params=params,
                        SettlingTimeThreshold=SettlingTimeThreshold,
                        RiseTimeLimits=RiseTimeLimits, engine=engine,
                        **(simulate_options or {}))
    settings = _settings(figures)
    verdicts = [_decide(name, *checked[name],
                        figures[SPEC_FIGURES[name]],
                        figures.error[SPEC_FIGURES[name]],
                        figures.resolution[SPEC_FIGURES[name]], settings)
                for name in specs]
    if all(v.outcome == "pass" for v in verdicts):
        return verdicts
    folder = Path(save_to) if save_to is not None else \
        Path(tempfile.mkdtemp(prefix="smtrack_step_"))
    folder.mkdir(parents=True, exist_ok=True)
    name = getattr(sys, "name", None) or "system"
    stem = re.sub(r"[^\w.-]+", "_", name).strip("_") or "system"
    png = _plot(figures, verdicts, checked,
                folder / f"step_response_{stem}.png", SettlingTimeThreshold)
    failed = sum(v.outcome == "fail" for v in verdicts)
    undecided = sum(v.outcome == "inconclusive" for v in verdicts)
    title = (f"step-response specs of {name!r}: {failed} failed, "
             f"{undecided} inconclusive")
    raise AssertionError(_table(title, verdicts) + f"\nresponse: {png}")
