"""The compiled engine: :func:`compile` and :class:`CompiledSystem`."""

from __future__ import annotations

import contextlib
import hashlib
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import control as ct
import numpy as np

from ..framework.checks import check_window
from ..framework.numerics import OUTPUT_DT
from ..framework.translate.nlsys import raising_function
from .integrators import c_library, fixed_step
from .runtime.kernel_cache import (entry_cached, is_cached, load_kernel,
                                   quiet_first_class)
from .graph.fused_source import event_leaves, generate
from .graph.analysis import Graph, UnsupportedBlockError, analyse
from .runtime.compile_notice import compile_notice

__all__ = ["compile", "CompiledSystem", "simulate_compiled", "resolve_method",
           "input_table", "kernel_status", "KernelStatus", "structure_key"]

DEFAULT_DT = OUTPUT_DT            # one setting, numerics'
# scipy.integrate.solve_ivp's defaults, the python-control path's rule.
DEFAULT_RTOL, DEFAULT_ATOL = 1e-3, 1e-6
# Events kept per run in the switching record (all are counted).
MAX_EVENTS = 100_000
# the integrator library's status for a run an FMU ended (c_library.STATUS)
TERMINATED = 7


def resolve_method(method: str) -> str:
    """Kernel name of ``method``: 'rk4', 'heun', 'euler' (fixed step),
    'dopri5' or 'bs3' (adaptive, with located switching instants)."""
    if not isinstance(method, str):
        raise TypeError(f"parameter 'method' = {method!r} must be a string")
    key = method.lower()
    if key in fixed_step.FIXED:
        return key
    if key in fixed_step.ADAPTIVE:
        return fixed_step.ADAPTIVE[key]
    raise ValueError(
        f"parameter 'method' = {method!r} is not available in the compiled "
        f"engine, which has {list(fixed_step.FIXED)} (fixed step), 'RK45' "
        f"(Dormand-Prince 5(4)) and 'RK23' (Bogacki-Shampine 3(2)), both "
        f"adaptive with located switching instants; run other solve_ivp "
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
                 slices: list, nparams: int, setup_seconds: float,
                 switches=None):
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
        self.ninputs = system.ninputs
        self._slices = slices
        self.nparams = nparams
        self.switches = switches
        self._model = None
        self.compile_seconds = setup_seconds
        self.compile_log: dict[str, dict] = {}
        # the lane module (.batch_kernel), or why the diagram has none
        self._lane_state: dict = {}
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
    @property
    def packed_size(self) -> int:
        """Length of :meth:`pack`'s array for held (constant) inputs."""
        return self._default_packed.shape[0]

    def pack(self, params: Mapping | None = None,
             inputs: np.ndarray | None = None,
             memo: dict | None = None) -> np.ndarray:
        """Flat parameter array of the whole diagram.

        Every block packs its share with its own
        :meth:`~smtrack_blocks.framework.contract.BlockDefinition.pack` from the
        dictionary python-control would hand it, so the validation (and
        its messages) are the python-control engine's.  A diagram with
        external inputs gets their table after the parameters.

        Parameters
        ----------
        params : dict, optional
            Parameter overrides.
        inputs : ndarray, optional
            :func:`input_table` of the run's inputs (default: all zero).
        memo : dict, optional
            Blocks packed before, by their values: a batch passes one for
            all its rows, so a block whose parameters a row leaves as they
            were is not validated again (that was 1 ms per row of the
            Fig. 3 loop, a quarter of a 256-run lane batch).  It also keeps
            the diagram's parameter names and the values coerced so far,
            for the blocks a row does change.

        Raises
        ------
        ValueError
            For a name no block has, or a value breaking a block's rule.
        """
        from ..framework.arguments import _known_params, check_params

        known = coerced = None
        if memo is not None:
            if "known names" not in memo:
                memo["known names"] = _known_params(self.system)
                memo["coerced"] = {}
            known, coerced = memo["known names"], memo["coerced"]
        params = check_params(self.system, params, known)
        if self.ninputs and inputs is None:
            inputs = input_table(np.array([0.0, 1.0]),
                                 np.zeros((self.ninputs, 2)))
        table = inputs if self.ninputs else np.zeros(0)
        out = np.empty(max(self.nparams + table.shape[0], 1))
        for k, (leaf, sl) in enumerate(zip(self.graph.leaves, self._slices)):
            if sl is None:
                continue
            if memo is None:
                out[sl[0]:sl[1]] = leaf.definition.pack(
                    leaf.merged_params(params), owner=leaf.system.name)
                continue
            names = [spec.name for spec in leaf.definition.params]
            if params.keys().isdisjoint(names):
                key = (k, None)                # the block's own values
            else:
                key = (k, repr([np.asarray(params[name]).tolist()
                                if name in params else None
                                for name in names]))
            if key not in memo:
                memo[key] = leaf.definition.pack(leaf.merged_params(params),
                                                 owner=leaf.system.name,
                                                 coerced=coerced)
            out[sl[0]:sl[1]] = memo[key]
        out[self.nparams:self.nparams + table.shape[0]] = table
        return out

    # -- kernels ----------------------------------------------------------
    def _rebind(self, system, graph: Graph,
                seconds: float) -> "CompiledSystem":
        """This system's kernels for ``system``, of equal structure (its own
        labels and parameter defaults).  ``compile_log`` is shared: the
        kernels are."""
        other = CompiledSystem(system, graph, self.module, self.source_path,
                               self._slices, self.nparams, seconds,
                               self.switches)
        other._model = self.model
        other.compile_log = self.compile_log
        other._lane_state = self._lane_state
        return other

    def _unbound(self) -> "CompiledSystem":
        """A copy that keeps the kernels but no system (for the structure
        cache: it must not keep user systems alive)."""
        other = object.__new__(CompiledSystem)
        other.__dict__.update(self.__dict__)
        other.system = other.graph = other._default_packed = None
        other._model = self.model
        return other

    @property
    def model(self) -> "c_library.Model":
        """The diagram as the adaptive integrators take it (the C library's
        ``smt_model``: its evaluations' addresses, the switches' signal rows
        and mode slots, buffer sizes)."""
        if self._model is None:
            self._model = c_library.Model(self.module, self.switches)
        return self._model

    def kernel(self, name: str):
        """Entry point ``name``, ready to call.

        ``'_fixed_<method>'`` and ``'_batch_<method>'`` live in the
        diagram's generated module; their first use compiles (or loads
        from the disk cache) with a tiny problem, so compile time is
        measured apart from run time.  ``'adaptive_run'`` and
        ``'adaptive_batch'`` are the C library's one run and many runs
        (:func:`.adaptive.integrate`, :func:`.adaptive.run_rows`), built at
        install: nothing to compile.
        """
        if name == "adaptive_run":
            c_library.library()
            return c_library.integrate
        if name == "adaptive_batch":
            c_library.library()
            return c_library.run_rows
        func = getattr(self.module, name)
        if name not in self.compile_log:
            self._compile(name, name, func,
                          f"{name.lstrip('_')} for {self.name!r}")
        return func

    def _compile(self, key: str, name: str, func, what: str,
                 cached: bool | None = None) -> None:
        """Compile (or load) entry ``name`` with a tiny problem, under the
        compile notice ``what``, and log it in ``compile_log[key]``
        (``cached``: whether the disk cache has it; default: look in the
        kernel module's cache)."""
        start = time.perf_counter()
        if cached is None:
            cached = entry_cached(self.source_path, name)
        with compile_notice(what, cached=cached):
            self._warm(name, func)
        seconds = time.perf_counter() - start
        self.compile_seconds += seconds
        self.compile_log[key] = {
            "seconds": seconds,
            "cache_hits": int(sum(func.stats.cache_hits.values())),
            "cache_misses": int(sum(func.stats.cache_misses.values())),
        }

    @staticmethod
    def _lane_family(kind: str):
        """``(family, entry point)`` of the lanes of method ``kind``, or
        None for a method without lanes."""
        from .lanes.batch_kernel import LANE_METHODS

        if kind in LANE_METHODS:
            return "fixed", f"_batch_lanes_{kind}"
        if kind in c_library.METHODS:
            return "adaptive", "_batch_lanes_adaptive"
        return None

    def _lane_source(self, family: str, uniform: tuple) -> tuple:
        """Source and functions of the lane module (generated once per
        family and pattern of shared parameters)."""
        from .lanes.adaptive_groups import adaptive_lane_module
        from .lanes.batch_kernel import lane_module

        sources = self._lane_state.setdefault("sources", {})
        if (family, uniform) not in sources:
            make = lane_module if family == "fixed" else adaptive_lane_module
            sources[family, uniform] = make(self, uniform)
        return sources[family, uniform]

    def _uniform(self, uniform) -> tuple:
        return tuple(bool(flag) for flag in (
            uniform if uniform is not None else [False] * self.nparams))

    def lane_status(self, kind: str, uniform=None) -> str:
        """Whether the lanes of ``kind`` are ``'loaded'`` in this process,
        ``'cached'`` on disk, ``'new'`` (their first use compiles them) or
        ``'none'`` (the diagram or method has none), without compiling."""
        from .lanes.block_lanes import LaneUnsupported

        found = self._lane_family(kind)
        if found is None:
            return "none"
        family = found[0]
        uniform = self._uniform(uniform)
        state = self._lane_state
        if family in state.get("reasons", {}):
            return "none"
        if (family, uniform) in state.get("modules", {}):
            return "loaded"
        try:
            source, functions = self._lane_source(family, uniform)
        except LaneUnsupported as err:
            state.setdefault("reasons", {})[family] = str(err)
            return "none"
        return "cached" if is_cached(source, functions) else "new"

    def batch_kernel(self, kind: str, uniform=None):
        """The lane batch kernel of ``kind`` compiled, or None if the
        diagram has none (``lane_note`` says why).

        Fixed-step methods: :mod:`.batch_kernel`; the adaptive ones:
        :mod:`.adaptive_groups` (the signature of ``adaptive_batch``).
        ``uniform`` (one bool per packed parameter entry, default all
        False) marks the entries every run of the batch shares; each
        pattern is its own module (compiled once, then cached).
        """
        import hashlib

        import numba

        from .lanes.adaptive_groups import AdaptiveLanes
        from .lanes.block_lanes import LaneUnsupported

        found = self._lane_family(kind)
        if found is None:
            return None
        family, name = found
        uniform = self._uniform(uniform)
        state = self._lane_state
        if family in state.get("reasons", {}):
            return None
        modules = state.setdefault("modules", {})
        what = f"the lanes ({kind}) of {self.name!r}"
        loading = 0.0
        try:
            if (family, uniform) not in modules:
                source, functions = self._lane_source(family, uniform)
                # an adaptive group has an explicit signature (the model's
                # function types), so it compiles as the module loads
                start = time.perf_counter()
                with compile_notice(what, cached=is_cached(
                        source, functions)), quiet_first_class():
                    modules[family, uniform], _ = load_kernel(source,
                                                              functions)
                loading = time.perf_counter() - start
            module = modules[family, uniform]
            func = getattr(module, name) if family == "fixed" else \
                AdaptiveLanes(module, lambda: self.kernel("adaptive_batch"))
            pattern = hashlib.sha256(repr(uniform).encode()).hexdigest()[:8]
            key = f"{name} [{pattern}]"
            if key not in self.compile_log:
                cached = entry_cached(Path(module.__file__), name)
                with quiet_first_class():
                    self._compile(key, name, func, what, cached)
                self.compile_log[key]["seconds"] += loading
                self.compile_seconds += loading
        except LaneUnsupported as err:
            state.setdefault("reasons", {})[family] = str(err)
            return None
        except numba.core.errors.NumbaError as err:
            state.setdefault("reasons", {})[family] = \
                f"numba: {numba_reason(err)}"
            return None
        return func

    @property
    def lane_note(self) -> str | None:
        """Why the diagram runs its batches one run per thread instead of
        in lanes (None: it has lanes, or none were asked for).  When the
        fixed-step and the adaptive lanes were refused for different
        reasons, both, each named."""
        reasons = self._lane_state.get("reasons", {})
        if len(set(reasons.values())) > 1:
            return "; ".join(f"{family}-step lanes: {reasons[family]}"
                             for family in ("fixed", "adaptive"))
        return next(iter(reasons.values()), None)

    def _warm(self, name: str, func) -> None:
        # the tiny run calls FMU blocks too: from a freshly initialized state
        for leaf in self._prepared_leaves():
            leaf.system.initial_state()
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
            warnings.simplefilter("ignore")     # incl. numba's first-class
            if name.startswith("_fixed_"):
                func(0.0, DEFAULT_DT, DEFAULT_DT, 1, rec, x0, P, True,
                     np.zeros((2, nx)), np.zeros((2, max(ny, 1))), False, acc,
                     T, mi, mf, c_library.stop_flag_array())
            elif name.startswith("_events_"):
                func(0.0, DEFAULT_DT, DEFAULT_DT, 1, rec, x0, P, True,
                     np.zeros((2, nx)), np.zeros((2, max(ny, 1))), False, acc,
                     T, mi, mf, c_library.stop_flag_array(),
                     np.zeros((1, 3)), np.zeros(3, dtype=np.int64))
            elif name == "_batch_lanes_adaptive":
                func(0, self.model, T, x0[None, :], P[None, :], 1e-3, 1e-6,
                     np.inf, False, np.zeros((1, 0, 0)), np.zeros((1, 0, 0)),
                     mi, mf, nacc, np.zeros((1, 10)),
                     np.zeros(1, dtype=np.bool_),
                     np.zeros((1, 8), dtype=np.int64))
            elif name.startswith("_batch_"):
                func(0.0, DEFAULT_DT, DEFAULT_DT, 1, rec, x0[None, :],
                     P[None, :], False, np.zeros((1, 0, 0)),
                     np.zeros((1, 0, 0)), T, mi, mf, nacc, np.zeros((1, 10)),
                     np.zeros(1, dtype=np.bool_), c_library.stop_flag_array())
            else:
                raise KeyError(name)

    def _metric_spec(self, T, window, delta, s_tol, required=True):
        """Integer/float descriptions of the metrics (see metric_accumulators)."""
        labels = self.output_labels

        def rows(base):
            return [i for i, lab in enumerate(labels)
                    if lab.startswith(base + "[")]

        s_rows, u_rows = rows("s"), rows("u")
        # the switch whose own signal each s component is (-1: none)
        s_switch = [-1] * len(s_rows)
        for k, outs in enumerate(self.switches.output_rows
                                 if self.switches is not None else []):
            for j, row in enumerate(s_rows):
                if row in outs:
                    s_switch[j] = k
        if "distance" in labels:
            d_row = labels.index("distance")
        else:
            d_row = -1
        if required:
            if d_row < 0:
                raise ValueError(
                    f"system {self.name!r} has no output 'distance', which "
                    f"the batch metrics need (a loop of smtrack_blocks.paper.loops "
                    f"has it; without s[i] and u[i] outputs the figures of "
                    f"s and the control energy are NaN); its outputs are "
                    f"{labels}")
            check_window(window, float(T[-1] - T[0]),
                         horizon_name="the run's length")
        itail = int(np.flatnonzero(T >= T[-1] - window - 1e-12)[0])
        mi = np.array([itail, max(d_row, 0), len(s_rows), len(u_rows)]
                      + s_rows + u_rows + s_switch, dtype=np.int64)
        if not required and d_row < 0:
            mi[2] = mi[3] = 0
        mf = np.array([float(delta), float(s_tol)])
        return mi, mf

    # -- runs -------------------------------------------------------------
    def run(self, timepts, initial_state=None, params: Mapping | None = None,
            method: str | None = None, dt: float | None = None,
            rtol: float | None = None, atol: float | None = None,
            max_step: float | None = None, inputs=0.0
            ) -> ct.TimeResponseData:
        """One simulation.

        Parameters
        ----------
        timepts : float or array_like
            Horizon in seconds (the grid of spacing ``dt``) or increasing
            times (on the step grid for a fixed-step method).
        initial_state : array_like, optional
            Initial state (default zeros).
        params : dict, optional
            Parameter overrides (python-control's global names).
        method : {'RK45', 'RK23', 'rk4', 'heun', 'euler'}, optional
            Adaptive Dormand-Prince 5(4) / Bogacki-Shampine 3(2), which
            locate the switching instants (see :mod:`.c_library`) and whose
            output times are independent of their steps, or a fixed-step
            method with step ``dt``.  Default: ``numerics.DEFAULTS``.
        dt : float, optional
            Fixed step, or the spacing of a horizon's output grid (default
            1e-3 s).
        rtol, atol, max_step : float, optional
            Adaptive tolerances (default: ``numerics.DEFAULTS`` for the
            default method, solve_ivp's 1e-3, 1e-6 otherwise; no step
            limit).
        inputs : float or array_like
            External inputs as python-control's ``U``: a scalar for every
            input at all times, or values at ``timepts`` (shape
            ``(ninputs, len(timepts))``, or ``(len(timepts),)`` for one
            input), linearly interpolated between them.

        Returns
        -------
        control.TimeResponseData
            Same labels, shapes and ``params`` as
            ``ct.input_output_response(..., return_states=True)``.  Adaptive
            runs carry ``switching``, a
            :class:`~smtrack_blocks.framework.switchlog.SwitchLog`.
        """
        from ..framework import numerics
        from ..framework.arguments import (check_discrete_method,
                                           check_initial_state, check_inputs,
                                           discrete_times)

        if self.graph.dt:
            check_discrete_method(self.system, method)
            kind = fixed_step.DISCRETE
        else:
            method, rtol, atol = numerics.default_settings(
                "compiled", method, rtol, atol)
            kind = resolve_method(method)
        params = dict(params or {})
        x0 = check_initial_state(self.system, initial_state, params)
        if isinstance(timepts, _Validated):
            T = timepts
        elif kind == fixed_step.DISCRETE:
            T = discrete_times(timepts, self.system, dt)
        else:
            T = self.time_points(timepts, kind, dt)
        T = np.asarray(T, dtype=float)
        U = check_inputs(self.system, inputs, T)
        if self.ninputs and np.any(U != 0):
            P = self.pack(params, input_table(T, U))
        else:   # the defaults were packed (and checked) at construction
            P = self.pack(params) if params else self._default_packed
        nT = T.shape[0]
        acc = np.zeros(1)
        mi = np.zeros(4, dtype=np.int64)
        mf = np.zeros(2)
        if kind in c_library.METHODS:
            rtol, atol, max_step = _tolerances(rtol, atol, max_step)
            Xo, Yo, So, Lo, Ro = self._record_arrays(nT, True)
            EV = np.zeros((MAX_EVENTS, 3))
            info = np.zeros(8, dtype=np.int64)
            with quiet_first_class(), self.naming_raising_block():
                integrate = self.kernel("adaptive_run")
                self._prepare(params, float(T[0]), x0)   # after any warm-up
                status = integrate(
                    c_library.METHODS[kind], self.model, T, x0, P, rtol, atol,
                    max_step, True, Xo, Yo, So, Lo, Ro, False, acc, mi, mf,
                    EV, info)
            ok = status == 0
            message = None if ok else (
                f"compiled engine ({method}): {c_library.STATUS[int(status)]} "
                f"at t = {T[max(int(info[4]) - 1, 0)]:.6g}; rows after that "
                f"are NaN")
            ended = None
            if status == TERMINATED:
                ended = float(info[5:6].view(np.float64)[0])
                reached = int(info[4])
                T, U, Xo, Yo, So, Lo, Ro = _up_to(reached, T, U, Xo, Yo, So,
                                                  Lo, Ro)
                ok, message = True, self._termination_message(ended, T)
            response = self._response(T, Xo, Yo, U, params, ok, message)
            response.switching = self._switch_log(T, So, Lo, Ro, EV, info)
            response.terminated_at = ended
        else:
            Xo = np.zeros((nT, self.nstates))
            Yo = np.zeros((nT, max(self.noutputs, 1)))
            if kind == fixed_step.DISCRETE:
                h, rec = float(T[1] - T[0]), np.arange(nT, dtype=np.int64)
            else:
                h, rec = self._grid(T, dt)
            if event_leaves(self.graph):
                response = self._fixed_with_events(
                    kind, T, h, rec, x0, P, Xo, Yo, U, params, acc, mi, mf)
                ok, message = response.success, response.message
            else:
                integrate = self.kernel(f"_fixed_{kind}")
                self._prepare(params, float(T[0]), x0)   # after any warm-up
                with self.naming_raising_block():
                    ok = c_library.interruptible(
                        integrate, T[0], h, T[-1], int(rec[-1]), rec, x0, P,
                        True, Xo, Yo, False, acc, T, mi, mf,
                        c_library.stop_flag_array(), steps=int(rec[-1]))
                message = None if ok else (
                    "compiled engine: the state became non-finite; rows "
                    "after that are NaN")
                response = self._response(T, Xo, Yo, U, params, ok, message)
        # discontinuities of users' blocks the engine does not locate
        response.undeclared = list(self.switches.undeclared) \
            if self.switches is not None else []
        if not ok:
            logs = self._fmu_logs()
            if logs:
                message += f"; FMU log: {logs}"
            notes = [note for leaf in self._prepared_leaves()
                     if callable(getattr(leaf.system, "run_note", None))
                     and (note := leaf.system.run_note())]
            if notes:
                message += "; " + "; ".join(notes)
            elif self._prepared_leaves():
                message += (" (an FMU that asks to terminate or for event "
                            "handling, or an FMU integer or Enumeration "
                            "input given a value outside its type's range, "
                            "also stops the run; engine='python-control' "
                            "names it)")
            response.message = message
            warnings.warn(message, RuntimeWarning, stacklevel=2)
        return response

    def _fixed_with_events(self, kind, T, h, rec, x0, P, Xo, Yo, U, params,
                           acc, mi, mf) -> ct.TimeResponseData:
        """A fixed-step run of a diagram with FMU events: its steps cut at
        the events (``templates/fixed_step_events.py``)."""
        integrate = self.kernel(f"_events_{kind}")
        self._prepare(params, float(T[0]), x0)           # after any warm-up
        EV = np.zeros((MAX_EVENTS, 3))
        info = np.zeros(3, dtype=np.int64)
        with self.naming_raising_block():
            ended = c_library.interruptible(
                integrate, T[0], h, T[-1], int(rec[-1]), rec, x0, P, True,
                Xo, Yo, False, acc, T, mi, mf, c_library.stop_flag_array(),
                EV, info, steps=int(rec[-1]))
        status, reached = int(info[0]), int(info[2])
        ok = status == 0
        message = None if ok else (
            f"compiled engine ({kind}): {c_library.STATUS[status]} at "
            f"t = {ended:.6g}; rows after that are NaN")
        terminated = None
        if status == TERMINATED:
            terminated = float(ended)
            T, U, Xo, Yo = _up_to(reached, T, U, Xo, Yo)
            ok, message = True, self._termination_message(terminated, T)
        response = self._response(T, Xo, Yo, U, params, ok, message)
        response.switching = self._event_log(T, EV, int(info[1]))
        response.terminated_at = terminated
        return response

    def _event_log(self, T, EV, nevents: int):
        """A fixed-step run's log: its FMU events (its switches are not
        locked, so they have no values or events)."""
        from ..framework.switchlog import SwitchLog

        nT, ny = T.shape[0], self.noutputs
        kept = min(nevents, EV.shape[0])
        events = [(float(EV[j, 0]), c_library.FMU_EVENT_CAUSES[
            -1 - int(EV[j, 1])], c_library.EVENT_KINDS[int(EV[j, 2])])
            for j in range(kept)]
        return SwitchLog([], np.zeros((0, nT)), np.zeros((0, nT), bool),
                         events, nevents, np.zeros((ny, nT)),
                         np.zeros((ny, nT), bool), max(nT - 1, 0), 0)

    def _termination_message(self, ended: float, T) -> str:
        """What a run an FMU ended says: which block, when."""
        names = [self.graph.leaves[k].path for k in event_leaves(self.graph)]
        who = f"FMU block {names[0]!r}" if len(names) == 1 else \
            f"one of the FMU blocks {names}"
        return (f"{who} ended the simulation at t = {ended:.12g} "
                f"(terminateSimulation); the response ends at "
                f"t = {T[-1]:.12g}")

    @contextlib.contextmanager
    def naming_raising_block(self):
        """Within: a user's exception raised inside a kernel gets a note
        naming its block and function (the traceback's frame names only
        the rewritten copy)."""
        try:
            yield
        except Exception as err:
            # a parallel kernel's region sets the user's exception, then
            # numba reports a SystemError about it
            user = err.__context__ if isinstance(err, SystemError) and \
                isinstance(err.__context__, Exception) else err
            origin = raising_function(user)
            if origin is None or getattr(user, "_smtrack_named", False):
                raise
            kind, qualname = origin
            attribute = {"update": "updfcn", "output": "outfcn"}[kind]
            blocks = [leaf.path for leaf in self.graph.leaves
                      if getattr(getattr(leaf.system, attribute, None),
                                 "__qualname__", None) == qualname]
            where = f"block {blocks[0]!r}, " if len(blocks) == 1 else ""
            user.add_note(f"in {where}its {kind} function {qualname!r}, on "
                          f"the compiled engine; engine='python-control' "
                          f"names the time and state")
            user._smtrack_named = True
            if user is err:
                raise
            raise user from None

    def _prepared_leaves(self):
        return [leaf for leaf in self.graph.leaves if leaf.holds_instance]

    def _prepare(self, params: dict, t0: float, x0: np.ndarray) -> None:
        """Blocks with state outside the kernel (an FMU instance) start each
        run as python-control would start them."""
        for leaf in self._prepared_leaves():
            own = x0[leaf.state_offset:leaf.state_offset + leaf.nstates]
            leaf.system.prepare_run(leaf.merged_params(params), t0, own)
        # what an FMU logs from here on belongs to this run
        self._log_marks = {id(leaf.system): getattr(leaf.system,
                                                    "fmu_log_count", 0)
                           for leaf in self._prepared_leaves()}

    def _fmu_logs(self) -> list[str]:
        """The last messages the run's FMU blocks logged during it."""
        marks = getattr(self, "_log_marks", {})
        lines = []
        for leaf in self._prepared_leaves():
            since = getattr(leaf.system, "fmu_log_since", None)
            if since is not None:
                lines += since(marks.get(id(leaf.system), 0))[-3:]
        return lines

    def _record_arrays(self, nT: int, store: bool):
        """States, outputs, switch values, sliding flags and ripple."""
        nsw = len(self.switches) if self.switches is not None else 0
        rows = nT if store else 0
        ny = max(self.noutputs, 1)
        return (np.zeros((rows, self.nstates)), np.zeros((rows, ny)),
                np.zeros((rows if nsw else 0, max(nsw, 1))),
                np.zeros((rows if nsw else 0, max(nsw, 1)), dtype=np.bool_),
                np.zeros((rows if nsw else 0, ny)))

    def _switch_log(self, T, So, Lo, Ro, EV, info):
        from ..framework.switchlog import SwitchLog

        sw = self.switches
        nsw = len(sw)
        nT = T.shape[0]
        ny = self.noutputs
        # views, not copies: the arrays belong to this run only
        values = So[:, :nsw].T if nsw else np.zeros((0, nT))
        sliding = Lo[:, :nsw].T if nsw else np.zeros((0, nT), bool)
        ripple = Ro[:, :ny].T if nsw else np.zeros((ny, nT))
        out_sliding = np.zeros((ny, nT), dtype=bool)
        if sliding.any():
            for k, outs in enumerate(sw.output_rows):
                for i in outs:
                    out_sliding[i] |= sliding[k]
        kept = min(int(info[3]), EV.shape[0])

        def label(k: int) -> str:
            return sw.labels[k] if k >= 0 else \
                c_library.FMU_EVENT_CAUSES[-1 - k]

        events = [(float(EV[j, 0]), label(int(EV[j, 1])),
                   c_library.EVENT_KINDS[int(EV[j, 2])]) for j in range(kept)]
        return SwitchLog(list(sw.labels), values, sliding, events,
                         int(info[3]), ripple, out_sliding, int(info[1]),
                         int(info[2]))

    def time_points(self, timepts, kind: str, dt: float | None) -> np.ndarray:
        """Evaluation times from a horizon or an array (validated as by
        :func:`smtrack_blocks.framework.arguments.evaluation_times`)."""
        from ..framework.arguments import evaluation_times

        return evaluation_times(timepts, DEFAULT_DT if dt is None else dt,
                                kind)

    def _grid(self, T: np.ndarray, dt: float | None):
        """Step and the step index of every evaluation time (on the grid)."""
        h = float(DEFAULT_DT if dt is None else dt)
        return h, np.round((T - T[0]) / h).astype(np.int64)

    def _response(self, T, Xo, Yo, U, params, ok, message):
        sys = self.system
        return ct.TimeResponseData(
            T, Yo[:, :self.noutputs].T, Xo.T, U, params=params,
            issiso=sys.issiso(), output_labels=sys.output_labels,
            input_labels=sys.input_labels, state_labels=sys.state_labels,
            sysname=sys.name, title="Input/output response for " + sys.name,
            transpose=False, return_x=True, squeeze=None, success=bool(ok),
            message=message)


def _up_to(reached: int, T, U, *rows):
    """``T``, ``U`` and the record arrays ``rows`` up to the output times a
    run reached (a record without rows stays as it is)."""
    return (T[:reached], U[..., :reached],
            *(a[:reached] if a.shape[0] else a for a in rows))


def input_table(T: np.ndarray, U: np.ndarray) -> np.ndarray:
    """The kernel's table of external inputs: ``[m, T, U row by row]``.

    Parameters
    ----------
    T : ndarray, shape (m,)
        Increasing times (``m >= 2``).
    U : ndarray, shape (ninputs, m)
        Input values at ``T`` (linearly interpolated between them, as
        python-control does).
    """
    T = np.asarray(T, dtype=float)
    U = np.asarray(U, dtype=float).reshape(-1, T.shape[0])
    return np.concatenate([[float(T.shape[0])], T, U.ravel()])


def _nacc(mi: np.ndarray) -> int:
    from .integrators.metric_accumulators import ACC_FIXED

    return ACC_FIXED + int(mi[2])


def _tolerances(rtol, atol, max_step):
    from ..framework.arguments import check_tolerances

    rtol, atol, max_step = check_tolerances(rtol, atol, max_step)
    return (DEFAULT_RTOL if rtol is None else float(rtol),
            DEFAULT_ATOL if atol is None else float(atol),
            np.inf if max_step is None else float(max_step))


class _IndexOnlyParams:
    """``p`` as the fused kernel hands it to a block: a tuple, read by
    integer index only (see :mod:`smtrack_blocks.framework.contract`)."""

    def __init__(self, values: np.ndarray, where: str, block: str):
        self._values, self._where, self._block = values, where, block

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
            f"engine='python-control'", block=self._block,
            reason=f"{self._where.split(': ')[-1]} uses {what} (the "
                   f"kernel reads p by integer index only)")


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
                p = _IndexOnlyParams(packed, f"block {leaf.path!r}: {what}()",
                                    leaf.path)
                func(0.0, x, u, p, out)
                if np.isinf(out).any():
                    raise ValueError(
                        f"block {leaf.path!r}: {what}() must write exactly "
                        f"{size} values into its output buffer")


# Compiled systems by diagram structure (see _structure_key): a diagram
# built again, or built with other parameter defaults, reuses the kernels
# of an equal one instead of generating, hashing and warming them again.
# It holds copies bound to no system (CompiledSystem._unbound).
_STRUCTURES: "OrderedDict[str, CompiledSystem]" = OrderedDict()
# The systems simulate() used most recently, by id (each entry holds its
# system, so an id is not reused while cached).  Both are bounded: a session
# that builds many systems does not keep them all alive.
_COMPILED: "OrderedDict[int, tuple[object, CompiledSystem]]" = OrderedDict()
_COMPILED_MAX = 32


def _structure_key(graph: Graph) -> str:
    """Hash of everything the generated kernel depends on: each leaf's
    kernel functions (code and closure), structural constants, parameter
    sizes and switches, LTI matrices, and the connection maps.  Names and
    parameter defaults are not part of it."""
    from .runtime.jitting import function_fingerprint

    digest = hashlib.sha256()
    for leaf in graph.leaves:
        digest.update(f"{leaf.kind} {leaf.nstates} {leaf.ninputs} "
                      f"{leaf.noutputs} {leaf.feedthrough}".encode())
        if leaf.kind == "block":
            d = leaf.definition
            events = (d.events.indicators, d.events.handle) if d.events \
                else ()
            for func in (d.update, d.output, *(k for k, _ in d.surfaces),
                         *events):
                if func is not None:
                    digest.update(function_fingerprint(func).encode())
            digest.update(repr((d.config, d.switches, d.surface_labels, [
                spec.size for spec in d.params], d.events and (
                    d.events.count, d.events.step_calls, d.events.pending)
            )).encode())
        else:
            for M in (leaf.A, leaf.B, leaf.C, leaf.D):
                digest.update(np.ascontiguousarray(M).tobytes())
    for M in (graph.G, graph.H, graph.P, graph.Q):
        digest.update(repr(M.shape).encode())
        digest.update(np.ascontiguousarray(M).tobytes())
    digest.update(repr(graph.order).encode())
    digest.update(f"dt {graph.dt!r}".encode())     # a map, not a derivative
    return digest.hexdigest()


def _remember(table: OrderedDict, key, value) -> None:
    table[key] = value
    table.move_to_end(key)
    while len(table) > _COMPILED_MAX:
        table.popitem(last=False)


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
        Reusable; ``compile_seconds`` says what compiling cost.  A diagram
        equal in structure to one compiled before in this process (built
        again, or with other parameter defaults) reuses its kernels and
        costs about a millisecond; a second Python process loads them from
        the disk cache (see :mod:`.cache`).

    Raises
    ------
    UnsupportedBlockError
        For a subsystem the engine cannot fuse (named).
    AlgebraicLoopError
        For a cycle of feed-through blocks (named).
    """
    try:
        import numba
    except ImportError:
        raise ImportError("the compiled engine needs numba: install the "
                          "'fast' extra (pip install smtrack_blocks[fast]) "
                          "or use engine='python-control'") from None
    start = time.perf_counter()
    graph = analyse(system)
    key = _structure_key(graph)
    known = _STRUCTURES.get(key)
    if known is not None:
        _STRUCTURES.move_to_end(key)
        return known._rebind(system, graph, time.perf_counter() - start)
    generated, sizes = _generated(graph, key)
    if not graph.dt:      # a map needs no integrator
        c_library.library()
    blocks = len(graph.leaves)
    what = (f"the kernel of {system.name!r} ({blocks} "
            f"block{'s' if blocks != 1 else ''}, {graph.nstates} states)")
    loading = time.perf_counter()
    with compile_notice(what, cached=is_cached(generated.source,
                                               generated.functions)):
        try:
            module, path = load_kernel(generated.source, generated.functions)
        except numba.core.errors.NumbaError as err:
            raise numba_refusal(graph, sizes, err) from None
    compiled = CompiledSystem(system, graph, module, path,
                              generated.param_slices, generated.nparams,
                              time.perf_counter() - start,
                              generated.switches)
    # the evaluations are cfuncs of fixed signatures: compiled (or loaded)
    # as the module loads
    cfuncs = [module.eval_dx_c, module.eval_all_c, module.outputs_c]
    hits = sum(int(c.cache_hits) for c in cfuncs)
    compiled.compile_log["evaluations"] = {
        "seconds": time.perf_counter() - loading, "cache_hits": hits,
        "cache_misses": len(cfuncs) - hits}
    _remember(_STRUCTURES, key, compiled._unbound())
    return compiled


# Generated sources by structure key, for kernel_status() and compile():
# a diagram asked about and then compiled is analysed once.
_GENERATED: "OrderedDict[str, tuple]" = OrderedDict()


def _generated(graph: Graph, key: str) -> tuple:
    """The generated source of ``graph`` and its blocks' packed sizes."""
    hit = _GENERATED.get(key)
    if hit is not None:
        _GENERATED.move_to_end(key)
        return hit
    _check_kernels(graph)
    sizes = [None if leaf.kind != "block" else
             leaf.definition.pack(leaf.merged_params({}),
                                  owner=leaf.system.name).shape[0]
             for leaf in graph.leaves]
    hit = (generate(graph, sizes), sizes)
    _remember(_GENERATED, key, hit)
    return hit


@dataclass
class KernelStatus:
    """What compiling a diagram would cost, found without compiling.

    Attributes
    ----------
    state : {'loaded', 'cached', 'new'}
        Its kernel is loaded in this process, on disk (a load of a
        fraction of a second), or would compile now.
    graph : Graph
    switches : int
        Located switches of the diagram (0: a smooth right-hand side as
        far as the engine knows).
    events : int
        Blocks with events (Model Exchange FMUs whose states jump), which
        only the compiled engine stops at.
    """

    state: str
    graph: Graph
    switches: int
    events: int = 0


def structure_key(system) -> str:
    """Hash of what ``system``'s kernel depends on: two diagrams with equal
    keys share one kernel (see :func:`compile`)."""
    return _structure_key(analyse(system))


def kernel_status(system) -> KernelStatus:
    """Whether ``system``'s kernel is loaded, cached or new (no compiling).

    Raises
    ------
    UnsupportedBlockError, AlgebraicLoopError
        For what the compiled engine cannot take (as :func:`compile`).
    """
    hit = _COMPILED.get(id(system))
    graph = analyse(system)
    key = _structure_key(graph)
    generated, _ = _generated(graph, key)
    nsw = len(generated.switches)
    nev = len(event_leaves(graph))
    if (hit is not None and hit[0] is system) or key in _STRUCTURES:
        return KernelStatus("loaded", graph, nsw, nev)
    state = "cached" if is_cached(generated.source,
                                  generated.functions) else "new"
    return KernelStatus(state, graph, nsw, nev)


def numba_reason(err: Exception) -> str:
    """numba's reason for refusing a function, in one line (its message
    is a page of pipeline stages and source excerpts)."""
    import re

    skip = ("Failed in ", "- Resolution failure", "During:", "File ",
            "Enable logging", "This error", "No implementation of",
            "There are", "^", "- Of which", "raised from")
    for line in re.sub(r"\x1b\[[0-9;]*m", "", str(err)).splitlines():
        line = line.strip()
        if line and not line.startswith(skip) and not line.startswith(">"):
            return line.rstrip(":")
    return type(err).__name__


def numba_refusal(graph: Graph, sizes: list, err: Exception
                  ) -> UnsupportedBlockError:
    """Name the block and function numba refused, with numba's reason.

    The fused kernel fails as a whole; each block function is compiled
    alone (with the types the kernel gives it) to find the one at fault.
    """
    import numba
    from numba import types

    from .runtime.jitting import jitted

    array = types.float64[::1]
    for leaf, size in zip(graph.leaves, sizes):
        if leaf.kind != "block":
            continue
        p_type = types.UniTuple(types.float64, size) if size else \
            types.Tuple(())
        for what in ("output", "update"):
            func = getattr(leaf.definition, what)
            if func is None:
                continue
            try:
                jitted(func).compile((types.float64, array, array, p_type,
                                      array))
            except numba.core.errors.NumbaError as one:
                reason = numba_reason(one)
                named = getattr(func, "user_function", func)
                name = getattr(named, "__qualname__", repr(named))
                return UnsupportedBlockError(
                    f"block {leaf.path!r}: numba cannot compile its {what}() "
                    f"function {name!r}: {reason}. Write it in the numpy "
                    f"subset numba compiles, or run the diagram with "
                    f"engine='python-control'", block=leaf.path,
                    reason=f"numba cannot compile {what}() {name!r}: "
                           f"{reason}")
    reason = numba_reason(err)
    return UnsupportedBlockError(
        f"numba cannot compile the fused kernel of {graph.system.name!r}: "
        f"{reason}; run it with engine='python-control'",
        block=graph.system.name, reason=f"numba: {reason}")


def compiled_for(system) -> CompiledSystem:
    """:func:`compile` once per system object (reused by simulate)."""
    hit = _COMPILED.get(id(system))
    if hit is not None and hit[0] is system:
        _COMPILED.move_to_end(id(system))
        return hit[1]
    compiled = compile(system)
    _remember(_COMPILED, id(system), (system, compiled))
    return compiled


def simulate_compiled(system, T, x0, params=None, *, method: str | None = None,
                      dt: float | None = None, rtol: float | None = None,
                      atol: float | None = None, max_step: float | None = None,
                      inputs=0.0) -> ct.TimeResponseData:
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
    method, dt, rtol, atol, max_step, inputs
        See :meth:`CompiledSystem.run`.
    """
    compiled = system if isinstance(system, CompiledSystem) else \
        compiled_for(system)
    # simulate() has validated T: mark it so that run() does not again
    return compiled.run(np.asarray(T, dtype=float).view(_Validated), x0,
                        params, method=method, dt=dt, rtol=rtol, atol=atol,
                        max_step=max_step, inputs=inputs)


class _Validated(np.ndarray):
    """Evaluation times already checked by ``simulate``."""
