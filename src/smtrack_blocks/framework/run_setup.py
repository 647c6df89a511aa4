"""A run described by an object of its own, such as one of the paper's
scenarios: what the simulation front doors take in place of a system."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["RunSetup", "run_setup_of"]


@dataclass(frozen=True)
class RunSetup:
    """Everything a front door needs to run a described set-up.

    Parameters
    ----------
    system : control.InputOutputSystem
        The system to simulate.
    initial_state : array_like
        Its initial state.
    horizon : float
        Simulated time, seconds.
    dt : float
        Default output spacing (or fixed step), seconds.
    window : float
        Steady-state window at the end, seconds.
    params : dict
        Parameter overrides applied when simulated.
    """

    system: Any
    initial_state: Any
    horizon: float
    dt: float
    window: float
    params: Mapping = field(default_factory=dict)


def run_setup_of(obj) -> RunSetup | None:
    """``obj.run_setup()`` if ``obj`` describes a run, else None.

    Any object with a ``run_setup()`` method returning a :class:`RunSetup`
    can be passed to ``simulate`` and ``simulate_batch`` in place of a
    system (the paper's :class:`~smtrack_blocks.paper.scenarios.Scenario`
    does).
    """
    method = getattr(obj, "run_setup", None)
    if not callable(method):
        return None
    setup = method()
    if not isinstance(setup, RunSetup):
        raise TypeError(f"{type(obj).__name__}.run_setup() returned "
                        f"{setup!r}; it must return a RunSetup")
    return setup
