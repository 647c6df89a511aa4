"""Figures of merit of a pursuit run.

Results of discontinuous systems are compared by bounds, RMS and
steady-state figures, never point by point.  Every function takes plain
arrays; :func:`summary` reads them from a :class:`control.TimeResponseData`
of a loop (outputs ``distance``, ``s[i]``, ``u[i]``).

A response of the compiled engine's adaptive methods carries a
:class:`~smtrack_blocks.framework.switchlog.SwitchLog` (``response.switching``).
While a switch slides, an ideal relay chatters infinitely fast: the
recorded outputs are the equivalent (Filippov) ones, so :func:`summary`
adds the relay's mean-square ripple to the squared figures (``s_rms``,
``control_energy``: what a chattering run tends to as its step goes to
zero), and the switch rate of an ``s`` that slides is infinite.

Every figure carries its error.  A response of
:func:`~smtrack_blocks.simulation.runs.simulate` with ``error_estimate=True`` has
a companion run at a looser tolerance (half the step for a fixed-step
method), and :func:`summary` returns :class:`Figures`: the values, as a
plain dict, plus an error estimate per figure (the gap to the companion's
figure; doubled for a fixed step, whose switches cost a first-order error),
the figure's resolution (one output spacing for times, one switch per
window for the switch rate, 1e-6 of the run's scale for lengths, 1e-9 of
the control energy), a note
where a figure has no converged value, and a :class:`ConvergenceWarning`
when an estimate exceeds the tolerance asked for (``rtol``, default 2 %).
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np

from .framework.checks import check_number, check_window
from .errors import ConvergenceWarning

__all__ = ["distance", "steady_state", "capture_time", "reaching_time",
           "sign_switch_rate", "rms", "control_energy", "signal", "summary",
           "Figures", "ConvergenceWarning", "FIGURE_NAMES", "FIGURE_UNITS",
           "DEFAULT_RTOL", "first_non_finite"]

FIGURE_NAMES = ("final_distance", "steady_state_max_distance",
                "steady_state_mean_distance", "capture_time",
                "reaching_time", "switch_rate", "s_rms", "control_energy")

# units of the figures for the paper's loops (s = v + alpha grad + z is a
# velocity; the energy's unit is that of the control u, squared, times s)
FIGURE_UNITS = {"final_distance": "m", "steady_state_max_distance": "m",
                "steady_state_mean_distance": "m", "capture_time": "s",
                "reaching_time": "s", "switch_rate": "1/s", "s_rms": "m/s",
                "control_energy": "u² s"}

DEFAULT_RTOL = 0.02

# Fraction of consecutive samples on which a sign changes, above which a
# signal chatters at the step (no located switching: a fixed step or
# python-control's solvers).  Law (7) at RK4 1 ms: 14 %; the fastest real
# zero crossings of s_new in the paper's set-ups: 4.6 % (46/s on 1 ms).
CHATTER_FRACTION = 0.10


def _tail(t: np.ndarray, window: float) -> np.ndarray:
    """Boolean mask of the samples in the last ``window`` seconds (which
    must be shorter than the run: a window covering the whole run would
    report the transient as the steady state)."""
    check_window(window, float(t[-1] - t[0]),
                 horizon_name="the run's length t[-1] - t[0]")
    return t >= t[-1] - window - 1e-12


def first_non_finite(response) -> tuple[float, str] | None:
    """``(time, signal)`` of the first NaN or infinite sample of a
    response's outputs or states, or None if all are finite."""
    # the stored arrays first: one pass, no copies, for the usual answer
    stored = [getattr(response, name, None) for name in ("y", "x")]
    if all(isinstance(a, np.ndarray) for a in stored) and \
            all(np.isfinite(a).all() for a in stored):
        return None
    t = np.asarray(response.time)
    first = None
    for kind, labels in (("outputs", response.output_labels),
                         ("states", response.state_labels)):
        values = getattr(response, kind, None)
        if values is None or np.size(values) == 0:
            continue
        values = np.atleast_2d(values)
        bad = ~np.isfinite(values)
        if not bad.any():
            continue
        column = int(np.flatnonzero(bad.any(axis=0))[0])
        row = int(np.flatnonzero(bad[:, column])[0])
        if first is None or t[column] < first[0]:
            first = (float(t[column]), str(list(labels)[row]))
    return first


def _rows(response, base: str) -> list[int]:
    labels = list(response.output_labels)
    if base in labels:
        return [labels.index(base)]
    rows = [i for i, lab in enumerate(labels) if lab.startswith(base + "[")]
    if not rows:
        raise KeyError(f"response has no output {base!r}; outputs are {labels}")
    return rows


def signal(response, base: str) -> np.ndarray:
    """Outputs ``base`` or ``base[0..]`` of a response, shape (k, len(t))."""
    return np.atleast_2d(response.outputs)[_rows(response, base)]


def distance(xp: np.ndarray, xt: np.ndarray) -> np.ndarray:
    """``||x_p - x_t||`` per sample; arrays of shape (n, k)."""
    return np.linalg.norm(np.asarray(xp) - np.asarray(xt), axis=0)


def steady_state(t, d, window: float) -> tuple[float, float]:
    """Max and mean of ``d`` over the last ``window`` seconds."""
    t, d = np.asarray(t), np.asarray(d)
    tail = d[_tail(t, window)]
    return float(tail.max()), float(tail.mean())


def capture_time(t, d, delta: float) -> float:
    """First time after which ``d <= delta`` for the rest of the run.

    Returns ``nan`` if the last sample is outside the ball and ``t[0]`` if
    the run never leaves it.
    """
    check_number("delta", delta)
    t, d = np.asarray(t), np.asarray(d)
    if t.shape != d.shape:
        raise ValueError(f"capture_time: t has shape {t.shape} and d "
                         f"{d.shape}; they must be the same samples")
    outside = np.flatnonzero(~(d <= delta))       # NaN is not inside
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float("nan") if last == len(t) - 1 else float(t[last + 1])


def reaching_time(t, s, tol: float) -> float:
    """First time ``||s|| <= tol`` (``nan`` if never); ``s`` shape (n, k)."""
    norm = np.linalg.norm(np.atleast_2d(s), axis=0)
    hit = np.flatnonzero(norm <= tol)
    return float(t[hit[0]]) if hit.size else float("nan")


def sign_switch_rate(t, s, window: float) -> float:
    """Sign changes of the components of ``s`` per second, in the tail.

    Counts every change of ``sign(s_i)`` between consecutive samples (a zero
    counts as a sign of its own) summed over components, divided by the
    window length.  Only meaningful when ``t`` is the solver's step grid.
    """
    t = np.asarray(t)
    mask = _tail(t, window)
    signs = np.sign(np.atleast_2d(s)[:, mask])
    changes = np.count_nonzero(np.diff(signs, axis=1))
    span = t[mask][-1] - t[mask][0]
    return float(changes / span) if span > 0 else 0.0


def rms(t, s, window: float, ripple=None) -> float:
    """RMS of ``||s||`` over the last ``window`` seconds.

    ``ripple`` (shape of ``s``) is a mean-square ripple to add, e.g. a
    sliding relay's (see :class:`~smtrack_blocks.framework.switchlog.SwitchLog`).
    """
    mask = _tail(np.asarray(t), window)
    square = np.atleast_2d(s) ** 2
    if ripple is not None:
        square = square + np.atleast_2d(ripple)
    return float(np.sqrt(np.sum(square[:, mask], axis=0).mean()))


def control_energy(t, u, ripple=None) -> float:
    """``integral of ||u||^2 dt`` by the trapezoid rule.

    ``ripple`` (shape of ``u``) is a mean-square ripple to add, e.g. a
    sliding relay's (see :class:`~smtrack_blocks.framework.switchlog.SwitchLog`).
    """
    t = np.asarray(t)
    square = np.atleast_2d(u) ** 2
    if ripple is not None:
        square = square + np.atleast_2d(ripple)
    power = np.sum(square, axis=0)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


# Figures that need the surface s or the force u among the outputs.
_NEEDS = {"reaching_time": "s", "switch_rate": "s", "s_rms": "s",
          "control_energy": "u"}
_SIGNAL_NAMES = {"s": "the sliding surface", "u": "the control force"}


def _has(response, base: str) -> bool:
    labels = list(response.output_labels)
    return base in labels or any(lab.startswith(base + "[")
                                 for lab in labels)


def _values(response, window: float, delta: float, s_tol: float,
            output: str = "distance") -> dict:
    """The figures of one response (see :func:`summary`); NaN for those
    whose signal (``s`` or ``u``) it lacks."""
    t = np.asarray(response.time)
    d = signal(response, output)[0]
    has_s, has_u = _has(response, "s"), _has(response, "u")
    log = getattr(response, "switching", None)
    s_ripple = u_ripple = None
    slides = False
    if log is not None and log.output_ripple is not None:
        if has_s:
            s_ripple = log.output_ripple[_rows(response, "s")]
            slides = bool(log.output_sliding[_rows(response, "s")][
                :, _tail(t, window)].any())
        if has_u:
            u_ripple = log.output_ripple[_rows(response, "u")]
    ss_max, ss_mean = steady_state(t, d, window)
    nan = float("nan")
    s = signal(response, "s") if has_s else None
    return {
        "final_distance": float(d[-1]),
        "steady_state_max_distance": ss_max,
        "steady_state_mean_distance": ss_mean,
        "capture_time": capture_time(t, d, delta),
        "reaching_time": reaching_time(t, s, s_tol) if has_s else nan,
        "switch_rate": (nan if not has_s else float("inf") if slides
                        else sign_switch_rate(t, s, window)),
        "s_rms": rms(t, s, window, s_ripple) if has_s else nan,
        "control_energy": control_energy(t, signal(response, "u"), u_ripple)
        if has_u else nan,
    }


def _resolutions(response, window: float, energy: float,
                 output: str = "distance") -> dict:
    """Smallest difference each figure can resolve on this run's grid."""
    t = np.asarray(response.time)
    spacing = float(np.max(np.diff(t))) if t.size > 1 else 0.0
    d = np.abs(signal(response, output)[0])
    s_norm = np.linalg.norm(signal(response, "s"), axis=0) if _has(
        response, "s") else np.full(1, np.nan)
    length = 1e-6 * float(np.nanmax(d)) if np.isfinite(d).any() else 0.0
    return {"final_distance": length, "steady_state_max_distance": length,
            "steady_state_mean_distance": length, "capture_time": spacing,
            "reaching_time": spacing, "switch_rate": 1.0 / window,
            "s_rms": 1e-6 * float(np.nanmax(s_norm))
            if np.isfinite(s_norm).any() else 0.0,
            # a sum of 10^5 squares: rounding and the sliding solve's
            # differences leave ~1e-12 of it
            "control_energy": 1e-9 * abs(energy)}


def _chatters(response, window: float) -> bool:
    """Whether a component of s changes sign on a large share of the
    samples in the window: switching at the step, with no located
    crossings."""
    t = np.asarray(response.time)
    if not _has(response, "s"):
        return False
    s = signal(response, "s")[:, _tail(t, window)]
    if s.shape[1] < 3:
        return False
    changes = np.count_nonzero(np.diff(np.sign(s), axis=1), axis=1)
    return bool(np.max(changes) > CHATTER_FRACTION * (s.shape[1] - 1))


_SLIDING = ("no converged value: s slides on its switching surface in the "
            "window (ideal sliding mode), where an ideal relay switches "
            "infinitely often")
_CHATTER = ("chatters at the step (the switches were not located): the value "
            "follows the step, and its converged value is not reached at "
            "these settings (the compiled engine's adaptive methods locate "
            "the switches)")


class Figures(dict):
    """Figures of one run with their error estimates.

    A dict of the figure values (what :func:`summary` returned before
    error estimates), plus:

    Attributes
    ----------
    error : dict
        Estimated absolute error of each figure: its gap to the companion
        run's figure (doubled for a fixed step); NaN without a companion.
    resolution : dict
        Smallest difference the figure resolves on this grid.
    note : dict
        Why a figure has no converged value, or other caveats.
    rtol : float
        The tolerance asked for.
    """

    def __init__(self, values, error, resolution, note, rtol):
        super().__init__(values)
        self.error = error
        self.resolution = resolution
        self.note = note
        self.rtol = rtol

    @property
    def within_tolerance(self) -> dict:
        """Per figure: True if its error estimate is within
        ``max(rtol |value|, resolution)``, False if not, None where it has
        no estimate or no converged value."""
        out = {}
        for name, value in self.items():
            err = self.error.get(name, np.nan)
            if name in self.note and self.note[name].startswith(
                    ("no converged value", "not computed")) or \
                    not np.isfinite(err):
                out[name] = None
            else:
                # a gap of one resolution step is agreement (the slack
                # absorbs the rounding of t[i+1] - t[i])
                bound = max(self.rtol * abs(value),
                            self.resolution[name] * (1.0 + 1e-9))
                out[name] = bool(err <= bound) if np.isfinite(value) \
                    else bool(err == 0.0)
        return out

    def exceeding(self) -> list:
        """Names of the figures whose error estimate exceeds the tolerance."""
        return [k for k, ok in self.within_tolerance.items() if ok is False]

    def to_frame(self):
        """A pandas DataFrame: value, error, relative error, within
        tolerance, note (one row per figure)."""
        import pandas as pd

        ok = self.within_tolerance
        rows = []
        for name, value in self.items():
            err = self.error.get(name, np.nan)
            rel = err / abs(value) if value and np.isfinite(value) else np.nan
            rows.append({"figure": name, "value": value, "error": err,
                         "relative_error": rel, "within_tolerance": ok[name],
                         "note": self.note.get(name, "")})
        return pd.DataFrame(rows).set_index("figure")

    def as_record(self) -> dict:
        """JSON-ready: ``{name: {'value', 'error', 'within_tolerance',
        'note'}}``."""
        ok = self.within_tolerance
        return {name: {"value": value, "error": self.error.get(name),
                       "within_tolerance": ok[name],
                       "note": self.note.get(name)}
                for name, value in self.items()}


def summary(response, window: float = 20.0, delta: float = 0.1,
            s_tol: float = 1e-2, *, rtol: float = DEFAULT_RTOL,
            reference=None, warn: bool = True,
            output: str = "distance") -> Figures:
    """All figures of one run of a loop, each with its error estimate.

    Parameters
    ----------
    response : control.TimeResponseData
        Response of any loop with a distance output: this project's loops
        (:func:`~smtrack_blocks.paper.loops.kinematic_loop`,
        :func:`~smtrack_blocks.paper.loops.dynamic_loop`: outputs ``distance``,
        ``s[i]``, ``u[i]``) or a user's.  Without ``s[i]`` the reaching
        time, switch rate and ``s_rms`` are NaN, without ``u[i]`` the
        control energy, each with a note that says so.
    window : float
        Steady-state window at the end of the run, in seconds.
    delta : float
        Radius of the capture ball.
    s_tol : float
        ``||s||`` below which the surface counts as reached.
    rtol : float
        Relative tolerance of the figures (default 2 %): a figure whose
        error estimate exceeds ``max(rtol |value|, resolution)`` raises a
        :class:`ConvergenceWarning`.
    reference : control.TimeResponseData, optional
        The run that estimates the error (default: ``response.companion``,
        attached by ``simulate(..., error_estimate=True)``).
    warn : bool
        Whether to warn about figures beyond the tolerance.
    output : str
        The distance output's name (default ``'distance'``).

    Returns
    -------
    Figures
        A dict of ``final_distance``, ``steady_state_max_distance``,
        ``steady_state_mean_distance``, ``capture_time``, ``reaching_time``,
        ``switch_rate``, ``s_rms``, ``control_energy``, with ``error``,
        ``resolution``, ``note`` and ``within_tolerance``.
    """
    if not (np.isfinite(rtol) and rtol > 0):
        raise ValueError(f"parameter 'rtol' = {rtol!r} must be finite and > 0")
    if not hasattr(response, "time") or not hasattr(response, "outputs"):
        raise TypeError(f"parameter 'response' = {response!r} must be a "
                        f"control.TimeResponseData (what sb.simulate "
                        f"returns)")
    for name, value in (("delta", delta), ("s_tol", s_tol)):
        if not (isinstance(value, numbers.Real) and np.isfinite(value)
                and value >= 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be a "
                             f"finite number >= 0")
    time = np.asarray(response.time)
    if reference is not None:
        other = np.asarray(getattr(reference, "time", []))
        if other.size == 0 or not (np.isclose(other[0], time[0]) and
                                   np.isclose(other[-1], time[-1])):
            span = f"[{other[0]:g}, {other[-1]:g}] s" if other.size else \
                "no time points"
            raise ValueError(
                f"parameter 'reference' covers {span}; the response covers "
                f"[{time[0]:g}, {time[-1]:g}] s: a reference estimates the "
                f"error only of a run over the same times")
    _tail(time, window)                           # the window's rule first
    if time.size > 1 and window < float(np.max(np.diff(time))):
        raise ValueError(f"parameter 'window' = {window!r} is shorter than "
                         f"one output spacing ({float(np.max(np.diff(time))):g}"
                         f" s): the steady-state figures would be one sample")
    broken = first_non_finite(response)
    if broken is not None:
        return _non_finite_figures(broken, rtol, warn)
    _rows(response, output)            # the distance output must exist
    values = _values(response, window, delta, s_tol, output)
    resolution = _resolutions(response, window, values["control_energy"],
                              output)
    note = {}
    for name, base in _NEEDS.items():
        if not _has(response, base):
            note[name] = (f"not computed: it needs the outputs {base}[i] "
                          f"({_SIGNAL_NAMES[base]}), which this response "
                          f"does not have")
    if values["switch_rate"] == np.inf:
        note["switch_rate"] = _SLIDING
    elif getattr(response, "switching", None) is None and \
            _chatters(response, window):
        for name in ("steady_state_max_distance",
                     "steady_state_mean_distance", "final_distance",
                     "switch_rate", "s_rms"):
            note[name] = _CHATTER
    if np.isnan(values["capture_time"]):
        note.setdefault("capture_time", "not captured: the last sample is "
                        "outside the capture ball")
    if reference is None:
        reference = getattr(response, "companion", None)
    if reference is None and (getattr(response, "solver", None) or {}).get(
            "exact"):
        # an LTI system's exact solution: no step error, only rounding
        error = {name: 0.0 for name in values}
    elif reference is None:
        error = {name: np.nan for name in values}
        for name in values:
            note.setdefault(name, "no error estimate (simulate with "
                                  "error_estimate=True)")
    else:
        twin = _values(reference, window, delta, s_tol, output)
        factor = 2.0 if _fixed_step(response) else 1.0
        error = {name: _gap(values[name], twin[name]) * factor
                 for name in values}
    undeclared = (getattr(response, "solver", None) or {}).get("undeclared")
    if undeclared:
        caveat = (f"the loop switches where the engine cannot locate it "
                  f"({'; '.join(undeclared)}): the error estimate is the "
                  f"only check of these figures")
        for name in values:
            note.setdefault(name, caveat)
    figures = Figures(values, error, resolution, note, rtol)
    beyond = figures.exceeding()
    if warn and beyond:
        warnings.warn(
            "figure(s) " + ", ".join(
                f"{k} = {values[k]:.4g} (error estimate {error[k]:.2g})"
                for k in beyond)
            + f" exceed the tolerance rtol = {rtol:g}: tighten the "
              f"integration (rtol, or a smaller step) or accept the "
              f"estimate", ConvergenceWarning, stacklevel=2)
    return figures


def _non_finite_figures(broken: tuple[float, str], rtol: float,
                        warn: bool) -> Figures:
    """NaN figures of a run that went non-finite, and the warning."""
    when, what = broken
    why = (f"the run is not finite from t = {when:g} ({what!r} is the first "
           f"NaN or infinite signal)")
    if warn:
        warnings.warn(f"{why}: every figure is NaN; the loop diverged or "
                      f"the integration failed (try a smaller step or "
                      f"tolerance, or check the parameters)",
                      RuntimeWarning, stacklevel=3)
    nan = {name: float("nan") for name in FIGURE_NAMES}
    return Figures(nan, dict(nan), dict(nan),
                   {name: why for name in FIGURE_NAMES}, rtol)


def _gap(a: float, b: float) -> float:
    if np.isnan(a) and np.isnan(b):
        return 0.0
    if a == b:
        return 0.0
    return abs(a - b) if np.isfinite(a) and np.isfinite(b) else np.inf


def _fixed_step(response) -> bool:
    from .framework.numerics import is_fixed

    solver = getattr(response, "solver", None) or {}
    return is_fixed(str(solver.get("method", "")))
