"""What an explorer shows of a run: the plot, redrawn in place into PNG
bytes, and the figures table as HTML."""

from __future__ import annotations

import html
import io
import re

import numpy as np

__all__ = ["RunPlot", "figures_table", "envelope", "UNITS",
           "DRAWN_POINTS"]

# units of the paper's loops' signals, for the axis labels
UNITS = {"distance": "m", "xp": "m", "xt": "m", "J": "1", "s": "m/s"}

# points drawn per line: a few per pixel column of the plot, so that the
# drawing costs the same for any horizon and step
DRAWN_POINTS = 1500


def envelope(t: np.ndarray, y: np.ndarray, points: int = DRAWN_POINTS):
    """``(t, y)`` cut to about ``points`` points that keep each bin's
    smallest and largest value, so chattering draws as wide as it is."""
    n = t.size
    if n <= points:
        return t, y
    bins = points // 2
    size = n // bins
    cut = bins * size
    yb = y[:cut].reshape(bins, size)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    index = (np.arange(bins) * size)[:, None] + np.stack([first, second], 1)
    index = np.append(index.reshape(-1), n - 1)
    return t[index], y[index]


def _thinned(x: np.ndarray, y: np.ndarray, points: int = DRAWN_POINTS):
    """A path cut to about ``points`` points, evenly in time."""
    stride = max(1, x.size // points)
    return np.append(x[::stride], x[-1]), np.append(y[::stride], y[-1])


def _rows(labels, base: str) -> list[int]:
    return [i for i, label in enumerate(labels)
            if re.sub(r"\[\d+\]$", "", label) == base]


def _label(base: str) -> str:
    unit = UNITS.get(base)
    return f"{base} [{unit}]" if unit else base


class RunPlot:
    """One matplotlib figure (Agg, never shown by pyplot) whose lines are
    replaced at each run: the pursuer's and the target's paths where the
    system has them, and the chosen outputs over time with the
    steady-state window shaded.

    Parameters
    ----------
    output_labels : sequence of str
        The system's outputs.
    outputs : sequence of str
        The outputs to draw over time (base names: ``'distance'``, ``'s'``).
    """

    def __init__(self, output_labels, outputs):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        labels = list(output_labels)
        missing = [name for name in outputs if not _rows(labels, name)]
        if missing:
            raise ValueError(f"parameter 'outputs' = {list(outputs)!r}: the "
                             f"system has no output {missing[0]!r} (its "
                             f"outputs: {labels})")
        self.paths = bool(_rows(labels, "xp")[:2] and _rows(labels, "xt")[:2])
        # fixed margins: a layout engine would measure every label again at
        # each redraw, half of the drawing's time
        self.figure = Figure(figsize=(9.0 if self.paths else 6.0, 3.4),
                             dpi=80)
        self.figure.subplots_adjust(left=0.09, right=0.98, bottom=0.15,
                                    top=0.9, wspace=0.28)
        FigureCanvasAgg(self.figure)
        self._series = [(name, _rows(labels, name)) for name in outputs]
        if self.paths:
            self.path_axes, self.time_axes = self.figure.subplots(1, 2)
            self._xp, self._xt = _rows(labels, "xp")[:2], \
                _rows(labels, "xt")[:2]
            self.path_lines = [
                self.path_axes.plot([], [], label=who)[0]
                for who in ("pursuer", "target")]
            self.path_axes.set_xlabel("x [m]")
            self.path_axes.set_ylabel("y [m]")
            self.path_axes.set_title("paths")
            self.path_axes.legend(loc="upper right", fontsize=8)
        else:
            self.time_axes = self.figure.subplots()
        self.time_lines = [self.time_axes.plot([], [], label=labels[r])[0]
                           for _, rows in self._series for r in rows]
        self.time_axes.set_xlabel("time [s]")
        self.time_axes.set_ylabel(", ".join(_label(name)
                                            for name, _ in self._series))
        self.time_axes.set_title("over time")
        from matplotlib.patches import Patch

        self.time_axes.legend(
            handles=[*self.time_lines,
                     Patch(color="0.9", label="steady-state window")],
            loc="upper right", fontsize=8)
        # few ticks: their labels are most of a redraw's time
        for axes in self.figure.axes:
            axes.locator_params(nbins=4)
        self._window = None

    def draw(self, response, window: float | None) -> bytes:
        """Redraw from ``response``; the PNG bytes of the figure."""
        t = np.asarray(response.time)
        y = np.asarray(response.outputs).reshape(len(response.output_labels),
                                                 -1)
        if self.paths:
            for line, rows in zip(self.path_lines, (self._xp, self._xt)):
                line.set_data(*_thinned(y[rows[0]], y[rows[1]]))
            self.path_axes.relim()
            self.path_axes.autoscale_view()
        lines = iter(self.time_lines)
        for _, rows in self._series:
            for r in rows:
                next(lines).set_data(*envelope(t, y[r]))
        if self._window is not None:
            self._window.remove()
            self._window = None
        if window is not None and t.size and window < t[-1] - t[0]:
            self._window = self.time_axes.axvspan(
                t[-1] - window, t[-1], color="0.9", zorder=0)
        self.time_axes.relim()
        self.time_axes.autoscale_view()
        buffer = io.BytesIO()
        self.figure.canvas.print_png(buffer)
        return buffer.getvalue()


def figures_table(figures) -> str:
    """The figures of a run as an HTML table: value, error estimate and
    whether the estimate is within the tolerance; a figure outside it is
    marked (class ``outside``, in red)."""
    ok = figures.within_tolerance
    rows = []
    for name, value in figures.items():
        error = figures.error.get(name, np.nan)
        state = {True: "within", False: "outside", None: "no estimate"}[
            ok[name]]
        style = ' style="color:#b00020;font-weight:bold"' \
            if state == "outside" else ""
        note = figures.note.get(name, "")
        rows.append(
            f'<tr class="{state.replace(" ", "-")}" data-figure="{name}"'
            f'{style}><td>{name}</td><td class="value">{value:.6g}</td>'
            f'<td class="error">{error:.2g}</td><td>{state}</td>'
            f'<td>{html.escape(note)}</td></tr>')
    head = ("<tr><th>figure</th><th>value</th><th>error estimate</th>"
            f"<th>tolerance (rtol {figures.rtol:g})</th><th>note</th></tr>")
    return (f'<table class="smtrack-figures">{head}{"".join(rows)}'
            f'</table>')
