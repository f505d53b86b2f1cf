"""Circular obstacles, static or moving, that answer "where am I at time t" for many times.

Four kinds, all discs of a fixed radius:

- :class:`StaticObstacle`: a fixed centre.
- :class:`LinearObstacle`: constant velocity along a straight line for ever (it leaves the map),
  the obstacles of the classic DWA sample program.
- :class:`BouncingObstacle`: constant velocity, reflecting elastically off an axis-aligned box
  (the map bounds) so that the whole disc stays inside it.
- :class:`WaypointObstacle`: constant speed around a closed polyline of waypoints.

:class:`ObstacleField` holds any mix of them and evaluates all positions and velocities for a
batch of times at once, vectorised within each kind (no Python loop over obstacles or times).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from .errors import ConfigurationError
from .validation import WORKSPACE_LIMIT, require_in_workspace, require_number

__all__ = [
    "Obstacle",
    "StaticObstacle",
    "LinearObstacle",
    "BouncingObstacle",
    "WaypointObstacle",
    "ObstacleField",
    "obstacle_from_dict",
    "register_obstacle_kind",
]


def _pair(name: str, value) -> tuple[float, float]:
    try:
        x, y = (float(c) for c in value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a pair of numbers (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigurationError(f"{name} must be finite, got {value!r}")
    require_in_workspace(name, (x, y))
    return x, y


def _radius(value) -> float:
    # hi: an infinite radius passed the "> 0" check and only failed inside simulate
    return require_number("radius", value, lo=0.0, lo_open=True, hi=WORKSPACE_LIMIT)


def _times(t) -> np.ndarray:
    return np.atleast_1d(np.asarray(t, dtype=float))


def _triangle(p0, v, lo, hi, t):
    """Position and velocity of a point bouncing in [lo, hi] (broadcast over everything)."""
    width = hi - lo
    span = np.where(width > 0, width, 1.0)
    u = np.mod(p0 - lo + v * t, 2 * span)
    forward = u <= span
    pos = np.where(width > 0, lo + np.where(forward, u, 2 * span - u), lo)
    vel = np.where(width > 0, np.where(forward, v, -v), 0.0)
    return pos, vel


class Obstacle:
    """Interface shared by every obstacle kind (a disc of ``radius`` metres)."""

    radius: float
    kind: str = "obstacle"

    def positions(self, t) -> np.ndarray:
        """Centres at the times ``t`` (s), shape (len(t), 2)."""
        return ObstacleField([self]).positions(t)[:, 0]

    def velocities(self, t) -> np.ndarray:
        """Velocities at the times ``t`` (s), shape (len(t), 2)."""
        return ObstacleField([self]).velocities(t)[:, 0]

    @property
    def is_moving(self) -> bool:
        return True

    def to_dict(self) -> dict:  # pragma: no cover - overridden
        raise NotImplementedError


@dataclass(frozen=True, slots=True)
class StaticObstacle(Obstacle):
    """A disc that never moves.

    Parameters
    ----------
    center : (float, float)
        Centre, m.
    radius : float
        Radius, m, in (0, WORKSPACE_LIMIT] (finite: an infinite disc is rejected here).
    """

    center: tuple[float, float]
    radius: float = 0.5
    kind: str = field(default="static", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair("center", self.center))
        _radius(self.radius)

    @property
    def is_moving(self) -> bool:
        return False

    def to_dict(self) -> dict:
        return {"kind": self.kind, "center": list(self.center), "radius": self.radius}


@dataclass(frozen=True, slots=True)
class LinearObstacle(Obstacle):
    """A disc moving at constant velocity along a straight line, without bounds: the centre at
    time t is ``center + velocity·t`` for every t, so it leaves any map it starts in.

    Parameters
    ----------
    center : (float, float)
        Centre at t = 0, m.
    velocity : (float, float)
        Constant velocity, m/s.
    radius : float
        Radius, m (> 0).

    Examples
    --------
    >>> LinearObstacle((1.0, 2.0), (0.5, 0.0), 0.5).positions([0.0, 30.0]).tolist()
    [[1.0, 2.0], [16.0, 2.0]]
    """

    center: tuple[float, float]
    velocity: tuple[float, float]
    radius: float = 0.5
    kind: str = field(default="linear", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair("center", self.center))
        object.__setattr__(self, "velocity", _pair("velocity", self.velocity))
        object.__setattr__(self, "radius", _radius(self.radius))

    @property
    def is_moving(self) -> bool:
        return self.velocity != (0.0, 0.0)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "center": list(self.center), "velocity": list(self.velocity),
                "radius": self.radius}


@dataclass(frozen=True, slots=True)
class BouncingObstacle(Obstacle):
    """A disc moving at constant velocity, reflecting off the sides of ``bounds``.

    Parameters
    ----------
    center : (float, float)
        Centre at t = 0, m; must keep the disc inside ``bounds``.
    velocity : (float, float)
        Velocity at t = 0, m/s.
    radius : float
        Radius, m, in (0, WORKSPACE_LIMIT] (finite: an infinite disc is rejected here).
    bounds : (xmin, xmax, ymin, ymax)
        Box the whole disc stays in, m.
    """

    center: tuple[float, float]
    velocity: tuple[float, float]
    radius: float
    bounds: tuple[float, float, float, float]
    kind: str = field(default="bouncing", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair("center", self.center))
        object.__setattr__(self, "velocity", _pair("velocity", self.velocity))
        _radius(self.radius)
        try:
            b = tuple(float(c) for c in self.bounds)
        except (TypeError, ValueError):
            b = ()
        if len(b) != 4:  # an explicit check: asserts vanish under python -O
            raise ConfigurationError(
                f"bounds must be (xmin, xmax, ymin, ymax), got {self.bounds!r}")
        require_in_workspace("bounds", b)
        object.__setattr__(self, "bounds", b)
        xmin, xmax, ymin, ymax = b
        r = self.radius
        (cx, cy) = self.center
        if not (xmin + r <= cx <= xmax - r and ymin + r <= cy <= ymax - r):
            raise ConfigurationError(
                f"center {self.center} with radius {r} must lie inside bounds {b}")

    @property
    def is_moving(self) -> bool:
        return self.velocity != (0.0, 0.0)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "center": list(self.center), "velocity": list(self.velocity),
                "radius": self.radius, "bounds": list(self.bounds)}


@dataclass(frozen=True, slots=True)
class WaypointObstacle(Obstacle):
    """A disc moving at constant speed around a closed loop of waypoints.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        At least two distinct points; the loop closes from the last back to the first.
    speed : float
        Speed along the loop, m/s (≥ 0).
    radius : float
        Radius, m, in (0, WORKSPACE_LIMIT] (finite: an infinite disc is rejected here).
    phase : float
        Arc length along the loop at t = 0, m (≥ 0).
    """

    waypoints: tuple[tuple[float, float], ...]
    speed: float
    radius: float = 0.5
    phase: float = 0.0
    kind: str = field(default="waypoints", init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            pts = tuple(_pair(f"waypoints[{i}]", p) for i, p in enumerate(self.waypoints))
        except TypeError:
            raise ConfigurationError(f"waypoints must be a list of (x, y), got {self.waypoints!r}") from None
        if len(pts) < 2:
            raise ConfigurationError(f"waypoints must hold at least 2 points, got {len(pts)}")
        object.__setattr__(self, "waypoints", pts)
        require_number("speed", self.speed, lo=0.0, hi=WORKSPACE_LIMIT)
        _radius(self.radius)
        require_number("phase", self.phase, lo=0.0, hi=WORKSPACE_LIMIT)
        if self.perimeter <= 0:
            raise ConfigurationError("waypoints must not all coincide (the loop has zero length)")

    @property
    def perimeter(self) -> float:
        p = np.asarray(self.waypoints)
        return float(np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).sum())

    @property
    def is_moving(self) -> bool:
        return self.speed > 0

    def to_dict(self) -> dict:
        return {"kind": self.kind, "waypoints": [list(p) for p in self.waypoints],
                "speed": self.speed, "radius": self.radius, "phase": self.phase}


_KINDS = {"static": StaticObstacle, "linear": LinearObstacle, "bouncing": BouncingObstacle,
          "waypoints": WaypointObstacle}
_BUILTIN = tuple(_KINDS.values())


def register_obstacle_kind(cls: type) -> type:
    """Make an obstacle kind defined in another module usable in an :class:`ObstacleField` and
    in scenario files (usable as a class decorator).

    ``cls`` must subclass :class:`Obstacle`, be a dataclass whose ``kind`` field defaults to a
    new name, and provide ``batch_state(members, t) -> (positions, velocities)``, a classmethod
    returning arrays of shape (len(t), len(members), 2) vectorised over its instances.
    """
    if not (isinstance(cls, type) and issubclass(cls, Obstacle) and hasattr(cls, "batch_state")):
        raise ConfigurationError(f"{cls!r} must subclass Obstacle and define batch_state")
    kind = cls.__dataclass_fields__["kind"].default
    if kind in _KINDS:
        raise ConfigurationError(f"an obstacle kind named {kind!r} is already registered")
    _KINDS[kind] = cls
    return cls


def obstacle_from_dict(data: dict) -> Obstacle:
    """Build an obstacle from :meth:`Obstacle.to_dict` output (raises on unknown kinds/fields)."""
    if not isinstance(data, dict):
        raise ConfigurationError(f"an obstacle must be a table of fields, got {data!r}")
    data = dict(data)
    kind = data.pop("kind", "static")
    if kind not in _KINDS:
        raise ConfigurationError(f"obstacle kind must be one of {tuple(_KINDS)}, got {kind!r}")
    cls = _KINDS[kind]
    allowed = {f for f in cls.__dataclass_fields__ if f != "kind"}
    unknown = set(data) - allowed
    if unknown:
        raise ConfigurationError(
            f"unknown field(s) {sorted(unknown)} for a {kind} obstacle; valid: {sorted(allowed)}")
    try:
        return cls(**data)
    except TypeError as exc:
        raise ConfigurationError(f"{kind} obstacle: {exc}") from None


class ObstacleField:
    """An immutable collection of obstacles evaluated together.

    Parameters
    ----------
    obstacles : iterable of Obstacle

    Examples
    --------
    >>> f = ObstacleField([StaticObstacle((1, 2), 0.5),
    ...                    BouncingObstacle((5, 5), (1, 0), 0.5, (0, 10, 0, 10))])
    >>> f.positions([0.0, 5.0]).shape
    (2, 2, 2)
    >>> f.positions([5.0])[0, 1].tolist()  # 4.5 m to the wall at x = 9.5, back 0.5 m
    [9.0, 5.0]
    """

    __slots__ = ("_obstacles", "_radii", "_groups")

    def __init__(self, obstacles: Iterable[Obstacle] = ()):
        obs = tuple(obstacles)
        for i, o in enumerate(obs):
            if not isinstance(o, Obstacle):
                raise ConfigurationError(f"obstacles[{i}] must be an Obstacle, got {o!r}")
        self._obstacles = obs
        self._radii = np.array([o.radius for o in obs], dtype=float)
        self._radii.setflags(write=False)
        self._groups = self._build_groups(obs)

    @staticmethod
    def _build_groups(obs: Sequence[Obstacle]) -> dict:
        groups: dict = {}
        idx = [i for i, o in enumerate(obs) if isinstance(o, StaticObstacle)]
        if idx:
            groups["static"] = (np.array(idx), np.array([obs[i].center for i in idx]))
        idx = [i for i, o in enumerate(obs) if isinstance(o, LinearObstacle)]
        if idx:
            groups["linear"] = (np.array(idx), np.array([obs[i].center for i in idx]),
                                np.array([obs[i].velocity for i in idx]))
        idx = [i for i, o in enumerate(obs) if isinstance(o, BouncingObstacle)]
        if idx:
            c = np.array([obs[i].center for i in idx])
            v = np.array([obs[i].velocity for i in idx])
            r = np.array([obs[i].radius for i in idx])[:, None]
            b = np.array([obs[i].bounds for i in idx])
            lo = np.stack((b[:, 0], b[:, 2]), axis=1) + r
            hi = np.stack((b[:, 1], b[:, 3]), axis=1) - r
            groups["bouncing"] = (np.array(idx), c, v, lo, hi)
        idx = [i for i, o in enumerate(obs) if isinstance(o, WaypointObstacle)]
        if idx:
            m = max(len(obs[i].waypoints) for i in idx)
            # Pad every loop to m + 1 vertices (closed); padded segments have zero length.
            verts = np.zeros((len(idx), m + 1, 2))
            for j, i in enumerate(idx):
                p = np.asarray(obs[i].waypoints)
                closed = np.vstack((p, p[:1]))
                verts[j, : len(closed)] = closed
                verts[j, len(closed):] = p[0]
            seg = np.diff(verts, axis=1)
            seg_len = np.linalg.norm(seg, axis=2)
            cum = np.concatenate((np.zeros((len(idx), 1)), np.cumsum(seg_len, axis=1)), axis=1)
            speed = np.array([obs[i].speed for i in idx])
            phase = np.array([obs[i].phase for i in idx])
            groups["waypoints"] = (np.array(idx), verts, seg, seg_len, cum, speed, phase)
        # Kinds added by register_obstacle_kind, keyed by class: each evaluates its members.
        for cls in {type(o) for o in obs if not isinstance(o, _BUILTIN)}:
            if not hasattr(cls, "batch_state"):
                raise ConfigurationError(f"obstacle kind {cls.__name__} has no batch_state")
            idx = [i for i, o in enumerate(obs) if type(o) is cls]
            groups[cls] = (np.array(idx), tuple(obs[i] for i in idx))
        return groups

    # -- container protocol -------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._obstacles)

    def __iter__(self):
        return iter(self._obstacles)

    def __getitem__(self, i):
        return self._obstacles[i]

    def __eq__(self, other) -> bool:
        return isinstance(other, ObstacleField) and self._obstacles == other._obstacles

    def __hash__(self) -> int:
        return hash(self._obstacles)

    def __repr__(self) -> str:
        return f"ObstacleField({list(self._obstacles)!r})"

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._obstacles

    @property
    def radii(self) -> np.ndarray:
        """Radii, shape (n,), m."""
        return self._radii

    @property
    def moving_mask(self) -> np.ndarray:
        """True for obstacles that move, shape (n,)."""
        return np.array([o.is_moving for o in self._obstacles], dtype=bool)

    # -- kinematics ---------------------------------------------------------------------
    def state(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Centres and velocities at the times ``t``: two arrays of shape (len(t), n, 2)."""
        t = _times(t)
        pos = np.zeros((t.size, len(self), 2))
        vel = np.zeros((t.size, len(self), 2))
        g = self._groups
        if "static" in g:
            idx, c = g["static"]
            pos[:, idx] = c[None]
        if "linear" in g:
            idx, c, v = g["linear"]
            pos[:, idx] = c[None] + v[None] * t[:, None, None]
            vel[:, idx] = v[None]
        if "bouncing" in g:
            idx, c, v, lo, hi = g["bouncing"]
            p, w = _triangle(c[None], v[None], lo[None], hi[None], t[:, None, None])
            pos[:, idx], vel[:, idx] = p, w
        if "waypoints" in g:
            idx, verts, seg, seg_len, cum, speed, phase = g["waypoints"]
            perim = cum[:, -1]
            s = np.mod(phase[None] + speed[None] * t[:, None], perim[None])      # (T, k)
            # Segment j holds cum[j] <= s < cum[j+1]; zero-length padding is never chosen.
            j = (s[..., None] >= cum[None, :, 1:]).sum(axis=-1)                  # (T, k)
            j = np.minimum(j, seg.shape[1] - 1)
            k = np.arange(len(idx))[None, :]
            L = seg_len[k, j]
            frac = np.where(L > 0, (s - cum[k, j]) / np.where(L > 0, L, 1.0), 0.0)
            d = seg[k, j]
            pos[:, idx] = verts[k, j] + frac[..., None] * d
            unit = np.where(L[..., None] > 0, d / np.where(L > 0, L, 1.0)[..., None], 0.0)
            vel[:, idx] = unit * speed[None, :, None]
        for cls in (key for key in g if isinstance(key, type)):
            idx, members = g[cls]
            pos[:, idx], vel[:, idx] = cls.batch_state(members, t)
        return pos, vel

    def positions(self, t) -> np.ndarray:
        """Centres at the times ``t`` (s), shape (len(t), n, 2)."""
        return self.state(t)[0]

    def velocities(self, t) -> np.ndarray:
        """Velocities at the times ``t`` (s), shape (len(t), n, 2)."""
        return self.state(t)[1]

    def to_list(self) -> list[dict]:
        return [o.to_dict() for o in self._obstacles]

    @classmethod
    def from_list(cls, items: Iterable[dict]) -> "ObstacleField":
        return cls(obstacle_from_dict(d) for d in items)
