"""Each block: outputs for known inputs (hand-computed), sign(0) = 0, shapes
and signal names for n = 1, 2, 3, parameter defaults and overrides."""

import math

import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.framework.contract import BlockSystem


def labels(base, n):
    """``['base[0]', ..., 'base[n-1]']``."""
    return [f"{base}[{i}]" for i in range(n)]


DIMS = [1, 2, 3]


def out(sys, u=(), x=None, t=0.0, params=None):
    x = np.zeros(sys.nstates) if x is None else np.asarray(x, float)
    return np.asarray(sys.output(t, x, np.asarray(u, float), params=params))


def rhs(sys, x, u=(), t=0.0, params=None):
    return np.asarray(sys.dynamics(t, np.asarray(x, float),
                                   np.asarray(u, float), params=params))


# ---------------------------------------------------------------- targets


def test_paper_target_velocity_and_bound():
    tgt = sb.paper_target()
    assert isinstance(tgt, BlockSystem)
    assert list(tgt.state_labels) == labels("xt", 2)
    assert list(tgt.output_labels) == labels("xt", 2) + labels("vt", 2)
    assert tgt.ninputs == 0
    for t in (0.0, 0.7, 3.0):
        v = [0.05 + 0.1 * math.sin(2 * t), 1.9 * math.sin(0.5 * t)]
        np.testing.assert_allclose(rhs(tgt, [1.0, 1.0], t=t), v, atol=1e-15)
        np.testing.assert_allclose(out(tgt, x=[1.0, 2.0], t=t),
                                   [1.0, 2.0] + v, atol=1e-15)
    # gamma_t = || |a| + sum |b| || = ||[0.05 + 0.1, 1.9]||
    assert tgt.speed_bound == pytest.approx(math.hypot(0.15, 1.9))


def test_paper_target_n3_extra_axis_stands_still():
    tgt = sb.paper_target(3)
    assert list(tgt.state_labels) == labels("xt", 3)
    v = rhs(tgt, np.zeros(3), t=1.3)
    assert v[2] == 0.0
    assert v[1] == pytest.approx(1.9 * math.sin(0.65))
    with pytest.raises(ValueError, match=r"n = 1.*>= 2"):
        sb.paper_target(1)


@pytest.mark.parametrize("n", DIMS)
def test_constant_velocity_target(n):
    vel = np.arange(1.0, n + 1) * (-1) ** np.arange(n)
    tgt = sb.constant_velocity_target(vel)
    assert list(tgt.output_labels) == labels("xt", n) + labels("vt", n)
    np.testing.assert_array_equal(rhs(tgt, np.zeros(n), t=5.0), vel)
    assert tgt.speed_bound == pytest.approx(np.linalg.norm(vel))


def test_sinusoidal_target_two_modes_hand_computed():
    a = [0.5, -0.2]
    b = [[1.0, 0.5], [0.3, 0.0]]
    w = [[1.0, 3.0], [2.0, 1.0]]
    ph = [[0.0, 0.5], [1.0, 0.0]]
    tgt = sb.sinusoidal_target(2, a, b, w, ph)
    t = 0.4
    v = [0.5 + math.sin(t) + 0.5 * math.sin(3 * t + 0.5),
         -0.2 + 0.3 * math.sin(2 * t + 1.0)]
    np.testing.assert_allclose(rhs(tgt, [0, 0], t=t), v, atol=1e-15)
    assert tgt.speed_bound == pytest.approx(math.hypot(2.0, 0.5))


def test_target_params_override():
    tgt = sb.paper_target()
    v = rhs(tgt, [0, 0], t=0.0, params={"target_offset": [1.0, -1.0]})
    np.testing.assert_allclose(v, [1.0, -1.0])
    # Without params the defaults are back.
    np.testing.assert_allclose(rhs(tgt, [0, 0], t=0.0), [0.05, 0.0])


@pytest.mark.parametrize("n", DIMS)
def test_random_target_is_seeded_and_bounded(n):
    a = sb.random_target(n, speed=1.5, seed=7)
    b = sb.random_target(n, speed=1.5, seed=7)
    c = sb.random_target(n, speed=1.5, seed=8)
    assert a.speed_bound == pytest.approx(1.5)
    ts = np.linspace(0.0, 200.0, 2001)
    va = np.array([rhs(a, np.zeros(n), t=t) for t in ts])
    vb = np.array([rhs(b, np.zeros(n), t=t) for t in ts])
    vc = np.array([rhs(c, np.zeros(n), t=t) for t in ts])
    np.testing.assert_array_equal(va, vb)
    assert not np.allclose(va, vc)
    speeds = np.linalg.norm(va, axis=1)
    assert speeds.max() <= 1.5 * (1 + 1e-12)
    assert speeds.max() > 0.1          # it does move
    assert list(a.output_labels) == labels("xt", n) + labels("vt", n)


def test_function_target():
    tgt = sb.function_target(lambda t: np.array([math.cos(t), math.sin(t)]),
                             n=2, speed_bound=1.0)
    np.testing.assert_allclose(rhs(tgt, [0, 0], t=1.0),
                               [math.cos(1.0), math.sin(1.0)])
    np.testing.assert_allclose(out(tgt, x=[3.0, 4.0], t=0.0), [3, 4, 1, 0])
    assert tgt.speed_bound == 1.0
    assert tgt.definition.compilable is False
    with pytest.raises(ValueError, match=r"shape \(3,\).*n = 2"):
        sb.function_target(lambda t: np.zeros(3), n=2, speed_bound=1.0)
    with pytest.raises(TypeError, match="callable"):
        sb.function_target(3.0, n=2, speed_bound=1.0)
    with pytest.raises(ValueError, match=r"'speed_bound' = -1.*> 0"):
        sb.function_target(lambda t: np.zeros(2), n=2, speed_bound=-1)


# ---------------------------------------------------- potential, distance


@pytest.mark.parametrize("n", DIMS)
def test_quadratic_gradient_and_potential(n, rng):
    pot = sb.potential_gradient(n)
    assert list(pot.input_labels) == labels("xp", n) + labels("xt", n)
    assert list(pot.output_labels) == labels("grad", n) + ["J"]
    assert pot.nstates == 0
    xp, xt = rng.normal(size=n), rng.normal(size=n)
    y = out(pot, np.concatenate([xp, xt]))
    np.testing.assert_allclose(y[:n], xp - xt, atol=1e-15)
    assert y[n] == pytest.approx(0.5 * np.sum((xp - xt) ** 2))
    # Safe at zero.
    np.testing.assert_array_equal(out(pot, np.zeros(2 * n)), np.zeros(n + 1))


def test_obstacle_potential_hand_computed():
    # Paper's obstacle: magnitude 50, spread 2 at [5, 5].
    pot = sb.potential_gradient(2, obstacles=[([5.0, 5.0], 50.0, 2.0)])
    xp, xt = np.array([6.0, 5.0]), np.array([10.0, 10.0])
    y = out(pot, np.concatenate([xp, xt]))
    e = math.exp(-1.0 / 8.0)             # ||xp - c||^2 = 1, 2 sigma^2 = 8
    assert y[2] == pytest.approx(0.5 * (16 + 25) + 50 * e)
    np.testing.assert_allclose(y[:2], (xp - xt) - (50 / 4) * e * np.array([1, 0]))


def test_gradient_matches_finite_differences_of_J(rng):
    obstacles = [([5.0, 5.0], 50.0, 2.0), ([1.0, -2.0], 3.0, 0.7)]
    pot = sb.potential_gradient(2, obstacles)
    h = 1e-6
    for _ in range(20):
        xp, xt = rng.uniform(-3, 8, 2), rng.uniform(-3, 8, 2)
        grad = out(pot, np.concatenate([xp, xt]))[:2]
        fd = [(out(pot, np.concatenate([xp + h * e, xt]))[2]
               - out(pot, np.concatenate([xp - h * e, xt]))[2]) / (2 * h)
              for e in np.eye(2)]
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-6)


def test_condition_3_for_the_attractive_potential(rng):
    # (3): grad_xp J = -grad_xt J holds for (4) (obstacles depend on xp only).
    pot = sb.potential_gradient(3)
    h = 1e-6
    xp, xt = rng.normal(size=3), rng.normal(size=3)
    grad_xp = out(pot, np.concatenate([xp, xt]))[:3]
    grad_xt = [(out(pot, np.concatenate([xp, xt + h * e]))[3]
                - out(pot, np.concatenate([xp, xt - h * e]))[3]) / (2 * h)
               for e in np.eye(3)]
    np.testing.assert_allclose(grad_xp, -np.array(grad_xt), atol=1e-6)


def test_obstacle_params_override():
    pot = sb.potential_gradient(2, obstacles=[([0.0, 0.0], 1.0, 1.0)])
    assert set(pot.params) == {"obstacle_centres", "obstacle_magnitudes",
                               "obstacle_spreads"}
    u = np.array([1.0, 0.0, 1.0, 0.0])     # xp = xt: only the obstacle acts
    y = out(pot, u, params={"obstacle_magnitudes": [0.0]})
    np.testing.assert_allclose(y, [0, 0, 0], atol=1e-15)
    y = out(pot, u, params={"obstacle_magnitudes": [2.0],
                            "obstacle_spreads": [0.5]})
    e = math.exp(-1.0 / 0.5)
    np.testing.assert_allclose(y, [-(2.0 / 0.25) * e, 0.0, 2.0 * e])


@pytest.mark.parametrize("n", DIMS)
def test_distance_block(n):
    d = sb.distance(n)
    assert list(d.input_labels) == labels("xp", n) + labels("xt", n)
    assert list(d.output_labels) == ["distance"]
    xp = np.full(n, 3.0)
    assert out(d, np.concatenate([xp, np.zeros(n)]))[0] == pytest.approx(
        3.0 * math.sqrt(n))


# --------------------------------------------------------------- switching


@pytest.mark.parametrize("n", DIMS)
def test_switching_block_names(n):
    sw = sb.switching_block(n)
    assert list(sw.input_labels) == labels("v", n)
    assert list(sw.output_labels) == labels("w", n)
    sw = sb.switching_block(n, input="grad", output="sg")
    assert list(sw.input_labels) == labels("grad", n)
    assert list(sw.output_labels) == labels("sg", n)


def test_sign_switching_hand_computed_and_sign_zero_is_zero():
    sw = sb.switching_block(3, kind="sign", gain=2.5)
    np.testing.assert_array_equal(out(sw, [-0.3, 0.0, 4.0]), [-2.5, 0.0, 2.5])
    np.testing.assert_array_equal(out(sw, [0.0, -0.0, 0.0]), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(sb.switch_functions.sign(np.array([-1e-300, 0.0,
                                                              1e-300])),
                                  [-1.0, 0.0, 1.0])


def test_tanh_and_saturation_switching():
    v = np.array([-0.5, 0.0, 0.02])
    sw = sb.switching_block(3, kind="tanh", gain=2.0, eta=10.0)
    np.testing.assert_allclose(out(sw, v), 2.0 * np.tanh(10.0 * v))
    sw = sb.switching_block(3, kind="saturation", gain=1.0, phi=0.1)
    np.testing.assert_allclose(out(sw, v), [-1.0, 0.0, 0.2])
    # 'sat' is an alias; codes work too.
    sw2 = sb.switching_block(3, kind="sat", phi=0.1)
    np.testing.assert_array_equal(out(sw2, v), out(sw, v))
    assert sb.switch_functions.kind_code(sb.switch_functions.TANH) == sb.switch_functions.TANH


def test_switching_params_override_and_rename():
    sw = sb.switching_block(2, kind="tanh", gain=1.0, eta=1.0,
                            param_names={"gain": "beta"})
    assert set(sw.params) == {"beta", "eta", "phi"}
    y = out(sw, [0.1, -0.2], params={"beta": 3.0, "eta": 5.0})
    np.testing.assert_allclose(y, 3.0 * np.tanh(5.0 * np.array([0.1, -0.2])))
    with pytest.raises(ValueError, match="unknown parameter"):
        sb.switching_block(2, param_names={"mu": "x"})
    with pytest.raises(ValueError, match="'bang'"):
        sb.switching_block(2, kind="bang")


# ------------------------------------------------------------------ filter


@pytest.mark.parametrize("n", DIMS)
def test_filter_names(n):
    f = sb.lowpass_filter(n)
    assert list(f.input_labels) == labels("grad", n)
    assert list(f.state_labels) == labels("z", n)
    assert list(f.output_labels) == labels("z", n)
    f = sb.lowpass_filter(n, switch=None)
    assert list(f.input_labels) == labels("w", n)
    assert f.definition.feedthrough is False


def test_filter_dynamics_hand_computed():
    z = np.array([0.5, -1.0, 0.2])
    g = np.array([-3.0, 0.0, 1e-9])
    f = sb.lowpass_filter(3, mu=0.5, beta=2.0)               # sign inside
    # mu z' = -z + beta sign(g), sign(0) = 0
    np.testing.assert_allclose(rhs(f, z, g), (np.array([-2.0, 0.0, 2.0]) - z) / 0.5)
    np.testing.assert_array_equal(out(f, g, x=z), z)         # output is z
    lin = sb.lowpass_filter(3, mu=0.25, switch=None)
    np.testing.assert_allclose(rhs(lin, z, g), (g - z) / 0.25)
    tanh = sb.lowpass_filter(3, mu=0.5, beta=2.0, switch="tanh", filter_eta=3.0)
    np.testing.assert_allclose(rhs(tanh, z, g), (2.0 * np.tanh(3.0 * g) - z) / 0.5)
    sat = sb.lowpass_filter(3, mu=0.5, beta=2.0, switch="saturation",
                            filter_phi=2.0)
    np.testing.assert_allclose(rhs(sat, z, g), (2.0 * np.clip(g / 2.0, -1, 1) - z) / 0.5)


def test_filter_params_override():
    f = sb.lowpass_filter(2, mu=0.5, beta=2.0)
    assert f.params["mu"] == 0.5 and f.params["beta"] == 2.0
    d = rhs(f, [0.0, 0.0], [1.0, -1.0], params={"mu": 0.1, "beta": 3.0})
    np.testing.assert_allclose(d, [30.0, -30.0])
    f2 = sb.lowpass_filter(2, mu=0.5)
    assert BlockSystem(f2.definition, params={"mu": 0.2}).params["mu"] == 0.2


# ------------------------------------------------------------------ surface


@pytest.mark.parametrize("n", DIMS)
def test_surface_names(n):
    s = sb.sliding_surface(n)
    assert list(s.input_labels) == labels("vp", n) + labels("grad", n) + labels("z", n)
    assert list(s.output_labels) == labels("s", n)
    s = sb.sliding_surface(n, ideal=True)
    assert list(s.input_labels) == labels("vp", n) + labels("grad", n)


def test_surfaces_hand_computed():
    v, g, z = np.array([1.0, -2.0]), np.array([3.0, 0.0]), np.array([0.5, 0.25])
    s_new = sb.sliding_surface(2, alpha=0.1, beta=2.0)
    np.testing.assert_allclose(out(s_new, np.concatenate([v, g, z])),
                               v + 0.1 * g + z)
    ideal = sb.sliding_surface(2, alpha=0.1, beta=2.0, ideal=True)
    # (10): s = v + alpha g + beta sign(g), sign(0) = 0 on the second axis.
    np.testing.assert_allclose(out(ideal, np.concatenate([v, g])),
                               [1.0 + 0.3 + 2.0, -2.0])
    np.testing.assert_allclose(
        out(ideal, np.concatenate([v, g]), params={"alpha": 1.0, "beta": 0.5}),
        [1.0 + 3.0 + 0.5, -2.0])


# ---------------------------------------------------------------- SMC law


@pytest.mark.parametrize("n", DIMS)
def test_smc_names(n):
    law = sb.smc_law(n)
    assert list(law.input_labels) == (labels("s", n) + labels("vp", n)
                                      + labels("grad", n))
    assert list(law.output_labels) == labels("u", n) + ["u0"]
    assert law.definition.feedthrough is True


def test_smc_fixed_gain_sign_and_damping():
    law = sb.smc_law(3, u0=5.0, switch="sign", damping_known=[0.5, 1.0, 0.0])
    s = np.array([0.1, 0.0, -2.0])
    v = np.array([1.0, 2.0, 3.0])
    y = out(law, np.concatenate([s, v, np.zeros(3)]))
    # u = -u0 sign(s) + f_p^k, f_p^k = c v; sign(0) = 0.
    np.testing.assert_allclose(y, [-5.0 + 0.5, 0.0 + 2.0, 5.0 + 0.0, 5.0])
    # Zero s, zero v: zero force.
    np.testing.assert_array_equal(out(law, np.zeros(9))[:3], np.zeros(3))
    y = out(law, np.concatenate([s, v, np.zeros(3)]), params={"u0": 1.0})
    assert y[3] == 1.0


def test_smc_tanh_and_saturation():
    s = np.array([0.05, -0.3])
    law = sb.smc_law(2, u0=4.0, switch="tanh", eta=10.0)
    np.testing.assert_allclose(out(law, np.concatenate([s, np.zeros(4)]))[:2],
                               -4.0 * np.tanh(10.0 * s))
    law = sb.smc_law(2, u0=4.0, switch="saturation", phi=0.1)
    np.testing.assert_allclose(out(law, np.concatenate([s, np.zeros(4)]))[:2],
                               [-2.0, 4.0])


BOUNDS = dict(mass_min=0.5, mass_max=1.5, fbar=1.0, eps=1.0, alpha=0.1,
              beta=2.0, gamma_t=2.0, mu=0.5)


def test_smc_online_gain_12_hand_computed():
    law = sb.smc_law(2, u0="12", switch="sign", **BOUNDS)
    s, v, g = np.array([0.3, -0.4]), np.array([3.0, 4.0]), np.array([1.0, 1.0])
    y = out(law, np.concatenate([s, v, g]))
    jbar = 0.1 * 5.0 + 0.1 * 2.0                       # (12)
    u0 = 1.5 * (1.0 / 0.5 + jbar + 2 * 2.0 / 0.5 + 1.0)  # conservative, (15)
    assert y[2] == pytest.approx(u0)
    np.testing.assert_allclose(y[:2], [-u0, u0])


def test_smc_online_gain_13_and_paper_rule():
    s, v, g = np.array([0.3, -0.4]), np.array([3.0, 4.0]), np.array([6.0, 8.0])
    jbar = 0.01 * 10.0 + 0.1 * (0.5 + 2.0 + 2.0)        # (13)
    js = 2 * 2.0 / 0.5
    law = sb.smc_law(2, u0="13", switch="sign", **BOUNDS)
    assert out(law, np.concatenate([s, v, g]))[2] == pytest.approx(
        1.5 * (1.0 / 0.5 + jbar + js + 1.0))
    paper = sb.smc_law(2, u0="13", switch="sign", gain_rule="paper", **BOUNDS)
    assert out(paper, np.concatenate([s, v, g]))[2] == pytest.approx(
        1.5 * (1.0 / 1.5 + jbar + js + 1.0))
    # Overrides reach the on-line gain: mu = 0.1 makes J_s = 40.
    y = out(law, np.concatenate([s, v, g]), params={"mu": 0.1})
    assert y[2] == pytest.approx(1.5 * (1.0 / 0.5 + jbar + 40.0 + 1.0))


def test_smc_bad_u0_mode():
    with pytest.raises(ValueError, match=r"'u0' = '14'"):
        sb.smc_law(2, u0="14")
    with pytest.raises(ValueError, match=r"'gain_rule' = 'strict'"):
        sb.smc_law(2, gain_rule="strict")


# -------------------------------------------------------- kinematic pursuers


@pytest.mark.parametrize("n", DIMS)
def test_pursuer_names(n):
    p = sb.kinematic_pursuer(n)
    assert list(p.input_labels) == labels("grad", n)
    assert list(p.state_labels) == labels("xp", n)
    assert list(p.output_labels) == labels("xp", n)
    law = sb.kinematic_law(n)
    assert list(law.output_labels) == labels("u", n)
    assert law.nstates == 0


def test_law_7_and_8_hand_computed():
    g = np.array([2.0, 0.0, -0.5])
    p7 = sb.kinematic_pursuer(3, law=7, alpha=0.5, beta=2.0)
    # (7): -alpha g - beta sign(g); sign(0) = 0
    np.testing.assert_allclose(rhs(p7, np.zeros(3), g), [-1.0 - 2.0, 0.0, 0.25 + 2.0])
    p8 = sb.kinematic_pursuer(3, law=8, alpha=0.5, beta=2.0)
    np.testing.assert_allclose(rhs(p8, np.zeros(3), g), [-2.0, 0.0, 2.0])
    np.testing.assert_array_equal(out(p7, g, x=[1, 2, 3]), [1, 2, 3])
    for law in (7, 8):
        blk = sb.kinematic_law(3, law=law, alpha=0.5, beta=2.0)
        np.testing.assert_array_equal(
            out(blk, g), rhs(sb.kinematic_pursuer(3, law, 0.5, 2.0), np.zeros(3), g))
        np.testing.assert_array_equal(out(blk, np.zeros(3)), np.zeros(3))
    np.testing.assert_allclose(rhs(p7, np.zeros(3), g, params={"alpha": 1.0, "beta": 0.0001}),
                               [-2.0001, 0.0, 0.5001])
    with pytest.raises(ValueError, match=r"'law' = 9.*7 or 8"):
        sb.kinematic_pursuer(2, law=9)


# -------------------------------------------------------------------- plant


@pytest.mark.parametrize("n", DIMS)
def test_plant_names_and_dynamics(n, rng):
    p = sb.point_mass_plant(n, mass=2.0, damping=0.5, disturbance_amplitude=0.3,
                            disturbance_frequency=0.2, disturbance_phase=0.1)
    assert list(p.input_labels) == labels("u", n)
    assert list(p.state_labels) == labels("xp", n) + labels("vp", n)
    assert list(p.output_labels) == labels("xp", n) + labels("vp", n)
    x = rng.normal(size=2 * n)
    u = rng.normal(size=n)
    t = 1.7
    d = rhs(p, x, u, t=t)
    v = x[n:]
    # M x'' + c x' + a sin(w t + phi) = u
    np.testing.assert_allclose(d[:n], v)
    np.testing.assert_allclose(d[n:], (u - 0.5 * v - 0.3 * math.sin(0.2 * t + 0.1)) / 2.0)
    np.testing.assert_array_equal(out(p, u, x=x), x)


def test_plant_default_is_paper_disturbance_and_diagonal_mass():
    p = sb.point_mass_plant(2)
    t = 2.0
    np.testing.assert_allclose(rhs(p, np.zeros(4), [0.0, 0.0], t=t)[2:],
                               [-math.sin(0.4)] * 2)
    p = sb.point_mass_plant(2, mass=[1.0, 4.0], disturbance_amplitude=0.0)
    np.testing.assert_allclose(rhs(p, np.zeros(4), [2.0, 2.0])[2:], [2.0, 0.5])
    d = rhs(p, np.zeros(4), [2.0, 2.0], params={"mass": [2.0, 0.5]})
    np.testing.assert_allclose(d[2:], [1.0, 4.0])


# ----------------------------------------------------- contract, generally


ALL_FACTORIES = [
    lambda n: sb.potential_gradient(n), lambda n: sb.distance(n),
    lambda n: sb.switching_block(n), lambda n: sb.lowpass_filter(n),
    lambda n: sb.lowpass_filter(n, switch=None),
    lambda n: sb.sliding_surface(n), lambda n: sb.sliding_surface(n, ideal=True),
    lambda n: sb.smc_law(n), lambda n: sb.smc_law(n, u0=3.0, switch="sign"),
    lambda n: sb.kinematic_pursuer(n), lambda n: sb.kinematic_law(n, law=8),
    lambda n: sb.point_mass_plant(n), lambda n: sb.random_target(n),
    lambda n: sb.constant_velocity_target(np.ones(n)),
]


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("factory", ALL_FACTORIES)
def test_every_block_is_safe_at_zero_and_pure(factory, n):
    blk = factory(n)
    assert isinstance(blk, BlockSystem)
    u, x = np.zeros(blk.ninputs), np.zeros(blk.nstates)
    y1 = out(blk, u, x)
    y2 = out(blk, u, x)
    assert y1.shape == (blk.noutputs,)
    assert np.all(np.isfinite(y1))
    np.testing.assert_array_equal(y1, y2)          # no hidden state
    if blk.nstates:
        assert np.all(np.isfinite(rhs(blk, x, u)))
    # Feed-through flag tells the truth: an output that ignores u does not
    # change when u does.
    if not blk.definition.feedthrough and blk.ninputs:
        y3 = out(blk, np.ones(blk.ninputs), x)
        np.testing.assert_array_equal(y1, y3)
    # Defaults are exposed as params and packed once.
    assert set(blk.params) == set(blk.definition.param_names)
    np.testing.assert_array_equal(blk.packed_params,
                                  blk.definition.pack(blk.params))
