"""``report.md``: our numbers next to every number the paper states.

Every figure is printed with its error estimate and whether it is within
the tolerance (see :func:`smtrack_blocks.metrics.summary`); the sentences
under the tables are built from the same numbers, so the words cannot
drift from them.
"""

from __future__ import annotations

from pathlib import Path

from ..blocks import gains
from . import scenarios
from ..blocks.targets import speed_bound

__all__ = ["paper_rows", "write_report"]

# The paper's target: offset [0.05, 0], amplitudes [0.1, 1.9].
TRUE_GAMMA_T = speed_bound([0.05, 0.0], [[0.1], [1.9]])
SS = "steady_state_max_distance"


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    if value != value:      # nan
        return "not reached"
    if value == float("inf"):
        return "inf"
    return f"{value:.{digits}g}"


def _resolved(f: dict, key: str) -> bool:
    """Whether the error estimate of ``key`` exceeds the figure's
    resolution (below it a relative error means nothing)."""
    err = (f.get("errors") or {}).get(key)
    res = (f.get("resolution") or {}).get(key, 0.0)
    return err is not None and err == err and err > 1.0001 * res


def _error(f: dict, key: str) -> str:
    """'1.2e-05 (0.03 %)', '3e-10 (below the resolution 1.4e-06)' or why
    there is none."""
    err = (f.get("errors") or {}).get(key)
    if err is None or err != err:
        return "n/a"
    value = f[key]
    if not _resolved(f, key):
        res = (f.get("resolution") or {}).get(key, 0.0)
        return f"{err:.2g} (within the resolution {res:.2g})" if res else \
            f"{err:.2g}"
    if value and value == value and abs(value) != float("inf"):
        return f"{err:.2g} ({100 * err / abs(value):.2g} %)"
    return f"{err:.2g}"


def _verdict(f: dict, key: str) -> str:
    ok = (f.get("within_tolerance") or {}).get(key)
    return {True: "yes", False: "**no**", None: "n/c"}[ok]


def _row(name: str, paper: str, f: dict, key: str, note: str):
    extra = (f.get("notes") or {}).get(key)
    return (name, paper, _fmt(f[key]), _error(f, key), _verdict(f, key),
            note + (f" ({extra})" if extra else ""))


def paper_rows(per_scenario: dict) -> list[tuple]:
    """(quantity, paper, ours, error estimate, within tolerance, note)."""
    rows = []
    if "fig1" in per_scenario:
        rows.append(_row("Fig. 2 steady-state distance (law (7), sign)",
                         "does not vanish (chattering)", per_scenario["fig1"],
                         SS, "converged value 0: grad J = 0 is a sliding "
                         "manifold when beta >= gamma_t"))
    if "fig3" in per_scenario:
        rows.append(_row("Fig. 4 steady-state distance (mu = 0.5)", "~0.06",
                         per_scenario["fig3"], SS, "max over the last 20 s"))
    if "fig5" in per_scenario:
        rows.append(_row("Fig. 6 steady-state distance (mu = 0.1)", "~0.01",
                         per_scenario["fig5"], SS, "max over the last 20 s"))
    if "fig3" in per_scenario and "fig5" in per_scenario:
        a, b = per_scenario["fig3"][SS], per_scenario["fig5"][SS]
        rows.append(("Ratio mu = 0.5 / mu = 0.1", "six times less",
                     _fmt(a / b, 3) if b else "n/a", "", "",
                     "ratio of the maxima"))
    if "alpha10" in per_scenario:
        rows.append(_row("Steady-state distance, alpha = 10", "<= 0.0015",
                         per_scenario["alpha10"], SS,
                         "max over the last 20 s"))
    if "fig7" in per_scenario:
        f = per_scenario["fig7"]
        rows.append(_row("Fig. 8 capture around the obstacle", "within 300 s",
                         f, "capture_time",
                         f"capture time in s: first entry into the "
                         f"{f['capture_delta']} ball after which the pursuer "
                         f"stays in it"))
        rows.append(_row("Fig. 8 steady-state distance", "(not stated)", f,
                         SS, "max over the last 50 s"))
    g = scenarios.PAPER_GAMMA_T
    rows.append(("Bound (16), alpha = 0.01", "400",
                 _fmt(gains.tracking_bound(0.01, 2.0, g)), "", "",
                 f"gamma_t = {g}; with the target's true bound "
                 f"{TRUE_GAMMA_T:.4g}: "
                 f"{_fmt(gains.tracking_bound(0.01, 2.0, TRUE_GAMMA_T))}"))
    rows.append(("Bound (16), alpha = 10", "0.4",
                 _fmt(gains.tracking_bound(10.0, 2.0, g)), "", "",
                 f"true gamma_t: "
                 f"{_fmt(gains.tracking_bound(10.0, 2.0, TRUE_GAMMA_T))}"))
    rows.append(("J-bar_s (15), mu = 0.5", "8", _fmt(gains.jbar_s(2.0, 0.5)),
                 "", "", "2 beta / mu"))
    rows.append(("J-bar_s (15), mu = 0.1", "40", _fmt(gains.jbar_s(2.0, 0.1)),
                 "", "", "2 beta / mu"))
    return rows


def _settings(solver: dict) -> str:
    if solver.get("rtol") is None:
        return f"{solver['method']}, fixed step {solver.get('dt')} s"
    return (f"{solver['method']}, rtol {solver['rtol']:g}, atol "
            f"{solver['atol']:g}, output every {solver.get('output_dt')} s")


def _integrator_note(per_scenario: dict) -> str:
    solver = next(iter(per_scenario.values()))["solver"]
    companion = solver.get("companion")
    if solver.get("rtol") is None:
        how = (f"classical RK4 with a fixed step of {solver.get('dt')} s, "
               f"evaluated on the step grid; a fixed step puts every switch "
               f"of sign on the step grid, a first-order error at each "
               f"crossing")
        est = ("each figure's error is estimated as twice its change when "
               "the step is halved") if companion else ""
    else:
        how = (f"{_settings(solver)}, with every switch of sign locked "
               f"between located zero crossings of its signal, and sliding "
               f"(Filippov) where the law slides")
        est = (f"each figure's error is estimated by a companion run at "
               f"rtol {companion['rtol']:g} (conservative: on the convergence "
               f"map of the documentation it was about ten times the true "
               f"error)"
               ) if companion else ""
    text = f"* **Integrator.** Every run uses {how}."
    if not est:
        return text + " No error estimates were computed (--no-convergence)."
    worst, worst_at, beyond = 0.0, None, []
    for key, f in per_scenario.items():
        for name, ok in (f.get("within_tolerance") or {}).items():
            err, value = f["errors"].get(name), f[name]
            if ok is False:
                beyond.append(f"{name} of {key}")
            if ok is not None and value and _resolved(f, name):
                rel = err / abs(value)
                if rel > worst:
                    worst, worst_at = rel, f"{name} of {key}"
    rtol = next(iter(per_scenario.values())).get("rtol", 0.02)
    text += f" {est[0].upper()}{est[1:]}."
    if beyond:
        text += (f" {len(beyond)} figure(s) exceed the {100 * rtol:g} % "
                 f"tolerance: {', '.join(beyond)}.")
    elif worst_at:
        text += (f" Every figure with a converged value is within its "
                 f"{100 * rtol:g} % tolerance; the largest estimate is "
                 f"{100 * worst:.2g} % ({worst_at}).")
    else:
        text += (f" Every figure with a converged value is within its "
                 f"{100 * rtol:g} % tolerance, its estimate within the "
                 f"figure's resolution.")
    return text


def _sliding_note(f: dict) -> str:
    sw = f.get("switching")
    if sw and sw.get("first_sliding") is not None:
        return (f"* **Sliding.** Law (7) slides on grad J = 0 from t = "
                f"{sw['first_sliding']:.4g} s: the switches hold their "
                f"equivalent values (Filippov's solution), so the steady-state "
                f"distance is {_fmt(f[SS])} (converged value 0; what remains "
                f"is the drift of the sliding solve), the switch rate has no "
                f"converged value (an ideal relay switches infinitely often), "
                f"and the control energy {_fmt(f['control_energy'], 6)} "
                f"includes the ideal relay's ripple (what a chattering run's "
                f"energy tends to as its step shrinks).  The paper's "
                f"non-vanishing distance is the chattering of a finite step.")
    return (f"* **Chattering.** Law (7)'s sign chatters at the step: the "
            f"steady-state distance {_fmt(f[SS])} is the chattering band of "
            f"the step (about beta dt per axis; its converged value is 0), "
            f"the paper's non-vanishing distance is the same effect at "
            f"Matlab's step.")


def write_report(path, per_scenario: dict, engine: str, total_seconds: float,
                 figures) -> None:
    """Write the Markdown report of a reproduction run."""
    lines = ["# smtrack reproduce: our numbers next to the paper's", "",
             f"Engine: `{engine}`; total wall time {total_seconds:.1f} s; "
             f"figures {', '.join(map(str, figures))}.", "",
             "| quantity | paper | ours | error estimate | within "
             "tolerance | note |", "|---|---|---|---|---|---|"]
    for row in paper_rows(per_scenario):
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "## Runs", "",
              "| scenario | settings | wall s (with companion) | switch "
              "events | final distance | steady-state max | capture time | "
              "s RMS | switches/s | control energy |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for key, f in per_scenario.items():
        events = (f.get("switching") or {}).get("events", "")
        lines.append(
            f"| {key} | {_settings(f['solver'])} | {f['wall_seconds']:.2f} "
            f"| {events} | {_fmt(f['final_distance'])} | {_fmt(f[SS])} "
            f"| {_fmt(f['capture_time'])} | {_fmt(f['s_rms'])} "
            f"| {_fmt(f['switch_rate'])} | {_fmt(f['control_energy'], 6)} |")
    notes = [_integrator_note(per_scenario)]
    if "fig1" in per_scenario:
        notes.append(_sliding_note(per_scenario["fig1"]))
    notes.append(NOTES)
    lines += ["", "## Why our numbers differ from the paper's", "",
              "\n".join(notes)]
    Path(path).write_text("\n".join(lines) + "\n")


NOTES = """\
* **Filtered loops.** In the dynamic loops the law uses tanh(eta s_new) and
  only the filter input is switched; the filter integrates the switching,
  and with its crossings located the figures converge (their estimates are
  in the table).  Differences from the paper's rounded values then come
  from what the paper did not state: its integrator and step, how it
  measured "steady state", and its J-bar (we use (13) with ||grad J|| and
  ||s_new||).
* **gamma_t.** The bounds (16) of 400 and 0.4 correspond to gamma_t = 2
  (= beta); the target's actual speed bound is ||[0.15, 1.9]|| = 1.906, which
  gives 390.6 and 0.39.  The scenarios give the controller gamma_t = 2.
* **Gain rule.** u0 uses the conservative M-bar (fbar / M_ + J + J_s + eps)
  (the disturbance divided by the smallest mass), not the paper's fbar / M-bar;
  with M = 1 both keep s_new on the surface."""
