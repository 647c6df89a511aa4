"""The test FMUs themselves: valid descriptions, and fmpy's own simulation
of them gives the analytic answers (so that the block tests can trust
them as references)."""

import numpy as np
import pytest
from conftest import bounce_times
from testmodels import SPECS, validate

fmpy = pytest.importorskip("fmpy")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", sorted(SPECS))
def test_every_test_fmu_passes_fmpys_validation(test_fmus, model, version):
    assert validate(test_fmus[model, version]) == []


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_bounces_the_ball_at_the_analytic_times(test_fmus, version):
    r = fmpy.simulate_fmu(str(test_fmus["bouncing_ball", version]),
                          fmi_type="ModelExchange", stop_time=3.0, output_interval=1e-4,
                          relative_tolerance=1e-10)
    t, bounces = r["time"], r["bounces"]
    seen = t[1:][np.diff(bounces) > 0]
    expected = bounce_times()
    assert len(seen) == len(expected) == bounces[-1] == 7
    # fmpy records each event at its located time (CVode's root finding:
    # within 2e-9 here, the error growing with each bounce)
    assert np.max(np.abs(seen - expected)) < 1e-8
    assert r["h"][-1] == 0.0 and r["v"][-1] == 0.0       # at rest


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_climbs_the_staircase_by_time_events(test_fmus, version):
    r = fmpy.simulate_fmu(str(test_fmus["staircase", version]),
                          fmi_type="ModelExchange", stop_time=2.0, output_interval=0.01)
    t = r["time"]
    inside = (np.abs(t / 0.5 - np.round(t / 0.5)) > 1e-9)
    np.testing.assert_array_equal(r["count"][inside],
                                  np.floor(t[inside] / 0.5))
    k = np.floor(t / 0.5 + 1e-12)
    x = 0.5 * 0.5 * k * (k - 1) + k * (t - 0.5 * k)
    assert np.max(np.abs(r["x"] - x)) < 1e-9


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_fmpy_runs_the_counter_with_its_discrete_input(test_fmus, version,
                                                       kind):
    r = fmpy.simulate_fmu(str(test_fmus["counter", version]), fmi_type=kind,
                          stop_time=2.0, output_interval=0.01,
                          start_values={"k": 3})
    assert r["x"][-1] == pytest.approx(6.0, abs=1e-9)
