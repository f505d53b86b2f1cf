"""Robot limits: the velocity box V_c (eq. 1), the accelerations that define V_d (eq. 2), size."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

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
    >>> RobotLimits.paper().replace(v_max=-1.0)
    Traceback (most recent call last):
    ...
    formulations.checks.ConfigurationError: v_max must be in (0, inf), got -1.0
    """

    v_min: float
    v_max: float
    omega_max: float
    linear_accel: float
    angular_accel: float
    radius: float

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("v_max", require_number("v_max", self.v_max, 0.0, lo_open=True))
        put("v_min", require_number("v_min", self.v_min, hi=self.v_max))
        for name in ("omega_max", "linear_accel", "angular_accel"):
            put(name, require_number(name, getattr(self, name), 0.0, lo_open=True))
        put("radius", require_number("radius", self.radius, 0.0))

    @classmethod
    def paper(cls) -> "RobotLimits":
        """Section 4's printed limits read as values (the ``printed-values`` preset's robot,
        and the library's default ``robust`` preset's): v ∈ [0, 1.0] m/s, |ω| ≤ 2.0 rad/s, a = 3.0 m/s², b = 4.0 rad/s², a
        point robot.

        The robot of the paper's simulation, the classic DWA program's (20 °/s, 0.2 m/s²,
        50 °/s²), is :meth:`program`, the ``paper`` preset's. The name is kept because the
        library's examples build on it."""
        from .presets import get_preset

        return get_preset("printed-values").robot

    @classmethod
    def program(cls) -> "RobotLimits":
        """The robot of the ``paper`` preset, the classic DWA program the paper's simulation is
        built on: v ∈ [0, 1.0] m/s, |ω| ≤ 20 °/s, a = 0.2 m/s², b = 50 °/s², a point robot."""
        from .presets import get_preset

        return get_preset("paper").robot

    def replace(self, **changes) -> "RobotLimits":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


def __getattr__(name: str):
    # PAPER_ROBOT is read from the preset registry when first asked for (the presets module
    # imports this one, so it cannot be computed at import time).
    if name == "PAPER_ROBOT":
        return RobotLimits.paper()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
