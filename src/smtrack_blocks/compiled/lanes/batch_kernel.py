"""Fixed-step batches with the runs as SIMD lanes.

With a fixed step every run of a batch has the same time points, so
``LANES`` runs advance together: each state, output and parameter is a
row of ``LANES`` values, and every loop of a step -- an evaluation of the
diagram, the stage sums of the integrator, the metrics -- runs over the
lanes innermost, where LLVM vectorises it.  An evaluation is one loop
over the lanes whose body is every block specialised into straight-line
code (:mod:`.fuse`), with what is the same in every lane (a target's
sines) computed once before it; a diagram with a block the
specialisation refuses gets one loop per block instead (:mod:`.lanes`),
its connections in loops of their own.  A
thread takes one group of ``LANES`` runs at a time (``prange`` over the
groups); the last group is filled up with copies of its last run, whose
results are dropped.

The module of one diagram is generated from the same evaluation plan as
the scalar kernel (:func:`.fused_source.evaluation_plans`) and cached on disk
like it.  The arithmetic of a step is the scalar kernel's, operation for
operation, with the same transcendental functions (:mod:`.kernel_math`),
so a lane run equals a scalar run bit for bit.

Not covered, and run by the scalar batch instead (:func:`lane_module`
raises :class:`~.lanes.LaneUnsupported` with the reason): diagrams with
external inputs, discrete-time diagrams and blocks whose kernels the
rewrite refuses.  The adaptive methods, whose steps differ per run, have
lanes of their own (:mod:`.adaptive_groups`).
"""

from __future__ import annotations

import numpy as np

from ...framework.numerics import FIXED_METHODS
from .. import templates
from ..integrators import metric_accumulators
from ..graph.fused_source import (_lti_row, _signal_terms, evaluation_plans,
                                  leaf_evaluation)
from .fuse import fused_evaluations
from .block_lanes import LANES, LaneUnsupported, lane_kernel

__all__ = ["LANES", "lane_module", "LANE_METHODS"]


LANE_METHODS = FIXED_METHODS        # every fixed step runs in lanes

# what follows a row index in the lane kernel: row r of lane l is [r, l]
LANE = ", l"

def _metric_description(compiled) -> np.ndarray:
    """The integer metric description (:mod:`.metric_accumulators`) of the
    diagram's figures: its output rows as every batch of it reads them
    (the tail window, read at run time, is a placeholder here)."""
    mi, _ = compiled._metric_spec(np.array([0.0, 1.0]), 1.0, 0.1, 1e-2,
                                  required=False)
    return mi


def _metric_layout(mi) -> tuple[int, list[int], list[int]]:
    """The output rows the metric description ``mi`` reads (see
    :mod:`.metric_accumulators`): the distance's, s's and u's."""
    drow, ns, nu = int(mi[1]), int(mi[2]), int(mi[3])
    return (drow, [int(r) for r in mi[4:4 + ns]],
            [int(r) for r in mi[4 + ns:4 + ns + nu]])


def _metric_rows(mi) -> list[int]:
    """All the output rows the metric description ``mi`` reads."""
    drow, s_rows, u_rows = _metric_layout(mi)
    return [drow, *s_rows, *u_rows]


def _metric_lanes_source(mi) -> str:
    """metric_accumulators's ``_metric_add`` for all the lanes at once.

    The same definitions and the same arithmetic per lane, as one loop over
    the lanes whose rows of ``YO`` are literals (the diagram's, from the
    metric description ``mi``; only its ``itail`` is read at run time), the
    accumulators in registers and every per-lane choice a select, so that
    LLVM vectorises it; inlined into the group.  It took 18 % of a Fig. 3
    step with the rows read from ``mi`` in a loop per row (10 % more runs
    per second written out).  Before the tail window (``i < itail``, the
    same in every lane) a loop of its own leaves out what only the tail
    accumulates.  Fixed steps never slide, so the slide flag of a
    component of s that is a switch's own signal (``A[11]``) stays 0, as in
    the scalar fixed-step kernels.

    ``A`` (nacc rows) and ``YO`` come flat, row ``r`` of lane ``l`` at
    ``r * LANES + l``: with a row's offset a multiple of a literal, LLVM
    checks one range per array for overlap; with the rows of 2-D arrays it
    has a range per row (16 written), and the Fig. 3 group made 0.89x the
    runs/s (benchmarks/lane_choices.py).
    """
    drow, s_rows, u_rows = _metric_layout(mi)

    def acc(k):
        return f"A[{k} * LANES + l]"

    def out(r):
        return f"YO[{r} * LANES + l]"

    every = [
        f"d = {out(drow)}",
        "s2 = 0.0",
        *(f"s2 += {out(r)} * {out(r)}" for r in s_rows),
        "pw = 0.0",
        # + 0.0: the scalar kernel adds the relay's ripple, 0 here
        *(f"pw += {out(r)} * {out(r)} + 0.0" for r in u_rows),
        f"{acc(0)} = d",
        f"{acc(12)} = d if d > {acc(12)} else {acc(12)}",
        f"{acc(13)} = s2 if s2 > {acc(13)} else {acc(13)}",
        f"{acc(4)} = fi if d > delta else {acc(4)}",
        # & and | on bools, not and/or, which would branch per lane
        f"found = ({acc(5)} < 0.0) & (np.sqrt(s2) <= tol)",
        f"{acc(5)} = fi if found else {acc(5)}",
    ]
    tail = [
        f"new = first | (d > {acc(1)}) | (d != d)",
        f"{acc(1)} = d if new else {acc(1)}",
        f"{acc(2)} = {acc(2)} + d",
        f"{acc(3)} = {acc(3)} + 1.0",
        f"{acc(7)} = {acc(7)} + (s2 + 0.0)",
    ]
    for j, r in enumerate(s_rows):
        tail += [
            f"sg = np.sign({out(r)})",
            f"{acc(6)} = {acc(6)} + 1.0 if later & (sg != {acc(14 + j)}) "
            f"else {acc(6)}",
            f"{acc(14 + j)} = sg"]
    power = [
        f"{acc(8)} = {acc(8)} + 0.5 * (pw + {acc(9)}) * (t - {acc(10)}) "
        f"if started else {acc(8)}",
        f"{acc(9)} = pw",
        f"{acc(10)} = t"]

    def lane_loop(lines):
        return ["        for l in range(LANES):",
                *(f"            {line}" for line in lines)]

    return "\n".join([
        "",
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _metric_add_lanes(A, i, t, YO, mi, mf):",
        "    itail = mi[0]",
        "    delta = mf[0]",
        "    tol = mf[1]",
        "    first = i == itail",
        "    later = i > itail",
        "    started = i > 0",
        "    fi = float(i)",
        "    if i >= itail:",
        *lane_loop(every + tail + power),
        "    else:",
        *lane_loop(every + power),
        "", ""])


def _lane_lines(graph, plan, slices, fname) -> list[str]:
    """Render an evaluation plan over the lanes."""
    lines: list[str] = []
    nY = sum(leaf.noutputs for leaf in graph.leaves)

    def lane_loop(assignments):
        if assignments:
            lines.append("    for l in range(L):")
            lines.extend(f"        {a}" for a in assignments)

    for step, k in plan:
        if step == "comment":
            lines.append(f"    # {k}")
            continue
        if step == "eval_dx":
            lines.append("    _eval_dx_lanes(t, X, P, PU, Y, U, DX)")
            continue
        if step == "surfaces":       # fixed steps locate no switch
            continue
        leaf = graph.leaves[k]
        if step == "inputs":
            rows = [leaf.input_offset + i for i in range(leaf.ninputs)]
            lane_loop([f"U[{row}, l] = "
                       f"{_signal_terms(graph.G[row], graph.H[row], nY, LANE)}"
                       for row in rows])
            continue
        evaluation = leaf_evaluation(leaf, step)
        if evaluation is None:
            continue
        which, offset, lti = evaluation
        target = "Y" if which == "output" else "DX"
        if lti is not None:
            M, N = lti
            lane_loop([f"{target}[{offset + i}, l] = "
                       f"{_lti_row(leaf, M, N, i, 'X', LANE)}"
                       for i in range(M.shape[0])])
            continue
        p0 = slices[k][0]
        lines.append(f"    {fname(getattr(leaf.definition, which))}(t, X, "
                     f"{leaf.state_offset}, U, {leaf.input_offset}, P, PU, "
                     f"{p0}, {target}, {offset}, L)")
    if all(line.lstrip().startswith("#") for line in lines):
        lines.append("    pass")
    return lines


def lane_module(compiled, uniform) -> tuple[str, dict]:
    """Source and functions of the lane module of a compiled diagram.

    Parameters
    ----------
    compiled : CompiledSystem
        The diagram (its graph, parameter slices and switches).
    uniform : sequence of bool
        Per packed parameter entry: equal in every run of the batches this
        module will run (read as a value, not per lane; see
        :func:`.lanes.lane_kernel`).  One module per pattern.

    Returns
    -------
    source : str
    functions : dict
        Name in the source -> lane kernel (:func:`.lanes.lane_kernel`).

    Raises
    ------
    LaneUnsupported
        For a diagram the lanes do not cover (module docstring).
    """
    graph = compiled.graph
    if graph.dt:
        raise LaneUnsupported("a discrete-time diagram")
    if graph.ninputs:
        raise LaneUnsupported("a diagram with external inputs")
    if not compiled.nparams:
        raise LaneUnsupported("a diagram without parameters")
    nparams = max(compiled.nparams, 1)
    uniform = tuple(bool(flag) for flag in uniform)
    if len(uniform) != compiled.nparams:
        raise ValueError(f"uniform has {len(uniform)} entries; the diagram "
                         f"packs {compiled.nparams} parameters")
    names: dict[int, str] = {}

    def fname(func) -> str:
        if id(func) not in names:
            names[id(func)] = f"_L{len(names)}_{func.__name__}"
            functions[names[id(func)]] = lane_kernel(func, uniform)
        return names[id(func)]

    slices = compiled._slices
    dx_plan, full_plan, _ = evaluation_plans(graph, compiled.switches)
    nY = sum(leaf.noutputs for leaf in graph.leaves)
    nU = sum(leaf.ninputs for leaf in graph.leaves)
    mi = _metric_description(compiled)
    try:
        # one loop over the lanes per evaluation (fuse)
        functions = fused_evaluations(graph, dx_plan, full_plan, slices,
                                      uniform, recorded_rows=_metric_rows(mi),
                                      stage_states=True)
        dx_lines = ["    _F_dx(t, X, P, PU, DX)"]
        full_lines = ["    _F_all(t, X, P, PU, YO, DX)"]
        recorded_lines = ["    _F_rec(t, X, P, PU, YO, DX)"]
        fused = True
    except LaneUnsupported:
        # a loop over the lanes per block (lanes), then the diagram's
        # outputs from the leaves'
        functions = {}
        dx_lines = _lane_lines(graph, dx_plan, slices, fname)
        full_lines = _lane_lines(graph, full_plan, slices, fname)
        full_lines += ["    for l in range(L):"] + [
            f"        YO[{i}, l] = "
            f"{_signal_terms(graph.P[i], graph.Q[i], nY, LANE)}"
            for i in range(graph.P.shape[0])]
        recorded_lines = full_lines
        fused = False
    header = [
        f'"""Lane kernel of {graph.system.name!r} (generated by '
        f'smtrack_blocks.compiled.lanes.batch_kernel; do not edit)."""',
        "import numpy as np",
        "from numba import njit, prange",
        "",
        f"LANES = {LANES}",
        f"NX = {graph.nstates}",
        f"NY = {max(nY, 1)}",
        f"NU = {max(nU, 1)}",
        f"NO = {max(graph.noutputs, 1)}",
        f"NP = {nparams}",
        f"NIND = {len(compiled.switches)}",
        # True: one lane loop per evaluation (fuse); False: one per
        # block (lanes), for a block the specialisation refuses
        f"FUSED = {fused}",
        # which parameters every run shares: part of the cache key
        f"UNIFORM = {uniform!r}",
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _uniform_tuple(p):",
        f"    return ({''.join(f'p[{i}], ' for i in range(nparams))})",
        "",
        "",
        # the fused loop inlined into every stage of a step, where LLVM
        # sees the arrays the group allocates (a call per stage: 0.90x the
        # runs/s of Fig. 3, benchmarks/lane_choices.py); with a loop per
        # block a function of its own, compiled once (inlined, it was 1.3x
        # slower)
        '@njit(cache=True, error_model="numpy"'
        + (', forceinline=True)' if fused else ')'),
        "def _eval_dx_lanes(t, X, P, PU, Y, U, DX):",
        "    L = LANES",
        *dx_lines,
        "",
        "",
        # a stage after the first, at the states X + a K: the fused loop
        # reads them so (_F_dxs: the bits the array XS holds otherwise,
        # without its stores and loads; with the array, 0.96x the runs/s
        # of Fig. 3, benchmarks/lane_choices.py over three processes)
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _eval_stage_lanes(t, X, K, a, XS, P, PU, Y, U, DX):",
        "    L = LANES",
        *(["    _F_dxs(t, X, K, a, P, PU, DX)"]
          if "_F_dxs" in functions else [
              "    for i in range(NX):",
              "        for l in range(L):",
              "            XS[i, l] = X[i, l] + a * K[i, l]",
              "    _eval_dx_lanes(t, XS, P, PU, Y, U, DX)"]),
        "",
        "",
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _eval_lanes(t, X, P, PU, Y, U, YO, DX):",
        "    L = LANES",
        *full_lines,
        "",
        "",
        # _eval_lanes for a batch that keeps no trajectories: only the
        # outputs the metrics read (fused diagrams; else all of them).  All
        # the outputs at every recorded step: 0.91x the runs/s of Fig. 3
        # (benchmarks/lane_choices.py)
        '@njit(cache=True, error_model="numpy", forceinline=True)',
        "def _eval_recorded_lanes(t, X, P, PU, Y, U, YO, DX):",
        "    L = LANES",
        *recorded_lines,
        "",
    ]
    # the template's text per method: its _stage_<method>'s body pasted
    # into _group_<method>, and _batch_lanes_<method>
    groups = "\n".join("\n" + templates.method_text("fixed_lane_groups", name)
                        for name in LANE_METHODS)
    source = "\n".join(["\n".join(header), metric_accumulators.SOURCE,
                        _metric_lanes_source(mi), groups])
    return source, functions
