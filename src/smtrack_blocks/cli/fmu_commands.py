"""``smtrack fmu export`` and ``smtrack fmu crosscheck``.

:func:`add_fmu_commands` registers the ``fmu`` command group on the
argparse ``subparsers`` of the main CLI; every handler is ``func(args) ->
int`` (the exit code).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys

# the extra this group needs: smtrack's cli reports it missing (found, not
# imported, so that --help stays fast)
if importlib.util.find_spec("fmpy") is None:
    raise ImportError("No module named 'fmpy'")

from .paths import writable_file

__all__ = ["add_fmu_commands"]


def _export(args) -> int:
    from ..fmu.build import FMUExportError
    from ..fmu.export import export_plant

    try:
        path = export_plant(args.out, fmi_version=args.fmi, n=args.n)
    except (FMUExportError, ValueError, TypeError) as exc:
        print(f"smtrack fmu export: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path} (FMI {args.fmi}.0, Model Exchange and "
          f"Co-Simulation, n = {args.n})")
    return 0


def _crosscheck(args) -> int:
    import pandas as pd

    from ..fmu.crosscheck import crosscheck
    from ..fmu.loader import FMUError

    if args.csv:
        writable_file("--csv", args.csv)
    try:
        table = crosscheck(args.fmu, setups=args.setups, horizon=args.horizon,
                           dt=args.dt, window=args.window,
                           fmi_version=args.fmi, interfaces=args.interfaces,
                           progress=sys.stderr.isatty())
    except (FMUError, FileNotFoundError, ValueError, TypeError) as exc:
        print(f"smtrack fmu crosscheck: error: {exc}", file=sys.stderr)
        return 2
    with pd.option_context("display.width", 200, "display.max_columns", 20,
                           "display.float_format", "{:.3e}".format):
        print(f"horizon {args.horizon} s, dt {args.dt} s, steady state = mean "
              f"distance over the last {args.window} s")
        print(table.to_string(index=False))
    if args.csv:
        table.to_csv(args.csv, index=False)
    return 0


def add_fmu_commands(subparsers) -> argparse.ArgumentParser:
    """Register ``fmu export`` and ``fmu crosscheck`` on ``subparsers``.

    Returns
    -------
    argparse.ArgumentParser
        The ``fmu`` parser.
    """
    fmu = subparsers.add_parser(
        "fmu", help="export the plant as an FMU; cross-check FMU vs Python",
        description="FMU export of the pursuer plant and closed-loop "
                    "cross-check against the Python plant.")
    commands = fmu.add_subparsers(dest="fmu_command", required=True)

    export = commands.add_parser(
        "export", help="write an FMU (ME + CS) of the point-mass plant",
        description="Compile the point-mass plant to an FMU with the system "
                    "C compiler.")
    export.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                        help="FMI version (default 2)")
    export.add_argument("--out", required=True, help="output .fmu path")
    export.add_argument("--n", type=int, default=2,
                        help="dimension (default 2)")
    export.set_defaults(func=_export)

    check = commands.add_parser(
        "crosscheck", help="dynamic loop with the Python plant vs the FMU",
        description="Run the Fig. 3 and Fig. 5 set-ups with the Python plant "
                    "and with the FMU plant (ME and CS) and print the largest "
                    "deviations of the pursuer position and of the "
                    "steady-state distance.")
    check.add_argument("--fmu", default=None,
                       help="plant FMU (default: export one)")
    check.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                       help="FMI version of the exported FMU (default 2)")
    check.add_argument("--setups", nargs="+", choices=("fig3", "fig5"),
                       default=["fig3", "fig5"])
    check.add_argument("--interfaces", nargs="+", choices=("ME", "CS"),
                       default=["ME", "CS"])
    check.add_argument("--horizon", type=float, default=60.0,
                       help="simulated seconds (default 60)")
    check.add_argument("--dt", type=float, default=1e-3,
                       help="RK4 step and CS communication step (default 1e-3)")
    check.add_argument("--window", type=float, default=10.0,
                       help="steady-state window in seconds (default 10)")
    check.add_argument("--csv", default=None, help="also write the table here")
    check.set_defaults(func=_crosscheck)
    return fmu
