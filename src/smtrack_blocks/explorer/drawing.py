"""What an explorer shows of a run: the plot, redrawn in place into PNG
bytes, and the figures table as HTML."""

from __future__ import annotations

import html
import io
import re

import numpy as np

from ..metrics import FIGURE_UNITS
from ..simulation.response_plot import axis_label

__all__ = ["RunPlot", "figures_table", "envelope", "DRAWN_POINTS"]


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
    """The rows of output ``base``: the label itself, or its entries."""
    return [i for i, label in enumerate(labels)
            if label == base or re.sub(r"\[\d+\]$", "", label) == base]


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
        self.time_axes.set_ylabel(", ".join(axis_label(name)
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
        self._span = None
        self._background = None

    def draw(self, response, window: float | None) -> bytes:
        """Redraw from ``response``; the PNG bytes of the figure.

        The axes keep their limits while the new lines fit them and fill
        at least half of them, so that a small move redraws only the lines
        over the saved axes (blitting); otherwise everything is drawn.
        """
        t = np.asarray(response.time)
        y = np.asarray(response.outputs).reshape(len(response.output_labels),
                                                 -1)
        if self.paths:
            for line, rows in zip(self.path_lines, (self._xp, self._xt)):
                line.set_data(*_thinned(y[rows[0]], y[rows[1]]))
        lines = iter(self.time_lines)
        for _, rows in self._series:
            for r in rows:
                next(lines).set_data(*envelope(t, y[r]))
        span = (float(t[-1] - window), float(t[-1])) if window is not None \
            and t.size and window < t[-1] - t[0] else None
        moved = [axes for axes in self.figure.axes if _refit(axes)]
        canvas = self.figure.canvas
        if moved or span != self._span or self._background is None:
            if self._window is not None:
                self._window.remove()
                self._window = None
            if span is not None:
                self._window = self.time_axes.axvspan(*span, color="0.9",
                                                      zorder=0)
            self._span = span
            moving = self._moving()
            for artist, _ in moving:
                artist.set_visible(False)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.figure.bbox)
            for artist, _ in moving:
                artist.set_visible(True)
        else:
            canvas.restore_region(self._background)
        for artist, axes in self._moving():
            axes.draw_artist(artist)       # the legends over the lines
        return _png(canvas)

    def _moving(self) -> list:
        """What a blit redraws, with its axes: the lines, then the
        legends."""
        pairs = [(line, line.axes) for line in
                 [*getattr(self, "path_lines", []), *self.time_lines]]
        return pairs + [(axes.get_legend(), axes) for axes in
                        self.figure.axes if axes.get_legend() is not None]


def _refit(axes) -> bool:
    """New limits for ``axes`` if its lines left them or fill less than
    half of them (the margins matplotlib would give); True if so."""
    points = [line.get_xydata() for line in axes.get_lines()]
    points = np.concatenate(points) if points else np.empty((0, 2))
    points = points[np.all(np.isfinite(points), axis=1)]
    if not points.size:
        return False
    low, high = points.min(axis=0), points.max(axis=0)
    limits = np.array([axes.get_xlim(), axes.get_ylim()])
    inside = np.all(low >= limits[:, 0]) and np.all(high <= limits[:, 1])
    filled = np.all(high - low >= 0.5 * (limits[:, 1] - limits[:, 0]))
    if inside and filled:
        return False
    pad = 0.05 * np.where(high > low, high - low, 1.0)
    axes.set_xlim(low[0] - pad[0], high[0] + pad[0])
    axes.set_ylim(low[1] - pad[1], high[1] + pad[1])
    return True


def _png(canvas) -> bytes:
    """The canvas as PNG, compressed for speed (the image travels once, to
    the browser)."""
    from PIL import Image

    width, height = canvas.get_width_height()
    image = Image.frombuffer("RGBA", (width, height), canvas.buffer_rgba(),
                             "raw", "RGBA", 0, 1)
    buffer = io.BytesIO()
    image.save(buffer, format="png", compress_level=1)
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
            f'<td>{html.escape(FIGURE_UNITS.get(name, ""))}</td>'
            f'<td class="error">{error:.2g}</td><td>{state}</td>'
            f'<td>{html.escape(note)}</td></tr>')
    head = ("<tr><th>figure</th><th>value</th><th>unit</th>"
            "<th>error estimate</th>"
            f"<th>tolerance (rtol {figures.rtol:g})</th><th>note</th></tr>")
    style = ("<style>table.smtrack-figures {border-collapse: collapse} "
             "table.smtrack-figures td, table.smtrack-figures th "
             "{padding: 1px 10px; border-bottom: 1px solid #ddd; "
             "text-align: left}</style>")
    return (f'{style}<table class="smtrack-figures">{head}{"".join(rows)}'
            f'</table>')
