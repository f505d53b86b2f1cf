"""Distances between the robot disc and obstacle discs, pointwise and along whole trajectories.

Three levels, from cheapest and exact to sampled:

- :func:`surface_distance`: the gap at given points.
- :func:`arc_gap` / :func:`arc_clearance`: a constant command (v, ω) moves the robot on a
  circular arc of radius v/ω (a segment when ω = 0). For a static obstacle disc both the
  minimum gap along the whole continuous arc and the arc length travelled before first contact
  have closed forms, evaluated here vectorised over samples × obstacles without sampling time.
- :func:`polyline_gap`: the robot's position *relative to an obstacle* at the instants of a
  time grid, joined by straight segments. For a static obstacle and a piecewise-linear path
  (the Euler rollout) this is exact; for moving obstacles under constant-velocity prediction it
  is the time-grid evaluation (relative motion linear between instants).

Closed form of the arc (the robot frame at the start: x ahead, y to the left)
-----------------------------------------------------------------------------
With curvature κ = ω/v the position after an arc length s is
``p(s) = (s·sinc(κs), (κs²/2)·sinc²(κs/2))``, smooth through κ = 0. For an obstacle centre q
(robot frame) let ``w = κ|q|² − 2q_y`` and ``m = √(1 + κw) = |κ|·|q − c|`` (c = (0, 1/κ), the
centre of the circle). Then, with Δ = s − s*,

    |p(s) − q|² = d² + m · (Δ · sinc(κΔ/2))²,     d = |w| / (1 + m),
    s* = atan2(κ q_x, 1 − κ q_y) / κ   (q_x when κ = 0),

where d is the distance from q to the whole circle (line) and s* the arc length of its nearest
point, taken modulo the period 2π/|κ|. Nothing here subtracts two large numbers, so the
formulas stay accurate as κ → 0 (radius → ∞). The minimum over s ∈ [0, S] is d when the first
s* ≥ 0 lies in [0, S], and the smaller end distance otherwise (the squared distance is a
shifted cosine of κs: one minimum per period). The obstacle disc, inflated by the robot radius
to ρ, is entered at ``s* − h·asin(x)/x`` with ``h = √((ρ² − d²)/m)`` and ``x = |κ|h/2``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["surface_distance", "local_coordinates", "arc_point", "arc_line_distance", "Workspace",
           "arc_gap", "arc_clearance", "polyline_gap", "minimum_on_brackets"]


def surface_distance(points, centers, radii, robot_radius: float = 0.0) -> np.ndarray:
    """Gap between robot discs at ``points`` and obstacle discs (negative when they overlap).

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Robot centres, m.
    centers : array_like, shape (..., n, 2)
        Obstacle centres, broadcast against ``points[..., None, :]``, m.
    radii : array_like, shape (n,)
        Obstacle radii, m.
    robot_radius : float
        Robot radius, m.

    Returns
    -------
    numpy.ndarray, shape (..., n)
        ``‖p − c‖ − r_obstacle − r_robot``.
    """
    points = np.asarray(points, dtype=float)
    diff = points[..., None, :] - np.asarray(centers, dtype=float)
    return np.hypot(diff[..., 0], diff[..., 1]) - np.asarray(radii, dtype=float) - robot_radius


def local_coordinates(pose, points):
    """Points expressed in the robot frame at ``pose`` (x ahead, y to the left).

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``[x, y, θ]``.
    points : array_like, shape (..., 2)

    Returns
    -------
    tuple of numpy.ndarray
        ``(q_x, q_y)``, each of shape (...).
    """
    x, y, th = (float(c) for c in np.asarray(pose, dtype=float).reshape(3))
    pts = np.asarray(points, dtype=float)
    dx, dy = pts[..., 0] - x, pts[..., 1] - y
    c, s = math.cos(th), math.sin(th)
    return c * dx + s * dy, c * dy - s * dx


def arc_point(curvature, length):
    """Position after an arc length ``length`` at ``curvature``, in the start's robot frame.

    ``(s·sinc(κs), (κs²/2)·sinc²(κs/2))``: the exact unicycle arc, smooth at κ = 0.
    Broadcasts over both arguments. Returns ``(x, y)``.
    """
    k = np.asarray(curvature, dtype=float)
    s = np.asarray(length, dtype=float)
    ks = k * s
    half = np.sinc(ks / (2 * np.pi))  # np.sinc(x) = sin(πx)/(πx), so this is sinc(κs/2)
    return s * np.sinc(ks / np.pi), 0.5 * ks * s * half * half


_FLAT = 1e-200   # 1/m: curvature standing in for 0 (radius 1e200 m; see arc_gap)
_NEVER = 1e100   # m: contact lengths beyond this are "never" (a trip around such a circle)


def arc_line_distance(curvature, qx, qy):
    """Distance from ``(qx, qy)`` to the whole circle of the arc (the whole line when κ = 0).

    ``|w| / (1 + m)`` with ``w = κ|q|² − 2q_y`` and ``m = √((1 − κq_y)² + (κq_x)²)``: no
    trigonometry and no cancellation as κ → 0. It bounds the gap along any part of the arc from
    below, which lets a caller skip (sample, obstacle) pairs that cannot matter.

    Returns
    -------
    d : numpy.ndarray
        The distance, m.
    m : numpy.ndarray
        ``|κ| · |q − c|`` (dimensionless, 1 when κ = 0), reused by :func:`arc_gap`.
    """
    k = np.asarray(curvature, dtype=float)
    qx = np.asarray(qx, dtype=float)
    qy = np.asarray(qy, dtype=float)
    kqx = k * qx
    a = 1.0 - k * qy
    m = np.sqrt(a * a + kqx * kqx)
    return np.abs(k * (qx * qx + qy * qy) - 2.0 * qy) / (1.0 + m), m


class Workspace:
    """Scratch arrays reused from call to call by :func:`arc_gap` and the window search.

    The search evaluates a few thousand (sample, obstacle) pairs per control step. Computed
    with fresh temporaries, each step allocates and frees a megabyte or so, which the C
    allocator returns to the operating system and faults back in on the next step: that
    costs as much as the arithmetic. A planner keeps one workspace and passes it down. Each
    user asks for its own named block; the arrays of a block are only valid until that block
    is requested again.
    """

    __slots__ = ("_blocks",)

    def __init__(self) -> None:
        self._blocks: dict = {}

    def block(self, name: str, rows: int, n: int, dtype=float) -> np.ndarray:
        """A (rows, n) scratch block called ``name`` (contents undefined), grown when needed."""
        buf = self._blocks.get((name, np.dtype(dtype)))
        if buf is None or buf.shape[0] < rows or buf.shape[1] < n:
            old = (0, 0) if buf is None else buf.shape
            buf = np.empty((max(rows, old[0]), max(n, 2 * old[1])), dtype=dtype)
            self._blocks[(name, np.dtype(dtype))] = buf
        return buf[:rows, :n]


_GAP_ROWS = 8  # float scratch rows arc_gap needs


def arc_gap(curvature, length, qx, qy, rho, *, end=None, workspace: Workspace | None = None):
    """Closed-form clearance of one circular arc (or segment) from one disc, broadcast.

    The arc starts at the origin heading along +x with the given curvature (κ = ω/v, 1/m;
    0 is a straight segment) and has the given arc length S ≥ 0. The obstacle is a disc of
    radius ``rho`` (obstacle radius + robot radius) centred at ``(qx, qy)`` in that frame. See
    the module docstring for the formulas.

    Parameters
    ----------
    curvature, length, qx, qy, rho : array_like
        Broadcast together (e.g. samples along one axis, obstacles along the other, or flat
        arrays of (sample, obstacle) pairs, the fastest layout).
    end : (array_like, array_like), optional
        The arc's end point :func:`arc_point` ``(curvature, length)`` when the caller already
        has it (it is the only trigonometry here that depends on S).
    workspace : Workspace, optional
        Scratch memory to compute in; the results are then views into it, valid until the
        workspace is used again.

    Returns
    -------
    min_gap : numpy.ndarray
        Smallest distance from the arc to the disc's surface over s ∈ [0, S], m (negative when
        the arc enters the disc).
    contact_length : numpy.ndarray
        Arc length travelled from s = 0, along the direction of travel and *without* the bound
        S (the whole circle, or the whole ray when κ = 0), before the robot first touches the
        disc: 0 when it starts inside or on it, ``inf`` when it never does, m.

    Notes
    -----
    A straight arc (|κ| < 1e-200) is evaluated as a circle of curvature 1e-200 1/m: over any
    distance below 1e90 m it departs from the line by less than 1e-20 m, and the formulas then
    need no special case. Contact lengths beyond 1e100 m (going round such a circle) are
    ``inf``.
    """
    arrays = [np.asarray(a, dtype=float) for a in (curvature, length, qx, qy, rho)]
    if end is None:
        end = arc_point(arrays[0], arrays[1])
    arrays += [np.asarray(e, dtype=float) for e in end]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    flat = [(a if a.shape == shape else np.broadcast_to(a, shape)).ravel() for a in arrays]
    n = flat[0].size
    ws = Workspace() if workspace is None else workspace
    gap, contact = _arc_gap_kernel(*flat, ws.block("arc_gap", _GAP_ROWS, n),
                                   ws.block("arc_gap", 3, n, bool))
    return gap.reshape(shape), contact.reshape(shape)


def _arc_gap_kernel(k_in, S, qx, qy, rho, ex, ey, f, b):
    """:func:`arc_gap` on flat arrays, computed in place in the scratch rows ``f`` and ``b``.

    Row use (names of the module docstring): f0 κ, f1 1/κ then the period 2π/|κ|, f2 κq_x
    then s* wrapped ahead, f3 1 − κq_y then the squared end distance then the gap, f4 |q|²,
    f5 m, f6 d (distance to the whole circle), f7 s*; the contact length ends in f2.
    """
    k, inv, kqx, a, q2, m, d, s_star = f
    b0, b1, b2 = b
    np.abs(k_in, out=k)
    np.less(k, _FLAT, out=b0)
    np.copyto(k, k_in)
    np.copyto(k, _FLAT, where=b0)                   # straight: a circle of radius 1e200 m
    np.divide(1.0, k, out=inv)
    np.multiply(k, qx, out=kqx)
    np.multiply(k, qy, out=a)
    np.subtract(1.0, a, out=a)                      # 1 − κ q_y
    np.multiply(qx, qx, out=q2)
    np.multiply(qy, qy, out=m)
    q2 += m                                         # |q|²
    np.multiply(a, a, out=m)
    np.multiply(kqx, kqx, out=d)
    m += d
    np.sqrt(m, out=m)                               # m = √((1 − κq_y)² + (κq_x)²)
    np.multiply(k, q2, out=d)
    np.multiply(qy, 2.0, out=s_star)
    d -= s_star
    np.abs(d, out=d)
    np.add(m, 1.0, out=s_star)
    d /= s_star                                     # d = |κ|q|² − 2q_y| / (1 + m)
    np.arctan2(kqx, a, out=s_star)
    s_star *= inv                                   # s* in (−period/2, period/2]
    period = inv
    np.abs(period, out=period)
    period *= 2.0 * np.pi
    ahead = kqx
    np.less(s_star, 0.0, out=b0)
    np.multiply(b0, period, out=ahead)
    ahead += s_star                                 # the first nearest point ahead
    np.less_equal(ahead, S, out=b1)                 # ... lies on the arc

    # Minimum over [0, S]: d if the arc reaches the nearest point, else the nearer end.
    gap = a
    np.subtract(ex, qx, out=gap)
    gap *= gap
    np.subtract(ey, qy, out=ahead)
    ahead *= ahead
    gap += ahead
    np.minimum(gap, q2, out=gap)
    np.multiply(d, d, out=ahead)
    np.copyto(gap, ahead, where=b1)
    np.sqrt(gap, out=gap)
    gap -= rho

    # First contact: 0 from inside, else the entry s* − h·asin(x)/x where the circle meets
    # the inflated disc (computed on those pairs only), else never.
    contact = ahead
    np.multiply(rho, rho, out=contact)
    np.less_equal(q2, contact, out=b0)
    contact.fill(np.inf)
    np.copyto(contact, 0.0, where=b0)
    np.less_equal(d, rho, out=b1)
    np.logical_not(b0, out=b2)
    b1 &= b2
    meet = np.flatnonzero(b1)
    if meet.size:
        r, dm = rho[meet], d[meet]
        h = np.sqrt(np.maximum((r - dm) * (r + dm), 0.0) / np.maximum(m[meet], 1e-300))
        x = np.abs(k[meet])
        x *= 0.5 * h
        np.clip(x, 1e-300, 1.0, out=x)
        half = h * (np.arcsin(x) / x)                   # asin(x)/x is exactly 1 below 1e-8
        entry = s_star[meet] - half
        # s = 0 inside [entry, exit] means the start is on the surface (|q| > ρ only by
        # rounding): contact now, not a full turn later. Otherwise the next entry ahead.
        on_surface = (entry < 0.0) & (s_star[meet] + half >= 0.0)
        entry += (entry < 0.0) * period[meet]
        entry[on_surface] = 0.0
        contact[meet] = np.where(entry < _NEVER, entry, np.inf)
    return gap, contact


def arc_clearance(pose, commands, horizon: float, centers, radii, robot_radius: float = 0.0):
    """Exact clearance of constant commands from static discs, over the continuous arcs.

    Parameters
    ----------
    pose : array_like, shape (3,)
        Start pose ``[x, y, θ]``.
    commands : array_like, shape (S, 2)
        Constant commands ``[v, ω]``, each held for ``horizon`` seconds (v < 0 reverses).
    horizon : float
        Prediction time T, s.
    centers : array_like, shape (n, 2)
    radii : array_like, shape (n,)
    robot_radius : float

    Returns
    -------
    min_gap : numpy.ndarray, shape (S, n)
        Smallest robot-to-obstacle surface gap over t ∈ [0, T], m.
    contact_length : numpy.ndarray, shape (S, n)
        Arc length before the first contact along the whole arc (unbounded in time), m;
        ``inf`` when none (Fox et al.'s dist(v, ω) for the admissibility of eq. 3).

    Notes
    -----
    A sample with v below 1e-12 m/s is treated as standing still (it travels under 3e-12 m in
    3 s): the curvature of a robot turning in place is irrelevant to a disc robot, and its
    contact length is 0 (already touching) or ``inf``.

    Examples
    --------
    Driving straight at 1 m/s for 3 s past a disc of radius 0.5 m centred 1.2 m to the side:

    >>> gap, reach = arc_clearance([0, 0, 0], [[1.0, 0.0]], 3.0, [[2.0, 1.2]], [0.5])
    >>> round(float(gap[0, 0]), 12), float(reach[0, 0])
    (0.7, inf)
    """
    cmds = np.asarray(commands, dtype=float).reshape(-1, 2)
    v, omega = cmds[:, 0], cmds[:, 1]
    speed = np.abs(v)
    moving = speed > 1e-12
    k = np.where(moving, omega / np.where(moving, speed, 1.0), 0.0)
    qx, qy = local_coordinates(pose, np.asarray(centers, dtype=float).reshape(-1, 2))
    # Reversing (v < 0) is driving forwards at |v| with the heading turned by π.
    ahead = np.where(v < 0, -1.0, 1.0)[:, None]
    rho = np.asarray(radii, dtype=float) + robot_radius
    gap, contact = arc_gap(k[:, None], (np.where(moving, speed, 0.0) * horizon)[:, None],
                           ahead * qx[None, :], ahead * qy[None, :], rho[None, :])
    # A robot that does not translate only touches what it already touches.
    contact = np.where(moving[:, None] | (contact == 0.0), contact, np.inf)
    return gap, contact


def polyline_gap(rx, ry, rho):
    """Clearance of a piecewise-linear relative path from a disc centred at the origin.

    Parameters
    ----------
    rx, ry : array_like, shape (..., K + 1)
        Position of the robot relative to the obstacle centre at K + 1 instants; between
        instants the relative motion is taken as linear (exact for a static obstacle and the
        Euler rollout, and for a constant-velocity obstacle and the Euler rollout).
    rho : array_like, broadcast against shape (...)
        Obstacle radius + robot radius, m.

    Returns
    -------
    min_gap : numpy.ndarray, shape (...)
        Smallest distance from the path to the disc's surface, m.
    contact_steps : numpy.ndarray, shape (...)
        Fractional number of steps k + τ (τ ∈ [0, 1]) before the first contact, ``inf`` when
        the path never touches the disc; multiply by dt for the time, by v·dt for the arc
        length of a constant-speed path.
    """
    rx = np.asarray(rx, dtype=float)
    ry = np.asarray(ry, dtype=float)
    rho = np.asarray(rho, dtype=float)[..., None]
    if rx.shape[-1] == 1:
        d = np.sqrt(rx[..., 0] ** 2 + ry[..., 0] ** 2)
        return d - rho[..., 0], np.where(d <= rho[..., 0], 0.0, np.inf)
    ax, ay = rx[..., :-1], ry[..., :-1]
    dx, dy = rx[..., 1:] - ax, ry[..., 1:] - ay
    dd = dx * dx + dy * dy
    ad = ax * dx + ay * dy
    aa = ax * ax + ay * ay
    moves = dd > 0.0
    dd_safe = np.where(moves, dd, 1.0)
    t = np.where(moves, np.clip(-ad / dd_safe, 0.0, 1.0), 0.0)
    d2 = np.maximum(aa + t * (2.0 * ad + t * dd), 0.0)
    min_gap = np.sqrt(d2.min(axis=-1)) - rho[..., 0]

    c = aa - rho * rho
    disc = ad * ad - dd * c
    root = (-ad - np.sqrt(np.maximum(disc, 0.0))) / dd_safe
    hit = moves & (disc >= 0.0) & (root >= 0.0) & (root <= 1.0)
    frac = np.where(c <= 0.0, 0.0, np.where(hit, root, np.inf))
    steps = np.arange(frac.shape[-1], dtype=float) + frac
    last_inside = rx[..., -1] ** 2 + ry[..., -1] ** 2 <= rho[..., 0] ** 2
    first = steps.min(axis=-1)
    first = np.where(np.isinf(first) & last_inside, float(frac.shape[-1]), first)
    return min_gap, first


_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0  # golden ratio's inverse


def minimum_on_brackets(func, lo, hi, tol: float = 1e-12, max_iter: int = 200):
    """Minima of a function on many brackets at once, by golden-section search.

    Used by the swept contact check: a Lipschitz bound on sampled gaps says *where* contact is
    possible; this finds the true smallest gap there, so that a positive gap is never counted
    as contact.

    Parameters
    ----------
    func : callable
        ``func(t) -> values``, elementwise over an array ``t`` of shape (k,): bracket i is
        evaluated at ``t[i]`` only.
    lo, hi : array_like, shape (k,)
        Bracket ends; ``func`` should be unimodal on each (true for a distance on an interval
        much shorter than the path's curvature radius).
    tol : float
        Bracket width at which the search stops (in the units of ``lo``).
    max_iter : int
        Iteration bound (the width shrinks by 0.618 per iteration).

    Returns
    -------
    values, where : numpy.ndarray, shape (k,)
        The smallest value found on each bracket (ends included) and where it was found.
    """
    a = np.array(lo, dtype=float)
    b = np.array(hi, dtype=float)
    fa, fb = func(a), func(b)
    c = b - _INV_PHI * (b - a)
    d = a + _INV_PHI * (b - a)
    fc, fd = func(c), func(d)
    for _ in range(max_iter):
        if not np.any(b - a > tol):
            break
        left = fc < fd  # the minimum lies in [a, d]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        # the kept interior point becomes the new d (left) or the new c (right)
        new_c = np.where(left, b - _INV_PHI * (b - a), d)
        new_d = np.where(left, c, a + _INV_PHI * (b - a))
        f_new = func(np.where(left, new_c, new_d))
        fc, fd = np.where(left, f_new, fd), np.where(left, fc, f_new)
        c, d = new_c, new_d
    values = np.stack((fa, fb, fc, fd))
    points = np.stack((np.array(lo, dtype=float), np.array(hi, dtype=float), c, d))
    best = np.argmin(values, axis=0)
    k = np.arange(values.shape[1])
    return values[best, k], points[best, k]
