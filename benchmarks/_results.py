"""Where the benchmarks write what they measured: ``benchmarks/results/
<name>.json``, each stamped with the commit, the date and the machine.
The documentation's benchmarks page is built from these files."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from pathlib import Path

FOLDER = Path(__file__).resolve().parent / "results"


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def stamp() -> dict:
    """The commit (with ``+`` if the checkout has changes), the UTC time and
    the machine of a measurement."""
    here = Path(__file__).resolve().parent

    def git(*args):
        done = subprocess.run(["git", *args], cwd=here, capture_output=True,
                              text=True)
        return done.stdout.strip() if done.returncode == 0 else ""

    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    if git("status", "--porcelain", "--untracked-files=no"):
        commit += "+"
    return {"commit": commit,
            "date": datetime.datetime.now(datetime.timezone.utc)
            .strftime("%Y-%m-%d %H:%M UTC"),
            "machine": f"{_cpu()}, {os.cpu_count()} CPUs, "
                       f"{platform.system()} {platform.machine()}, "
                       f"Python {platform.python_version()}"}


def record(name: str, figures: dict, argv=None) -> Path:
    """Write ``figures`` (a flat or nested dict of numbers and strings) as
    ``results/<name>.json`` with the stamp and the command that measured
    them, ``python benchmarks/<name>.py`` with ``argv`` (default: this
    process's arguments); returns the path."""
    import sys

    arguments = sys.argv[1:] if argv is None else list(argv)
    command = " ".join([f"python benchmarks/{name}.py", *arguments])
    FOLDER.mkdir(exist_ok=True)
    path = FOLDER / f"{name}.json"
    path.write_text(json.dumps({"benchmark": name, "command": command,
                                "stamp": stamp(), "figures": figures},
                               indent=2, default=float) + "\n")
    return path
