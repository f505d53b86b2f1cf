"""What the NMPC program is fed, in numpy: the layout of its parameter vector, obstacle
prediction over the horizon, and the program's fixed number of obstacle slots.
(Piecewise-constant rollouts, :func:`~formulations.dynamics.rollout_sequence`, are part of the
dynamics.)"""

from __future__ import annotations

import math

from dataclasses import dataclass

import numpy as np

from .dynamics import PREDICTIONS
from .geometry import surface_distance

__all__ = ["PARAMETER_FIELDS", "ParameterLayout", "predict_obstacles", "obstacle_reach_gaps",
           "obstacle_slots"]

_FAR = 1.0e3  # m: where unused obstacle slots are parked, far beyond any horizon's reach

PARAMETER_FIELDS: tuple[str, ...] = ("state", "goal", "start", "centers", "velocities", "radii")
"""The per-step data of the NMPC program, in the order they sit in its parameter vector p."""


@dataclass(frozen=True, slots=True)
class ParameterLayout:
    """Where each per-step datum sits in the NMPC program's parameter vector p.

    With n obstacle slots, p is, in order (:data:`PARAMETER_FIELDS`)::

        state (5: x, y, θ, v, ω) | goal (2) | start (2) | centers (n, 2) | velocities (n, 2)
        | radii (n)

    2-D fields are stored row by row (centre 0's x, y, then centre 1's, ...). The program's
    builder reads its symbols through :attr:`slices`, and :meth:`pack` / :meth:`unpack` write
    and read numeric vectors, so the layout is written down once.

    Parameters
    ----------
    max_obstacles : int
        Obstacle slots n (≥ 0).

    Examples
    --------
    >>> layout = ParameterLayout(1)
    >>> layout.size, layout.slices["centers"]
    (14, slice(9, 11, None))
    >>> p = layout.pack([0, 0, 0, 0, 0], [5, 0], [0, 0], [[2, 1]], [[0, 0]], [0.5])
    >>> layout.unpack(p)["centers"].tolist()
    [[2.0, 1.0]]
    """

    max_obstacles: int

    def __post_init__(self) -> None:
        n = self.max_obstacles
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"max_obstacles must be an integer >= 0, got {n!r}")
        object.__setattr__(self, "max_obstacles", int(n))

    @property
    def shapes(self) -> dict[str, tuple[int, ...]]:
        """Shape of every field, in order."""
        n = self.max_obstacles
        return {"state": (5,), "goal": (2,), "start": (2,), "centers": (n, 2),
                "velocities": (n, 2), "radii": (n,)}

    @property
    def slices(self) -> dict[str, slice]:
        """Where every field's entries sit in p."""
        out, at = {}, 0
        for name, shape in self.shapes.items():
            size = math.prod(shape)   # not np.prod: this runs a few times per NMPC step
            out[name] = slice(at, at + size)
            at += size
        return out

    @property
    def size(self) -> int:
        """Length of p: 9 + 5·n."""
        return 9 + 5 * self.max_obstacles

    def pack(self, state, goal, start, centers=(), velocities=(), radii=()) -> np.ndarray:
        """p from the per-step data; the obstacles must fill exactly ``max_obstacles`` slots
        (see :func:`obstacle_slots`).

        Raises
        ------
        ValueError
            When a field has the wrong number of entries.
        """
        n = self.max_obstacles
        values = {"state": state, "goal": goal, "start": start,
                  "centers": np.asarray(centers, dtype=float).reshape(-1, 2),
                  "velocities": np.asarray(velocities, dtype=float).reshape(-1, 2),
                  "radii": np.asarray(radii, dtype=float).reshape(-1)}
        if values["centers"].shape[0] != n or values["velocities"].shape[0] != n \
                or values["radii"].size != n:
            raise ValueError(f"the program has {n} obstacle slots; got "
                             f"{values['centers'].shape[0]} centres, "
                             f"{values['velocities'].shape[0]} velocities, "
                             f"{values['radii'].size} radii")
        p = np.empty(self.size)
        for name, where in self.slices.items():
            value = np.asarray(values[name], dtype=float)
            if value.size != where.stop - where.start:
                raise ValueError(f"{name} must have shape {self.shapes[name]}, got "
                                 f"{value.shape}")
            p[where] = value.reshape(-1)
        return p

    def unpack(self, p) -> dict[str, np.ndarray]:
        """The fields of a parameter vector p (copies, in their shapes).

        Raises
        ------
        ValueError
            When p does not have :attr:`size` entries.
        """
        p = np.asarray(p, dtype=float).reshape(-1)
        if p.size != self.size:
            raise ValueError(f"a parameter vector of this layout has {self.size} entries, "
                             f"got {p.size}")
        shapes = self.shapes
        return {name: p[where].reshape(shapes[name]).copy()
                for name, where in self.slices.items()}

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
