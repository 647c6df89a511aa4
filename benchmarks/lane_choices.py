"""What each choice in the generated fixed-step lane group is worth.

The Fig. 3 loop, ``--runs`` runs over the mass in [0.5, 1.5], 60 s at RK4
1 ms, figures at every step as ``simulate_batch`` takes them.  The lane
module :func:`smtrack_blocks.compiled.lane_batch.lane_module` generates is
run as it is and with one choice of its group undone at a time, by an
edit of its source (timing only; each variant is a module of its own in
the kernel cache):

* ``2-D metrics``: the metrics' accumulators and outputs indexed by row
  and lane (``A[k, l]``) instead of flat (``A[k * LANES + l]``);
* ``every output recorded``: the recorded step evaluates all the
  diagram's outputs (``_eval_lanes``), not only the metrics' rows
  (``_eval_recorded_lanes``);
* ``a call per stage``: ``_eval_dx_lanes`` compiled as a function of its
  own, not inlined into every stage;
* ``all three undone``: the group as it was before these choices.

Each case calls the module's ``_batch_lanes_rk4`` directly (no row
packing, no table), interleaved with the hand-fused lane kernel of
``fused_fig3_lanes.py`` as the yardstick; medians of ``--repeats``.  The
largest figure gap of each variant to the module as generated is printed
(0: the choices change no bit).

    python benchmarks/lane_choices.py
    python benchmarks/lane_choices.py --runs 256 --repeats 9
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.compiled.batch import _shared_entries
from smtrack_blocks.compiled.cache import load_kernel
from smtrack_blocks.compiled.engine import _nacc
from smtrack_blocks.compiled.lane_batch import lane_module

sys.path.insert(0, str(Path(__file__).resolve().parent))

_FLAT_CALL = ("_metric_add_lanes(ACC.reshape(ACC.size), ir, Tgrid[ir],\n"
              "                              YO.reshape(YO.size), mi, mf)")
_INLINED = ('@njit(cache=True, error_model="numpy", forceinline=True)\n'
            'def _eval_dx_lanes')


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


def call_per_stage(source: str) -> str:
    return _replace(source, _INLINED, _INLINED.replace(
        ", forceinline=True)", ")"))


VARIANTS = {
    "as generated": lambda source: source,
    "2-D metrics": two_d_metrics,
    "every output recorded": every_output,
    "a call per stage": call_per_stage,
    "all three undone": lambda source: call_per_stage(
        every_output(two_d_metrics(source))),
}


def main(argv=None) -> None:
    import fused_fig3
    import fused_fig3_lanes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=128,
                        help="a multiple of fused_fig3_lanes.LANES (64)")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args(argv)
    lanes = fused_fig3_lanes.LANES
    if args.runs < lanes or args.runs % lanes:
        parser.error(f"--runs {args.runs} must be a positive multiple of "
                     f"{lanes} (the hand-fused kernel's groups)")
    warnings.simplefilter("ignore")
    fig3 = sb.scenarios.get("fig3")
    loop = fig3.system()
    x0 = fig3.initial_state(loop)
    compiled = sb.compile(loop)
    masses = np.linspace(0.5, 1.5, args.runs)
    PP = np.array([compiled.pack({**fig3.params, "mass": m})
                   for m in masses])
    X0 = np.tile(x0, (args.runs, 1))
    T = compiled.time_points(60.0, "rk4", 1e-3)
    h, rec = compiled._grid(T, 1e-3)
    mi, mf = compiled._metric_spec(T, 20.0, 0.1, 1e-2)
    source, functions = lane_module(compiled, _shared_entries(PP))

    def runner(module):
        def run():
            figures = np.full((args.runs, 10), np.nan)
            ok = np.zeros(args.runs, dtype=np.bool_)
            none = np.zeros((args.runs, 0, 0))
            module._batch_lanes_rk4(T[0], h, T[-1], int(rec[-1]), rec, X0, PP,
                                    False, none, none, T, mi, mf, _nacc(mi),
                                    figures, ok)
            return figures
        return run

    cases = {}
    for label, edit in VARIANTS.items():
        start = time.perf_counter()
        module, _ = load_kernel(edit(source), functions)
        cases[label] = runner(module)
        cases[label]()                      # compile, or load
        print(f"  {label}: ready in {time.perf_counter() - start:.1f} s",
              flush=True)
    c = fused_fig3.FIG3.copy()
    hand = "hand-fused lanes (final states only)"
    cases[hand] = lambda: fused_fig3_lanes.batch_final_states(
        X0, masses, c, 1e-3, 60000)
    cases[hand]()
    reference = cases["as generated"]()
    gaps = {label: float(np.nanmax(np.abs(cases[label]() - reference)))
            for label in VARIANTS}
    rates = {label: [] for label in cases}
    for _ in range(args.repeats):
        for label, func in cases.items():
            start = time.perf_counter()
            func()
            rates[label].append(args.runs / (time.perf_counter() - start))
    medians = {label: statistics.median(v) for label, v in rates.items()}
    base = medians["as generated"]
    print(f"Fig. 3 loop, {args.runs} runs of 60 s at RK4 1 ms, the lane "
          f"group's kernel alone, medians of {args.repeats}")
    for label, value in medians.items():
        gap = f", figure gap {gaps[label]:.1e}" if label in gaps else ""
        print(f"  {label:>38}: {value:8.1f} runs/s  "
              f"({value / base:.2f}x as generated{gap})")


if __name__ == "__main__":
    main()
