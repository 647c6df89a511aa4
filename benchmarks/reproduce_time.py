"""Wall time of ``smtrack reproduce`` on both engines, measured in one run.

Each engine runs in a fresh Python process (as a user's command would), the
compiled one with its kernel cache warmed by a first untimed run.  The
python-control engine takes minutes (the 300 s obstacle case alone several);
``--skip-python`` leaves it out.

Run: ``python benchmarks/reproduce_time.py [--repeats 3] [--convergence]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time


def reproduce_seconds(engine: str, convergence: bool) -> float:
    """Wall time of one ``smtrack reproduce`` in a new process."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "smtrack_blocks.cli.main", "reproduce",
                   "--engine", engine, "--out", out]
        if not convergence:
            command.append("--no-convergence")
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--convergence", action="store_true",
                        help="include the companion runs that estimate every "
                             "figure's error (the default of smtrack "
                             "reproduce)")
    parser.add_argument("--skip-python", action="store_true")
    args = parser.parse_args()
    label = "with" if args.convergence else "without"
    reproduce_seconds("compiled", args.convergence)        # warm the cache
    compiled = statistics.median(reproduce_seconds("compiled", args.convergence)
                                 for _ in range(args.repeats))
    print(f"smtrack reproduce, all 8 figures, {label} the half-step runs")
    print(f"  compiled engine (warm cache), median of {args.repeats}: "
          f"{compiled:8.1f} s")
    if not args.skip_python:
        python = reproduce_seconds("python-control", args.convergence)
        print(f"  python-control engine, one run:            {python:8.1f} s")
        print(f"  ratio python-control / compiled:           "
              f"{python / compiled:8.1f} x")


if __name__ == "__main__":
    main()
