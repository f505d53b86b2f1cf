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
           "obstacle_slots", "approach_parameters"]

_FAR = 1.0e3  # m: where unused obstacle slots are parked, far beyond any horizon's reach

PARAMETER_FIELDS: tuple[str, ...] = ("state", "goal", "start", "centers", "velocities", "radii",
                                     "approach", "normalisers")
"""The per-step data of the NMPC program, in the order they sit in its parameter vector p."""


@dataclass(frozen=True, slots=True)
class ParameterLayout:
    """Where each per-step datum sits in the NMPC program's parameter vector p.

    With n obstacle slots and k normalisers, p is, in order (:data:`PARAMETER_FIELDS`)::

        state (5: x, y, θ, v, ω) | goal (2) | start (2) | centers (n, 2) | velocities (n, 2)
        | radii (n) | approach (2: blend a ∈ [0, 1], speed cap, m/s) | normalisers (k)

    ``approach`` is the goal approach of the program's ``approach_radius`` (a = 0 and the cap
    unused far from the goal; :func:`approach_parameters`). ``normalisers`` are the step's
    eq. 12-14 denominators, the window sums S of :data:`formulations.costs.NORMALISED_TERMS`
    over the admissible samples (:func:`formulations.costs.window_sums`); k = 4 for the
    ``"window"`` objective form, 0 (the field is empty) otherwise.

    2-D fields are stored row by row (centre 0's x, y, then centre 1's, ...). The program's
    builder reads its symbols through :attr:`slices`, and :meth:`pack` / :meth:`unpack` write
    and read numeric vectors, so the layout is written down once.

    Parameters
    ----------
    max_obstacles : int
        Obstacle slots n (≥ 0).
    n_normalisers : int or None
        k (0 or 4), the length of the ``normalisers`` field; None means 0.

    Examples
    --------
    >>> layout = ParameterLayout(1)
    >>> layout.size, layout.slices["centers"]
    (16, slice(9, 11, None))
    >>> p = layout.pack([0, 0, 0, 0, 0], [5, 0], [0, 0], [[2, 1]], [[0, 0]], [0.5])
    >>> layout.unpack(p)["centers"].tolist()
    [[2.0, 1.0]]
    """

    max_obstacles: int
    n_normalisers: int | None = None

    def __post_init__(self) -> None:
        if self.n_normalisers is None:
            object.__setattr__(self, "n_normalisers", 0)
        for name in ("max_obstacles", "n_normalisers"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {n!r}")
            object.__setattr__(self, name, int(n))

    @property
    def shapes(self) -> dict[str, tuple[int, ...]]:
        """Shape of every field, in order."""
        n = self.max_obstacles
        return {"state": (5,), "goal": (2,), "start": (2,), "centers": (n, 2),
                "velocities": (n, 2), "radii": (n,), "approach": (2,),
                "normalisers": (self.n_normalisers,)}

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
        """Length of p: 11 + 5·n + k."""
        return 11 + 5 * self.max_obstacles + self.n_normalisers

    def pack(self, state, goal, start, centers=(), velocities=(), radii=(),
             approach=(0.0, _FAR), normalisers=()) -> np.ndarray:
        """p from the per-step data; the obstacles must fill exactly ``max_obstacles`` slots
        (see :func:`obstacle_slots`); ``approach`` off (a = 0, no cap) unless given;
        ``normalisers`` the k entries (a mapping by :data:`~formulations.costs.NORMALISED_TERMS`
        key, or a sequence in that order).

        Raises
        ------
        ValueError
            When a field has the wrong number of entries.
        """
        n = self.max_obstacles
        values = {"state": state, "goal": goal, "start": start,
                  "centers": np.asarray(centers, dtype=float).reshape(-1, 2),
                  "velocities": np.asarray(velocities, dtype=float).reshape(-1, 2),
                  "radii": np.asarray(radii, dtype=float).reshape(-1),
                  "approach": np.asarray(approach, dtype=float).reshape(-1),
                  "normalisers": _normaliser_vector(normalisers)}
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


def _normaliser_vector(normalisers) -> np.ndarray:
    from .costs import NORMALISED_TERMS

    if isinstance(normalisers, dict) or hasattr(normalisers, "keys"):
        return np.array([normalisers[key] for key in NORMALISED_TERMS], dtype=float)
    return np.asarray(normalisers, dtype=float).reshape(-1)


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


def approach_parameters(pose, goal, v_max: float, radius: float | None) -> tuple[float, float]:
    """The NMPC's goal-approach parameters (a, cap), the counterpart of the window search's
    ``approach_radius`` (:func:`formulations.search.approach_window`).

    With d₀ the distance from ``pose`` to ``goal`` and R = ``radius``: inside R, a = 1 (the
    objective drops the heading-like and velocity rewards and keeps clearance and progress,
    the goal critic) and cap = v_max·d₀/R (the speed bound of every stage); outside R or with
    ``radius=None``, a = 0 and the cap is not binding.

    Examples
    --------
    >>> approach_parameters([0.0, 0.0, 0.0], [0.5, 0.0], 1.0, 1.0)
    (1.0, 0.5)
    >>> approach_parameters([0.0, 0.0, 0.0], [5.0, 0.0], 1.0, 1.0)
    (0.0, 1000.0)
    """
    if radius is None:
        return 0.0, _FAR
    d0 = float(np.hypot(float(goal[0]) - float(pose[0]), float(goal[1]) - float(pose[1])))
    if d0 >= radius:
        return 0.0, _FAR
    return 1.0, v_max * d0 / radius
