"""Walls as line segments: distances from points, and closed-form clearance along an arc.

A wall is a segment ``[[ax, ay], [bx, by]]``; a set of walls is an array of shape (N, 2, 2).
Walls have no thickness: the robot's disc (radius r) touches a wall when its centre comes
within r of the segment, and a point robot (r = 0) touches it when its path crosses it.

Three levels, as for obstacle discs in :mod:`formulations.geometry`:

- :func:`point_segment_distance`: exact distances from points to segments (numpy).
- :func:`segment_distance` / :func:`half_plane_gap`: the same distance written with
  :mod:`formulations.backend` so that it also builds CasADi expressions for the NMPC (distance
  to the supporting line with the foot clamped to the endpoints), and the signed distance to
  a wall's supporting line (linear in the position: a map bound as a half-plane constraint).
- :func:`polyline_segment_gap`: the same two quantities for a piecewise-linear path (the Euler
  rollout), segment against segment, exact; :func:`end_wall_clearance`, the end pose's gap.
- :func:`arc_segment_gap` / :func:`arc_segment_clearance`: a constant command (v, ω) moves
  the robot on a circular arc of curvature κ = ω/v (a segment when ω = 0, backwards when
  v < 0), the window search's prediction (eq. 4's trajectories). Its minimum distance to a
  wall over the arc and the arc length before first contact within a margin have closed
  forms, vectorised over samples × walls.

Closed form (the robot frame at the start, x ahead, y to the left)
-------------------------------------------------------------------
The arc is ``p(s) = (sin κs / κ, (1 − cos κs)/κ)``. Let the wall run from a to b, with unit
direction u, normal n = (−u_y, u_x) and length L; ``f(s) = n·(p(s) − a)`` is the signed distance
of p(s) from the wall's line and ``t(s) = u·(p(s) − a)`` the position of its foot. The distance
from p(s) to the wall is ``min(|p − a|, |p − b|, |f| where 0 ≤ t ≤ L)``, so its minimum over
s ∈ [0, S] is the smallest of

- the arc's distances to a and to b (:func:`formulations.geometry.arc_gap`, closed form),
- |f| at the arc's ends, at the stationary points of f (the heading κs parallel to u) and at
  the zeros of f (the arc crossing the line), each kept only if it is an arc point: the value
  there is then the exact point-to-segment distance (boundaries t = 0, L of the feasible set
  are distances to a or b, already counted).

Crossings ``n·p(s) = h`` (h = n·a for the line, n·a ± ρ for the sides of the wall inflated by
ρ) are solved with the half-angle substitution ζ = tan(κs/2)/κ (→ s/2 as κ → 0):

    κ(2n_y − hκ)·ζ² + 2n_x·ζ − h = 0,     s = 2·atan(κζ)/κ (plus a period when negative),

solved with the cancellation-free form of the quadratic's roots, so that nothing subtracts two
large numbers as κ → 0. The first contact within ρ is the earliest of: entering the disc of
radius ρ around a or b (:func:`~formulations.geometry.arc_gap`), and reaching a side line
n·p = n·a ± ρ at a foot 0 ≤ t ≤ L; 0 when the arc starts within ρ.
"""

from __future__ import annotations

import math

import numpy as np

from . import backend as B
from .geometry import _FLAT, _NEVER, arc_gap, arc_point, local_coordinates

__all__ = ["as_walls", "map_bounds_walls", "point_segment_distance", "segment_distance",
           "half_plane_gap", "arc_segment_gap", "arc_segment_clearance", "polyline_segment_gap",
           "end_wall_clearance"]


def as_walls(walls) -> np.ndarray:
    """Walls as a float array of shape (N, 2, 2) (an empty (0, 2, 2) array for none).

    Raises
    ------
    ValueError
        For another shape, non-finite coordinates or a zero-length segment.
    """
    arr = np.array(walls, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 2, 2))
    if arr.ndim == 2 and arr.shape == (2, 2):
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (2, 2):
        raise ValueError(f"walls must have shape (N, 2, 2) (N segments of 2 end points), "
                         f"got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("walls must have finite coordinates")
    lengths = np.hypot(*(arr[:, 1] - arr[:, 0]).T)
    if np.any(lengths <= 0):
        bad = np.flatnonzero(lengths <= 0).tolist()
        raise ValueError(f"walls {bad} have zero length (both end points equal)")
    return arr


def map_bounds_walls(xmin: float, xmax: float, ymin: float, ymax: float) -> np.ndarray:
    """The four edges of the box [xmin, xmax] × [ymin, ymax] as walls, shape (4, 2, 2).

    Ordered counter-clockwise, so that the box's inside is on each wall's left and
    :func:`half_plane_gap` is positive inside the map.
    """
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(f"map bounds must satisfy xmin < xmax and ymin < ymax, got "
                         f"{(xmin, xmax, ymin, ymax)}")
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=float)
    return np.stack((corners, np.roll(corners, -1, axis=0)), axis=1)


def point_segment_distance(points, walls) -> np.ndarray:
    """Exact distance from each point to each wall.

    Parameters
    ----------
    points : array_like, shape (..., 2)
    walls : array_like, shape (N, 2, 2)

    Returns
    -------
    numpy.ndarray, shape (..., N), m
    """
    p = np.asarray(points, dtype=float)[..., None, :]
    w = as_walls(walls)
    a, d = w[:, 0], w[:, 1] - w[:, 0]
    rel = p - a
    t = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
    e = rel - t[..., None] * d
    return np.hypot(e[..., 0], e[..., 1])


def segment_distance(px, py, a, b):
    """Distance from (px, py) to the segment a-b, on numpy arrays or CasADi symbols.

    The foot of the perpendicular on the supporting line is clamped to the end points
    (fmin/fmax), so the expression is the exact distance, smooth away from the wall and
    piecewise smooth where the nearest point passes an end point. For the NMPC's distance
    constraints (the margin keeps the argument of the square root away from 0).

    Parameters
    ----------
    px, py : float, array or CasADi symbol
    a, b : (float, float)
        End points (numbers).
    """
    ax, ay = float(a[0]), float(a[1])
    dx, dy = float(b[0]) - ax, float(b[1]) - ay
    ll = dx * dx + dy * dy
    if ll <= 0:
        raise ValueError(f"a wall needs two different end points, got {a} and {b}")
    rx, ry = px - ax, py - ay
    t = B.fmin(B.fmax((rx * dx + ry * dy) / ll, 0.0), 1.0)
    ex, ey = rx - t * dx, ry - t * dy
    return B.sqrt(ex * ex + ey * ey)


def half_plane_gap(px, py, a, b):
    """Signed distance from (px, py) to the line through a and b, positive on its left.

    Linear in the position: with the walls of :func:`map_bounds_walls` (counter-clockwise)
    ``half_plane_gap ≥ r`` keeps a disc of radius r inside the map, as a linear constraint.
    Works on numpy arrays and CasADi symbols.
    """
    ax, ay = float(a[0]), float(a[1])
    dx, dy = float(b[0]) - ax, float(b[1]) - ay
    length = math.hypot(dx, dy)
    if length <= 0:
        raise ValueError(f"a wall needs two different end points, got {a} and {b}")
    return (dx * (py - ay) - dy * (px - ax)) / length


def _line_crossings(k, nx, ny, h):
    """The arc lengths s ≥ 0 (first occurrence, one period) where ``n·p(s) = h``.

    ``k`` must be nonzero (|k| ≥ 1e-200, a straight arc as a huge circle). Returns two arrays,
    NaN where there is no real root.
    """
    A = k * (2.0 * ny - h * k)
    Bq = 2.0 * nx
    C = -h
    disc = Bq * Bq - 4.0 * A * C
    real = disc >= 0
    root = np.sqrt(np.where(real, disc, 0.0))
    q = -0.5 * (Bq + np.where(Bq >= 0, 1.0, -1.0) * root)
    with np.errstate(divide="ignore", invalid="ignore"):
        zetas = (q / A, C / q)
    period = 2.0 * np.pi / np.abs(k)
    out = []
    for zeta in zetas:
        with np.errstate(invalid="ignore", over="ignore"):
            x = k * zeta
            s = np.where(np.abs(x) < 1e-8, 2.0 * zeta, 2.0 * np.arctan(x) / k)
        s = np.where(s < 0, s + period, s)
        out.append(np.where(real & np.isfinite(s), s, np.nan))
    return out


def arc_segment_gap(curvature, length, ax, ay, bx, by, rho):
    """Closed-form clearance of one circular arc (or straight segment) from one wall, broadcast.

    The arc starts at the origin heading along +x with curvature κ (1/m; 0 is straight) and
    arc length S ≥ 0; the wall runs from (ax, ay) to (bx, by) in that frame (see the module
    docstring for the formulas).

    Parameters
    ----------
    curvature, length, ax, ay, bx, by, rho : array_like
        Broadcast together; ``rho`` is the contact margin (robot radius plus any margin), m.

    Returns
    -------
    min_gap : numpy.ndarray
        Smallest distance from the arc to the wall over s ∈ [0, S] minus ``rho``, m; the
        distance is exactly 0 where the arc crosses the wall.
    contact_length : numpy.ndarray
        Arc length from s = 0, without the bound S (the whole circle, or the whole ray when
        κ = 0), before the robot first comes within ``rho`` of the wall: 0 when it starts
        there, ``inf`` when it never does, m.
    """
    k, S, ax, ay, bx, by, rho = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (curvature, length, ax, ay, bx, by, rho)))
    k = np.where(np.abs(k) < _FLAT, _FLAT, k)  # straight: a circle of radius 1e200 m
    dx, dy = bx - ax, by - ay
    L = np.hypot(dx, dy)
    ux, uy = dx / L, dy / L
    nx, ny = -uy, ux
    h0 = nx * ax + ny * ay                       # n·a: the line's offset from the start

    def seg_dist(s):
        px, py = arc_point(k, s)
        rx, ry = px - ax, py - ay
        t = np.clip(rx * ux + ry * uy, 0.0, L)
        return np.hypot(rx - t * ux, ry - t * uy), rx * ux + ry * uy

    # Minimum distance: the arc's distance to both end points, and the exact point-to-wall
    # distance at the arc's ends, the stationary points of f and the crossings of the line.
    dist = np.minimum(arc_gap(k, S, ax, ay, 0.0)[0], arc_gap(k, S, bx, by, 0.0)[0])
    dist = np.minimum(dist, seg_dist(np.zeros_like(S))[0])
    dist = np.minimum(dist, seg_dist(S)[0])
    half = np.pi / np.abs(k)
    first = np.mod(np.sign(k) * np.arctan2(uy, ux), np.pi) / np.abs(k)
    zeros = _line_crossings(k, nx, ny, h0)
    tol = 1e-12 * (1.0 + L)
    for s in (first, first + half, *zeros):
        on_arc = np.isfinite(s) & (s <= S)
        d, t = seg_dist(np.where(on_arc, s, 0.0))
        dist = np.where(on_arc, np.minimum(dist, d), dist)
        if s is zeros[0] or s is zeros[1]:
            crossing = on_arc & (t >= -tol) & (t <= L + tol)
            dist = np.where(crossing, 0.0, dist)
    gap = dist - rho

    # First contact within rho: the end points' discs, the two side lines, or at the start.
    contact = np.minimum(arc_gap(k, S, ax, ay, rho)[1], arc_gap(k, S, bx, by, rho)[1])
    for h in (h0 + rho, h0 - rho):
        for s in _line_crossings(k, nx, ny, h):
            valid = np.isfinite(s)
            _, t = seg_dist(np.where(valid, s, 0.0))
            hit = valid & (t >= -tol) & (t <= L + tol)
            contact = np.where(hit, np.minimum(contact, s), contact)
    contact = np.where(seg_dist(np.zeros_like(S))[0] <= rho, 0.0, contact)
    contact = np.where(contact < _NEVER, contact, np.inf)
    return gap, contact


def arc_segment_clearance(pose, commands, horizon: float, walls, robot_radius: float = 0.0):
    """Exact clearance of constant commands from walls, over the continuous arcs.

    The wall counterpart of :func:`formulations.geometry.arc_clearance` (same conventions).

    Parameters
    ----------
    pose : array_like, shape (3,)
        Start pose ``[x, y, θ]``.
    commands : array_like, shape (S, 2)
        Constant commands ``[v, ω]``, each held for ``horizon`` seconds (v < 0 reverses).
    horizon : float
        Prediction time T, s.
    walls : array_like, shape (N, 2, 2)
    robot_radius : float
        The contact margin, m.

    Returns
    -------
    min_gap : numpy.ndarray, shape (S, N)
        Smallest distance from the robot's centre to each wall over t ∈ [0, T] minus
        ``robot_radius``, m.
    contact_length : numpy.ndarray, shape (S, N)
        Arc length before the robot's disc first touches the wall (unbounded in time), m;
        ``inf`` when never.

    Examples
    --------
    Driving straight at 1 m/s for 3 s towards a wall 2 m ahead, with a robot of radius 0.5 m:

    >>> gap, reach = arc_segment_clearance([0, 0, 0], [[1.0, 0.0]], 3.0,
    ...                                    [[[2.0, -1.0], [2.0, 1.0]]], 0.5)
    >>> float(gap[0, 0]), float(reach[0, 0])
    (-0.5, 1.5)
    """
    cmds = np.asarray(commands, dtype=float).reshape(-1, 2)
    w = as_walls(walls)
    v, omega = cmds[:, 0], cmds[:, 1]
    speed = np.abs(v)
    moving = speed > 1e-12
    k = np.where(moving, omega / np.where(moving, speed, 1.0), 0.0)
    ax, ay = local_coordinates(pose, w[:, 0])
    bx, by = local_coordinates(pose, w[:, 1])
    # Reversing (v < 0) is driving forwards at |v| with the heading turned by π.
    ahead = np.where(v < 0, -1.0, 1.0)[:, None]
    gap, contact = arc_segment_gap(k[:, None], (np.where(moving, speed, 0.0) * horizon)[:, None],
                                   ahead * ax[None], ahead * ay[None], ahead * bx[None],
                                   ahead * by[None], float(robot_radius))
    contact = np.where(moving[:, None] | (contact == 0.0), contact, np.inf)
    return gap, contact


def end_wall_clearance(points, walls, robot_radius: float = 0.0) -> np.ndarray:
    """Gap from each point to the nearest wall minus ``robot_radius``, m, shape (...).

    The wall counterpart of the program's end clearance
    (:func:`formulations.program_rules.end_clearance`, before its cap); ``inf`` without walls.
    """
    p = np.asarray(points, dtype=float)
    w = as_walls(walls)
    if not w.shape[0]:
        return np.full(p.shape[:-1], np.inf)
    return point_segment_distance(p, w).min(axis=-1) - float(robot_radius)


def polyline_segment_gap(points, walls, rho: float = 0.0):
    """Clearance of piecewise-linear paths from walls, and the first contact within ``rho``.

    The path between consecutive points is straight (exact for the Euler rollout of
    :func:`formulations.dynamics.rollout`, which moves along the current heading within a
    period). Segment against segment, exactly: the distance of two segments is 0 where they
    cross, otherwise the smallest of the four end-point-to-segment distances; the robot first
    comes within ρ of a wall (a capsule of radius ρ around it) where its path segment enters
    one of the capsule's end discs (a quadratic in the segment's parameter τ, as in
    :func:`formulations.geometry.polyline_gap`) or one of its two side lines ``n·(p − a) = ±ρ``
    (linear in τ) at a foot on the wall, or at τ = 0 when it starts inside. Vectorised over
    paths × segments × walls.

    Parameters
    ----------
    points : array_like, shape (S, K + 1, 2)
        S paths of K + 1 positions (K ≥ 0), m.
    walls : array_like, shape (N, 2, 2)
    rho : float
        Contact margin (robot radius plus any margin), m (≥ 0).

    Returns
    -------
    min_gap : numpy.ndarray, shape (S,)
        Smallest distance from each path to any wall minus ``rho``, m (``inf`` without walls).
    contact_steps : numpy.ndarray, shape (S,)
        Fractional number of segments k + τ before the first contact within ``rho``, ``inf``
        when none; multiply by |v|·dt for the arc length of a constant-speed path.

    Examples
    --------
    A path of two 1 m steps along +x towards a wall at x = 1.5, margin 0.25 m:

    >>> g, c = polyline_segment_gap([[[0, 0], [1, 0], [2, 0]]], [[[1.5, -1], [1.5, 1]]], 0.25)
    >>> float(g[0]), float(c[0])
    (-0.25, 1.25)
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 3 or p.shape[-1] != 2:
        raise ValueError(f"points must have shape (S, K + 1, 2), got {p.shape}")
    w = as_walls(walls)
    n_paths = p.shape[0]
    if not w.shape[0]:
        return np.full(n_paths, np.inf), np.full(n_paths, np.inf)
    rho = float(rho)
    a, b = w[:, 0], w[:, 1]                                     # (N, 2)
    d = b - a
    L = np.hypot(d[:, 0], d[:, 1])
    u = d / L[:, None]
    n = np.stack((-u[:, 1], u[:, 0]), axis=-1)
    if p.shape[1] == 1:   # a single position: its distance, and contact only if inside
        dist = point_segment_distance(p[:, 0], w).min(axis=-1)
        return dist - rho, np.where(dist <= rho, 0.0, np.inf)
    A = p[:, :-1, None, :]                                      # (S, K, 1, 2)
    D = p[:, 1:, None, :] - A
    rel = A - a                                                 # (S, K, N, 2)
    f0 = (rel * n).sum(-1)                                      # signed offsets from the line
    t0 = (rel * u).sum(-1)                                      # feet along the wall
    fd = (D * n).sum(-1)
    td = (D * u).sum(-1)
    f1, t1 = f0 + fd, t0 + td

    def to_wall(f, t):   # exact point-to-segment distance from (offset, foot)
        over = np.clip(t, 0.0, L) - t
        return np.hypot(f, over)

    d0, d1 = to_wall(f0, t0), to_wall(f1, t1)
    # The wall's end points against the path segment.
    DD = (D * D).sum(-1)
    moves = DD > 0.0
    DD_safe = np.where(moves, DD, 1.0)

    def point_to_path(q):   # q: (N, 2) -> distance from q to each path segment, (S, K, N)
        r = q - A
        tau = np.where(moves, np.clip((r * D).sum(-1) / DD_safe, 0.0, 1.0), 0.0)
        e = r - tau[..., None] * D
        return np.hypot(e[..., 0], e[..., 1])

    dist = np.minimum(np.minimum(d0, d1), np.minimum(point_to_path(a), point_to_path(b)))
    # A proper crossing: the path's ends on opposite sides of the line, the wall's on opposite
    # sides of the path (touching cases are covered by the end-point distances above).
    cross_a = D[..., 0] * (a[:, 1] - A[..., 1]) - D[..., 1] * (a[:, 0] - A[..., 0])
    cross_b = D[..., 0] * (b[:, 1] - A[..., 1]) - D[..., 1] * (b[:, 0] - A[..., 0])
    crosses = (f0 * f1 < 0.0) & (cross_a * cross_b < 0.0)
    dist = np.where(crosses, 0.0, dist)
    min_gap = dist.min(axis=(1, 2)) - rho

    # First entry into the capsule of radius rho, as a fraction tau of each path segment.
    tau = np.where(d0 <= rho, 0.0, np.inf)
    for q in (a, b):   # the end discs: |A + tau D - q|^2 = rho^2, the smaller root
        r = A - q
        rd = (r * D).sum(-1)
        c = (r * r).sum(-1) - rho * rho
        disc = rd * rd - DD * c
        root = (-rd - np.sqrt(np.maximum(disc, 0.0))) / DD_safe
        hit = moves & (disc >= 0.0) & (root >= 0.0) & (root <= 1.0)
        tau = np.minimum(tau, np.where(hit, root, np.inf))
    tol = 1e-12 * (1.0 + L)
    with np.errstate(divide="ignore", invalid="ignore"):
        for side in (rho, -rho):   # the side lines n·(p - a) = ±rho, feet on the wall
            root = (side - f0) / fd
            foot = t0 + root * td
            hit = (fd != 0.0) & (root >= 0.0) & (root <= 1.0) & (foot >= -tol) \
                & (foot <= L + tol)
            tau = np.minimum(tau, np.where(hit, root, np.inf))
    first = tau.min(axis=-1)                                    # (S, K): over the walls
    k = np.arange(first.shape[1], dtype=float)
    steps = np.where(np.isfinite(first), k + first, np.inf).min(axis=-1)
    return min_gap, steps
