"""The window search's per-pair pipeline and its scoring, compiled with numba (optional).

The numpy path of :mod:`formulations.search` is the reference; this module computes the same
numbers in compiled loops, fused per sample, so that a step pays a handful of calls instead of
a few hundred numpy dispatches. Every formula is the one of the numpy path, in the same order
of floating-point operations (except where noted for :func:`fused_search`):

- :func:`static_gaps`: for each sample, the exact skip of the obstacles whose surface lies
  farther than ``max(arc length + max(cap, 0), braking length)``, with that sample's cap
  (checked before any trigonometry), then
  the closed-form arc clearance and contact length of :func:`formulations.geometry.arc_gap`
  (``_arc_gap_kernel``, the module docstring of :mod:`formulations.geometry`) on the others,
  and the minimum over them (what ``formulations.search._static_gaps`` computes). Where the
  circle stays off the disc and the arc turns less than 3 rad, whether the circle's nearest
  point lies on the arc is decided by two cross products instead of atan2 (:func:`arc_pair`);
  the contact angle takes this module's :func:`atan2`.
- :func:`sampled_gaps`: the time-grid check of :func:`formulations.geometry.polyline_gap` for
  the Euler rollout and for moving obstacles (``formulations.search._sampled_gaps``), with the
  pairs skipped whose gap cannot fall below the cap within the horizon (see there).
- :func:`score_select`: eq. 12-14 over the admissible samples (the sums in numpy's pairwise
  order, so that the normalised terms are the same to the last bit), G of eq. 5 / 9 and the
  tie-break of :func:`formulations.search.select_sample`.
- :func:`fused_search`: the whole of :func:`formulations.search.window_search` in one call
  (``fused_kernel``), which the search takes whenever it covers the configuration (both
  presets do): V_c ∩ V_d and the braking command (eq. 1-2), the grid (``window_samples`` or
  the program's ``program_samples``), the end poses (what depends on ω alone once per grid
  column: the exact arc's chord, the Euler sum in closed form), the gaps above (the project's
  rules) or the program's end clearance and braking distance, eq. 3's V_m, the raw terms of
  ``objective_terms`` (eq. 6-8, 10, 11; eq. 7 as one atan2 of the two directions, all
  samples in one loop that vectorises), the
  scoring and choice, and the chosen command's trajectory. The per-sample arrays are filled
  as a by-product of the scoring (they cost a few stores) and handed out as read-only views
  of three blocks, with no copy (made when first asked for, ``formulations.search``). Here
  the trigonometric identities and :func:`atan2` (2 ulp) change the rounding (a few ulp,
  ~1e-15 of the poses): the tests compare with the numpy path to 1e-12, identical commands
  and choices.

numba is imported with this module, which :mod:`formulations.search` imports only when a
backend other than ``"numpy"`` is asked for; :func:`available` tells whether it is installed. The kernels are
compiled with ``cache=True`` (to ``__pycache__`` or numba's user cache) and
``fastmath=False`` (no reassociation: the results must equal the numpy path's) and
``error_model="numpy"`` (a division by zero gives inf or NaN as in numpy instead of raising;
without the checks the loops vectorise; every division here is guarded or cannot meet 0);
:func:`warmup` compiles or loads them with tiny inputs, which a planner calls when it is built so
that no timed step pays for it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["available", "warmup", "static_gaps", "sampled_gaps", "score_select", "atan2",
           "fused_search"]

# Constants of the numpy path, imported where they are defined (frozen into the kernels).
from .geometry import _FLAT, _NEVER  # noqa: E402
from .search import _STILL, TIE_TOLERANCE as _TIE  # noqa: E402

_PW_BLOCK = 128      # numpy's pairwise-summation block (PW_BLOCKSIZE)

try:   # numba is optional: without it the kernels stay plain (never called) functions
    from numba import njit as _njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    _njit = None

_TWO_PI = 2.0 * np.pi
_SECTOR = 3.0     # rad: arcs turning less (below π with room for rounding) take arc_pair's
                  # atan2-free test of the nearest point


def available() -> bool:
    """True when numba can be imported (the compiled backend can be used)."""
    return _njit is not None


def _jit(fn):
    return fn if _njit is None else _njit(cache=True, fastmath=False, nogil=True,
                                          error_model="numpy")(fn)


# fdlibm's atan (s_atan.c: reduction to |t| < 7/16 and an odd polynomial of degree 23, error
# below 1 ulp) with its four reduction intervals as selects, so that a loop of it vectorises.
_AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
       -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
       6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
       -3.65315727442169155270e-02, 1.62858201153657823623e-02)
_PI_LO = 1.2246467991473531772e-16


@_jit
def atan2(y, x):
    """``math.atan2(y, x)`` to 2 ulp (the quotient's rounding and atan's; the libm's result is
    correctly rounded, 82 % of these are the same bits), branch-free: about a third of the
    libm's time in a loop that vectorises."""
    ay = abs(y)
    ax = abs(x)
    r = ay / ax if ax > 0.0 else (1e300 if ay > 0.0 else 0.0)
    r = min(r, 1e300)          # atan(r) = π/2 to the last bit beyond 2^66
    # t = (A·r − B)/(C·r + D): r, (2r − 1)/(2 + r), (r − 1)/(r + 1), (r − 1.5)/(1 + 1.5r),
    # −1/r, and atan(r) = hi + atan(t) with hi + lo = atan(0, 1/2, 1, 3/2, ∞).
    if r < 0.4375:
        A, B, C, D, hi, lo = 1.0, 0.0, 0.0, 1.0, 0.0, 0.0
    elif r < 0.6875:
        A, B, C, D = 2.0, 1.0, 1.0, 2.0
        hi, lo = 4.63647609000806093515e-01, 2.26987774529616870924e-17
    elif r < 1.1875:
        A, B, C, D = 1.0, 1.0, 1.0, 1.0
        hi, lo = 7.85398163397448278999e-01, 3.06161699786838301793e-17
    elif r < 2.4375:
        A, B, C, D = 1.0, 1.5, 1.5, 1.0
        hi, lo = 9.82793723247329054082e-01, 1.39033110312309984516e-17
    else:
        A, B, C, D = 0.0, 1.0, 1.0, 0.0
        hi, lo = 1.57079632679489655800e+00, 6.12323399573676603587e-17
    t = (A * r - B) / (C * r + D)
    z = t * t
    w = z * z
    s1 = z * (_AT[0] + w * (_AT[2] + w * (_AT[4] + w * (_AT[6] + w * (_AT[8] + w * _AT[10])))))
    s2 = w * (_AT[1] + w * (_AT[3] + w * (_AT[5] + w * (_AT[7] + w * _AT[9]))))
    a = hi - ((t * (s1 + s2) - lo) - t)
    if math.copysign(1.0, x) < 0.0:      # the left half-plane (e_atan2.c: π − (z − π_lo))
        a = math.pi - (a - _PI_LO)
    if x != x or y != y:
        return x + y
    return math.copysign(a, y)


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
    if d > rho and abs(k) * S < _SECTOR:
        # No contact (the circle stays off the disc): only whether the circle's point nearest
        # the disc lies on the arc matters, here without atan2. That point is at the angle φ
        # of u = (a, k·q_x) from the start, the end at θ = k·S with (cos θ, sin θ) =
        # (1 − k·e_y, k·e_x) (the end lies on the circle); with |θ| < π, φ lies in [0, θ]
        # (k > 0; mirrored for k < 0) when q_x ≥ 0, u × (cos θ, sin θ) has the sign of k
        # and u points within a right angle of the bisector (1 + cos θ, sin θ) (which
        # excludes φ = π when θ = 0). It differs from atan2's "ahead ≤ S" only where φ ≈ 0
        # or θ, where d and the nearer end distance agree to second order (a few ulp).
        c_end = 1.0 - k * ey
        s_end = k * ex
        cross = a * s_end - kqx * c_end
        if qx >= 0.0 and (cross >= 0.0 if k > 0.0 else cross <= 0.0) and \
                a * (1.0 + c_end) + kqx * s_end >= 0.0:
            g2 = d * d
        else:
            dx = ex - qx
            dy = ey - qy
            g2 = min(dx * dx + dy * dy, q2)
        return math.sqrt(g2) - rho, np.inf
    s_star = atan2(kqx, a) * inv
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
        half = h * (math.asin(x) / x)
        entry = s_star - half
        if entry < 0.0:   # on the surface by rounding (s = 0 in [entry, exit]) or next turn
            entry = 0.0 if s_star + half >= 0.0 else entry + period
        contact = entry if entry < _NEVER else np.inf
    else:
        contact = np.inf
    return gap, contact


@_jit
def static_kernel(px, py, c, s, v, k, length, decide, ex_w, ey_w, mx_w, my_w, cx, cy, rho,
                  cap, gap, contact):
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
    # Nearest surface first, so that each sample stops at the first disc beyond its reach
    # (the minimum over the rest does not depend on the order).
    order = np.argsort(surface)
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
        half = 0.5 * length[i]
        for jj in range(n):
            j = order[jj]
            if not reach > surface[j]:     # the exact skip, before any trigonometry
                break
            mdx = cx[j] - mx_w[i]
            mdy = cy[j] - my_w[i]
            dm2 = mdx * mdx + mdy * mdy
            if not surface[j] < decide[i]:
                # The disc cannot cut the braking length; skip it too when it stays farther
                # than the cap from the whole arc: every point of the arc lies within half
                # its length of its midpoint (_static_gaps, the same test).
                t_cap = half + skip_i + rho[j]
                t_cap = t_cap + 1e-9 * (1.0 + t_cap)
                if dm2 > t_cap * t_cap:
                    continue
            # Against the smallest gap so far (floored at 0: no contact is dropped): a disc
            # whose contact (≥ its surface distance) cannot come before the first so far and
            # which stays farther from the arc than that gap changes neither minimum.
            thr = max(g_min, 0.0)
            if surface[j] > c_min + 1e-9 * (1.0 + surface[j]):
                t_run = half + thr + rho[j]
                t_run = t_run + 1e-9 * (1.0 + t_run)
                if dm2 > t_run * t_run:
                    continue
            g, t = arc_pair(k[i], length[i], qx[j] * flip, qy[j] * flip, rho[j], ex, ey,
                            thr)
            g_min = min(g_min, g)
            c_min = min(c_min, t)
        if abs(v[i]) <= _STILL and c_min > 0.0:   # standing still: only what it touches
            c_min = np.inf
        gap[i] = g_min
        contact[i] = c_min


_CHUNK = 5     # segments per bounding disc of the time-grid culling


@_jit
def polyline_pair(pos, i, cx, cy, vx, vy, dt, rho, use, nch):
    # polyline_gap for one (sample, obstacle) pair, operation for operation, over the chunks
    # of _CHUNK segments with use[q] (the others cannot come within the cap, see
    # sampled_kernel: they change neither the saturated gap nor the first contact).
    K = pos.shape[1] - 1
    rr = rho * rho
    d2_min = np.inf
    first = np.inf
    ax = pos[i, 0, 0] - cx
    ay = pos[i, 0, 1] - cy
    done_last = K == 0
    for q in range(nch):
        if not use[q]:
            continue
        k0 = q * _CHUNK
        k1 = min(K, k0 + _CHUNK)
        if k0 > 0:     # the chunk's first vertex, as the previous segment's end computes it
            t0 = dt * float(k0)
            ax = pos[i, k0, 0] - (cx + vx * t0)
            ay = pos[i, k0, 1] - (cy + vy * t0)
        for kk in range(k0, k1):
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
            # The first contact: a later segment cannot start before this one's entry (≥ its
            # k), so once found the root is no longer needed.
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
        done_last = k1 == K
    if first == np.inf and done_last and ax * ax + ay * ay <= rr:
        first = float(K)
    if d2_min == np.inf and K == 0:
        d2_min = ax * ax + ay * ay
    return math.sqrt(d2_min) - rho, first


@_jit
def sampled_kernel(pos, v, dt, cx, cy, vx, vy, rho, cap, gap, contact, lazy, x0, y0, th0, om,
                   integ):
    # ``lazy``: pos[i] is rolled out here (from x0, y0, th0, v, om: Euler for integ = 1, the
    # exact arcs otherwise) the first time a pair of sample i passes the whole-pair test.
    S = pos.shape[0]
    n = cx.size
    K = pos.shape[1] - 1
    T = dt * K
    nch = (K + _CHUNK - 1) // _CHUNK
    mx = np.empty(max(nch, 1))     # per chunk: a vertex near its middle, the largest
    my = np.empty(max(nch, 1))     # distance from it to the chunk's vertices, its time and
    mr = np.empty(max(nch, 1))     # the largest time from it to the chunk's instants
    mt = np.empty(max(nch, 1))
    mh = np.empty(max(nch, 1))
    use = np.empty(max(nch, 1), np.bool_)
    # Nearest discs first (from the common start), so that the running minimum gap, against
    # which the later pairs are culled, falls early; the minima do not depend on the order.
    r_start = np.empty(n)
    u_abs = np.empty(n)
    sx0 = x0 if lazy else (pos[0, 0, 0] if S else 0.0)     # the common start
    sy0 = y0 if lazy else (pos[0, 0, 1] if S else 0.0)
    for j in range(n):
        dx = sx0 - cx[j]
        dy = sy0 - cy[j]
        r_start[j] = math.sqrt(dx * dx + dy * dy) - rho[j]
        u_abs[j] = math.sqrt(vx[j] * vx[j] + vy[j] * vy[j])
    order = np.argsort(r_start)
    for i in range(S):
        speed = abs(v[i])
        g_min = cap[i]
        c_min = np.inf
        ready = False       # the rollout (when lazy) and the chunks' discs, on first need
        for jj in range(n):
            j = order[jj]
            # Against the smallest gap so far, floored at 0 (the cap at first): a part of
            # the relative path that stays farther than ρ + that from the disc can neither
            # lower the gap nor touch (no contact is dropped).
            thr = max(g_min, 0.0)
            # Nothing on the relative path comes nearer than r0 - T·(|v| + |u|).
            u = u_abs[j]
            reach = T * (speed + u)
            if r_start[j] - reach > thr + 1e-9 * (1.0 + r_start[j] + rho[j] + reach):
                continue
            if not ready:
                ready = True
                if lazy:
                    if integ == 1:
                        _euler(x0, y0, th0, v[i], om[i], dt, K, pos, i)
                    else:   # rollout(integrator="exact"): arc_pose at t = k·dt
                        for kk in range(K + 1):
                            px, py, pt = _arc(x0, y0, th0, v[i], om[i], float(kk) * dt)
                            pos[i, kk, 0] = px
                            pos[i, kk, 1] = py
                            pos[i, kk, 2] = pt
                for q in range(nch):
                    k0 = q * _CHUNK
                    k1 = min(K, k0 + _CHUNK)
                    km = (k0 + k1) // 2
                    mx[q] = pos[i, km, 0]
                    my[q] = pos[i, km, 1]
                    r = 0.0
                    for kk in range(k0, k1 + 1):
                        ddx = pos[i, kk, 0] - mx[q]
                        ddy = pos[i, kk, 1] - my[q]
                        r = max(r, math.sqrt(ddx * ddx + ddy * ddy))
                    mr[q] = r
                    mt[q] = dt * km
                    mh[q] = dt * max(km - k0, k1 - km)
            # Per chunk: every relative position on it lies within mr + |u|·mh of the middle
            # vertex's (the relative path is linear between instants: convex).
            any_use = K == 0
            for q in range(nch):
                ox = mx[q] - (cx[j] + vx[j] * mt[q])
                oy = my[q] - (cy[j] + vy[j] * mt[q])
                t_q = mr[q] + u * mh[q] + rho[j] + thr
                t_q = t_q + 1e-9 * (1.0 + t_q)
                use[q] = not (ox * ox + oy * oy > t_q * t_q)
                any_use = any_use or use[q]
            if not any_use:
                continue
            g, f = polyline_pair(pos, i, cx[j], cy[j], vx[j], vy[j], dt, rho[j], use, nch)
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
    return _pairwise(a, lo, n, np.empty((3, 64), np.int64), np.empty(64))


@_jit
def _pairwise(a, lo, n, frames, vals):
    # pairwise_sum with its stack given: frames (start, length, children pushed), depth < 64.
    if n <= _PW_BLOCK:
        return _block_sum(a, lo, n)
    f_lo = frames[0]
    f_n = frames[1]
    f_state = frames[2]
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
    frames = np.empty((3, 64), np.int64)    # pairwise_sum's stack, once
    vals = np.empty(64)
    for r in range(n_terms):
        for i in range(S):
            normalised[r, i] = raw[r, i] if mask[i] else 0.0
        if use_sum:
            total = _pairwise(normalised[r], 0, S, frames, vals)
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


# --- the fused step: grid, prediction, gaps, terms, eq. 12-14, G and the choice in one call ---
# Each function restates a formula of the numpy path (cited), with numpy's order of operations;
# tests/formulations/test_search_kernel.py checks every one against that reference.

_EPS = 2.220446049250313e-16    # np.finfo(float).eps: np.sinc's stand-in for 0
_DEG = 180.0 / math.pi          # np.degrees multiplies by 180/π
_GRID_TOL = 1e-9                # formulations.program_rules.GRID_TOLERANCE
_MERGE = 1e-12                  # formulations.window._MERGE_TOL
# Rows of the per-sample block the fused step fills: the four scored terms first (contiguous,
# as score_kernel takes them), then the other terms, the gaps and G.
_R_AIM, _R_CLEAR, _R_VEL, _R_PROG = 0, 1, 2, 3
_R_HEAD, _R_DIST, _R_DH, _R_DEG = 4, 5, 6, 7
_R_GAP, _R_CONTACT, _R_SCORE = 8, 9, 10
_R_NORM = 11                    # 11 … 14: the normalised scored terms
_N_ROWS = 15


@_jit
def _sinc(x):
    # formulations.backend.sinc, numpy's np.sinc(x / π) = sin(y)/y with y = π·(x/π).
    y = math.pi * (x / math.pi)
    if y == 0.0:
        y = _EPS
    return math.sin(y) / y


@_jit
def _arc(x, y, th, v, w, t):
    # formulations.dynamics.arc_pose: the exact arc of (v, ω) held for t (the module's
    # closed form, half-angle chord).
    half = w * t / 2
    step = v * t * _sinc(half)
    return x + step * math.cos(th + half), y + step * math.sin(th + half), th + w * t


@_jit
def _euler(x0, y0, th0, v, w, dt, K, pos, i):
    # formulations.dynamics.rollout(integrator="euler"): θ_k = θ₀ + ω·(k·dt), the position
    # summed in order (cumsum) from the headings of steps 0 … k−1; cos/sin θ_k by rotating
    # by ω·dt each step (two calls a sample instead of two a step; rounding grows ~k ulp).
    ax = 0.0
    ay = 0.0
    pos[i, 0, 0] = x0
    pos[i, 0, 1] = y0
    pos[i, 0, 2] = th0
    c = math.cos(th0)
    s = math.sin(th0)
    cb = math.cos(w * dt)
    sb = math.sin(w * dt)
    vdt = v * dt
    for kk in range(K):
        ax += vdt * c
        ay += vdt * s
        c, s = c * cb - s * sb, s * cb + c * sb
        pos[i, kk + 1, 0] = x0 + ax
        pos[i, kk + 1, 1] = y0 + ay
        pos[i, kk + 1, 2] = th0 + w * (float(kk + 1) * dt)


@_jit
def _arc_column(c0, s0, w, t):
    # arc_pose (formulations.dynamics) for one ω, whatever v: with the half angle ωt/2,
    # sinc(ωt/2) (the chord's factor: the end position is p₀ + v·t·sinc·(cos, sin)(θ₀ + ωt/2)),
    # and cos/sin of the chord direction θ₀ + ωt/2 and of the end heading θ₀ + ωt by the
    # addition formulas from cos/sin θ₀: two trigonometric calls per grid column instead of
    # five per sample; the same pose to a few ulp.
    half = w * t / 2
    sh = math.sin(half)
    ch = math.cos(half)
    sinc = sh / half if half != 0.0 else 1.0
    c1 = c0 * ch - s0 * sh
    s1 = s0 * ch + c0 * sh
    return sinc, c1, s1, c1 * ch - s1 * sh, s1 * ch + c1 * sh


@_jit
def _euler_column(th0, w, dt, K):
    # rollout(integrator="euler")'s end pose for one ω: x_K = x₀ + v·dt·Σ_{k<K} cos θ_k with
    # θ_k = θ₀ + ω·(k·dt), the sum in closed form (Lagrange's identity
    # Σ cos(a + k·b) = sin(K·b/2)/sin(b/2)·cos(a + (K−1)·b/2)), the cumulative sum's value to
    # K ulp; returns the two sums and cos/sin of the end heading θ_K.
    b2 = w * dt / 2
    sb = math.sin(b2)
    ratio = float(K) if sb == 0.0 else math.sin(K * b2) / sb
    mid = th0 + (K - 1) * b2
    th = th0 + w * (float(K) * dt)
    return ratio * math.cos(mid), ratio * math.sin(mid), math.cos(th), math.sin(th)


@_jit
def _grid_axis(lo, hi, res, count, inc, n_inc):
    # formulations.window.grid_axis: both ends, evenly spaced values (axis_count from the
    # resolution, or ``count``), the included values merged within _MERGE_TOL.
    if count < 0:
        width = hi - lo
        if width <= 0:
            count = 1
        else:
            ratio = width / res
            count = max(int(math.ceil(ratio - 1e-9 * max(1.0, ratio))), 1) + 1
    if not hi > lo:
        count = 1
    m = float(max(count - 1, 1))
    vals = np.empty(count + n_inc)
    for i in range(count):
        vals[i] = lo + (hi - lo) * (float(i) / m)
    vals[count - 1] = hi
    n = count
    for q in range(n_inc):
        c = inc[q]
        if not (lo - _MERGE <= c <= hi + _MERGE):
            continue
        c = min(max(c, lo), hi)
        i = 0
        while i < n and vals[i] < c:      # np.searchsorted(values, c), side="left"
            i += 1
        above = i < n and vals[i] - c <= _MERGE
        below = i > 0 and c - vals[i - 1] <= _MERGE
        if not (above or below):
            for r in range(n, i, -1):
                vals[r] = vals[r - 1]
            vals[i] = c
            n += 1
    return vals[:n]


@_jit
def _program_axis(lo, hi, step):
    # formulations.program_rules.program_axis: lo + k·step up to hi, the last value set to hi
    # when within the tolerance (or past it).
    ratio = (hi - lo) / step
    tol = _GRID_TOL * max(1.0, ratio)
    n = int(math.floor(ratio + tol))
    vals = np.empty(n + 1)
    for k in range(n + 1):
        vals[k] = lo + step * float(k)
    last = vals[n]
    if last > hi or last == hi or abs(hi - last) <= tol * step:
        vals[n] = hi
    return vals


@_jit
def _heading_errors(ex, ey, ce, se, gx, gy, out):
    # Eq. 7's heading error of every sample, atan2(|h × g|, h · g) of the heading h and the
    # direction g to the goal (heading_error: their angle in [0, π]; one call instead of
    # three), in loops that vectorise; _terms takes over where the end is on the goal.
    # cos / sin of the end heading per grid column (ce, se), the samples v-major.
    nw = ce.size
    for a in range(out.size // nw):
        for b in range(nw):
            i = a * nw + b
            dx = gx - ex[i]
            dy = gy - ey[i]
            out[i] = atan2(abs(ce[b] * dy - se[b] * dx), ce[b] * dx + se[b] * dy)


@_jit
def _terms(blk, i, x, y, th, err, v, l, gx, gy, span, L, v_min, v_max, vel_rule, dh, error):
    # formulations.costs.objective_terms at the end pose (x, y, θ) with eq. 7's heading error
    # ``err`` (_heading_errors): eq. 11's Dist, eq. 10's Dh (``reading``), eq. 6's
    # dist = min(max(l/L, 0), 1), eq. 8's vel (``rule``), the progress 1 − Dist floored at 0
    # (floored_progress), and aim.
    dx = gx - x
    dy = gy - y
    if dx == 0.0 and dy == 0.0:   # on the goal: atan2(0, 0) = 0 is the bearing, as numpy's
        a = -th
        err = abs(math.atan2(math.sin(a), math.cos(a)))
    h = 1 - err / math.pi
    d = math.sqrt(dx * dx + dy * dy) / span
    blk[_R_HEAD, i] = h
    blk[_R_DIST, i] = d
    blk[_R_DH, i] = 1 - d * (1 - h) if error else d * h
    blk[_R_CLEAR, i] = min(max(l / L, 0.0), 1.0)
    if v_min == 0:
        blk[_R_VEL, i] = v / v_max
    elif vel_rule == 0:
        blk[_R_VEL, i] = (v - v_min) / (v_max - v_min)
    else:
        blk[_R_VEL, i] = max(v, 0.0) / v_max
    blk[_R_PROG, i] = max(1 - d, 0.0)
    blk[_R_DEG, i] = 180.0 - err * _DEG       # program_heading(fold=True)
    blk[_R_AIM, i] = blk[_R_DH, i] if dh else h
    return err


@_jit
def fused_kernel(st, ip, fp, w, obs, gap_cap):
    """One window search (no approach, the end progress): see :func:`fused_search`.

    ``st``: pose, velocity, goal, start, robot radius and the five limits; ``obs``: rows
    x, y, ρ, u_x, u_y, moving (0/1) of the discs; ``ip``, ``fp``, ``w``: the configuration's
    constants (:func:`_config`)."""
    x0, y0, th0, v0, w0 = st[0], st[1], st[2], st[3], st[4]
    gx, gy, sx, sy, r_robot = st[5], st[6], st[7], st[8], st[9]
    v_min, v_max, om_max, acc, alpha = st[10], st[11], st[12], st[13], st[14]
    cx, cy, rho, vx, vy = obs[0], obs[1], obs[2], obs[3], obs[4]
    moving = obs[5] != 0.0
    grid, integ, rules, omega_rule, use_sum = ip[0], ip[1], ip[2], ip[3], ip[4]
    dh, error, vel_rule, head_prog, K = ip[5], ip[6], ip[7], ip[8], ip[9]
    n_v, n_w = ip[10], ip[11]
    dt, T, dv, dw, margin, L, cap0, end_cap = (fp[0], fp[1], fp[2], fp[3], fp[4], fp[5],
                                               fp[6], fp[7])
    # V_c ∩ V_d (eq. 1-2, formulations.window.dynamic_window) and the braking command
    # (braking_command: (0, 0) clipped to the window).
    v_lo, v_hi = max(v_min, v0 - acc * dt), min(v_max, v0 + acc * dt)
    w_lo, w_hi = max(-om_max, w0 - alpha * dt), min(om_max, w0 + alpha * dt)
    if v_lo > v_hi:
        v_lo = v_hi = v_min if v0 < v_min else v_max
    if w_lo > w_hi:
        w_lo = w_hi = -om_max if w0 < -om_max else om_max
    bv = min(max(0.0, v_lo), v_hi)
    bw = min(max(0.0, w_lo), w_hi)
    # The grid (step 1): window_samples with the current and the braking command included,
    # or the program's program_samples.
    if grid == 0:
        iv = np.empty(2)
        iw = np.empty(2)
        n_inc = 0
        for q in range(2):      # window_samples keeps the included commands inside the window
            cv, cw = (v0, w0) if q == 0 else (bv, bw)
            if (v_lo - _MERGE <= cv <= v_hi + _MERGE) and (w_lo - _MERGE <= cw <= w_hi + _MERGE):
                iv[n_inc] = cv
                iw[n_inc] = cw
                n_inc += 1
        vs = _grid_axis(v_lo, v_hi, dv, n_v, iv, n_inc)
        ws = _grid_axis(w_lo, w_hi, dw, n_w, iw, n_inc)
    else:
        vs = _program_axis(v_lo, v_hi, dv)
        ws = _program_axis(w_lo, w_hi, dw)
    S = vs.size * ws.size
    # The outputs but the per-sample rows and flags, in one buffer (fewer arrays to hand
    # back to Python): commands (S, 2), end poses (S, 3), the trajectory (K + 1, 3), the
    # window (4) and the braking command (2) (fused_search; formulations.search makes the
    # views).
    out = np.empty(5 * S + 3 * (K + 1) + 6)
    cmds = out[0:2 * S].reshape((S, 2))
    end = out[2 * S:5 * S].reshape((S, 3))
    traj = out[5 * S:5 * S + 3 * (K + 1)].reshape((1, K + 1, 3))
    o_win = 5 * S + 3 * (K + 1)
    out[o_win] = v_lo
    out[o_win + 1] = v_hi
    out[o_win + 2] = w_lo
    out[o_win + 3] = w_hi
    out[o_win + 4] = bv
    out[o_win + 5] = bw
    v = np.empty(S)
    om = np.empty(S)
    for a in range(vs.size):
        for b in range(ws.size):
            cmds[a * ws.size + b, 0] = vs[a]
            cmds[a * ws.size + b, 1] = ws[b]
            v[a * ws.size + b] = vs[a]
            om[a * ws.size + b] = ws[b]
    n = cx.size
    blk = np.empty((_N_ROWS, S))
    flags = np.zeros((2, S), np.bool_)      # collision, braking
    span = max(math.hypot(gx - sx, gy - sy), 1e-9)
    n_moving = 0
    for j in range(n):
        n_moving += moving[j]
    # The rollout only where the time grid needs it (the project's rules with the Euler
    # polyline or moving discs), and there per sample on first need (sampled_kernel's lazy
    # rollout); the program's rules need the end poses alone.
    need_pos = rules == 0 and ((integ == 1 and n > 0) or n_moving > 0)
    pos = np.empty((S if need_pos else 0, K + 1, 3))
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    ex = np.empty(S)     # the end positions, contiguous (for the loops that vectorise)
    ey = np.empty(S)
    # What depends on ω alone, once per grid column (v-major grid: sample a·n_ω + b).
    nw = ws.size
    col = np.empty((5, nw))
    for b in range(nw):
        if integ == 1:
            col[0, b], col[1, b], col[3, b], col[4, b] = _euler_column(th0, ws[b], dt, K)
        else:
            col[2, b], col[0, b], col[1, b], col[3, b], col[4, b] = _arc_column(c0, s0,
                                                                             ws[b], T)
    for i in range(S):
        b = i % nw
        if integ == 1:      # x₀ + v·dt·Σ cos θ_k
            end[i, 0] = x0 + v[i] * dt * col[0, b]
            end[i, 1] = y0 + v[i] * dt * col[1, b]
            end[i, 2] = th0 + om[i] * (float(K) * dt)
        else:               # x₀ + (v·T)·sinc·cos(θ₀ + ωT/2), the end at T = K·dt
            step = v[i] * T * col[2, b]
            end[i, 0] = x0 + step * col[0, b]
            end[i, 1] = y0 + step * col[1, b]
            end[i, 2] = th0 + om[i] * T
        ex[i] = end[i, 0]
        ey[i] = end[i, 1]
    _heading_errors(ex, ey, col[3], col[4], gx, gy, blk[_R_DEG])    # read by _terms, then replaced
    if rules == 0:
        # Steps 2-3 by the project's rules (formulations.search._evaluate_project): the
        # per-sample cap, the closed-form arcs for static discs, the time grid for the rest.
        cap = np.empty(S)
        m = gap_cap.size    # 0: none, 1: a scalar, S: one per sample (else refused outside)
        for i in range(S):
            cap[i] = cap0 if (m != 1 and m != S) else min(cap0, gap_cap[0 if m == 1 else i])
        gap = blk[_R_GAP]          # the gap until l replaces it below
        contact = blk[_R_CONTACT]
        if n > n_moving and integ == 0:
            kk_ = np.empty(S)
            length = np.empty(S)
            decide = np.empty(S)
            for i in range(S):
                speed = abs(v[i])
                go = speed > _STILL
                kk_[i] = om[i] / speed if go else 0.0
                length[i] = speed * T if go else 0.0
                wa = abs(om[i])
                bl = speed * speed / (2.0 * acc)        # braking_length (eq. 3)
                if omega_rule == 0:
                    bl = max(bl, wa * wa / (2.0 * alpha))
                elif omega_rule == 1:
                    bl = max(bl, speed * wa / (2.0 * alpha))
                decide[i] = bl
            # The arcs' midpoints (at T/2), per grid column as the end poses.
            mxw = np.empty(S)
            myw = np.empty(S)
            for b in range(nw):
                col[2, b], col[0, b], col[1, b], col[3, b], col[4, b] = _arc_column(
                    c0, s0, ws[b], 0.5 * T)
            for i in range(S):
                b = i % nw
                step = v[i] * (0.5 * T) * col[2, b]
                mxw[i] = x0 + step * col[0, b]
                myw[i] = y0 + step * col[1, b]
            ns = n - n_moving
            scx, scy, srho = np.empty(ns), np.empty(ns), np.empty(ns)
            q = 0
            for j in range(n):
                if not moving[j]:
                    scx[q], scy[q], srho[q] = cx[j], cy[j], rho[j]
                    q += 1
            static_kernel(x0, y0, math.cos(th0), math.sin(th0), v, kk_, length, decide, ex,
                          ey, mxw, myw, scx, scy, srho, cap, gap, contact)
        else:
            for i in range(S):
                gap[i] = cap[i]
                contact[i] = np.inf
        n_sampled = n if integ == 1 else n_moving
        if n_sampled > 0:
            mcx, mcy, mrho = np.empty(n_sampled), np.empty(n_sampled), np.empty(n_sampled)
            mvx, mvy = np.empty(n_sampled), np.empty(n_sampled)
            q = 0
            for j in range(n):
                if integ == 1 or moving[j]:
                    mcx[q], mcy[q], mrho[q], mvx[q], mvy[q] = cx[j], cy[j], rho[j], vx[j], vy[j]
                    q += 1
            g2 = np.empty(S)
            c2 = np.empty(S)
            sampled_kernel(pos, v, dt, mcx, mcy, mvx, mvy, mrho, cap, g2, c2, True, x0, y0,
                           th0, om, integ)
            for i in range(S):
                gap[i] = min(gap[i], g2[i])
                contact[i] = min(contact[i], c2[i])
        for i in range(S):
            flags[0, i] = gap[i] <= 0.0
            # braking_admissible (eq. 3's V_m) on the contact length
            speed = abs(v[i])
            wa = abs(om[i])
            dist = contact[i]
            ok = speed * speed <= 2.0 * dist * acc
            if omega_rule == 0:
                ok = ok and wa * wa <= 2.0 * dist * alpha
            elif omega_rule == 1:
                if speed > 0:
                    t_c = dist / speed
                else:
                    t_c = np.inf if dist > 0 else 0.0
                ok = ok and wa <= 2.0 * alpha * t_c
            flags[1, i] = not ok
            l = min(gap[i], cap[i]) + margin      # l of eq. 6, saturated at L
            blk[_R_GAP, i] = l
            _terms(blk, i, end[i, 0], end[i, 1], end[i, 2], blk[_R_DEG, i], v[i], l, gx, gy,
                   span, L, v_min, v_max, vel_rule, dh, error)
    else:
        # The program's rules (formulations.program_rules.evaluate_program_samples): the end
        # clearance capped (end_clearance), the discrete braking distance (braking_distance),
        # "clearance > braking distance" (braking_admissible_end), and its heading in degrees.
        stp = acc * dt
        ecx = np.empty(n)      # the discs at the horizon's end (static ones: + 0)
        ecy = np.empty(n)
        far = np.empty(n)      # squared centre distance beyond which a disc is past the cap
        for j in range(n):
            ecx[j] = cx[j] + T * vx[j]
            ecy[j] = cy[j] + T * vy[j]
            reach = end_cap + rho[j] + r_robot
            far[j] = (reach + 1e-9 * (1.0 + reach)) ** 2
        for i in range(S):
            c = np.inf
            for j in range(n):
                dx = end[i, 0] - ecx[j]
                dy = end[i, 1] - ecy[j]
                d2 = dx * dx + dy * dy
                if d2 > far[j]:     # its clearance exceeds the cap: min(…, cap) drops it
                    continue
                # ‖p − c‖ − r − r_robot (surface_distance; √ instead of hypot: ≤ 1 ulp)
                c = min(c, math.sqrt(d2) - rho[j] - r_robot)
            c = min(c, end_cap)
            speed = abs(v[i])
            nb = float(math.ceil(speed / stp))
            bd = nb * speed * dt - stp * dt * nb * (nb - 1) / 2
            flags[0, i] = c <= 0.0
            flags[1, i] = (not flags[0, i]) and not (c > bd)
            blk[_R_GAP, i] = c
            blk[_R_CONTACT, i] = np.inf
            _terms(blk, i, end[i, 0], end[i, 1], end[i, 2], blk[_R_DEG, i], v[i], c, gx, gy,
                   span, L, v_min, v_max, vel_rule, dh, error)
            if head_prog:   # heading := degrees; Dh and aim from it (eq. 10)
                hd = blk[_R_DEG, i]
                d = blk[_R_DIST, i]
                blk[_R_HEAD, i] = hd
                blk[_R_DH, i] = 1 - d * (1 - hd) if error else d * hd
                blk[_R_AIM, i] = blk[_R_DH, i] if dh else hd
    # Step 4-5: eq. 12-14 over the admissible samples, G and the choice (score_kernel).
    mask = np.empty(S, np.bool_)
    for i in range(S):
        mask[i] = not (flags[0, i] or flags[1, i])
    chosen = score_kernel(blk[0:4], mask, v, om, w, use_sum != 0,
                          blk[_R_NORM:_R_NORM + 4], blk[_R_SCORE])
    cv = cmds[chosen, 0] if chosen >= 0 else bv
    cw = cmds[chosen, 1] if chosen >= 0 else bw
    if integ == 1:
        _euler(x0, y0, th0, cv, cw, dt, K, traj, 0)
    else:
        for kk in range(K + 1):
            px, py, pt = _arc(x0, y0, th0, cv, cw, float(kk) * dt)
            traj[0, kk, 0] = px
            traj[0, kk, 1] = py
            traj[0, kk, 2] = pt
    return out, blk, flags, chosen


_CONFIGS: dict = {}


def _config(weights, settings):
    """The fused step's constants of one (weights, settings) pair, cached by identity (both are
    frozen dataclasses, kept referenced so that the ids stay theirs); None when the fused step
    does not cover the configuration."""
    key = (id(weights), id(settings))
    hit = _CONFIGS.get(key)
    if hit is not None and hit[0] is weights and hit[1] is settings:
        return hit[2]
    from .search import check_rules, default_gap_cap
    if not settings.program_rules:
        rules = 0
    elif settings.clearance_rule == "end" and settings.admissibility == "end_braking":
        rules = 1
        check_rules(weights, settings)
    else:
        rules = -1      # the mixed rules: numpy assembly (formulations.search)
    supported = rules >= 0 and not (weights.progress > 0 and settings.progress_mode == "mean")
    cfg = None
    if supported:
        ip = np.array([settings.grid_rule == "program", settings.integrator == "euler", rules,
                       ("printed", "angle", "off").index(settings.omega_rule),
                       settings.normalisation == "sum", weights.heading_term == "dh",
                       weights.reading == "error", weights.velocity_rule == "forward",
                       settings.heading_rule == "program", settings.horizon_steps,
                       -1 if settings.n_v is None else settings.n_v,
                       -1 if settings.n_omega is None else settings.n_omega], dtype=np.int64)
        fp = np.array([settings.dt, settings.horizon, settings.dv, settings.domega,
                       settings.collision_margin, weights.safe_distance,
                       default_gap_cap(weights, settings), settings.clearance_cap])
        w = np.array((weights.alpha, weights.beta, weights.gamma) + (
            (weights.progress,) if weights.progress > 0 else ()), dtype=float)
        cfg = (ip, fp, w, settings.prediction == "constant_velocity", rules == 1)
    if len(_CONFIGS) > 64:
        _CONFIGS.clear()
    _CONFIGS[key] = (weights, settings, cfg)
    return cfg


_NO_CAP = np.empty(0)
_ROWS = {"heading": _R_HEAD, "goal_distance_ratio": _R_DIST, "weighted_heading": _R_DH,
         "clearance": _R_CLEAR, "velocity": _R_VEL, "progress": _R_PROG, "aim": _R_AIM,
         "heading_deg": _R_DEG}


def fused_search(pose, velocity, goal, start, centers, radii, limits, weights, settings,
                 velocities, robot_radius, gap_cap):
    """:func:`formulations.search.window_search` in one compiled call, or None when the
    configuration is not covered (then the caller takes the numpy assembly).

    Returns ``(out, blk, flags, chosen, program)``: one buffer of the commands (S, 2), the end
    poses (S, 3), the trajectory (K + 1, 3), the window (4) and the braking command (2), in
    this order and each C-ordered, the per-sample rows
    (:data:`_ROWS`, the normalised terms from ``_R_NORM``, ``_R_GAP``, ``_R_CONTACT``,
    ``_R_SCORE``), the (2, S) collision and braking flags, the chosen sample (-1: none) and
    whether the program's rules were applied.

    Covered: both grids, both integrators, both predictions, every ω rule, normalisation,
    heading term, reading and velocity rule, the per-sample cap, and the project's rules
    (swept clearance, V_m) or the program's (end clearance and end braking, either heading).
    Not covered: ``progress_mode="mean"`` with a progress weight, the goal approach once it
    is active (within ``approach_radius``), and the mixed rules.
    """
    cfg = _config(weights, settings)
    if cfg is None:
        return None
    ip, fp, w, predict, program = cfg
    st = np.empty(15)
    st[0:3] = pose
    st[3:5] = velocity
    st[5:7] = goal
    st[7:9] = start
    st[9] = robot_radius
    R = settings.approach_radius
    if R is not None and math.hypot(st[5] - st[0], st[6] - st[1]) < R:
        return None
    st[10] = limits.v_min
    st[11] = limits.v_max
    st[12] = limits.omega_max
    st[13] = limits.linear_accel
    st[14] = limits.angular_accel
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    n = c.shape[0]
    obs = np.zeros((6, n))
    if n:
        obs[0:2] = c.T
        obs[2] = radii
        if not program:   # inflated by the robot and the margin (_evaluate_project)
            obs[2] += robot_radius + settings.collision_margin
        if predict and velocities is not None:
            obs[3:5] = np.asarray(velocities, dtype=float).reshape(-1, 2).T
            obs[5] = (obs[3] != 0.0) | (obs[4] != 0.0)
    caps = _NO_CAP
    if gap_cap is not None and not program:   # the program's end clearance takes no cap
        caps = np.array(gap_cap, dtype=float, ndmin=1)
        if np.isnan(caps).any():
            raise ValueError("gap_cap must not contain NaN")
    out, blk, flags, chosen = fused_kernel(st, ip, fp, w, obs, caps)
    if caps.size and np.ndim(gap_cap) and caps.shape != (blk.shape[1],):
        raise ValueError(f"gap_cap must be a scalar or one value per sample, shape "
                         f"({blk.shape[1]},); got shape {np.shape(gap_cap)}")
    return out, blk, flags, chosen, program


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


def static_gaps(pose, v, end_xy, k, length, decide, centers, rho, cap, mid_xy):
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
    mid_xy = np.asarray(mid_xy, dtype=float)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    v = _arr(v)
    gap, contact = np.empty(v.size), np.empty(v.size)
    static_kernel(x, y, math.cos(th), math.sin(th), v, _arr(k), _arr(length), _arr(decide),
                  _arr(end_xy[:, 0]), _arr(end_xy[:, 1]), _arr(mid_xy[:, 0]),
                  _arr(mid_xy[:, 1]), _arr(centers[:, 0]), _arr(centers[:, 1]), _arr(rho),
                  _caps(cap, v.size), gap, contact)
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
              gap, contact, False, 0.0, 0.0, 0.0, v, 0)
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
                centers, rho, 0.9, end * 0.5)
    positions = np.zeros((2, 3, 3))
    positions[:, :, 0] = [[0.0, 0.05, 0.1], [0.0, -0.02, -0.04]]
    sampled_gaps(positions, v, 0.1, centers, np.array([[0.1, 0.0]]), rho, 0.9)
    score_select(np.ones((3, 2)), np.array([True, False]), np.array([[0.5, 0.0], [0.2, 0.1]]),
                 np.array([0.4, 0.3, 0.4]), True)
    from types import SimpleNamespace

    from .costs import ObjectiveWeights
    from .search import SearchSettings
    lim = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=1.0, linear_accel=1.0,
                          angular_accel=1.0)
    weights = ObjectiveWeights(alpha=0.4, beta=0.3, gamma=0.4, heading_term="heading",
                               reading="paper", safe_distance=1.0, progress=0.0,
                               velocity_rule="affine")
    settings = SearchSettings(dt=0.1, horizon_steps=3, dv=0.5, domega=0.5, normalisation="sum",
                              integrator="exact", prediction="constant_velocity",
                              omega_rule="printed", collision_margin=0.0, progress_mode="end",
                              clearance_rule="swept", clearance_cap=1.0,
                              admissibility="window", grid_rule="window", heading_rule="eq7")
    fused_search([0.0, 0.0, 0.0], [0.5, 0.0], [1.0, 1.0], [0.0, 0.0], centers, rho, lim,
                 weights, settings, np.array([[0.1, 0.0]]), 0.1, None)
    _CONFIGS.clear()
    _WARM = True
    return True
