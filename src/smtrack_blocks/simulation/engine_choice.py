"""Which engine answers first: what ``engine='auto'`` runs.

:func:`plan` decides per call, without compiling anything:

* an LTI system at the default method runs python-control's exact
  ``forced_response`` (method ``'exact'``, :mod:`smtrack_blocks.simulation.exact`);
* a diagram the compiled engine cannot take runs on python-control, with
  an :class:`EngineFallbackWarning` naming the
  block and why;
* a diagram whose kernel is loaded or in the disk cache, or one with
  switches to locate, runs compiled;
* a smooth diagram (no switch to locate) whose kernel would compile first
  runs python-control's RK45 at the compiled engine's default tolerances,
  which is the same method and step control at the same accuracy, for at
  most as long as the compile is predicted to take
  (:func:`predicted_compile_seconds`); if it is not done by then, the
  compiled engine takes over;
* a discrete-time diagram likewise, where its steps on python-control are
  predicted to take less than the compile.

``response.solver['choice']`` says which of these it was.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import control as ct
import numpy as np

from ..framework import diagram, numerics
from . import exact
from ..errors import EngineFallbackWarning

__all__ = ["ENGINES", "Plan", "plan", "choose_engine",
           "predicted_compile_seconds", "EngineFallbackWarning"]

ENGINES = ("auto", "python-control", "compiled")

# Seconds a diagram's first compile takes here, by its leaves (a fit to the
# paper's loops and small LTI diagrams; the docs' engines page has the
# measurements).  Only the order of magnitude matters: it is the time the
# python-control engine is given before the compiled engine takes over.
_COMPILE_BASE = 1.5
_COMPILE_PER_BLOCK = 0.6
_COMPILE_PER_LTI = 0.3


@dataclass
class Plan:
    """How one call runs.

    Attributes
    ----------
    engine : {'compiled', 'python-control'}
    method : str or None
        None: the engine's default (``numerics.DEFAULTS``).
    rtol, atol : float or None
        Tolerances that go with ``method`` (None: the engine's rule).
    budget : float or None
        Seconds the python-control run may take before the compiled engine
        takes over (None: no limit).
    choice : str
        Why, in words (``response.solver['choice']``).
    """

    engine: str
    method: str | None
    rtol: float | None = None
    atol: float | None = None
    budget: float | None = None
    choice: str = ""


def predicted_compile_seconds(graph) -> float:
    """Seconds the first compile of ``graph``'s kernel is predicted to take
    on this machine (see the module's constants)."""
    blocks = sum(leaf.kind == "block" for leaf in graph.leaves)
    return (_COMPILE_BASE + _COMPILE_PER_BLOCK * blocks
            + _COMPILE_PER_LTI * (len(graph.leaves) - blocks))


def _compiled_status(system):
    """``(status, None)`` if the compiled engine can take ``system`` (its
    :class:`~smtrack_blocks.compiled.engine.KernelStatus`), else
    ``(None, why)``."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return None, "numba is not installed (pip install " \
                     "'smtrack_blocks[fast]')"
    from ..compiled.integrators import c_library
    from ..compiled.engine import kernel_status
    from ..errors import UnsupportedBlockError

    try:
        status = kernel_status(system)
        if not status.graph.dt:
            c_library.library()
    except UnsupportedBlockError as err:
        where = f"block {err.block!r} " if err.block else ""
        return None, f"{where}{err.reason}"
    except diagram.AlgebraicLoopError as err:
        # python-control solves the loop at every evaluation; the kernel,
        # which evaluates in one pass, cannot
        return None, str(err)
    except c_library.IntegratorsMissing as err:
        return None, str(err)
    return status, None


def fall_back(system, why: str, stacklevel: int = 4) -> None:
    """The one-line :class:`EngineFallbackWarning` of ``engine='auto'``."""
    warnings.warn(f"engine='auto' runs {system.name!r} on python-control "
                  f"(slow): {why}", EngineFallbackWarning,
                  stacklevel=stacklevel)


def choose_engine(system, engine: str = "auto") -> str:
    """The engine ``engine='auto'`` means for ``system`` at the default
    method, found without compiling or running anything.

    ``'python-control'`` for an LTI system (its exact ``forced_response``)
    and for a diagram the compiled engine cannot take (with an
    :class:`EngineFallbackWarning` naming the block and why), else
    ``'compiled'``.  A smooth diagram whose kernel is not compiled yet may
    still answer on python-control first (see :func:`plan`).

    Parameters
    ----------
    system : control.InputOutputSystem
        The diagram.
    engine : {'auto', 'compiled', 'python-control'}
        Anything but ``'auto'`` is returned as it is.
    """
    if engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")
    if engine != "auto":
        return engine
    if exact.is_lti(system):
        return "python-control"
    status, why = _compiled_status(system)
    if status is None:
        fall_back(system, why)
        return "python-control"
    return "compiled"


def plan(system, engine: str, method: str | None, T: np.ndarray,
         discrete: bool, inputs_given: bool = False) -> Plan:
    """How ``simulate`` runs ``system`` (see the module doc).

    Parameters
    ----------
    system : control.InputOutputSystem
    engine : {'auto', 'compiled', 'python-control'}
    method : str or None
        The method asked for (None: the default).
    T : ndarray
        The evaluation times.
    discrete : bool
        ``system`` is a discrete-time diagram.
    inputs_given : bool
        Whether the run has external inputs other than zero (they change
        a discrete diagram's predicted cost only through its steps).
    """
    if method is not None and method.lower() == "exact":
        if not exact.exact_applies(system, T):
            raise ValueError(
                f"parameter 'method' = 'exact' needs an LTI system (a "
                f"StateSpace or an interconnect of them) and equally spaced "
                f"time points; {system.name!r} is "
                f"{type(system).__name__}")
        return Plan("python-control", "exact",
                    choice="exact: python-control's forced_response")
    if engine != "auto":
        return Plan(engine, method, choice=f"engine={engine!r} as asked")
    if method is None and exact.exact_applies(system, T):
        return Plan("python-control", "exact",
                    choice="auto: an LTI system, solved exactly by "
                           "python-control's forced_response")
    status, why = _compiled_status(system)
    if status is None:
        fall_back(system, why, stacklevel=5)
        return Plan("python-control", method,
                    choice=f"auto: python-control, since the compiled engine "
                           f"cannot take it ({why})")
    if status.state != "new" or method is not None:
        return Plan("compiled", method,
                    choice=f"auto: compiled (kernel {status.state})"
                    if method is None else "auto: compiled")
    compile_seconds = predicted_compile_seconds(status.graph)
    if discrete:
        steps = T.shape[0]
        seconds = steps * _seconds_per_step(system)
        if seconds < compile_seconds:
            return Plan("python-control", None,
                        choice=f"auto: python-control, its {steps} steps "
                               f"predicted to take {seconds:.2g} s, less than "
                               f"the compile ({compile_seconds:.2g} s)")
        return Plan("compiled", None, choice="auto: compiled (kernel new)")
    if status.events:
        return Plan("compiled", None,
                    choice="auto: compiled, to locate and handle its FMU "
                           "events")
    if status.switches:
        return Plan("compiled", None,
                    choice=f"auto: compiled, to locate its "
                           f"{status.switches} switch"
                           f"{'es' if status.switches > 1 else ''}")
    d_method, d_rtol, d_atol = numerics.DEFAULTS["compiled"]
    return Plan("python-control", d_method, d_rtol, d_atol,
                budget=compile_seconds,
                choice=f"auto: python-control's {d_method} at the compiled "
                       f"engine's tolerances (a smooth diagram), given the "
                       f"{compile_seconds:.2g} s its kernel's compile is "
                       f"predicted to take")


def _seconds_per_step(system) -> float:
    """Wall time of one python-control step of ``system`` (its state update
    and its outputs at the initial point, timed a few times)."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            sys = diagram.ordered(system) if isinstance(
                system, ct.InterconnectedSystem) else system
            x = np.zeros(sys.nstates)
            u = np.zeros(sys.ninputs)
            sys._update_params({})
            sys._rhs(0.0, x, u)
            start = time.perf_counter()
            for _ in range(5):
                sys._rhs(0.0, x, u)
                sys._out(0.0, x, u)
        except Exception:           # noqa: BLE001 - then compile
            return np.inf
    # python-control's own loop adds about as much again per step
    return 2.0 * (time.perf_counter() - start) / 5
