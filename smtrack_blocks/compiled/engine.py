"""The compiled engine: :func:`compile` and :class:`CompiledSystem`."""

from __future__ import annotations

import time
import warnings
from collections import OrderedDict
from pathlib import Path
from typing import Mapping

import control as ct
import numpy as np

from . import integrators
from .cache import load_kernel
from .codegen import generate
from .graph import Graph, UnsupportedBlockError, analyse

__all__ = ["compile", "CompiledSystem", "simulate_compiled", "resolve_method"]

DEFAULT_DT = 1e-3
# scipy.integrate.solve_ivp's defaults, the python-control path's rule.
DEFAULT_RTOL, DEFAULT_ATOL = 1e-3, 1e-6


def resolve_method(method: str) -> str:
    """Kernel name of ``method`` ('rk4', 'heun', 'euler' or 'dopri5')."""
    if not isinstance(method, str):
        raise TypeError(f"parameter 'method' = {method!r} must be a string")
    key = method.lower()
    if key in integrators.FIXED:
        return key
    if key in integrators.ADAPTIVE:
        return integrators.ADAPTIVE[key]
    raise ValueError(
        f"parameter 'method' = {method!r} is not available in the compiled "
        f"engine, which has {list(integrators.FIXED)} (fixed step) and "
        f"'RK45' (Dormand-Prince 5(4), adaptive); run other solve_ivp "
        f"methods with engine='python-control'")


class CompiledSystem:
    """A diagram fused into one numba kernel; run it many times.

    Create it with :func:`compile`.

    Attributes
    ----------
    system : control.InputOutputSystem
        The diagram it was compiled from.
    graph : Graph
        Leaves, maps and evaluation order (see :mod:`.graph`).
    compile_seconds : float
        Wall time spent generating, loading and JIT-compiling (or loading
        from the disk cache) so far; grows when an integrator is first used.
    compile_log : dict
        Per kernel entry point: ``{'seconds', 'cache_hits',
        'cache_misses'}``; ``cache_hits > 0`` means numba loaded it from
        the disk cache instead of compiling.
    source_path : pathlib.Path
        The generated module (in :func:`.cache.cache_dir`).
    """

    def __init__(self, system, graph: Graph, module, path: Path,
                 slices: list, nparams: int, setup_seconds: float):
        self.system = system
        self.graph = graph
        self.module = module
        self.source_path = path
        self.name = system.name
        self.nstates = system.nstates
        self.noutputs = system.noutputs
        self.output_labels = list(system.output_labels)
        self.state_labels = list(system.state_labels)
        self.input_labels = list(system.input_labels)
        self._slices = slices
        self.nparams = nparams
        self.compile_seconds = setup_seconds
        self.compile_log: dict[str, dict] = {}
        self._default_packed = self.pack({})

    def __repr__(self):
        return (f"<CompiledSystem {self.name!r}: {len(self.graph.leaves)} "
                f"blocks, {self.nstates} states, compiled in "
                f"{self.compile_seconds:.2f} s>")

    @property
    def cache_hit(self) -> bool:
        """True if every kernel used so far came from the disk cache."""
        return bool(self.compile_log) and all(
            entry["cache_hits"] > 0 and entry["cache_misses"] == 0
            for entry in self.compile_log.values())

    # -- parameters -------------------------------------------------------
    def pack(self, params: Mapping | None = None) -> np.ndarray:
        """Flat parameter array of the whole diagram.

        Every block packs its share with its own
        :meth:`~smtrack_blocks.contract.BlockDefinition.pack` from the
        dictionary python-control would hand it, so the validation (and
        its messages) are the python-control engine's.

        Raises
        ------
        ValueError
            For a name no block has, or a value breaking a block's rule.
        """
        from ..simulate import check_params

        params = check_params(self.system, params)
        out = np.empty(max(self.nparams, 1))
        for leaf, sl in zip(self.graph.leaves, self._slices):
            if sl is None:
                continue
            out[sl[0]:sl[1]] = leaf.definition.pack(
                leaf.merged_params(params), owner=leaf.system.name)
        return out

    # -- kernels ----------------------------------------------------------
    def kernel(self, name: str):
        """Entry point ``name`` of the generated module, compiled.

        The first use compiles (or loads from the disk cache) with a tiny
        problem, so compile time is measured apart from run time.
        """
        func = getattr(self.module, name)
        if name in self.compile_log:
            return func
        start = time.perf_counter()
        self._warm(name, func)
        seconds = time.perf_counter() - start
        self.compile_seconds += seconds
        self.compile_log[name] = {
            "seconds": seconds,
            "cache_hits": int(sum(func.stats.cache_hits.values())),
            "cache_misses": int(sum(func.stats.cache_misses.values())),
        }
        return func

    def _warm(self, name: str, func) -> None:
        nx, ny = self.nstates, self.noutputs
        x0 = np.zeros(nx)
        P = self._default_packed
        mi, mf = self._metric_spec(np.array([0.0, DEFAULT_DT]), 1.0, 0.1,
                                   1e-2, required=False)
        nacc = _nacc(mi)
        acc = np.zeros(nacc)
        T = np.array([0.0, DEFAULT_DT])
        rec = np.array([0, 1], dtype=np.int64)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            if name.startswith("_fixed_"):
                func(0.0, DEFAULT_DT, DEFAULT_DT, 1, rec, x0, P, True,
                     np.zeros((2, nx)), np.zeros((2, max(ny, 1))), False, acc,
                     T, mi, mf)
            elif name == "_dopri5":
                func(T, x0, P, 1e-3, 1e-6, np.inf, True, np.zeros((2, nx)),
                     np.zeros((2, max(ny, 1))), False, acc, mi, mf)
            elif name.startswith("_batch_"):
                func(0.0, DEFAULT_DT, DEFAULT_DT, 1, rec, x0[None, :],
                     P[None, :], False, np.zeros((1, 0, 0)),
                     np.zeros((1, 0, 0)), T, mi, mf, nacc, np.zeros((1, 8)),
                     np.zeros(1, dtype=np.bool_))
            else:
                raise KeyError(name)

    def _metric_spec(self, T, window, delta, s_tol, required=True):
        """Integer/float descriptions of the metrics (see metrics_kernel)."""
        labels = self.output_labels

        def rows(base):
            return [i for i, lab in enumerate(labels)
                    if lab.startswith(base + "[")]

        s_rows, u_rows = rows("s"), rows("u")
        if "distance" in labels:
            d_row = labels.index("distance")
        else:
            d_row = -1
        if required:
            missing = [name for name, ok in (("distance", d_row >= 0),
                                             ("s[i]", bool(s_rows)),
                                             ("u[i]", bool(u_rows))) if not ok]
            if missing:
                raise ValueError(
                    f"system {self.name!r} lacks output(s) {missing} that the "
                    f"batch metrics need (a loop of smtrack_blocks.loops has "
                    f"them); its outputs are {labels}")
            if not (np.isfinite(window) and window > 0):
                raise ValueError(f"parameter 'window' = {window!r} must be "
                                 f"finite and > 0")
        itail = int(np.flatnonzero(T >= T[-1] - window - 1e-12)[0])
        mi = np.array([itail, max(d_row, 0), len(s_rows), len(u_rows)]
                      + s_rows + u_rows, dtype=np.int64)
        if not required and d_row < 0:
            mi[2] = mi[3] = 0
        mf = np.array([float(delta), float(s_tol)])
        return mi, mf

    # -- runs -------------------------------------------------------------
    def run(self, timepts, initial_state=None, params: Mapping | None = None,
            method: str = "rk4", dt: float | None = None,
            rtol: float | None = None, atol: float | None = None,
            max_step: float | None = None) -> ct.TimeResponseData:
        """One simulation.

        Parameters
        ----------
        timepts : float or array_like
            Horizon in seconds (the step grid is used) or increasing times
            (on the step grid for a fixed-step method).
        initial_state : array_like, optional
            Initial state (default zeros).
        params : dict, optional
            Parameter overrides (python-control's global names).
        method : {'rk4', 'heun', 'euler', 'RK45'}
            Fixed-step method with step ``dt``, or adaptive Dormand-Prince.
        dt : float, optional
            Fixed step (default 1e-3 s).
        rtol, atol, max_step : float, optional
            Adaptive tolerances (defaults: solve_ivp's 1e-3, 1e-6, inf).

        Returns
        -------
        control.TimeResponseData
            Same labels, shapes and ``params`` as
            ``ct.input_output_response(..., return_states=True)``.  External
            inputs, if the diagram has any, are held at zero.
        """
        from ..simulate import check_initial_state

        kind = resolve_method(method)
        params = dict(params or {})
        P = self.pack(params)
        x0 = check_initial_state(self.system, initial_state)
        T = self.time_points(timepts, kind, dt)
        nT = T.shape[0]
        Xo = np.zeros((nT, self.nstates))
        Yo = np.zeros((nT, max(self.noutputs, 1)))
        acc = np.zeros(1)
        mi = np.zeros(4, dtype=np.int64)
        mf = np.zeros(2)
        if kind == "dopri5":
            rtol, atol, max_step = _tolerances(rtol, atol, max_step)
            ok = self.kernel("_dopri5")(T, x0, P, rtol, atol, max_step, True,
                                        Xo, Yo, False, acc, mi, mf)
        else:
            h, rec = self._grid(T, dt)
            ok = self.kernel(f"_fixed_{kind}")(
                T[0], h, T[-1], int(rec[-1]), rec, x0, P, True, Xo, Yo, False,
                acc, T, mi, mf)
        message = None if ok else (
            "compiled engine: the state became non-finite (or the adaptive "
            "step fell below the spacing of floating-point numbers); rows "
            "after that are NaN")
        if not ok:
            warnings.warn(message, RuntimeWarning, stacklevel=2)
        return self._response(T, Xo, Yo, params, ok, message)

    def time_points(self, timepts, kind: str, dt: float | None) -> np.ndarray:
        """Evaluation times from a horizon or an array (validated as by
        :func:`smtrack_blocks.simulate.evaluation_times`)."""
        from ..simulate import evaluation_times

        return evaluation_times(timepts, DEFAULT_DT if dt is None else dt,
                                kind)

    def _grid(self, T: np.ndarray, dt: float | None):
        """Step and the step index of every evaluation time (on the grid)."""
        h = float(DEFAULT_DT if dt is None else dt)
        return h, np.round((T - T[0]) / h).astype(np.int64)

    def _response(self, T, Xo, Yo, params, ok, message):
        sys = self.system
        return ct.TimeResponseData(
            T, Yo[:, :self.noutputs].T, Xo.T,
            np.zeros((sys.ninputs, T.shape[0])), params=params,
            issiso=sys.issiso(), output_labels=sys.output_labels,
            input_labels=sys.input_labels, state_labels=sys.state_labels,
            sysname=sys.name, title="Input/output response for " + sys.name,
            transpose=False, return_x=True, squeeze=None, success=bool(ok),
            message=message)


def _nacc(mi: np.ndarray) -> int:
    from .metrics_kernel import ACC_FIXED

    return ACC_FIXED + int(mi[2])


def _tolerances(rtol, atol, max_step):
    rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    max_step = np.inf if max_step is None else max_step
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not (np.isscalar(value) and np.isfinite(value) and value > 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be a "
                             f"finite number > 0")
    if not (np.isscalar(max_step) and max_step > 0):
        raise ValueError(f"parameter 'max_step' = {max_step!r} must be > 0")
    return float(rtol), float(atol), float(max_step)


class _IndexOnlyParams:
    """``p`` as the fused kernel hands it to a block: a tuple, read by
    integer index only (see :mod:`smtrack_blocks.contract`)."""

    def __init__(self, values: np.ndarray, where: str):
        self._values, self._where = values, where

    def __len__(self):
        return len(self._values)

    def __getitem__(self, index):
        if isinstance(index, (int, np.integer)) and not isinstance(index, bool):
            return self._values[index]
        raise self._refuse(f"p[{index!r}]")

    def __array__(self, *args, **kwargs):
        raise self._refuse("an array operation on p")

    def _refuse(self, what: str) -> UnsupportedBlockError:
        return UnsupportedBlockError(
            f"{self._where} uses {what}; the compiled engine passes p to "
            f"kernels as a tuple, read by integer index only (p[j]). Index "
            f"p element by element, or run this diagram with "
            f"engine='python-control'")


def _check_kernels(graph: Graph) -> None:
    """Call every block's plain functions once: wrong lengths and
    parameters read other than by index fail here, by name."""
    for leaf in graph.leaves:
        if leaf.kind != "block":
            continue
        d = leaf.definition
        packed = d.pack(leaf.merged_params({}), owner=leaf.system.name)
        x, u = np.zeros(leaf.nstates), np.zeros(leaf.ninputs)
        with np.errstate(all="ignore"):
            checks = [("output", d.output, leaf.noutputs)]
            if leaf.nstates:
                if d.update is None:
                    raise ValueError(f"block {leaf.path!r} has states but no "
                                     f"update function")
                checks.append(("update", d.update, leaf.nstates))
            for what, func, size in checks:
                # A kernel that leaves an entry unwritten is caught here,
                # not as garbage in the fused kernel.
                out = np.full(size, np.inf)
                p = _IndexOnlyParams(packed, f"block {leaf.path!r}: {what}()")
                func(0.0, x, u, p, out)
                if np.isinf(out).any():
                    raise ValueError(
                        f"block {leaf.path!r}: {what}() must write exactly "
                        f"{size} values into its output buffer")


# The systems simulate() compiled most recently, by id (each entry holds its
# system, so an id is not reused while cached).  Bounded: a session that
# builds many systems does not keep them all alive.
_COMPILED: "OrderedDict[int, tuple[object, CompiledSystem]]" = OrderedDict()
_COMPILED_MAX = 32


def compile(system) -> CompiledSystem:  # noqa: A001 - the public name
    """Fuse a diagram into one numba kernel.

    Parameters
    ----------
    system : control.InputOutputSystem
        A ``ct.interconnect`` of this project's blocks, python-control
        ``StateSpace``/``TransferFunction`` systems, static gains and
        summing junctions (nested interconnects are flattened), or one such
        system.

    Returns
    -------
    CompiledSystem
        Reusable; ``compile_seconds`` says what compiling cost (a second
        Python process loads the kernel from the disk cache, see
        :mod:`.cache`).

    Raises
    ------
    UnsupportedBlockError
        For a subsystem the engine cannot fuse (named).
    AlgebraicLoopError
        For a cycle of feed-through blocks (named).
    """
    try:
        import numba  # noqa: F401
    except ImportError:
        raise ImportError("the compiled engine needs numba: install the "
                          "'fast' extra (pip install smtrack_blocks[fast]) "
                          "or use engine='python-control'") from None
    start = time.perf_counter()
    graph = analyse(system)
    _check_kernels(graph)
    sizes = [None if leaf.kind != "block" else
             leaf.definition.pack(leaf.merged_params({}),
                                  owner=leaf.system.name).shape[0]
             for leaf in graph.leaves]
    generated = generate(graph, sizes)
    module, path = load_kernel(generated.source, generated.functions)
    compiled = CompiledSystem(system, graph, module, path,
                              generated.param_slices, generated.nparams,
                              time.perf_counter() - start)
    compiled.kernel("_fixed_rk4")     # the default method, compiled eagerly
    return compiled


def compiled_for(system) -> CompiledSystem:
    """:func:`compile` once per system object (reused by simulate)."""
    hit = _COMPILED.get(id(system))
    if hit is not None and hit[0] is system:
        _COMPILED.move_to_end(id(system))
        return hit[1]
    compiled = compile(system)
    _COMPILED[id(system)] = (system, compiled)
    while len(_COMPILED) > _COMPILED_MAX:
        _COMPILED.popitem(last=False)
    return compiled


def simulate_compiled(system, T, x0, params=None, *, method: str = "rk4",
                      dt: float | None = None, rtol: float | None = None,
                      atol: float | None = None,
                      max_step: float | None = None) -> ct.TimeResponseData:
    """Engine ``'compiled'`` of :func:`smtrack_blocks.simulate`.

    Parameters
    ----------
    system : control.InputOutputSystem or CompiledSystem
        The diagram (compiled once per object and reused).
    T : array_like
        Evaluation times (on the ``dt`` grid for fixed-step methods).
    x0 : array_like
        Initial state.
    params : dict, optional
        Parameter overrides.
    method, dt, rtol, atol, max_step
        See :meth:`CompiledSystem.run`.
    """
    compiled = system if isinstance(system, CompiledSystem) else \
        compiled_for(system)
    return compiled.run(T, x0, params, method=method, dt=dt, rtol=rtol,
                        atol=atol, max_step=max_step)
