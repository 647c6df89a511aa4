"""What each choice in the generated fixed-step lane group is worth.

The Fig. 3 loop, ``--runs`` runs over the mass in [0.5, 1.5], 60 s at RK4
1 ms, figures at every step as ``simulate_batch`` takes them.  The lane
module :func:`smtrack_blocks.compiled.lanes.batch_kernel.lane_module` generates is
run as it is and with one choice of its group undone at a time, by an
edit of its source (timing only; each variant is a module of its own in
the kernel cache):

* ``2-D metrics``: the metrics' accumulators and outputs indexed by row
  and lane (``A[k, l]``) instead of flat (``A[k * LANES + l]``);
* ``every output recorded``: the recorded step evaluates all the
  diagram's outputs (``_eval_lanes``), not only the metrics' rows
  (``_eval_recorded_lanes``);
* ``a call per stage``: ``_eval_dx_lanes`` and ``_eval_stage_lanes``
  compiled as functions of their own, not inlined into every stage;
* ``a finite check per step``: every state of every lane checked after
  every step, not once at the end (a state not finite stays so; the
  trajectories, when kept, are checked at every step either way);
* ``all four undone``: the group as it was before these choices;
* ``stage states in an array``: each stage after the first evaluated at
  the states of an array filled with ``X + a K`` by a loop of its own,
  not with the fused loop reading ``X[i, l] + a * K[i, l]`` (``_F_dxs``;
  the same bits).

And one choice of the blocks, ``dividing by mass and mu``: the point
mass and the filter multiply by ``1.0 / mass`` and ``1.0 / mu``; the
variant divides, as they did before (an edit of the fused evaluations'
source).  Its figures differ from the others in the last bits, so its
figure gap is not 0.

Each case calls the module's ``_batch_lanes_rk4`` directly (no row
packing, no table), interleaved with the hand-fused lane kernel of
``fused_fig3_lanes.py`` as the yardstick; medians of ``--repeats``.  The
largest figure gap of each variant to the module as generated is printed
(0: the choices change no bit).

At the default accuracy (adaptive RK45, located switches; the adaptive
lanes of :mod:`smtrack_blocks.compiled.lanes.adaptive_groups`, called as
``simulate_batch`` calls them) the one choice of the two that applies:
the output passes evaluate only the metrics' rows, or ``every output
recorded``; and ``dividing by mass and mu``.

    python benchmarks/lane_choices.py
    python benchmarks/lane_choices.py --runs 256 --repeats 9 --only fixed
    python benchmarks/lane_choices.py --only fixed --repeats 5 --processes 4

Within one process a variant's ratio can be 10-20 % off its ratio in
the next; ``--processes`` measures in several fresh processes and prints
each one's ratios and their medians.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.framework import numerics
from smtrack_blocks.compiled.integrators.c_library import (METHODS,
                                                           stop_flag_array)
from smtrack_blocks.simulation.batches import _shared_entries
from smtrack_blocks.compiled.runtime.kernel_cache import load_kernel
from smtrack_blocks.compiled.engine import _nacc, _tolerances, resolve_method
from smtrack_blocks.compiled.lanes.adaptive_groups import (AdaptiveLanes,
                                                   adaptive_lane_module)
from smtrack_blocks.compiled.lanes.batch_kernel import lane_module

sys.path.insert(0, str(Path(__file__).resolve().parent))

_FLAT_CALL = ("_metric_add_lanes(ACC.reshape(ACC.size), ir, Tgrid[ir],\n"
              "                              YO.reshape(YO.size), mi, mf)")
_INLINED = ('@njit(cache=True, error_model="numpy", forceinline=True)\n'
            'def _eval_dx_lanes')
_STAGE_INLINED = ('@njit(cache=True, error_model="numpy", forceinline=True)\n'
                  'def _eval_stage_lanes')


def _replace(source: str, old: str, new: str) -> str:
    if old not in source:
        raise SystemExit(f"lane_choices: the generated source has no "
                         f"{old!r} any more; update this benchmark")
    return source.replace(old, new)


def two_d_metrics(source: str) -> str:
    """The metrics indexed by row and lane, called with the 2-D arrays."""
    start = source.index("def _metric_add_lanes")
    end = source.index("@njit", start)
    body = re.sub(r"\b(A|YO)\[(\d+) \* LANES \+ l\]", r"\1[\2, l]",
                  source[start:end])
    source = source[:start] + body + source[end:]
    return _replace(source, _FLAT_CALL,
                    "_metric_add_lanes(ACC, ir, Tgrid[ir], YO, mi, mf)")


def every_output(source: str) -> str:
    return _replace(source, "_eval_recorded_lanes(t, X, P, PU, Y, U, YO, k1)",
                    "_eval_lanes(t, X, P, PU, Y, U, YO, k1)")


def every_output_adaptive(source: str) -> str:
    return _replace(source,
                    "_eval_recorded_lanes(TD, XD, PS, PU, YO, W, GO)",
                    "_eval_lanes(TD, XD, PS, PU, YO, W, GO)")


def call_per_stage(source: str) -> str:
    for inlined in (_INLINED, _STAGE_INLINED):
        source = _replace(source, inlined, inlined.replace(
            ", forceinline=True)", ")"))
    return source


def stage_states_in_an_array(source: str) -> str:
    """The stages after the first at the states of an array filled with
    ``X + a K``, as before ``_F_dxs``."""
    return _replace(source, "    _F_dxs(t, X, K, a, P, PU, DX)\n",
                    "    for i in range(NX):\n"
                    "        for l in range(L):\n"
                    "            XS[i, l] = X[i, l] + a * K[i, l]\n"
                    "    _eval_dx_lanes(t, XS, P, PU, Y, U, DX)\n")


def finite_check_per_step(source: str) -> str:
    return _replace(source, "        if store:\n            # a lane's "
                    "trajectory stops", "        if True:\n            # a "
                    "lane's trajectory stops")


def dividing(functions: dict) -> dict:
    """The fused evaluations with every ``x * (1.0 / p)`` of a parameter
    ``p`` written ``x / p``."""
    text = functions["_F_dx"].__lane_source__
    text, count = re.subn(r"\* \(1\.0 / (P\[[^\]]*_l\]|PU\[\d+\])\)",
                          r"/ \1", text)
    if not count:
        raise SystemExit("lane_choices: the fused evaluations multiply by "
                         "no reciprocal of a parameter any more; update "
                         "this benchmark")
    namespace = dict(functions["_F_dx"].__globals__)
    exec(compile(text, "<lane_choices: dividing>", "exec"), namespace)
    edited = dict(functions)
    for name, func in functions.items():
        if getattr(func, "__lane_source__", None) is None:
            continue
        twin = namespace[name]
        twin.__module__ = func.__module__
        twin.__lane_source__ = text        # jitting: a lane kernel
        edited[name] = twin
    return edited


VARIANTS = {
    "as generated": lambda source: source,
    "2-D metrics": two_d_metrics,
    "every output recorded": every_output,
    "a call per stage": call_per_stage,
    "a finite check per step": finite_check_per_step,
    "all four undone": lambda source: finite_check_per_step(call_per_stage(
        every_output(two_d_metrics(source)))),
    "stage states in an array": stage_states_in_an_array,
}


class Fig3:
    """The Fig. 3 loop's compiled diagram, rows and initial states."""

    def __init__(self, runs):
        fig3 = sb.scenarios.get("fig3")
        loop = fig3.system()
        self.compiled = sb.compile(loop)
        self.runs = runs
        self.masses = np.linspace(0.5, 1.5, runs)
        self.PP = np.array([self.compiled.pack({**fig3.params, "mass": m})
                            for m in self.masses])
        self.X0 = np.tile(fig3.initial_state(loop), (runs, 1))
        self.uniform = _shared_entries(self.PP)

    def outputs(self):
        """Empty trajectories, the figures and the flags of one batch."""
        none = np.zeros((self.runs, 0, 0))
        return (none, none, np.full((self.runs, 10), np.nan),
                np.zeros(self.runs, dtype=np.bool_))


def fixed_cases(fig: Fig3) -> dict:
    """RK4 1 ms: the module as generated and with each choice undone."""
    compiled = fig.compiled
    T = compiled.time_points(60.0, "rk4", 1e-3)
    h, rec = compiled._grid(T, 1e-3)
    mi, mf = compiled._metric_spec(T, 20.0, 0.1, 1e-2)
    source, functions = lane_module(compiled, fig.uniform)

    def runner(module):
        def run():
            XS, YS, figures, ok = fig.outputs()
            module._batch_lanes_rk4(T[0], h, T[-1], int(rec[-1]), rec, fig.X0,
                                    fig.PP, False, XS, YS, T, mi, mf,
                                    _nacc(mi), figures, ok, stop_flag_array())
            return figures
        return run

    cases = {label: runner(load_kernel(edit(source), functions)[0])
             for label, edit in VARIANTS.items()}
    cases["dividing by mass and mu"] = runner(
        load_kernel(source, dividing(functions))[0])
    return cases


def adaptive_cases(fig: Fig3) -> dict:
    """The default accuracy: the adaptive lanes as generated, with all
    the outputs evaluated at every output pass, and dividing."""
    compiled = fig.compiled
    method, rtol, atol = numerics.default_settings("compiled", None, None,
                                                   None)
    kind = resolve_method(method)
    rtol, atol, max_step = _tolerances(rtol, atol, None)
    T = compiled.time_points(60.0, kind, numerics.OUTPUT_DT)
    mi, mf = compiled._metric_spec(T, 20.0, 0.1, 1e-2)
    source, functions = adaptive_lane_module(compiled, fig.uniform)

    def runner(module):
        lanes = AdaptiveLanes(module,
                              lambda: compiled.kernel("adaptive_batch"))

        def run():
            XS, YS, figures, ok = fig.outputs()
            lanes(METHODS[kind], compiled.model, T, fig.X0, fig.PP, rtol,
                  atol, max_step, False, XS, YS, mi, mf, _nacc(mi), figures,
                  ok, np.zeros((fig.runs, 8), dtype=np.int64))
            return figures
        return run

    cases = {label: runner(load_kernel(edit(source), functions)[0])
             for label, edit in (("as generated", lambda text: text),
                                 ("every output recorded",
                                  every_output_adaptive))}
    cases["dividing by mass and mu"] = runner(
        load_kernel(source, dividing(functions))[0])
    return cases


def measure(title, cases, runs, repeats, yardstick=None,
            quiet=False) -> dict:
    """Interleaved medians of ``cases`` (label -> batch returning its
    figures), each against the first; ``yardstick`` a batch timed with
    them whose figures are not compared.  Prints them unless ``quiet``;
    returns the medians (runs/s)."""
    figures = {label: run() for label, run in cases.items()}  # and warm
    reference = next(iter(figures.values()))
    gaps = {label: float(np.nanmax(np.abs(value - reference)))
            for label, value in figures.items()}
    timed = dict(cases)
    if yardstick is not None:
        timed[yardstick[0]] = yardstick[1]
        yardstick[1]()
    rates = {label: [] for label in timed}
    for _ in range(repeats):
        for label, func in timed.items():
            start = time.perf_counter()
            func()
            rates[label].append(runs / (time.perf_counter() - start))
    medians = {label: statistics.median(v) for label, v in rates.items()}
    base = next(iter(medians.values()))
    if not quiet:
        print(f"{title}, {runs} runs of 60 s, medians of {repeats}")
        for label, value in medians.items():
            gap = f", figure gap {gaps[label]:.1e}" if label in gaps else ""
            print(f"  {label:>38}: {value:8.1f} runs/s  "
                  f"({value / base:.2f}x as generated{gap})")
    return medians


def across_processes(args) -> None:
    """Each process's ratios, and their medians: ``args.processes`` fresh
    processes one after the other, each measuring as one run does.

    Within one process a variant's ratio can sit 10-20 % off its value in
    the next (why is not known here; where each module's machine code
    lands is one guess); the median over processes is the figure to quote.
    The figure gaps are those of a run in one process."""
    command = [sys.executable, __file__, "--runs", str(args.runs),
               "--repeats", str(args.repeats), "--json"]
    if args.only:
        command += ["--only", args.only]
    found: dict = {}        # title -> label -> [(runs/s, ratio) per process]
    for k in range(args.processes):
        done = subprocess.run(command, capture_output=True, text=True,
                              check=False)
        if done.returncode:
            raise SystemExit(f"lane_choices: process {k + 1} failed:\n"
                             f"{done.stderr}")
        for title, rates in json.loads(done.stdout.splitlines()[-1]).items():
            base = next(iter(rates.values()))
            for label, rate in rates.items():
                found.setdefault(title, {}).setdefault(label, []).append(
                    (rate, rate / base))
    for title, cases in found.items():
        print(f"{title}, {args.runs} runs of 60 s, medians of "
              f"{args.repeats} in each of {args.processes} processes")
        for label, values in cases.items():
            rate = statistics.median(v[0] for v in values)
            ratio = statistics.median(v[1] for v in values)
            each = " ".join(f"{v[1]:.2f}" for v in values)
            print(f"  {label:>38}: {rate:8.1f} runs/s  ({ratio:.2f}x as "
                  f"generated; processes: {each})")


def main(argv=None) -> None:
    import fused_fig3
    import fused_fig3_lanes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=128,
                        help="a multiple of fused_fig3_lanes.LANES (64)")
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--only", choices=("fixed", "adaptive"))
    parser.add_argument("--processes", type=int, default=1,
                        help="measure in this many fresh processes, one "
                             "after the other, and print the median ratios")
    parser.add_argument("--json", action="store_true",
                        help=argparse.SUPPRESS)   # a child's line of rates
    args = parser.parse_args(argv)
    lanes = fused_fig3_lanes.LANES
    if args.runs < lanes or args.runs % lanes:
        parser.error(f"--runs {args.runs} must be a positive multiple of "
                     f"{lanes} (the hand-fused kernel's groups)")
    if args.processes < 1:
        parser.error(f"--processes {args.processes} must be >= 1")
    if args.processes > 1:
        across_processes(args)
        return
    warnings.simplefilter("ignore")
    fig = Fig3(args.runs)
    rates = {}
    if args.only != "adaptive":
        c = fused_fig3.FIG3.copy()
        hand = ("hand-fused lanes (final states only)",
                lambda: fused_fig3_lanes.batch_final_states(
                    fig.X0, fig.masses, c, 1e-3, 60000))
        title = "Fig. 3 loop, RK4 1 ms, the lane group's kernel alone"
        rates[title] = measure(title, fixed_cases(fig), args.runs,
                               args.repeats, hand, quiet=args.json)
    if args.only != "fixed":
        title = "Fig. 3 loop, default accuracy, the adaptive lanes"
        rates[title] = measure(title, adaptive_cases(fig), args.runs,
                               args.repeats, quiet=args.json)
    if args.json:
        print(json.dumps(rates))       # the last line, for the parent


if __name__ == "__main__":
    main()
