"""First answers on a fresh machine: whole processes, cold and warm, against
python-control, in one run.

"Cold" is a new Python process with an empty kernel cache (a fresh
``SMTRACK_CACHE_DIR``: every fresh CI runner); "warm" the same command
again with the cache the cold run left.  Each figure is the median of
``--repeats`` processes, each cold one with a cache of its own; the
baselines run in the same loop, pair by pair.

* ``ci``: a CI step-response test (a PI loop around a first-order plant
  with an actuator lag, ``ct.tf`` blocks and ``ct.interconnect``, 5 s at
  1 ms) through ``sb.step_response``, against the same test through
  python-control's ``ct.step_response``;
* ``fig3``: the first Fig. 3 answer at the defaults (``sb.simulate`` of the
  scenario, with its error estimate), against python-control's
  ``input_output_response`` of the same loop at RK23, rtol 3e-5 (+1.0 %
  at a mass of 1; the loop in feed-through order, python-control's
  cheapest evaluation of it);
* ``nlsys``: the same loop written as plain ``ct.nlsys`` blocks
  (``sb.examples.fig3_nlsys_loop``, mass 0.75), against python-control's
  RK23 at rtol 3e-5 on that loop;
* ``step_info``: step-response figures of a saturating servo (force
  limited by ``sb.actuator_saturation``, 20 s) with their errors,
  ``sb.step_info``, against python-control's ``input_output_response``
  at its defaults and ``ct.step_info`` of it on the same 1 ms grid;
* ``explore``: the explorer on Fig. 3 (``sb.explore`` of the scenario
  with a μ slider: its first run with figures and plot, then one move,
  ``set(mu=0.4)``), against the same two runs of python-control's
  ``input_output_response`` at RK23, rtol 3e-5, as in ``fig3``;
* ``sampled``: the composing guide's ``sampled_interconnect`` example, the
  first call (``sb.step_response`` of the digital loop), timed inside the
  process;
* ``import``: ``import smtrack_blocks`` against ``import control``;
* ``reproduce`` and ``study NAME`` (``--cli``): the commands, cold.

Run: ``python benchmarks/first_answer.py [--repeats 3] [--only JOB ...]
[--cli [--quick] [--cli-repeats 1]] [--out first_answer.json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

CI_LOOP = """
import control as ct, numpy as np
plant = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="plant")
lag = ct.tf([1.0], [0.05, 1.0], inputs="v", outputs="u", name="lag")
pi = ct.tf([2.0, 1.0], [1.0, 0.0], inputs="e", outputs="v", name="pi")
error = ct.summing_junction(["r", "-y"], "e", name="error")
loop = ct.interconnect([plant, lag, pi, error], inputs="r", outputs="y")
T = np.linspace(0.0, 5.0, 5001)
"""

SERVO = """
import control as ct, numpy as np
import smtrack_blocks as sb
plant = ct.ss(ct.tf([1.0], [1.0, 1.0, 0.0]), inputs="u[0]", outputs="y",
              name="plant")
gain = ct.ss([], [], [], [[4.0]], inputs="e", outputs="v", name="gain")
error = ct.summing_junction(["r", "-y"], "e", name="error")
loop = ct.interconnect(
    [error, gain, sb.actuator_saturation(1, 0.5), plant],
    connections=[["gain.e", "error.e"], ["saturation.u[0]", "gain.v"],
                 ["plant.u[0]", "saturation.u_sat[0]"],
                 ["error.y", "plant.y"]],
    inplist=["error.r"], inputs="r", outlist=["plant.y"], outputs="y",
    name="saturating_servo")
"""

PROGRAMS = {
    "ci": CI_LOOP + """
import smtrack_blocks as sb
r = sb.step_response(loop, T)
info = ct.step_info(r.outputs, T)
print(repr(float(r.outputs[-1])), info["Overshoot"])
""",
    "ci baseline": CI_LOOP + """
r = ct.step_response(loop, T)
info = ct.step_info(r.outputs, T)
print(repr(float(r.outputs[-1])), info["Overshoot"])
""",
    "fig3": """
import smtrack_blocks as sb
response = sb.simulate(sb.scenarios.get("fig3"))
figures = sb.metrics.summary(response, window=20.0, warn=False)
print(figures["steady_state_max_distance"],
      figures.error["steady_state_max_distance"])
""",
    "fig3 baseline": """
import numpy as np, control as ct
import smtrack_blocks as sb
scenario = sb.scenarios.get("fig3")
loop = scenario.system()
x0 = scenario.initial_state(loop)
T = np.linspace(0.0, scenario.horizon, int(round(scenario.horizon / 1e-3)) + 1)
r = ct.input_output_response(sb.ordered(loop), T, 0.0, x0,
                             params=scenario.params, solve_ivp_method="RK23",
                             solve_ivp_kwargs={"rtol": 3e-5})
tail = T >= T[-1] - 20.0 - 1e-12
print(np.max(r.outputs[list(loop.output_labels).index("distance")][tail]))
""",
    "explore": """
import smtrack_blocks as sb
explorer = sb.explore(sb.scenarios.get("fig3"), {"mu": (0.05, 2.0)})
figures = explorer.set(mu=0.4)
print(figures["steady_state_max_distance"],
      figures.error["steady_state_max_distance"])
""",
    "explore baseline": """
import numpy as np, control as ct
import smtrack_blocks as sb
scenario = sb.scenarios.get("fig3")
loop = scenario.system()
x0 = scenario.initial_state(loop)
T = np.linspace(0.0, scenario.horizon, int(round(scenario.horizon / 1e-3)) + 1)
tail = T >= T[-1] - 20.0 - 1e-12
for mu in (0.5, 0.4):
    r = ct.input_output_response(sb.ordered(loop), T, 0.0, x0,
                                 params={**scenario.params, "mu": mu},
                                 solve_ivp_method="RK23",
                                 solve_ivp_kwargs={"rtol": 3e-5})
print(np.max(r.outputs[list(loop.output_labels).index("distance")][tail]))
""",
    "nlsys": """
import smtrack_blocks as sb
loop = sb.examples.fig3_nlsys_loop()
x0 = sb.examples.fig3_initial_state(loop)
response = sb.simulate(loop, 60.0, X0=x0, params={"mass": 0.75})
figures = sb.metrics.summary(response, window=20.0, warn=False)
print(figures["steady_state_max_distance"],
      figures.error["steady_state_max_distance"])
""",
    "nlsys baseline": """
import numpy as np, control as ct
import smtrack_blocks as sb
loop = sb.examples.fig3_nlsys_loop()
x0 = sb.examples.fig3_initial_state(loop)
T = np.linspace(0.0, 60.0, 60001)
r = ct.input_output_response(loop, T, 0.0, x0, params={"mass": 0.75},
                             solve_ivp_method="RK23",
                             solve_ivp_kwargs={"rtol": 3e-5})
tail = T >= T[-1] - 20.0 - 1e-12
print(np.max(r.outputs[list(loop.output_labels).index("distance")][tail]))
""",
    "step_info": SERVO + """
import smtrack_blocks as sb
info = sb.step_info(loop, 20.0)
print(info["Overshoot"], info.error["Overshoot"], info["SettlingTime"])
""",
    "step_info baseline": SERVO + """
T = np.linspace(0.0, 20.0, 20001)
r = ct.input_output_response(loop, T, 1.0)
info = ct.step_info(r.outputs, T)
print(info["Overshoot"], info["SettlingTime"])
""",
    "sampled": """
import time
import control as ct, numpy as np
import smtrack_blocks as sb

def cart(t, x, u, params):
    m, c = params["m"], params.get("c", 0.5)
    return np.array([x[1], (u[0] - c * x[1] - 3.0 * x[0]) / m])

plant = ct.nlsys(cart, lambda t, x, u, params: x[0:1], inputs=["f"],
                 outputs=["y"], states=2, name="plant", params={"m": 2.0})
digital_pi = ct.ss([[1.0]], [[0.02]], [[0.5]], [[3.0]], dt=0.02,
                   inputs="e", outputs="f", name="pi")
error = ct.summing_junction(["r", "-y"], "e", name="error")
start = time.perf_counter()
digital = sb.sampled_interconnect([error, digital_pi, plant], 0.005,
                                  inputs="r", outputs="y")
step = sb.step_response(digital, 60.0)
print("FIRST", time.perf_counter() - start)
""",
    "import": "import smtrack_blocks\n",
    "import baseline": "import control\n",
}


def _run(command: list[str], cache: str, cwd: str | None = None
         ) -> tuple[float, str]:
    env = {**os.environ, "SMTRACK_CACHE_DIR": cache,
           "SMTRACK_COMPILE_NOTICE": "0", "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True,
                          cwd=cwd)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    return seconds, done.stdout


def _program(name: str, cache: str) -> tuple[float, str]:
    seconds, out = _run([sys.executable, "-c", textwrap.dedent(
        PROGRAMS[name])], cache)
    if name == "sampled":      # the first call, timed inside the process
        seconds = float(out.split("FIRST")[1].split()[0])
    return seconds, out.strip()


def _cold_and_warm(name: str, repeats: int) -> dict:
    cold, warm, answers = [], [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            seconds, answer = _program(name, cache)
            cold.append(seconds)
            answers.append(answer)
            warm.append(_program(name, cache)[0])
    return {"cold": statistics.median(cold), "warm": statistics.median(warm),
            "cold_all": cold, "warm_all": warm, "answer": answers[0]}


def _cli(arguments: list[str], repeats: int) -> dict:
    runs = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache, \
                tempfile.TemporaryDirectory() as out:
            runs.append(_run([sys.executable, "-m", "smtrack_blocks.cli.main",
                              *arguments, "--out", out], cache)[0])
    return {"cold": statistics.median(runs), "cold_all": runs}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cli", action="store_true",
                        help="also smtrack reproduce and every smtrack study "
                             "from an empty cache (minutes)")
    parser.add_argument("--cli-repeats", type=int, default=1,
                        help="cold runs of each command (default 1)")
    parser.add_argument("--quick", action="store_true",
                        help="with --cli: the studies at their --quick size "
                             "too")
    parser.add_argument("--only", action="append", metavar="JOB",
                        help="run only this job (repeatable): ci, fig3, "
                             "explore, nlsys, step_info, import, sampled")
    parser.add_argument("--out", help="write the figures to this JSON file")
    parser.add_argument("--record", action="store_true",
                        help="write the figures to benchmarks/results/"
                             "first_answer.json (the docs' benchmarks page)")
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _results import record, stamp

    result = {**stamp(), "repeats": args.repeats, "figures": {}}
    figures = result["figures"]
    wanted = set(args.only or ("ci", "fig3", "explore", "nlsys",
                               "step_info", "import", "sampled"))
    for name in ("ci", "fig3", "explore", "nlsys", "step_info", "import"):
        if name not in wanted:
            continue
        ours = _cold_and_warm(name, args.repeats)
        base = _cold_and_warm(f"{name} baseline", args.repeats)
        figures[name] = {"ours": ours, "baseline": base,
                         "cold_ratio": ours["cold"] / base["cold"],
                         "warm_ratio": ours["warm"] / base["warm"]}
        print(f"{name:>8}: cold {ours['cold']:6.2f} s vs {base['cold']:6.2f} s"
              f" ({figures[name]['cold_ratio']:.2f}x), warm "
              f"{ours['warm']:6.2f} s vs {base['warm']:6.2f} s "
              f"({figures[name]['warm_ratio']:.2f}x)")
    if "sampled" in wanted:
        figures["sampled"] = _cold_and_warm("sampled", args.repeats)
        print(f" sampled: first call cold {figures['sampled']['cold']:.2f} s, "
              f"warm {figures['sampled']['warm']:.2f} s")
    if args.cli:
        commands = {"reproduce": ["reproduce"]}
        for study in ("constraints", "enclose", "environments",
                      "reaching-laws"):
            commands[f"study {study}"] = ["study", study]
            if args.quick:
                commands[f"study {study} --quick"] = ["study", study,
                                                      "--quick"]
        for label, arguments in commands.items():
            figures[label] = _cli(arguments, args.cli_repeats)
            print(f"{label:>24}: cold {figures[label]['cold']:6.1f} s")
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=2))
    if args.record:
        print("wrote", record("first_answer",
                              {"repeats": args.repeats, **figures}))


if __name__ == "__main__":
    main()
