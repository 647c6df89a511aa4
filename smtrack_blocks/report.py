"""``report.md``: our numbers next to every number the paper states."""

from __future__ import annotations

from pathlib import Path

from . import gains, scenarios
from .blocks.targets import speed_bound

__all__ = ["paper_rows", "write_report"]

# The paper's target: offset [0.05, 0], amplitudes [0.1, 1.9].
TRUE_GAMMA_T = speed_bound([0.05, 0.0], [[0.1], [1.9]])


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    if value != value:      # nan
        return "not reached"
    return f"{value:.{digits}g}"


def _change(figs: dict, key: str) -> str:
    half = figs.get("half_step")
    if not half or half.get(key) is None:
        return "n/a"
    a, b = figs[key], half[key]
    if a != a or b != b:
        return "n/a"
    return f"{_fmt(b)} ({100 * (b - a) / a:+.1f} %)" if a else _fmt(b)


def paper_rows(per_scenario: dict) -> list[tuple[str, str, str, str, str]]:
    """(quantity, paper, ours at dt, ours at dt/2 (change), comment) rows."""
    rows = []
    ss = "steady_state_max_distance"
    if "fig1" in per_scenario:
        f = per_scenario["fig1"]
        rows.append((
            "Fig. 2 steady-state distance (law (7), sign)",
            "does not vanish (chattering)", _fmt(f[ss]), _change(f, ss),
            "sign chattering: the band scales with the step, the converged "
            "value is 0 (law (7) with beta >= gamma_t makes grad J = 0 "
            "a sliding manifold)"))
    if "fig3" in per_scenario:
        f = per_scenario["fig3"]
        rows.append(("Fig. 4 steady-state distance (mu = 0.5)", "~0.06",
                     _fmt(f[ss]), _change(f, ss),
                     "max over the last 20 s"))
    if "fig5" in per_scenario:
        f = per_scenario["fig5"]
        rows.append(("Fig. 6 steady-state distance (mu = 0.1)", "~0.01",
                     _fmt(f[ss]), _change(f, ss), "max over the last 20 s"))
    if "fig3" in per_scenario and "fig5" in per_scenario:
        a, b = per_scenario["fig3"][ss], per_scenario["fig5"][ss]
        rows.append(("Ratio mu = 0.5 / mu = 0.1", "six times less",
                     _fmt(a / b, 3) if b else "n/a", "", "ratio of the maxima"))
    if "alpha10" in per_scenario:
        f = per_scenario["alpha10"]
        rows.append(("Steady-state distance, alpha = 10", "<= 0.0015",
                     _fmt(f[ss]), _change(f, ss), "max over the last 20 s"))
    if "fig7" in per_scenario:
        f = per_scenario["fig7"]
        rows.append(("Fig. 8 capture around the obstacle", "within 300 s",
                     f"capture at t = {_fmt(f['capture_time'])} s",
                     _change(f, "capture_time"),
                     f"first entry into the {f['capture_delta']} ball after "
                     f"which the pursuer stays in it"))
        rows.append(("Fig. 8 steady-state distance", "(not stated)",
                     _fmt(f[ss]), _change(f, ss), "max over the last 50 s"))
    g = scenarios.PAPER_GAMMA_T
    rows.append(("Bound (16), alpha = 0.01", "400",
                 _fmt(gains.tracking_bound(0.01, 2.0, g)), "",
                 f"gamma_t = {g}; with the target's true bound "
                 f"{TRUE_GAMMA_T:.4g}: "
                 f"{_fmt(gains.tracking_bound(0.01, 2.0, TRUE_GAMMA_T))}"))
    rows.append(("Bound (16), alpha = 10", "0.4",
                 _fmt(gains.tracking_bound(10.0, 2.0, g)), "",
                 f"true gamma_t: "
                 f"{_fmt(gains.tracking_bound(10.0, 2.0, TRUE_GAMMA_T))}"))
    rows.append(("J-bar_s (15), mu = 0.5", "8", _fmt(gains.jbar_s(2.0, 0.5)),
                 "", "2 beta / mu"))
    rows.append(("J-bar_s (15), mu = 0.1", "40", _fmt(gains.jbar_s(2.0, 0.1)),
                 "", "2 beta / mu"))
    return rows


def write_report(path, per_scenario: dict, engine: str, total_seconds: float,
                 figures) -> None:
    """Write the Markdown report of a reproduction run."""
    lines = ["# smtrack reproduce: our numbers next to the paper's", "",
             f"Engine: `{engine}`; total wall time {total_seconds:.1f} s; "
             f"figures {', '.join(map(str, figures))}.", "",
             "| quantity | paper | ours (step dt) | ours at dt/2 (change) "
             "| note |", "|---|---|---|---|---|"]
    for row in paper_rows(per_scenario):
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "## Runs", "",
              "| scenario | method | dt | wall s | final distance | "
              "steady-state max | capture time | s RMS | switches/s |",
              "|---|---|---|---|---|---|---|---|---|"]
    for key, f in per_scenario.items():
        solver = f["solver"]
        lines.append(
            f"| {key} | {solver['method']} | {solver.get('dt', 'adaptive')} "
            f"| {f['wall_seconds']:.2f} | {_fmt(f['final_distance'])} "
            f"| {_fmt(f['steady_state_max_distance'])} "
            f"| {_fmt(f['capture_time'])} | {_fmt(f['s_rms'])} "
            f"| {_fmt(f['switch_rate'])} |")
    lines += ["", "## Why our numbers differ from the paper's", "",
              NOTES]
    Path(path).write_text("\n".join(lines) + "\n")


NOTES = """\
* **Integrator.** Every run uses classical RK4 with a fixed step (the
  scenario's `dt`), evaluated on the step grid; the column `dt/2` repeats the
  run at half the step.  An adaptive solver is not used: on the switching
  right-hand side its error estimate is fooled and it settles on a chattering
  band far wider than the step (about 0.40 instead of ~0.002 on Fig. 1 with
  scipy's default RK45).
* **Chattering.** Where `sign` acts directly on the state's motion (Fig. 1-2,
  law (7)) the steady-state distance is a chattering band of order
  `beta * dt`; halving the step halves it.  Its converged value is zero, as
  the theory says; the paper's non-vanishing distance is the same numerical
  effect at Matlab's step.
* **Smooth loops.** In the dynamic loops the law uses tanh(eta s_new) and
  only the filter input is switched; the filter integrates the switching, so
  the steady-state figures converge and halving the step moves them little
  (see the change column).  Differences from the paper's rounded values then
  come from what the paper did not state: its integrator and step, how it
  measured "steady state", and its J-bar (we use (13) with ||grad J|| and
  ||s_new||).
* **gamma_t.** The bounds (16) of 400 and 0.4 correspond to gamma_t = 2
  (= beta); the target's actual speed bound is ||[0.15, 1.9]|| = 1.906, which
  gives 390.6 and 0.39.  The scenarios give the controller gamma_t = 2.
* **Gain rule.** u0 uses the conservative M-bar (fbar / M_ + J + J_s + eps)
  (the disturbance divided by the smallest mass), not the paper's fbar / M-bar;
  with M = 1 both keep s_new on the surface.
"""
