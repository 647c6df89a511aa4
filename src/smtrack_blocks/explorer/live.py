"""``explore``: sliders over a loop's parameters that re-simulate and
redraw it, in a notebook, JupyterLab or Voilà, and a programmatic face for
scripts and tests."""

from __future__ import annotations

import collections
import inspect
import math
import threading
import time
import warnings
from typing import Mapping

import control as ct
import numpy as np

from .. import metrics
from ..errors import ConvergenceWarning
from ..framework.run_setup import run_setup_of
from ..paper.scenarios import Scenario
from ..simulation.engine_choice import EngineFallbackWarning, choose_engine
from ..simulation.runs import simulate
from .controls import Control, read_controls
from .drawing import RunPlot, figures_table
from .latest_only import LatestOnly

__all__ = ["explore", "Explorer"]


def explore(system, params: Mapping, *, outputs=("distance",),
            horizon: float | None = None, initial_state=None,
            window: float | None = None, **simulate_options) -> "Explorer":
    """Sliders over ``system``'s parameters, re-simulating as they move.

    Parameters
    ----------
    system : Scenario, control.InputOutputSystem or callable
        What to run: one of the paper's scenarios (``sb.scenarios.get``),
        a diagram (the user's own blocks, equation blocks and FMU blocks
        included), or a function that builds a diagram from keyword
        options (its dropdowns rebuild it).
    params : dict
        ``{name: (low, high)}`` for a slider, ``(low, high, "log")`` for a
        logarithmic one, or a list of choices for a dropdown.  A slider
        names a run parameter (the kernel is compiled once; a move only
        rebinds parameters); a dropdown may also name a build option of a
        scenario or builder, and each choice builds its diagram once.
    outputs : sequence of str, optional
        Outputs drawn over time (base names, ``'s'`` for ``s[0]``, ...).
        The paper's loops also show the pursuer's and target's paths.
    horizon : float, optional
        Simulated time; a scenario's own by default (required otherwise).
    initial_state : array_like, optional
        As for :func:`~smtrack_blocks.simulate`; a scenario's own by
        default.
    window : float, optional
        Steady-state window of the figures (shaded on the plot): the
        scenario's, else a third of the horizon.
    **simulate_options
        Passed to :func:`~smtrack_blocks.simulate` (``engine``,
        ``method``, ``dt``, ``rtol``...).

    Returns
    -------
    Explorer
        Shown as a widget in a notebook; ``set(**values)`` runs from code.

    Raises
    ------
    TypeError, ValueError
        Before any run, naming the argument and the rule it broke.
    """
    return Explorer(system, params, outputs=outputs, horizon=horizon,
                    initial_state=initial_state, window=window,
                    **simulate_options)


class _Target:
    """What a set of build options runs: a scenario, a built diagram or a
    given one, and the code that names it."""

    def __init__(self, system):
        self.given = system
        if isinstance(system, Scenario):
            self.kind = "scenario"
            self.options = dict(system.options)
            built = system.system()
        elif isinstance(system, ct.InputOutputSystem) or \
                run_setup_of(system) is not None:
            self.kind = "system"
            self.options = {}
            built = system
        elif callable(system):
            self.kind = "builder"
            self.options = {
                name: p.default for name, p in
                inspect.signature(system).parameters.items()
                if p.default is not inspect.Parameter.empty}
            built = system()
        else:
            raise TypeError(f"parameter 'system' = {system!r} must be a "
                            f"Scenario, a python-control system or a "
                            f"function that builds one")
        setup = run_setup_of(built)
        self.default_system = setup.system if setup is not None else built
        self._built: dict = {(): built}

    def run_params(self) -> dict:
        params = dict(getattr(self.default_system, "params", {}) or {})
        if self.kind == "scenario":
            params.update(self.given.params)
        return params

    def changed(self, choices: dict) -> dict:
        """The build options of ``choices`` that differ from the defaults."""
        return {k: v for k, v in choices.items()
                if k not in self.options or self.options[k] != v}

    def build(self, choices: dict):
        """The scenario or diagram for these build options, built once."""
        choices = self.changed(choices)
        if self.kind == "scenario":
            return self.given.with_options(**choices) if choices \
                else self.given                     # scenarios cache builds
        if self.kind == "system":
            return self.given
        key = tuple(sorted(choices.items()))
        if key not in self._built:
            self._built[key] = self.given(**choices)
        return self._built[key]

    def code(self, choices: dict) -> str:
        choices = self.changed(choices)
        options = ", ".join(f"{k}={v!r}" for k, v in choices.items())
        if self.kind == "scenario":
            text = f"sb.scenarios.get({self.given.key!r})"
            return f"{text}.with_options({options})" if options else text
        if self.kind == "builder":
            return f"{self.given.__module__}.{self.given.__qualname__}" \
                   f"({options})"
        return "system"


class Explorer:
    """Sliders, a plot and a figures table over one loop; see
    :func:`explore`.

    Attributes
    ----------
    sliders : dict
        Name -> ipywidgets control (a slider or a dropdown).
    response : control.TimeResponseData
        The latest run.
    figures : smtrack_blocks.metrics.Figures or None
        Its figures with their error estimates (None for a system without
        a ``distance`` output).
    timings : collections.deque
        The last updates' ``{'simulate', 'figures', 'draw', 'total'}`` in
        seconds.
    """

    def __init__(self, system, params, *, outputs=("distance",),
                 horizon=None, initial_state=None, window=None,
                 **simulate_options):
        self._target = _Target(system)
        run_params = self._target.run_params()
        self.controls: dict[str, Control] = {
            c.name: c for c in read_controls(params, run_params,
                                             self._target.options)}
        self.values = {name: self._initial(control, run_params)
                       for name, control in self.controls.items()}
        if horizon is None and self._target.kind != "scenario":
            raise TypeError("explore needs 'horizon' for a system that is "
                            "not a scenario (simulated time, seconds)")
        self.horizon = horizon
        self.initial_state = initial_state
        self.simulate_options = dict(simulate_options)
        scenario_window = getattr(system, "window", None) \
            if self._target.kind == "scenario" else None
        length = horizon if horizon is not None else system.horizon
        self.window = window if window is not None else (
            scenario_window if scenario_window is not None and
            scenario_window < length else length / 3.0)
        self._plot = RunPlot(self._target.default_system.output_labels,
                             tuple(outputs))
        self.outputs = tuple(outputs)
        self.response = None
        self.figures = None
        self.png = b""
        self.table_html = ""
        self.status = ""
        self.timings: collections.deque = collections.deque(maxlen=100)
        self._lock = threading.Lock()           # one update at a time
        self._quiet = False
        self._latest = LatestOnly(self._update, self._show_failure)
        self._engines: dict = {}
        self._widget = None
        self._update(dict(self.values))
        self.sliders = self._make_sliders()

    # -- the programmatic face ------------------------------------------------

    def set(self, **values):
        """Set controls, re-simulate now and return the new figures.

        Parameters
        ----------
        **values
            Control name -> new value (in the slider's range, or one of
            the dropdown's choices).

        Returns
        -------
        smtrack_blocks.metrics.Figures or None
        """
        checked = {}
        for name, value in values.items():
            if name not in self.controls:
                raise ValueError(f"parameter {name!r} is not a control of "
                                 f"this explorer (its controls: "
                                 f"{list(self.controls)})")
            checked[name] = self.controls[name].check(value)
        self._latest.wait()
        self._quiet = True
        try:
            for name, value in checked.items():
                self.sliders[name].value = value
        finally:
            self._quiet = False
        self._update({**self.values, **checked})
        return self.figures

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the runs the sliders asked for; True if none is left."""
        return self._latest.wait(timeout)

    @property
    def code(self) -> str:
        """The ``sb.simulate(...)`` call that reproduces the current
        set-up."""
        choices = {n: v for n, v in self.values.items()
                   if self.controls[n].rebuilds}
        params = {n: v for n, v in self.values.items()
                  if not self.controls[n].rebuilds}
        args = [self._target.code(choices)]
        if self.horizon is not None:
            args.append(repr(self.horizon))
        if self.initial_state is not None:
            args.append(f"initial_state="
                        f"{np.asarray(self.initial_state).tolist()!r}")
        args.append(f"params={params!r}")
        options = self._options(self._target.build(choices))
        args += [f"{k}={v!r}" for k, v in options.items()]
        lines = ["import smtrack_blocks as sb", ""]
        if self._target.kind == "builder":
            lines.insert(0, f"import {self._target.given.__module__}")
        if self._target.kind == "system":
            lines.append(f"# system: the diagram "
                         f"{self._target.default_system.name!r} given to "
                         f"explore")
        lines.append(f"response = sb.simulate({', '.join(args)})")
        lines.append(f"figures = sb.metrics.summary(response, "
                     f"window={self.window!r})")
        return "\n".join(lines)

    def _initial(self, control: Control, run_params: dict):
        if control.name in run_params:
            value = run_params[control.name]
        else:
            value = self._target.options.get(control.name)
        if control.choices:
            return value if value in control.choices else control.choices[0]
        value = float(value)
        if not control.low <= value <= control.high:
            raise ValueError(
                f"parameter 'params' [{control.name!r}] = "
                f"({control.low:g}, {control.high:g}) does not hold the "
                f"system's value {control.name} = {value:g}")
        return value

    # -- one update: run, figures, draw ----------------------------------------

    def _update(self, values: dict) -> None:
        with self._lock:
            start = time.perf_counter()
            self._show_running(values)
            choices = {n: v for n, v in values.items()
                       if self.controls[n].rebuilds}
            params = {n: v for n, v in values.items()
                      if not self.controls[n].rebuilds}
            target = self._target.build(choices)
            args = () if self.horizon is None else (self.horizon,)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                response = simulate(target, *args,
                                    initial_state=self.initial_state,
                                    params=params, **self._options(target))
                simulated = time.perf_counter()
                figures = None
                if "distance" in response.output_labels:
                    # the table marks the figures outside the tolerance
                    figures = metrics.summary(response, window=self.window)
                summed = time.perf_counter()
            png = self._plot.draw(response, self.window)
            table = figures_table(figures) if figures is not None else \
                "<p>no figures: the system has no 'distance' output</p>"
            drawn = time.perf_counter()
            self.values = dict(values)
            self.response, self.figures = response, figures
            self.png, self.table_html = png, table
            notes = self._engine_notes(target) + [
                str(w.message) for w in caught
                if issubclass(w.category, (EngineFallbackWarning,
                                           RuntimeWarning))
                and not issubclass(w.category, ConvergenceWarning)]
            self._show_result(response, notes)
            if self._widget is not None:
                self._image.value = png
                self._table.value = table
                self._code.value = self.code
            self.timings.append({"simulate": simulated - start,
                                 "figures": summed - simulated,
                                 "draw": drawn - summed,
                                 "total": time.perf_counter() - start})

    def _options(self, target) -> dict:
        """simulate's options; the engine, unless given, is the compiled
        one wherever it can take the diagram: ``'auto'`` would answer a
        first run on python-control when the compile takes longer than the
        run, but an explorer runs again at every move."""
        options = dict(self.simulate_options)
        if "engine" not in options:
            setup = run_setup_of(target)
            system = setup.system if setup is not None else target
            if id(system) not in self._engines:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", EngineFallbackWarning)
                    engine = choose_engine(system)
                # why it is not the compiled engine, shown at every run
                why = [str(w.message) for w in caught
                       if issubclass(w.category, EngineFallbackWarning)]
                self._engines[id(system)] = engine, why
            options["engine"] = self._engines[id(system)][0]
        return options

    def _engine_notes(self, target) -> list[str]:
        setup = run_setup_of(target)
        system = setup.system if setup is not None else target
        return self._engines.get(id(system), (None, []))[1]

    def _show_running(self, values: dict) -> None:
        if self._widget is None:
            return
        moved = ", ".join(f"{n} = {v:.4g}" if isinstance(v, float)
                          else f"{n} = {v!r}" for n, v in values.items())
        self._status.value = (f'{_SPIN_STYLE}<span class="smtrack-spinner" '
                              f'style="{_SPINNER}"></span> running ({moved})')

    def _show_result(self, response, notes: list[str]) -> None:
        solver = getattr(response, "solver", {}) or {}
        engine = solver.get("engine", "?")
        method = solver.get("method", "")
        seconds = solver.get("wall_seconds", float("nan"))
        line = f"engine: {engine} {method}, run {1e3 * seconds:.0f} ms"
        choice = solver.get("choice", "")
        if engine == "python-control" and "auto" in choice:
            line += f" &mdash; fallback: {choice}"
        self.status = line + "".join(f"; {n}" for n in notes)
        if self._widget is not None:
            self._status.value = self.status

    def _show_failure(self, values, error) -> None:
        self.status = f"the run at {values} failed: {error}"
        if self._widget is not None:
            self._status.value = (f'<span style="color:#b00020">'
                                  f'{self.status}</span>')

    # -- widgets ---------------------------------------------------------------

    def _make_sliders(self) -> dict:
        try:
            import ipywidgets as w
        except ImportError as err:
            raise ImportError("explore needs ipywidgets: pip install "
                              "'smtrack_blocks[notebooks]'") from err
        sliders = {}
        for name, control in self.controls.items():
            value = self.values[name]
            # step=None: any value (a grid would move the system's own
            # value, or one given to set(), to its nearest point)
            layout = w.Layout(width="420px")
            style = {"description_width": "80px"}
            if control.choices:
                slider = w.Dropdown(options=list(control.choices),
                                    value=value, description=name,
                                    layout=layout, style=style)
            elif control.log:
                slider = w.FloatLogSlider(
                    value=value, base=10, min=math.log10(control.low),
                    max=math.log10(control.high), step=None,
                    description=name, readout_format=".4g",
                    layout=layout, style=style)
            else:
                slider = w.FloatSlider(
                    value=value, min=control.low, max=control.high,
                    step=None, description=name,
                    readout_format=".4g", layout=layout, style=style)
            slider.observe(self._moved, names="value")
            sliders[name] = slider
        return sliders

    def _moved(self, change) -> None:
        if self._quiet:
            return
        owner = change["owner"]
        name = next(n for n, s in self.sliders.items() if s is owner)
        self._latest.request({**self._requested(), name: change["new"]})

    def _requested(self) -> dict:
        return {name: slider.value for name, slider in self.sliders.items()}

    @property
    def widget(self):
        """The ipywidgets box: controls, status, plot, figures and code."""
        if self._widget is None:
            import ipywidgets as w

            self._image = w.Image(value=self.png, format="png")
            self._table = w.HTML(self.table_html)
            self._status = w.HTML(self.status)
            self._code = w.Textarea(self.code, rows=6,
                                    layout=w.Layout(width="100%"))
            self._code.layout.display = "none"
            show = w.ToggleButton(description="copy as code",
                                  tooltip="show the sb.simulate call of "
                                          "this set-up")

            def toggle(change):
                self._code.layout.display = None if change["new"] \
                    else "none"

            show.observe(toggle, names="value")
            self._widget = w.VBox(
                [w.HBox([w.VBox(list(self.sliders.values())), show]),
                 self._status, self._image, self._table, self._code])
            self._widget.add_class("smtrack-explorer")
        return self._widget

    def _repr_mimebundle_(self, **kwargs):
        return self.widget._repr_mimebundle_(**kwargs)

    def __repr__(self):
        moved = ", ".join(f"{n}={v!r}" for n, v in self.values.items())
        return f"<Explorer of {self._target.default_system.name!r}: {moved}>"


_SPIN_STYLE = ("<style>@keyframes smtrack-spin "
               "{to {transform: rotate(360deg)}}</style>")
_SPINNER = ("display:inline-block;width:12px;height:12px;border:2px solid "
            "#ccc;border-top-color:#333;border-radius:50%;"
            "animation:smtrack-spin 0.8s linear infinite")
