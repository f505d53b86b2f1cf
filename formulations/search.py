"""The discrete window search of DWA (Fox et al. 1997) and EDWA: sample V_c ∩ V_d, keep V_r,
score, pick the maximiser.

One step of the search, for the robot at pose (x, y, θ) moving at (v₀, ω₀):

1. **Window and grid** (eq. 1-2): :func:`~formulations.window.dynamic_window` gives
   V_c ∩ V_d; :func:`~formulations.window.window_samples` grids it, containing its corners,
   the current command (when inside) and the hardest braking command.
2. **Prediction**: each sample (v, ω) is held for the horizon T = ``horizon_steps · dt``. With
   the ``exact`` integrator the path is a circular arc and, for static obstacles, its clearance
   and its arc length to first contact are computed in closed form over the continuous arc
   (:func:`~formulations.geometry.arc_gap`); obstacles predicted to move
   (``prediction="constant_velocity"``) and the ``euler`` integrator are evaluated on the time
   grid (:func:`~formulations.geometry.polyline_gap`, relative motion linear between
   instants), with contacts beyond the horizon unknown (treated as none).
3. **Admissibility** (eq. 3-4): a sample is inadmissible when its trajectory comes within
   ``collision_margin`` of an obstacle within the horizon (reason *collision*), or when it could
   not brake before its first contact (V_m, eq. 3, reason *braking*;
   :func:`~formulations.window.braking_admissible`).

   **Walls** (``walls=``, line segments, :mod:`formulations.walls`; not in the paper) count
   like obstacles: each sample's clearance (eq. 6's l, the horizon check) and its arc length to
   first contact (eq. 3's dist) are the smaller of the obstacles' and the walls'. The walls'
   are the closed-form arc-to-segment clearance over the continuous arc with the ``exact``
   integrator (:func:`~formulations.walls.arc_segment_clearance`), the exact polyline-to-segment
   distance of the Euler rollout otherwise (:func:`~formulations.walls.polyline_segment_gap`),
   and under the program's end-pose rule the end position's distance, capped like the
   obstacles'. With no walls nothing extra is computed.
4. **Scoring** (eq. 5-14): the raw terms of :func:`formulations.costs.objective_terms` at the
   trajectory end (the optional progress reward at the end or averaged over the predicted
   states, ``progress_mode``, floored at 0; eq. 8's vel over the robot's [v_min, v_max]),
   normalised over the *admissible* samples only (eq. 12-14 with the sum, or
   ``"none"``), combined by :func:`formulations.costs.objective`.
5. **Choice**: the admissible maximiser; ties (scores within 1e-12 relative of the best) go to
   the larger v, then the smaller |ω|, then the lower sample index (so -ω before +ω). With no
   admissible sample the result holds the hardest braking command inside V_c ∩ V_d and
   ``feasible = False`` (never the last sample tried).

**The program's rules** (the classic DWA sample program the paper's simulation is built on,
:mod:`formulations.program_rules`) are options of :class:`SearchSettings`, one name per idea,
each beside the project's reading: ``grid_rule="program"`` grids the window from its lower edges
in whole steps (step 1); ``clearance_rule="end"`` scores eq. 6's l as the distance from the
trajectory's END position, capped at ``clearance_cap`` (step 2); ``admissibility="end_braking"``
keeps a sample when that end clearance exceeds its discrete braking distance (step 3, instead
of V_m and the horizon check); ``heading_rule="program"`` scores the heading in degrees,
180° − θ (step 4). Every planner built on :func:`window_search` gets them. They are computed
by :func:`formulations.program_rules.evaluate_program_samples` (numpy: one end point per sample,
no per-pair arc geometry), whatever the backend; the backend still computes the swept gaps
when a project rule needs them, and the scores and the choice.

**Backends**: with ``backend="auto"`` (the default) and numba installed, :func:`window_search`
runs as one compiled call (:func:`formulations.search_kernel.fused_search`) whenever that
covers the configuration (not: ``progress_mode="mean"`` with a progress weight, the goal
approach once active, the program's rules mixed with the project's, or given ``commands``);
otherwise this module's numpy assembly runs, with the compiled per-pair kernels. The numpy
path is the reference, and the results agree (tests/formulations/test_search_kernel.py).
``gap_cap`` caps each sample's gap (any clearance computed outside the discs); the walls'
clearance enters the same way: it lowers each sample's cap before the discs are searched, so
the exact skip of the disc pairs gets stronger (a walled search takes the numpy assembly with
the compiled per-pair kernels).
"""

from __future__ import annotations

import math
import sys
from dataclasses import MISSING, dataclass, field, fields
from collections.abc import Mapping

import numpy as np

from .checks import (ConfigurationError, require_choice, require_int, require_number,
                     require_optional_int)
from .costs import (NORMALISATIONS, PROGRESS_MODES, TERM_KEYS, ObjectiveWeights, floored_progress,
                    normalise, objective, objective_terms, running_progress)
from .dynamics import INTEGRATORS, PREDICTIONS, arc_pose, rollout
from .evaluation import SampleEvaluation, frozen, frozen_terms
from .geometry import Workspace, arc_gap, local_coordinates, polyline_gap, surface_distance
from .program_rules import HEADING_RULES, evaluate_program_samples, program_samples
from .walls import arc_segment_clearance, as_walls, end_wall_clearance, polyline_segment_gap
from .window import (OMEGA_RULES, Limits, braking_admissible, braking_command, braking_length,
                     dynamic_window, window_samples)

__all__ = ["TIE_TOLERANCE", "SCORED_TERMS", "BACKENDS", "CLEARANCE_RULES", "ADMISSIBILITY_RULES",
           "GRID_RULES", "HEADING_RULES", "check_rules", "SearchSettings", "SampleEvaluation",
           "SearchResult", "default_gap_cap", "evaluate_samples", "score_samples", "select_sample", "window_search",
           "approach_window", "goal_closeness", "current_gap", "clearance_window"]

TIE_TOLERANCE = 1e-12
"""Scores within this fraction of max(1, |best|) of the best count as ties."""
SCORED_TERMS: tuple[str, ...] = ("aim", "clearance", "velocity", "progress")
"""Terms that enter G (``aim`` is heading for DWA, weighted_heading (Dh) for EDWA); each is
normalised."""

CLEARANCE_RULES: tuple[str, ...] = ("swept", "end")
"""l of eq. 6: the minimum gap along the swept trajectory (the project's), or the gap at its end
position capped at ``clearance_cap`` (the program's, :func:`~formulations.program_rules.end_clearance`)."""
ADMISSIBILITY_RULES: tuple[str, ...] = ("window", "end_braking")
"""V_r: no contact within the horizon and eq. 3's V_m (the project's), or end clearance >
discrete braking distance (the program's, :func:`~formulations.program_rules.braking_admissible_end`)."""
GRID_RULES: tuple[str, ...] = ("window", "program")
"""The grid over V_c ∩ V_d: :func:`~formulations.window.window_samples` (both edges, the current
and the braking command), or :func:`~formulations.program_rules.program_samples` (from the lower
edges in whole steps, as the program builds it)."""

_STILL = 1e-12  # m/s: slower samples are treated as standing still


@dataclass(frozen=True, slots=True)
class SearchSettings:
    """How the window is sampled, predicted and checked (everything except the objective).

    No defaults for preset quantities: the values come from a preset (:mod:`edwa_opt.presets`,
    where each has its reason); only the optional sample counts default to None.

    Parameters
    ----------
    dt : float
        Control period, s (> 0): the window's reach (eq. 2) and the prediction's time step.
    horizon_steps : int
        Prediction horizon in periods (≥ 1); T = horizon_steps · dt.
    dv, domega : float
        Largest grid spacing in v (m/s) and ω (rad/s), both > 0.
    n_v, n_omega : int or None
        Sample counts per axis (≥ 2) used instead of ``dv`` / ``domega`` when given.
    normalisation : {"sum", "none"}
        Eq. 12-14 over the admissible samples, or raw terms.
    integrator : {"exact", "euler"}
        Prediction of the robot (:mod:`formulations.dynamics`).
    prediction : {"static", "constant_velocity"}
        Obstacles held at their observed positions, or moved at their observed velocities.
    omega_rule : {"printed", "angle", "off"}
        The ω condition of eq. 3 (:func:`formulations.window.braking_admissible`).
    collision_margin : float
        A trajectory closer than this to an obstacle counts as a collision, m (≥ 0).
    progress_mode : {"end", "mean"}
        Where the goal-progress reward (weight ``ObjectiveWeights.progress``) is measured:
        ``1 - Dist`` at the trajectory's end, or :func:`formulations.costs.running_progress`
        (1 − Dist averaged over the predicted states x_1 … x_T), the NMPC's definition and
        option name (:class:`formulations.nmpc_spec.NmpcSpec`). Either is floored at 0
        (:func:`formulations.costs.floored_progress`) so that eq. 12-14 stay well defined.
    approach_radius : float or None
        Goal approach (not in the paper; issue 12), m (> 0), or None (off, the paper's
        search). Within this distance R of the goal (d₀ < R at the current pose) the window's
        upper speed is scaled down to ``max(v_lo, v_max·d₀/R)`` (:func:`approach_window`), so
        the robot slows as it nears the goal and can stop on it, and the heading-like term
        ``aim`` is replaced by the goal critic ``1 − min(d_min, R)/R``
        (:func:`goal_closeness`), d_min the predicted states' closest approach to the goal,
        and the velocity reward (eq. 8) by 0 (no preference: the scaled window sets the
        speed; a reward for speed near the goal makes the robot circle it). Near the goal the
        heading at a 3 s arc's end (eq. 7, eq. 10) points away from the goal for every arc
        that reaches it, which is what stalls DWA short of a tight tolerance.
    slowdown_distance : float or None
        Speed regulation by proximity to obstacles (not in the paper; issue 12), m (> 0), or
        None (off, the paper's search). With d₀ the robot's current gap to the nearest
        static obstacle or wall (:func:`current_gap`; obstacles observed to move are left to
        the prediction: slowed next to one, the robot could not get out of its way, and 1-2 %
        of seeded moving scenes ended in contact), the window's upper speed is capped at
        ``max(slowdown_speed, v_max·d₀/slowdown_distance)`` when d₀ < ``slowdown_distance``
        (:func:`clearance_window`), as Nav2's Regulated Pure Pursuit scales its speed by the
        proximity of obstacles. Why: under eq. 12-14's sum normalisation a term counts by its
        value over its mean on the admissible samples, and in a dense field only slow arcs
        are admissible, so eq. 8's v/v̄ spreads over 0-2 while the heading's h/h̄ spreads
        over a fraction of that; the fastest admissible arc wins however far it turns away
        from the goal, into a pocket or around a corner (measured on cylinder fields). Capped,
        many samples share the top speed and the heading and clearance choose among them;
        slower arcs are also shorter, so the 3 s horizon check sees the next gap, not the
        one after it.
    slowdown_speed : float or None
        The cap's floor, m/s (≥ 0), used with ``slowdown_distance``: the speed the robot keeps
        next to obstacles; None is 0 (the cap then stops the robot where it touches them).
    n_v, n_omega : int or None
        Sample counts per axis, with ``grid_rule="window"`` only.
    clearance_rule : {"swept", "end"}
        l of eq. 6 (:data:`CLEARANCE_RULES`): the minimum along the swept trajectory, or the
        program's end-pose clearance capped at ``clearance_cap``.
    clearance_cap : float
        Cap of the end clearance, m (> 0; :data:`~formulations.program_rules.PROGRAM_CLEARANCE_CAP`
        is the program's), used with ``clearance_rule="end"`` or
        ``admissibility="end_braking"``; the program's is 2R = 1.0 m. Eq. 6 then scores
        ``min(l, cap, L)``: with L equal to the cap, as in the ``paper`` preset, the capped
        clearance itself.
    admissibility : {"window", "end_braking"}
        V_r (:data:`ADMISSIBILITY_RULES`): the horizon check within ``collision_margin`` and
        eq. 3's V_m, or the program's "end clearance > braking distance" (which has no margin:
        ``collision_margin`` and ``omega_rule`` are then unused by the admissibility).
    grid_rule : {"window", "program"}
        How V_c ∩ V_d is gridded (:data:`GRID_RULES`).
    heading_rule : {"eq7", "program"}
        Eq. 7's ``1 − θ/π`` or the program's ``180° − θ`` in degrees
        (:func:`~formulations.program_rules.program_heading`). Proportional, so after eq. 12's
        sum normalisation both rank (and score) every sample alike; they differ with
        ``normalisation="none"``. The program's degrees are invalid under eq. 10's "error"
        reading (:func:`check_rules`).

    Notes
    -----
    With ``prediction="constant_velocity"`` the end clearance is measured to the obstacles'
    positions predicted at the horizon's end (the program itself plans on a snapshot).
    """

    dt: float
    horizon_steps: int
    dv: float
    domega: float
    normalisation: str
    integrator: str
    prediction: str
    omega_rule: str
    collision_margin: float
    progress_mode: str
    clearance_rule: str
    clearance_cap: float
    admissibility: str
    grid_rule: str
    heading_rule: str
    n_v: int | None = None
    n_omega: int | None = None
    approach_radius: float | None = None
    slowdown_distance: float | None = None
    slowdown_speed: float | None = None

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("dt", require_number("dt", self.dt, 0.0, 10.0, lo_open=True))
        if self.approach_radius is not None:
            put("approach_radius", require_number("approach_radius", self.approach_radius,
                                                  0.0, 1e3, lo_open=True))
        if self.slowdown_distance is not None:
            put("slowdown_distance", require_number("slowdown_distance",
                                                    self.slowdown_distance, 0.0, 1e3,
                                                    lo_open=True))
        if self.slowdown_speed is not None:
            put("slowdown_speed", require_number("slowdown_speed", self.slowdown_speed, 0.0,
                                                 1e3))
        put("horizon_steps", require_int("horizon_steps", self.horizon_steps, 1, 10_000))
        for name in ("dv", "domega"):
            put(name, require_number(name, getattr(self, name), 0.0, lo_open=True))
        for name in ("n_v", "n_omega"):
            put(name, require_optional_int(name, getattr(self, name), 2, 100_000))
        put("normalisation", require_choice("normalisation", self.normalisation,
                                            NORMALISATIONS))
        put("integrator", require_choice("integrator", self.integrator, INTEGRATORS))
        put("prediction", require_choice("prediction", self.prediction, PREDICTIONS))
        put("omega_rule", require_choice("omega_rule", self.omega_rule, OMEGA_RULES))
        put("collision_margin", require_number("collision_margin", self.collision_margin, 0.0))
        put("progress_mode", require_choice("progress_mode", self.progress_mode,
                                            PROGRESS_MODES))
        put("clearance_rule", require_choice("clearance_rule", self.clearance_rule,
                                             CLEARANCE_RULES))
        put("clearance_cap", require_number("clearance_cap", self.clearance_cap, 0.0,
                                            lo_open=True))
        put("admissibility", require_choice("admissibility", self.admissibility,
                                            ADMISSIBILITY_RULES))
        put("grid_rule", require_choice("grid_rule", self.grid_rule, GRID_RULES))
        put("heading_rule", require_choice("heading_rule", self.heading_rule, HEADING_RULES))
        if self.grid_rule == "program" and (self.n_v is not None or self.n_omega is not None):
            raise ConfigurationError("n_v and n_omega apply to grid_rule='window'; "
                                     "grid_rule='program' steps by dv and domega")

    @property
    def program_rules(self) -> bool:
        """True when a rule of the program replaces the project's in steps 2-4."""
        return (self.clearance_rule != "swept" or self.admissibility != "window"
                or self.heading_rule != "eq7")

    @property
    def horizon(self) -> float:
        """Prediction time T, s."""
        return self.horizon_steps * self.dt


def check_rules(weights: ObjectiveWeights, settings: SearchSettings) -> None:
    """Raise when the objective and the search's rules cannot go together.

    The program's heading in degrees (``heading_rule="program"``) is not defined under eq. 10's
    "error" reading, ``1 − Dist·(1 − heading)``, which needs eq. 7's heading in [0, 1].

    Raises
    ------
    ConfigurationError
    """
    if (settings.heading_rule == "program" and weights.heading_term == "dh"
            and weights.reading == "error"):
        raise ConfigurationError("heading_rule='program' scores degrees; eq. 10's 'error' "
                                 "reading needs eq. 7's heading in [0, 1]: use "
                                 "heading_rule='eq7' (it ranks alike after eq. 12)")


def _static_gaps(pose, v, end_xy, k, length, decide, centers, rho, cap, ws: Workspace,
                 mid_xy):
    """(S,) min gap (saturated at ``cap``, a scalar or one value per sample) and contact
    length of arcs from static discs.

    The exact :func:`~formulations.geometry.arc_gap` runs only on the (sample, obstacle)
    pairs where the obstacle's surface lies within ``max(length + cap, decide)`` of the robot,
    with ``decide`` the braking length of eq. 3, and, unless it lies within ``decide``, within
    ``length/2 + cap`` of the arc's midpoint ``mid_xy``; the others can neither score a
    clearance below ``cap`` nor touch the disc early enough to matter (their contact is
    reported as ``inf``). ``end_xy`` are the arcs' end points (already computed for the
    heading term).
    """
    cap = np.array(np.broadcast_to(cap, v.shape), dtype=float)   # one cap per sample
    qx, qy = local_coordinates(pose, centers)
    surface = np.sqrt(qx * qx + qy * qy) - rho
    # A cap at or below 0 (a wall already touched) skips by 0: a skipped pair then neither
    # touches the disc nor comes nearer than 0, so its gap still saturates at the cap.
    skip = np.maximum(cap, 0.0)
    reach = np.maximum(length + skip, decide)
    keep = reach[:, None] > surface[None, :]
    # A disc that cannot cut the braking length (surface >= decide) is skipped too when it
    # stays farther than the cap from the whole arc: every point of the arc lies within half
    # its length of its midpoint ``mid_xy``.
    thr = (0.5 * length + skip)[:, None] + rho[None, :]
    thr = thr + 1e-9 * (1.0 + thr)
    mdx = centers[None, :, 0] - mid_xy[:, 0:1]
    mdy = centers[None, :, 1] - mid_xy[:, 1:2]
    keep &= (surface[None, :] < decide[:, None]) | ~(mdx * mdx + mdy * mdy > thr * thr)
    si, oi = np.divmod(np.flatnonzero(keep), qx.size)
    gap = cap
    contact = np.full(v.size, np.inf)
    if si.size:
        ex, ey = local_coordinates(pose, end_xy)
        pairs = ws.block("pairs", 7, si.size)        # the pairs' inputs, gathered in place
        np.take(np.stack((k, length, ex, ey)), si, axis=1, out=pairs[:4])
        np.take(np.stack((qx, qy, rho)), oi, axis=1, out=pairs[4:])
        pk, pl, pex, pey, pqx, pqy, prho = pairs
        if np.any(v < 0):  # reversing is driving forwards with the heading turned by π
            flip = np.where(v < 0, -1.0, 1.0)[si]
            for row in (pex, pey, pqx, pqy):
                row *= flip
        g, c = arc_gap(pk, pl, pqx, pqy, prho, end=(pex, pey), workspace=ws)
        np.minimum.at(gap, si, g)
        np.minimum.at(contact, si, c)
    still = np.abs(v) <= _STILL
    if np.any(still):  # standing still: only what it already touches
        contact = np.where(still & (contact > 0.0), np.inf, contact)
    return gap, contact


def _sampled_gaps(positions, v, dt, centers, velocities, rho, cap):
    """(S,) min gap (saturated at ``cap``, a scalar or one value per sample) and contact
    length on the time grid (relative motion linear between instants).

    An obstacle is skipped when ``|r₀| − ρ − T·(max|v| + |u|)``, a lower bound of its gap over
    the horizon (the robot travels at most |v|·T, the disc |u|·T), stays above every
    sample's ``cap`` (and above 0): its
    gap would saturate and, never reaching the disc within the horizon, it has no contact.
    """
    cap = np.array(np.broadcast_to(cap, v.shape), dtype=float)   # one cap per sample
    steps = positions.shape[1] - 1
    r0 = np.hypot(positions[0, 0, 0] - centers[:, 0], positions[0, 0, 1] - centers[:, 1])
    reach = dt * steps * (np.max(np.abs(v), initial=0.0) + np.hypot(*velocities.T))
    # Skipped for every sample: beyond the largest cap, and beyond 0 (no contact either).
    skip = max(float(np.max(cap, initial=0.0)), 0.0)
    near = r0 - rho - reach <= skip + 1e-9 * (1.0 + r0 + reach)
    if not np.all(near):
        centers, velocities, rho = centers[near], velocities[near], rho[near]
        if not centers.shape[0]:
            return cap, np.full(v.size, np.inf)
    t = dt * np.arange(steps + 1)
    ox = centers[:, 0:1] + velocities[:, 0:1] * t[None, :]      # (n, K+1)
    oy = centers[:, 1:2] + velocities[:, 1:2] * t[None, :]
    rx = positions[None, :, :, 0] - ox[:, None, :]              # (n, S, K+1)
    ry = positions[None, :, :, 1] - oy[:, None, :]
    gap, contact_steps = polyline_gap(rx, ry, rho[:, None])
    contact_steps = contact_steps.min(axis=0)
    with np.errstate(invalid="ignore"):  # 0 m/s times inf steps: never reached
        contact = np.where(np.isinf(contact_steps), np.inf, np.abs(v) * dt * contact_steps)
    return np.minimum(gap.min(axis=0), cap), contact


def approach_window(window, pose, goal, v_max: float, radius: float | None):
    """The window with its upper speed scaled down near the goal (``approach_radius``).

    With d₀ the distance from ``pose`` to ``goal`` and R = ``radius``: for d₀ < R,
    ``v_hi ← max(v_lo, min(v_hi, v_max·d₀/R))`` (never below what braking can reach, so the
    window is never empty); unchanged for d₀ ≥ R or ``radius=None``.

    Examples
    --------
    >>> approach_window((0.0, 0.6, -1.0, 1.0), [0.0, 0.0, 0.0], [0.2, 0.0], 1.0, 1.0)
    (0.0, 0.2, -1.0, 1.0)
    """
    if radius is None:
        return tuple(window)
    d0 = math.hypot(float(goal[0]) - float(pose[0]), float(goal[1]) - float(pose[1]))
    if d0 >= radius:
        return tuple(window)
    v_lo, v_hi, w_lo, w_hi = window
    return (v_lo, max(v_lo, min(v_hi, v_max * d0 / radius)), w_lo, w_hi)


def current_gap(pose, centers, radii, robot_radius: float = 0.0, walls=None) -> float:
    """The robot's gap now: the smallest surface distance from its disc at ``pose`` to an
    obstacle disc or a wall, m (``inf`` with neither; negative when overlapping). ``pose``
    may also be a sequence of poses or positions (k, ≥ 2), e.g. a trajectory: then the
    smallest gap over all of them.

    Examples
    --------
    >>> current_gap([0.0, 0.0, 0.0], [[1.0, 0.0]], [0.25], robot_radius=0.25)
    0.5
    >>> current_gap([[0.0, 0.0], [0.5, 0.0]], [[1.0, 0.0]], [0.25], robot_radius=0.25)
    0.0
    """
    xy = np.asarray(pose, dtype=float)
    xy = xy[:2] if xy.ndim == 1 else xy[:, :2]
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    gap = float(np.min(surface_distance(xy, c, np.asarray(radii, dtype=float).reshape(-1),
                                        robot_radius), initial=np.inf))
    w = _walls(walls)
    if w is not None:
        gap = min(gap, float(np.min(end_wall_clearance(xy, w, robot_radius))))
    return gap


def _static_obstacles(centers, radii, velocities):
    """The obstacles observed not to move (all when no velocities are given)."""
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if velocities is None or not c.shape[0]:
        return c, r
    still = ~np.any(np.asarray(velocities, dtype=float).reshape(-1, 2) != 0.0, axis=1)
    return c[still], r[still]


def clearance_window(window, gap: float, v_max: float, distance: float | None,
                     min_speed: float = 0.0):
    """The window with its upper speed capped by the robot's proximity to obstacles
    (``slowdown_distance``; see :class:`SearchSettings`).

    With d₀ = ``gap`` and D = ``distance``: for d₀ < D,
    ``v_hi ← max(v_lo, min(v_hi, max(min_speed, v_max·d₀/D)))`` (never below what braking can
    reach, so the window is never empty, eq. 2); unchanged for d₀ ≥ D or ``distance=None``.
    Only the upper edge moves: reversing and braking stay as eq. 1-2 allow.

    Examples
    --------
    >>> clearance_window((0.0, 0.5, -1.0, 1.0), 0.05, 0.5, 0.25, 0.1)
    (0.0, 0.1, -1.0, 1.0)
    >>> clearance_window((0.0, 0.5, -1.0, 1.0), 0.2, 0.5, 0.25, 0.1)
    (0.0, 0.4, -1.0, 1.0)
    """
    if distance is None or not gap < distance:
        return tuple(window)
    v_lo, v_hi, w_lo, w_hi = window
    cap = max(min_speed, v_max * max(gap, 0.0) / distance)
    return (v_lo, max(v_lo, min(v_hi, cap)), w_lo, w_hi)


def goal_closeness(states, goal, radius: float) -> np.ndarray:
    """The goal critic of the approach: ``1 − min(d_min, R)/R`` in [0, 1], with d_min the
    smallest distance from the predicted positions (``states[..., T, :2]``) to the goal.

    1 for a trajectory through the goal, 0 for one that stays R or more away; a trajectory
    that reaches the goal scores 1 whatever its heading at the end.

    Examples
    --------
    >>> goal_closeness([[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]], [0.5, 0.25], 1.0).tolist()
    [0.75]
    """
    xy = np.asarray(states, dtype=float)[..., :2]
    d = np.hypot(xy[..., 0] - goal[0], xy[..., 1] - goal[1]).min(axis=-1)
    return 1.0 - np.minimum(d, radius) / radius


def _near_goal(pose, goal, radius: float | None) -> bool:
    return radius is not None and math.hypot(float(goal[0]) - float(pose[0]),
                                             float(goal[1]) - float(pose[1])) < radius


def _fused_result(kernel, out, blk, flags, chosen, program: bool) -> SearchResult:
    """The SearchResult of :func:`formulations.search_kernel.fused_search`'s arrays, made
    without copies: every array is a read-only view of the kernel's three blocks, made when
    it is first asked for (:class:`_FusedResult`)."""
    if not _FUSED_ROWS:   # the kernel's row layout, once
        _FUSED_ROWS.update({key: kernel._ROWS[key] for key in TERM_KEYS})
        _FUSED_ROWS_PROGRAM.update(_FUSED_ROWS, heading_deg=kernel._ROWS["heading_deg"])
        _FUSED_NORMALISED.update({key: kernel._R_NORM + r for r, key in enumerate(SCORED_TERMS)})
        _FUSED_OTHER.extend((kernel._R_GAP, kernel._R_CONTACT, kernel._R_SCORE))
    out.flags.writeable = False      # the views of read-only blocks are read-only
    blk.flags.writeable = False
    flags.flags.writeable = False
    res = _new_fused(_FusedResult)
    _set_chosen(res, int(chosen))
    _set_blocks(res, (out, blk, flags, program))
    for name, value, factory in _FUSED_PLAIN:
        _SLOTS[name].__set__(res, value() if factory else value)
    return res


class _Rows(Mapping):
    """A read-only mapping of names to rows of a read-only block, each view made when it is
    asked for (a step's result names a dozen rows; most callers read one or two)."""

    __slots__ = ("_blk", "_rows")

    def __init__(self, blk: np.ndarray, rows: dict):
        self._blk, self._rows = blk, rows

    def __getitem__(self, key):
        return self._blk[self._rows[key]]

    def __iter__(self):
        return iter(self._rows)

    def __len__(self) -> int:
        return len(self._rows)

    def __repr__(self) -> str:
        return f"{{{', '.join(f'{k!r}: {self[k]!r}' for k in self._rows)}}}"


_FUSED_ROWS: dict = {}
_FUSED_ROWS_PROGRAM: dict = {}
_FUSED_NORMALISED: dict = {}
_FUSED_OTHER: list = []   # rows of the gap, the contact length and G


def default_gap_cap(weights: ObjectiveWeights, settings: SearchSettings) -> float:
    """The cap of the margin-inflated gap, ``max(L − collision_margin, 1e-9)``, m: a gap at
    or above it only ever scores dist = 1 (eq. 6), so the search saturates there (and skips
    the pairs that cannot come nearer, exactly)."""
    return max(weights.safe_distance - settings.collision_margin, 1e-9)


def _sample_caps(gap_cap, n_samples: int) -> np.ndarray:
    """``gap_cap`` as (S,) float64 (a scalar broadcast), checked where it enters."""
    caps = np.asarray(gap_cap, dtype=float)
    if caps.ndim == 0:
        caps = np.full(n_samples, float(caps))
    elif caps.shape != (n_samples,):
        raise ValueError(f"gap_cap must be a scalar or one value per sample, shape "
                         f"({n_samples},); got shape {caps.shape}")
    if np.isnan(caps).any():
        raise ValueError("gap_cap must not contain NaN")
    return caps


# --- compiled backend dispatch (formulations.search_kernel; numpy stays the reference) -----
BACKENDS: tuple[str, ...] = ("auto", "numpy", "numba")
"""``backend=`` of :func:`evaluate_samples` / :func:`window_search`: ``"numba"`` the compiled
kernels of :mod:`formulations.search_kernel` (an error when numba is not installed),
``"numpy"`` the vectorised reference, ``"auto"`` the compiled ones when numba is importable."""


def _kernel(backend: str):
    """The compiled kernel module for ``backend``, or None for the numpy path."""
    if backend == "numpy":
        return None
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    search_kernel = sys.modules.get("formulations.search_kernel")
    if search_kernel is None:   # imported once (it imports numba); then a dict look-up
        from . import search_kernel
    if search_kernel.available():
        return search_kernel
    if backend == "numba":
        raise ImportError("backend='numba' needs numba (pip install 'edwa-opt[fast]')")
    return None
# ---------------------------------------------------------------------------------------------


def evaluate_samples(commands, pose, goal, start, centers, radii, limits: Limits,
                     weights: ObjectiveWeights, settings: SearchSettings, *,
                     velocities=None, robot_radius: float = 0.0,
                     workspace: Workspace | None = None,
                     backend: str = "auto", gap_cap=None, walls=None) -> SampleEvaluation:
    """Predict S constant commands, test their admissibility and compute their raw terms.

    Parameters
    ----------
    commands : array_like, shape (S, 2)
        ``[v, ω]`` samples (v < 0 drives backwards).
    pose : array_like, shape (3,)
        Current pose ``[x, y, θ]``.
    goal, start : array_like, shape (2,)
        Goal and episode start (eq. 11).
    centers : array_like, shape (n, 2)
        Obstacle centres now, m.
    radii : array_like, shape (n,)
        Obstacle radii, m.
    limits : Limits
        Robot limits (accelerations for eq. 3, v_max for eq. 8).
    weights : ObjectiveWeights
    settings : SearchSettings
    velocities : array_like, shape (n, 2), optional
        Obstacle velocities, m/s (used with ``prediction="constant_velocity"``).
    robot_radius : float
        Robot radius, m.
    workspace : Workspace, optional
        Scratch memory kept between calls (:class:`formulations.geometry.Workspace`); a
        planner passes its own so that no step re-allocates the per-pair arrays.
    backend : {"auto", "numpy", "numba"}
        Who computes the per-pair gaps (:data:`BACKENDS`); every backend gives the same result.
    gap_cap : float or array_like (S,), optional
        A per-sample upper bound of the margin-inflated gap (distance − radii −
        ``collision_margin``, m), for clearances computed outside the disc pipeline: each
        sample's gap is ``min(disc gap, default_gap_cap(...), gap_cap[i])``, so a value at or
        below 0 makes the sample a collision and the exact skip of the discs uses it (a
        smaller cap skips more pairs). None: :func:`default_gap_cap` for every sample. Used by
        the project's swept clearance and horizon check; the program's end clearance
        (``clearance_rule="end"``, ``admissibility="end_braking"``) is not affected.
    walls : array_like, shape (m, 2, 2), optional
        Static line-segment walls, m (see the module docstring); None or empty for none. Their
        per-sample clearance (numpy, closed form) lowers each sample's cap like ``gap_cap``.

    Returns
    -------
    SampleEvaluation
        Under the program's rules (``settings.program_rules``) its ``terms`` also hold
        ``heading_deg``, the program's heading, and ``contact_length`` is ``inf`` when only
        the program's admissibility is asked for.
    """
    walls = _walls(walls)
    if settings.program_rules:
        return _evaluate_with_program_rules(commands, pose, goal, start, centers, radii,
                                            limits, weights, settings, velocities=velocities,
                                            robot_radius=robot_radius, workspace=workspace,
                                            backend=backend, gap_cap=gap_cap, walls=walls)
    return _evaluate_project(commands, pose, goal, start, centers, radii, limits, weights,
                             settings, velocities=velocities, robot_radius=robot_radius,
                             workspace=workspace, backend=backend, gap_cap=gap_cap, walls=walls)


def _walls(walls):
    """The walls as a validated (m, 2, 2) array, or None when there are none (no extra work)."""
    if walls is None or len(walls) == 0:
        return None
    return as_walls(walls)


def _wall_gaps(pose, cmds, positions, walls, rho, settings: SearchSettings):
    """(S,) smallest gap to the walls (minus ``rho``) over the horizon and arc length to the
    first contact within ``rho`` (``inf`` when none): closed form on the exact arcs, exact on
    the Euler polyline ``positions`` (contacts beyond the horizon unknown there)."""
    if positions is None:
        g, c = arc_segment_clearance(pose, cmds, settings.horizon, walls, rho)
        return g.min(axis=1), c.min(axis=1)
    g, steps = polyline_segment_gap(positions[..., :2], walls, rho)
    with np.errstate(invalid="ignore"):   # 0 m/s times inf steps: never reached
        contact = np.where(np.isinf(steps), np.inf, np.abs(cmds[:, 0]) * settings.dt * steps)
    return g, contact


def _evaluate_with_program_rules(commands, pose, goal, start, centers, radii, limits,
                                 weights, settings, *, velocities, robot_radius, workspace,
                                 backend, gap_cap=None, walls=None) -> SampleEvaluation:
    """Steps 2-4 with the rules ``settings`` names: the program's from
    :func:`~formulations.program_rules.evaluate_program_samples`, the project's from
    :func:`_evaluate_project`, each quantity taken from the rule that owns it."""
    check_rules(weights, settings)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    end_centers = centers
    if settings.prediction == "constant_velocity" and velocities is not None and centers.size:
        end_centers = centers + settings.horizon * np.asarray(velocities, float).reshape(-1, 2)
    prog = evaluate_program_samples(
        commands, pose, goal, start, end_centers, radii, limits, weights, dt=settings.dt,
        horizon_steps=settings.horizon_steps, clearance_cap=settings.clearance_cap,
        heading_rule=settings.heading_rule, integrator=settings.integrator,
        progress_mode=settings.progress_mode, robot_radius=robot_radius, walls=walls)
    need_project = settings.clearance_rule == "swept" or settings.admissibility == "window"
    if not need_project:
        return SampleEvaluation(commands=prog.commands, end_poses=prog.end_poses,
                                min_gap=prog.min_gap, contact_length=prog.contact_length,
                                collision=prog.collision, braking=prog.braking,
                                terms=prog.terms)
    proj = _evaluate_project(commands, pose, goal, start, centers, radii, limits, weights,
                             settings, velocities=velocities, robot_radius=robot_radius,
                             workspace=workspace, backend=backend, gap_cap=gap_cap, walls=walls)
    if settings.clearance_rule == "end":
        terms, min_gap = dict(prog.terms), prog.min_gap
    else:   # swept clearance; the heading (and Dh, aim) as heading_rule scores it
        terms, min_gap = dict(proj.terms), proj.min_gap
        for key in ("heading", "weighted_heading", "aim", "heading_deg"):
            terms[key] = prog.terms[key]
    judge = proj if settings.admissibility == "window" else prog
    return SampleEvaluation(commands=proj.commands, end_poses=proj.end_poses, min_gap=min_gap,
                            contact_length=proj.contact_length, collision=judge.collision,
                            braking=judge.braking, terms=frozen_terms(terms))


def _evaluate_project(commands, pose, goal, start, centers, radii, limits: Limits,
                      weights: ObjectiveWeights, settings: SearchSettings, *,
                      velocities=None, robot_radius: float = 0.0,
                      workspace: Workspace | None = None,
                      backend: str = "auto", gap_cap=None, walls=None) -> SampleEvaluation:
    """Steps 2-4 by the project's rules (swept clearance, V_m and the horizon check, eq. 7)."""
    kernel = _kernel(backend)
    cmds = np.array(commands, dtype=float).reshape(-1, 2)   # a copy: it is frozen below
    pose = np.asarray(pose, dtype=float).reshape(3)
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    # Inflating every disc by the margin makes "gap <= margin" the contact of the check.
    rho = np.asarray(radii, dtype=float).reshape(-1) + (robot_radius + settings.collision_margin)
    v, omega = cmds[:, 0], cmds[:, 1]
    T, dt, steps = settings.horizon, settings.dt, settings.horizon_steps
    n_samples = cmds.shape[0]
    cap = default_gap_cap(weights, settings)
    if gap_cap is not None:
        cap = np.minimum(cap, _sample_caps(gap_cap, n_samples))

    positions = None
    if settings.integrator == "exact":
        ex, ey, eth = arc_pose(pose[0], pose[1], pose[2], v, omega, T)
        end_poses = np.stack((ex, ey, eth), axis=-1)
    else:
        positions = rollout(pose, cmds, dt, steps, settings.integrator)
        end_poses = positions[:, -1]

    wall_contact = None
    if walls is not None:
        # Walls are inflated by the same margin as the discs; their gap lowers each sample's
        # cap, so the disc search (numpy or compiled) skips every pair that cannot go below it.
        wall_gap, wall_contact = _wall_gaps(pose, cmds, positions, walls,
                                            robot_radius + settings.collision_margin, settings)
        cap = np.minimum(cap, wall_gap)
    gap = np.full(n_samples, cap)     # no disc: the cap (≤ 0 is a collision of its own)
    contact = np.full(n_samples, np.inf)
    n_obstacles = centers.shape[0]
    # Which obstacles go on the time grid: moving ones under constant-velocity prediction, and
    # every one when the prediction is the Euler polyline; the rest get the closed form.
    sampled = np.zeros(n_obstacles, dtype=bool)
    vel = None
    if settings.prediction == "constant_velocity" and velocities is not None and n_obstacles:
        vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
        sampled = np.any(vel != 0.0, axis=1)
    if settings.integrator != "exact":
        sampled[:] = True
    n_sampled = int(np.count_nonzero(sampled))
    if n_obstacles > n_sampled:
        closed = slice(None) if n_sampled == 0 else ~sampled
        speed = np.abs(v)
        go = speed > _STILL
        k = np.where(go, omega / np.where(go, speed, 1.0), 0.0)
        decide = braking_length(v, omega, limits, settings.omega_rule)
        length = np.where(go, speed * T, 0.0)
        mx, my, _ = arc_pose(pose[0], pose[1], pose[2], v, omega, 0.5 * T)   # midpoints
        mid = np.stack((mx, my), axis=-1)
        if kernel is None:
            gap, contact = _static_gaps(pose, v, end_poses[:, :2], k, length, decide,
                                        centers[closed], rho[closed], cap,
                                        Workspace() if workspace is None else workspace, mid)
        else:
            gap, contact = kernel.static_gaps(pose, v, end_poses[:, :2], k, length, decide,
                                              centers[closed], rho[closed], cap, mid)
    if n_sampled:
        if positions is None:
            positions = rollout(pose, cmds, dt, steps, settings.integrator)
        vel = np.zeros_like(centers) if vel is None else vel
        g, c = (_sampled_gaps if kernel is None else kernel.sampled_gaps)(
            positions, v, dt, centers[sampled], vel[sampled], rho[sampled], cap)
        gap, contact = np.minimum(gap, g), np.minimum(contact, c)
    if wall_contact is not None:
        contact = np.minimum(contact, wall_contact)

    collision = gap <= 0.0
    braking = ~braking_admissible(v, omega, contact, limits, settings.omega_rule)
    min_gap = np.minimum(gap, cap) + settings.collision_margin   # l of eq. 6, saturated at L
    terms = objective_terms(end_poses, v, min_gap, goal, start, limits.v_max, weights,
                            v_min=limits.v_min)
    approach = _near_goal(pose, goal, settings.approach_radius)
    if (weights.progress > 0 and settings.progress_mode == "mean") or approach:
        if positions is None:   # the exact arcs at t = dt … T (x_1 … x_T, as the NMPC's)
            t = dt * np.arange(1, steps + 1)
            states = np.stack(arc_pose(pose[0], pose[1], pose[2], v[:, None], omega[:, None],
                                       t[None, :]), axis=-1)
        else:
            states = positions[:, 1:]
        if weights.progress > 0 and settings.progress_mode == "mean":
            terms["progress"] = running_progress(states, goal, start)
        if approach:  # the goal critic replaces the heading-like term near the goal, and the
            # scaled window, not a reward for speed, sets how fast the robot approaches
            terms["aim"] = goal_closeness(states, goal, settings.approach_radius)
            terms["velocity"] = np.zeros_like(v)
    terms["progress"] = floored_progress(terms["progress"])
    return SampleEvaluation(commands=frozen(cmds), end_poses=frozen(end_poses),
                            min_gap=frozen(min_gap), contact_length=frozen(contact),
                            collision=frozen(collision), braking=frozen(braking),
                            terms=frozen_terms(terms))


def score_samples(terms: Mapping, admissible, weights: ObjectiveWeights,
                  normalisation: str = "sum") -> tuple[Mapping[str, np.ndarray], np.ndarray]:
    """Normalise the scored terms over the admissible samples and combine them into G.

    Parameters
    ----------
    terms : Mapping[str, array (S,)]
        Raw terms, as :func:`formulations.costs.objective_terms` returns them.
    admissible : array_like of bool, shape (S,)
    weights : ObjectiveWeights
    normalisation : {"sum", "none"}

    Returns
    -------
    normalised : Mapping[str, ndarray (S,)]
        :data:`SCORED_TERMS` (``aim``, ``clearance``, ``velocity``, ``progress``) after
        eq. 12-14 (0 outside the admissible set).
    scores : ndarray (S,)
        G (eq. 5 or 9) of every admissible sample; NaN for the others (they are not scored).
    """
    mask = np.asarray(admissible, dtype=bool)
    # One call normalises all four terms: eq. 12-14 sum over the last (sample) axis.
    rows = normalise(np.stack([np.broadcast_to(terms[key], mask.shape) for key in SCORED_TERMS]),
                     normalisation, mask)
    normalised = dict(zip(SCORED_TERMS, rows))
    # G of the normalised terms: eq. 5 / 9 applied to eq. 12-14's output.
    scores = np.asarray(objective(normalised, weights, "none"), dtype=float)
    scores = np.where(mask, scores, np.nan)
    return frozen_terms(normalised), frozen(scores)


def select_sample(scores, commands) -> int:
    """Index of the best scored sample, or -1 when none is scored (all NaN).

    Ties, scores within ``TIE_TOLERANCE · max(1, |best|)`` of the best, go to the larger v, then
    the smaller |ω|, then the lower index.
    """
    scores = np.asarray(scores, dtype=float)
    best = float(np.fmax.reduce(scores)) if scores.size else math.nan   # NaN-skipping max
    if math.isnan(best):
        return -1
    idx = np.flatnonzero(scores >= best - TIE_TOLERANCE * max(1.0, abs(best)))  # NaN: False
    if idx.size == 1:
        return int(idx[0])
    cmds = np.asarray(commands, dtype=float).reshape(-1, 2)
    order = np.lexsort((idx, np.abs(cmds[idx, 1]), -cmds[idx, 0]))
    return int(idx[order[0]])


@dataclass(frozen=True, slots=True)
class SearchResult:
    """Everything one window search computed; arrays are read-only.

    Attributes
    ----------
    commands : ndarray (S, 2)
        Every sample ``[v, ω]``.
    window : tuple of 4 floats
        V_c ∩ V_d as ``(v_lo, v_hi, ω_lo, ω_hi)``.
    end_poses : ndarray (S, 3)
    min_gap : ndarray (S,)
        l of eq. 6 saturated at L, ``min(l, L)``, m.
    contact_length : ndarray (S,)
        dist(v, ω) of eq. 3, m.
    terms : Mapping[str, ndarray (S,)]
        Raw terms of every sample (:data:`formulations.costs.TERM_KEYS`).
    normalised : Mapping[str, ndarray (S,)]
        Normalised scored terms (0 for inadmissible samples).
    scores : ndarray (S,)
        G of every admissible sample, NaN otherwise.
    collision, braking : ndarray (S,) of bool
        Why a sample is inadmissible (both may hold).
    chosen : int
        Index of the chosen sample, -1 when none is admissible.
    command : ndarray (2,)
        The chosen sample, or the hardest braking command when none is admissible.
    trajectory : ndarray (T + 1, 3)
        Predicted poses of ``command`` held over the horizon.
    braking_command : ndarray (2,)
        The hardest braking command inside V_c ∩ V_d (a grid sample when the search built the
        grid with ``grid_rule="window"``; the program's grid need not contain it).
    """

    commands: np.ndarray
    window: tuple
    end_poses: np.ndarray
    min_gap: np.ndarray
    contact_length: np.ndarray
    terms: Mapping[str, np.ndarray]
    normalised: Mapping[str, np.ndarray]
    scores: np.ndarray
    collision: np.ndarray
    braking: np.ndarray
    chosen: int
    command: np.ndarray
    trajectory: np.ndarray
    braking_command: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def admissible(self) -> np.ndarray:
        """Samples in V_r = V_c ∩ V_d ∩ V_m (within the grid)."""
        return ~(self.collision | self.braking)

    @property
    def feasible(self) -> bool:
        """True when some sample was admissible (``command`` is then the maximiser)."""
        return self.chosen >= 0

    @property
    def n_samples(self) -> int:
        """S, the number of samples scored."""
        return int(self.commands.shape[0])

    @property
    def n_admissible(self) -> int:
        """Samples in V_r."""
        return int(np.count_nonzero(self.admissible))

    @property
    def reason_codes(self) -> np.ndarray:
        """Per sample, why it is inadmissible as a code: 0 admissible, 1 collision, 2 braking
        (outside V_m, eq. 3), 3 both (int8)."""
        return self.collision.astype(np.int8) + 2 * self.braking.astype(np.int8)

    @property
    def objective(self) -> float:
        """G of the chosen sample (NaN when infeasible)."""
        return float(self.scores[self.chosen]) if self.feasible else math.nan

    def reasons(self) -> tuple[str, ...]:
        """Per sample: ``""`` (admissible), ``"collision"``, ``"braking"`` or both joined by +."""
        out = []
        for c, b in zip(self.collision.tolist(), self.braking.tolist()):
            out.append("+".join(r for r, on in (("collision", c), ("braking", b)) if on))
        return tuple(out)


class _FusedResult(SearchResult):
    """A :class:`SearchResult` of the fused compiled step (:func:`_fused_result`) whose
    fields are made on first access, as read-only views of the kernel's blocks, and then
    kept in the base class's slots: a step that reads the command and the trajectory pays
    for those only. It compares, prints, copies and pickles as the SearchResult it stands
    for (copies and ``dataclasses.replace`` give a plain SearchResult)."""

    __slots__ = ("_blocks",)

    def __new__(cls, *args, **kwargs):   # dataclasses.replace(...) and the like
        return SearchResult(*args, **kwargs)

    def __reduce__(self):
        return SearchResult, tuple(getattr(self, f.name) for f in fields(SearchResult))


def _lazy_field(name, make):
    slot = _SLOTS[name]

    def get(self):
        try:
            return slot.__get__(self)
        except AttributeError:
            value = make(*self._blocks, self.chosen)
            slot.__set__(self, value)
            return value
    return property(get, doc=f"The fused step's ``{name}`` (made on first access).")


# Makers of the fused step's fields from its blocks (out: commands (S, 2), end poses (S, 3),
# trajectory (K + 1, 3), window (4), braking command (2), in this order; see fused_search).
_FUSED_MAKERS = {
    "commands": lambda out, blk, flags, program, chosen: out[:2 * blk.shape[1]].reshape(-1, 2),
    "window": lambda out, blk, flags, program, chosen: tuple(out[-6:-2].tolist()),
    "end_poses": lambda out, blk, flags, program, chosen: out[2 * blk.shape[1]:
                                                              5 * blk.shape[1]].reshape(-1, 3),
    "min_gap": lambda out, blk, flags, program, chosen: blk[_FUSED_OTHER[0]],
    "contact_length": lambda out, blk, flags, program, chosen: blk[_FUSED_OTHER[1]],
    "terms": lambda out, blk, flags, program, chosen: _Rows(
        blk, _FUSED_ROWS_PROGRAM if program else _FUSED_ROWS),
    "normalised": lambda out, blk, flags, program, chosen: _Rows(blk, _FUSED_NORMALISED),
    "scores": lambda out, blk, flags, program, chosen: blk[_FUSED_OTHER[2]],
    "collision": lambda out, blk, flags, program, chosen: flags[0],
    "braking": lambda out, blk, flags, program, chosen: flags[1],
    "command": lambda out, blk, flags, program, chosen: (
        out[2 * chosen:2 * chosen + 2] if chosen >= 0 else out[-2:]),
    "trajectory": lambda out, blk, flags, program, chosen: out[5 * blk.shape[1]:-6]
    .reshape(-1, 3),
    "braking_command": lambda out, blk, flags, program, chosen: out[-2:],
}
_SLOTS = {f.name: SearchResult.__dict__[f.name] for f in fields(SearchResult)}
for _name, _make in _FUSED_MAKERS.items():
    setattr(_FusedResult, _name, _lazy_field(_name, _make))
# Fields without a maker (none today) take their defaults, called when a factory's.
_FUSED_PLAIN = tuple((f.name, f.default_factory, True) if f.default is MISSING else
                     (f.name, f.default, False) for f in fields(SearchResult)
                     if f.name not in _FUSED_MAKERS and f.name != "chosen")
if any(value is MISSING for _, value, _ in _FUSED_PLAIN):
    raise TypeError("every SearchResult field without a default needs a maker in "
                    "formulations.search._FUSED_MAKERS (the fused step's results)")
_new_fused = object.__new__
_set_chosen = _SLOTS["chosen"].__set__
_set_blocks = _FusedResult._blocks.__set__
del _name, _make


def window_search(pose, velocity, goal, start, centers, radii, limits: Limits,
                  weights: ObjectiveWeights, settings: SearchSettings, *, velocities=None,
                  robot_radius: float = 0.0, commands=None,
                  workspace: Workspace | None = None, backend: str = "auto",
                  gap_cap=None, walls=None) -> SearchResult:
    """One step of DWA / EDWA: the admissible maximiser of G over a grid of V_c ∩ V_d.

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``[x, y, θ]``.
    velocity : array_like, shape (2,)
        Current ``[v, ω]`` (the window's centre, eq. 2).
    goal, start : array_like, shape (2,)
    centers, radii, velocities
        Obstacles, as in :func:`evaluate_samples`.
    limits : Limits
    weights : ObjectiveWeights
        ``heading_term="heading"`` is DWA (eq. 5), ``"dh"`` EDWA (eq. 9).
    settings : SearchSettings
    robot_radius : float
    commands : array_like, shape (S, 2), optional
        Search these samples instead of the grid (for teaching and tests; the caller then
        answers for their lying in V_c ∩ V_d).
    workspace : Workspace, optional
        Scratch memory reused between calls (see :func:`evaluate_samples`).
    backend : {"auto", "numpy", "numba"}
        Who computes the gaps, the scores and the choice (:data:`BACKENDS`); the same result.
    gap_cap : float or array_like (S,), optional
        Per-sample cap of the gap (see :func:`evaluate_samples`); an array needs one value
        per sample of the grid (or of ``commands``).
    walls : array_like, shape (m, 2, 2), optional
        Static line-segment walls (see :func:`evaluate_samples`).

    Returns
    -------
    SearchResult

    Examples
    --------
    An open field: DWA accelerates straight at the goal ahead.

    >>> from types import SimpleNamespace
    >>> lim = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0,
    ...                       angular_accel=4.0)
    >>> weights = ObjectiveWeights(alpha=0.4, beta=0.3, gamma=0.4, heading_term="heading",
    ...                            reading="paper", safe_distance=1.0, progress=0.0,
    ...                            velocity_rule="affine")
    >>> settings = SearchSettings(dt=0.1, horizon_steps=30, dv=0.05, domega=np.pi / 30,
    ...                           normalisation="sum", integrator="exact", prediction="static",
    ...                           omega_rule="printed", collision_margin=0.01, progress_mode="end",
    ...                           clearance_rule="swept", clearance_cap=1.0, admissibility="window",
    ...                           grid_rule="window", heading_rule="eq7")
    >>> r = window_search([0, 0, 0], [0, 0], [10, 0], [0, 0], [], [], lim, weights, settings)
    >>> np.round(r.command, 12).tolist(), r.feasible
    ([0.3, 0.0], True)
    """
    kernel = _kernel(backend)
    v0, w0 = (float(c) for c in np.asarray(velocity, dtype=float).reshape(2))
    window = approach_window(dynamic_window(v0, w0, limits, settings.dt), pose, goal,
                             limits.v_max, settings.approach_radius)
    if settings.slowdown_distance is not None:
        still_c, still_r = _static_obstacles(centers, radii, velocities)
        capped = clearance_window(window, current_gap(pose, still_c, still_r, robot_radius,
                                                      walls),
                                  limits.v_max, settings.slowdown_distance,
                                  settings.slowdown_speed or 0.0)
        # the compiled kernel knows no speed cap: a cap that binds takes the numpy assembly
        slowed, window = capped != window, capped
    else:
        slowed = False
    # The whole step in one compiled call; walls need the grid's per-sample caps first
    # (evaluate_samples validates them, once).
    if (kernel is not None and commands is None and not slowed
            and (walls is None or np.size(walls) == 0)):
        fused = kernel.fused_search(pose, velocity, goal, start, centers, radii, limits,
                                    weights, settings, velocities, robot_radius, gap_cap)
        if fused is not None:
            return _fused_result(kernel, *fused)
    brake = braking_command(v0, w0, limits, settings.dt)
    if commands is None and settings.grid_rule == "program":
        commands = program_samples(window, settings.dv, settings.domega)
    elif commands is None:
        commands = window_samples(window, dv=settings.dv, domega=settings.domega,
                                  n_v=settings.n_v, n_omega=settings.n_omega,
                                  include=((v0, w0), tuple(brake)))
    ev = evaluate_samples(commands, pose, goal, start, centers, radii, limits, weights, settings,
                          velocities=velocities, robot_radius=robot_radius, workspace=workspace,
                          backend=backend, gap_cap=gap_cap, walls=walls)
    if kernel is None:
        normalised, scores = score_samples(ev.terms, ev.admissible, weights,
                                           settings.normalisation)
        chosen = select_sample(scores, ev.commands)
    else:   # score_samples and select_sample fused (the same arithmetic, compiled)
        w = (weights.alpha, weights.beta, weights.gamma) + (
            (weights.progress,) if weights.progress > 0 else ())
        rows, scores, chosen = kernel.score_select(
            np.stack([ev.terms[key] for key in SCORED_TERMS]), ev.admissible, ev.commands,
            np.array(w, dtype=float), settings.normalisation == "sum")
        normalised, scores = frozen_terms(dict(zip(SCORED_TERMS, rows))), frozen(scores)
    command = ev.commands[chosen].copy() if chosen >= 0 else brake
    trajectory = rollout(pose, command[None], settings.dt, settings.horizon_steps,
                         settings.integrator)[0]
    return SearchResult(commands=ev.commands, window=tuple(float(c) for c in window),
                        end_poses=ev.end_poses, min_gap=ev.min_gap,
                        contact_length=ev.contact_length, terms=ev.terms, normalised=normalised,
                        scores=scores, collision=ev.collision, braking=ev.braking, chosen=chosen,
                        command=frozen(command), trajectory=frozen(trajectory),
                        braking_command=frozen(brake))
