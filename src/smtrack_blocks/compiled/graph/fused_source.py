"""Source of the fused kernel of one diagram.

The generated module holds ``_eval(t, x, P, Y, U, dx)``, which computes
every leaf output ``Y``, every leaf input ``U`` and the state derivative
``dx`` in the order of :mod:`.graph`, and ``_eval_dx``, the same restricted
to the leaves a state derivative depends on (for the inner stages of a
step), by calling the blocks' own kernel
functions (one definition, see :mod:`smtrack_blocks.framework.contract`) and inline
arithmetic for LTI leaves; ``_outputs(Y, yo)`` maps ``Y`` to the diagram
outputs.  ``P`` is the tuple ``_param_tuple`` builds from the packed
parameters once per run, and both evaluations are inlined into the
integrators.  The fixed-step integrators of
:mod:`..integrators.fixed_step` and the metric accumulators of :mod:`..integrators.metric_accumulators`
are appended, so that one file holds everything numba caches for the
diagram.  ``eval_dx_c``, ``eval_all_c`` and ``outputs_c`` are the same
evaluations as C functions (numba ``cfunc``, every array a pointer): the
adaptive integrators of :mod:`.c_library`, a C library built at install,
call them through their addresses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import templates
from ..integrators import (fixed_step,
                           metric_accumulators)
from . import switch_signals
from .analysis import Graph

__all__ = ["Generated", "generate", "evaluation_plan", "evaluation_plans",
           "leaf_evaluation"]


@dataclass
class Generated:
    """Source text plus what it needs injected into its namespace."""

    source: str
    functions: dict        # name in source -> plain Python kernel function
    param_slices: list     # per leaf: (start, stop) in P, or None
    nparams: int
    switches: switch_signals.Switches


def _num(value: float) -> str:
    return repr(float(value))


def _linear(terms) -> str:
    """``sum g * name`` with exact literals; '0.0' when empty."""
    parts = []
    for gain, name in terms:
        if gain == 0:
            continue
        if gain == 1:
            parts.append(name)
        elif gain == -1:
            parts.append(f"-{name}")
        else:
            parts.append(f"{_num(gain)} * {name}")
    if not parts:
        return "0.0"
    text = parts[0]
    for part in parts[1:]:
        text += f" - {part[1:]}" if part.startswith("-") else f" + {part}"
    return text


def _signal_terms(gains_y, gains_u, external: int, lane: str = "",
                  signal=None) -> str:
    """``sum G Y + H u`` over the leaf outputs and the diagram's external
    inputs, which sit in ``Y`` after the leaf outputs (from ``external``).
    ``lane`` follows each row index (``', l'`` in the lane kernel);
    ``signal`` (row -> text, default ``Y[row<lane>]``) names the entries
    otherwise (the fused lane body keeps them in locals)."""
    signal = signal or (lambda row: f"Y[{row}{lane}]")
    terms = [(gains_y[c], signal(c)) for c in np.flatnonzero(gains_y)]
    terms += [(gains_u[j], signal(external + j))
              for j in np.flatnonzero(gains_u)]
    return _linear(terms)


def _lti_row(leaf, M, N, i: int, states: str = "x", lane: str = "",
             inputs=None) -> str:
    """Row ``i`` of ``M x + N u`` of an LTI leaf (its states in ``states``,
    its inputs in ``U``); ``lane`` as in :func:`_signal_terms`, ``inputs``
    (row -> text, default ``U[row<lane>]``) as its ``signal``."""
    inputs = inputs or (lambda row: f"U[{row}{lane}]")
    terms = [(M[i, j], f"{states}[{leaf.state_offset + j}{lane}]")
             for j in range(M.shape[1])]
    terms += [(N[i, j], inputs(leaf.input_offset + j))
              for j in range(N.shape[1])]
    return _linear(terms)


def leaf_evaluation(leaf, step: str):
    """What step ``'outputs'`` or ``'update'`` of an evaluation plan
    computes for ``leaf``, for the lane renderers: ``(which, offset,
    matrices)`` with ``which`` the kernel (``'output'``/``'update'``),
    ``offset`` the row of its first output (in Y) or state derivative, and
    ``matrices`` ``(C, D)`` or ``(A, B)`` for an LTI leaf, else None; None
    for the outputs of a leaf that has none."""
    if step == "outputs":
        if not leaf.noutputs:
            return None
        lti = (leaf.C, leaf.D) if leaf.kind == "lti" else None
        return "output", leaf.output_offset, lti
    lti = (leaf.A, leaf.B) if leaf.kind == "lti" else None
    return "update", leaf.state_offset, lti


def _assign_inputs(graph: Graph, leaf, lines: list[str], external: int
                   ) -> None:
    for i in range(leaf.ninputs):
        row = leaf.input_offset + i
        expr = _signal_terms(graph.G[row], graph.H[row], external)
        lines.append(f"    U[{row}] = {expr}")


# _inputs_at: a diagram's external inputs at t, interpolated as
# python-control's input_output_response does
_INPUTS_AT = "\n" + templates.text("input_interpolation")


def _sl(start: int, size: int) -> str:
    return f"{start}:{start + size}"


def evaluation_plan(graph: Graph, keep: set[int],
                    derivatives: bool = True,
                    surfaced: frozenset = frozenset(),
                    indicated: frozenset = frozenset()) -> list[tuple]:
    """What one evaluation of ``graph`` does, in order: ``(step, leaf)``
    with step ``'outputs'``, ``'inputs'`` (assign a leaf's inputs),
    ``'surfaces'`` (the switching functions of a leaf in ``surfaced``,
    after its inputs), ``'indicators'`` (the event indicators of a leaf
    in ``indicated``, after them), ``'update'`` (its state derivative),
    ``'external'`` (the diagram's inputs at t) or ``'comment'`` (leaf: the
    text).  Both the scalar kernel and the lane kernel (:mod:`.batch_kernel`)
    are rendered from it.
    """
    plan: list[tuple] = []
    if graph.ninputs:
        plan += [("comment", "the diagram's external inputs at t"),
                 ("external", None)]
    through = set(graph.order)
    plan.append(("comment", "outputs that need only t and x"))
    plan += [("outputs", k) for k in range(len(graph.leaves))
             if k not in through and k in keep]
    plan.append(("comment", "feed-through outputs, in dependency order"))
    for k in graph.order:
        if k in keep:
            plan.append(("inputs", k))
            if k in surfaced:
                plan.append(("surfaces", k))
            if k in indicated:
                plan.append(("indicators", k))
            plan.append(("outputs", k))
    plan.append(("comment", "inputs of the blocks without feed-through"))
    for k in range(len(graph.leaves)):
        if k not in through and k in keep:
            plan.append(("inputs", k))
            if k in surfaced:
                plan.append(("surfaces", k))
            if k in indicated:
                plan.append(("indicators", k))
    plan.append(("comment", "state derivatives"))
    if derivatives:
        plan += [("update", k) for k, leaf in enumerate(graph.leaves)
                 if leaf.nstates]
    return plan


def _rest_plan(graph: Graph, rest: set[int]) -> list[tuple]:
    """_eval as _eval_dx plus the outputs of the blocks it skips (they have
    no states).  Calling _eval_dx, not repeating its body, has numba type
    the blocks once per diagram instead of once per entry point: measured
    5.3 -> 3.0 s for the Fig. 3 loop's first compile."""
    plan: list[tuple] = [("eval_dx", None)]
    if not rest:
        return plan
    through = set(graph.order)
    plan.append(("comment",
                 "outputs only recorded, not needed by a derivative"))
    plan += [("outputs", k) for k in range(len(graph.leaves))
             if k not in through and k in rest]
    for k in graph.order:
        if k in rest:
            plan += [("inputs", k), ("outputs", k)]
    plan += [("inputs", k) for k in range(len(graph.leaves))
             if k not in through and k in rest]
    return plan


def event_leaves(graph: Graph) -> list[int]:
    """The leaves with events (:class:`~smtrack_blocks.framework.contract.
    EventHandling`): Model Exchange FMUs whose states jump."""
    return [k for k, leaf in enumerate(graph.leaves)
            if leaf.kind == "block" and leaf.definition.events is not None]


def evaluation_plans(graph: Graph, found) -> tuple[list, list, list]:
    """Plans of ``_eval_dx``, ``_eval`` and ``_eval_outputs``.

    The inner stages of a step need only the blocks that feed a state
    derivative (not, say, the distance or the ideal surface, which are
    only recorded): ``_eval_dx`` skips the rest.  It keeps the blocks whose
    inputs carry the switches' signals (``found.rows``), which the adaptive
    methods watch for crossings.  A discrete diagram's last time point
    needs its outputs only: an update there would step the blocks (a
    Co-Simulation FMU's doStep) past the horizon.
    """
    everything = set(range(len(graph.leaves)))
    # the blocks with surfaces are among them (switch_signals.surface_layout)
    # and so are those with events, whose indicators are watched as well
    indicated = frozenset(event_leaves(graph))
    needed = switch_signals.feeds_derivatives(graph, found.rows, indicated)
    surfaced = frozenset(found.surface_rows)
    return (evaluation_plan(graph, needed, surfaced=surfaced,
                            indicated=indicated),
            _rest_plan(graph, everything - needed),
            evaluation_plan(graph, everything, derivatives=False))


def generate(graph: Graph, param_sizes: list[int | None]) -> Generated:
    """Python source of the fused kernel of ``graph``.

    Parameters
    ----------
    graph : Graph
        From :func:`.graph.analyse`.
    param_sizes : list of int or None
        Packed parameter length of each block leaf (None for LTI leaves).
    """
    functions: dict[str, object] = {}
    names: dict[int, str] = {}

    def fname(func) -> str:
        if id(func) not in names:
            names[id(func)] = f"_k{len(names)}_{func.__name__}"
            functions[names[id(func)]] = func
        return names[id(func)]

    slices, start = [], 0
    for leaf, size in zip(graph.leaves, param_sizes):
        if size is None:
            slices.append(None)
        else:
            slices.append((start, start + size))
            start += size

    def call(k: int, leaf, which: str, into: str) -> str:
        # Block kernels write into a view of the shared buffers: no
        # allocation anywhere in the step loop.
        func = getattr(leaf.definition, which)
        p0, p1 = slices[k]
        return (f"    {fname(func)}(t, x[{_sl(leaf.state_offset, leaf.nstates)}], "
                f"U[{_sl(leaf.input_offset, leaf.ninputs)}], P[{p0}:{p1}], "
                f"{into})")

    def lti_rows(leaf, M, N, target: str, offset: int, lines):
        for i in range(M.shape[0]):
            lines.append(f"    {target}[{offset + i}] = "
                         f"{_lti_row(leaf, M, N, i)}")

    def outputs(k: int, lines):
        leaf = graph.leaves[k]
        lines.append(f"    # {leaf.path}: output")
        if leaf.kind == "lti":
            lti_rows(leaf, leaf.C, leaf.D, "Y", leaf.output_offset, lines)
        elif leaf.noutputs:
            lines.append(call(k, leaf, "output",
                              f"Y[{_sl(leaf.output_offset, leaf.noutputs)}]"))

    nY = sum(leaf.noutputs for leaf in graph.leaves)
    nU = sum(leaf.ninputs for leaf in graph.leaves)
    nin = graph.ninputs
    found = switch_signals.find_switches(graph, slices)

    def surfaces(k: int, lines):
        # the block's switching functions, into the rows of U after the
        # leaf inputs (where the integrators read every switch's signal)
        leaf = graph.leaves[k]
        row = found.surface_rows[k]
        p0, p1 = slices[k]
        lines.append(f"    # {leaf.path}: switching functions")
        for kernel, count in leaf.definition.surfaces:
            lines.append(
                f"    {fname(kernel)}(t, x[{_sl(leaf.state_offset, leaf.nstates)}], "
                f"U[{_sl(leaf.input_offset, leaf.ninputs)}], P[{p0}:{p1}], "
                f"U[{_sl(row, count)}])")
            row += count

    # the event indicators, in U after the switching functions
    nsurfaces = nsurfaces_all(graph, found)
    indicator_rows, row = {}, nU + nsurfaces
    for k in event_leaves(graph):
        indicator_rows[k] = row
        row += graph.leaves[k].definition.events.count
    nindicators = row - nU - nsurfaces

    def indicators(k: int, lines):
        leaf = graph.leaves[k]
        events = leaf.definition.events
        if not events.count:
            return
        p0, p1 = slices[k]
        first = indicator_rows[k]
        lines.append(f"    # {leaf.path}: event indicators")
        lines.append(
            f"    {fname(events.indicators)}(t, x[{_sl(leaf.state_offset, leaf.nstates)}], "
            f"U[{_sl(leaf.input_offset, leaf.ninputs)}], P[{p0}:{p1}], "
            f"U[{_sl(first, events.count)}])")

    def render(plan) -> list[str]:
        lines = []
        for step, k in plan:
            if step == "comment":
                lines.append(f"    # {k}")
            elif step == "external":
                lines.append(f"    _inputs_at(t, P[{start}], Y, {nY})")
            elif step == "eval_dx":
                lines.append("    _eval_dx(t, x, P, Y, U, dx)")
            elif step == "inputs":
                _assign_inputs(graph, graph.leaves[k], lines, nY)
            elif step == "outputs":
                outputs(k, lines)
            elif step == "surfaces":
                surfaces(k, lines)
            elif step == "indicators":
                indicators(k, lines)
            else:
                leaf = graph.leaves[k]
                if leaf.kind == "lti":
                    lti_rows(leaf, leaf.A, leaf.B, "dx", leaf.state_offset,
                             lines)
                else:
                    lines.append(call(
                        k, leaf, "update",
                        f"dx[{_sl(leaf.state_offset, leaf.nstates)}]"))
        if all(line.lstrip().startswith("#") for line in lines):
            lines.append("    pass")      # e.g. _eval_dx of a static diagram
        return lines

    dx_plan, full_plan, end_plan = evaluation_plans(graph, found)
    dx_body = render(dx_plan)
    full_body = render(full_plan)
    end_body = render(end_plan) if graph.dt else ["    pass"]

    out_lines = [f"    yo[{i}] = {_signal_terms(graph.P[i], graph.Q[i], nY)}"
                 for i in range(graph.P.shape[0])]

    # The packed parameters reach the kernels as a tuple, built once per
    # run: its entries are values, not memory, so the optimiser knows that no
    # store into Y, U or dx changes them and computes an expression of them
    # once (e.g. the sine a target's output and update share).  With an
    # array it must reload after every store and repeat the sine.
    # The input table (if the diagram has inputs) is the tuple's last entry.
    entries = "".join(f"P[{i}], " for i in range(start))
    if nin:
        entries += f"P[{start}:], "
    # a cfunc's p is a pointer: an array of the packed length (with an input
    # table, its length is the table's first entry, see input_table)
    c_entries = entries
    packed = (f"carray(p, NPAR + 1 + int(p[NPAR]) * (1 + NIN))" if nin
              else "carray(p, NPAR)")
    header = [
        f'"""Fused kernel of {graph.system.name!r} (generated by '
        f'smtrack_blocks.compiled; do not edit)."""',
        "import numpy as np",
        "from numba import carray, cfunc, njit, prange, types",
        "",
        f"NX = {graph.nstates}",
        f"NY = {max(nY + nin, 1)}",
        f"NU = {max(nU + nsurfaces + nindicators, 1)}",
        f"NO = {max(graph.noutputs, 1)}",
        f"NIND = {len(found)}",
        f"NIN = {nin}",
        f"OUTPUTS_AT_END = {bool(graph.dt)}",
        "",
        _INPUTS_AT if nin else "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _param_tuple(P):",
        f"    return ({entries})",
        "",
        "",
        # Inlined into the integrators, so that the stage evaluations of one
        # step share what they can (the stage times t + h/2 repeat).
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _eval(t, x, P, Y, U, dx):",
        *full_body,
        "",
        "",
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _eval_dx(t, x, P, Y, U, dx):",
        *dx_body,
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _eval_outputs(t, x, P, Y, U):",
        *end_body,
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _outputs(Y, yo):",
        *(out_lines or ["    pass"]),
        "",
        "",
        "# The evaluations as C functions, for the adaptive integrators",
        "# (the C library, .adaptive): compiled when this module is loaded.",
        f"NPAR = {start}",
        "_CP = types.CPointer(types.float64)",
        "_CEVAL = types.void(types.float64, _CP, _CP, _CP, _CP, _CP)",
        "",
        "",
        # the parameter tuple and the outputs written out in each cfunc:
        # two fewer functions for numba to compile per diagram
        '@cfunc(_CEVAL, cache=True, error_model="numpy")',
        "def eval_dx_c(t, x, p, Y, U, dx):",
        f"    P = {packed}",
        f"    _eval_dx(t, carray(x, NX), ({c_entries}), carray(Y, NY),",
        "             carray(U, NU), carray(dx, NX))",
        "",
        "",
        '@cfunc(_CEVAL, cache=True, error_model="numpy")',
        "def eval_all_c(t, x, p, Y, U, dx):",
        f"    P = {packed}",
        f"    _eval(t, carray(x, NX), ({c_entries}), carray(Y, NY),",
        "          carray(U, NU), carray(dx, NX))",
        "",
        "",
        '@cfunc(types.void(_CP, _CP), cache=True, error_model="numpy")',
        "def outputs_c(Y_, yo_):",
        "    Y = carray(Y_, NY)",
        "    yo = carray(yo_, NO)",
        *(out_lines or ["    pass"]),
        "",
    ]
    header += _event_source(graph, slices, indicator_rows, fname,
                            c_entries, packed)
    parts = ["\n".join(header), metric_accumulators.SOURCE, fixed_step.SOURCE]
    if indicator_rows:
        parts.append(fixed_step.EVENTS_SOURCE)
    source = "\n".join(parts)
    return Generated(source, functions, slices, start, found)


def nsurfaces_all(graph: Graph, found) -> int:
    """Switching functions the diagram's surfaces write into ``U``."""
    return sum(len(graph.leaves[k].definition.surface_labels)
               for k in found.surface_rows)


# rounds of the diagram's event iteration before it is called endless
MAX_DIAGRAM_ITERATIONS = 100

# the end of _event for a diagram with inputs taken in event mode only
_DIAGRAM_ITERATION = [
    "    if what != 2:",
    "        return",
    "    # event iteration over the diagram: an event that changed an",
    "    # input another block takes in event mode only is handled again",
    f"    for _ in range({MAX_DIAGRAM_ITERATIONS}):",
    "        _eval(t, x, P, Y, U, dx)",
    "        again = False",
    "        for row in PENDING:",
    "            if U[row] < 0.0:",
    "                again = True",
    "        if not again or out[1] != 0.0 or out[2] != 0.0:",
    "            return",
    "        out[3] = np.inf",
    "        _handle_all(what, t, x, P, Y, U, out)",
    "    out[2] = 1.0         # endless",
]


def _event_source(graph: Graph, slices, indicator_rows: dict, fname,
                  c_entries: str, packed: str) -> list[str]:
    """``_event`` and its C face ``event_c`` (:mod:`.c_library`'s
    ``smt_event``) for the diagram's blocks with events, and ``ZROWS``,
    the rows of their indicators in ``U``; nothing without such blocks."""
    if not indicator_rows:
        return []
    rows = [first + j for k, first in indicator_rows.items()
            for j in range(graph.leaves[k].definition.events.count)]
    step_calls = any(graph.leaves[k].definition.events.step_calls
                     for k in indicator_rows)
    pending = []
    for k, first in indicator_rows.items():
        events = graph.leaves[k].definition.events
        pending += range(first + events.count - events.pending,
                         first + events.count)
    calls = []
    for k in indicator_rows:
        leaf = graph.leaves[k]
        p0, p1 = slices[k]
        calls.append(
            f"    {fname(leaf.definition.events.handle)}(what, t, "
            f"x[{_sl(leaf.state_offset, leaf.nstates)}], "
            f"U[{_sl(leaf.input_offset, leaf.ninputs)}], P[{p0}:{p1}], out)")
    return [
        "",
        "",
        "# The events of the blocks whose states jump (FMUs), for the",
        "# integrators: every block is loaded at (t, x) first.",
        f"ZROWS = {tuple(rows)!r}",
        f"STEP_CALLS = {step_calls}",
        # inputs set in event mode only, changed by another block's event
        f"PENDING = np.array({pending!r} or [0], dtype=np.int64)"
        f"[:{len(pending)}]",
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _handle_all(what, t, x, P, Y, U, out):",
        *calls,
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _event(what, t, x, P, Y, U, out):",
        "    out[0] = 0.0",
        "    out[1] = 0.0",
        "    out[2] = 0.0",
        "    out[3] = np.inf",
        "    dx = np.empty(max(NX, 1))",
        "    if what != 1 or STEP_CALLS:",
        "        _eval(t, x, P, Y, U, dx)",
        "    _handle_all(what, t, x, P, Y, U, out)",
        *(_DIAGRAM_ITERATION if pending else []),
        "",
        "",
        "_CEVENT = types.void(types.int64, types.float64, _CP, _CP, _CP, _CP,",
        "                     _CP)",
        "",
        "",
        '@cfunc(_CEVENT, cache=True, error_model="numpy")',
        "def event_c(what, t, x, p, Y, U, out):",
        f"    P = {packed}",
        f"    _event(what, t, carray(x, NX), ({c_entries}), carray(Y, NY),",
        "           carray(U, NU), carray(out, 4))",
        "",
    ]
