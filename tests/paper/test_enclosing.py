"""Several pursuers enclosing a target: the potential's formula and the two
facts it promises (property tests), the figures' block, renamed params,
the law (7) motion's collision bound, and the goal on the dynamic loop.

Tolerances of the goal test: the goal run's figures (seed-0 starts) at
RK45 rtol 1e-6 ... 1e-9 and RK4 at 2, 1 and 0.5 ms stay within radius
error 0.026-0.033, angle gap error 2.2-4.1 deg and closest pair
1.1871-1.1893 (``python benchmarks/enclosing_convergence.py``): they
scatter by less than a tenth of the goal's margins (0.1, 20 deg, 0.3), and
do not drift as the step shrinks.  So the goal itself is the test's bound.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import smtrack_blocks as sb
from smtrack_blocks.blocks.formation import (attraction_radius,
                                             collision_bound, default_spread,
                                             enclosing_potential,
                                             formation_error)
from smtrack_blocks.framework.contract import rename_params
from smtrack_blocks.paper.enclosing import (enclosing_figures,
                                      enclosing_initial_state,
                                      enclosing_loop, random_placements,
                                      ring_positions)

SLOW = settings(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


def _evaluate(block, positions, xt, params=None):
    block._update_params(params or {})
    u = np.concatenate([np.ravel(positions), np.ravel(xt)])
    return block._out(0.0, np.zeros(0), u)


def _potential(positions, xt, radius, repulsion, spread):
    """J of the module docstring, written out in numpy."""
    positions = np.asarray(positions, float)
    pursuers = len(positions)
    ra = attraction_radius(pursuers, radius, repulsion, spread)
    value = sum(0.5 * (np.linalg.norm(x - xt) - ra) ** 2 for x in positions)
    for k in range(pursuers):
        for l in range(k + 1, pursuers):
            d2 = np.sum((positions[k] - positions[l]) ** 2)
            value += repulsion * math.exp(-d2 / (2 * spread ** 2))
    return value


coordinates = st.floats(-3.0, 3.0)


@SLOW
@given(pursuers=st.integers(2, 6), n=st.integers(2, 3),
       data=st.data(), repulsion=st.floats(0.0, 2.0),
       spread=st.floats(0.2, 1.0))
def test_each_output_is_that_pursuers_gradient_of_J(pursuers, n, data,
                                                    repulsion, spread):
    positions = np.array(data.draw(st.lists(
        st.lists(coordinates, min_size=n, max_size=n),
        min_size=pursuers, max_size=pursuers)))
    xt = np.array(data.draw(st.lists(coordinates, min_size=n, max_size=n)))
    # keep every pursuer off the target, where g_k has its kink
    positions[np.linalg.norm(positions - xt, axis=1) < 0.1] += 0.5
    if attraction_radius(pursuers, 1.0, repulsion, spread) <= 0:
        return
    block = enclosing_potential(pursuers, n, 1.0, repulsion, spread)
    y = _evaluate(block, positions, xt)
    args = (1.0, repulsion, spread)
    assert y[-1] == pytest.approx(_potential(positions, xt, *args),
                                  rel=1e-12, abs=1e-12)
    h = 1e-6
    for k in range(pursuers):
        for i in range(n):
            up, down = positions.copy(), positions.copy()
            up[k, i] += h
            down[k, i] -= h
            slope = (_potential(up, xt, *args)
                     - _potential(down, xt, *args)) / (2 * h)
            assert y[k * n + i] == pytest.approx(slope, abs=1e-6)
    # the pair terms cancel: sum_k g_k = -grad_{x_t} J
    for i in range(n):
        up, down = xt.copy(), xt.copy()
        up[i] += h
        down[i] -= h
        slope = (_potential(positions, up, *args)
                 - _potential(positions, down, *args)) / (2 * h)
        assert sum(y[k * n + i] for k in range(pursuers)) == pytest.approx(
            -slope, abs=1e-6)


@SLOW
@given(pursuers=st.integers(2, 8), radius=st.floats(0.2, 5.0),
       strength=st.floats(0.0, 3.0), phase=st.floats(0.0, 2 * math.pi),
       xt=st.lists(st.floats(-10.0, 10.0), min_size=2, max_size=2))
def test_the_even_ring_of_radius_R_is_a_critical_point(pursuers, radius,
                                                       strength, phase, xt):
    # A = strength R^2: the correction is then about 0.1 strength of R
    spread = default_spread(pursuers, radius)
    block = enclosing_potential(pursuers, 2, radius, strength * radius ** 2,
                                spread)
    ring = ring_positions(pursuers, xt, radius, phase)
    y = _evaluate(block, ring, xt)
    np.testing.assert_allclose(y[:-1], 0.0, atol=1e-12 * max(1.0, radius))


def test_formation_error_reads_the_ring():
    block = formation_error(5, 2, radius=2.0)
    ring = ring_positions(5, [1.0, -1.0], 2.0)
    y = _evaluate(block, ring, [1.0, -1.0])
    np.testing.assert_allclose(y[:5], 2.0)
    assert y[5] == pytest.approx(0.0, abs=1e-12)
    assert y[6] == pytest.approx(2 * 2.0 * math.sin(math.pi / 5))
    # one pursuer moved out by 0.3: the worst error is 0.3
    ring[2] += 0.3 * (ring[2] - [1.0, -1.0]) / 2.0
    assert _evaluate(block, ring, [1.0, -1.0])[5] == pytest.approx(0.3)
    assert list(block.output_labels)[-2:] == ["distance", "min_pair"]


def test_bad_potential_arguments_are_named():
    with pytest.raises(ValueError, match="'pursuers' = 1 must be an integer"):
        enclosing_potential(1)
    with pytest.raises(ValueError, match="'pursuers' = 2.5"):
        formation_error(2.5)
    with pytest.raises(ValueError, match="repulsion = 50.0 with spread"):
        enclosing_potential(8, 2, 1.0, repulsion=50.0)
    # the default repulsion scales with R^2: a small ring is accepted
    assert enclosing_potential(2, 2, radius=0.2).params["repulsion"] == \
        pytest.approx(0.04)
    with pytest.raises(ValueError, match="radius"):
        enclosing_potential(4, 2, radius=-1.0)
    block = enclosing_potential(4)
    with pytest.raises(ValueError, match="repulsion = 50.0 with spread"):
        block._update_params({"repulsion": 50.0})
    with pytest.raises(ValueError, match="'model' = 'swarm'"):
        enclosing_loop(3, model="swarm")
    with pytest.raises(ValueError, match="'masses'.*one entry per pursuer"):
        enclosing_loop(3, masses=[1.0, 1.0])
    with pytest.raises(TypeError, match="dynamic model only"):
        enclosing_loop(3, model="kinematic", u0=5.0)


def test_bad_starts_and_responses_are_named():
    with pytest.raises(ValueError, match="'r_min' = 3.0, 'r_max' = 2.0"):
        random_placements(3, [0.0, 0.0], r_min=3.0, r_max=2.0)
    with pytest.raises(ValueError, match="cannot place 8 pursuers 5.0 apart"):
        random_placements(8, [0.0, 0.0], r_min=0.0, r_max=1.0,
                          min_separation=5.0)
    kinematic = enclosing_loop(3, model="kinematic")
    with pytest.raises(ValueError, match="'velocities' applies to the "
                                         "dynamic model only"):
        enclosing_initial_state(kinematic, np.zeros((3, 2)),
                                velocities=np.zeros((3, 2)))
    with pytest.warns(UserWarning, match="beta = 1.0 < gamma_t"):
        enclosing_loop(3, beta=1.0)
    r = sb.simulate(sb.kinematic_loop(), 1.0, error_estimate=False)
    with pytest.raises(ValueError, match="no enclosing loop outputs"):
        enclosing_figures(r, radius=1.0)


def test_collision_bound_formula():
    assert collision_bound(0.5, 1.0, 0.4) == pytest.approx(
        0.4 * math.sqrt(2 * math.log(2.0)))
    assert collision_bound(1.0, 1.0, 0.4) == 0.0
    assert collision_bound(0.0, 1.0, 0.4) == 0.0


def test_renamed_params_reach_their_own_block():
    plant = sb.point_mass_plant(2, mass=2.0, name="plant")
    renamed = rename_params(plant, {"mass": "mass_0"})
    assert "mass_0" in renamed.params and "mass" not in renamed.params
    assert renamed.params["mass_0"] == 2.0
    renamed._update_params({"mass_0": 4.0})
    dx = renamed._rhs(0.0, np.zeros(4), np.array([8.0, 0.0]))
    assert dx[2] == pytest.approx(2.0)      # u / mass = 8 / 4
    with pytest.raises(ValueError, match="no parameter.*'weight'"):
        rename_params(plant, {"weight": "w"})
    with pytest.raises(ValueError, match="same name"):
        rename_params(plant, {"mass": "damping"})
    # a cross-parameter rule still applies under the new names
    law = rename_params(sb.smc_law(2), {"mass_min": "m_lo"})
    with pytest.raises(ValueError, match="mass_min = 3.0 > mass_max"):
        law._update_params({"m_lo": 3.0})


def test_each_pursuer_has_its_own_mass_and_disturbance():
    loop = enclosing_loop(3)
    masses = [loop.params[f"mass_{k}"] for k in range(3)]
    np.testing.assert_allclose(masses, [0.5, 1.0, 1.5])
    phases = [loop.params[f"disturbance_phase_{k}"] for k in range(3)]
    np.testing.assert_allclose(phases, [0.0, 2 * math.pi / 3,
                                        4 * math.pi / 3])
    with pytest.raises(ValueError, match="'positions' has shape"):
        enclosing_initial_state(loop, np.zeros((2, 2)))


# The law (7) motion the dynamic loop slides to: J never increases, so no
# pair comes closer than collision_bound(J(0)).
@pytest.fixture(scope="module")
def kinematic_ring():
    return enclosing_loop(3, model="kinematic")


@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow,
                                 HealthCheck.function_scoped_fixture])
@given(offsets=st.lists(st.floats(-0.35, 0.35), min_size=6, max_size=6),
       phase=st.floats(0.0, 2 * math.pi))
def test_law_7_never_brings_two_pursuers_closer_than_the_bound(
        kinematic_ring, offsets, phase):
    xt = np.array([1.0, 1.0])
    start = ring_positions(3, xt, 1.0, phase) + np.reshape(offsets, (3, 2))
    spread = default_spread(3, 1.0)
    j0 = _potential(start, xt, 1.0, 1.0, spread)
    bound = collision_bound(j0, 1.0, spread)
    assert bound > 0.3          # the draws start with J(0) < A
    x0 = enclosing_initial_state(kinematic_ring, start, xt=xt)
    response = sb.simulate(kinematic_ring, 20.0, initial_state=x0, dt=0.01,
                           error_estimate=False)
    closest = sb.metrics.signal(response, "min_pair")
    assert np.min(closest) >= bound * (1 - 1e-6)
    potential = sb.metrics.signal(response, "J")
    # non-increasing to the solver's tolerance (rtol 1e-7 on the states)
    assert np.max(np.diff(potential)) <= 1e-6 * max(1.0, j0)


@pytest.fixture(scope="module")
def four_pursuers():
    """Four dynamic pursuers from seeded random starts (seed 0 is the
    study's goal run), one batch."""
    loop = enclosing_loop(4)
    x0 = np.array([enclosing_initial_state(
        loop, random_placements(4, [1.0, 1.0], seed=seed), xt=[1.0, 1.0])
        for seed in range(4)])
    table, paths = sb.simulate_batch(loop, None, x0, horizon=60.0, dt=0.01,
                                     error_estimate=False,
                                     return_trajectories=True)
    return loop, table, paths


def test_four_pursuers_meet_the_goal(four_pursuers):
    _, table, paths = four_pursuers
    figures = enclosing_figures(paths.response(0), radius=1.0, window=20.0)
    assert figures["radius_error_max"] <= 0.1
    assert figures["angle_gap_error_max_deg"] <= 20.0
    assert figures["min_pair_distance"] >= 0.3
    # the batch metrics read the loop's distance: the worst |d_k - R|
    assert table["steady_state_max_distance"][0] == pytest.approx(
        figures["radius_error_max"], rel=1e-9)


def test_seeded_random_starts_do_not_collide_in_the_batch(four_pursuers):
    _, _, paths = four_pursuers
    for run in (1, 2, 3):
        figures = enclosing_figures(paths.response(run), radius=1.0)
        assert figures["min_pair_distance"] >= 0.3
        assert figures["radius_error_max"] <= 0.1


@pytest.fixture(scope="module")
def four_pursuer_loop():
    return enclosing_loop(4)


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow,
                                 HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2 ** 32 - 1),
       separation=st.floats(0.35, 1.0), inner=st.floats(1.5, 3.0))
def test_no_collision_from_random_starts(four_pursuer_loop, seed,
                                         separation, inner):
    # starts anywhere in an annulus around the target, no two closer than
    # `separation`: the closest pair over the whole run stays above 0.3
    starts = random_placements(4, [1.0, 1.0], r_min=inner, r_max=inner + 2,
                               min_separation=separation, seed=seed)
    x0 = enclosing_initial_state(four_pursuer_loop, starts, xt=[1.0, 1.0])
    response = sb.simulate(four_pursuer_loop, 30.0, initial_state=x0, dt=0.01,
                           error_estimate=False)
    figures = enclosing_figures(response, radius=1.0, window=10.0)
    assert figures["min_pair_distance"] >= 0.3


def test_enclose_study_writes_its_files(tmp_path):
    from smtrack_blocks.studies import enclose

    result = enclose(tmp_path, sweep=(4,), seeds=2, horizon=30.0,
                     window=10.0)
    for key in ("pursuers", "radius", "radius_error_max",
                "angle_gap_error_max_deg", "min_pair_distance",
                "wall_seconds", "solver"):
        assert key in result
    assert result["pursuers"] == 4 and result["solver"]["method"] == "RK45"
    assert result["rows"][0]["runs"] == 2
    for name in ("enclose.json", "enclose.png", "enclose.md"):
        assert (tmp_path / name).stat().st_size > 0
    with pytest.raises(ValueError, match="'seeds' = 0"):
        enclose(tmp_path, seeds=0)
    with pytest.raises(ValueError, match="'window' = 70"):
        enclose(tmp_path, window=70.0)
