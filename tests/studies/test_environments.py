"""Structured environments: the obstacle generators, the fixed-slot batch
rows, the local-minimum detector (on constructed signals and on simulated
runs) and the ``environments`` study."""

import json
import math

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.blocks import obstacle_fields as env
from smtrack_blocks.blocks import potential_functions as potentials

BOX = [[-2.0, -2.0], [14.0, 14.0]]


# -- random_environment ---------------------------------------------------

def test_a_seed_gives_one_environment_within_its_ranges():
    a = env.random_environment(7, BOX)
    b = env.random_environment(np.random.default_rng(7), BOX)
    assert len(a) == len(b) and 10 <= len(a) <= 30
    for (ca, ma, sa), (cb, mb, sb_) in zip(a, b):
        np.testing.assert_array_equal(ca, cb)
        assert (ma, sa) == (mb, sb_)
    other = env.random_environment(8, BOX)
    assert len(other) != len(a) or any(
        not np.array_equal(x[0], y[0]) for x, y in zip(a, other))
    lo, hi = np.array(BOX)
    for centre, magnitude, spread in a:
        assert np.all(lo <= centre) and np.all(centre <= hi)
        assert 10.0 <= magnitude <= 50.0 and 0.5 <= spread <= 1.5


def test_the_count_is_drawn_over_its_whole_inclusive_range():
    counts = {len(env.random_environment(s, BOX, count=(10, 12),
                                         spread=0.2)) for s in range(40)}
    assert counts == {10, 11, 12}
    assert len(env.random_environment(0, BOX, count=3)) == 3


def test_no_obstacle_sits_within_its_clearance_of_the_points_kept_clear():
    clear = np.array([[0.0, 0.0], [10.0, 10.0], [10.0, 12.0]])
    for seed in range(5):
        for centre, _, spread in env.random_environment(
                seed, BOX, clear_of=clear, clearance=3.0):
            gap = np.min(np.linalg.norm(clear - centre, axis=1))
            assert gap >= 3.0 * spread


@pytest.mark.parametrize("kwargs, match", [
    ({"box": [[0, 0], [0, 5]]}, "'box'"),
    ({"box": [0, 5]}, "'box'"),
    ({"count": (12, 10)}, "'count'"),
    ({"count": 2.5}, "'count'"),
    ({"magnitude": (-1.0, 5.0)}, "'magnitude'"),
    ({"spread": 0.0}, "'spread'"),
    ({"clearance": -1.0}, "'clearance'"),
    ({"max_tries": 0}, "'max_tries'"),
    ({"clear_of": [[0.0, 0.0, 0.0]]}, "'clear_of'"),
])
def test_bad_generator_arguments_are_named(kwargs, match):
    kwargs = {"box": BOX, **kwargs}
    with pytest.raises(ValueError, match=match):
        env.random_environment(0, **kwargs)


def test_a_box_with_no_room_at_the_clearance_says_so():
    with pytest.raises(ValueError, match="no centre in box"):
        env.random_environment(0, [[0, 0], [1, 1]], clear_of=[[0.5, 0.5]],
                               spread=1.0, clearance=5.0, max_tries=50)
    with pytest.raises(TypeError, match="'rng_or_seed'"):
        env.random_environment("seven", BOX)


# -- corridor ---------------------------------------------------------------

def test_a_corridor_is_two_walls_either_side_of_its_axis():
    walls = env.corridor([0.0, 0.0], [2.0, 0.0], 4.0, 2.0, magnitude=7.0,
                         spread=1.0)
    centres = np.array([c for c, _, _ in walls])
    np.testing.assert_allclose(centres, [[x, 1.0] for x in range(5)]
                               + [[x, -1.0] for x in range(5)])
    assert {(a, s) for _, a, s in walls} == {(7.0, 1.0)}
    # a spacing that does not divide the length: neighbours get closer
    walls = env.corridor([1.0, 1.0], [0.0, 1.0], 4.0, 1.0, spacing=1.5)
    ys = [c[1] for c, _, _ in walls[:4]]
    np.testing.assert_allclose(ys, [1.0, 1 + 4 / 3, 1 + 8 / 3, 5.0])
    assert all(c[0] == pytest.approx(0.5) for c, _, _ in walls[:4])
    # a length that is a whole number of spacings in floating point
    assert len(env.corridor([0, 0], [1, 1], 9.0, 2.0,
                            spacing=9.0 / 14)) == 30


def test_a_corridor_wall_is_flat_to_its_ripple_bound():
    for ratio, bound in ((1.5, 3.2e-4), (1.0, 1e-8)):
        walls = env.corridor([0.0, 0.0], [1.0, 0.0], 30.0, 4.0, spread=1.0,
                             spacing=ratio)
        along = np.linspace(10.0, 20.0, 401)      # far from both ends
        height = [potentials.potential([x, 2.0], [x, 2.0],
                                       *_columns(walls)) for x in along]
        assert max(height) / min(height) - 1 <= 2 * bound


def _columns(obstacles):
    return ([c for c, _, _ in obstacles], [a for _, a, _ in obstacles],
            [s for _, _, s in obstacles])


@pytest.mark.parametrize("args, match", [
    (([0, 0, 0], [1, 0], 4.0, 2.0), "'start'"),
    (([0, 0], [0, 0], 4.0, 2.0), "'direction'"),
    (([0, 0], [1, 0], 0.0, 2.0), "'length'"),
    (([0, 0], [1, 0], 4.0, -2.0), "'width'"),
])
def test_bad_corridor_arguments_are_named(args, match):
    with pytest.raises(ValueError, match=match):
        env.corridor(*args)


# -- fixed-slot rows --------------------------------------------------------

def test_padded_slots_leave_the_potential_unchanged():
    obstacles = env.random_environment(3, BOX, count=4)
    padded = env.pad_obstacles(obstacles, 30)
    assert len(padded) == 30 and all(a == 0.0 for _, a, _ in padded[4:])
    for xp in ([1.0, 2.0], [6.0, 5.0], [12.0, -1.0]):
        np.testing.assert_allclose(
            potentials.potential_gradient(xp, [10, 10], *_columns(padded)),
            potentials.potential_gradient(xp, [10, 10],
                                          *_columns(obstacles)), rtol=1e-12)
    params = env.obstacle_params(obstacles, 30)
    assert params["obstacle_centres"].shape == (30, 2)
    np.testing.assert_array_equal(params["obstacle_magnitudes"][4:], 0.0)
    assert env.obstacle_params([], 3, n=2)["obstacle_spreads"].tolist() == \
        [1.0, 1.0, 1.0]


def test_slot_rules_and_bad_obstacles_are_named():
    with pytest.raises(ValueError, match="'m' = 2"):
        env.pad_obstacles(env.corridor([0, 0], [1, 0], 1.0, 1.0), 2)
    with pytest.raises(ValueError, match="'n'"):
        env.obstacle_params([])
    with pytest.raises(ValueError, match="obstacle 1 .* magnitude >= 0"):
        env.obstacle_params([([0, 0], 1.0, 1.0), ([1, 1], -1.0, 1.0)], 3)
    with pytest.raises(ValueError, match="obstacle 1 centre"):
        env.pad_obstacles([([0, 0], 1.0, 1.0), ([1, 1, 1], 1.0, 1.0)], 3)


def test_the_loop_takes_empty_slots_and_refuses_a_negative_magnitude():
    loop = _slot_loop()
    compiled = sb.compile(loop)
    compiled.pack(env.obstacle_params([], 30, n=2))    # magnitude 0: allowed
    bad = env.obstacle_params([], 30, n=2)
    bad["obstacle_magnitudes"][3] = -1.0
    with pytest.raises(ValueError, match="obstacle_magnitudes"):
        sb.simulate_batch(compiled, [bad], horizon=1.0)


# -- the detector on constructed signals -----------------------------------

T = np.round(np.arange(0.0, 10.0 + 1e-9, 0.1), 10)


def _signals(low_from, low_to, distance=5.0):
    """||grad J|| 1 except 0.01 on [low_from, low_to]; constant distance."""
    g = np.where((T >= low_from - 1e-9) & (T <= low_to + 1e-9), 0.01, 1.0)
    return g, np.full_like(T, distance)


def _episodes(g, d, min_duration=3.0):
    return env.local_minimum_episodes(T, g, d, grad_tol=0.1, delta=0.1,
                                      min_duration=min_duration)


def test_an_episode_counts_from_its_minimum_duration_on():
    assert _episodes(*_signals(2.0, 4.9)) == []               # 2.9 s
    assert _episodes(*_signals(2.0, 5.0)) == [(2.0, 5.0)]     # exactly 3 s
    assert _episodes(*_signals(2.0, 5.1)) == [(2.0, 5.1)]


def test_near_the_target_a_small_gradient_is_tracking_not_a_trap():
    assert _episodes(*_signals(2.0, 8.0, distance=0.05)) == []
    g, d = _signals(2.0, 8.0)
    d[T >= 4.0] = 0.1                         # within delta (<=) from 4 s
    assert _episodes(g, d) == []              # 2.0-3.9 is too short
    assert _episodes(g, d, min_duration=1.0) == [(2.0, pytest.approx(3.9))]


def test_a_spike_or_a_nan_splits_an_episode():
    g, d = _signals(0.5, 9.0)
    g[T == 4.5] = 0.2
    assert _episodes(g, d) == [(0.5, 4.4), (4.6, 9.0)]
    d[T == 4.5] = np.nan
    g[T == 4.5] = 0.01
    assert _episodes(g, d) == [(0.5, 4.4), (4.6, 9.0)]


def test_trapped_tells_a_release_from_a_trap_at_the_end():
    released = _episodes(*_signals(1.0, 6.0))
    at_end = _episodes(*_signals(6.0, 10.0))
    assert env.trapped(released, T[-1]) == (True, False)
    assert env.trapped(at_end, T[-1]) == (True, True)
    assert env.trapped([], T[-1]) == (False, False)


@pytest.mark.parametrize("change, match", [
    ({"t": T[::-1]}, "'t' must be finite and strictly increasing"),
    ({"grad_norm": np.ones(5)}, "lengths"),
    ({"grad_tol": 0.0}, "'grad_tol'"),
    ({"delta": -0.1}, "'delta'"),
    ({"min_duration": math.inf}, "'min_duration'"),
])
def test_bad_detector_arguments_are_named(change, match):
    kwargs = {"t": T, "grad_norm": np.ones_like(T),
              "distance": np.ones_like(T), "grad_tol": 0.1, "delta": 0.1,
              "min_duration": 1.0, **change}
    with pytest.raises(ValueError, match=match):
        env.local_minimum_episodes(**kwargs)


# -- the detector on simulated runs ----------------------------------------

def _slot_loop():
    scenario = sb.scenarios.get("fig7")
    return scenario.with_options(obstacles=env.pad_obstacles(
        scenario.options["obstacles"], 30)).build()


def test_a_wall_across_the_bearing_traps_the_pursuer_and_free_space_does_not():
    # the target held still at [10, 10]; a wall of Gaussians (the near wall
    # of a corridor) across the bearing at [5, 5], symmetric about it: the
    # minimum of J on the pursuer's side of it is on the bearing, at rest
    loop = _slot_loop()
    still = {"target_offset": np.zeros(2), "target_amplitude": np.zeros((2, 1))}
    axis = np.array([1.0, -1.0]) / math.sqrt(2)
    wall = env.corridor(np.array([5.0, 5.0]) - 6 * axis, axis, 12.0, 2.0,
                        magnitude=20.0, spread=0.8, spacing=12.0 / 14)
    rows = [{**still, **env.obstacle_params(wall, 30)},
            {**still, **env.obstacle_params([], 30, n=2)}]
    table, traj = sb.simulate_batch(
        loop, rows, sb.initial_state(loop, xt=[10.0, 10.0]), horizon=20.0,
        dt=0.05, window=5.0, return_trajectories=True, error_estimate=False)
    labels = list(traj.compiled.output_labels)
    found = []
    for r in range(2):
        y = traj.outputs[r]
        grad = np.hypot(y[labels.index("grad[0]")], y[labels.index("grad[1]")])
        episodes = env.local_minimum_episodes(
            traj.time, grad, y[labels.index("distance")], grad_tol=0.5,
            delta=0.1, min_duration=3.0)
        found.append(env.trapped(episodes, traj.time[-1]))
    assert found == [(True, True), (False, False)]
    trapped, free = table["steady_state_max_distance"]
    assert trapped > 2.0 and free < 0.1
    xp = traj.outputs[0][[labels.index("xp[0]"), labels.index("xp[1]")], -1]
    assert abs(xp[0] - xp[1]) < 0.1 and xp[0] < 5.0   # on the bearing, short


# -- the study ----------------------------------------------------------------

def test_the_target_path_is_the_integral_of_its_velocity():
    from smtrack_blocks.studies.environments import target_path

    path = target_path(sb.paper_target(2), [10.0, 10.0], [0.0, math.pi])
    np.testing.assert_allclose(path, [[10.0, 10.0],
                                      [10.0 + 0.05 * math.pi, 13.8]])


def test_wilson_intervals():
    from smtrack_blocks.studies.environments import wilson_interval

    np.testing.assert_allclose(wilson_interval(0, 10), [0.0, 0.27755],
                               atol=1e-5)
    np.testing.assert_allclose(wilson_interval(10, 10), [0.72245, 1.0],
                               atol=1e-5)
    np.testing.assert_allclose(wilson_interval(5, 10), [0.23659, 0.76341],
                               atol=1e-5)


def test_the_environments_study_writes_its_table_figures_and_summary(tmp_path):
    from smtrack_blocks.studies.environments import environments

    result = environments(tmp_path, counts=((10, 10),), angles=((85, 90),),
                          per_configuration=2, horizon=20.0, window=5.0)
    saved = json.loads((tmp_path / "environments.json").read_text())
    assert saved["rows"] == result["rows"]
    names = [row["configuration"] for row in saved["rows"]]
    assert names == ["free space", "paper Fig. 7 obstacle", "random 10-10",
                     "corridor 85-90 deg"]
    assert [row["runs"] for row in saved["rows"]] == [1, 1, 2, 2]
    free, paper = saved["rows"][:2]
    for row in (free, paper):              # Fig. 7: captured at 8.9 s
        assert row["capture_rate"] == 1.0 and row["trapped_ever_rate"] == 0
        assert row["capture_time_median"] == pytest.approx(8.9, abs=0.1)
        assert row["captured_steady_state_max_distance"] < 0.02
    assert [r["obstacles"] for r in saved["runs"]] == [0, 1, 10, 10, 30, 30]
    for run in saved["runs"][4:]:
        assert 85 <= abs(run["angle_deg"]) <= 90
    assert saved["wall_seconds"] > 0 and saved["compile_seconds"] > 0
    for png in ("environments.png", "environments_maps.png"):
        assert (tmp_path / png).stat().st_size > 0
    md = (tmp_path / "environments.md").read_text()
    assert "| free space | 1 | 1.00 [0.21, 1.00] | 8.9 s |" in md


@pytest.mark.parametrize("kwargs, match", [
    ({"counts": ((5, 40),)}, "'counts'"),
    ({"counts": ((12, 10),)}, "'counts'"),
    ({"angles": ((10, 200),)}, "'angles'"),
    ({"per_configuration": 0}, "'per_configuration'"),
    ({"window": 60.0}, "'window'"),
    ({"grad_tol": -0.5}, "'grad_tol'"),
    ({"min_duration": 100.0}, "'min_duration'"),
])
def test_bad_study_arguments_are_named_before_any_run(tmp_path, kwargs,
                                                      match):
    from smtrack_blocks.studies.environments import environments

    with pytest.raises(ValueError, match=match):
        environments(tmp_path, **kwargs)
    assert not list(tmp_path.iterdir())
