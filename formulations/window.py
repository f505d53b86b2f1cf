"""The admissible velocity window of DWA: V_c (eq. 1), V_d (eq. 2), V_m (eq. 3), and its grid.

V_r = V_c ∩ V_d ∩ V_m (eq. 4) is searched on a grid over V_c ∩ V_d (:func:`window_samples`);
V_m needs each sample's arc length to first contact, which :mod:`formulations.geometry`
computes, and is then tested by :func:`braking_admissible`.

``limits`` arguments are any object with the attributes of :class:`edwa_opt.robot.RobotLimits`
(``v_min, v_max, omega_max, linear_accel, angular_accel``); formulations never imports it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["Limits", "OMEGA_RULES", "velocity_box", "dynamic_window", "clip_to_window",
           "braking_command", "braking_sequence", "axis_count", "grid_axis", "window_samples",
           "braking_admissible", "braking_length"]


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


def braking_sequence(v: float, omega: float, limits: Limits, dt: float,
                     n_steps: int) -> np.ndarray:
    """The commands of braking to rest as hard as V_d allows: ``n_steps`` rows ``[v_k, ω_k]``,
    each the :func:`braking_command` from the one before (v and ω each moved towards 0 by
    ``accel·dt`` per period, never past it, inside V_c), so the robot stops after
    ``ceil(|v|/(a·dt))`` periods and then stays at rest. Holding the first braking command
    instead would keep the robot moving at ``v − a·dt`` for ever.

    >>> from types import SimpleNamespace as L
    >>> lim = L(v_min=0.0, v_max=1.0, omega_max=1.0, linear_accel=2.0, angular_accel=5.0)
    >>> braking_sequence(0.5, -0.6, lim, 0.1, 4).round(3).tolist()
    [[0.3, -0.1], [0.1, 0.0], [0.0, 0.0], [0.0, 0.0]]
    """
    k = np.arange(1, int(n_steps) + 1, dtype=float)
    lo, hi, w_lo, w_hi = velocity_box(limits)
    # first period as braking_command (it also handles a velocity outside V_c), then on
    v0, w0 = braking_command(v, omega, limits, dt)
    vs = np.sign(v0) * np.maximum(abs(v0) - (k - 1) * limits.linear_accel * dt, 0.0)
    ws = np.sign(w0) * np.maximum(abs(w0) - (k - 1) * limits.angular_accel * dt, 0.0)
    out = np.stack((np.clip(vs, min(lo, 0.0), max(hi, 0.0)),
                    np.clip(ws, min(w_lo, 0.0), max(w_hi, 0.0))), axis=1)
    return out + 0.0      # -0.0 → 0.0


# --------------------------------------------------------------------------------------------
# Sampling V_c ∩ V_d, and the braking admissibility of V_m (eq. 3)
# --------------------------------------------------------------------------------------------

OMEGA_RULES: tuple[str, ...] = ("printed", "angle", "off")

_MERGE_TOL = 1e-12  # values this close (in m/s or rad/s) are one grid value


def axis_count(lo: float, hi: float, resolution: float) -> int:
    """Number of grid values on ``[lo, hi]`` at spacing no larger than ``resolution``.

    ``ceil((hi - lo) / resolution) + 1`` (1 for an empty width, 2 at least otherwise, so both
    ends are grid values), computed once from the width so
    that no float error accumulates as it would in ``arange``; a width that is an exact multiple
    of the resolution up to rounding (1e-9 relative) gives exactly that multiple plus one.
    """
    if not resolution > 0:
        raise ValueError(f"resolution must be > 0, got {resolution!r}")
    width = hi - lo
    if width <= 0:
        return 1
    ratio = width / resolution
    return max(int(np.ceil(ratio - 1e-9 * max(1.0, ratio))), 1) + 1


def grid_axis(lo: float, hi: float, *, resolution: float | None = None, count: int | None = None,
              include=()) -> np.ndarray:
    """Sorted grid values on ``[lo, hi]``: both ends, evenly spaced values, and ``include``.

    Parameters
    ----------
    lo, hi : float
        Interval ends (``lo <= hi``); both are always in the grid.
    resolution : float, optional
        Largest spacing; the count is :func:`axis_count`.
    count : int, optional
        Number of evenly spaced values instead (``>= 2``, or 1 when ``lo == hi``).
    include : iterable of float
        Extra values added when they lie in ``[lo, hi]`` (values outside are ignored).

    Returns
    -------
    numpy.ndarray
        Strictly increasing; an included value within 1e-12 of a grid value is not added.
    """
    if (resolution is None) == (count is None):
        raise ValueError("give exactly one of resolution and count")
    if hi < lo:
        raise ValueError(f"need lo <= hi, got [{lo}, {hi}]")
    if count is None:
        count = axis_count(lo, hi, resolution)
    elif int(count) != count or count < 1:
        raise ValueError(f"count must be a positive integer, got {count!r}")
    count = int(count) if hi > lo else 1
    # lo + i·(hi - lo)/(n - 1) from the integer i, with both ends exact.
    values = lo + (hi - lo) * (np.arange(count) / max(count - 1, 1))
    values[-1] = hi
    for c in include:
        c = float(c)
        if not (lo - _MERGE_TOL <= c <= hi + _MERGE_TOL):
            continue
        c = min(max(c, lo), hi)
        i = int(np.searchsorted(values, c))
        above = i < values.size and values[i] - c <= _MERGE_TOL
        below = i > 0 and c - values[i - 1] <= _MERGE_TOL
        if not (above or below):
            values = np.insert(values, i, c)
    return values


def window_samples(window, *, dv: float | None = None, domega: float | None = None,
                   n_v: int | None = None, n_omega: int | None = None, include=()) -> np.ndarray:
    """The tensor grid of commands over a window ``(v_lo, v_hi, ω_lo, ω_hi)`` (V_c ∩ V_d).

    Each axis holds its two ends (so the grid holds the window's four corners), evenly spaced
    values at spacing at most ``dv`` / ``domega`` (or exactly ``n_v`` / ``n_omega`` values), and
    the v and ω of every command in ``include`` that lies inside the window, so that those
    commands (typically the current command and :func:`braking_command`) are grid points.

    Parameters
    ----------
    window : (v_lo, v_hi, ω_lo, ω_hi)
        From :func:`dynamic_window`, m/s and rad/s.
    dv, domega : float, optional
        Resolutions, m/s and rad/s (> 0).
    n_v, n_omega : int, optional
        Sample counts per axis, used instead of the resolutions.
    include : sequence of (v, ω)
        Commands to contain when they lie inside the window.

    Returns
    -------
    numpy.ndarray, shape (n_v' · n_ω', 2)
        ``[v, ω]`` rows, v-major: row ``i·n_ω' + j`` is ``(v_i, ω_j)`` with both axes increasing.

    Examples
    --------
    >>> g = window_samples((0.0, 0.3, -0.4, 0.4), dv=0.1, domega=0.4)
    >>> g.shape, g[0].tolist(), g[-1].tolist()
    ((12, 2), [0.0, -0.4], [0.3, 0.4])
    """
    v_lo, v_hi, w_lo, w_hi = (float(c) for c in window)
    inside = [(float(v), float(w)) for v, w in np.asarray(include, dtype=float).reshape(-1, 2)
              if v_lo - _MERGE_TOL <= v <= v_hi + _MERGE_TOL
              and w_lo - _MERGE_TOL <= w <= w_hi + _MERGE_TOL]
    vs = grid_axis(v_lo, v_hi, resolution=None if n_v is not None else dv, count=n_v,
                   include=[c[0] for c in inside])
    ws = grid_axis(w_lo, w_hi, resolution=None if n_omega is not None else domega, count=n_omega,
                   include=[c[1] for c in inside])
    out = np.empty((vs.size, ws.size, 2))
    out[:, :, 0] = vs[:, None]
    out[:, :, 1] = ws[None, :]
    return out.reshape(-1, 2)


def braking_admissible(v, omega, contact_length, limits: Limits, omega_rule: str = "printed"):
    """V_m (eq. 3): can the robot stop before its first contact along the arc of (v, ω)?

    ``|v| ≤ √(2 · dist(v, ω) · a_max)``, with ``dist`` the arc length travelled before the first
    contact (Fox et al. 1997; ``inf`` when the arc never meets an obstacle), and a condition on
    ω chosen by ``omega_rule``:

    ``"printed"`` (default)
        ``|ω| ≤ √(2 · dist(v, ω) · δ_max)`` exactly as eq. 3 (and Fox et al.) print it, with the
        arc length in metres used as a number (the units do not match; it is the specification).
    ``"angle"``
        The dimensionally consistent reading: the rotation can be stopped within the angle
        turned before contact, ``ω² / (2 δ_max) ≤ |ω| · dist / v``, i.e. ``|ω| ≤ 2 δ_max t_c``.
    ``"off"``
        Only the v condition (a point robot turning in place never collides).

    Notes
    -----
    With a prediction horizon T ≥ max(v_max / (2 a_max), ω_max / (2 δ_max)) every sample that
    fails the v (or "angle") condition already meets an obstacle within the horizon, so V_m
    only removes samples the horizon collision check keeps when the horizon is short.

    Returns
    -------
    numpy.ndarray of bool
        True where the command is admissible.
    """
    if omega_rule not in OMEGA_RULES:
        raise ValueError(f"omega_rule must be one of {OMEGA_RULES}, got {omega_rule!r}")
    v = np.abs(np.asarray(v, dtype=float))  # the speed: reversing brakes the same way
    omega = np.abs(np.asarray(omega, dtype=float))
    dist = np.asarray(contact_length, dtype=float)
    ok = v * v <= 2.0 * dist * limits.linear_accel
    if omega_rule == "printed":
        ok &= omega * omega <= 2.0 * dist * limits.angular_accel
    elif omega_rule == "angle":
        # t_c = dist / v; a robot that does not translate (v = 0) only meets what it starts in.
        with np.errstate(divide="ignore", invalid="ignore"):
            t_c = np.where(v > 0, dist / np.where(v > 0, v, 1.0), np.where(dist > 0, np.inf, 0.0))
        ok &= omega <= 2.0 * limits.angular_accel * t_c
    return ok


def braking_length(v, omega, limits: Limits, omega_rule: str = "printed"):
    """The arc length below which a first contact makes (v, ω) fail V_m (eq. 3), m.

    :func:`braking_admissible` holds exactly when ``contact_length >= braking_length`` (for a
    robot that translates): ``v² / (2 a_max)``, and with ``"printed"`` also ``ω² / (2 δ_max)``,
    with ``"angle"`` also ``v |ω| / (2 δ_max)``. Contacts farther along the arc cannot remove
    the sample, so a search needs them no more exactly than "beyond this length".
    """
    if omega_rule not in OMEGA_RULES:
        raise ValueError(f"omega_rule must be one of {OMEGA_RULES}, got {omega_rule!r}")
    v = np.abs(np.asarray(v, dtype=float))
    omega = np.abs(np.asarray(omega, dtype=float))
    out = v * v / (2.0 * limits.linear_accel)
    if omega_rule == "printed":
        out = np.maximum(out, omega * omega / (2.0 * limits.angular_accel))
    elif omega_rule == "angle":
        out = np.maximum(out, v * omega / (2.0 * limits.angular_accel))
    return out
