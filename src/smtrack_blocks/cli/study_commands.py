"""``smtrack study NAME [--quick] [--out DIR]``."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import time
from pathlib import Path

# the extra this group needs: smtrack's cli reports it missing (found, not
# imported, so that --help stays fast)
if importlib.util.find_spec("numba") is None:
    raise ImportError("No module named 'numba'")

from .paths import writable_folder

__all__ = ["add_study_commands"]


def _study(args) -> int:
    from ..studies import _MODULES, STUDIES

    writable_folder("--out", args.out)
    start = time.perf_counter()
    settings = {}
    if args.quick:
        module = importlib.import_module(
            f"smtrack_blocks.studies.{_MODULES[args.name]}")
        settings = dict(module.QUICK)
    result = STUDIES[args.name](out=args.out, progress=False, **settings)
    # files are named after the study, with '_' for '-' (reaching_laws.json)
    stem = args.name.replace("-", "_")
    written = sorted(path.name for path in Path(args.out).glob(f"{stem}*"))
    print(f"wrote {', '.join(written)} to {args.out} "
          f"({len(result['rows'])} configurations"
          f"{', quick settings' if args.quick else ''}, "
          f"{time.perf_counter() - start:.1f} s)")
    return 0


def add_study_commands(subparsers) -> argparse.ArgumentParser:
    """Register ``study`` on ``subparsers``."""
    from ..studies import _MODULES

    names = sorted(_MODULES)
    study = subparsers.add_parser(
        "study", help="run a study beyond the paper",
        description="Run a study beyond the paper and write NAME.json, its "
                    "PNGs and NAME.md.")
    study.add_argument("name", choices=names,
                       help=f"the study (built so far: {', '.join(names)})")
    study.add_argument("--quick", action="store_true",
                       help="a small size of the study, for a first look in "
                            "seconds (each study's QUICK settings)")
    study.add_argument("--out", default="smtrack-studies",
                       help="output folder (default ./smtrack-studies)")
    study.set_defaults(func=_study)
    return study
