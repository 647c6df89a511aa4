"""The paper's simulation set-ups (Section 4), with the numbers it quotes.

All use alpha = 0.01, beta = 2, the paper's target starting at [1, 1] and
the pursuer at the origin at rest, 60 s.  The dynamic cases have the true
mass M = 1 within the controller's bounds [0.5, 1.5], disturbance
sin(0.2 t) per axis with bound fbar = 1, eps = 1, tanh(eta s_new) with
eta = 10 and J-bar from (13).

``gamma_t``: the paper's bound (16) evaluates to 400 for alpha = 0.01 and to
0.4 for alpha = 10, i.e. (beta + gamma_t) / alpha with gamma_t = 2 (= beta).
The target's actual speed bound is ||[0.15, 1.9]|| = 1.906, so the
scenarios give the law the paper's gamma_t = 2, a valid (slightly larger)
bound.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from ..framework.run_setup import RunSetup
from . import loops

__all__ = ["Scenario", "SCENARIOS", "get", "FIGURE_SCENARIO"]

PAPER_GAMMA_T = 2.0


@dataclass(frozen=True)
class Scenario:
    """One of the paper's set-ups.

    Parameters
    ----------
    key : str
        Short name (``'fig1'``, ``'fig3'``, ``'fig5'``, ``'fig7'``,
        ``'alpha10'``).
    title : str
        What it shows.
    figures : tuple of int
        The paper's figures it reproduces.
    loop : {'kinematic', 'dynamic'}
        Which builder of :mod:`smtrack_blocks.paper.loops`.
    options : dict
        Keyword arguments of the builder.
    initial : dict
        Initial state by state name (see :func:`loops.initial_state`).
    horizon : float
        Simulated time, seconds.
    window : float
        Steady-state window at the end, seconds.
    dt : float
        Default fixed step, chosen by the convergence study.
    paper : dict
        The numbers the paper quotes for it.
    params : dict
        Parameter overrides applied when simulated.
    """

    key: str
    title: str
    figures: tuple[int, ...]
    loop: str
    options: Mapping = field(default_factory=dict)
    initial: Mapping = field(default_factory=dict)
    horizon: float = 60.0
    window: float = 20.0
    dt: float = 1e-3
    paper: Mapping = field(default_factory=dict)
    params: Mapping = field(default_factory=dict)

    def build(self):
        """The loop as a new ``ct.interconnect`` system."""
        builder = {"kinematic": loops.kinematic_loop,
                   "dynamic": loops.dynamic_loop}[self.loop]
        return builder(**self.options)

    def system(self):
        """The loop, built once per loop kind and options and then shared.

        What :func:`~smtrack_blocks.simulation.runs.simulate`, the batch and the
        sweeps run: building a loop costs about a millisecond and a new
        object would be compiled (or looked up) again.  Options that are
        not plain values (a target or plant block) are built every time.
        Use :meth:`build` for a system of your own to change.
        """
        key = _plain_key((self.loop, self.options))
        if key is None:
            return self.build()
        hit = _BUILT.get(key)
        if hit is None:
            hit = _BUILT[key] = self.build()
            while len(_BUILT) > 32:
                _BUILT.popitem(last=False)
        _BUILT.move_to_end(key)
        return hit

    def initial_state(self, sys=None) -> np.ndarray:
        """Initial state vector for ``sys`` (default: a fresh build)."""
        return loops.initial_state(sys if sys is not None else self.build(),
                                   **self.initial)

    def run_setup(self) -> RunSetup:
        """What ``simulate`` and ``simulate_batch`` run for this scenario."""
        system = self.system()
        return RunSetup(system=system, initial_state=self.initial_state(system),
                        horizon=self.horizon, dt=self.dt, window=self.window,
                        params=dict(self.params))

    def with_options(self, **options) -> "Scenario":
        """Copy with builder options replaced (``mu=0.2``, ``alpha=1``...)."""
        return replace(self, options={**self.options, **options})

    def with_params(self, **params) -> "Scenario":
        """Copy with parameter overrides for the simulation."""
        return replace(self, params={**self.params, **params})


_BUILT: "OrderedDict[str, object]" = OrderedDict()


def _plain_key(value):
    """``repr`` of a value made of numbers, strings, None and containers of
    them (dicts sorted by key); None for anything else."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return repr(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return repr(value.tolist())
    if isinstance(value, np.generic):
        return repr(value.item())
    if isinstance(value, Mapping):
        items = [(_plain_key(k), _plain_key(v)) for k, v in
                 sorted(value.items(), key=lambda kv: str(kv[0]))]
        return None if any(a is None or b is None for a, b in items) \
            else "{" + ",".join(f"{a}:{b}" for a, b in items) + "}"
    if isinstance(value, (list, tuple)):
        parts = [_plain_key(v) for v in value]
        return None if any(p is None for p in parts) \
            else "(" + ",".join(parts) + ")"
    return None


_DYNAMIC = dict(alpha=0.01, beta=2.0, eta=10.0, switch="tanh",
                filter_switch="sign", u0="13", mass_min=0.5, mass_max=1.5,
                fbar=1.0, eps=1.0, gamma_t=PAPER_GAMMA_T)
_START = dict(xt=[1.0, 1.0])

SCENARIOS: dict[str, Scenario] = {
    "fig1": Scenario(
        key="fig1", title="Kinematic pursuer, law (7), sign switching",
        figures=(1, 2), loop="kinematic",
        options=dict(law=7, alpha=0.01, beta=2.0), initial=_START,
        paper={"note": "distance does not vanish; the paper attributes it "
                       "to chattering of the integrator"}),
    "fig3": Scenario(
        key="fig3", title="Dynamic pursuer, filter mu = 0.5",
        figures=(3, 4), loop="dynamic", options=dict(_DYNAMIC, mu=0.5),
        initial=_START,
        paper={"steady_state_distance": 0.06, "jbar_s": 8.0,
               "tracking_bound": 400.0}),
    "fig5": Scenario(
        key="fig5", title="Dynamic pursuer, filter mu = 0.1",
        figures=(5, 6), loop="dynamic", options=dict(_DYNAMIC, mu=0.1),
        initial=_START,
        paper={"steady_state_distance": 0.01, "jbar_s": 40.0,
               "ratio_to_fig3": 6.0}),
    "fig7": Scenario(
        key="fig7", title="Dynamic pursuer around an obstacle at [5, 5]",
        figures=(7, 8), loop="dynamic",
        options=dict(_DYNAMIC, mu=0.1, obstacles=[([5.0, 5.0], 50.0, 2.0)]),
        initial=dict(xt=[10.0, 10.0]), horizon=300.0, window=50.0,
        paper={"capture_within": 300.0}),
    "alpha10": Scenario(
        key="alpha10", title="Dynamic pursuer, alpha = 10 (quoted in words)",
        figures=(), loop="dynamic",
        options=dict(_DYNAMIC, mu=0.5, alpha=10.0), initial=_START,
        paper={"steady_state_distance_max": 0.0015, "tracking_bound": 0.4}),
}

FIGURE_SCENARIO = {1: "fig1", 2: "fig1", 3: "fig3", 4: "fig3", 5: "fig5",
                   6: "fig5", 7: "fig7", 8: "fig7"}


def get(key: str) -> Scenario:
    """Scenario by key, or raise listing the keys."""
    try:
        return SCENARIOS[key]
    except KeyError:
        raise ValueError(f"scenario {key!r} is not one of "
                         f"{sorted(SCENARIOS)}") from None
