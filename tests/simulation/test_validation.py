"""Bad input: errors naming the parameter, its value and the rule, raised
before any simulation step; theory conditions broken on purpose: warnings."""

import re
import warnings

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.framework.contract import BlockSystem, ParameterError


@pytest.fixture(scope="module")
def kin():
    return sb.kinematic_loop()


@pytest.fixture(scope="module")
def dyn():
    return sb.dynamic_loop(gamma_t=2.0)


# ----------------------------------------------------------- alpha <= 0

@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf])
@pytest.mark.parametrize("build", [
    lambda a: sb.kinematic_loop(alpha=a),
    lambda a: sb.dynamic_loop(alpha=a, gamma_t=2.0),
    lambda a: sb.kinematic_pursuer(alpha=a),
    lambda a: sb.kinematic_law(alpha=a),
    lambda a: sb.sliding_surface(alpha=a),
    lambda a: sb.smc_law(alpha=a),
])
def test_alpha_not_positive(build, value):
    with pytest.raises(ValueError, match=r"'alpha' = .*(0|1|nan|inf).*must be finite and > 0"):
        build(value)


def test_alpha_not_positive_through_params(kin):
    with pytest.raises(ParameterError, match=r"'alpha' = .*-1.*> 0"):
        sb.simulate(kin, 0.01, params={"alpha": -1.0})
    with pytest.raises(ParameterError, match=r"'alpha' = .*0.*> 0"):
        ct.input_output_response(sb.kinematic_pursuer(), [0.0, 0.01], 0.0,
                                 params={"alpha": 0.0})


# -------------------------------------------------------------- mu <= 0

@pytest.mark.parametrize("value", [0.0, -0.5])
@pytest.mark.parametrize("build", [
    lambda m: sb.lowpass_filter(mu=m),
    lambda m: sb.dynamic_loop(mu=m, gamma_t=2.0),
    lambda m: sb.smc_law(mu=m),
])
def test_mu_not_positive(build, value):
    with pytest.raises(ValueError, match=r"'mu' = .*(0|-0\.5).*must be finite and > 0"):
        build(value)


def test_mu_not_positive_through_params(dyn):
    with pytest.raises(ParameterError, match=r"'mu' = .*0.*> 0"):
        sb.simulate(dyn, 0.01, params={"mu": 0.0})


# ------------------------------------------------------------- eta <= 0

@pytest.mark.parametrize("value", [0.0, -10.0])
@pytest.mark.parametrize("build,name", [
    (lambda e: sb.dynamic_loop(eta=e, gamma_t=2.0), "eta"),
    (lambda e: sb.switching_block(kind="tanh", eta=e), "eta"),
    (lambda e: sb.smc_law(eta=e), "eta"),
    (lambda e: sb.lowpass_filter(switch="tanh", filter_eta=e), "filter_eta"),
])
def test_eta_not_positive(build, name, value):
    with pytest.raises(ValueError, match=rf"'{name}' = .*(0|-10).*must be finite and > 0"):
        build(value)


def test_phi_not_positive():
    with pytest.raises(ValueError, match=r"'phi' = .*0.*> 0"):
        sb.switching_block(kind="saturation", phi=0.0)


# ------------------------------------------------------------ mass bounds

MASS_RULE = r"mass_min = 2\.0 > mass_max = 1\.0.*must satisfy mass_min <= mass_max"


def test_mass_min_above_mass_max():
    with pytest.raises(ValueError, match=MASS_RULE):
        sb.smc_law(mass_min=2.0, mass_max=1.0)
    with pytest.raises(ValueError, match=MASS_RULE):
        sb.dynamic_loop(mass_min=2.0, mass_max=1.0, gamma_t=2.0)


def test_mass_min_above_mass_max_through_params(dyn):
    with pytest.raises(ValueError, match=r"mass_min = 3\.0 > mass_max = 1\.5"):
        sb.simulate(dyn, 0.01, params={"mass_min": 3.0})
    # Equal bounds (a known mass) are fine.
    sb.smc_law(mass_min=1.0, mass_max=1.0)


@pytest.mark.parametrize("kw,name", [({"mass_min": 0.0}, "mass_min"),
                                     ({"mass_max": -1.0}, "mass_max"),
                                     ({"eps": 0.0}, "eps"),
                                     ({"fbar": -1.0}, "fbar")])
def test_other_law_bounds(kw, name):
    with pytest.raises(ValueError, match=rf"'{name}' = "):
        sb.smc_law(**kw)


def test_plant_mass_and_damping():
    with pytest.raises(ValueError, match=r"'mass' = .*0.*must be finite and > 0"):
        sb.point_mass_plant(2, mass=0.0)
    with pytest.raises(ValueError, match=r"'damping' = .*-1.*>= 0"):
        sb.point_mass_plant(2, damping=-1.0)


# --------------------------------------------------- mismatched dimensions

def test_obstacle_centre_length():
    with pytest.raises(ValueError, match=r"obstacle 0 centre \[1\.0, 2\.0, 3\.0\] "
                                         r"has length 3; dimension n = 2"):
        sb.potential_gradient(2, [([1.0, 2.0, 3.0], 50.0, 2.0)])
    with pytest.raises(ValueError, match=r"obstacle 1 centre .*length 1; dimension n = 2"):
        sb.kinematic_loop(obstacles=[([5, 5], 50, 2), ([5], 50, 2)])
    with pytest.raises(ValueError, match=r"obstacle 0 = 3\.0 must be \(centre, magnitude, spread\)"):
        sb.potential_gradient(2, [3.0])


def test_obstacle_magnitude_and_spread_rules():
    with pytest.raises(ValueError, match=r"'obstacle_magnitudes' = .*-1.*>= 0"):
        sb.potential_gradient(2, [([0, 0], -1.0, 2.0)])
    with pytest.raises(ValueError, match=r"'obstacle_spreads' = .*0.*> 0"):
        sb.potential_gradient(2, [([0, 0], 1.0, 0.0)])


@pytest.mark.parametrize("loop_n,target_n", [(3, 2), (2, 3)])
@pytest.mark.parametrize("builder", [sb.kinematic_loop,
                                     lambda **k: sb.dynamic_loop(gamma_t=2.0, **k)])
def test_target_dimension_against_loop_dimension(builder, loop_n, target_n):
    with pytest.raises(ValueError, match=rf"target 'target' must output exactly "
                                         rf"xt\[0\.\.{loop_n - 1}\].*n = {loop_n}"):
        builder(n=loop_n, target=sb.paper_target(target_n))


def test_vector_parameter_shapes():
    with pytest.raises(ValueError, match=r"'mass' has shape \(3,\); it must be a "
                                         r"scalar or have shape \(2,\)"):
        sb.point_mass_plant(2, mass=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"'target_offset' has shape \(3,\); "
                                         r"dimension n = 2"):
        sb.sinusoidal_target(2, offset=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"'obstacle_centres' has shape"):
        sb.potential_gradient(2, [([0, 0], 1.0, 1.0)]).output(
            0, [], np.zeros(4), params={"obstacle_centres": [[0, 0, 0]]})


def test_plant_signals_dimension():
    user = ct.ss(np.zeros((2, 2)), np.eye(2), np.eye(2), 0,
                 inputs=["f[0]", "f[1]"], outputs=["xp[0]", "xp[1]"],
                 name="user")
    with pytest.raises(ValueError, match=r"plant 'user' lacks signal\(s\) "
                                         r"\['u\[0\]', 'u\[1\]'\] for 'u'"):
        sb.dynamic_loop(plant=user, gamma_t=2.0)


@pytest.mark.parametrize("n", [0, -1, 1.5, "2", True])
def test_dimension_rule(n):
    with pytest.raises(ValueError, match=r"dimension n = .* must be an integer from 1 to 10000"):
        sb.kinematic_pursuer(n)


def test_initial_state_length(kin):
    with pytest.raises(ValueError, match=r"initial_state has length 3; system "
                                         r"'kinematic_loop' has 4 states"):
        sb.simulate(kin, 0.01, initial_state=[0.0, 0.0, 0.0])
    for bad in ([1.0], [1.0, 2.0, 3.0]):
        with pytest.raises(ValueError, match=rf"initial value 'xt' = .* has length "
                                             rf"{len(bad)}; state target\.xt has 2"):
            sb.initial_state(kin, xt=bad)
    with pytest.raises(ValueError, match=r"no state named \['xq'\]"):
        sb.initial_state(kin, xq=[0.0, 0.0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_initial_state_not_finite(kin, dyn, bad):
    with pytest.raises(ValueError, match=r"initial_state = .*(nan|inf).* must be "
                                         r"finite \(no NaN or inf\)"):
        sb.simulate(kin, 0.01, initial_state=[0.0, bad, 0.0, 0.0])
    x0 = np.zeros(dyn.nstates)
    x0[-1] = bad
    with pytest.raises(ValueError, match=r"must be finite"):
        sb.simulate(dyn, 0.01, initial_state=x0)
    with pytest.raises(ValueError, match=r"initial state .*(nan|inf).* must be finite"):
        sb.initial_state(kin, xt=[bad, 0.0])


# ----------------------------------------------------------------- params

def test_unknown_params_key(kin):
    with pytest.raises(ValueError, match=r"no block of 'kinematic_loop' has "
                                         r"parameter\(s\) \['alpah'\]; known are "
                                         r"\['alpha'"):
        sb.simulate(kin, 0.01, params={"alpah": 1.0})
    with pytest.raises(TypeError, match=r"unknown parameter\(s\) \['alpah'\]"):
        BlockSystem(sb.lowpass_filter().definition, params={"alpah": 1.0})


def test_bad_params_fail_before_the_first_step():
    calls = []

    def velocity(t):
        calls.append(t)
        return np.zeros(2)

    loop = sb.dynamic_loop(target=sb.function_target(velocity, 2, 1.0),
                           gamma_t=2.0)
    before = len(calls)
    with pytest.raises(ValueError, match="'mass'"):
        sb.simulate(loop, 1.0, params={"mass": -1.0})
    with pytest.raises(ValueError, match="initial_state"):
        sb.simulate(loop, 1.0, initial_state=np.full(loop.nstates, np.nan))
    assert len(calls) == before


# -------------------------------------------------------------- time grid

def test_timepts_off_the_step_grid(kin):
    with pytest.raises(ValueError, match=r"'timepts' has 0\.0015 off the step grid.*"
                                         r"dt = 0\.001 for fixed-step method 'rk4'"):
        sb.simulate(kin, [0.0, 0.0015, 0.003], method="rk4")
    with pytest.raises(ValueError, match=r"'timepts' has 0\.005 off.*dt = 0\.01"):
        sb.simulate(kin, [0.0, 0.005, 0.01], dt=0.01, method="rk4")
    # On the grid (not starting at 0, coarser than dt) is accepted.
    r = sb.simulate(kin, [0.0, 0.002, 0.004], dt=1e-3)
    np.testing.assert_allclose(r.time, [0.0, 0.002, 0.004])


def test_horizon_and_step(kin):
    with pytest.raises(ValueError, match=r"'horizon' = 0\.0015 must be a whole "
                                         r"number of steps dt = 0\.001"):
        sb.simulate(kin, 0.0015, method="rk4")
    with pytest.raises(ValueError, match=r"'timepts' = -1\.0 must be finite and > 0"):
        sb.simulate(kin, -1.0)
    for dt in (0.0, -1e-3, np.nan):
        with pytest.raises(ValueError, match=r"'dt' = .* must be finite and > 0"):
            sb.simulate(kin, 0.01, dt=dt)
    with pytest.raises(ValueError, match=r"'timepts' must be increasing"):
        sb.simulate(kin, [0.0, 0.002, 0.001])
    with pytest.raises(ValueError, match=r"'timepts' is required"):
        sb.simulate(kin)


def test_engine_method_and_system(kin):
    with pytest.raises(ValueError, match=r"'engine' = 'numba' must be one of"):
        sb.simulate(kin, 0.01, engine="numba")
    with pytest.raises(TypeError, match=r"'method' = 4 must be a string"):
        sb.simulate(kin, 0.01, method=4)
    with pytest.raises(TypeError, match=r"'system' = 'fig1' must be a python-control"):
        sb.simulate("fig1", 0.01)


def test_transfer_function_simulated_as_its_realization():
    lag = ct.tf([1.0], [0.5, 1.0], inputs="u", outputs="y", name="lag")
    T = np.linspace(0.0, 1.0, 11)
    resp = sb.simulate(lag, T, inputs=np.ones_like(T))
    assert resp.sysname == "lag"
    # Unit step through 1 / (0.5 s + 1): 1 - exp(-2 t), RK4 at 1 ms.
    np.testing.assert_allclose(resp.outputs, 1.0 - np.exp(-2.0 * T),
                               atol=1e-9)


# ------------------------------------------------- beta < gamma_t warnings

BETA_RULE = r"beta = 1\.0 < gamma_t = (1\.9|2\.0).*beta >= gamma_t"


def test_beta_below_gamma_t_warns():
    with pytest.warns(UserWarning, match=BETA_RULE + r".*law \(7\)"):
        sb.kinematic_loop(beta=1.0)
    with pytest.warns(UserWarning, match=BETA_RULE):
        sb.dynamic_loop(beta=1.0, gamma_t=2.0)
    with pytest.warns(UserWarning, match=BETA_RULE):
        sb.smc_law(beta=1.0, gamma_t=2.0)
    # gamma_t defaults to the target's own bound.
    with pytest.warns(UserWarning, match=r"gamma_t = 1\.90"):
        sb.dynamic_loop(beta=1.0)


def test_beta_below_gamma_t_through_params_warns(dyn):
    with pytest.warns(UserWarning, match=BETA_RULE):
        sb.simulate(dyn, 0.002, initial_state=sb.initial_state(dyn, xt=[1, 1]),
                    params={"beta": 1.0})


def test_no_warning_when_beta_meets_gamma_t():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        warnings.filterwarnings("ignore", "Unused output")
        sb.kinematic_loop(beta=2.0)
        sb.dynamic_loop(beta=2.0, gamma_t=2.0)
        sb.smc_law(beta=2.0, gamma_t=2.0)


def test_law_8_needs_beta_strictly_above_gamma_t():
    # (8): "beta is chosen as beta > gamma_t"; (7) allows equality.
    target = sb.constant_velocity_target([2.0, 0.0])          # gamma_t = 2
    with pytest.warns(UserWarning, match=r"beta = 2\.0 <= gamma_t = 2\.0.*"
                                         r"beta > gamma_t of law \(8\)"):
        sb.kinematic_loop(law=8, beta=2.0, target=target)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        warnings.filterwarnings("ignore", "Unused output")
        sb.kinematic_loop(law=7, beta=2.0, target=target)
        sb.kinematic_loop(law=8, beta=2.01, target=target)


def test_simulate_warns_when_blocks_give_one_name_different_defaults():
    a = sb.switching_block(1, kind="sign", gain=2.0, name="a")
    b = sb.switching_block(1, kind="sign", gain=5.0, input="w", output="y",
                           name="b")
    chain = ct.interconnect([a, b], inplist=["a.v"], outlist=["b.y"])
    with pytest.warns(UserWarning, match=r"parameter 'gain' has default 2.0 "
                      r"in block 'a' and 5.0 in block 'b'"):
        sb.simulate(chain, np.array([0.0, 0.001]), inputs=1.0)


def test_simulate_does_not_warn_for_consistent_shared_names():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb.simulate(sb.scenarios.get("fig3").build(), 0.002,
                    initial_state=sb.scenarios.get("fig3").initial_state())


# ------------------------------------- traps a python-control user falls in

def test_python_control_argument_order_is_the_order(kin):
    T = np.linspace(0.0, 0.01, 11)
    x0 = sb.initial_state(kin, xt=[1.0, 1.0])
    by_position = sb.simulate(kin, T, 0.0, x0, {"alpha": 0.5},
                              error_estimate=False)
    by_alias = sb.simulate(kin, T=T, U=0.0, X0=x0, params={"alpha": 0.5},
                           error_estimate=False)
    by_name = sb.simulate(kin, T, initial_state=x0, params={"alpha": 0.5},
                          error_estimate=False)
    assert np.array_equal(by_position.outputs, by_alias.outputs)
    assert np.array_equal(by_position.outputs, by_name.outputs)


def test_a_unit_input_is_an_input_as_python_control_means_it():
    lag = ct.ss([[-1.0]], [[1.0]], [[1.0]], 0.0, name="lag")
    response = sb.simulate(lag, 5.0, 1.0)          # U = 1, as in python-control
    assert np.allclose(response.outputs, 1.0 - np.exp(-response.time),
                       atol=1e-9)


def test_the_old_order_is_refused_with_what_to_write(kin):
    # simulate(loop, T, x0): before python-control's order the third
    # argument was the initial state
    x0 = sb.initial_state(kin, xt=[1.0, 1.0])
    with pytest.raises(TypeError, match=r"'kinematic_loop' has no inputs.*"
                       r"python-control's inputs \(simulate\(sys, timepts, "
                       r"inputs, initial_state, params\)\); give an initial "
                       r"state as initial_state=\.\.\. \(or X0=\.\.\.\)"):
        sb.simulate(kin, 0.01, x0)


def test_a_state_sized_vector_for_a_system_with_inputs_is_refused():
    plant = sb.point_mass_plant(2)          # 2 inputs, 4 states
    with pytest.raises(TypeError, match=r"'plant' has 2 input\(s\)"):
        sb.simulate(plant, 0.01, [0.0, 0.0, 1.0, 1.0])


def test_a_name_and_its_alias_together_are_refused(kin):
    with pytest.raises(TypeError, match="'initial_state' and its "
                                        "python-control alias 'X0'"):
        sb.simulate(kin, 0.01, initial_state=np.zeros(4), X0=np.zeros(4))


def test_params_in_the_fifth_place_must_be_a_dict(kin):
    with pytest.raises(TypeError, match=r"'params' = \[1\] must be a dict"):
        sb.simulate(kin, 0.01, 0.0, None, [1])


@pytest.mark.parametrize("call, match", [
    (lambda s: sb.simulate(s, "1.0"),
     r"'timepts' = '1.0' must be a number, not str"),
    (lambda s: sb.simulate(s, ["0", "1"]),
     r"'timepts' = \['0', '1'\] must be a number or array of numbers"),
    (lambda s: sb.simulate(s, 0.01, initial_state="abc"),
     r"initial_state = 'abc' must be a number or array of numbers"),
    (lambda s: sb.simulate(s, 0.01, initial_state={"x": 1}),
     r"initial_state = \{'x': 1\} must be a number"),
    (lambda s: sb.simulate(s, 0.01, params={"alpha": "0.1"}),
     r"params\['alpha'\] = '0.1' must be a number"),
    (lambda s: sb.simulate(s, 0.01, params="alpha=0.1"),
     r"'params' = 'alpha=0.1' must be a dict"),
])
def test_wrongly_typed_arguments_name_the_parameter(kin, call, match):
    with pytest.raises(TypeError, match=match):
        call(kin)


@pytest.mark.parametrize("build, match", [
    (lambda: sb.dynamic_loop(mu="0.1"), r"'mu' = '0.1' must be a number, not str"),
    (lambda: sb.dynamic_loop(eta=True), r"'eta' = True must be a number, not bool"),
    (lambda: sb.kinematic_loop(alpha="1"), r"'alpha' = '1' must be a number"),
    (lambda: sb.sliding_surface(beta="2"), r"'beta' = '2' must be a number"),
])
def test_strings_are_not_numbers(build, match):
    with pytest.raises(TypeError, match=match):
        build()


def test_a_response_larger_than_the_memory_is_refused_before_allocating(kin):
    # 1e8 s at 1 ms: the time grid alone is 745 GiB
    with pytest.raises(MemoryError, match=r"timepts = 100000000.0 s at dt = "
                       r"0.001 needs 745 GiB but this machine has .* GiB "
                       r"available"):
        sb.simulate(kin, 1e8, engine="compiled")


def test_the_memory_check_reads_the_available_memory(kin, monkeypatch):
    from smtrack_blocks.framework import checks

    monkeypatch.setattr(checks, "available_memory", lambda: 2**20)  # 1 MiB
    with pytest.raises(MemoryError, match=r"the response \(10001 times x "
                       r"\d+ signals, and its companion\) needs"):
        sb.simulate(kin, 10.0)
    sb.simulate(kin, 0.01)                    # small enough


@pytest.mark.parametrize("kwargs, match", [
    (dict(mass_min=1.5, mass_max=0.5), r"'mass_min' = 1.5 > 'mass_max' = 0.5"),
    (dict(mass_min=0.0), r"'mass_min' = 0.0 must be finite and > 0"),
    (dict(eps=-1.0), r"'eps' = -1.0 must be finite and > 0"),
    (dict(fbar=np.nan), r"'fbar' = nan must be finite and >= 0"),
    (dict(jbar="1"), r"'jbar' = '1' must be a number"),
    (dict(rule=7), r"'rule' = 7 must be CONSERVATIVE"),
])
def test_switching_gain_checks_its_bounds(kwargs, match):
    args = dict(mass_min=0.5, mass_max=1.5, fbar=1.0, jbar=1.0,
                jbar_s_value=8.0, eps=1.0)
    assert sb.gains.switching_gain(**args) == pytest.approx(1.5 * (2 + 10))
    with pytest.raises((ValueError, TypeError), match=match):
        sb.gains.switching_gain(**{**args, **kwargs})


def test_adaptive_tolerances_are_checked_on_every_engine(kin):
    with pytest.raises(ValueError, match=r"'rtol' = -1 must be a finite "
                       r"number > 0"):
        sb.simulate(kin, 0.01, method="RK45", rtol=-1)


# ------------------------------------------ figures that would lie

def test_a_window_as_long_as_the_run_is_an_error(kin):
    response = sb.simulate(kin, 5.0, error_estimate=False)
    with pytest.raises(ValueError, match=r"'window' = 5 must be shorter "
                       r"than the run's length t\[-1\] - t\[0\] = 5"):
        sb.metrics.summary(response, window=5.0)
    with pytest.raises(ValueError, match=r"'window' = 20 must be shorter"):
        sb.metrics.summary(response)          # the default 20 s window
    assert np.isfinite(sb.metrics.summary(response, window=2.0)[
        "steady_state_mean_distance"])


def _blowing_up():
    # x' = x^2 from x(0) = 1: x = 1 / (1 - t), infinite at t = 1
    return ct.nlsys(lambda t, x, u, p: x ** 2, lambda t, x, u, p: x,
                    states=["x"], outputs=["x"], inputs=0, name="blowup")


def test_simulate_warns_when_the_states_go_non_finite():
    with pytest.warns(RuntimeWarning, match=r"not finite from t = 1\.\d+: "
                      r"'x' is the first NaN or infinite signal"), \
            np.errstate(over="ignore", invalid="ignore"):
        response = sb.simulate(_blowing_up(), 2.0, initial_state=1.0, error_estimate=False)
    assert not np.all(np.isfinite(response.states))


def test_non_finite_runs_give_nan_figures_and_say_when(kin):
    response = sb.simulate(kin, 5.0, error_estimate=False)
    outputs = np.array(response.outputs)
    k = int(np.searchsorted(response.time, 3.0))
    outputs[:, k:] = np.nan
    broken = ct.TimeResponseData(response.time, outputs, response.states,
                                 output_labels=response.output_labels,
                                 state_labels=response.state_labels,
                                 issiso=False)
    with pytest.warns(RuntimeWarning, match=r"not finite from t = 3 .*every "
                      r"figure is NaN"):
        figures = sb.metrics.summary(broken, window=2.0)
    assert all(np.isnan(v) for v in figures.values())   # not capture 0.0
    assert figures.note["capture_time"].startswith("the run is not finite")
    assert np.isnan(sb.metrics.capture_time([0.0, 1.0], [np.nan, np.nan],
                                            0.1))


def test_crosscheck_names_the_horizon_not_the_window():
    pytest.importorskip("fmpy")
    from smtrack_blocks.fmu.crosscheck import crosscheck

    with pytest.raises(ValueError, match=r"'horizon' = -1 must be finite"):
        crosscheck(horizon=-1)
    with pytest.raises(ValueError, match=r"'window' = 10 must be shorter "
                       r"than horizon = 10"):
        crosscheck(horizon=10.0, window=10.0)


@pytest.mark.parametrize("value", [True, 0, 2.0, "3"])
def test_check_integer_names_the_parameter_the_value_and_the_rule(value):
    from smtrack_blocks.framework.checks import check_integer

    with pytest.raises(ValueError, match=rf"^parameter 'jobs' = "
                                         rf"{re.escape(repr(value))} must be "
                                         rf"an integer >= 1$"):
        check_integer("jobs", value)
    with pytest.raises(ValueError, match=r"^sampled_block: substeps = 0 "
                                         r"must be an integer >= 1$"):
        check_integer("substeps", 0, owner="sampled_block")
    assert check_integer("jobs", np.int64(3)) == 3
