"""Command line: ``smtrack reproduce``, ``smtrack fmu ...``, ``smtrack sweep``."""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser"]

# Sub-command groups that live with their feature and need its extra.
_PLUGINS = (("smtrack_blocks.fmu.cli", "add_fmu_commands", "fmu", ("fmu",)),
            ("smtrack_blocks.sweep.cli", "add_sweep_commands", "dist",
             ("sweep", "robustness")))


def _reproduce(args) -> int:
    from .reproduce import reproduce
    results = reproduce(figures=args.figure, out=args.out, engine=args.engine,
                        convergence=not args.no_convergence)
    print(f"wrote {len([k for k in results if k.startswith('fig')])} "
          f"figures, metrics.json and report.md to {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``smtrack`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="smtrack",
        description="Sliding-mode target pursuit blocks for python-control.")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="reproduce the paper's Figures 1-8")
    rep.add_argument("--figure", type=int, action="append", metavar="N",
                     help="figure number 1-8 (repeatable; default all)")
    rep.add_argument("--out", default="smtrack-figures",
                     help="output folder (default ./smtrack-figures)")
    rep.add_argument("--engine", default="auto",
                     choices=["auto", "compiled", "python-control"],
                     help="simulation engine (auto: compiled if numba is "
                          "installed)")
    rep.add_argument("--no-convergence", action="store_true",
                     help="skip the companion runs that estimate each "
                          "figure's error")
    rep.set_defaults(func=_reproduce)
    for module, function, extra, commands in _PLUGINS:
        try:
            getattr(importlib.import_module(module), function)(sub)
        except ImportError as exc:
            for name in commands:
                _missing(sub, name, extra, exc)
    return parser


def _missing(sub, name: str, extra: str, exc: Exception) -> None:
    """Register a command that explains which extra to install."""
    cmd = sub.add_parser(name, help=f"(needs: pip install smtrack_blocks[{extra}])")
    cmd.add_argument("rest", nargs=argparse.REMAINDER)

    def fail(args) -> int:
        print(f"smtrack {name}: missing dependency ({exc}); install it with "
              f"pip install 'smtrack_blocks[{extra}]'", file=sys.stderr)
        return 2
    cmd.set_defaults(func=fail)


def main(argv=None) -> int:
    """Entry point of the ``smtrack`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError) as exc:
        print(f"smtrack {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
