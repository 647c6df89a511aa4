"""Enclosing potential of N pursuers around one target.

The paper's potential (4) pulls one pursuer onto the target.  To surround
the target instead, each pursuer is pulled onto a circle (sphere) of radius
``R`` around it and pushed away from the other pursuers, in the style of
the attraction/repulsion functions of Gazi and Passino (2004) that the
paper cites:

.. math::

    J = \\sum_k \\tfrac12 \\left(\\|x_k - x_t\\| - R_a\\right)^2
        + \\sum_{k<l} A \\exp\\left(-\\frac{\\|x_k - x_l\\|^2}
                                          {2\\sigma^2}\\right)

and pursuer ``k`` descends its own gradient

.. math::

    g_k = \\nabla_{x_k} J = \\left(1 - \\frac{R_a}{\\|x_k - x_t\\|}\\right)
          (x_k - x_t) - \\frac{A}{\\sigma^2}\\sum_{l \\ne k}
          e^{-\\|x_k - x_l\\|^2 / 2\\sigma^2} (x_k - x_l).

The repulsion also pushes every pursuer outwards, so the ring would settle
outside ``R``.  The attraction radius ``R_a`` is corrected for that: with
``N`` pursuers evenly spaced on a ring of radius ``R``, chord angles
``theta_l = 2 pi l / N``, the radial balance is exact when

.. math::

    R_a = R\\left(1 - \\frac{A}{\\sigma^2} \\sum_{l=1}^{N-1}
          e^{-R^2 (1 - \\cos\\theta_l)/\\sigma^2}(1 - \\cos\\theta_l)\\right),

and the tangential components cancel by symmetry: the even ring of radius
``R`` is a critical point of ``J`` for every target position.  (In 3-D the
same correction is used; the ring is then one critical point among others,
and the radius reached is measured, not derived.)

Two facts the blocks' users can rely on, both proved from the formula:

* The pair terms cancel in ``sum_k g_k`` (each pair is a function of
  ``x_k - x_l``), and ``grad_{x_t} J = -sum_k g_k``.  So under law (7)
  for every pursuer, ``x_k' = -alpha g_k - beta sign(g_k)`` with
  ``beta >= gamma_t``, ``dJ/dt <= -alpha sum_k ||g_k||^2 <= 0`` as in the
  paper's single-pursuer argument.
* Each pair term is at most ``J``, so along such a motion
  ``A exp(-d_kl^2 / 2 sigma^2) <= J(0)``: if ``J(0) < A`` no two pursuers
  ever come closer than ``sigma sqrt(2 ln(A / J(0)))``
  (:func:`collision_bound`).

Not proved: that the even ring is the minimum reached from every start
(other critical points exist), and anything during the reaching phase of
the dynamic loop, where law (7) is not yet enforced.  Those are measured
(``smtrack study enclose``).
"""

from __future__ import annotations

import math

from ..framework.checks import check_dimension, check_integer
from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  vector_labels)

__all__ = ["enclosing_potential", "attraction_radius", "collision_bound",
           "default_spread", "formation_error", "pursuer_labels"]

# sqrt(r^2 + _TINY) keeps g_k defined (zero) with a pursuer on the target
_TINY = 1e-24


def pursuer_labels(base: str, k: int, n: int) -> tuple[str, ...]:
    """Labels ``base{k}[0] ... base{k}[n-1]`` of pursuer ``k``'s signal."""
    return vector_labels(f"{base}{k}", n)


def _ring_sum(pursuers: int, radius: float, spread: float) -> float:
    """``sum_l exp(-R^2 (1 - cos theta_l) / sigma^2) (1 - cos theta_l)``."""
    total = 0.0
    for l in range(1, pursuers):
        c = 1.0 - math.cos(2.0 * math.pi * l / pursuers)
        total += math.exp(-radius * radius * c / (spread * spread)) * c
    return total


def attraction_radius(pursuers: int, radius: float, repulsion: float,
                      spread: float) -> float:
    """``R_a``: the attraction radius that puts the even ring at ``radius``.

    Parameters
    ----------
    pursuers : int
        N.
    radius, repulsion, spread : float
        R, A and sigma of the potential.

    Returns
    -------
    float
        May be <= 0 when the repulsion is too strong for the ring; the block
        refuses such values.
    """
    return radius * (1.0 - repulsion / spread ** 2
                     * _ring_sum(pursuers, radius, spread))


def collision_bound(j0: float, repulsion: float, spread: float) -> float:
    """Smallest pair distance along law (7) motions that start at ``J = j0``.

    ``sigma sqrt(2 ln(A / J(0)))`` when ``0 < J(0) < A``; 0 otherwise (no
    bound).
    """
    if not 0.0 < j0 < repulsion:
        return 0.0
    return spread * math.sqrt(2.0 * math.log(repulsion / j0))


def enclosing_kernel(n: int, pursuers: int):
    """``output(t, x, u, p, y)`` of the enclosing potential.

    ``u = [x_0 (n), ..., x_{N-1} (n), x_t (n)]``; ``p = [n, N, R, A,
    sigma]``; writes ``y = [g_0 (n), ..., g_{N-1} (n), J]``.  (n, N) are
    fixed in the closure.
    """
    target = pursuers * n
    two_pi = 2.0 * math.pi

    def enclosing_output(t, x, u, p, y):
        radius, strength, s2 = p[2], p[3], p[4] * p[4]
        ring = 0.0          # _ring_sum, written out (numba: no closure calls)
        for l in range(1, pursuers):
            c = 1.0 - math.cos(two_pi * l / pursuers)
            ring += math.exp(-radius * radius * c / s2) * c
        ra = radius * (1.0 - strength / s2 * ring)
        value = 0.0
        for k in range(pursuers):
            r2 = 0.0
            for i in range(n):
                e = u[k * n + i] - u[target + i]
                r2 += e * e
            r = math.sqrt(r2 + _TINY)
            value += 0.5 * (r - ra) * (r - ra)
            pull = 1.0 - ra / r
            for i in range(n):
                y[k * n + i] = pull * (u[k * n + i] - u[target + i])
        for k in range(pursuers):
            for l in range(k + 1, pursuers):
                d2 = 0.0
                for i in range(n):
                    d = u[k * n + i] - u[l * n + i]
                    d2 += d * d
                bump = strength * math.exp(-d2 / (2.0 * s2))
                value += bump
                for i in range(n):
                    push = bump / s2 * (u[k * n + i] - u[l * n + i])
                    y[k * n + i] -= push
                    y[l * n + i] += push
        y[target] = value
    return enclosing_output


def _check_pursuers(pursuers) -> int:
    return check_integer("pursuers", pursuers, 2)


def _ring_check(pursuers: int):
    """``check(values, owner)``: the ring must fit (``R_a > 0``)."""
    def check(values, owner):
        radius = float(values["radius"][0])
        repulsion = float(values["repulsion"][0])
        spread = float(values["spread"][0])
        if attraction_radius(pursuers, radius, repulsion, spread) <= 0.0:
            raise ValueError(
                f"{owner}: repulsion = {repulsion} with spread = {spread} "
                f"pushes {pursuers} pursuers out of a ring of radius "
                f"{radius}: the attraction radius R_a = R (1 - A/sigma^2 "
                f"sum ...) must be > 0; lower the repulsion or the spread")
    return check


def default_spread(pursuers: int, radius: float) -> float:
    """A third of the even ring's neighbour distance, ``2 R sin(pi/N) / 3``.

    Scaled with the ring: the neighbours' repulsion is then
    ``A exp(-4.5)`` whatever N and R, which keeps the spacing stiff
    without a second ring of equilibria inside it, and the radius
    correction is about ``0.1 A / R^2`` of R (:func:`attraction_radius`;
    the default ``A = R^2`` makes it 10 %, whatever R).
    """
    return 2.0 * radius * math.sin(math.pi / pursuers) / 3.0


def enclosing_potential(pursuers: int = 4, n: int = 2, radius: float = 1.0,
                        repulsion: float | None = None,
                        spread: float | None = None,
                        name: str = "enclosing") -> BlockSystem:
    """Block computing every pursuer's gradient ``g_k`` and the potential J.

    Parameters
    ----------
    pursuers : int
        N >= 2.
    n : int
        Dimension.
    radius : float
        R, the enclosing radius (param ``radius``, > 0).
    repulsion : float, optional
        A, the repulsion's peak potential (param ``repulsion``, >= 0;
        default ``R^2``: the potential then scales with the ring).
    spread : float, optional
        sigma, the repulsion's reach (param ``spread``, > 0; default
        :func:`default_spread`).
    name : str
        System name.

    Notes
    -----
    Inputs ``xp0[i] ... xp{N-1}[i]`` then ``xt[i]``; outputs ``grad0[i] ...
    grad{N-1}[i]`` and ``J``; feed-through.  See the module docstring for
    the formula and what it guarantees.

    Raises
    ------
    ValueError
        If ``pursuers`` is not an integer >= 2, or the repulsion is too
        strong for a ring of that radius (``R_a <= 0``).
    """
    n = check_dimension(n)
    pursuers = _check_pursuers(pursuers)
    if repulsion is None:
        repulsion = float(radius) ** 2
    if spread is None:
        spread = default_spread(pursuers, radius)
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    for k in range(pursuers):
        inputs += pursuer_labels("xp", k, n)
        outputs += pursuer_labels("grad", k, n)

    definition = BlockDefinition(
        kind="enclosing_potential", update=None,
        output=enclosing_kernel(n, pursuers),
        inputs=inputs + vector_labels("xt", n), outputs=outputs + ("J",),
        params=(ParamSpec("radius", (), radius, rule="positive",
                          doc="enclosing radius R"),
                ParamSpec("repulsion", (), repulsion, rule="nonnegative",
                          doc="repulsion peak A"),
                ParamSpec("spread", (), spread, rule="positive",
                          doc="repulsion reach sigma")),
        config=(float(n), float(pursuers)), feedthrough=True,
        check=_ring_check(pursuers))
    return BlockSystem(definition, name=name)


def formation_kernel(n: int, pursuers: int):
    """``output(t, x, u, p, y)``: ``u = [x_0 .. x_{N-1}, x_t]`` (n each),
    ``p = [n, N, R]``; ``y = [d_0 .. d_{N-1}, max_k |d_k - R|, min pair
    distance]``.  (n, N) are fixed in the closure."""
    target = pursuers * n

    def formation_output(t, x, u, p, y):
        worst = 0.0
        for k in range(pursuers):
            r2 = 0.0
            for i in range(n):
                e = u[k * n + i] - u[target + i]
                r2 += e * e
            y[k] = math.sqrt(r2)
            worst = max(worst, abs(y[k] - p[2]))
        closest = math.inf
        for k in range(pursuers):
            for l in range(k + 1, pursuers):
                d2 = 0.0
                for i in range(n):
                    d = u[k * n + i] - u[l * n + i]
                    d2 += d * d
                closest = min(closest, d2)
        y[pursuers] = worst
        y[pursuers + 1] = math.sqrt(closest)
    return formation_output


def formation_error(pursuers: int = 4, n: int = 2, radius: float = 1.0,
                    name: str = "formation") -> BlockSystem:
    """Static block: how far N pursuers are from enclosing the target.

    Parameters
    ----------
    pursuers : int
        N >= 2.
    n : int
        Dimension.
    radius : float
        R (param ``radius``, shared with :func:`enclosing_potential`).
    name : str
        System name.

    Notes
    -----
    Inputs ``xp0[i] ... xp{N-1}[i]``, ``xt[i]``; outputs ``d0 ... d{N-1}``
    (each pursuer's distance to the target), ``distance`` (the worst
    ``|d_k - R|``: the batch metrics' steady-state maximum distance is then
    the radius error of the goal) and ``min_pair`` (the smallest distance
    between two pursuers).
    """
    n = check_dimension(n)
    pursuers = _check_pursuers(pursuers)
    inputs: tuple[str, ...] = ()
    for k in range(pursuers):
        inputs += pursuer_labels("xp", k, n)
    definition = BlockDefinition(
        kind="formation_error", update=None,
        output=formation_kernel(n, pursuers),
        inputs=inputs + vector_labels("xt", n),
        outputs=tuple(f"d{k}" for k in range(pursuers))
        + ("distance", "min_pair"),
        params=(ParamSpec("radius", (), radius, rule="positive",
                          doc="enclosing radius R"),),
        config=(float(n), float(pursuers)), feedthrough=True)
    return BlockSystem(definition, name=name)
