"""The sweep on the real compiled batch engine (skipped until it lands)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from smtrack_blocks.paper import scenarios
from smtrack_blocks.sweep import robustness, sweep
from smtrack_blocks.sweep.params import ParameterInfo


def _engine():
    try:
        from smtrack_blocks.simulation.batches import simulate_batch
    except ImportError:
        return None
    return simulate_batch if callable(simulate_batch) else None


pytestmark = pytest.mark.skipif(
    _engine() is None,
    reason="smtrack_blocks.simulation.batches.simulate_batch has not landed yet")

METRICS = ["final_distance", "steady_state_max_distance",
           "steady_state_mean_distance", "capture_time", "reaching_time",
           "switch_rate", "s_rms", "control_energy", "success"]


def test_sweep_rows_are_the_batch_engine_rows():
    grid = {"mu": [0.1, 0.5], "mass": [0.6, 1.4]}
    table = sweep("fig3", grid=grid, horizon=10.0, window=5.0, chunk_size=3,
                  progress=False)
    sc = scenarios.get("fig3")
    system = sc.build()
    info = ParameterInfo(system, sc.params)
    params = [info.overrides(r) for r in table[list(grid)].to_dict("records")]
    direct = _engine()(system, params=params,
                       initial_states=np.tile(sc.initial_state(system), (4, 1)),
                       timepts=10.0, dt=sc.dt, window=5.0,
                       delta=0.1, s_tol=1e-2)
    columns = METRICS + [f"{m}_error" for m in METRICS[:-1]] + [
        "within_tolerance"]
    pd.testing.assert_frame_equal(table[columns], direct[columns].reset_index(
        drop=True), check_exact=True)
    assert table["success"].all() and table["within_tolerance"].all()


def test_robustness_on_the_engine():
    result = robustness("fig3", runs=4, seed=0, horizon=10.0, window=5.0,
                        progress=False)
    s = result.summary
    assert s["runs"] == 4 and s["tracking_bound"] == pytest.approx(400.0)
    # s(0) = alpha (x_p - x_t) = 0.01 * [-1, -1] for every draw
    assert np.allclose(result.table["s0_norm"], 0.01 * np.sqrt(2))
    assert s["within_bound"] == int((result.table["steady_state_max_distance"]
                                     <= 400.0).sum())


# RK4 at 1 ms is not converged on these figures (docs, numerics): the
# comparison is of the two kernels, not of the figures
@pytest.mark.filterwarnings(
    "ignore::smtrack_blocks.metrics.ConvergenceWarning")
def test_robustness_at_a_fixed_step_runs_in_lanes_as_one_run_per_thread():
    # a chunk of 64 fixed-step runs in SIMD lanes (the default compiles
    # them for a sweep long enough to repay them; asked for here): the rows
    # are those of one run per thread to rounding
    import functools

    import smtrack_blocks as sb
    from smtrack_blocks.simulation.batches import simulate_batch

    kwargs = dict(runs=64, seed=3, horizon=8.0, window=4.0, method="rk4",
                  progress=False)
    lanes = robustness("fig3", runner=functools.partial(
        simulate_batch, lanes=True), **kwargs).table
    scalar = robustness("fig3", runner=functools.partial(
        simulate_batch, lanes=False), **kwargs).table
    log = sb.compile(sb.scenarios.get("fig3").system()).compile_log
    assert any(name.startswith("_batch_lanes_rk4") for name in log)
    assert lanes["success"].all()
    for name in METRICS + [f"{m}_error" for m in METRICS[:-1]]:
        np.testing.assert_allclose(lanes[name], scalar[name], rtol=1e-9,
                                   atol=1e-300, err_msg=name)
