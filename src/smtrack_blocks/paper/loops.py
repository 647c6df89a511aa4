"""Closed loops of the paper, built with ``ct.interconnect``.

Both builders return an :class:`control.InterconnectedSystem` with no
external inputs and readable outputs:

=============  ===========================================================
``xp[i]``      pursuer position
``xt[i]``      target position
``distance``   ``||x_p - x_t||``
``grad[i]``    gradient of J with respect to x_p
``J``          potential
``s[i]``       sliding variable: ``s_new`` (dynamic loop) or ``grad J``, the
               sliding manifold of law (7)/(8) (kinematic loop)
``u[i]``       control: force (dynamic) or commanded velocity (kinematic)
``z[i]``       filter state (dynamic loop only)
``vp[i]``      pursuer velocity, ``s_ideal[i]`` the ideal s of (10), ``u0``
               the switching gain (dynamic loop only)
=============  ===========================================================
"""

from __future__ import annotations

import math
import warnings
from typing import Mapping

import control as ct
import numpy as np

from .. import blocks
from ..framework.checks import check_dimension, check_positive, number_array
from ..framework.contract import rename_params, vector_labels

__all__ = ["kinematic_loop", "dynamic_loop", "initial_state"]


def _labels(n: int, *bases: str) -> list[str]:
    out: list[str] = []
    for base in bases:
        out += [base] if base in ("distance", "J", "u0") else list(
            vector_labels(base, n))
    return out


def _warn_speed(beta: float, gamma_t: float, law: str,
                strict: bool = False) -> None:
    # Law (7) asks beta >= gamma_t; law (8) asks beta > gamma_t.
    if beta < gamma_t or (strict and beta == gamma_t):
        op, neg = (">", "<=") if strict else (">=", "<")
        warnings.warn(
            f"beta = {beta} {neg} gamma_t = {gamma_t}: the condition beta "
            f"{op} gamma_t of {law} is broken; tracking is not guaranteed",
            stacklevel=3)


def kinematic_loop(n: int = 2, law: int = 7, alpha: float = 0.01,
                   beta: float = 2.0, target=None, obstacles=(),
                   name: str = "kinematic_loop") -> ct.InterconnectedSystem:
    """Target, potential gradient and kinematic pursuer (law (7) or (8)).

    Parameters
    ----------
    n : int
        Dimension.
    law : {7, 8}
        Kinematic law.
    alpha, beta : float
        Params ``alpha`` and ``beta``.
    target : control.InputOutputSystem, optional
        A target block with outputs ``xt[i]`` and ``vt[i]`` (default: the
        paper's target).  Its inputs, if it has any, are the loop's.
    obstacles : sequence of (centre, magnitude, spread)
        Gaussian obstacles in J.
    name : str
        System name.

    Warns
    -----
    UserWarning
        If ``beta`` is below the target's speed bound (7) (or (8)).
    """
    n = check_dimension(n)
    alpha = check_positive("alpha", alpha)
    beta = check_positive("beta", beta)
    target = blocks.paper_target(n) if target is None else target
    _check_target(target, n)
    xt = f"{target.name}.xt"
    _warn_speed(beta, getattr(target, "speed_bound", 0.0), f"law ({law})",
                strict=(law == 8))
    potential = blocks.potential_gradient(n, obstacles)
    pursuer = blocks.kinematic_pursuer(n, law, alpha, beta)
    command = blocks.kinematic_law(n, law, alpha, beta)
    dist = blocks.distance(n)
    return ct.interconnect(
        [target, potential, pursuer, command, dist],
        connections=[
            ["potential.xp", "pursuer.xp"], ["potential.xt", xt],
            ["pursuer.grad", "potential.grad"], ["law.grad", "potential.grad"],
            ["distance.xp", "pursuer.xp"], ["distance.xt", xt],
        ],
        inplist=_target_inputs(target), inputs=list(target.input_labels),
        outlist=["pursuer.xp", xt, "distance.distance",
                 "potential.grad", "potential.J", "potential.grad", "law.u"],
        outputs=_labels(n, "xp", "xt", "distance", "grad", "J", "s", "u"),
        ignore_outputs=_spare_outputs(target), name=name)


def dynamic_loop(n: int = 2, alpha: float = 0.01, beta: float = 2.0,
                 mu: float = 0.5, eta: float = 10.0, switch: str = "tanh",
                 filter_switch: str = "sign", u0="13",
                 gain_rule: str = "conservative", mass_min: float = 0.5,
                 mass_max: float = 1.5, fbar: float = 1.0, eps: float = 1.0,
                 gamma_t: float | None = None, target=None, plant=None,
                 plant_signals: Mapping[str, str] | None = None,
                 obstacles=(), u_max: float | None = None,
                 v_max: float | None = None, law: str = "smc",
                 k1: float | None = None, k2: float | None = None,
                 lipschitz: float = 1.0, name: str = "dynamic_loop",
                 **plant_params) -> ct.InterconnectedSystem:
    """Plant, filter, sliding surface and sliding-mode law (14) (or the
    super-twisting law).

    Parameters
    ----------
    n : int
        Dimension.
    alpha, beta, mu, eta : float
        Controller constants (params of the same names).
    switch : {'tanh', 'sign', 'saturation'}
        Switching of ``s_new`` in the law (the paper's figures use tanh).
    filter_switch : {'sign', 'tanh', 'saturation'}
        Switching of grad J at the filter input (the paper: sign).
    u0 : float or {'12', '13'}
        Fixed gain or the J-bar bound used on line (the paper: (13)).
    gain_rule : {'conservative', 'paper'}
        See :func:`smtrack_blocks.blocks.gains.switching_gain`.
    mass_min, mass_max, fbar, eps : float
        Bounds the controller knows.
    gamma_t : float, optional
        Target speed bound used by the law (default: the target's own).
    target : control.InputOutputSystem, optional
        Target block with outputs ``xt[i]`` and ``vt[i]`` (default: the
        paper's target).  Its inputs, if it has any, are the loop's (a
        setpoint target makes the loop a step-response subject).
    plant : control.InputOutputSystem, optional
        Replaces the point-mass plant: any system with an n-vector input and
        position and velocity outputs (an FMU block, a ``StateSpace``).
    plant_signals : dict, optional
        Base names of that plant's signals: ``{'u': ..., 'xp': ..., 'vp':
        ...}`` (default ``u``, ``xp``, ``vp``).
    obstacles : sequence of (centre, magnitude, spread)
        Gaussian obstacles in J.
    u_max : float, optional
        Actuator saturation ``|u_i| <= u_max`` between the law and the plant
        (:func:`~smtrack_blocks.actuator_saturation`, param ``u_max``).
    v_max : float, optional
        Speed limit ``||vp|| <= v_max`` between the law and the plant
        (:func:`~smtrack_blocks.speed_limit`, params ``v_max`` and
        ``brake_force``, the bound of ``||f_p^u||`` it brakes with:
        ``sqrt(n) fbar``, fbar bounding each axis of the unknown force, as
        the paper's sin(0.2 t) on every axis does).  With both, the
        speed limit comes first; its braking force needs ``u_max >=
        brake_force``.  The loop's ``u[i]`` is then the force the plant
        receives.
    law : {'smc', 'super_twisting'}
        The paper's law (14) (:func:`~smtrack_blocks.smc_law`), or the
        super-twisting law on the same ``s_new``
        (:func:`~smtrack_blocks.super_twisting`, system ``sta``): then
        ``switch``, ``eta``, ``u0``, ``gain_rule``, ``fbar`` and ``eps``
        are not used (``fbar`` still brakes the speed limit), and the
        output ``u0`` is replaced by the integral term ``w[i]``.
    k1, k2 : float, optional
        Fixed super-twisting gains (params ``k1``, ``k2``), both or
        neither; neither: computed on line from ``lipschitz`` and
        ``mass_max`` (see :func:`~smtrack_blocks.super_twisting`).
    lipschitz : float
        Bound L of the rate of the perturbation of ``s_new'`` (param
        ``lipschitz``) for those gains.
    name : str
        System name.
    **plant_params
        ``mass``, ``damping``, ``disturbance_amplitude``,
        ``disturbance_frequency``, ``disturbance_phase`` of the default plant.
    """
    n = check_dimension(n)
    alpha = check_positive("alpha", alpha)
    beta = check_positive("beta", beta)
    mu = check_positive("mu", mu)
    eta = check_positive("eta", eta)
    target = blocks.paper_target(n) if target is None else target
    _check_target(target, n)
    xt = f"{target.name}.xt"
    if gamma_t is None:
        gamma_t = float(getattr(target, "speed_bound", 0.0))
    _warn_speed(beta, gamma_t, "law (7), which the surface enforces")
    if plant is None:
        plant = blocks.point_mass_plant(n, **plant_params)
    elif plant_params:
        raise TypeError(f"plant parameters {sorted(plant_params)} given with "
                        f"a user plant; set them on that plant instead")
    sig = {"u": "u", "xp": "xp", "vp": "vp"}
    unknown = set(plant_signals or {}) - set(sig)
    if unknown:
        raise ValueError(f"plant_signals: unknown key(s) {sorted(unknown)}; "
                         f"allowed are 'u', 'xp', 'vp'")
    sig.update(plant_signals or {})
    pname = plant.name
    _check_plant(plant, sig, n)

    potential = blocks.potential_gradient(n, obstacles)
    lowpass = blocks.lowpass_filter(n, mu, beta, switch=filter_switch)
    surface = blocks.sliding_surface(n, alpha, beta)
    ideal = blocks.sliding_surface(n, alpha, beta, ideal=True, name="ideal")
    xp, vp = f"{pname}.{sig['xp']}", f"{pname}.{sig['vp']}"
    if law == "smc":
        if k1 is not None or k2 is not None:
            raise ValueError(f"parameters 'k1' = {k1!r}, 'k2' = {k2!r} are "
                             f"super-twisting gains; they need "
                             f"law='super_twisting' (law = {law!r})")
        control = blocks.smc_law(
            n, u0=u0, switch=switch, eta=eta, gain_rule=gain_rule,
            mass_min=mass_min, mass_max=mass_max, fbar=fbar, eps=eps,
            alpha=alpha, beta=beta, gamma_t=gamma_t, mu=mu)
        law_wiring, law_out = [["smc.vp", vp],
                               ["smc.grad", "potential.grad"]], ["smc.u0"]
    elif law == "super_twisting":
        control = blocks.super_twisting(n, k1=k1, k2=k2, lipschitz=lipschitz,
                                        mass_max=mass_max)
        law_wiring, law_out = [], ["sta.w"]
    else:
        raise ValueError(f"parameter 'law' = {law!r} must be 'smc' or "
                         f"'super_twisting'")
    dist = blocks.distance(n)
    # the law's force, through the constraints, to the plant
    constraints, wiring, force = [], [], f"{control.name}.u"
    if v_max is not None and u_max is not None and \
            u_max < math.sqrt(n) * fbar:
        raise ValueError(
            f"parameter 'u_max' = {u_max!r} is below the speed limit's "
            f"braking force sqrt(n) fbar = {math.sqrt(n) * fbar:g}: the "
            f"saturation would cut the force that holds the speed at "
            f"v_max; give u_max >= {math.sqrt(n) * fbar:g} or a smaller fbar")
    if v_max is not None:
        # the block brakes with a bound of ||f_p^u||; fbar bounds each axis
        # (the paper's sin(0.2 t) on every axis has norm up to sqrt(n))
        limit = blocks.speed_limit(n, v_max, math.sqrt(n) * fbar)
        constraints.append(rename_params(limit, {"fbar": "brake_force"}))
        wiring += [["speed_limit.u", force], ["speed_limit.vp", vp]]
        force = "speed_limit.u_lim"
    if u_max is not None:
        constraints.append(blocks.actuator_saturation(n, u_max))
        wiring.append(["saturation.u", force])
        force = "saturation.u_sat"
    return ct.interconnect(
        [target, plant, potential, lowpass, surface, ideal, control, dist,
         *constraints],
        connections=[
            ["potential.xp", xp], ["potential.xt", xt],
            ["filter.grad", "potential.grad"],
            ["surface.vp", vp], ["surface.grad", "potential.grad"],
            ["surface.z", "filter.z"],
            ["ideal.vp", vp], ["ideal.grad", "potential.grad"],
            [f"{control.name}.s", "surface.s"], *law_wiring,
            *wiring,
            [f"{pname}.{sig['u']}", force],
            ["distance.xp", xp], ["distance.xt", xt],
        ],
        inplist=_target_inputs(target), inputs=list(target.input_labels),
        outlist=[xp, xt, "distance.distance", "potential.grad",
                 "potential.J", "surface.s", force, "filter.z", vp,
                 "ideal.s", *law_out],
        outputs=_labels(n, "xp", "xt", "distance", "grad", "J", "s", "u", "z",
                        "vp", "s_ideal", "u0" if law == "smc" else "w"),
        ignore_outputs=_spare_outputs(target), name=name)


def _target_inputs(target) -> list[str]:
    """The target's inputs, which become the loop's: a target that follows
    a setpoint (``xt = r``) makes the loop a step-response subject."""
    return [f"{target.name}.{label}" for label in target.input_labels]


def _spare_outputs(target) -> list[str]:
    """Target outputs the loop does not use (its velocity), named so that
    python-control does not warn about them."""
    return [f"{target.name}.{label}" for label in target.output_labels
            if not label.startswith("xt[")]


def _check_target(target, n: int) -> None:
    labels = list(getattr(target, "output_labels", []))
    # Exactly n position outputs: a longer target (xt[0..m-1], m > n) would
    # otherwise pass and fail later inside ct.interconnect with no names.
    n_xt = sum(1 for label in labels if label.startswith("xt["))
    if labels[:n] != list(vector_labels("xt", n)) or n_xt != n:
        raise ValueError(
            f"target {getattr(target, 'name', target)!r} must output "
            f"exactly xt[0..{n - 1}], first (dimension n = {n}); it outputs "
            f"{labels}")


def _check_plant(plant, sig: Mapping[str, str], n: int) -> None:
    for key, where in (("u", plant.input_labels), ("xp", plant.output_labels),
                       ("vp", plant.output_labels)):
        wanted = vector_labels(sig[key], n)
        missing = [w for w in wanted if w not in where]
        if missing:
            raise ValueError(
                f"plant {plant.name!r} lacks signal(s) {missing} for "
                f"{key!r} (dimension n = {n}); it has {list(where)}")


def initial_state(sys, **values) -> np.ndarray:
    """Initial state vector of ``sys`` from values by state name.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A block or an interconnection of blocks.
    **values
        Keys are state base names (``xt=[1, 1]``, ``xp=[0, 0]``) or
        ``<system>__<base>`` to pick one subsystem (``plant__vp=[0, 0]``).
        States not named start at zero.

    Returns
    -------
    ndarray
    """
    labels = list(sys.state_labels)
    x0 = np.zeros(len(labels))
    used = set()
    subsystems = getattr(sys, "syslist", [sys])
    offset = 0
    for sub in subsystems:
        for i, label in enumerate(sub.state_labels):
            base = label.split("[")[0]
            index = int(label[label.index("[") + 1:-1]) if "[" in label else 0
            for key in (f"{sub.name}__{base}", base):
                if key in values:
                    vec = np.atleast_1d(number_array(
                        f"parameter {key!r}", values[key]))
                    size = sum(1 for lab in sub.state_labels
                               if lab.split("[")[0] == base)
                    if vec.size != size:
                        raise ValueError(
                            f"initial value {key!r} = {vec.tolist()} has "
                            f"length {vec.size}; state {sub.name}.{base} has "
                            f"{size} component(s)")
                    x0[offset + i] = vec[index]
                    used.add(key)
                    break
        offset += sub.nstates
    unused = set(values) - used
    if unused:
        raise ValueError(f"initial_state: no state named {sorted(unused)}; "
                         f"states are {labels}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"initial state {x0.tolist()} must be finite "
                         f"(no NaN or inf)")
    return x0
