"""simulate_batch: equal to single runs, in-kernel metrics equal summary()."""

import numpy as np
import pandas as pd
import pytest

import smtrack_blocks as sb
from smtrack_blocks.simulation.batches import simulate_batch
from smtrack_blocks.metrics import summary

HORIZON, WINDOW = 2.0, 0.5
ROWS = [{"mu": 0.5}, {"mu": 0.2, "beta": 2.5}, {"eta": 5.0},
        {"mass": 1.4, "disturbance_amplitude": 0.5}]


def _x0(sys, n=len(ROWS)):
    x0 = sb.initial_state(sys, xt=[1.0, 1.0])
    X0 = np.tile(x0, (n, 1))
    X0[:, 0] += np.linspace(0.0, 0.3, n)   # a different start per run
    return X0


def test_batch_equals_loop_of_single_runs(sign_loop, sign_compiled):
    X0 = _x0(sign_loop)
    table, traj = simulate_batch(sign_compiled, ROWS, X0, horizon=HORIZON,
                                 window=WINDOW, return_trajectories=True)
    assert list(table["mu"].iloc[:2]) == [0.5, 0.2]
    assert table["success"].all()
    for i, row in enumerate(ROWS):
        single = sign_compiled.run(HORIZON, X0[i], params=row)
        np.testing.assert_array_equal(traj.states[i], single.states)
        expected = summary(single, window=WINDOW)
        for key, value in expected.items():
            np.testing.assert_allclose(table.loc[i, key], value, rtol=1e-12,
                                       atol=1e-12, err_msg=key)


def test_in_kernel_metrics_equal_summary_on_same_trajectory(sign_compiled,
                                                             sign_loop):
    X0 = _x0(sign_loop, 2)
    table, traj = simulate_batch(sign_compiled, [{}, {"mu": 0.1}], X0,
                                 horizon=HORIZON, window=WINDOW, delta=0.5,
                                 s_tol=0.05, return_trajectories=True)
    for i in range(2):
        expected = summary(traj.response(i), window=WINDOW, delta=0.5,
                           s_tol=0.05)
        got = table.loc[i, list(expected)].astype(float).to_numpy()
        np.testing.assert_allclose(got, list(expected.values()), rtol=1e-12,
                                   atol=1e-12)
    # the figures are not trivially equal across runs
    assert table.loc[0, "s_rms"] != table.loc[1, "s_rms"]


def test_dataframe_rows_and_failure_flag(sign_compiled, sign_loop):
    frame = pd.DataFrame({"mu": [0.5, 0.3]})
    table = simulate_batch(sign_compiled, frame, _x0(sign_loop, 2)[0],
                           horizon=0.5, window=0.2)
    assert len(table) == 2 and table["success"].all()
    # A blow-up (huge fixed step of a stiff filter) is reported, not raised.
    with pytest.warns(sb.metrics.ConvergenceWarning, match="1 of 1 runs"):
        bad = simulate_batch(sign_compiled, [{"mu": 1e-9}], None,
                             horizon=0.5, window=0.2, dt=0.01, method="rk4")
    assert not bad["within_tolerance"].iloc[0]
    assert not bad["success"].iloc[0]
    assert np.isnan(bad["s_rms"].iloc[0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(params=[{"mu": float("nan")}]), r"row 0.*'mu'.*nan.*finite"),
    (dict(params=[{}, {"mu": -1.0}]), r"row 1.*'mu'.*> 0"),
    (dict(params=[{"mew": 1.0}]), r"row 0.*'mew'"),
    (dict(params=[{}, {}], initial_states=np.zeros((3, 8))), r"2 rows.*3"),
    (dict(initial_states=np.zeros((2, 5))), r"shape \(2, 5\).*\(R, 8\)"),
    (dict(initial_states=np.full((1, 8), np.nan)), r"row 0.*finite"),
    (dict(params={"mu": 0.5}), r"list of dicts"),
    (dict(params=[], initial_states=None), r"empty"),
    (dict(method="LSODA"), r"'LSODA' is not available in the compiled"),
    (dict(rtol=-1.0), r"'rtol' = -1.0 must be a finite number > 0"),
    (dict(figure_rtol=0.0), r"'figure_rtol' = 0.0 must be finite and > 0"),
    (dict(window=-1.0), r"'window'"),
    (dict(return_trajectories=True, max_memory=1000), r"max_memory"),
])
def test_bad_batch_inputs_rejected_before_work(sign_compiled, kwargs, match,
                                               monkeypatch):
    def no_work(name):
        raise AssertionError(f"kernel {name} reached with bad input")

    monkeypatch.setattr(sign_compiled, "kernel", no_work)
    with pytest.raises((ValueError, TypeError), match=match):
        simulate_batch(sign_compiled, **{"horizon": 1.0, "window": 0.5,
                                         **kwargs})


def test_unbounded_max_memory_is_still_bounded_by_the_machine(
        sign_compiled, monkeypatch):
    from smtrack_blocks.framework import checks

    def no_work(name):
        raise AssertionError(f"kernel {name} reached")

    monkeypatch.setattr(sign_compiled, "kernel", no_work)
    monkeypatch.setattr(checks, "available_memory", lambda: 10 * 2**20)
    with pytest.raises(MemoryError, match=r"return_trajectories \(100 runs x "
                       r"1001 times x \d+ signals\) needs .* GiB but this "
                       r"machine has 0.00977 GiB available"):
        simulate_batch(sign_compiled, params=[{}] * 100, horizon=1.0,
                       window=0.5, return_trajectories=True,
                       max_memory=float("inf"))
    with pytest.raises(ValueError, match=r"'max_memory' = nan must be > 0"):
        simulate_batch(sign_compiled, horizon=1.0, window=0.5,
                       max_memory=float("nan"))


GAINS = {"mass": 1.2}      # a dict numba cannot take into compiled code


def _dict_plant(t, x, u, params):
    m = GAINS["mass"]
    return np.array([x[2], x[3], u[0] / m, u[1] / m])


def test_a_batch_of_a_loop_numba_refuses_runs_one_at_a_time_on_python_control():
    import control as ct

    plant = ct.nlsys(_dict_plant, lambda t, x, u, params: x,
                     inputs=["u[0]", "u[1]"], states=4,
                     outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                     name="dict_plant")
    loop = sb.dynamic_loop(mu=0.5, gamma_t=2.0, plant=plant)
    rows = [{"mu": 0.5}, {"mu": 0.2}]
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    settings = dict(method="RK45", rtol=1e-6, atol=1e-8, error_estimate=False)
    with pytest.raises(sb.errors.UnsupportedBlockError, match="dict_plant"):
        simulate_batch(loop, rows, x0, horizon=1.0, window=0.5,
                       engine="compiled", **settings)
    with pytest.warns(sb.EngineFallbackWarning, match=r"one at a time on "
                      r"python-control \(slow\): block 'dict_plant'"):
        table = simulate_batch(loop, rows, x0, horizon=1.0, window=0.5,
                               **settings)
    assert list(table.columns[:2]) == ["mu", "success"]
    for r, row in enumerate(rows):
        single = sb.simulate(loop, 1.0, initial_state=x0, params=row,
                             engine="python-control", **settings)
        figures = summary(single, window=0.5, warn=False)
        for name in ("final_distance", "steady_state_max_distance", "s_rms"):
            assert table.loc[r, name] == figures[name]
    assert table.loc[0, "s_rms"] != table.loc[1, "s_rms"]
    # bad rows are named before the first run
    with pytest.raises(ValueError, match=r"run 1: params: no block .* "
                                         r"\['mux'\]"):
        simulate_batch(loop, [{"mu": 0.5}, {"mux": 1.0}], x0, horizon=1.0,
                       engine="python-control")


def test_rows_packed_once_per_block_values_equal_rows_packed_alone():
    # simulate_batch packs a block once per distinct set of its values: the
    # rows must be what packing each row alone gives, and a bad row still
    # names itself and the rule
    from smtrack_blocks.simulation.batches import _pack_rows

    compiled = sb.compile(sb.scenarios.get("fig3").system())
    rows = [{"mass": 0.7}, {"mass": 1.3, "alpha": 0.2}, {"alpha": 0.2},
            {}, {"mass": 0.7}, {"beta": 3.0, "mu": 0.25}]
    packed = _pack_rows(compiled, rows)
    for row, got in zip(rows, packed):
        np.testing.assert_array_equal(got, compiled.pack(row))
    assert len({tuple(np.nan_to_num(r)) for r in packed}) == 5
    with pytest.raises(ValueError, match=r"params row 2: .*mass"):
        _pack_rows(compiled, [{"mass": 1.0}, {"mass": 1.2},
                              {"mass": -1.0}])
    # values coerced once per batch are told apart by their bits (a signed
    # zero is not the zero), and a block's own rule is checked on every
    # set of values all the same
    rows = [{"target_phase": 0.0}, {"target_phase": -0.0},
            {"target_phase": [[0.0], [-0.0]]}]
    packed = _pack_rows(compiled, rows)
    for row, got in zip(rows, packed):
        np.testing.assert_array_equal(got, compiled.pack(row))
        assert (np.signbit(got) == np.signbit(compiled.pack(row))).all()
    assert len({tuple(np.signbit(r)) for r in packed}) == 3
    with pytest.raises(ValueError, match=r"params row 1: .*mass_max"):
        _pack_rows(compiled, [{"mass_max": 2.0},
                              {"mass_min": 3.0, "mass_max": 2.0}])
    # the names found once per batch still refuse a misspelt one in a later
    # row, naming the row, the name and the known ones
    with pytest.raises(ValueError, match=r"params row 2: params: no block of "
                                         r"'dynamic_loop' has parameter\(s\) "
                                         r"\['masss'\]; known are \['alpha'"):
        _pack_rows(compiled, [{"mass": 1.0}, {"mass": 1.1}, {"masss": 1.2}])


def test_adaptive_rows_run_in_the_order_of_what_varies():
    from smtrack_blocks.simulation.batches import _neighbour_order

    PP = np.array([[1.0, 0.3, 7.0], [1.0, 0.1, 7.0], [1.0, 0.2, 7.0]])
    X0 = np.zeros((3, 2))
    assert _neighbour_order(PP, X0).tolist() == [1, 2, 0]
    assert _neighbour_order(PP[[1, 2, 0]], X0) is None     # sorted already
    assert _neighbour_order(np.ones((3, 3)), X0) is None   # nothing varies
    # NaN mode slots equal in every row do not count as varying
    PP[:, 0] = np.nan
    assert _neighbour_order(PP, X0).tolist() == [1, 2, 0]
