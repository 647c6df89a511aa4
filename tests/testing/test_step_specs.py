"""assert_step_response: a spec passes only with its error taken against
it, fails only with its error taken for it, and is inconclusive between;
its message names each spec, its bound and the setting that decides it."""

import re

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.testing import assert_step_response

# zeta = 0.5, wn = 2: overshoot 16.3 %, settling time (2 %) about 4 s
LOOP = ct.feedback(ct.tf([4.0], [1.0, 2.0, 0.0]), name="servo")


def test_specs_that_hold_pass_and_return_their_verdicts():
    verdicts = assert_step_response(LOOP, overshoot=20, settling_time=5.0,
                                    final_value=(1.0, 1e-3))
    assert [v.outcome for v in verdicts] == ["pass"] * 3
    assert verdicts[0].value == pytest.approx(16.3033, abs=1e-3)


def test_a_broken_spec_fails_with_a_table_and_a_png(tmp_path):
    with pytest.raises(AssertionError) as failure:
        assert_step_response(LOOP, save_to=tmp_path, overshoot=10,
                             rise_time=2.0)
    message = str(failure.value)
    assert re.search(r"overshoot\s+<= 10 %\s+16\.30\d* ± [\d.e-]+ %\s+fail",
                     message)
    assert re.search(r"rise_time\s+<= 2 s\s+.*pass", message)
    png = tmp_path / "step_response_servo.png"
    assert png.exists() and str(png) in message


def test_a_margin_inside_the_resolution_is_inconclusive_until_decided(
        tmp_path):
    info = sb.step_info(LOOP)
    bound = info["SettlingTime"] + 0.3 * info.resolution["SettlingTime"]
    with pytest.raises(AssertionError, match="inconclusive") as failure:
        assert_step_response(LOOP, save_to=tmp_path, settling_time=bound)
    advice = re.search(r"decide it with (T=np\.linspace\([^)]*\))",
                       str(failure.value)).group(1)
    # the advice decides it
    T = eval(advice[2:], {"np": np})
    verdict, = assert_step_response(LOOP, T, settling_time=bound)
    assert verdict.outcome == "pass"


def test_inconclusive_on_a_switching_loop_names_what_decides_it(
        tmp_path, saturating_loop):
    loop = saturating_loop
    info = sb.step_info(loop, 20.0)
    bound = info["Overshoot"] + 0.2 * info.resolution["Overshoot"]
    # follow the advice (a finer grid, then tighter tolerances) until the
    # spec is decided
    options, message = {}, None
    for _ in range(4):
        try:
            verdict, = assert_step_response(loop, 20.0, save_to=tmp_path,
                                            overshoot=bound,
                                            simulate_options=options)
            break
        except AssertionError as failure:
            message = str(failure)
        assert "inconclusive" in message
        advice = re.search(r"decide it with (.*)$", message, re.M).group(1)
        options.update({key: float(value) for key, value in
                        re.findall(r"(dt|rtol|atol)=([\d.e-]+)", advice)})
    assert message is not None          # it was inconclusive at first
    assert verdict.outcome == "pass"


@pytest.mark.parametrize("specs, error, message", [
    ({"overshot": 3}, TypeError, "unknown spec 'overshot'"),
    ({"overshoot": "10"}, ValueError, "spec 'overshoot' = '10'"),
    ({"final_value": (1.0, -0.1)}, ValueError, "tolerance >= 0"),
    ({"rise_time": float("nan")}, ValueError, "finite upper bound"),
    ({}, TypeError, "at least one spec"),
])
def test_bad_specs_are_refused_before_any_run(monkeypatch, specs, error,
                                              message):
    import smtrack_blocks.testing.step_specs as module

    monkeypatch.setattr(module, "step_info", lambda *a, **k: 1 / 0)
    with pytest.raises(error, match=message):
        assert_step_response(LOOP, **specs)


def test_a_system_with_several_outputs_needs_one_named():
    with pytest.raises(ValueError, match="parameter 'output' is required"):
        assert_step_response(ct.rss(2, 2, 1), overshoot=10)


def test_the_png_draws_the_output_the_specs_are_about(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = []
    monkeypatch.setattr(plt, "close", kept.append)      # keep the figure
    # two outputs: y[0] = x, y[1] = 2 x; the spec is about y[1]
    two = ct.ss([[-1.0]], [[1.0]], [[1.0], [2.0]], [[0.0], [0.0]],
                name="two")
    with pytest.raises(AssertionError):
        assert_step_response(two, output=1, save_to=tmp_path,
                             final_value=(1.0, 1e-3))
    drawn = kept[0].axes[0].lines[0].get_ydata()
    assert drawn[-1] == pytest.approx(2.0, rel=1e-2)    # y[0] ends at 1
    plt.close("all")


def test_step_info_of_several_outputs_simulates_once_per_input(monkeypatch):
    import smtrack_blocks.simulation.step_responses as module

    calls = []
    step_response = module.step_response
    monkeypatch.setattr(module, "step_response", lambda *a, **k: (
        calls.append(k.get("input")) or step_response(*a, **k)))
    sys = ct.ss([[-1.0, 0.5], [-0.5, -2.0]], [[1.0, 0.0], [0.3, 1.0]],
                [[1.0, 0.0], [0.2, 1.0]], 0.0)
    info = sb.step_info(sys)
    assert calls == [0, 1]                 # not once per output and input
    assert info[1][0] == pytest.approx(ct.step_info(sys)[1][0], rel=1e-9)
