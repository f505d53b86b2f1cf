"""The admissible velocity window of DWA: V_c (eq. 1), V_d (eq. 2), and commands on its edge.

``limits`` arguments are any object with the attributes of :class:`edwa_opt.robot.RobotLimits`
(``v_min, v_max, omega_max, linear_accel, angular_accel``); formulations never imports it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["Limits", "velocity_box", "dynamic_window", "clip_to_window", "braking_command"]


class Limits(Protocol):
    v_min: float
    v_max: float
    omega_max: float
    linear_accel: float
    angular_accel: float


def velocity_box(limits: Limits) -> tuple[float, float, float, float]:
    """Eq. 1, V_c: ``(v_lo, v_hi, ω_lo, ω_hi)`` from the robot's velocity limits."""
    return (limits.v_min, limits.v_max, -limits.omega_max, limits.omega_max)


def dynamic_window(v: float, omega: float, limits: Limits, dt: float) -> tuple[float, float, float, float]:
    """V_c ∩ V_d (eq. 1-2): velocities reachable within one period dt from (v, ω).

    Returns ``(v_lo, v_hi, ω_lo, ω_hi)``. When the current velocity lies outside V_c (it
    should not), the window is the part of V_c nearest to what is reachable, so it is never
    empty.
    """
    vc = velocity_box(limits)
    dv, dw = limits.linear_accel * dt, limits.angular_accel * dt
    v_lo, v_hi = max(vc[0], v - dv), min(vc[1], v + dv)
    w_lo, w_hi = max(vc[2], omega - dw), min(vc[3], omega + dw)
    if v_lo > v_hi:  # current v outside V_c by more than one step: take the nearest edge
        v_lo = v_hi = vc[0] if v < vc[0] else vc[1]
    if w_lo > w_hi:
        w_lo = w_hi = vc[2] if omega < vc[2] else vc[3]
    return (v_lo, v_hi, w_lo, w_hi)


def clip_to_window(command, v: float, omega: float, limits: Limits, dt: float) -> np.ndarray:
    """Saturate a command ``[v, ω]`` to V_c ∩ V_d from the current (v, ω)."""
    v_lo, v_hi, w_lo, w_hi = dynamic_window(v, omega, limits, dt)
    cmd = np.asarray(command, dtype=float)
    return np.array([min(max(cmd[0], v_lo), v_hi), min(max(cmd[1], w_lo), w_hi)])


def braking_command(v: float, omega: float, limits: Limits, dt: float) -> np.ndarray:
    """The hardest braking command inside V_c ∩ V_d: v and ω each driven towards 0 as far as
    the accelerations allow in one period (the safe command when nothing else is admissible)."""
    return clip_to_window((0.0, 0.0), v, omega, limits, dt)
