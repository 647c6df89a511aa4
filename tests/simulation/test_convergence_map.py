"""The convergence map's worst cases, at the defaults.

``benchmarks/convergence_map.py`` ran the compiled engine's defaults (RK45
with located switching instants, rtol 1e-7) on 54 points of the parameter
box (mass 0.5-1.5, mu 0.05-1, eta 1-100, alpha 0.01-10, beta 1-5 on Fig. 3;
the obstacle set-up of Fig. 7; laws (7) and (8)) against references at rtol
1e-10.  The worst relative errors it measured, per figure, over the 53
points with a converged value: final distance 5.7e-3, steady-state max
5.7e-6, mean 2.6e-5, s RMS 1.6e-5, control energy 5.0e-5, the times and
the switch rate 0 (within one sample / one switch).  Here those points run
again: every figure within the issue's 2 % (the measured worst is 0.6 %),
and its error estimate at least as large as its true error.  The map's one
point without a converged value (chaotic) must be flagged by the estimate.
"""

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks import metrics
from smtrack_blocks.paper import scenarios

pytest.importorskip("numba")

WORST = {
    "final distance, energy (stiff: eta u0 / M = 7e3/s)": (
        "fig3", dict(mass=1.471023278310895, mu=0.06758500379227568,
                     eta=85.54913957514424, alpha=5.065010280877275,
                     beta=4.096395093947649)),
    "control energy": (
        "fig3", dict(mass=1.294146060012281, mu=0.11235678726574543,
                     eta=41.05391410245038, alpha=0.9017073619656166,
                     beta=2.6259195283055305)),
    "the issue's 12 % of RK4 at 1 ms": ("fig3", dict(mass=0.75)),
    "final distance, s RMS (obstacle)": (
        "fig7", dict(mass=1.4614030122756958, mu=0.06769440314978639,
                     eta=8.92847687101907)),
    "steady-state max and mean (law (8), beta < gamma_t)": (
        "law8", dict(beta=1.332170743495226)),
}


def _scenario(key):
    if key == "law8":
        return scenarios.get("fig1").with_options(law=8)
    return scenarios.get(key)


def _figures(key, params, **settings):
    scenario = _scenario(key).with_params(**params)
    resp = sb.simulate(scenario, engine="compiled", **settings)
    return metrics.summary(resp, window=scenario.window, warn=False)


@pytest.mark.parametrize("case", sorted(WORST))
def test_worst_points_are_within_2_percent_and_bracketed(case):
    key, params = WORST[case]
    default = _figures(key, params)
    reference = _figures(key, params, rtol=1e-10, atol=1e-12,
                         error_estimate=False)
    for name, value in default.items():
        ref = reference[name]
        if not np.isfinite(ref):
            assert value == ref or (np.isnan(value) and np.isnan(ref))
            continue
        true = abs(value - ref)
        slack = 1.0001 * default.resolution[name]
        assert true <= max(0.02 * abs(ref), slack), (name, value, ref)
        assert true <= max(default.error[name], slack), name


def test_the_chaotic_point_has_no_converged_value_and_the_estimate_says_so():
    # mu = 0.76 (a slow filter) around the obstacle: a 1e-9 change of the
    # initial state moves the windowed figures by percents.
    key, params = "fig7", dict(mass=1.3453092919662595, mu=0.7552832029591707,
                               eta=2.769353894789606)
    scenario = _scenario(key).with_params(**params)
    system = scenario.system()
    x0 = scenario.initial_state(system)
    compiled = sb.compile(system)
    T = np.linspace(0.0, scenario.horizon, 300001)
    # the map's test: the reference (rtol 1e-10) from x0 and from x0 moved
    # by 1e-9 of its size
    a, b = (metrics.summary(compiled.run(T, x, params, rtol=1e-10,
                                         atol=1e-12), window=50.0,
                            warn=False)
            for x in (x0, x0 * (1.0 + 1e-9) + 1e-9))
    moved = abs(a["steady_state_max_distance"]
                - b["steady_state_max_distance"])
    assert moved > 0.01 * a["steady_state_max_distance"]
    default = _figures(key, params)
    assert "steady_state_max_distance" in default.exceeding()
