"""The explorer from code: its figures are simulate's, stale slider
values are never run, and the figures table marks what is outside the
tolerance."""

import threading

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.explorer.controls import read_controls
from smtrack_blocks.explorer.latest_only import LatestOnly

pytest.importorskip("ipywidgets")

FIG3 = sb.scenarios.get("fig3")


def _same(a, b) -> bool:
    return all(a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k]))
               or abs(a[k] - b[k]) <= 1e-12 * abs(b[k]) for k in b)


@pytest.fixture(scope="module")
def fig3_explorer():
    return sb.explore(FIG3.with_options(), {"mu": (0.05, 2.0),
                                            "eta": (1.0, 100.0, "log")},
                      horizon=20.0, window=10.0)


@pytest.mark.filterwarnings("ignore::smtrack_blocks.errors.ConvergenceWarning")
@pytest.mark.parametrize("mu", [0.3, 0.8])
def test_set_returns_the_figures_of_the_same_simulate(fig3_explorer, mu):
    figures = fig3_explorer.set(mu=mu)
    expected = sb.metrics.summary(
        sb.simulate(FIG3, 20.0, params={"mu": mu, "eta": 10.0}),
        window=10.0)
    assert _same(figures, expected)
    assert _same(figures.error, expected.error)
    assert fig3_explorer.sliders["mu"].value == mu
    assert fig3_explorer.figures is figures
    assert fig3_explorer.response.params["mu"] == mu
    timing = fig3_explorer.timings[-1]
    assert timing["total"] >= timing["simulate"] + timing["draw"]
    # the code it shows runs the same set-up
    namespace = {}
    exec(fig3_explorer.code, namespace)
    assert _same(namespace["figures"], expected)


def test_the_sliders_start_at_the_systems_values(fig3_explorer):
    slider = fig3_explorer.sliders["eta"]
    assert type(slider).__name__ == "FloatLogSlider"
    assert slider.value == pytest.approx(10.0)
    assert (slider.min, slider.max) == (0.0, 2.0)


def test_a_slider_move_runs_in_the_background_and_redraws():
    explorer = sb.explore(FIG3, {"mu": (0.05, 2.0)}, horizon=5.0,
                          window=2.0, error_estimate=False)
    before = explorer.png
    explorer.sliders["mu"].value = 1.5
    assert explorer.wait(120)
    assert explorer.values["mu"] == 1.5
    assert explorer.response.params["mu"] == 1.5
    assert explorer.png != before
    assert "steady_state_max_distance" in explorer.table_html


def test_latest_only_drops_the_stale_requests():
    started, release = threading.Event(), threading.Event()

    def work(request):
        if request == 0:
            started.set()
            release.wait(10)

    runner = LatestOnly(work, lambda request, error: None)
    runner.request(0)
    assert started.wait(10)
    for value in range(1, 6):          # while 0 is in flight
        runner.request(value)
    release.set()
    assert runner.wait(10)
    assert runner.ran == [0, 5]


def test_a_failed_run_is_reported_not_lost():
    errors = []
    runner = LatestOnly(lambda r: 1 / r, lambda r, e: errors.append((r, e)))
    runner.request(0)
    assert runner.wait(10)
    (request, error), = errors
    assert request == 0 and isinstance(error, ZeroDivisionError)
    runner.request(2)                  # and the runner goes on
    assert runner.wait(10) and runner.ran == [0, 2]


@pytest.mark.filterwarnings("ignore::smtrack_blocks.errors.ConvergenceWarning")
def test_the_table_marks_the_figures_outside_the_tolerance():
    # a coarse fixed step: its doubled companion gap exceeds 2 % somewhere
    explorer = sb.explore(FIG3, {"mu": (0.05, 2.0)}, horizon=20.0,
                          window=10.0, method="rk4", dt=0.02)
    outside = explorer.figures.exceeding()
    assert outside
    marked = [name for name in explorer.figures
              if f'class="outside" data-figure="{name}"'
              in explorer.table_html]
    assert marked == outside
    within = [name for name, ok in
              explorer.figures.within_tolerance.items() if ok]
    assert all(f'class="within" data-figure="{name}"' in explorer.table_html
               for name in within)


def _lag(t, x, u, p):
    return -p.get("k", 1.0) * x + u


def _distance(t, x, u, p):
    return [abs(u[0] - 1.0)]


@pytest.mark.filterwarnings("ignore::smtrack_blocks.errors.ConvergenceWarning")
def test_a_users_own_loop_and_a_dropdown_that_rebuilds():
    builds = []

    def build(gain=2.0):
        builds.append(gain)
        plant = ct.nlsys(_lag, None, inputs=1, states=1, outputs=1,
                         params={"k": 1.0}, name="plant")
        meter = ct.nlsys(None, _distance, inputs=1, outputs=1, name="meter")
        feed = ct.ss([], [], [], [[gain]], inputs=1, outputs=1, name="feed")
        return ct.interconnect(
            [feed, plant, meter],
            connections=[["plant.u[0]", "feed.y[0]"],
                         ["meter.u[0]", "plant.y[0]"]],
            inplist=["feed.u[0]"], outlist=["meter.y[0]"],
            outputs=["distance"], name="users_loop")

    explorer = sb.explore(build, {"k": (0.5, 4.0), "gain": [1.0, 2.0]},
                          horizon=4.0, initial_state=[0.0])
    assert explorer.sliders["gain"].value == 2.0
    explorer.set(gain=1.0)
    explorer.set(k=3.0)
    explorer.set(gain=1.0, k=2.0)
    assert builds == [2.0, 1.0]        # each choice built once
    expected = sb.metrics.summary(
        sb.simulate(build(gain=1.0), 4.0, initial_state=[0.0],
                    params={"k": 2.0}),
        window=4.0 / 3.0)
    assert _same(explorer.figures, expected)
    assert "engine: compiled" in explorer.status


@pytest.mark.parametrize("spec, message", [
    ({"nope": (0, 1)}, "key 'nope' is not a parameter of the system"),
    ({"mu": (1.0, 0.5)}, r"\[.mu.\] = \(1.0, 0.5\) must be \(low, high\)"),
    ({"mu": (0.0, 1.0, "log")}, "a log slider's low end must be > 0"),
    ({"mu": (0.1, 1.0, "lin")}, "the third entry must be 'log'"),
    ({"mu": (0.6, 1.0)}, r"does not hold the system's value mu = 0.5"),
    ({"switch": (0.0, 1.0)}, "'switch' builds the diagram"),
    ({"obstacle_centres": (0.0, 1.0)}, "a slider moves a scalar"),
    ({}, "must be a non-empty dict"),
])
def test_bad_controls_are_named_before_any_run(spec, message):
    with pytest.raises((TypeError, ValueError), match=message):
        sb.explore(FIG3, spec)


def test_set_refuses_a_value_outside_its_control(fig3_explorer):
    with pytest.raises(ValueError, match=r"'mu' = 3.0 must be in the "
                                         r"slider's range \[0.05, 2\]"):
        fig3_explorer.set(mu=3.0)
    with pytest.raises(ValueError, match="'alpha' is not a control"):
        fig3_explorer.set(alpha=0.1)


def test_controls_read_without_widgets():
    controls = read_controls({"a": (1, 10, "log"), "b": ["x", "y"]},
                             {"a": 2.0}, {"b": "x"})
    assert [c.name for c in controls] == ["a", "b"]
    assert controls[0].log and (controls[0].low, controls[0].high) == (1, 10)
    assert controls[1].rebuilds and controls[1].choices == ("x", "y")


def _pixels(png: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def test_a_redraw_over_the_saved_axes_equals_a_full_drawing():
    from smtrack_blocks.explorer.drawing import RunPlot

    runs = [sb.simulate(FIG3, 20.0, params={"mu": mu}, error_estimate=False)
            for mu in (0.5, 0.45)]
    blitted = RunPlot(runs[0].output_labels, ("distance",))
    blitted.draw(runs[0], 10.0)
    background = blitted._background
    fast = blitted.draw(runs[1], 10.0)
    assert blitted._background is background      # the lines only
    full = RunPlot(runs[0].output_labels, ("distance",))
    full.draw(runs[0], 10.0)
    full._background = None                        # everything again
    slow = full.draw(runs[1], 10.0)
    assert full._background is not None
    assert np.abs(_pixels(fast) - _pixels(slow)).max() <= 1
    # and lines that leave the axes make new ones
    far = sb.simulate(FIG3, 20.0, params={"mu": 2.0}, error_estimate=False)
    blitted.draw(far, 10.0)
    assert blitted._background is not background


@sb.equation_block(states=1, inputs=1, params={"k": 2.0})
def _first_order(t, x, u, k):
    return k * (u[0] - x[0])


def test_an_equation_block_without_figures_shows_its_outputs():
    block = _first_order(name="first_order")
    explorer = sb.explore(block, {"k": (0.5, 10.0)}, horizon=3.0,
                          outputs=block.output_labels, inputs=1.0,
                          initial_state=[0.0])
    explorer.set(k=6.0)
    expected = sb.simulate(block, 3.0, 1.0, initial_state=[0.0],
                           params={"k": 6.0}, engine="compiled")
    assert np.array_equal(explorer.response.outputs, expected.outputs)
    assert explorer.figures is None
    assert "no figures" in explorer.table_html
    assert "inputs=1.0" in explorer.code


def _decay_by_a_computed_key(t, x, u, p):
    key = "k"
    return [-p[key] * x[0]]


def test_a_block_the_compiled_engine_cannot_take_says_so_on_screen():
    opaque = ct.nlsys(_decay_by_a_computed_key, None, states=1,
                      outputs=["distance"], params={"k": 1.0},
                      name="opaque")
    explorer = sb.explore(opaque, {"k": (0.5, 2.0)}, horizon=2.0,
                          initial_state=[1.0])
    explorer.widget
    explorer.set(k=1.5)
    assert explorer.response.solver["engine"] == "python-control"
    assert explorer.status.startswith("engine: python-control")
    reason = "reads params with a key that is not a string literal"
    assert reason in explorer.status
    assert reason in explorer._status.value


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_slider_on_an_fmu_plants_parameter(tmp_path):
    pytest.importorskip("fmpy")
    from smtrack_blocks.fmu import export_plant, fmu_block

    plant = fmu_block(export_plant(tmp_path / "plant.fmu"), "ME",
                      name="plant")
    loop = sb.dynamic_loop(mu=0.5, gamma_t=2.0, plant=plant,
                           plant_signals={"u": "u", "xp": "x", "vp": "v"})
    x0 = sb.initial_state(loop, xt=[1, 1])
    explorer = sb.explore(loop, {"mass": (0.5, 1.5)}, horizon=10.0,
                          window=5.0, initial_state=x0)
    figures = explorer.set(mass=1.3)
    expected = sb.metrics.summary(
        sb.simulate(loop, 10.0, initial_state=x0, params={"mass": 1.3},
                    engine="compiled"), window=5.0)
    assert _same(figures, expected)
    assert explorer.response.solver["engine"] == "compiled"


@pytest.mark.parametrize("spec, kwargs, error, message", [
    ({"switch": []}, {}, ValueError, r"\['switch'\] = \[\] needs at least "
                                     r"one choice"),
    ({"mu": ("a", 1.0)}, {}, TypeError, r"params\['mu'\] low.* = 'a' must "
                                        r"be a real number"),
    ({"mu": (0.1, float("inf"))}, {}, ValueError, "must be finite"),
    ({"mu": (0.05, 2.0)}, {"outputs": ("speed",)}, ValueError,
     r"'outputs' = \['speed'\]: the system has no output 'speed'"),
])
def test_more_bad_arguments_are_named_before_any_run(spec, kwargs, error,
                                                     message):
    with pytest.raises(error, match=message):
        sb.explore(FIG3, spec, **kwargs)


def test_a_system_needs_a_horizon_and_a_system_must_be_one():
    with pytest.raises(TypeError, match="explore needs 'horizon' for a "
                                        "system that is not a scenario"):
        sb.explore(_first_order(name="lag"), {"k": (0.5, 10.0)})
    with pytest.raises(TypeError, match=r"parameter 'system' = 3 must be a "
                                        r"Scenario"):
        sb.explore(3, {"k": (0.5, 10.0)})
