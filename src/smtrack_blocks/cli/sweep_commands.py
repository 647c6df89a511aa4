"""``smtrack sweep`` and ``smtrack robustness``.

Examples
--------
::

    smtrack sweep fig3 --grid mu=0.1,0.2,0.5 --grid eta=5,10,20 --out mu_eta.csv
    smtrack sweep fig3 --sample mass=0.5:1.5 --sample eta=log:1:100 \\
        --samples 1000 --seed 1 --scheduler tcp://10.0.0.5:8786 --out mc.csv
    smtrack robustness fig3 --runs 500 --seed 0 --out robust.csv

Both commands take the scenario as their first (positional) argument.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
from pathlib import Path

# the 'dist' extra: smtrack's cli reports it missing (found, not imported,
# so that --help stays fast)
if importlib.util.find_spec("dask") is None:
    raise ImportError("No module named 'dask'")

__all__ = ["add_sweep_commands", "parse_grid", "parse_sample"]


def _split(option: str, text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise ValueError(f"{option} {text!r} must look like name=value")
    return name.strip(), value.strip()


def _float(option: str, name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{option} {name}: {text!r} is not a number") from None


def parse_grid(items) -> dict | None:
    """``['mu=0.1,0.5', 'eta=5,10']`` -> ``{'mu': [0.1, 0.5], 'eta': [...]}``."""
    if not items:
        return None
    grid = {}
    for item in items:
        name, values = _split("--grid", item)
        grid[name] = [_float("--grid", name, v) for v in values.split(",")
                      if v.strip()]
    return grid


def parse_sample(items) -> dict | None:
    """``name=low:high`` (uniform), ``name=log:low:high`` (loguniform) or
    ``name=choice:v1,v2,...``."""
    if not items:
        return None
    samples = {}
    for item in items:
        name, spec = _split("--sample", item)
        parts = spec.split(":")
        if parts[0] == "choice" and len(parts) == 2:
            samples[name] = ("choice", [_float("--sample", name, v)
                                        for v in parts[1].split(",")])
        elif parts[0] == "log" and len(parts) == 3:
            samples[name] = ("loguniform", _float("--sample", name, parts[1]),
                             _float("--sample", name, parts[2]))
        elif len(parts) == 2:
            samples[name] = (_float("--sample", name, parts[0]),
                             _float("--sample", name, parts[1]))
        else:
            raise ValueError(f"--sample {item!r} must be name=low:high, "
                             f"name=log:low:high or name=choice:v1,v2")
    return samples


def _runner(text: str | None):
    if text is None:
        return None
    module, sep, function = text.partition(":")
    if not sep:
        raise ValueError(f"--runner {text!r} must be module:function")
    try:
        return getattr(importlib.import_module(module), function)
    except ImportError as exc:
        raise ValueError(f"--runner {text!r}: module {module!r} cannot be "
                         f"imported ({exc})") from None
    except AttributeError:
        raise ValueError(f"--runner {text!r}: module {module!r} has no "
                         f"{function!r}") from None


def _common(cmd: argparse.ArgumentParser) -> None:
    cmd.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    cmd.add_argument("--window", type=float, default=None,
                     help="steady-state window: the last WINDOW seconds "
                          "(default: the scenario's; must be < horizon)")
    cmd.add_argument("--scheduler", default=None,
                     help="Dask scheduler address tcp://host:port (default: "
                          "in this process)")
    cmd.add_argument("--chunk-size", type=int, default=None,
                     help="runs per task, >= 1 (default 128; resuming "
                          "--out: the saved sweep's)")
    cmd.add_argument("--horizon", type=float, default=None,
                     help="simulated seconds (default: the scenario's)")
    cmd.add_argument("--dt", type=float, default=None,
                     help="fixed step (default: the scenario's)")
    cmd.add_argument("--trajectories", action="store_true",
                     help="also keep every run's states and outputs as "
                          "Parquet chunks in OUT.parts/ (size estimated "
                          "first; needs the 'traj' extra)")
    cmd.add_argument("--trajectory-stride", type=int, default=1, metavar="K",
                     help="keep every K-th sample of the trajectories "
                          "(default 1)")
    cmd.add_argument("--no-progress", action="store_true",
                     help="no progress bar")
    cmd.add_argument("--runner", default=None, help=argparse.SUPPRESS)


def _options(args) -> dict:
    import logging

    # The client logs a traceback per reconnection attempt when it loses
    # the scheduler; the command ends in its own one-line error instead.
    # (After the import: distributed sets its loggers' levels on import.)
    try:
        import distributed  # noqa: F401
    except ImportError:  # pragma: no cover - a local sweep needs no cluster
        pass
    logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
    if args.trajectories:
        _say_the_trajectory_estimate()
    return dict(seed=args.seed, scheduler=args.scheduler,
                chunk_size=args.chunk_size, progress=not args.no_progress,
                horizon=args.horizon, dt=args.dt, window=args.window,
                runner=_runner(args.runner), trajectories=args.trajectories,
                trajectory_stride=args.trajectory_stride)


def _say_the_trajectory_estimate() -> None:
    """Print the sweep's size estimate of the trajectories (logged before
    the first run) on stderr."""
    import logging
    import sys

    class Stderr(logging.StreamHandler):
        """Writes to the sys.stderr of the moment (a test swaps it)."""

        stream = property(lambda self: sys.stderr, lambda self, value: None)

    logger = logging.getLogger("smtrack_blocks.sweep.core")
    logger.setLevel(logging.INFO)
    if not any(getattr(h, "smtrack_cli", False) for h in logger.handlers):
        handler = Stderr()
        handler.setFormatter(logging.Formatter("smtrack: %(message)s"))
        handler.smtrack_cli = True
        logger.addHandler(handler)


def _sweep(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    from ..sweep.core import sweep
    from ..sweep.grid_plots import plot_sweep
    grid, samples = parse_grid(args.grid), parse_sample(args.sample)
    table = sweep(args.scenario, grid=grid, samples=samples,
                  runs=args.samples, out=args.out, **_options(args))
    ok = int(table["success"].sum())
    png = Path(args.out).with_suffix(".png")
    plot_sweep(table, [*(grid or {}), *(samples or {})]).savefig(png,
                                                                 dpi=120)
    print(f"{len(table)} runs ({ok} successful) written to {args.out}; "
          f"their figures over the parameters in {png}")
    return 0


def _robustness(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    from ..sweep.robustness import robustness
    scenario = args.scenario_option or args.scenario
    result = robustness(scenario, runs=args.runs, out=args.out,
                        **_options(args))
    png = Path(args.out).with_suffix(".png")
    result.plot().savefig(png, dpi=120)
    s = result.summary
    print(f"{s['runs']} runs of {s['scenario']}: {s['reached']} reached "
          f"s_new = 0 by t_max, {s['within_bound']} within bound (16) = "
          f"{s['tracking_bound']:g}, {s['both']} both; steady-state distance "
          f"median {s['median']:.4g}, 95% {s['p95']:.4g}, max {s['max']:.4g}")
    print(f"wrote {args.out} and {png}")
    return 0


def add_sweep_commands(subparsers) -> None:
    """Register ``sweep`` and ``robustness`` on ``smtrack``'s subparsers."""
    cmd = subparsers.add_parser(
        "sweep", help="grid or seeded random sweep over block parameters",
        description="Sweep block parameters of a paper scenario on the "
                    "compiled engine; CSV at --out, resumable; a plot of the "
                    "figures over the parameters beside it (.png).")
    cmd.add_argument("scenario", help="fig1, fig3, fig5, fig7 or alpha10")
    cmd.add_argument("--grid", action="append", metavar="NAME=V1,V2,...",
                     help="grid values (repeatable; full factorial)")
    cmd.add_argument("--sample", action="append", metavar="NAME=LOW:HIGH",
                     help="random draws: LOW:HIGH uniform, log:LOW:HIGH, "
                          "choice:V1,V2 (repeatable)")
    cmd.add_argument("--samples", type=int, default=None, metavar="N",
                     help="number of random draws (per grid point)")
    cmd.add_argument("--out", default="smtrack-sweep.csv",
                     help="result CSV (chunks in OUT.parts/; default "
                          "smtrack-sweep.csv)")
    _common(cmd)
    cmd.set_defaults(func=_sweep)

    rob = subparsers.add_parser(
        "robustness", help="Monte Carlo of the uncertain plant",
        description="Mass, disturbance and target motion drawn within the "
                    "controller's bounds; counts runs reaching s_new = 0 by "
                    "t_max and staying within bound (16); CSV and histogram.")
    rob.add_argument("scenario", nargs="?", default="fig3",
                     help="fig1, fig3, fig5, fig7 or alpha10 (default fig3)")
    # the option form of earlier releases, kept working but not advertised
    rob.add_argument("--scenario", dest="scenario_option", default=None,
                     help=argparse.SUPPRESS)
    rob.add_argument("--runs", type=int, default=200, help="default 200")
    rob.add_argument("--out", default="smtrack-robustness.csv",
                     help="result CSV; the histogram goes next to it as .png")
    _common(rob)
    rob.set_defaults(func=_robustness)
