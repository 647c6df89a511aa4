"""``smtrack study NAME [--out DIR]``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

__all__ = ["add_study_commands"]


def _study(args) -> int:
    from . import STUDIES

    start = time.perf_counter()
    result = STUDIES[args.name](out=args.out, progress=False)
    # files are named after the study, with '_' for '-' (reaching_laws.json)
    stem = args.name.replace("-", "_")
    written = sorted(path.name for path in Path(args.out).glob(f"{stem}*"))
    print(f"wrote {', '.join(written)} to {args.out} "
          f"({len(result['rows'])} configurations, "
          f"{time.perf_counter() - start:.1f} s)")
    return 0


def add_study_commands(subparsers) -> argparse.ArgumentParser:
    """Register ``study`` on ``subparsers``."""
    from . import STUDIES

    study = subparsers.add_parser(
        "study", help="run a study beyond the paper",
        description="Run a study beyond the paper and write NAME.json, its "
                    "PNGs and NAME.md.")
    study.add_argument("name", choices=sorted(STUDIES),
                       help="the study (built so far: "
                            f"{', '.join(sorted(STUDIES))})")
    study.add_argument("--out", default="smtrack-studies",
                       help="output folder (default ./smtrack-studies)")
    study.set_defaults(func=_study)
    return study
