"""Unicycle dynamics shared by every planner (one implementation, numpy or CasADi).

State layout, used everywhere in the project::

    pose    = [x, y, θ]         (m, m, rad)
    command = [v, ω]            (m/s, rad/s), held constant over a control period dt

Two discretisations are offered:

``"exact"``
    The exact solution of ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω for a constant command::

        x⁺ = x + v·dt·sinc(ω·dt/2)·cos(θ + ω·dt/2)
        y⁺ = y + v·dt·sinc(ω·dt/2)·sin(θ + ω·dt/2)
        θ⁺ = θ + ω·dt

    which is smooth at ω → 0 (the straight segment) and traces circles of radius v/ω.
``"euler"``
    The forward-Euler step of the classic DWA sample program (the position moves along the
    current heading, the heading is updated after the position)::

        x⁺ = x + v·dt·cos θ,   y⁺ = y + v·dt·sin θ,   θ⁺ = θ + ω·dt
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from . import backend as B

__all__ = ["Integrator", "INTEGRATORS", "PREDICTIONS", "unicycle_step", "rollout", "rollout_sequence",
           "arc_pose"]

Integrator = Literal["exact", "euler"]
INTEGRATORS: tuple[str, ...] = ("exact", "euler")
"""Discretisations of the unicycle (the ``integrator`` option of every planner)."""
PREDICTIONS: tuple[str, ...] = ("static", "constant_velocity")
"""Obstacle motion over a horizon (the ``prediction`` option of every planner): the observed
snapshot held still (the paper's), or moved at the observed velocity, c + t·v."""


def _check_integrator(integrator: str) -> None:
    if integrator not in INTEGRATORS:
        from .checks import ConfigurationError

        raise ConfigurationError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")


def arc_pose(x, y, theta, v, omega, t):
    """Pose reached after holding (v, ω) for a time t from (x, y, θ): the exact arc.

    Broadcasts over all arguments (numpy), or evaluates on CasADi symbols.

    Returns
    -------
    tuple
        ``(x_t, y_t, θ_t)``.
    """
    half = omega * t / 2
    step = v * t * B.sinc(half)
    return x + step * B.cos(theta + half), y + step * B.sin(theta + half), theta + omega * t


def unicycle_step(pose, command, dt: float, integrator: Integrator = "exact"):
    """Advance a pose by one control period under a constant command.

    Parameters
    ----------
    pose : array_like, shape (..., 3), or CasADi column of length 3
        ``[x, y, θ]`` in m, m, rad.
    command : array_like, shape (..., 2), or CasADi column of length 2
        ``[v, ω]`` in m/s, rad/s.
    dt : float
        Control period, s.
    integrator : {"exact", "euler"}
        Discretisation (see the module docstring).

    Returns
    -------
    numpy.ndarray of shape (..., 3), or a CasADi column (same type as the input)

    Examples
    --------
    A quarter turn on a circle of radius 1 m ends at (1, 1), heading π/2:

    >>> import numpy as np
    >>> p = unicycle_step([0.0, 0.0, 0.0], [np.pi / 2, np.pi / 2], 1.0)
    >>> np.round(p, 12).tolist()
    [1.0, 1.0, 1.570796326795]
    """
    _check_integrator(integrator)
    if B.is_symbolic(pose, command):
        import casadi as ca

        x, y, th = pose[0], pose[1], pose[2]
        v, w = command[0], command[1]
        if integrator == "exact":
            return ca.vertcat(*arc_pose(x, y, th, v, w, dt))
        return ca.vertcat(x + v * dt * ca.cos(th), y + v * dt * ca.sin(th), th + w * dt)
    pose = np.asarray(pose, dtype=float)
    command = np.asarray(command, dtype=float)
    x, y, th = pose[..., 0], pose[..., 1], pose[..., 2]
    v, w = command[..., 0], command[..., 1]
    if integrator == "exact":
        return np.stack(arc_pose(x, y, th, v, w, dt), axis=-1)
    return np.stack((x + v * dt * np.cos(th), y + v * dt * np.sin(th), th + w * dt), axis=-1)


def rollout(pose, commands, dt: float, n_steps: int, integrator: Integrator = "exact") -> np.ndarray:
    """Roll S constant commands out over ``n_steps`` control periods, in closed form.

    Parameters
    ----------
    pose : array_like, shape (3,)
        Initial pose ``[x, y, θ]``.
    commands : array_like, shape (S, 2)
        Constant commands ``[v, ω]``, one per sample.
    dt : float
        Control period, s.
    n_steps : int
        Number of periods T (the prediction horizon is ``n_steps * dt``).
    integrator : {"exact", "euler"}

    Returns
    -------
    numpy.ndarray, shape (S, n_steps + 1, 3)
        Poses at t = 0, dt, …, n_steps·dt; index 0 is the initial pose.

    Notes
    -----
    The exact method evaluates :func:`arc_pose` at every instant (no accumulation error); the
    Euler method sums the per-step displacements with a cumulative sum, which reproduces the
    step-by-step recursion of the classic program exactly.
    """
    _check_integrator(integrator)
    if int(n_steps) != n_steps or n_steps < 0:
        raise ValueError(f"n_steps must be a non-negative integer, got {n_steps!r}")
    n_steps = int(n_steps)
    pose = np.asarray(pose, dtype=float).reshape(3)
    commands = np.atleast_2d(np.asarray(commands, dtype=float))
    if commands.ndim != 2 or commands.shape[1] != 2:
        raise ValueError(f"commands must have shape (S, 2), got {commands.shape}")
    v = commands[:, 0:1]
    w = commands[:, 1:2]
    k = np.arange(n_steps + 1, dtype=float)[None, :]
    out = np.empty((commands.shape[0], n_steps + 1, 3))
    if integrator == "exact":
        xs, ys, ths = arc_pose(pose[0], pose[1], pose[2], v, w, k * dt)
        out[..., 0], out[..., 1], out[..., 2] = xs, ys, ths
        return out
    ths = pose[2] + w * (k * dt)
    # Position at step k uses the headings of steps 0..k-1.
    dx = v * dt * np.cos(ths[:, :-1])
    dy = v * dt * np.sin(ths[:, :-1])
    out[..., 0] = pose[0]
    out[..., 1] = pose[1]
    out[:, 1:, 0] += np.cumsum(dx, axis=1)
    out[:, 1:, 1] += np.cumsum(dy, axis=1)
    out[..., 2] = ths
    return out


def rollout_sequence(pose, commands, dt: float, integrator: str = "exact") -> np.ndarray:
    """Poses under a piecewise-constant command sequence (vectorised over steps and samples).

    Parameters
    ----------
    pose : array_like, shape (3,)
    commands : array_like, shape (..., N, 2)
        One command per period.
    dt : float
    integrator : {"exact", "euler"}

    Returns
    -------
    numpy.ndarray, shape (..., N + 1, 3)

    Notes
    -----
    The heading after k periods is θ_0 + dt·Σω (a cumulative sum), and each period's
    displacement depends only on the heading at its start, so every displacement is one
    vectorised :func:`unicycle_step` from the origin.
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    commands = np.asarray(commands, dtype=float)
    theta = pose[2] + dt * np.concatenate(
        (np.zeros(commands.shape[:-2] + (1,)), np.cumsum(commands[..., 1], axis=-1)), axis=-1)
    starts = np.zeros(commands.shape[:-1] + (3,))
    starts[..., 2] = theta[..., :-1]
    steps = unicycle_step(starts, commands, dt, integrator)
    out = np.empty(commands.shape[:-2] + (commands.shape[-2] + 1, 3))
    out[..., 0, :2] = pose[:2]
    out[..., 1:, :2] = pose[:2] + np.cumsum(steps[..., :2], axis=-2)
    out[..., 2] = theta
    return out
