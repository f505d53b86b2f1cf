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

__all__ = ["PARAMETER_FIELDS", "SLOT_ASSIGNMENTS", "ParameterLayout", "predict_obstacles",
           "obstacle_reach_gaps", "obstacle_slots", "stage_obstacle_slots", "wall_reach_gaps",
           "stage_wall_rows", "predicted_path", "approach_parameters"]

_FAR = 1.0e3  # m: where unused obstacle slots are parked, far beyond any horizon's reach

PARAMETER_FIELDS: tuple[str, ...] = ("state", "goal", "start", "centers", "velocities", "radii",
                                     "approach", "normalisers", "walls")
"""The per-step data of the NMPC program, in the order they sit in its parameter vector p."""

SLOT_ASSIGNMENTS: tuple[str, ...] = ("nearest", "per_stage")
"""How the NMPC's obstacle slots are filled (:class:`~formulations.nmpc_spec.NmpcSettings`
``slot_assignment``): one set of slots for the whole horizon, nearest to the current position
first (:func:`obstacle_slots`), or one set per stage, nearest to the warm-start path's pose at
that stage (:func:`stage_obstacle_slots`)."""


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

    With ``per_stage=True`` (per-stage slot assignment, :func:`stage_obstacle_slots`) every
    stage k = 0 … N has its own n slots and the obstacle fields are instead::

        centers (S, n, 2): stage k's obstacles at t_k (already predicted) | velocities (0)
        | radii (S, n)

    with S = ``n_stages`` = N + 1, so the program needs no prediction of its own. With w wall
    slots the vector ends with ``walls (S, w, 3)``: per stage, w half-plane rows
    (n_x, n_y, b) whose gap is n·p − b, m (:func:`stage_wall_rows`); absent (size 0) when
    w = 0, so a wall-less program's layout is the one without walls.

    Multi-dimensional fields are stored in C order (centre 0's x, y, then centre 1's, ...;
    stage by stage). The program's builder reads its symbols through :attr:`slices`, and
    :meth:`pack` / :meth:`unpack` write and read numeric vectors, so the layout is written
    down once.

    Parameters
    ----------
    max_obstacles : int
        Obstacle slots n (≥ 0), per stage with ``per_stage``.
    n_normalisers : int or None
        k (0 or 4), the length of the ``normalisers`` field; None means 0.
    n_stages : int or None
        S = N + 1, the number of stages of the per-stage fields; needed (≥ 1) with
        ``per_stage`` or ``n_walls`` > 0.
    n_walls : int or None
        Wall slots w per stage (≥ 0); None means 0.
    per_stage : bool or None
        Obstacle slots per stage (True) or one set for the whole horizon (False, None).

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
    n_stages: int | None = None
    n_walls: int | None = None
    per_stage: bool | None = None

    def __post_init__(self) -> None:
        for name, value in (("n_normalisers", 0), ("n_walls", 0), ("per_stage", False)):
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        for name in ("max_obstacles", "n_normalisers", "n_walls"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {n!r}")
            object.__setattr__(self, name, int(n))
        if not isinstance(self.per_stage, (bool, np.bool_)):
            raise ValueError(f"per_stage must be a bool, got {self.per_stage!r}")
        object.__setattr__(self, "per_stage", bool(self.per_stage))
        if self.per_stage or self.n_walls:
            n = self.n_stages
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ValueError(f"n_stages must be an integer >= 1 with per-stage slots or "
                                 f"wall slots, got {n!r}")
            object.__setattr__(self, "n_stages", int(n))

    @property
    def shapes(self) -> dict[str, tuple[int, ...]]:
        """Shape of every field, in order."""
        n = self.max_obstacles
        if self.per_stage:
            obstacles = {"centers": (self.n_stages, n, 2), "velocities": (0,),
                         "radii": (self.n_stages, n)}
        else:
            obstacles = {"centers": (n, 2), "velocities": (n, 2), "radii": (n,)}
        walls = (self.n_stages, self.n_walls, 3) if self.n_walls else (0,)
        return {"state": (5,), "goal": (2,), "start": (2,), **obstacles, "approach": (2,),
                "normalisers": (self.n_normalisers,), "walls": walls}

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
        """Length of p: 11 + 5·n + k (+ 3·S·w), or 11 + 3·S·n + k (+ 3·S·w) per stage."""
        return sum(math.prod(shape) for shape in self.shapes.values())

    def pack(self, state, goal, start, centers=(), velocities=(), radii=(),
             approach=(0.0, _FAR), normalisers=(), walls=()) -> np.ndarray:
        """p from the per-step data; the obstacles must fill exactly ``max_obstacles`` slots
        (see :func:`obstacle_slots`, or :func:`stage_obstacle_slots` per stage, then
        ``velocities`` is empty); ``approach`` off (a = 0, no cap) unless given;
        ``normalisers`` the k entries (a mapping by :data:`~formulations.costs.NORMALISED_TERMS`
        key, or a sequence in that order); ``walls`` the (S, w, 3) rows of
        :func:`stage_wall_rows` (empty without wall slots).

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
                  "normalisers": _normaliser_vector(normalisers),
                  "walls": np.asarray(walls, dtype=float).reshape(-1)}
        stages = self.n_stages if self.per_stage else 1
        if values["centers"].shape[0] != n * stages or values["radii"].size != n * stages \
                or values["velocities"].shape[0] != (0 if self.per_stage else n):
            raise ValueError(f"the program has {n} obstacle slots"
                             f"{f' at each of {stages} stages' if self.per_stage else ''}; got "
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


def predicted_path(state, n_steps: int, dt: float, integrator: str, v_min: float, v_max: float,
                   linear_accel: float, commands=None) -> np.ndarray:
    """The path the per-stage slots are chosen along: positions (N + 1, 2) at t_k = k·dt.

    With ``commands`` (N, 2), the warm start (the previous plan shifted one step, its last
    command repeated) rolled out from the current state; without (a cold start), the current
    turn rate held while the speed grows at the acceleration limit to v_max, a straight or
    current-command rollout that also covers a robot at rest (which would otherwise predict
    standing still and choose the slots around its current position only).
    """
    from .dynamics import rollout_sequence

    state = np.asarray(state, dtype=float).reshape(-1)
    if commands is None:
        k = np.arange(1, n_steps + 1)
        v = np.clip(state[3] + linear_accel * dt * k, v_min, v_max)
        commands = np.column_stack((v, np.full(n_steps, state[4])))
    poses = rollout_sequence(state[:3], np.asarray(commands, dtype=float), dt, integrator)
    return poses[:, :2]


def stage_obstacle_slots(path, centers, velocities, radii, n_slots: int, dt: float,
                         robot_radius: float = 0.0, prediction: str = "static", *,
                         candidates=None):
    """Per-stage obstacle slots: at each stage k, the ``n_slots`` obstacles nearest the
    predicted pose at that stage, obstacles moved to where they are predicted at t_k.

    With S = len(path) stages (k = 0 … S − 1, t_k = k·dt), c_kj the centre of obstacle j at
    t_k (:func:`predict_obstacles`) and d_kj = ‖path_k − c_kj‖ − r_j − r_robot, stage k's
    slots hold the obstacles of the n smallest d_kj among ``candidates`` (a boolean mask, all
    by default; with :func:`obstacle_reach_gaps` below the influence distance, the culling is
    exact as in :func:`obstacle_slots`). One argpartition over the (S, M) distances: no loop
    over stages or obstacles. Slots left over (fewer candidates than slots) hold motionless
    discs of radius 1 m parked 1 km away.

    Returns
    -------
    stage_centers : numpy.ndarray, shape (S, n, 2)
        The slots' centres at t_k (the program's per-stage ``centers``).
    stage_radii : numpy.ndarray, shape (S, n)
    chosen : numpy.ndarray of int, shape (S, n)
        The obstacle of each slot (−1 for a parked one); in no particular order in a stage.
    dropped : int
        Candidates that no stage chose (0: every stage sees every candidate).
    """
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    n_stages, n_obs = path.shape[0], radii.size
    mask = np.ones(n_obs, dtype=bool) if candidates is None \
        else np.asarray(candidates, dtype=bool).reshape(-1)
    moved = predict_obstacles(centers, velocities, n_stages - 1, dt, prediction)  # (S, M, 2)
    gaps = surface_distance(path, moved, radii, robot_radius)                     # (S, M)
    gaps = np.where(mask[None, :], gaps, np.inf)
    if n_obs > n_slots:
        chosen = np.argpartition(gaps, n_slots - 1, axis=1)[:, :n_slots] if n_slots \
            else np.zeros((n_stages, 0), dtype=int)
    else:
        chosen = np.broadcast_to(np.arange(n_obs), (n_stages, n_obs))
    key = np.take_along_axis(gaps, chosen, axis=1)
    real = np.isfinite(key)
    chosen = np.where(real, chosen, -1)
    pad = n_slots - chosen.shape[1]
    if pad:
        chosen = np.hstack((chosen, np.full((n_stages, pad), -1)))
        real = np.hstack((real, np.zeros((n_stages, pad), dtype=bool)))
    index = np.maximum(chosen, 0)
    stage = np.arange(n_stages)[:, None]
    far = path[0] + _FAR
    if n_obs:
        stage_centers = np.where(real[..., None], moved[stage, index], far)
        stage_radii = np.where(real, radii[index], 1.0)
    else:
        stage_centers = np.broadcast_to(far, (n_stages, n_slots, 2)).copy()
        stage_radii = np.ones((n_stages, n_slots))
    seen = np.zeros(n_obs, dtype=bool)
    seen[chosen[real]] = True
    return stage_centers, stage_radii, chosen, int(np.count_nonzero(mask & ~seen))


def wall_reach_gaps(position, walls, spec) -> np.ndarray:
    """Lower bound, over every state the program can predict, of each wall's gap:
    dist(p, wall) − r_robot − T·|v|_max, m, shape (m,). A wall with a gap of at least
    ``spec.influence_distance`` cannot touch any constraint or the clearance term (the
    counterpart of :func:`obstacle_reach_gaps`; walls do not move)."""
    from .walls import point_segment_distance

    walls = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
    if walls.shape[0] == 0:
        return np.zeros(0)
    dist = point_segment_distance(np.asarray(position, dtype=float)[:2], walls)
    return dist - spec.robot_radius - spec.horizon * spec.max_speed


def _segments_cross(p, q, a, b) -> np.ndarray:
    """Whether segment p-q crosses segment a-b (proper or touching), broadcast."""
    def orient(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) \
            - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    return (d1 * d2 <= 0) & (d3 * d4 <= 0) & ~((d1 == 0) & (d2 == 0))


def stage_wall_rows(path, walls, n_slots: int, robot_radius: float = 0.0, *, candidates=None):
    """Per-stage wall slots as half-plane rows chosen from the predicted path.

    At each stage k the ``n_slots`` walls nearest the predicted position path_k take the
    slots. Wall j's row separates the wall from path_k: with q the point of the segment
    nearest path_k and n = (path_k − q)/‖path_k − q‖, every point c of the segment has
    n·(c − q) ≤ 0 (q is a projection onto a convex set), so ``n·x − (n·q + r_robot)`` is a
    lower bound of the disc's surface distance to the wall at any position x, exact at
    x = path_k. The program's rows are linear in the position (the NMPC's "linear
    constraints" of issue 12 item 6) and enter like the obstacles' distances: m ≤ gap and
    the terminal braking row, with the same slack. A path that has crossed the wall an odd
    number of times up to stage k (it went through it) gets the wall's own line as the row
    instead, facing the side the robot is on now, so the row pushes it back to that side;
    likewise where path_k lies on the wall.

    Parameters
    ----------
    path : array_like, shape (S, 2)
        Predicted positions, path[0] the current one.
    walls : array_like, shape (m, 2, 2)
    n_slots : int
    robot_radius : float
    candidates : array_like of bool, shape (m,), optional
        Walls that may take a slot (e.g. :func:`wall_reach_gaps` below the influence
        distance); all by default.

    Returns
    -------
    rows : numpy.ndarray, shape (S, n_slots, 3)
        (n_x, n_y, b) per slot, gap n·x − b; unused slots are (0, 0, −1000): a gap of 1 km.
    chosen : numpy.ndarray of int, shape (S, n_slots)
        The wall of each slot, −1 when unused.
    dropped : int
        Candidate walls no stage chose.
    """
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    walls = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
    n_stages, n_walls = path.shape[0], walls.shape[0]
    mask = np.ones(n_walls, dtype=bool) if candidates is None \
        else np.asarray(candidates, dtype=bool).reshape(-1)
    a, d = walls[:, 0], walls[:, 1] - walls[:, 0]                        # (m, 2)
    rel = path[:, None, :] - a                                           # (S, m, 2)
    t = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
    foot = a + t[..., None] * d                                          # (S, m, 2)
    e = path[:, None, :] - foot
    dist = np.hypot(e[..., 0], e[..., 1])
    # the wall's line, facing the current position (left normal where it lies on the line)
    length = np.hypot(d[:, 0], d[:, 1])
    left = np.column_stack((-d[:, 1], d[:, 0])) / length[:, None]        # (m, 2)
    side = np.where(((path[0] - a) * left).sum(-1) < 0, -1.0, 1.0)
    line_normal = left * side[:, None]
    crossed = _segments_cross(path[:-1, None, :], path[1:, None, :], a, walls[:, 1])
    odd = np.vstack((np.zeros((1, n_walls), dtype=bool),
                     np.cumsum(crossed, axis=0) % 2 == 1))               # (S, m)
    use_line = odd | (dist < 1e-9)
    with np.errstate(invalid="ignore", divide="ignore"):
        normal = np.where(use_line[..., None], line_normal, e / dist[..., None])
    anchor = np.where(use_line[..., None], a, foot)
    offset = (normal * anchor).sum(-1) + robot_radius
    key = np.where(mask[None, :], dist, np.inf)
    if n_walls > n_slots:
        chosen = np.argpartition(key, n_slots - 1, axis=1)[:, :n_slots] if n_slots \
            else np.zeros((n_stages, 0), dtype=int)
    else:
        chosen = np.broadcast_to(np.arange(n_walls), (n_stages, n_walls))
    real = np.isfinite(np.take_along_axis(key, chosen, axis=1))
    chosen = np.where(real, chosen, -1)
    pad = n_slots - chosen.shape[1]
    if pad:
        chosen = np.hstack((chosen, np.full((n_stages, pad), -1)))
        real = np.hstack((real, np.zeros((n_stages, pad), dtype=bool)))
    rows = np.zeros((n_stages, n_slots, 3))
    rows[..., 2] = -_FAR
    if n_walls:
        index = np.maximum(chosen, 0)
        stage = np.arange(n_stages)[:, None]
        table = np.concatenate((normal, offset[..., None]), axis=-1)     # (S, m, 3)
        rows = np.where(real[..., None], table[stage, index], rows)
    seen = np.zeros(n_walls, dtype=bool)
    seen[chosen[real]] = True
    return rows, chosen, int(np.count_nonzero(mask & ~seen))
