"""Robot limits: the velocity box V_c (eq. 1), the accelerations that define V_d (eq. 2), size."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from .errors import ConfigurationError
from .validation import require_number

__all__ = ["RobotLimits", "PAPER_ROBOT"]


@dataclass(frozen=True, slots=True)
class RobotLimits:
    """Kinematic limits and size of a unicycle (differential-drive) robot.

    Parameters
    ----------
    v_min, v_max : float
        Linear velocity box, m/s, with v_min ≤ v_max and v_max > 0 (V_c, eq. 1).
    omega_max : float
        Angular velocity bound, rad/s (> 0); ω ∈ [-omega_max, omega_max].
    linear_accel : float
        a_max, m/s² (> 0): |Δv| ≤ a_max·dt in one control period (V_d, eq. 2) and braking
        deceleration of V_m (eq. 3).
    angular_accel : float
        δ_max, rad/s² (> 0): |Δω| ≤ δ_max·dt in one control period.
    radius : float
        Radius of the robot's disc, m (≥ 0). 0 treats the robot as a point, as the classic DWA
        program does, with obstacle radii that already include the robot.

    Examples
    --------
    >>> RobotLimits.paper().omega_max
    2.0
    >>> RobotLimits(v_max=-1.0)
    Traceback (most recent call last):
    ...
    edwa_opt.errors.ConfigurationError: v_max must be in (0, inf], got -1.0
    """

    v_min: float = 0.0
    v_max: float = 1.0
    omega_max: float = 2.0
    linear_accel: float = 3.0
    angular_accel: float = 4.0
    radius: float = 0.0

    def __post_init__(self) -> None:
        require_number("v_max", self.v_max, lo=0.0, lo_open=True)
        require_number("v_min", self.v_min, hi=self.v_max)
        require_number("omega_max", self.omega_max, lo=0.0, lo_open=True)
        require_number("linear_accel", self.linear_accel, lo=0.0, lo_open=True)
        require_number("angular_accel", self.angular_accel, lo=0.0, lo_open=True)
        require_number("radius", self.radius, lo=0.0)
        for name in ("v_min", "v_max", "omega_max", "linear_accel", "angular_accel", "radius"):
            if math.isinf(getattr(self, name)):
                raise ConfigurationError(f"{name} must be finite, got {getattr(self, name)!r}")

    @classmethod
    def paper(cls) -> "RobotLimits":
        """The limits of the paper's Section 4.

        v ∈ [0, 1.0] m/s, |ω| ≤ 2.0 rad/s (printed "m/s"), a = 3.0 m/s², b = 4.0 rad/s². The
        robot is a point (radius 0): the paper's obstacle "influence radius" of 0.5 m is read as
        already including the robot, as in the classic DWA program. v_min = 0 because the paper
        samples v ∈ [0, ...] and never drives backwards in simulation.
        """
        return cls(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0,
                   angular_accel=4.0, radius=0.0)

    def replace(self, **changes) -> "RobotLimits":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


PAPER_ROBOT = RobotLimits.paper()
