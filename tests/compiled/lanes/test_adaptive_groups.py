"""Adaptive batches in lanes (issue 13): per-lane steps with masks
(:mod:`smtrack_blocks.compiled.lanes.adaptive_groups`) against one run per thread
and single runs.

The lanes do the scalar integrator's arithmetic, operation for operation,
and every kernel the engine compiles calls the same transcendental
functions (:mod:`smtrack_blocks.compiled.mathlib.kernel_math`), so the rows are
equal bit for bit.  That equality is not the figures' insensitivity: an
adaptive step is a continuous function of the state, so a rounding-size
change anywhere moves every later step, and the figures with it; the
one-run-per-thread rows from initial states one ulp away are checked here
to move.

Two lane modules are compiled here (Fig. 3 over the mass, the kinematic
loop over alpha), 20-35 s each on first use.
"""

import warnings

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.simulation import batches
from smtrack_blocks.compiled import engine
from smtrack_blocks.compiled.integrators.c_library import METHODS
from smtrack_blocks.compiled.runtime.kernel_cache import quiet_first_class
from smtrack_blocks.compiled.lanes.batch_kernel import LANES

numba = pytest.importorskip("numba")

FIGURES = list(sb.metrics.FIGURE_NAMES)
SETTINGS = dict(horizon=8.0, window=4.0, progress=False)


def _gap(a, b):
    """Per column, the largest absolute difference (equal values, NaN with
    NaN and inf with inf count as none)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    with np.errstate(invalid="ignore"):
        gap = np.where(same, 0.0, np.abs(a - b))
    return np.nanmax(gap, axis=0)


def _equal_and_sensitive(lanes, scalar, ulp, what):
    """Every column of ``lanes`` equal to ``scalar``'s, bit for bit (NaN
    where both are), although the one-ulp rows ``ulp`` move some."""
    for name, a, b in zip(what, np.asarray(lanes, float).T,
                          np.asarray(scalar, float).T):
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert _gap(ulp, scalar).max() > 0.0    # rounding would show


@pytest.fixture(scope="module")
def fig3_batches():
    """LANES + 8 Fig. 3 runs over the mass (one full group of LANES and a
    partial one), at the default accuracy: in lanes, one run per thread,
    and one run per thread from initial states one ulp away."""
    fig3 = sb.scenarios.get("fig3")
    loop = fig3.system()
    x0 = fig3.initial_state(loop)
    rows = [{"mass": m} for m in np.linspace(0.5, 1.5, LANES + 8)]
    moved = np.tile(np.nextafter(x0, np.inf), (len(rows), 1))
    lanes = sb.simulate_batch(loop, rows, x0, lanes=True,
                              return_trajectories=True, **SETTINGS)
    scalar = sb.simulate_batch(loop, rows, x0, lanes=False,
                               return_trajectories=True, **SETTINGS)
    ulp = sb.simulate_batch(loop, rows, moved, lanes=False,
                            return_trajectories=True, **SETTINGS)
    return loop, x0, rows, lanes, scalar, ulp


def test_adaptive_lane_rows_equal_one_run_per_thread_bit_for_bit(
        fig3_batches):
    *_, (lanes, lane_paths), (scalar, paths), (ulp, ulp_paths) = fig3_batches
    assert scalar["success"].all() and lanes["success"].all()
    columns = FIGURES + [f"{name}_error" for name in FIGURES]
    _equal_and_sensitive(lanes[columns].to_numpy(),
                         scalar[columns].to_numpy(),
                         ulp[columns].to_numpy(), columns)
    # the trajectories too, sample by sample
    np.testing.assert_array_equal(lane_paths.outputs, paths.outputs)
    np.testing.assert_array_equal(lane_paths.states, paths.states)
    assert np.abs(ulp_paths.outputs - paths.outputs).max() > 0.0


def test_adaptive_lane_rows_equal_single_runs(fig3_batches):
    loop, x0, rows, (lanes, lane_paths), (scalar, paths), _ = fig3_batches
    for run in (0, LANES - 1, LANES + 7):  # group 1, both ends; the last
        single = sb.simulate(loop, SETTINGS["horizon"], initial_state=x0,
                             params=rows[run])
        # a single sb.simulate run is its lane run and its run of one run
        # per thread, to the bit
        np.testing.assert_array_equal(single.time, lane_paths.time)
        np.testing.assert_array_equal(single.outputs, lane_paths.outputs[run])
        np.testing.assert_array_equal(single.states, paths.states[run])
        # its figures, from metrics.summary in numpy (the batch accumulates
        # them in the kernel: the control energy's sum may round otherwise)
        figures = sb.metrics.summary(single, window=SETTINGS["window"],
                                     warn=False)
        np.testing.assert_allclose(
            lanes[FIGURES].iloc[run].to_numpy(float),
            [figures[name] for name in FIGURES], rtol=1e-14, atol=0.0)


def test_large_adaptive_batches_run_in_lanes_by_default(fig3_batches):
    # the fixture compiled this pattern (the mass per run)
    from smtrack_blocks.compiled.lanes.adaptive_groups import AdaptiveLanes

    loop = fig3_batches[0]
    compiled = sb.compile(loop)
    rows = [{"mass": m} for m in np.linspace(0.5, 1.5, batches.LANE_MIN_RUNS)]
    PP = batches._pack_rows(compiled, rows)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # and silently
        assert isinstance(batches._lane_kernel(compiled, "dopri5", None, PP),
                          AdaptiveLanes)
        assert isinstance(batches._lane_kernel(compiled, "bs3", None, PP),
                          AdaptiveLanes)
        assert batches._lane_kernel(compiled, "dopri5", None, PP[:-1]) is None
        assert batches._lane_kernel(compiled, "dopri5", False, PP) is None


def _kernel_rows(compiled, kernel, rows, x0, horizon):
    """Figures, success and counters of ``kernel`` (adaptive_batch's
    signature) over ``rows``, at the default accuracy."""
    method, rtol, atol = sb.numerics.default_settings("compiled", None, None,
                                                      None)
    kind = engine.resolve_method(method)
    rtol, atol, max_step = engine._tolerances(rtol, atol, None)
    PP = batches._pack_rows(compiled, rows)
    runs = len(rows)
    X0 = np.tile(x0, (runs, 1)) if np.ndim(x0) == 1 else x0
    T = compiled.time_points(horizon, kind, None)
    mi, mf = compiled._metric_spec(T, horizon / 2, 0.1, 1e-2)
    M = np.full((runs, 10), np.nan)
    OK = np.zeros(runs, dtype=np.bool_)
    INFO = np.zeros((runs, 8), dtype=np.int64)
    with quiet_first_class():
        kernel(METHODS[kind], compiled.model, T, X0, PP, rtol, atol,
               max_step, False, np.zeros((runs, 0, 0)),
               np.zeros((runs, 0, 0)), mi, mf, engine._nacc(mi), M, OK, INFO)
    return M, OK, INFO


def test_a_lane_that_slides_runs_again_one_run_per_thread():
    # the kinematic loop of law (7) slides on grad J = 0 (relative degree
    # one): every lane leaves the lanes, and its row is the scalar one, bit
    # for bit
    loop = sb.kinematic_loop(law=7)
    compiled = sb.compile(loop)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    rows = [{"alpha": a} for a in np.linspace(0.2, 1.0, LANES + 1)]
    PP = batches._pack_rows(compiled, rows)
    kernel = compiled.batch_kernel("dopri5", batches._shared_entries(PP))
    M, OK, INFO = _kernel_rows(compiled, kernel, rows, x0, 3.0)
    Ms, OKs, INFOs = _kernel_rows(
        compiled, compiled.kernel("adaptive_batch"), rows, x0, 3.0)
    assert OK.all() and OKs.all()
    assert (INFO[:, 5] == 1).all()      # run again, one by one
    np.testing.assert_array_equal(M, Ms)
    np.testing.assert_array_equal(INFO[:, :5], INFOs[:, :5])


def test_when_no_lane_of_the_first_groups_stays_the_rest_skip_the_lanes():
    # every kinematic lane slides: after the first group per thread, the
    # other runs go to one run per thread directly, with the same rows
    import numba

    loop = sb.kinematic_loop(law=7)
    compiled = sb.compile(loop)
    x0 = sb.initial_state(loop, xt=[1.0, 1.0])
    workers = numba.get_num_threads()
    rows = [{"alpha": a} for a in np.linspace(0.2, 1.0, (workers + 1) * LANES
                                              + 3)]
    PP = batches._pack_rows(compiled, rows)
    kernel = compiled.batch_kernel("dopri5", batches._shared_entries(PP))
    M, OK, INFO = _kernel_rows(compiled, kernel, rows, x0, 3.0)
    Ms, OKs, INFOs = _kernel_rows(
        compiled, compiled.kernel("adaptive_batch"), rows, x0, 3.0)
    first = workers * LANES
    assert OK.all() and (INFO[:, 5] == 1).all()
    assert (INFO[:first, 6] > 0).all() and (INFO[first:, 6:8] == 0).all()
    np.testing.assert_array_equal(M, Ms)
    np.testing.assert_array_equal(INFO[:, :5], INFOs[:, :5])


def test_lanes_that_stay_keep_every_group_in_the_lanes(fig3_batches):
    # the Fig. 3 lanes stay: every group runs in lanes, past the first
    import numba

    loop, x0 = fig3_batches[:2]
    compiled = sb.compile(loop)
    rows = [{"mass": m} for m in np.linspace(0.5, 1.5, (
        numba.get_num_threads() + 1) * LANES)]
    PP = batches._pack_rows(compiled, rows)
    kernel = compiled.batch_kernel("dopri5", batches._shared_entries(PP))
    M, OK, INFO = _kernel_rows(compiled, kernel, rows, x0, 2.0)
    assert OK.all() and (INFO[:, 5] == 0).all() and (INFO[:, 6] > 0).all()
    Ms, _, _ = _kernel_rows(compiled, compiled.kernel("adaptive_batch"),
                            rows, x0, 2.0)
    np.testing.assert_array_equal(M, Ms)


def test_a_lane_that_fails_runs_again_and_leaves_the_others_alone(
        fig3_batches):
    # a velocity near the largest float overflows the position within a
    # few steps: the lane's error norm is not finite, it leaves the lanes,
    # and one run per thread fails it as it does alone; the other lanes of
    # its group compute what they compute without it, bit for bit
    loop, x0, rows = fig3_batches[:3]
    compiled = sb.compile(loop)
    PP = batches._pack_rows(compiled, rows)
    kernel = compiled.batch_kernel("dopri5", batches._shared_entries(PP))
    X0 = np.tile(x0, (len(rows), 1))
    bad = X0.copy()
    bad[5, list(loop.state_labels).index("plant_vp[0]")] = 1.5e308
    M, OK, INFO = _kernel_rows(compiled, kernel, rows, bad, 4.0)
    Ms, OKs, INFOs = _kernel_rows(
        compiled, compiled.kernel("adaptive_batch"), rows, bad, 4.0)
    M0, OK0, INFO0 = _kernel_rows(compiled, kernel, rows, X0, 4.0)
    assert not OK[5] and not OKs[5] and INFO[5, 0] == INFOs[5, 0] != 0
    assert INFO[5, 5] == 1 and (np.delete(INFO[:, 5], 5) == 0).all()
    np.testing.assert_array_equal(M[5], Ms[5])
    np.testing.assert_array_equal(INFO[5, :5], INFOs[5, :5])
    assert OK0.all() and np.delete(OK, 5).all()
    np.testing.assert_array_equal(np.delete(M, 5, axis=0),
                                  np.delete(M0, 5, axis=0))
    np.testing.assert_array_equal(np.delete(INFO[:, :6], 5, axis=0),
                                  np.delete(INFO0[:, :6], 5, axis=0))


def test_lanes_that_stay_keep_the_scalar_steps_and_figures(fig3_batches):
    # the same accepted and rejected steps, located events and figures as
    # one run per thread (the same arithmetic), and the group's
    # iterations: its slowest lane's attempts
    loop, x0, rows = fig3_batches[:3]
    compiled = sb.compile(loop)
    PP = batches._pack_rows(compiled, rows)
    kernel = compiled.batch_kernel("dopri5", batches._shared_entries(PP))
    M, OK, INFO = _kernel_rows(compiled, kernel, rows, x0, 4.0)
    Ms, OKs, INFOs = _kernel_rows(
        compiled, compiled.kernel("adaptive_batch"), rows, x0, 4.0)
    assert OK.all() and (INFO[:, 5] == 0).all()     # none left the lanes
    np.testing.assert_array_equal(INFO[:, :5], INFOs[:, :5])
    np.testing.assert_array_equal(M, Ms)
    for group in (slice(0, LANES), slice(LANES, len(rows))):
        attempts = INFOs[group, 1] + INFOs[group, 2]
        assert (INFO[group, 6] == attempts.max()).all()


def test_the_lanes_forms_of_the_metrics_and_the_margin_equal_the_originals(
        fig3_batches):
    # _metric_add_slots and _margins read the group's 2-D arrays by index
    # (no row views), a pass of slots per call; they must do what the C
    # library's accumulator and margin do, bit for bit, slot by slot in
    # each lane's time order, leaving the other rows alone
    from smtrack_blocks.compiled.integrators import c_library

    loop = fig3_batches[0]
    compiled = sb.compile(loop)
    module = next(m for (family, _), m in
                  compiled._lane_state["modules"].items()
                  if family == "adaptive")
    lib = c_library.library()
    rng = np.random.default_rng(7)
    T = np.linspace(0.0, 1.0, 60)
    mi, mf = compiled._metric_spec(T, 0.5, 0.1, 0.05)
    nacc = engine._nacc(mi)
    no = compiled.noutputs
    ro = np.zeros(no)
    slide = np.zeros(len(compiled.switches), dtype=np.bool_)
    # two lanes, rows 1 and 3 of A, their times spread over passes of four
    # slots: lane 1 takes a pass's first slots, lane 3 the rest, and one
    # slot per pass is skipped (IK < 0)
    accs = {1: np.zeros(nacc), 3: np.zeros(nacc)}
    next_time = {1: 0, 3: 0}
    A = np.zeros((5, nacc))
    for lane, acc in accs.items():
        lib.smt_metric_start(acc.ctypes.data, acc.size)
        A[lane] = acc
    while min(next_time.values()) < len(T):
        SL = np.array([1, 1, 3, 3, 3])
        IK = np.full(5, -1)
        TD = np.zeros(5)
        YO = np.zeros((no, 5))
        skipped = rng.integers(5)
        for k, lane in enumerate(SL):
            i = next_time[lane]
            if k == skipped or i >= len(T):
                continue
            yo = rng.normal(scale=0.2, size=no)
            if i == 40:
                yo[mi[1]] = np.nan      # a distance that is not a number
            IK[k], TD[k], YO[:, k] = i, T[i], yo
            lib.smt_metric_add(accs[lane].ctypes.data, i, T[i], yo.ctypes.data,
                               ro.ctypes.data, slide.ctypes.data,
                               mi.ctypes.data, mf.ctypes.data)
            next_time[lane] += 1
        module._metric_add_slots(A, SL, IK, TD, YO, 5, mi, mf)
        for lane, acc in accs.items():
            np.testing.assert_array_equal(A[lane], acc)
    assert (A[[0, 2, 4]] == 0.0).all()  # only the lanes' own rows
    nind = 3
    for _ in range(200):
        G = rng.normal(size=(nind, 5))
        MODE = rng.choice([-1.0, 0.0, 1.0], size=(4, nind))
        BAND = np.where(rng.random((4, nind)) < 0.5, 0.0,
                        rng.random((4, nind)))
        HYST = rng.random(4)
        SL = rng.integers(4, size=5)
        V = np.full(5, np.nan)
        module._margins(G, SL, 4, MODE, BAND, HYST, nind, V)
        for k in range(4):
            lane = SL[k]
            g, mode, band = (G[:, k].copy(), MODE[lane].copy(),
                             BAND[lane].copy())
            sig, slid = np.zeros(nind), np.zeros(nind, dtype=np.uint8)
            assert V[k] == lib.smt_margin(nind, g.ctypes.data,
                                          mode.ctypes.data, sig.ctypes.data,
                                          slid.ctypes.data, band.ctypes.data,
                                          HYST[lane])
        assert np.isnan(V[4])           # only the pass's n slots


def test_bogacki_shampine_lanes_agree_too(fig3_batches):
    # RK23 (bs3): three stages and a Hermite dense output instead of
    # Dormand-Prince's; the same module (the method is an argument)
    loop, x0, rows = fig3_batches[:3]
    settings = dict(SETTINGS, horizon=4.0, window=2.0, method="RK23",
                    error_estimate=False)
    moved = np.tile(np.nextafter(x0, np.inf), (len(rows), 1))
    lanes = sb.simulate_batch(loop, rows, x0, lanes=True, **settings)
    scalar = sb.simulate_batch(loop, rows, x0, lanes=False, **settings)
    ulp = sb.simulate_batch(loop, rows, moved, lanes=False, **settings)
    assert lanes["success"].all()
    _equal_and_sensitive(lanes[FIGURES].to_numpy(),
                         scalar[FIGURES].to_numpy(),
                         ulp[FIGURES].to_numpy(), FIGURES)


def test_lanes_not_compiled_yet_wait_for_a_batch_that_repays_them(
        fig3_batches, monkeypatch):
    # a pattern of shared parameters no batch compiled (mu varies): the
    # first chunk runs one run per thread, and its time per run decides
    loop, x0 = fig3_batches[0], fig3_batches[1]
    compiled = sb.compile(loop)
    rows = [{"mu": m} for m in np.linspace(0.2, 0.6, batches.LANE_MIN_RUNS + 8)]
    PP = batches._pack_rows(compiled, rows)
    assert compiled.lane_status("dopri5", batches._shared_entries(PP)) == "new"
    asked, decided = [], []
    monkeypatch.setattr(compiled, "batch_kernel",
                        lambda kind, uniform: asked.append(kind))
    settings = dict(SETTINGS, horizon=2.0, window=1.0, error_estimate=False)
    for repays in (False, True):
        monkeypatch.setattr(batches, "_lanes_repay",
                            lambda c, kind, seconds, r=repays:
                            decided.append(seconds) or r)
        table = sb.simulate_batch(compiled, rows, x0, expected_runs=10_000,
                                  **settings)
        assert table["success"].all()
    # once per batch, after its first chunk, for the runs still ahead of it
    assert len(decided) == 2 and all(s > 0 for s in decided)
    assert asked == ["dopri5"]
    with pytest.raises(ValueError, match="parameter 'expected_runs'"):
        sb.simulate_batch(compiled, rows, x0, expected_runs=0, **settings)
