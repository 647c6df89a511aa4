"""Command line: ``smtrack reproduce``, ``smtrack warmup``, ``smtrack cache``,
``smtrack fmu ...``, ``smtrack sweep``, ``smtrack study``.

Exit codes (the same for every command):

``0``
    Done.
``1``
    The run failed: a file could not be read or written, the Dask
    scheduler was lost or unreachable, no worker was left.  What was
    finished is saved; a sweep says where, and how to resume.
``2``
    Bad input (an argument, a parameter, a file that is not what it should
    be), found before any work.
``130``
    Interrupted (Ctrl-C); a sweep says how to resume.

Every failure ends in one line on stderr, ``smtrack <command>: error:
...``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

__all__ = ["main", "build_parser"]

# Sub-command groups that live with their feature and need its extra.
_PLUGINS = (("smtrack_blocks.cli.fmu_commands", "add_fmu_commands", "fmu", ("fmu",)),
            ("smtrack_blocks.cli.sweep_commands", "add_sweep_commands", "dist",
             ("sweep", "robustness")),
            ("smtrack_blocks.cli.study_commands", "add_study_commands", "fast",
             ("study",)))


def _reproduce(args) -> int:
    from ..paper.reproduce import reproduce
    results = reproduce(figures=args.figure, out=args.out, engine=args.engine,
                        convergence=not args.no_convergence)
    print(f"wrote {len([k for k in results if k.startswith('fig')])} "
          f"figures, metrics.json and report.md to {args.out}")
    return 0


def _warmup(args) -> int:
    from ..paper.warmup import warmup

    start = time.perf_counter()
    rows = warmup(args.scenario, jobs=args.jobs)
    for row in rows:
        print(f"{row['scenario']:>8}: kernel {row['kernel']:<6} "
              f"{row['seconds']:6.1f} s")
    print(f"{len(rows)} kernels ready in {time.perf_counter() - start:.1f} s "
          f"(cache: {_cache_dir()})")
    return 0


def _cache_dir():
    from ..compiled.runtime.kernel_cache import cache_dir

    return cache_dir()


def _cache(args) -> int:
    if args.key:
        from ..compiled.runtime.kernel_cache import cache_key

        print(cache_key())
    else:
        print(_cache_dir())
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``smtrack`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="smtrack",
        description="Sliding-mode target pursuit blocks for python-control.",
        epilog="exit codes: 0 done; 1 the run failed (I/O, lost scheduler), "
               "finished work saved; 2 bad input, before any work; 130 "
               "interrupted (Ctrl-C)")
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
    warm = sub.add_parser(
        "warmup", help="compile the paper's diagrams into the kernel cache",
        description="Compile (or load) the kernel of every distinct diagram "
                    "of the paper's scenarios into the kernel cache, several "
                    "at once, and report the time (a CI job's first step).")
    warm.add_argument("--scenario", action="append", metavar="KEY",
                      help="scenario key (repeatable; default all)")
    warm.add_argument("--jobs", type=int, default=None,
                      help="processes compiling at once (default: the CPUs)")
    warm.set_defaults(func=_warmup)
    cache = sub.add_parser(
        "cache", help="print the kernel cache's folder or its CI key",
        description="Print the kernel cache's folder ($SMTRACK_CACHE_DIR, "
                    "else $XDG_CACHE_HOME/smtrack_blocks), or with --key a "
                    "key for a CI cache of it that changes with this "
                    "package's, Python's, numba's and numpy's versions and "
                    "the CPU.")
    cache.add_argument("--key", action="store_true",
                       help="print the CI cache key instead of the folder")
    cache.set_defaults(func=_cache)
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


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` and its notes (e.g. what a sweep saved), on
    one line."""
    parts = [str(exc).strip() or type(exc).__name__,
             *getattr(exc, "__notes__", ())]
    return "; ".join(" ".join(p.split()) for p in parts).replace(
        "run the same sweep again", "run the same command again")


def main(argv=None) -> int:
    """Entry point of the ``smtrack`` console script (exit codes in the
    module docs)."""
    args = build_parser().parse_args(argv)
    name = " ".join(filter(None, [args.command,
                                  getattr(args, "fmu_command", None)]))
    try:
        from ..sweep.execute import SweepError
    except ImportError:  # pragma: no cover - the 'dist' extra is missing
        SweepError = RuntimeError
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError, MemoryError) as exc:
        print(f"smtrack {name}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (OSError, SweepError) as exc:
        print(f"smtrack {name}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        exc.args = ("interrupted",)
        print(f"smtrack {name}: error: {_one_line(exc)}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
