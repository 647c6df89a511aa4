"""Figures of merit of a pursuit run.

Results of discontinuous systems are compared by bounds, RMS and
steady-state figures, never point by point.  Every function takes plain
arrays; :func:`summary` reads them from a :class:`control.TimeResponseData`
of a loop (outputs ``distance``, ``s[i]``, ``u[i]``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["distance", "steady_state", "capture_time", "reaching_time",
           "sign_switch_rate", "rms", "control_energy", "signal", "summary"]


def _tail(t: np.ndarray, window: float) -> np.ndarray:
    """Boolean mask of the samples in the last ``window`` seconds."""
    if not window > 0:
        raise ValueError(f"parameter 'window' = {window!r} must be > 0")
    return t >= t[-1] - window - 1e-12


def signal(response, base: str) -> np.ndarray:
    """Outputs ``base`` or ``base[0..]`` of a response, shape (k, len(t))."""
    labels = list(response.output_labels)
    if base in labels:
        return np.atleast_2d(response.outputs[labels.index(base)])
    rows = [i for i, lab in enumerate(labels) if lab.startswith(base + "[")]
    if not rows:
        raise KeyError(f"response has no output {base!r}; outputs are {labels}")
    return np.atleast_2d(response.outputs)[rows]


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
    t, d = np.asarray(t), np.asarray(d)
    outside = np.flatnonzero(d > delta)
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


def rms(t, s, window: float) -> float:
    """RMS of ``||s||`` over the last ``window`` seconds."""
    mask = _tail(np.asarray(t), window)
    norm2 = np.sum(np.atleast_2d(s)[:, mask] ** 2, axis=0)
    return float(np.sqrt(norm2.mean()))


def control_energy(t, u) -> float:
    """``integral of ||u||^2 dt`` by the trapezoid rule."""
    t = np.asarray(t)
    power = np.sum(np.atleast_2d(u) ** 2, axis=0)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def summary(response, window: float = 20.0, delta: float = 0.1,
            s_tol: float = 1e-2) -> dict:
    """All figures of one run of a loop.

    Parameters
    ----------
    response : control.TimeResponseData
        Response of :func:`~smtrack_blocks.loops.kinematic_loop` or
        :func:`~smtrack_blocks.loops.dynamic_loop` (outputs ``distance``,
        ``s[i]``, ``u[i]``).
    window : float
        Steady-state window at the end of the run, in seconds.
    delta : float
        Radius of the capture ball.
    s_tol : float
        ``||s||`` below which the surface counts as reached.

    Returns
    -------
    dict
        ``final_distance``, ``steady_state_max_distance``,
        ``steady_state_mean_distance``, ``capture_time``, ``reaching_time``,
        ``switch_rate``, ``s_rms``, ``control_energy``.
    """
    t = np.asarray(response.time)
    d = signal(response, "distance")[0]
    s = signal(response, "s")
    u = signal(response, "u")
    ss_max, ss_mean = steady_state(t, d, window)
    return {
        "final_distance": float(d[-1]),
        "steady_state_max_distance": ss_max,
        "steady_state_mean_distance": ss_mean,
        "capture_time": capture_time(t, d, delta),
        "reaching_time": reaching_time(t, s, s_tol),
        "switch_rate": sign_switch_rate(t, s, window),
        "s_rms": rms(t, s, window),
        "control_energy": control_energy(t, u),
    }
