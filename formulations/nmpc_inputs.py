"""What the NMPC program is fed and what it returns, in numpy: piecewise-constant rollouts,
obstacle prediction over the horizon, and the program's fixed number of obstacle slots."""

from __future__ import annotations

import numpy as np

from .dynamics import unicycle_step
from .geometry import surface_distance
from .nmpc_spec import PREDICTIONS

__all__ = ["rollout_sequence", "predict_obstacles", "obstacle_slots"]

_FAR = 1.0e3  # m: where unused obstacle slots are parked, far beyond any horizon's reach


def rollout_sequence(pose, commands, dt: float, method: str = "exact") -> np.ndarray:
    """Poses under a piecewise-constant command sequence (vectorised over steps and samples).

    Parameters
    ----------
    pose : array_like, shape (3,)
    commands : array_like, shape (..., N, 2)
        One command per period.
    dt : float
    method : {"exact", "euler"}

    Returns
    -------
    numpy.ndarray, shape (..., N + 1, 3)

    Notes
    -----
    The heading after k periods is θ_0 + dt·Σω (a cumulative sum), and each period's
    displacement depends only on the heading at its start, so every displacement is one
    vectorised :func:`~formulations.dynamics.unicycle_step` from the origin.
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    commands = np.asarray(commands, dtype=float)
    theta = pose[2] + dt * np.concatenate(
        (np.zeros(commands.shape[:-2] + (1,)), np.cumsum(commands[..., 1], axis=-1)), axis=-1)
    starts = np.zeros(commands.shape[:-1] + (3,))
    starts[..., 2] = theta[..., :-1]
    steps = unicycle_step(starts, commands, dt, method)
    out = np.empty(commands.shape[:-2] + (commands.shape[-2] + 1, 3))
    out[..., 0, :2] = pose[:2]
    out[..., 1:, :2] = pose[:2] + np.cumsum(steps[..., :2], axis=-2)
    out[..., 2] = theta
    return out


def predict_obstacles(centers, velocities, n_steps: int, dt: float,
                      prediction: str = "static") -> np.ndarray:
    """Obstacle centres at t_k = k·dt, k = 0 … N: shape (N + 1, n, 2)."""
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    t = dt * np.arange(n_steps + 1)[:, None, None]
    if prediction == "static":
        return np.broadcast_to(centers, (n_steps + 1,) + centers.shape).copy()
    if prediction == "constant_velocity":
        return centers + t * np.asarray(velocities, dtype=float).reshape(-1, 2)
    raise ValueError(f"prediction must be one of {PREDICTIONS}, got {prediction!r}")


def obstacle_slots(position, centers, velocities, radii, n_slots: int, robot_radius: float = 0.0):
    """Fill the program's ``n_slots`` obstacle slots from an observation's obstacles.

    The nearest ``n_slots`` obstacles (by surface distance from ``position``) take the slots;
    unused slots hold motionless discs of radius 1 m parked 1 km away, which no constraint or
    clearance term can feel (the clearance saturates at 2·L). Returns ``(centers, velocities,
    radii, dropped)``; ``dropped`` is the number of obstacles left out, and the nearest one of
    those lies at least as far as every kept one.
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    n = radii.size
    if n > n_slots:
        gaps = surface_distance(np.asarray(position, dtype=float)[:2], centers, radii, robot_radius)
        keep = np.sort(np.argsort(gaps, kind="stable")[:n_slots])
        centers, velocities, radii = centers[keep], velocities[keep], radii[keep]
    pad = max(n_slots - radii.size, 0)
    if pad:
        far = np.asarray(position, dtype=float)[:2] + _FAR
        centers = np.vstack((centers, np.tile(far, (pad, 1))))
        velocities = np.vstack((velocities, np.zeros((pad, 2))))
        radii = np.concatenate((radii, np.ones(pad)))
    return centers, velocities, radii, max(n - n_slots, 0)
