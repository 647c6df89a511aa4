"""Runs as SIMD lanes: the kernel rewrite, and lane batches against the
one-run-per-thread batch and single runs (issue 13).

One diagram (the kinematic loop, law (7)) is compiled for lanes here: the
lane module's first compile costs ~20 s.
"""

import math
import warnings

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.compiled.runtime.jitting import jitted
from smtrack_blocks.compiled.lanes.batch_kernel import LANES
from smtrack_blocks.compiled.lanes.block_lanes import LaneUnsupported, lane_kernel

numba = pytest.importorskip("numba")

FIGURES = list(sb.metrics.FIGURE_NAMES)


def _lanes_equal_columns(block, which, nx, nu, ny, readings, lanes=8,
                         seed=0):
    """The lane kernel of ``block``'s ``which`` against the scalar kernel
    called lane by lane, on random inputs and states; with the parameters
    read per lane (P) or as shared values (PU)."""
    rng = np.random.default_rng(seed)
    func = getattr(block.definition, which)
    p = block.packed_params
    X = rng.normal(size=(nx + 1, lanes))
    U = rng.normal(size=(nu + 1, lanes))
    P = np.repeat(p[:, None], lanes, axis=1)
    scalar = jitted(func)
    for shared in readings:
        kernel = jitted(lane_kernel(func, (shared,) * p.size))
        Y = np.zeros((ny + 1, lanes))
        # offsets of 1: the kernel must read and write where it is told
        kernel(0.7, X, 1, U, 1, P, tuple(p), 0, Y, 1, lanes)
        for lane in range(lanes):
            y = np.zeros(ny)
            scalar(0.7, X[1:, lane].copy(), U[1:, lane].copy(), tuple(p), y)
            # the same math in both (kernel_math): the same bits
            np.testing.assert_array_equal(Y[1:, lane], y)
        assert np.all(Y[0] == 0.0)      # nothing written before the offset


def test_lane_kernels_equal_the_scalar_kernels_lane_by_lane():
    # each compile costs ~2 s: both ways of reading the parameters on the
    # law, one each on the others
    law = sb.smc_law(2, switch="tanh")          # tanh, sqrt, the gain (13)
    _lanes_equal_columns(law, "output", 0, 6, 3, readings=(False, True))
    plant = sb.point_mass_plant(2, disturbance_phase=[0.0, 0.3])   # sines
    _lanes_equal_columns(plant, "update", 4, 2, 4, readings=(True,))
    field = sb.potential_gradient(2, [([1.0, 2.0], 5.0, 0.7),
                                      ([-1.0, 0.5], 2.0, 1.3)])    # exp
    _lanes_equal_columns(field, "output", 0, 4, 3, readings=(False,))


def test_kernels_the_rewrite_cannot_take_are_named():
    def returns_early(t, x, u, p, y):
        if u[0] > 0:
            return
        y[0] = u[0]

    def slices(t, x, u, p, y):
        y[0] = u[0:2].sum()

    def passes_the_array(t, x, u, p, y):
        y[0] = len(u)

    for func, why in ((returns_early, "return statement"),
                      (slices, "slice"), (passes_the_array, "as a whole")):
        with pytest.raises(LaneUnsupported, match=why):
            lane_kernel(func)


@pytest.fixture(scope="module")
def kinematic_batches():
    """LANES + 5 runs (one full group of LANES and a partial one) of the
    kinematic loop over alpha, the last one diverging (alpha h > 2.8 makes
    RK4 unstable), as lanes and one run per thread."""
    loop = sb.kinematic_loop(law=7)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    rows = [{"alpha": a} for a in np.linspace(0.01, 3.0, LANES + 4)]
    rows.append({"alpha": 5000.0})
    settings = dict(horizon=10.0, method="rk4", dt=1e-3, window=5.0,
                    return_trajectories=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the diverging row's warnings
        lanes = sb.simulate_batch(loop, rows, x0, lanes=True, **settings)
        scalar = sb.simulate_batch(loop, rows, x0, lanes=False, **settings)
    return loop, x0, rows, lanes, scalar


def test_lane_rows_equal_one_run_per_thread_rows(kinematic_batches):
    _, _, _, (lanes, lane_paths), (scalar, scalar_paths) = kinematic_batches
    ok = scalar["success"].to_numpy()
    assert ok[:-1].all() and not ok[-1]
    np.testing.assert_array_equal(lanes["success"], scalar["success"])
    # bit for bit (NaN where both are)
    for name in FIGURES + [f"{f}_error" for f in FIGURES]:
        np.testing.assert_array_equal(lanes[name], scalar[name],
                                      err_msg=name)
    np.testing.assert_array_equal(lane_paths.outputs, scalar_paths.outputs)
    np.testing.assert_array_equal(lane_paths.states, scalar_paths.states)
    # the diverged run is NaN from where it stopped, in both
    assert np.isnan(lane_paths.states[-1][:, -1]).all()


def test_a_diverging_lane_without_trajectories_fails_as_its_scalar_run(
        kinematic_batches):
    # without trajectories the lanes check their states once, at the end
    # (a state not finite stays so): the same row fails, with the same
    # figures everywhere else
    loop, x0, rows, _, (scalar, _) = kinematic_batches
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lanes = sb.simulate_batch(loop, rows, x0, lanes=True, horizon=10.0,
                                  method="rk4", dt=1e-3, window=5.0)
    np.testing.assert_array_equal(lanes["success"], scalar["success"])
    assert not lanes["success"].iloc[-1]
    for name in FIGURES:
        np.testing.assert_array_equal(lanes[name], scalar[name],
                                      err_msg=name)


def test_lane_rows_equal_single_runs(kinematic_batches):
    loop, x0, rows, (lanes, lane_paths), _ = kinematic_batches
    for run in (0, LANES - 1, LANES + 3):  # group 1, both ends; the last
        single = sb.simulate(loop, 10.0, initial_state=x0, params=rows[run],
                             method="rk4", dt=1e-3)
        # the run, to the bit
        np.testing.assert_array_equal(single.outputs, lane_paths.outputs[run])
        np.testing.assert_array_equal(single.states, lane_paths.states[run])
        # its figures, from metrics.summary in numpy (the batch accumulates
        # them in the kernel, whose sums may round otherwise)
        figures = sb.metrics.summary(single, window=5.0, warn=False)
        for name in FIGURES:
            a, b = lanes[name][run], figures[name]
            if math.isnan(b) or math.isinf(b):
                assert a == b or (math.isnan(a) and math.isnan(b)), name
            else:
                assert a == pytest.approx(b, rel=1e-14, abs=1e-300), name


def test_lane_arguments_are_checked():
    loop = sb.kinematic_loop(law=7)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    with pytest.raises(ValueError, match="'lanes' = 'yes' must be True, "
                                         "False or None"):
        sb.simulate_batch(loop, [{}], x0, horizon=1.0, lanes="yes")


def test_a_diagram_without_lanes_says_why():
    # an external input: the lanes do not cover it (its runs would need the
    # input table per lane); the batch runs one run per thread instead
    import control as ct

    lag = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u",
                outputs="y", name="lag")
    compiled = sb.compile(lag)
    assert compiled.batch_kernel("rk4") is None
    assert "external inputs" in compiled.lane_note
    # the fused body refuses them itself too, not only lane_module
    from smtrack_blocks.compiled.graph.fused_source import evaluation_plans
    from smtrack_blocks.compiled.lanes.fuse import fused_evaluations

    dx_plan, full_plan, _ = evaluation_plans(compiled.graph,
                                             compiled.switches)
    with pytest.raises(LaneUnsupported,
                       match="^a diagram with external inputs$"):
        fused_evaluations(compiled.graph, dx_plan, full_plan,
                          compiled._slices, (False,) * compiled.nparams)
    assert compiled.batch_kernel("dopri5") is None    # nor adaptive lanes
    assert compiled.lane_note == "a diagram with external inputs"
    assert compiled.batch_kernel("lsoda") is None     # no such kernel
    discrete = sb.compile(ct.ss([[0.5]], [[0.0]], [[1.0]], [[0.0]], dt=0.1,
                                name="map"))
    assert discrete.batch_kernel("rk4") is None
    assert discrete.lane_note == "a discrete-time diagram"


def test_a_lane_pattern_must_cover_every_parameter():
    from smtrack_blocks.compiled.lanes.batch_kernel import lane_module

    compiled = sb.compile(sb.kinematic_loop(law=7))
    with pytest.raises(ValueError, match="uniform has 2 entries; the "
                                         "diagram packs"):
        lane_module(compiled, (True, False))


def test_lanes_asked_of_a_diagram_without_them_warn_with_the_reason():
    import control as ct

    # simulate_batch's choice of kernel: None (one run per thread) and a
    # warning naming why, for a diagram the lanes do not cover
    lag = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u",
                outputs="y", name="lag")
    with pytest.warns(sb.EngineFallbackWarning, match="'lag' runs one run "
                      "per thread, not in lanes: a diagram with external"):
        kernel = sb.simulation.batches._lane_kernel(sb.compile(lag), "rk4",
                                                True, np.zeros((2, 1)))
    assert kernel is None


def test_large_fixed_step_batches_run_in_lanes_by_default(kinematic_batches):
    # simulate_batch(lanes=None): lanes from LANE_MIN_RUNS fixed-step runs
    # (the fixture compiled this pattern: alpha per run), else per thread
    from smtrack_blocks.simulation.batches import (LANE_MIN_RUNS, _lane_kernel,
                                               _pack_rows)

    loop = kinematic_batches[0]
    compiled = sb.compile(loop)
    rows = [{"alpha": a} for a in np.linspace(0.01, 1.0, LANE_MIN_RUNS)]
    PP = _pack_rows(compiled, rows)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # and silently
        assert _lane_kernel(compiled, "rk4", None, PP) is not None
        assert _lane_kernel(compiled, "rk4", None, PP[:-1]) is None
        assert _lane_kernel(compiled, "rk4", False, PP) is None


def test_an_evaluation_is_one_lane_loop_unless_a_block_refuses(monkeypatch):
    from smtrack_blocks.compiled.lanes import batch_kernel

    compiled = sb.compile(sb.kinematic_loop(law=7))
    uniform = (False,) * compiled.nparams
    source, functions = batch_kernel.lane_module(compiled, uniform)
    assert "FUSED = True" in source
    assert sorted(functions) == ["_F_all", "_F_dx", "_F_dxs", "_F_rec"]
    # the same text (hence the same cache entry) when generated again
    from smtrack_blocks.compiled.runtime.kernel_cache import kernel_key

    again, twins = batch_kernel.lane_module(compiled, uniform)
    assert twins["_F_dx"].__lane_source__ == functions["_F_dx"].__lane_source__
    assert kernel_key(again, twins) == kernel_key(source, functions)

    def refuse(*args, **kwargs):
        raise LaneUnsupported("a block with a while loop")

    monkeypatch.setattr(batch_kernel, "fused_evaluations", refuse)
    source, functions = batch_kernel.lane_module(compiled, uniform)
    assert "FUSED = False" in source
    assert functions and all(name.startswith("_L") for name in functions)
    assert all(f"{name}(t, X," in source for name in functions)


def test_per_block_lane_loops_equal_one_run_per_thread(monkeypatch):
    # the fallback of a diagram with a block the specialisation refuses,
    # run: a pattern no other test uses (beta per run), so that its module
    # is generated here with the refusal in place
    from smtrack_blocks.compiled.lanes import batch_kernel

    def refuse(*args, **kwargs):
        raise LaneUnsupported("a block with a while loop")

    monkeypatch.setattr(batch_kernel, "fused_evaluations", refuse)
    loop = sb.kinematic_loop(law=7)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    rows = [{"beta": b} for b in np.linspace(1.0, 3.0, 9)]
    settings = dict(horizon=5.0, method="rk4", dt=1e-3, window=2.0,
                    error_estimate=False)
    lanes = sb.simulate_batch(loop, rows, x0, lanes=True, **settings)
    scalar = sb.simulate_batch(loop, rows, x0, lanes=False, **settings)
    state = sb.compile(loop)._lane_state
    assert "reasons" not in state
    assert any("FUSED = False" in open(m.__file__).read()
               for m in state["modules"].values())
    for name in FIGURES:
        np.testing.assert_array_equal(lanes[name], scalar[name],
                                      err_msg=name)


@pytest.mark.parametrize("loop", ["fig3", "lti"])
def test_a_stage_reading_x_plus_a_k_is_the_stage_at_those_states(loop):
    # _F_dxs(t, X, K, a) reads each state as X + a K in its lane loop; it
    # must give the bits of _F_dx at the array filled with X + a K (what
    # the RK4 and Heun stages did before).  "lti": the plant a StateSpace,
    # whose rows read the states too.
    from smtrack_blocks.compiled.graph.fused_source import evaluation_plans
    from smtrack_blocks.compiled.lanes.fuse import fused_evaluations

    if loop == "fig3":
        system = sb.scenarios.get("fig3").system()
    else:
        import control as ct
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [np.zeros((2, 2)), -0.5 * np.eye(2)]])
        B = np.vstack([np.zeros((2, 2)), np.eye(2)])
        plant = ct.ss(A, B, np.eye(4), np.zeros((4, 2)), name="lin",
                      inputs=["u[0]", "u[1]"],
                      outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                      states=["xp[0]", "xp[1]", "vp[0]", "vp[1]"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            system = sb.dynamic_loop(plant=plant)
    compiled = sb.compile(system)
    dx_plan, full_plan, _ = evaluation_plans(compiled.graph,
                                             compiled.switches)
    uniform = (True,) * compiled.nparams
    functions = fused_evaluations(compiled.graph, dx_plan, full_plan,
                                  compiled._slices, uniform,
                                  stage_states=True)
    assert "+ a * K[" in functions["_F_dxs"].__lane_source__
    nx = compiled.nstates
    rng = np.random.default_rng(5)
    X, K = rng.normal(size=(nx, LANES)), rng.normal(size=(nx, LANES))
    p = compiled.pack()
    P = np.repeat(p[:, None], LANES, axis=1)
    for t, a in ((0.0, 5e-4), (13.7, 1e-3)):
        filled, fused = np.zeros((nx, LANES)), np.zeros((nx, LANES))
        jitted(functions["_F_dx"])(t, X + a * K, P, tuple(p), filled)
        jitted(functions["_F_dxs"])(t, X, K, a, P, tuple(p), fused)
        np.testing.assert_array_equal(fused, filled)


@pytest.mark.parametrize("method", ["heun", "euler"])
def test_lane_rows_equal_one_run_per_thread_with_the_other_fixed_steps(
        method):
    # Heun's second stage goes through _eval_stage_lanes (the states read
    # as X + h k1), Euler has none: both give the scalar rows bit for bit
    loop = sb.kinematic_loop(law=7)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    rows = [{"alpha": a} for a in np.linspace(0.01, 3.0, LANES)]
    settings = dict(horizon=5.0, method=method, dt=1e-3, window=2.0,
                    error_estimate=False)
    lanes = sb.simulate_batch(loop, rows, x0, lanes=True, **settings)
    scalar = sb.simulate_batch(loop, rows, x0, lanes=False, **settings)
    assert scalar["success"].all()
    for name in FIGURES:
        np.testing.assert_array_equal(lanes[name], scalar[name],
                                      err_msg=name)


def test_stage_states_are_for_fixed_steps_only():
    from smtrack_blocks.compiled.graph.fused_source import evaluation_plans
    from smtrack_blocks.compiled.lanes.fuse import fused_evaluations

    compiled = sb.compile(sb.scenarios.get("fig3").system())
    dx_plan, full_plan, _ = evaluation_plans(compiled.graph,
                                             compiled.switches)
    with pytest.raises(ValueError, match="stage_states is for fixed-step "
                                         "lanes, without signal_rows"):
        fused_evaluations(compiled.graph, dx_plan, full_plan,
                          compiled._slices, (True,) * compiled.nparams,
                          signal_rows=[int(r) for r in
                                       compiled.switches.rows],
                          stage_states=True)


def test_stage_states_are_left_out_when_a_line_reads_x_otherwise():
    from smtrack_blocks.compiled.lanes.fuse import _stage_states

    assert _stage_states(["_y0 = X[3, _l] * 2.0"], ", _l") == [
        "_y0 = (X[3, _l] + a * K[3, _l]) * 2.0"]
    assert _stage_states(["_y0 = X[3, _l]", "_y1 = X.sum()"], ", _l") is None


def test_one_time_for_all_lanes_evaluates_as_the_lanes_own_times():
    # fused_evaluations(lane_time=False): the evaluation at one time t for
    # every lane (one common step per group) computes
    # what depends on t alone once, before the lane loop, and gives the
    # bits of the lane-time evaluation with every lane at t
    from smtrack_blocks.compiled.graph.fused_source import evaluation_plans
    from smtrack_blocks.compiled.lanes.fuse import fused_evaluations

    compiled = sb.compile(sb.scenarios.get("fig3").system())
    switches = compiled.switches
    dx_plan, full_plan, _ = evaluation_plans(compiled.graph, switches)
    uniform = [True] * compiled.nparams
    for j in switches.slot_idx:
        uniform[int(j)] = False
    rows = [int(r) for r in switches.rows]
    assert rows, "the Fig. 3 loop has switches"

    def evaluation(lane_time):
        return fused_evaluations(compiled.graph, dx_plan, full_plan,
                                 compiled._slices, tuple(uniform),
                                 signal_rows=rows, flat=True,
                                 lane_time=lane_time)["_F_dx"]

    per_lane, shared = evaluation(True), evaluation(False)
    text = shared.__lane_source__.split("def _F_all")[0]
    head, loop = text.split("for _l in range(LANES):")
    assert "T[_l]" not in text and "sin(" in head and "sin(" not in loop
    rng = np.random.default_rng(3)
    nx, p = compiled.graph.nstates, compiled._default_packed.copy()
    p[switches.slot_idx] = 1.0        # the switches locked at +1 ...
    X = rng.normal(size=nx * LANES)
    P = np.repeat(p[:, None], LANES, axis=1)
    # ... but each lane's own mode slots, some at -1
    P[switches.slot_idx] = rng.choice([-1.0, 1.0],
                                      size=(len(switches.slot_idx), LANES))
    P = P.reshape(-1)
    for t in (0.0, 0.37, 41.9):
        outputs = []
        for func, time in ((jitted(per_lane), np.full(LANES, t)),
                           (jitted(shared), t)):
            DX = np.zeros(nx * LANES)
            G = np.zeros(len(rows) * LANES)
            func(time, X, P, tuple(p), DX, G)
            outputs.append((DX, G))
        np.testing.assert_array_equal(outputs[0][0], outputs[1][0])
        np.testing.assert_array_equal(outputs[0][1], outputs[1][1])
        assert np.isfinite(outputs[0][0]).all() and outputs[0][0].any()


def test_the_recorded_evaluation_writes_the_metrics_rows_as_the_full_one():
    # a batch that keeps no trajectories evaluates only the outputs its
    # metrics read at a recorded step (_F_rec): the same bits in those
    # rows and in the derivatives as _F_all, and no other row written
    from smtrack_blocks.compiled.graph.fused_source import evaluation_plans
    from smtrack_blocks.compiled.lanes.batch_kernel import _metric_rows
    from smtrack_blocks.compiled.lanes.fuse import fused_evaluations

    compiled = sb.compile(sb.scenarios.get("fig3").system())
    mi, _ = compiled._metric_spec(np.array([0.0, 1.0]), 0.5, 0.1, 1e-2)
    rows = _metric_rows(mi)
    labels = [compiled.output_labels[r] for r in rows]
    assert labels == ["distance", "s[0]", "s[1]", "u[0]", "u[1]"]
    dx_plan, full_plan, _ = evaluation_plans(compiled.graph,
                                             compiled.switches)
    functions = fused_evaluations(compiled.graph, dx_plan, full_plan,
                                  compiled._slices,
                                  (False,) * compiled.nparams,
                                  recorded_rows=rows)
    rng = np.random.default_rng(5)
    nx, ny = compiled.graph.nstates, compiled.noutputs
    p = compiled._default_packed
    X = rng.normal(size=(nx, LANES))
    P = np.repeat(p[:, None], LANES, axis=1)
    heavy, light = compiled.pack({"mass": 1.3}), compiled.pack({"mass": 0.7})
    mass = np.flatnonzero((heavy != light) & ~np.isnan(heavy))
    P[mass] = rng.uniform(0.5, 1.5, size=(mass.size, LANES))   # per lane
    written = {}
    for name in ("_F_all", "_F_rec"):
        YO = np.full((ny, LANES), np.nan)
        DX = np.zeros((nx, LANES))
        jitted(functions[name])(12.3, X, P, tuple(p), YO, DX)
        written[name] = YO, DX
    (full, dx_full), (recorded, dx_recorded) = written.values()
    np.testing.assert_array_equal(dx_recorded, dx_full)
    np.testing.assert_array_equal(recorded[rows], full[rows])
    others = [r for r in range(ny) if r not in rows]
    assert np.isnan(recorded[others]).all() and np.isfinite(full).all()
