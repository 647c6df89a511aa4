"""Super-twisting law (second-order sliding mode), per axis:
``u = -k1 |s|^(1/2) sign(s) + w``, ``w' = -k2 sign(s)``.

Why a second-order law beside the paper's (14): the relay of (14) acts on
``u`` itself, so ``u`` chatters (or, smoothed by tanh or a saturation,
gives up exact sliding).  Here the relay acts on ``w'``: ``u`` is
continuous, and ``s`` and ``s'`` still reach zero in finite time when the
perturbation of ``s'`` has a bounded derivative.

Gains
-----
For a plant ``s' = b u + rho(t)`` with ``b = 1/M`` constant,
``1/M^ <= b`` (``M^`` = ``mass_max``) and ``|rho'| <= L``, the substitution
``x2 = b w + rho`` gives the standard perturbed super-twisting system
``s' = -b k1 |s|^(1/2) sign s + x2``, ``x2' = -b k2 sign s + rho'``.
The sufficient condition used is Moreno & Osorio's (2012, "Strict
Lyapunov functions for the super-twisting algorithm", IEEE TAC 57(4)),
with no state-dependent perturbation (their delta_1 = 0, delta_2 = L):
``b k1 > 0`` and ``b k2 > 3 L + 2 L^2 / (b k1)^2``.  Its worst case is the
smallest b, so it holds for every mass in the bounds when

    ``k2 > M^ (3 L + 2 L^2 M^2 / k1^2)``   (:func:`sta_condition`).

It is a *sufficient* condition (smaller gains may work).  Given no fixed
``k1``, ``k2``, the block computes its gains on line from params
``lipschitz`` (L), ``mass_max``, ``k1_scale`` (c1) and ``k2_margin`` (m):
``k1 = c1 M^ sqrt(L)`` (c1 = 1.5 by default, the factor of Levant's
differentiator gains) and
``k2 = m M^ L (3 + 2 / c1^2)``, which meets the condition for any m > 1.
In the paper's dynamic loop the filter's relay ``sign(grad J)`` enters
``s'`` through ``z'``, so ``rho`` jumps and has no Lipschitz bound there:
the condition is then a heuristic for the smooth part of ``rho`` only.

Reaching time (unperturbed, ``s' = u``)
---------------------------------------
With ``zeta = (|s|^(1/2) sign s, w)``, away from ``s = 0``
``zeta' = A zeta / |zeta_1|``, ``A = [[-k1/2, 1/2], [-k2, 0]]``.  With
``P = [[4 k2 + k1^2, -k1], [-k1, 2]]`` (positive definite for k1, k2 > 0),
``A^T P + P A = -Q``, ``Q = k1 [[k1^2 + 2 k2, -k1], [-k1, 1]]``
(positive definite), so for ``V = zeta^T P zeta``
``V' = -zeta^T Q zeta / |zeta_1| <= -lmin(Q) |zeta| <= -gamma V^(1/2)``
with ``gamma = lmin(Q) / lmax(P)^(1/2)`` (``|zeta_1| <= |zeta|`` and
``|zeta| >= (V / lmax(P))^(1/2)``).  Hence ``V(t)^(1/2) <= V(0)^(1/2) -
gamma t / 2`` and ``(s, w)`` reaches the origin before
``T = 2 V(0)^(1/2) / gamma`` (:func:`sta_reaching_time_bound`).  For a
mass M (``s' = u / M``) use the gains ``k1 / M``, ``k2 / M`` and
``w / M``.

Integration
-----------
The sign acts on the derivative of the state ``w``, so ``s'`` does not
feel it (relative degree two), and the ``|s|^(1/2)`` term (continuous, no
switch) has an infinite slope at ``s = 0``.  The block declares its sign
in ``switches``, so the compiled engine's adaptive methods lock it and
locate its crossings; they run this law, but measured on ``s' = u`` (8
random gains and starts) they reach zero within the bound and then either
slide at order two (a residual ``|w|`` up to 5e-3) or keep locating
crossings of rounding size (100,000 events, 20-54 s for a run of the
bound's length), and on the paper's loop, where the filter's relay makes
``s'`` jump, they locate ~1,500 crossings per second.  Fixed-step RK4 needs
no location (``u`` is continuous); on ``s' = u`` it settles in the band
``|w| = O(k2 h)``, ``|s| = O(k2 h^2)`` (measured: halving and quartering
with h), and :mod:`smtrack_blocks.studies.reaching_laws` picks its step by
halving.
"""

from __future__ import annotations

import math

import numpy as np

from ..framework.checks import check_dimension, check_positive
from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.switch_functions import locked_sign

__all__ = ["super_twisting", "super_twisting_gains", "sta_condition",
           "sta_reaching_time_bound", "sta_lyapunov"]

FIXED, BOUNDS = 0, 1
_GAINS = {"fixed": FIXED, "bounds": BOUNDS}


def super_twisting_gains(lipschitz: float, mass_max: float = 1.0,
                         k1_scale: float = 1.5,
                         k2_margin: float = 1.1) -> tuple[float, float]:
    """Gains ``(k1, k2)`` that meet :func:`sta_condition` for every mass up
    to ``mass_max``: ``k1 = k1_scale mass_max sqrt(L)``, ``k2 = k2_margin
    mass_max L (3 + 2 / k1_scale^2)``.

    Parameters
    ----------
    lipschitz : float
        Bound L (> 0) of ``|d rho / dt|``, rho the perturbation of ``s'``.
    mass_max : float
        Upper mass bound (> 0).
    k1_scale : float
        c1 (> 0) of ``k1 = c1 M^ sqrt(L)``.
    k2_margin : float
        Margin (> 1) over the condition's bound of k2.
    """
    L = check_positive("lipschitz", lipschitz)
    m = check_positive("mass_max", mass_max)
    c1 = check_positive("k1_scale", k1_scale)
    margin = check_positive("k2_margin", k2_margin)
    if not margin > 1.0:
        raise ValueError(f"parameter 'k2_margin' = {k2_margin!r} must be > 1 "
                         f"(the condition on k2 is strict)")
    return _gains_from_bounds(L, m, c1, margin)


def _gains_from_bounds(L, mass_max, c1, margin):
    return (_root_gain(BOUNDS, 0.0, L, mass_max, c1),
            _integral_gain(BOUNDS, 0.0, L, mass_max, c1, margin))


def _root_gain(mode, k1, L, mass_max, c1):
    """k1: fixed, or ``c1 M^ sqrt(L)`` (scalars, for the kernels)."""
    if mode == FIXED:
        return k1
    return c1 * mass_max * math.sqrt(L)


def _integral_gain(mode, k2, L, mass_max, c1, margin):
    """k2: fixed, or ``margin M^ L (3 + 2 / c1^2)``."""
    if mode == FIXED:
        return k2
    return margin * mass_max * L * (3.0 + 2.0 / (c1 * c1))


def sta_condition(k1: float, k2: float, lipschitz: float,
                  mass_max: float = 1.0) -> bool:
    """Whether ``k2 > M^ (3 L + 2 L^2 M^2 / k1^2)`` (Moreno & Osorio 2012,
    delta_1 = 0, worst mass ``M^``): sufficient for finite-time convergence
    of ``s`` and ``s'`` against any perturbation with ``|rho'| <= L``."""
    k1 = check_positive("k1", k1)
    k2 = check_positive("k2", k2)
    L = check_positive("lipschitz", lipschitz)
    m = check_positive("mass_max", mass_max)
    return bool(k2 > m * (3.0 * L + 2.0 * L * L * m * m / (k1 * k1)))


def _lyapunov_matrices(k1, k2):
    P = np.array([[4.0 * k2 + k1 * k1, -k1], [-k1, 2.0]])
    Q = k1 * np.array([[k1 * k1 + 2.0 * k2, -k1], [-k1, 1.0]])
    return P, Q


def sta_lyapunov(s, w, k1: float, k2: float):
    """``V = zeta^T P zeta``, ``zeta = (|s|^(1/2) sign s, w)``, of the
    unperturbed super-twisting system (elementwise in s, w)."""
    P, _ = _lyapunov_matrices(float(k1), float(k2))
    s, w = np.asarray(s, float), np.asarray(w, float)
    z1 = np.sqrt(np.abs(s)) * np.sign(s)
    return P[0, 0] * z1 * z1 + 2.0 * P[0, 1] * z1 * w + P[1, 1] * w * w


def sta_reaching_time_bound(s0: float, w0: float, k1: float,
                            k2: float) -> float:
    """Upper bound ``2 V(0)^(1/2) / gamma`` of the time ``(s, w)`` of the
    unperturbed ``s' = -k1 |s|^(1/2) sign s + w``, ``w' = -k2 sign s``
    takes to reach the origin (module doc: the derivation), with
    ``gamma = lmin(Q) / lmax(P)^(1/2)``."""
    k1 = check_positive("k1", k1)
    k2 = check_positive("k2", k2)
    P, Q = _lyapunov_matrices(k1, k2)
    gamma = np.linalg.eigvalsh(Q)[0] / math.sqrt(np.linalg.eigvalsh(P)[-1])
    return float(2.0 * math.sqrt(sta_lyapunov(s0, w0, k1, k2)) / gamma)


def sta_kernels(n, gains, modes):
    """``(update, output)``; ``p = [n, gains, k1, k2, lipschitz, mass_max,
    k1_scale, k2_margin]`` then one mode slot per axis from ``p[modes]``;
    ``u = s (n)``, ``x = w (n)``, ``y = [u (n), w (n)]``.  (n, gains,
    modes) are fixed in the closures."""
    def sta_update(t, x, u, p, dx):
        k2 = _integral_gain(gains, p[3], p[4], p[5], p[6], p[7])
        for i in range(n):
            dx[i] = -k2 * locked_sign(u[i], p[modes + i])

    def sta_output(t, x, u, p, y):
        k1 = _root_gain(gains, p[2], p[4], p[5], p[6])
        for i in range(n):
            # |s|^(1/2) sign(s) is continuous: no switch to lock here
            root = math.sqrt(abs(u[i]))
            y[i] = -k1 * (root if u[i] >= 0.0 else -root) + x[i]
            y[n + i] = x[i]
    return sta_update, sta_output


def _check_margin(values, owner):
    margin = float(values["k2_margin"][0])
    if not margin > 1.0:
        raise ValueError(f"{owner}: parameter 'k2_margin' = {margin!r} must "
                         f"be > 1 (the condition on k2 is strict)")


def super_twisting(n: int = 2, k1: float | None = None,
                   k2: float | None = None, lipschitz: float = 1.0,
                   mass_max: float = 1.5, k1_scale: float = 1.5,
                   k2_margin: float = 1.1,
                   name: str = "sta") -> BlockSystem:
    """Super-twisting law block.

    Parameters
    ----------
    n : int
        Dimension.
    k1, k2 : float, optional
        Fixed gains (params ``k1``, ``k2``, > 0), given both or neither.
        Neither: the gains are computed on line from the bounds (module
        doc, :func:`super_twisting_gains`).
    lipschitz, mass_max, k1_scale, k2_margin : float
        L, M^, c1 and the margin (> 1) of the gains from the bounds
        (params of the same names; unused with fixed gains).
    name : str
        System name.

    Notes
    -----
    Input ``s[i]``, state ``w[i]`` (the integral term), outputs ``u[i]``
    and ``w[i]``; feeds through.  One switch per axis (the sign in ``w'``).
    """
    n = check_dimension(n)
    if (k1 is None) != (k2 is None):
        raise ValueError(f"parameters 'k1' = {k1!r} and 'k2' = {k2!r} must "
                         f"be given both (fixed gains) or neither (gains "
                         f"from the bounds)")
    gains = BOUNDS if k1 is None else FIXED
    params = (
        ParamSpec("k1", (), 1.0 if k1 is None else k1, rule="positive",
                  doc="gain of the root term"),
        ParamSpec("k2", (), 1.0 if k2 is None else k2, rule="positive",
                  doc="gain of the integral term"),
        ParamSpec("lipschitz", (), lipschitz, rule="positive",
                  doc="bound of the perturbation's rate"),
        ParamSpec("mass_max", (), mass_max, rule="positive",
                  doc="upper mass bound"),
        ParamSpec("k1_scale", (), k1_scale, rule="positive",
                  doc="c1 of k1 = c1 M^ sqrt(L)"),
        ParamSpec("k2_margin", (), k2_margin, rule="positive",
                  doc="margin (> 1) of k2 over the condition"),
    )
    config = (float(n), float(gains))
    update, output = sta_kernels(n, gains, mode_offset(config, params))
    definition = BlockDefinition(
        kind="super_twisting", update=update, output=output,
        inputs=vector_labels("s", n),
        outputs=vector_labels("u", n) + vector_labels("w", n),
        states=vector_labels("w", n), params=params, config=config,
        feedthrough=True, check=_check_margin,
        switches=tuple(range(n)))
    return BlockSystem(definition, name=name)
