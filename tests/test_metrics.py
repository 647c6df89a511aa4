"""Figures of merit on synthetic arrays with known answers."""

import control as ct
import numpy as np
import pytest

from smtrack_blocks import metrics


def test_distance_per_sample():
    xp = np.array([[0.0, 3.0, 1.0], [0.0, 4.0, 1.0]])
    xt = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    np.testing.assert_allclose(metrics.distance(xp, xt), [1.0, 5.0, 0.0])


def test_steady_state_max_and_mean_over_tail():
    t = np.linspace(0.0, 10.0, 101)           # step 0.1
    d = 10.0 - t                              # tail t in [8, 10]: d in [0, 2]
    ss_max, ss_mean = metrics.steady_state(t, d, window=2.0)
    assert ss_max == pytest.approx(2.0)
    assert ss_mean == pytest.approx(1.0)      # mean of 21 equally spaced values
    # The tail window includes its left end (t = 8) despite rounding.
    assert metrics.steady_state(t, d, window=0.1)[0] == pytest.approx(0.1)
    with pytest.raises(ValueError, match="window"):
        metrics.steady_state(t, d, window=0.0)


def test_capture_time_is_entry_after_which_it_stays():
    t = np.arange(8.0)
    d = np.array([5.0, 4.0, 3.0, 0.05, 0.2, 0.05, 0.01, 0.01])
    # Enters at t = 3, leaves at t = 4, re-enters at t = 5 and stays.
    assert metrics.capture_time(t, d, delta=0.1) == 5.0
    # Never outside: captured from the start.
    assert metrics.capture_time(t, np.zeros(8), delta=0.1) == 0.0
    # Outside at the end: not captured.
    assert np.isnan(metrics.capture_time(t, d[::-1], delta=0.1))
    # On the boundary counts as inside.
    assert metrics.capture_time(t, np.array([1, 1, .1, .1, .1, .1, .1, .1]),
                                delta=0.1) == 2.0


def test_capture_time_of_exponential_decay():
    t = np.linspace(0.0, 10.0, 10001)
    d = np.exp(-t)
    # First grid point with exp(-t) <= 0.1 is ln 10 rounded up to the grid.
    assert metrics.capture_time(t, d, 0.1) == pytest.approx(
        np.ceil(np.log(10.0) / 1e-3) * 1e-3, abs=1e-9)


def test_reaching_time():
    t = np.arange(5.0)
    s = np.array([[3.0, 2.0, 0.5, 0.0, 1.0], [4.0, 1.0, 0.5, 0.0, 1.0]])
    assert metrics.reaching_time(t, s, tol=1.0) == 2.0     # ||s|| = 0.707
    assert metrics.reaching_time(t, s, tol=0.0) == 3.0
    assert np.isnan(metrics.reaching_time(t, s + 10.0, tol=1.0))


def test_sign_switch_rate_of_a_sinusoid():
    f, window = 5.0, 2.0
    t = np.arange(0.0, 4.0 + 1e-9, 1e-3)
    s = np.vstack([np.sin(2 * np.pi * f * t + 0.3),
                   np.sin(2 * np.pi * f * t + 1.1)])
    rate = metrics.sign_switch_rate(t, s, window)
    # Two sign changes per period per component, two components.
    expected = 2 * (2 * f)
    assert abs(rate - expected) <= 2 * 2 / window   # +-1 change per component


def test_sign_switch_rate_counts_zero_as_its_own_sign():
    t = np.arange(6.0)
    s = np.array([5.0, 1.0, 0.0, -1.0, -1.0, 1.0])  # 1->0, 0->-1, -1->1
    assert metrics.sign_switch_rate(t, s, window=4.0) == pytest.approx(3 / 4)
    # A constant-sign signal never switches.
    assert metrics.sign_switch_rate(t, np.ones(6), window=4.0) == 0.0


def test_rms_of_norm_over_tail():
    t = np.linspace(0.0, 10.0, 1001)
    s = np.vstack([3.0 * np.ones_like(t), 4.0 * np.ones_like(t)])
    assert metrics.rms(t, s, window=5.0) == pytest.approx(5.0)
    # One component, a sine of amplitude A over whole periods in the tail.
    A = 2.0
    t = np.arange(0.0, 2.0, 1e-4)              # tail = last 1 s = 1 period
    s = A * np.sin(2 * np.pi * t)
    assert metrics.rms(t, s, window=1.0 - 1e-4) == pytest.approx(
        A / np.sqrt(2), rel=1e-3)
    # Only the tail counts.
    s = np.where(t < 1.0, 100.0, 1.0)
    assert metrics.rms(t, s, window=0.5) == pytest.approx(1.0)


def test_control_energy_trapezoid():
    T, h = 3.0, 0.01
    t = np.arange(0.0, T + h / 2, h)
    u = np.vstack([2.0 * np.ones_like(t), np.ones_like(t)])
    assert metrics.control_energy(t, u) == pytest.approx(5.0 * T)
    # u = t: the trapezoid rule on t^2 gives T^3/3 + T h^2 / 6 exactly.
    assert metrics.control_energy(t, t) == pytest.approx(T ** 3 / 3 + T * h ** 2 / 6,
                                                         rel=1e-12)


def _response():
    t = np.linspace(0.0, 10.0, 1001)
    d = np.exp(-t)
    s = np.vstack([np.sin(20 * t + 0.1), np.cos(20 * t + 0.1)])  # ||s|| = 1
    u = np.vstack([np.ones_like(t), np.zeros_like(t)])
    outputs = np.vstack([d, s, u])
    return t, d, s, u, ct.TimeResponseData(
        t, outputs, issiso=False,
        output_labels=["distance", "s[0]", "s[1]", "u[0]", "u[1]"])


def test_signal_reads_indexed_and_scalar_outputs():
    t, d, s, u, resp = _response()
    np.testing.assert_array_equal(metrics.signal(resp, "distance")[0], d)
    np.testing.assert_array_equal(metrics.signal(resp, "s"), s)
    assert metrics.signal(resp, "u").shape == (2, t.size)
    with pytest.raises(KeyError, match="'z'"):
        metrics.signal(resp, "z")


def test_summary_on_synthetic_response():
    t, d, s, u, resp = _response()
    out = metrics.summary(resp, window=2.0, delta=0.1, s_tol=1e-2)
    assert out["final_distance"] == pytest.approx(np.exp(-10.0))
    assert out["steady_state_max_distance"] == pytest.approx(np.exp(-8.0))
    assert out["capture_time"] == pytest.approx(2.31)   # first grid t >= ln 10
    assert np.isnan(out["reaching_time"])               # ||s|| = 1 throughout
    assert out["s_rms"] == pytest.approx(1.0)
    assert out["control_energy"] == pytest.approx(10.0)
    # 20 rad/s: 20/pi sign changes per second per component.
    assert abs(out["switch_rate"] - 2 * 20 / np.pi) <= 2 * 2 / 2.0
