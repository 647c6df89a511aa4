"""Several pursuers enclosing one moving target (the paper's future work).

:func:`enclosing_loop` wires N pursuers, one shared
:func:`~smtrack_blocks.blocks.formation.enclosing_potential` and the
target with ``ct.interconnect``.  Each pursuer is the paper's dynamic
pursuer (point-mass plant with its own mass and disturbance, filter,
surface ``s_new`` and law (14) with the filtered switching term), driven by
its own gradient ``g_k`` instead of the single-pursuer gradient; or, with
``model='kinematic'``, law (7) itself (the ideal sliding motion, for which
the enclosing potential's guarantees are proved).

:func:`enclosing_figures` reads the figures of the goal from a response:
distances to the target against R, the angle gaps between neighbours
(2-D), and the smallest distance between two pursuers.

Outputs of the loop (k = 0 .. N-1):

=====================  =====================================================
``xp{k}[i]``           pursuer k's position
``xt[i]``              target position
``d{k}``               pursuer k's distance to the target
``distance``           the worst ``|d_k - R|`` (the batch metrics' distance)
``min_pair``           the smallest distance between two pursuers
``grad{k}[i]``         g_k, pursuer k's gradient of J
``J``                  the enclosing potential
``s{k}[i]``            ``s_new`` (dynamic) or ``g_k`` (kinematic) of pursuer k
``u{k}[i]``            force (dynamic) or commanded velocity (kinematic)
``s[j]``, ``u[j]``     every pursuer's s and u again (``j = k n + i``)
=====================  =====================================================
"""

from __future__ import annotations

import warnings

import control as ct
import numpy as np

from .. import blocks
from ..blocks.formation import (enclosing_potential, formation_error,
                                pursuer_labels)
from ..framework.checks import check_dimension, check_positive, check_seed
from ..framework.contract import rename_params

__all__ = ["enclosing_loop", "ring_positions", "random_placements",
           "enclosing_initial_state", "pursuer_count",
           "enclosing_figures", "MODELS"]

MODELS = ("dynamic", "kinematic")

# plant params each pursuer has under its own name, ``mass_0``, ``mass_1``...
PER_PURSUER = ("mass", "disturbance_amplitude", "disturbance_frequency",
               "disturbance_phase")


def _per_pursuer(name: str, value, pursuers: int) -> list:
    """``value`` for each pursuer: one number for all, or one entry (a
    number or a per-axis vector) per pursuer."""
    if np.ndim(value) == 0:
        return [value] * pursuers
    values = list(value)
    if len(values) != pursuers:
        raise ValueError(f"parameter {name!r} = {value!r} must be one number "
                         f"or one entry per pursuer ({pursuers})")
    return values


def _pursuer_blocks(k: int, n: int, model: str, alpha: float, beta: float,
                    mu: float, law_options: dict, mass, disturbance: dict):
    """The blocks of pursuer ``k`` and its wiring to ``enclosing``."""
    grad = f"enclosing.grad{k}"
    if model == "kinematic":
        mover = blocks.kinematic_pursuer(n, 7, alpha, beta,
                                         name=f"pursuer{k}")
        law = blocks.kinematic_law(n, 7, alpha, beta, name=f"law{k}")
        wiring = [[f"pursuer{k}.grad", grad], [f"law{k}.grad", grad]]
        signals = {"xp": f"pursuer{k}.xp", "s": grad, "u": f"law{k}.u"}
        return [mover, law], wiring, signals
    plant = rename_params(
        blocks.point_mass_plant(n, mass=mass, name=f"plant{k}",
                                **disturbance),
        {key: f"{key}_{k}" for key in PER_PURSUER})
    lowpass = blocks.lowpass_filter(n, mu, beta, name=f"filter{k}")
    surface = blocks.sliding_surface(n, alpha, beta, name=f"surface{k}")
    law = blocks.smc_law(n, alpha=alpha, beta=beta, mu=mu,
                         name=f"smc{k}", **law_options)
    vp = f"plant{k}.vp"
    wiring = [[f"filter{k}.grad", grad],
              [f"surface{k}.vp", vp], [f"surface{k}.grad", grad],
              [f"surface{k}.z", f"filter{k}.z"],
              [f"smc{k}.s", f"surface{k}.s"], [f"smc{k}.vp", vp],
              [f"smc{k}.grad", grad], [f"plant{k}.u", f"smc{k}.u"]]
    signals = {"xp": f"plant{k}.xp", "s": f"surface{k}.s", "u": f"smc{k}.u"}
    return [plant, lowpass, surface, law], wiring, signals


def enclosing_loop(pursuers: int = 4, n: int = 2, radius: float = 1.0,
                   repulsion: float | None = None,
                   spread: float | None = None, *,
                   model: str = "dynamic", alpha: float = 0.01,
                   beta: float = 2.0, mu: float = 0.1, masses=None,
                   disturbance_amplitude=1.0, disturbance_frequency=0.2,
                   disturbance_phase=None, target=None,
                   name: str = "enclosing_loop",
                   **law_options) -> ct.InterconnectedSystem:
    """N pursuers surrounding a target on a circle (sphere) of radius R.

    Parameters
    ----------
    pursuers : int
        N >= 2.
    n : int
        Dimension.
    radius, repulsion, spread : float
        R, A and sigma of the enclosing potential (params ``radius``,
        ``repulsion``, ``spread``; see
        :mod:`smtrack_blocks.blocks.formation`; defaults: ``A = R^2``,
        sigma a third of the even ring's neighbour distance).
    model : {'dynamic', 'kinematic'}
        The paper's dynamic pursuer with law (14), or law (7) itself.
    alpha, beta, mu : float
        Controller constants, shared by all pursuers (params of the same
        names); ``mu`` is used by the dynamic model only.
    masses : float or sequence of float, optional
        Each plant's mass (dynamic model; default: N values evenly spread
        over the law's bounds ``[mass_min, mass_max]``, the uncertainty
        the law is built for).  Pursuer k's plant params are renamed ``mass_k``,
        ``disturbance_amplitude_k``, ``disturbance_frequency_k``,
        ``disturbance_phase_k``, so that each can be set on its own.
    disturbance_amplitude, disturbance_frequency : float or sequence
        Each plant's unknown force ``a sin(w t + phi)`` (one value for all
        pursuers, or one per pursuer).
    disturbance_phase : float or sequence, optional
        Default: ``2 pi k / N`` for pursuer k, so no two pursuers feel the
        same force.
    target : BlockSystem, optional
        Target block (default: the paper's target).
    name : str
        System name.
    **law_options
        Options of :func:`~smtrack_blocks.blocks.smc_law` (``u0``,
        ``switch``, ``eta``, ``mass_min``, ``mass_max``, ``fbar``, ``eps``,
        ``gain_rule``, ``gamma_t``); default gamma_t is the target's speed
        bound.

    Returns
    -------
    control.InterconnectedSystem
        No external inputs; the outputs of the module docstring.

    Notes
    -----
    The switching gain (13) of law (14) bounds the change of ``alpha g``
    as for the paper's potential (4), whose Hessian is I.  The enclosing
    potential's Hessian differs (and ``g_k`` moves with the neighbours);
    with the paper's ``alpha = 0.01`` that change is two orders of magnitude
    below the filter's bound ``2 beta / mu`` that dominates u0, so the law
    is used unchanged, and whether ``s_new`` slides is measured.
    """
    n = check_dimension(n)
    if model not in MODELS:
        raise ValueError(f"parameter 'model' = {model!r} must be one of "
                         f"{list(MODELS)}")
    alpha = check_positive("alpha", alpha)
    beta = check_positive("beta", beta)
    mu = check_positive("mu", mu)
    potential = enclosing_potential(pursuers, n, radius, repulsion, spread)
    pursuers = int(pursuers)
    target = blocks.paper_target(n) if target is None else target
    xt = f"{target.name}.xt"
    gamma_t = float(getattr(target, "speed_bound", 0.0))
    law_options.setdefault("gamma_t", gamma_t)
    if model == "kinematic" and set(law_options) - {"gamma_t"}:
        raise TypeError(f"law options {sorted(set(law_options) - {'gamma_t'})}"
                        f" apply to the dynamic model only")
    if beta < law_options["gamma_t"]:
        warnings.warn(f"beta = {beta} < gamma_t = {law_options['gamma_t']}: "
                      f"law (7) needs beta >= gamma_t; the enclosing is not "
                      f"guaranteed", stacklevel=2)
    if masses is None:
        masses = np.linspace(law_options.get("mass_min", 0.5),
                             law_options.get("mass_max", 1.5), pursuers)
    masses = _per_pursuer("masses", masses, pursuers)
    if disturbance_phase is None:
        disturbance_phase = 2.0 * np.pi * np.arange(pursuers) / pursuers
    forces = {key: _per_pursuer(key, value, pursuers) for key, value in (
        ("disturbance_amplitude", disturbance_amplitude),
        ("disturbance_frequency", disturbance_frequency),
        ("disturbance_phase", disturbance_phase))}

    formation = formation_error(pursuers, n, radius)
    syslist = [target, potential, formation]
    connections = [["enclosing.xt", xt], ["formation.xt", xt]]
    outlist, outputs, stacked = [], [], {"s": [], "u": []}
    for k in range(pursuers):
        options = {} if model == "kinematic" else law_options
        parts, wiring, signals = _pursuer_blocks(
            k, n, model, alpha, beta, mu, options, masses[k],
            {key: values[k] for key, values in forces.items()})
        syslist += parts
        connections += wiring + [[f"enclosing.xp{k}", signals["xp"]],
                                 [f"formation.xp{k}", signals["xp"]]]
        for base, signal in (("xp", signals["xp"]),
                             ("grad", f"enclosing.grad{k}"),
                             ("s", signals["s"]), ("u", signals["u"])):
            outlist.append(signal)
            outputs += list(pursuer_labels(base, k, n))
        outlist.append(f"formation.d{k}")
        outputs.append(f"d{k}")
        stacked["s"].append(signals["s"])
        stacked["u"].append(signals["u"])
    # every pursuer's s and u once more, stacked as s[j], u[j] (j = k n + i),
    # with distance = the worst |d_k - R|: the batch metrics read those
    for base in ("s", "u"):
        outlist += stacked[base]
        outputs += [f"{base}[{j}]" for j in range(pursuers * n)]
    outlist += [xt, "enclosing.J", "formation.distance", "formation.min_pair"]
    outputs += [f"xt[{i}]" for i in range(n)] + ["J", "distance", "min_pair"]
    spare = [f"{target.name}.{label}" for label in target.output_labels
             if not label.startswith("xt[")]
    spare += [f"smc{k}.u0" for k in range(pursuers) if model == "dynamic"]
    return ct.interconnect(syslist, connections=connections, inplist=[],
                           outlist=outlist, outputs=outputs,
                           ignore_outputs=spare, name=name)


def random_placements(pursuers: int, centre, r_min: float = 2.0,
                      r_max: float = 4.0, min_separation: float = 0.5,
                      seed=0) -> np.ndarray:
    """Seeded random starts in the annulus ``r_min <= r <= r_max`` around
    ``centre`` (first two axes), no two closer than ``min_separation``.

    Returns
    -------
    ndarray, shape (N, n)

    Raises
    ------
    ValueError
        If 1000 draws in a row cannot place the next pursuer.
    """
    check_seed("seed", seed)
    rng = np.random.default_rng(seed)
    centre = np.asarray(centre, float).reshape(-1)
    if not 0.0 <= r_min <= r_max:
        raise ValueError(f"parameters 'r_min' = {r_min!r}, 'r_max' = "
                         f"{r_max!r} must satisfy 0 <= r_min <= r_max")
    points: list[np.ndarray] = []
    for _ in range(1000 * pursuers):
        if len(points) == pursuers:
            return np.array(points)
        # uniform over the annulus' area
        r = np.sqrt(rng.uniform(r_min ** 2, r_max ** 2))
        angle = rng.uniform(0.0, 2.0 * np.pi)
        point = centre.copy()
        point[:2] += r * np.array([np.cos(angle), np.sin(angle)])
        if all(np.linalg.norm(point - q) >= min_separation for q in points):
            points.append(point)
    raise ValueError(f"cannot place {pursuers} pursuers {min_separation} "
                     f"apart in the annulus {r_min} <= r <= {r_max}")


def ring_positions(pursuers: int, centre, radius: float,
                   phase: float = 0.0) -> np.ndarray:
    """N points evenly spaced on a circle (first two axes), shape (N, n)."""
    centre = np.asarray(centre, float).reshape(-1)
    angles = phase + 2.0 * np.pi * np.arange(pursuers) / pursuers
    points = np.tile(centre, (pursuers, 1))
    points[:, 0] += radius * np.cos(angles)
    points[:, 1] += radius * np.sin(angles)
    return points


def enclosing_initial_state(loop, positions, xt=(1.0, 1.0),
                            velocities=None) -> np.ndarray:
    """Initial state of :func:`enclosing_loop` from the pursuers' positions.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        An enclosing loop.
    positions : array_like, shape (N, n)
        Start of each pursuer.
    xt : array_like, shape (n,)
        Start of the target.
    velocities : array_like, shape (N, n), optional
        Start velocities of the dynamic model's plants (default zero).
    """
    from .loops import initial_state

    positions = np.asarray(positions, float)
    names = [sub.name for sub in loop.syslist]
    prefix = "plant" if "plant0" in names else "pursuer"
    pursuers = pursuer_count(loop.output_labels)
    if positions.ndim != 2 or positions.shape[0] != pursuers:
        raise ValueError(f"parameter 'positions' has shape "
                         f"{positions.shape}; the loop has {pursuers} "
                         f"pursuers: give shape ({pursuers}, n)")
    values = {f"{prefix}{k}__xp": positions[k] for k in range(pursuers)}
    if velocities is not None:
        if prefix != "plant":
            raise ValueError("parameter 'velocities' applies to the dynamic "
                             "model only (a kinematic pursuer has no "
                             "velocity state)")
        velocities = np.asarray(velocities, float).reshape(positions.shape)
        values.update({f"plant{k}__vp": velocities[k]
                       for k in range(pursuers)})
    return initial_state(loop, xt=xt, **values)


def pursuer_count(labels) -> int:
    """N of an enclosing loop, from its output labels (``d0 ... d{N-1}``)."""
    return sum(1 for label in labels if label[:1] == "d"
               and label[1:].isdigit())


def enclosing_figures(response, radius: float, window: float = 20.0) -> dict:
    """The enclosing goal's figures of a response of :func:`enclosing_loop`.

    Parameters
    ----------
    response : control.TimeResponseData
        With the loop's outputs.
    radius : float
        R.
    window : float
        Steady-state window: the last ``window`` seconds.

    Returns
    -------
    dict
        ``radius_error_max`` (max over the window and the pursuers of
        ``|d_k - R|``), ``angle_gap_error_max_deg`` (2-D: max of the gap
        between angular neighbours around the target minus 360/N, degrees;
        NaN in other dimensions), ``min_pair_distance`` (over the whole
        run), ``min_pair_distance_window`` and ``pursuers``.
    """
    labels = list(response.output_labels)
    y = np.asarray(response.outputs)
    t = np.asarray(response.time)
    index = {label: i for i, label in enumerate(labels)}
    pursuers = pursuer_count(labels)
    n = sum(1 for label in labels if label.startswith("xt["))
    if pursuers < 2:
        raise ValueError("response: no enclosing loop outputs (d0, d1, ...)")
    if not 0 < window <= t[-1] - t[0]:
        raise ValueError(f"parameter 'window' = {window!r} must be > 0 and "
                         f"at most the run's length {t[-1] - t[0]:g}")
    tail = t >= t[-1] - window
    xp = np.stack([y[[index[f"xp{k}[{i}]"] for i in range(n)]]
                   for k in range(pursuers)])          # (N, n, T)
    xt = y[[index[f"xt[{i}]"] for i in range(n)]]      # (n, T)
    d = np.stack([y[index[f"d{k}"]] for k in range(pursuers)])
    pair_min = y[index["min_pair"]]
    gap_error = np.nan
    if n == 2:
        rel = xp[:, :, tail] - xt[None, :, tail]
        angles = np.sort(np.arctan2(rel[:, 1], rel[:, 0]), axis=0)
        gaps = np.diff(np.vstack([angles, angles[:1] + 2 * np.pi]), axis=0)
        gap_error = float(np.degrees(np.max(np.abs(
            gaps - 2 * np.pi / pursuers))))
    return {"pursuers": pursuers,
            "radius_error_max": float(np.max(np.abs(d[:, tail] - radius))),
            "angle_gap_error_max_deg": gap_error,
            "min_pair_distance": float(np.min(pair_min)),
            "min_pair_distance_window": float(np.min(pair_min[tail]))}
