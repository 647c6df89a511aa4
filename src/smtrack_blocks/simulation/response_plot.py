"""What ``response.plot()`` draws for the responses the front doors return.

python-control's :meth:`control.TimeResponseData.plot` draws one panel per
scalar signal, and asks for input panels a system without inputs does not
have.  :class:`Response` keeps that method for every call that passes its
options, and without them draws one panel per *vector* signal (``s[0]``
and ``s[1]`` together; the pursuer's and the target's positions in one),
titled with the diagram's name, after the inputs if there are any.
"""

from __future__ import annotations

import re

import control as ct
import numpy as np

__all__ = ["Response", "signal_groups", "SIGNAL_UNITS", "axis_label"]

# vector signals drawn in one panel together: (panel title, base names)
_TOGETHER = (("position", ("xp", "xt")),)

# units of the paper's loops' signals (s = v + alpha grad + z is a
# velocity; u is a force on the dynamic loop, a velocity on the kinematic
# one, so it has none here)
SIGNAL_UNITS = {"position": "m", "xp": "m", "xt": "m", "vp": "m/s",
                "distance": "m", "s": "m/s"}


def axis_label(title: str) -> str:
    """A panel's title with its unit where the signal has a known one."""
    unit = SIGNAL_UNITS.get(title)
    return f"{title} [{unit}]" if unit else title


def signal_groups(labels) -> list[tuple[str, list[int]]]:
    """``(title, rows)`` per panel: the rows of ``labels`` that share a base
    name (``'s'`` for ``s[0]``, ``s[1]``), the positions together."""
    groups: dict[str, list[int]] = {}
    for row, label in enumerate(labels):
        base = re.sub(r"\[\d+\]$", "", label)
        groups.setdefault(base, []).append(row)
    for title, bases in _TOGETHER:
        if all(base in groups for base in bases):
            rows = [row for base in bases for row in groups.pop(base)]
            groups = {title: rows, **groups}
    return list(groups.items())


class Response(ct.TimeResponseData):
    """A :class:`control.TimeResponseData` whose :meth:`plot` groups vector
    signals (see the module's docs); everything else is python-control's."""

    def plot(self, *args, **kwargs):
        """Plot the response.

        Without arguments: one panel per vector signal (inputs first, then
        outputs), sharing the time axis, titled with the system's name.
        With any argument or keyword, python-control's
        :meth:`control.TimeResponseData.plot` with them.

        Returns
        -------
        control.ControlPlot
        """
        if args or kwargs:
            return super().plot(*args, **kwargs)
        import matplotlib.pyplot as plt

        time = np.asarray(self.time)
        panels = []
        if self.ninputs and getattr(self, "plot_inputs", True):
            inputs = np.asarray(self.inputs).reshape(self.ninputs, -1)
            panels += [(f"input {title}", inputs[rows],
                        [self.input_labels[r] for r in rows])
                       for title, rows in signal_groups(self.input_labels)]
        outputs = np.asarray(self.outputs).reshape(self.noutputs, -1)
        panels += [(title, outputs[rows], [self.output_labels[r]
                                           for r in rows])
                   for title, rows in signal_groups(self.output_labels)]
        figure, axes = plt.subplots(len(panels), 1, sharex=True, squeeze=False,
                                    figsize=(7.0, 1.6 * len(panels) + 1.0))
        lines = np.empty((len(panels), 1), dtype=object)
        for k, (title, values, labels) in enumerate(panels):
            ax = axes[k, 0]
            lines[k, 0] = [ax.plot(time, row, label=label)[0]
                           for row, label in zip(values, labels)]
            ax.set_ylabel(axis_label(title))
            if len(labels) > 1:
                ax.legend(loc="upper right", fontsize=7, ncol=len(labels))
        axes[-1, 0].set_xlabel("time [s]")
        figure.suptitle(f"Response of {self.sysname or 'the system'}")
        figure.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
        return ct.ControlPlot(lines, axes, figure)
