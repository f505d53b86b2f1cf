"""The window search's per-pair pipeline and its scoring, compiled with numba (optional).

The numpy path of :mod:`formulations.search` is the reference; this module computes the same
numbers in compiled loops, fused per sample, so that a step pays a handful of calls instead of
a few hundred numpy dispatches. Every formula is the one of the numpy path, in the same order
of floating-point operations:

- :func:`static_gaps`: for each sample, the exact skip of the obstacles whose surface lies
  farther than ``max(arc length + max(cap, 0), braking length)``, with that sample's cap
  (checked before any trigonometry), then
  the closed-form arc clearance and contact length of :func:`formulations.geometry.arc_gap`
  (``_arc_gap_kernel``, the module docstring of :mod:`formulations.geometry`) on the others,
  and the minimum over them (what ``formulations.search._static_gaps`` computes).
- :func:`sampled_gaps`: the time-grid check of :func:`formulations.geometry.polyline_gap` for
  the Euler rollout and for moving obstacles (``formulations.search._sampled_gaps``), with the
  pairs skipped whose gap cannot fall below the cap within the horizon (see there).
- :func:`score_select`: eq. 12-14 over the admissible samples (the sums in numpy's pairwise
  order, so that the normalised terms are the same to the last bit), G of eq. 5 / 9 and the
  tie-break of :func:`formulations.search.select_sample`.

numba is imported with this module, which :mod:`formulations.search` imports only when a
backend other than ``"numpy"`` is asked for; :func:`available` tells whether it is installed. The kernels are
compiled with ``cache=True`` (to ``__pycache__`` or numba's user cache) and
``fastmath=False`` (no reassociation: the results must equal the numpy path's);
:func:`warmup` compiles or loads them with tiny inputs, which a planner calls when it is built so
that no timed step pays for it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["available", "warmup", "static_gaps", "sampled_gaps", "score_select"]

# Constants of the numpy path, imported where they are defined (frozen into the kernels).
from .geometry import _FLAT, _NEVER  # noqa: E402
from .search import _STILL, TIE_TOLERANCE as _TIE  # noqa: E402

_PW_BLOCK = 128      # numpy's pairwise-summation block (PW_BLOCKSIZE)

try:   # numba is optional: without it the kernels stay plain (never called) functions
    from numba import njit as _njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    _njit = None

_TWO_PI = 2.0 * np.pi


def available() -> bool:
    """True when numba can be imported (the compiled backend can be used)."""
    return _njit is not None


def _jit(fn):
    return fn if _njit is None else _njit(cache=True, fastmath=False, nogil=True)(fn)


@_jit
def arc_pair(k_in, S, qx, qy, rho, ex, ey, cap):
    # _arc_gap_kernel for one pair, operation for operation; (cap, inf) without trigonometry
    # when the pair's whole circle stays farther than the cap from the disc.
    k = _FLAT if abs(k_in) < _FLAT else k_in      # straight: a circle of radius 1e200 m
    inv = 1.0 / k
    kqx = k * qx
    a = 1.0 - k * qy
    q2 = qx * qx + qy * qy
    m = math.sqrt(a * a + kqx * kqx)
    d = abs(k * q2 - qy * 2.0) / (m + 1.0)
    # d − ρ bounds the gap over the whole circle from below and d > ρ means no contact:
    # such a pair saturates at the cap (the margin covers the rounding of the end
    # distances, a few 1e-16 of |q|), so skipping it changes no result.
    if d - rho > cap + 1e-9 * (1.0 + abs(qx) + abs(qy)):
        return cap, np.inf
    s_star = math.atan2(kqx, a) * inv
    period = abs(inv) * _TWO_PI
    ahead = (period if s_star < 0.0 else 0.0) + s_star
    if ahead <= S:
        g2 = d * d
    else:
        dx = ex - qx
        dy = ey - qy
        g2 = min(dx * dx + dy * dy, q2)
    gap = math.sqrt(g2) - rho
    if q2 <= rho * rho:
        contact = 0.0
    elif d <= rho:
        h = math.sqrt(max((rho - d) * (rho + d), 0.0) / max(m, 1e-300))
        x = abs(k) * (0.5 * h)
        x = min(max(x, 1e-300), 1.0)
        entry = s_star - h * (math.asin(x) / x)
        entry = entry + (period if entry < 0.0 else 0.0)
        contact = entry if entry < _NEVER else np.inf
    else:
        contact = np.inf
    return gap, contact


@_jit
def static_kernel(px, py, c, s, v, k, length, decide, ex_w, ey_w, cx, cy, rho, cap,
                  gap, contact):
    n = cx.size
    qx = np.empty(n)
    qy = np.empty(n)
    surface = np.empty(n)
    for j in range(n):
        dx = cx[j] - px
        dy = cy[j] - py
        qx[j] = c * dx + s * dy
        qy[j] = c * dy - s * dx
        surface[j] = math.sqrt(qx[j] * qx[j] + qy[j] * qy[j]) - rho[j]
    for i in range(v.size):
        # This sample's cap; the skip uses it floored at 0 (a cap at or below 0, a wall
        # already touched, must not drop a disc's contact).
        cap_i = cap[i]
        skip_i = max(cap_i, 0.0)
        reach = max(length[i] + skip_i, decide[i])
        dx = ex_w[i] - px
        dy = ey_w[i] - py
        flip = -1.0 if v[i] < 0 else 1.0    # reversing: forwards with the heading turned
        ex = (c * dx + s * dy) * flip
        ey = (c * dy - s * dx) * flip
        g_min = cap_i
        c_min = np.inf
        for j in range(n):
            if not reach > surface[j]:     # the exact skip, before any trigonometry
                continue
            g, t = arc_pair(k[i], length[i], qx[j] * flip, qy[j] * flip, rho[j], ex, ey,
                            skip_i)
            g_min = min(g_min, g)
            c_min = min(c_min, t)
        if abs(v[i]) <= _STILL and c_min > 0.0:   # standing still: only what it touches
            c_min = np.inf
        gap[i] = g_min
        contact[i] = c_min


@_jit
def polyline_pair(pos, i, cx, cy, vx, vy, dt, rho):
    # polyline_gap for one (sample, obstacle) pair, operation for operation.
    K = pos.shape[1] - 1
    ax = pos[i, 0, 0] - cx
    ay = pos[i, 0, 1] - cy
    rr = rho * rho
    d2_min = np.inf
    first = np.inf
    for kk in range(K):
        t1 = dt * float(kk + 1)
        bx = pos[i, kk + 1, 0] - (cx + vx * t1)
        by = pos[i, kk + 1, 1] - (cy + vy * t1)
        dx = bx - ax
        dy = by - ay
        dd = dx * dx + dy * dy
        ad = ax * dx + ay * dy
        aa = ax * ax + ay * ay
        # t = clip(−ad/dd, 0, 1) (0 when the relative position does not move), with the
        # division only where it is not clipped: the same t, hence the same d².
        if ad >= 0.0:
            d2 = aa
        elif -ad >= dd:
            d2 = max(aa + (2.0 * ad + dd), 0.0)
        else:
            t = min(max(-ad / dd, 0.0), 1.0)
            d2 = max(aa + t * (2.0 * ad + t * dd), 0.0)
        d2_min = min(d2_min, d2)
        # The first contact: a later segment cannot start before this one's entry (≥ its k),
        # so once found the root is no longer needed.
        if first == np.inf:
            cc = aa - rr
            if cc <= 0.0:
                first = float(kk)
            elif dd > 0.0:
                disc = ad * ad - dd * cc
                if disc >= 0.0:
                    root = (-ad - math.sqrt(disc)) / dd
                    if root >= 0.0 and root <= 1.0:
                        first = float(kk) + root
        ax = bx
        ay = by
    if first == np.inf and ax * ax + ay * ay <= rr:
        first = float(K)
    return math.sqrt(d2_min) - rho, first


@_jit
def sampled_kernel(pos, v, dt, cx, cy, vx, vy, rho, cap, gap, contact):
    S = pos.shape[0]
    n = cx.size
    T = dt * (pos.shape[1] - 1)
    for i in range(S):
        speed = abs(v[i])
        g_min = cap[i]
        skip_i = max(cap[i], 0.0)     # floored at 0: no contact is dropped
        c_min = np.inf
        for j in range(n):
            dx = pos[i, 0, 0] - cx[j]
            dy = pos[i, 0, 1] - cy[j]
            r0 = math.sqrt(dx * dx + dy * dy)
            # Nothing on the relative path comes nearer than r0 - T·(|v| + |u|): skip the
            # pair when that stays above the cap (its gap would saturate, no contact).
            reach = T * (speed + math.sqrt(vx[j] * vx[j] + vy[j] * vy[j]))
            if r0 - rho[j] - reach > skip_i + 1e-9 * (1.0 + r0 + reach):
                continue
            g, f = polyline_pair(pos, i, cx[j], cy[j], vx[j], vy[j], dt, rho[j])
            g_min = min(g_min, g)
            c_min = min(c_min, f)
        gap[i] = g_min
        contact[i] = np.inf if c_min == np.inf else speed * dt * c_min


@_jit
def _block_sum(a, lo, n):
    # numpy's pairwise summation of a block of n <= 128 (8 interleaved partial sums).
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@_jit
def pairwise_sum(a, lo, n):
    """numpy's pairwise summation of ``a[lo:lo + n]`` (numpy/_core/src/umath/loops_utils.h:
    halves rounded down to a multiple of 8, blocks of at most 128), bit for bit.

    Written with an explicit stack: numba's on-disk cache does not reload recursive functions.
    """
    if n <= _PW_BLOCK:
        return _block_sum(a, lo, n)
    f_lo = np.empty(64, np.int64)     # frames: (start, length, children pushed); depth < 64
    f_n = np.empty(64, np.int64)
    f_state = np.empty(64, np.int64)
    vals = np.empty(64)
    top, nv = 0, 0
    f_lo[0], f_n[0], f_state[0] = lo, n, 0
    while top >= 0:
        m = f_n[top]
        if m <= _PW_BLOCK:
            vals[nv] = _block_sum(a, f_lo[top], m)
            nv += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if f_state[top] == 0:           # the left half first
            f_state[top] = 1
            f_lo[top + 1], f_n[top + 1], f_state[top + 1] = f_lo[top], half, 0
            top += 1
        elif f_state[top] == 1:         # then the right half
            f_state[top] = 2
            f_lo[top + 1], f_n[top + 1], f_state[top + 1] = f_lo[top] + half, m - half, 0
            top += 1
        else:                           # left + right, as the recursion adds them
            nv -= 1
            vals[nv - 1] = vals[nv - 1] + vals[nv]
            top -= 1
    return vals[0]


@_jit
def score_kernel(raw, mask, v, omega, w, use_sum, normalised, scores):
    # Rows 0 … w.size-1 enter G; every row is normalised (the result reports them all).
    n_terms, S = raw.shape
    for r in range(n_terms):
        for i in range(S):
            normalised[r, i] = raw[r, i] if mask[i] else 0.0
        if use_sum:
            total = pairwise_sum(normalised[r], 0, S)
            for i in range(S):
                normalised[r, i] = 0.0 if total == 0.0 else normalised[r, i] / total
    best = np.nan
    for i in range(S):
        if mask[i]:
            g = 0.0
            for r in range(w.size):
                g = g + w[r] * normalised[r, i]
            scores[i] = g
            if g == g and (best != best or g > best):   # NaN-skipping max (np.fmax)
                best = g
        else:
            scores[i] = np.nan
    if best != best:
        return -1
    floor = best - _TIE * max(1.0, abs(best))
    chosen = -1
    for i in range(S):
        if scores[i] >= floor:   # a tie: larger v, then smaller |ω|, then lower index
            if chosen < 0 or v[i] > v[chosen] or (
                    v[i] == v[chosen] and abs(omega[i]) < abs(omega[chosen])):
                chosen = i
    return chosen


def _require():
    if not available():
        raise ImportError("the compiled window-search backend needs numba "
                          "(pip install 'edwa-opt[fast]')")


def _caps(cap, n: int) -> np.ndarray:
    """The cap as one float64 per sample (a scalar broadcast): one compiled signature."""
    c = np.asarray(cap, dtype=np.float64)
    return np.full(n, float(c)) if c.ndim == 0 else _arr(c.reshape(n))


def _arr(a, dtype=np.float64) -> np.ndarray:
    """A C-contiguous, writable array of ``dtype`` (one compiled specialisation per kernel:
    numba types read-only and strided arrays apart). Cheaper than ``np.require``."""
    if type(a) is np.ndarray and a.dtype == dtype:
        flags = a.flags
        if flags.c_contiguous and flags.writeable:
            return a
    return np.array(a, dtype=dtype, order="C")


def static_gaps(pose, v, end_xy, k, length, decide, centers, rho, cap):
    """(S,) min gap (saturated at ``cap``, a scalar or one value per sample) and contact
    length of arcs from static discs.

    The compiled ``formulations.search._static_gaps`` (same arguments but the workspace, same
    results): per sample, the obstacles whose surface is farther than
    ``max(length + max(cap, 0), decide)`` are skipped before any trigonometry; the others get the closed
    form of :func:`formulations.geometry.arc_gap`.
    """
    _require()
    x, y, th = (float(c) for c in np.asarray(pose, dtype=float).reshape(3))
    end_xy = np.asarray(end_xy, dtype=float)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    v = _arr(v)
    gap, contact = np.empty(v.size), np.empty(v.size)
    static_kernel(x, y, math.cos(th), math.sin(th), v, _arr(k), _arr(length), _arr(decide),
             _arr(end_xy[:, 0]), _arr(end_xy[:, 1]), _arr(centers[:, 0]), _arr(centers[:, 1]),
             _arr(rho), _caps(cap, v.size), gap, contact)
    return gap, contact


def sampled_gaps(positions, v, dt, centers, velocities, rho, cap):
    """(S,) min gap (saturated at ``cap``, a scalar or one per sample) and contact length on
    the time grid.

    The compiled ``formulations.search._sampled_gaps``: :func:`formulations.geometry.polyline_gap`
    of the robot's positions (S, K+1, ≥2) relative to discs moving at constant ``velocities``,
    with each (sample, obstacle) pair skipped when ``|r₀| − ρ − T·(|v| + |u|)``, a lower bound of
    its gap over the horizon, stays above that sample's ``cap`` floored at 0 (its gap would
    saturate and it has no contact).
    """
    _require()
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 2)
    v = _arr(v)
    gap, contact = np.empty(v.size), np.empty(v.size)
    sampled_kernel(_arr(positions), v, float(dt), _arr(centers[:, 0]), _arr(centers[:, 1]),
              _arr(velocities[:, 0]), _arr(velocities[:, 1]), _arr(rho), _caps(cap, v.size),
              gap, contact)
    return gap, contact


def score_select(raw, admissible, commands, weights, use_sum: bool):
    """Eq. 12-14, G (eq. 5 / 9) and the choice, fused.

    Parameters
    ----------
    raw : array (R, S)
        The scored terms (``aim, dist, vel, progress``), each normalised.
    admissible : array of bool (S,)
    commands : array (S, 2)
    weights : array (≤ R,)
        The weights of the first rows, those that enter G (α, β, γ[, progress]).
    use_sum : bool
        Eq. 12-14 (True) or the raw terms (``normalisation="none"``).

    Returns
    -------
    normalised : ndarray (R, S)
    scores : ndarray (S,)
        NaN where inadmissible.
    chosen : int
        As :func:`formulations.search.select_sample` (-1 when nothing is admissible).
    """
    _require()
    raw = _arr(raw)
    cmds = np.asarray(commands, dtype=float).reshape(-1, 2)
    normalised = np.empty_like(raw)
    scores = np.empty(raw.shape[1])
    chosen = score_kernel(raw, _arr(admissible, np.bool_), _arr(cmds[:, 0]), _arr(cmds[:, 1]),
                     _arr(weights), bool(use_sum), normalised, scores)
    return normalised, scores, int(chosen)


_WARM = False


def warmup() -> bool:
    """Compile (or load from the on-disk cache) every kernel with tiny inputs, once a process.

    Returns False, doing nothing, when numba is not installed. Call it outside any timed step
    (a planner calls it when it is built).
    """
    global _WARM
    if not available():
        return False
    if _WARM:
        return True
    v = np.array([0.5, -0.2])
    pose = np.zeros(3)
    end = np.array([[1.0, 0.1], [-0.5, 0.0]])
    centers, rho = np.array([[1.0, 0.0]]), np.array([0.5])
    static_gaps(pose, v, end, np.array([0.2, 0.0]), np.array([1.5, 0.6]), np.array([0.1, 0.0]),
                centers, rho, 0.9)
    positions = np.zeros((2, 3, 3))
    positions[:, :, 0] = [[0.0, 0.05, 0.1], [0.0, -0.02, -0.04]]
    sampled_gaps(positions, v, 0.1, centers, np.array([[0.1, 0.0]]), rho, 0.9)
    score_select(np.ones((3, 2)), np.array([True, False]), np.array([[0.5, 0.0], [0.2, 0.1]]),
                 np.array([0.4, 0.3, 0.4]), True)
    _WARM = True
    return True
