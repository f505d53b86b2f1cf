"""What the NMPC program is fed, in numpy: obstacle prediction over the horizon and the
program's fixed number of obstacle slots. (Piecewise-constant rollouts,
:func:`~formulations.dynamics.rollout_sequence`, are part of the dynamics.)"""

from __future__ import annotations

import numpy as np

from .geometry import surface_distance
from .nmpc_spec import PREDICTIONS

__all__ = ["predict_obstacles", "obstacle_reach_gaps", "obstacle_slots"]

_FAR = 1.0e3  # m: where unused obstacle slots are parked, far beyond any horizon's reach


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


def obstacle_reach_gaps(position, centers, velocities, radii, spec) -> np.ndarray:
    """Lower bound, over every state the program can predict, of each obstacle's surface
    distance: g_j = ‖p − c_j‖ − r_j − r_robot − T·(|v|_max + ‖v_j‖), m, shape (n,).

    In k periods the robot moves at most k·dt·max(|v_min|, v_max) (an exact arc's chord is
    no longer than the arc) and, under ``constant_velocity`` prediction, the obstacle
    k·dt·‖v_j‖ (0 under ``static``, which is what the program predicts then), so by the
    triangle inequality d_kj ≥ g_j for every k ≤ N. An obstacle with
    g_j ≥ ``spec.influence_distance`` cannot touch any constraint or the (saturated) clearance
    term: leaving it out of the program is exact.
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    gaps = surface_distance(np.asarray(position, dtype=float)[:2], centers, radii,
                            spec.robot_radius)
    speed = spec.max_speed
    if spec.prediction == "constant_velocity":
        speed = speed + np.hypot(*np.asarray(velocities, dtype=float).reshape(-1, 2).T)
    return gaps - spec.horizon * speed


def obstacle_slots(position, centers, velocities, radii, n_slots: int, robot_radius: float = 0.0,
                   *, key=None, cutoff: float = np.inf):
    """Fill the program's ``n_slots`` obstacle slots from an observation's obstacles.

    The obstacles are ranked by ``key`` (one value per obstacle, smaller is more important;
    by default the surface distance from ``position``); obstacles whose key is at least
    ``cutoff`` are left out (with ``key`` = :func:`obstacle_reach_gaps` and ``cutoff`` = the
    spec's ``influence_distance`` this culling is exact), and of the others the ``n_slots``
    smallest take the slots. Unused slots hold motionless discs of radius 1 m parked 1 km away,
    which no constraint or clearance term can feel (the clearance saturates at 2·L). Returns
    ``(centers, velocities, radii, dropped)``; ``dropped`` is the number of obstacles below the
    cutoff that got no slot (0: the program sees every obstacle that matters), and the
    smallest key among those is at least every kept one's.
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    if key is None:
        key = surface_distance(np.asarray(position, dtype=float)[:2], centers, radii,
                               robot_radius)
    key = np.asarray(key, dtype=float).reshape(-1)
    candidates = np.flatnonzero(key < cutoff)
    n = candidates.size
    if n > n_slots:
        candidates = candidates[np.argsort(key[candidates], kind="stable")[:n_slots]]
    if candidates.size < radii.size:
        keep = np.sort(candidates)
        centers, velocities, radii = centers[keep], velocities[keep], radii[keep]
    pad = max(n_slots - radii.size, 0)
    if pad:
        far = np.asarray(position, dtype=float)[:2] + _FAR
        centers = np.vstack((centers, np.tile(far, (pad, 1))))
        velocities = np.vstack((velocities, np.zeros((pad, 2))))
        radii = np.concatenate((radii, np.ones(pad)))
    return centers, velocities, radii, max(n - n_slots, 0)
