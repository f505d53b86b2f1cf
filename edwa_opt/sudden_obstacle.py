"""An obstacle that appears at a set time: at rest until ``appear_time``, then rolling in a
straight line at constant speed to ``end``, where it stops (the paper's Section 5 basketball).

It is an ordinary obstacle kind (``kind = "sudden"``), registered with
:func:`edwa_opt.obstacles.register_obstacle_kind`, so an :class:`~edwa_opt.obstacles.ObstacleField`
evaluates it vectorised with the others and scenario files round-trip it once this module is
imported. Hidden at rest behind a wall until it starts, it "appears suddenly" to a range sensor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .obstacles import Obstacle, _pair, register_obstacle_kind
from .errors import ConfigurationError
from .validation import require_number

__all__ = ["SuddenObstacle"]


@register_obstacle_kind
@dataclass(frozen=True, slots=True)
class SuddenObstacle(Obstacle):
    """A disc at rest at ``start`` until ``appear_time``, then moving at ``speed`` straight to
    ``end``, where it stays.

    Parameters
    ----------
    start, end : (float, float)
        Rest positions before and after the run, m (distinct).
    speed : float
        Speed during the run, m/s (> 0).
    appear_time : float
        When the run starts, s (≥ 0).
    radius : float
        Radius, m (> 0).

    Examples
    --------
    >>> ball = SuddenObstacle((0, 0), (2, 0), speed=1.0, appear_time=1.0, radius=0.1)
    >>> ball.positions([0.0, 1.5, 5.0]).tolist()
    [[0.0, 0.0], [0.5, 0.0], [2.0, 0.0]]
    """

    start: tuple[float, float]
    end: tuple[float, float]
    speed: float
    appear_time: float = 0.0
    radius: float = 0.12
    kind: str = field(default="sudden", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _pair("start", self.start))
        object.__setattr__(self, "end", _pair("end", self.end))
        require_number("speed", self.speed, lo=0.0, lo_open=True)
        require_number("appear_time", self.appear_time, lo=0.0)
        require_number("radius", self.radius, lo=0.0, lo_open=True)
        if self.start == self.end:
            raise ConfigurationError(f"start and end must differ, got {self.start} twice")

    @property
    def arrival_time(self) -> float:
        """When the run ends, s."""
        return self.appear_time + float(np.hypot(*np.subtract(self.end, self.start))) / self.speed

    def to_dict(self) -> dict:
        return {"kind": self.kind, "start": list(self.start), "end": list(self.end),
                "speed": self.speed, "appear_time": self.appear_time, "radius": self.radius}

    @classmethod
    def batch_state(cls, members, t) -> tuple[np.ndarray, np.ndarray]:
        """Centres and velocities of ``members`` at the times ``t``: (len(t), k, 2) each."""
        t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]             # (T, 1)
        p0 = np.array([m.start for m in members])                          # (k, 2)
        p1 = np.array([m.end for m in members])
        speed = np.array([m.speed for m in members])
        t0 = np.array([m.appear_time for m in members])
        length = np.hypot(*(p1 - p0).T)
        unit = (p1 - p0) / length[:, None]
        travelled = speed[None] * (t - t0[None])                           # (T, k)
        moving = (travelled > 0) & (travelled < length[None])
        s = np.clip(travelled, 0.0, length[None])
        pos = p0[None] + s[..., None] * unit[None]
        vel = np.where(moving[..., None], unit[None] * speed[None, :, None], 0.0)
        return pos, vel
