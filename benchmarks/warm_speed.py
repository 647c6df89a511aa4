"""Warm speed of this checkout against another one, in one run.

Each measurement runs in a fresh process with a warm kernel cache (one per
checkout, warmed by a first untimed process), the two checkouts in turns,
``--processes`` times each; a process reports the median of ``--repeats``
timings, and the figure quoted is the median over the processes (the
machine's speed drifts by tens of percent within minutes).

* ``single``: one Fig. 3 run at the defaults (located RK45, rtol 1e-7), no
  error estimate, and one at RK4 1 ms;
* ``batch``: 64 Fig. 3 runs over the mass at the defaults, one run per
  thread (``lanes=False``);
* ``lanes``: 128 Fig. 3 runs in adaptive lanes and 256 at RK4 in lanes
  (``lanes=True``), runs per second.

Run: ``python benchmarks/warm_speed.py --baseline PATH [--processes 3]
[--repeats 5]``, PATH a checkout of the commit to compare with (``git
worktree add PATH COMMIT``; its C library built with ``pip install -e``
or in place, as it needs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PROGRAM = """
import json, sys, time, warnings
import numpy as np
import smtrack_blocks as sb
warnings.simplefilter("ignore")
repeats = int(sys.argv[1])
scenario = sb.scenarios.get("fig3")
loop = scenario.system()
x0 = scenario.initial_state(loop)
compiled = sb.compile(loop)

def median(call):
    call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return float(np.median(times))

out = {}
out["single default s"] = median(lambda: sb.simulate(
    scenario, engine="compiled", error_estimate=False))
out["single rk4 s"] = median(lambda: sb.simulate(
    scenario, engine="compiled", method="rk4", error_estimate=False))
masses = np.linspace(0.5, 1.5, 64)
rows = [{"mass": m} for m in masses]
settings = dict(horizon=60.0, window=20.0, error_estimate=False,
                progress=False)
out["batch runs/s"] = 64 / median(lambda: sb.simulate_batch(
    compiled, rows, x0, lanes=False, **settings))
rows128 = [{"mass": m} for m in np.linspace(0.5, 1.5, 128)]
out["adaptive lanes runs/s"] = 128 / median(lambda: sb.simulate_batch(
    compiled, rows128, x0, lanes=True, **settings))
rows256 = [{"mass": m} for m in np.linspace(0.5, 1.5, 256)]
out["rk4 lanes runs/s"] = 256 / median(lambda: sb.simulate_batch(
    compiled, rows256, x0, lanes=True, method="rk4", **settings))
print(json.dumps(out))
"""


def _measure(checkout: Path, cache: str, repeats: int) -> dict:
    # a src layout's package is under src/, an older checkout's at its root
    package_root = checkout / "src" if (checkout / "src").is_dir() else checkout
    env = {**os.environ, "PYTHONPATH": str(package_root),
           "SMTRACK_CACHE_DIR": cache, "SMTRACK_COMPILE_NOTICE": "0"}
    done = subprocess.run([sys.executable, "-c", PROGRAM, str(repeats)],
                          env=env, capture_output=True, text=True,
                          cwd=checkout)
    if done.returncode != 0:
        raise RuntimeError(f"{checkout}: {done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, type=Path,
                        help="a checkout of the commit to compare with")
    parser.add_argument("--processes", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", help="write the figures to this JSON file")
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    checkouts = {"this": here, "baseline": args.baseline.resolve()}
    with tempfile.TemporaryDirectory() as root:
        caches = {name: str(Path(root) / name) for name in checkouts}
        for name, path in checkouts.items():       # warm the caches
            _measure(path, caches[name], 1)
        runs = {name: [] for name in checkouts}
        for _ in range(args.processes):
            for name, path in checkouts.items():
                runs[name].append(_measure(path, caches[name], args.repeats))
    result = {}
    print(f"median over {args.processes} processes (each the median of "
          f"{args.repeats}); ratio this / baseline")
    for key in runs["this"][0]:
        this = statistics.median(r[key] for r in runs["this"])
        base = statistics.median(r[key] for r in runs["baseline"])
        result[key] = {"this": this, "baseline": base, "ratio": this / base}
        better = "faster" if (this < base) == key.endswith(" s") else \
            "slower"
        print(f"  {key:>22}: {this:10.4g} vs {base:10.4g}  "
              f"({this / base:.2f}x, {better})")
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
