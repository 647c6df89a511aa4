"""Model Exchange FMU blocks on the compiled engine: the FMI calls made from
the fused kernel through the FMU's function pointers."""

import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled import UnsupportedBlockError
from smtrack_blocks.fmu import fmu_block

# several seconds each (clusters, FMU runs, compiles): pytest -m "not slow"
# leaves them out of the quick loop
pytestmark = [pytest.mark.filterwarnings("ignore::UserWarning"),
              pytest.mark.slow]

CASE = {"mass": 2.0, "damping": 0.3, "disturbance_amplitude[0]": 0.7,
        "disturbance_frequency[0]": 1.3, "disturbance_phase[0]": 0.4}
SIGNALS = {"u": "u", "xp": "x", "vp": "v"}


@pytest.mark.parametrize("version", [2, 3])
def test_an_me_step_on_the_default_engine_is_analytic(fmus, version,
                                                      analytic):
    block = fmu_block(fmus[version], "ME", params=CASE)
    T = np.linspace(0.0, 3.0, 301)
    U = np.vstack([np.full_like(T, 1.5), np.zeros_like(T)])
    x, v = analytic(T, 0.5, -0.2, 1.5, 2.0, 0.3, 0.7, 1.3, 0.4)
    # engine='auto' (whichever answers first) and the compiled engine
    for engine in ("auto", "compiled"):
        r = sb.simulate(block, T, initial_state=[0.5, 0.0, -0.2, 0.0], inputs=U,
                        rtol=1e-12, atol=1e-13, error_estimate=False,
                        engine=engine)
        assert np.abs(np.asarray(r.outputs)[0] - x).max() < 1e-8
        assert np.abs(np.asarray(r.outputs)[2] - v).max() < 1e-8
    assert r.solver["engine"] == "compiled"


@pytest.mark.parametrize("version", [2, 3])
def test_the_fig5_loop_with_an_me_fmu_agrees_with_python_control(fmus,
                                                                 version):
    plant = fmu_block(fmus[version], "ME", name="plant")
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, plant=plant,
                           plant_signals=SIGNALS)
    x0 = sb.initial_state(loop, xt=[1, 1])
    with warnings.catch_warnings():
        warnings.simplefilter("error", sb.EngineFallbackWarning)
        assert sb.choose_engine(loop) == "compiled"
    run = dict(method="rk4", error_estimate=False)
    ours = sb.simulate(loop, 1.0, initial_state=x0, **run)
    theirs = sb.simulate(loop, 1.0, initial_state=x0, engine="python-control", **run)
    assert np.max(np.abs(ours.outputs - theirs.outputs)) <= 1e-9
    # params reach the FMU on each compiled run (reset and initialized)
    heavy = sb.simulate(loop, 1.0, initial_state=x0, params={"mass": 3.0}, **run)
    ref = sb.simulate(loop, 1.0, initial_state=x0, params={"mass": 3.0},
                      engine="python-control", **run)
    assert np.max(np.abs(heavy.outputs - ref.outputs)) <= 1e-9
    assert np.max(np.abs(heavy.outputs - ours.outputs)) > 1e-6
    # and against the Python plant on the default (adaptive) engine
    python = sb.simulate(sb.dynamic_loop(mu=0.1, gamma_t=2.0), 1.0, initial_state=x0)
    fmu = sb.simulate(loop, 1.0, initial_state=x0)
    i = list(loop.output_labels).index("xp[0]")
    j = list(python.output_labels).index("xp[0]")
    assert np.max(np.abs(np.asarray(fmu.outputs)[i:i + 2]
                         - np.asarray(python.outputs)[j:j + 2])) <= 1e-9


def test_a_batch_of_an_fmu_loop_runs_one_at_a_time_on_the_kernel(fmus):
    plant = fmu_block(fmus[3], "ME", name="plant")
    loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0, plant=plant,
                           plant_signals=SIGNALS)
    x0 = sb.initial_state(loop, xt=[1, 1])
    with pytest.raises(UnsupportedBlockError, match=r"'plant'.*several "
                                                    r"threads"):
        sb.simulate_batch(loop, [{}, {}], x0, timepts=0.1, engine="compiled")
    rows = [{"mass": 1.0}, {"mass": 3.0}, {"mass": -1.0}]
    with pytest.warns(sb.EngineFallbackWarning, match=r"one at a time on "
                      r"the compiled engine: block\(s\) \['plant'\]"):
        with pytest.warns(RuntimeWarning, match=r"1 of 3 runs failed.*run 2"):
            table, traj = sb.simulate_batch(loop, rows, x0, horizon=3.0,
                                            window=1.0,
                                            return_trajectories=True)
    assert list(table["success"]) == [True, True, False]
    assert np.isnan(table.loc[2, "final_distance"])
    for r in (0, 1):
        single = sb.simulate(loop, 3.0, initial_state=x0, params=rows[r])
        assert single.solver["engine"] == "compiled"
        figures = sb.metrics.summary(single, window=1.0, warn=False)
        for name in ("final_distance", "steady_state_max_distance",
                     "reaching_time"):
            assert table.loc[r, name] == figures[name]
            assert table.loc[r, f"{name}_error"] == figures.error[name]
        np.testing.assert_array_equal(traj.outputs[r], single.outputs)
        assert traj.response(r).params["mass"] == rows[r]["mass"]
    assert table.loc[0, "final_distance"] != table.loc[1, "final_distance"]


@pytest.mark.parametrize("version", [2, 3])
def test_a_sampled_loop_with_a_cs_fmu_runs_compiled_and_agrees(fmus,
                                                               version):
    from smtrack_blocks.blocks.rates import sampled_loop

    dt = 1e-3
    python_loop = sb.dynamic_loop(mu=0.1, gamma_t=2.0)
    x0 = sb.initial_state(python_loop, xt=[1, 1])
    loop = sampled_loop(python_loop, dt, replace={
        "plant": fmu_block(fmus[version], "CS", dt=dt, name="plant")})
    assert sb.choose_engine(loop) == "compiled"
    T = dt * np.arange(1001)
    ours = sb.simulate(loop, T, initial_state=x0)
    assert ours.solver["engine"] == "compiled"
    theirs = ct.input_output_response(loop, T, 0, x0)
    assert np.max(np.abs(ours.outputs - theirs.outputs)) <= 1e-12
    again = sb.simulate(loop, T, initial_state=x0)          # reset and initialized again
    assert np.max(np.abs(again.outputs - ours.outputs)) == 0.0
