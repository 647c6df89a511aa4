"""Target blocks: the paper's evader and other bounded-velocity targets.

Every compilable target shares one kernel, a sum of sinusoids per axis,

.. math::

    \\dot x_{t,i} = a_i + \\sum_{k=1}^{K} b_{ik} \\sin(\\omega_{ik} t + \\varphi_{ik}),

which covers the paper's target (``a = [0.05, 0]``, one mode per axis:
``0.1 sin 2t`` and ``1.9 sin 0.5t``), constant velocity (K = 0) and a seeded
random smooth velocity.  Its speed bound is
:math:`\\gamma_t = \\| |a| + \\sum_k |b_{k}| \\|_2`.

States ``xt[i]``; outputs ``xt[i]`` and the velocity ``vt[i]`` (no
feed-through).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  vector_labels)
from ..framework.checks import (check_dimension, check_positive, check_seed,
                               check_vector)

__all__ = ["sinusoidal_target", "paper_target", "constant_velocity_target",
           "random_target", "function_target", "speed_bound"]


def sinusoid_kernels(n, K):
    """``(update, output)`` of the sum-of-sinusoids target;
    ``p = [n, K, a (n), b (n*K), w (n*K), phi (n*K)]``.  (n, K) are fixed
    in the closures.  The velocity loop is written out in both: numba cannot
    call one closure from another, and a module-level helper taking the
    arrays costs more than the sines in the compiled kernel."""
    nk = n * K

    def sinusoid_target_update(t, x, u, p, dx):
        for i in range(n):
            v = p[2 + i]
            for k in range(K):
                j = 2 + n + i * K + k
                v += p[j] * math.sin(p[j + nk] * t + p[j + 2 * nk])
            dx[i] = v

    def sinusoid_target_output(t, x, u, p, y):
        for i in range(n):
            y[i] = x[i]
            v = p[2 + i]
            for k in range(K):
                j = 2 + n + i * K + k
                v += p[j] * math.sin(p[j + nk] * t + p[j + 2 * nk])
            y[n + i] = v
    return sinusoid_target_update, sinusoid_target_output


def speed_bound(offset, amplitude) -> float:
    """gamma_t of a sum-of-sinusoids target: ``|| |a| + sum_k |b_k| ||``."""
    offset = np.asarray(offset, float)
    amplitude = np.asarray(amplitude, float).reshape(offset.shape[0], -1)
    return float(np.linalg.norm(np.abs(offset) + np.abs(amplitude).sum(axis=1)))


def _target_system(definition, name, gamma):
    sys = BlockSystem(definition, name=name)
    sys.speed_bound = gamma
    return sys


def sinusoidal_target(n: int = 2, offset=0.0, amplitude=None, frequency=None,
                      phase=None, name: str = "target") -> BlockSystem:
    """Target with velocity ``a + sum_k b_k sin(w_k t + phi_k)`` per axis.

    Parameters
    ----------
    n : int
        Dimension.
    offset : float or array_like, shape (n,)
        Constant velocity part ``a`` (param ``target_offset``).
    amplitude, frequency, phase : array_like, shape (n, K), optional
        Modes per axis (params ``target_amplitude``, ``target_frequency``,
        ``target_phase``); K = 0 when omitted.
    name : str
        System name.

    Returns
    -------
    BlockSystem
        With attribute ``speed_bound`` (gamma_t of the defaults).
    """
    n = check_dimension(n)
    a = check_vector("target_offset", offset, n)
    b = np.zeros((n, 0)) if amplitude is None else np.asarray(amplitude, float)
    if b.ndim == 1:
        b = b.reshape(n, -1) if b.size % n == 0 else b
    if b.ndim != 2 or b.shape[0] != n:
        raise ValueError(f"parameter 'target_amplitude' has shape {b.shape}; "
                         f"dimension n = {n} needs shape ({n}, K)")
    K = b.shape[1]

    def modes(value, pname):
        m = np.zeros((n, K)) if value is None else np.asarray(value, float)
        m = np.broadcast_to(m, (n, K)) if m.ndim < 2 else m
        if m.shape != (n, K):
            raise ValueError(f"parameter {pname!r} has shape {m.shape}; it must "
                             f"match 'target_amplitude' shape {(n, K)}")
        return np.array(m)

    w = modes(frequency, "target_frequency")
    ph = modes(phase, "target_phase")
    update, output = sinusoid_kernels(n, K)
    definition = BlockDefinition(
        kind="target",
        update=update,
        output=output,
        inputs=(),
        outputs=vector_labels("xt", n) + vector_labels("vt", n),
        states=vector_labels("xt", n),
        params=(
            ParamSpec("target_offset", (n,), a, doc="constant velocity part"),
            ParamSpec("target_amplitude", (n, K), b, doc="mode amplitudes"),
            ParamSpec("target_frequency", (n, K), w, doc="mode angular frequencies"),
            ParamSpec("target_phase", (n, K), ph, doc="mode phases"),
        ),
        config=(float(n), float(K)),
        feedthrough=False,
    )
    return _target_system(definition, name, speed_bound(a, b))


def paper_target(n: int = 2, name: str = "target") -> BlockSystem:
    """The paper's evader: x1' = 0.05 + 0.1 sin 2t, x2' = 1.9 sin 0.5t.

    For n > 2 the extra axes stand still.  gamma_t = ||[0.15, 1.9]|| ~ 1.906.
    """
    n = check_dimension(n)
    if n < 2:
        raise ValueError(f"dimension n = {n} must be >= 2 for the paper's target")
    a = np.zeros(n)
    a[0] = 0.05
    b = np.zeros((n, 1))
    w = np.zeros((n, 1))
    b[0, 0], w[0, 0] = 0.1, 2.0
    b[1, 0], w[1, 0] = 1.9, 0.5
    return sinusoidal_target(n, a, b, w, np.zeros((n, 1)), name=name)


def constant_velocity_target(velocity, name: str = "target") -> BlockSystem:
    """Target moving with a constant velocity vector (its length sets n)."""
    velocity = np.atleast_1d(np.asarray(velocity, float))
    return sinusoidal_target(velocity.shape[0], velocity, name=name)


def random_target(n: int = 2, speed: float = 1.9, seed: int = 0,
                  modes: int = 4, max_frequency: float = 1.0,
                  name: str = "target") -> BlockSystem:
    """Seeded random smooth target whose speed never exceeds ``speed``.

    Each axis gets ``modes`` sinusoids with random frequencies in
    ``(0, max_frequency]``, phases and amplitudes; the amplitudes are scaled
    so that ``|| sum_k |b_k| || = speed``, which bounds ``||x_t'||`` by
    ``speed`` at every instant.  The same seed gives the same target.
    """
    n = check_dimension(n)
    speed = check_positive("speed", speed)
    max_frequency = check_positive("max_frequency", max_frequency)
    if int(modes) < 1:
        raise ValueError(f"parameter 'modes' = {modes!r} must be >= 1")
    check_seed("seed", seed)
    rng = np.random.default_rng(seed)
    b = rng.uniform(0.1, 1.0, size=(n, modes)) * rng.choice([-1, 1], (n, modes))
    b *= speed / speed_bound(np.zeros(n), b)
    w = rng.uniform(0.05, 1.0, size=(n, modes)) * max_frequency
    ph = rng.uniform(0.0, 2 * np.pi, size=(n, modes))
    return sinusoidal_target(n, np.zeros(n), b, w, ph, name=name)


def function_target(velocity: Callable[[float], np.ndarray], n: int,
                    speed_bound: float, name: str = "target") -> BlockSystem:
    """Target with a user-supplied velocity ``velocity(t) -> array (n,)``.

    ``speed_bound`` is the user's gamma_t; it is not checked against the
    function.  The block calls back into Python, so the compiled engine
    cannot fuse it (it says so).
    """
    n = check_dimension(n)
    gamma = check_positive("speed_bound", speed_bound)
    if not callable(velocity):
        raise TypeError(f"parameter 'velocity' = {velocity!r} must be callable")
    probe = np.asarray(velocity(0.0), float).reshape(-1)
    if probe.shape != (n,):
        raise ValueError(f"velocity(0) has shape {probe.shape}; dimension "
                         f"n = {n} needs shape ({n},)")

    def update(t, x, u, p, dx):
        dx[:] = np.asarray(velocity(t), float).reshape(-1)

    def output(t, x, u, p, y):
        y[:n] = x
        update(t, x, u, p, y[n:])

    definition = BlockDefinition(
        kind="target", update=update, output=output, inputs=(),
        outputs=vector_labels("xt", n) + vector_labels("vt", n),
        states=vector_labels("xt", n), config=(float(n),),
        feedthrough=False, compilable=False)
    return _target_system(definition, name, gamma)
