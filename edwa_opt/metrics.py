"""Episode metrics, defined once: the paper's stability measures and the comparison's extras.

The paper's measures (Section 4):

- :func:`omega_std`: σ(ω), the standard deviation of the applied angular velocity (Table 1);
- :func:`xi`: the stability improvement ξ = (σ1 − σ2)/σ1 of eq. 15;
- :func:`dramatic_changes`: the "dramatic changes" of ω and v counted in Table 2. The paper
  counted them by eye from its figures, so every rule only approximates that count; two are
  offered (:data:`CHANGE_RULES`): ``"threshold"``, the peaks plus troughs of the signal whose
  prominence reaches the paper's threshold (0.005 rad/s, 0.005 m/s), and ``"eye"``, the turning
  points of the smoothed trace whose prominence reaches a fraction of the trace's range;
- running time: steps to the goal and simulated seconds.

The extras used to compare planners on equal footing: wall-clock compute time per planning step
(:func:`compute_time_stats`), path length, minimum clearance, mean |Δv| and |Δω| per step, and
the energy of a documented differential-drive model (:class:`EnergyModel`, :func:`energy`).
Section 5's "backs up a distance" is :func:`back_off` (the largest retreat driven backwards).

:func:`episode_metrics` gathers all of them into one flat dict of plain Python scalars, the row
format every sweep and paper table builds on; its keys are documented in :data:`METRICS`.
Signals are the *applied* commands (``log.commands``, after saturation), not the requests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Mapping

import numpy as np

from .errors import ConfigurationError, InputError
from .protocol import PlanStatus
from .validation import require_number

if TYPE_CHECKING:  # pragma: no cover
    from .simulator import EpisodeLog

__all__ = [
    "OMEGA_CHANGE_THRESHOLD",
    "V_CHANGE_THRESHOLD",
    "CHANGE_RULES",
    "EYE_WINDOW",
    "EYE_PROMINENCE",
    "METRICS",
    "longest_run",
    "EnergyModel",
    "omega_std",
    "xi",
    "dramatic_changes",
    "compute_time_stats",
    "path_length",
    "min_clearance",
    "mean_abs_change",
    "REVERSE_TOLERANCE",
    "BackOff",
    "signed_step_lengths",
    "back_off",
    "energy",
    "episode_metrics",
]

#: Threshold of a dramatic change of ω, rad/s (the paper, Section 4, Table 2).
OMEGA_CHANGE_THRESHOLD = 0.005
#: Threshold of a dramatic change of v, m/s (the paper, Section 4, Table 2).
V_CHANGE_THRESHOLD = 0.005
#: Counting rules of :func:`dramatic_changes`; both approximate the paper's count by eye.
CHANGE_RULES: tuple[str, ...] = ("threshold", "eye")
#: Samples of the centred moving average of the ``"eye"`` rule (0.5 s at dt = 0.1 s).
EYE_WINDOW = 5
#: Smallest prominence of the ``"eye"`` rule, as a fraction of the smoothed trace's range.
EYE_PROMINENCE = 0.1


def _signal(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise InputError(f"{name} must be a 1-D signal, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite")
    return arr


def omega_std(omega) -> float:
    """σ(ω): standard deviation (ddof = 0) of the applied angular velocity (Table 1).

    Parameters
    ----------
    omega : array_like, shape (n,)
        Applied angular velocity per control step, rad/s.

    Returns
    -------
    float
        σ(ω) in rad/s; NaN for an empty signal.

    Examples
    --------
    >>> omega_std([0.1, -0.1, 0.1, -0.1])
    0.1
    """
    w = _signal("omega", omega)
    return float(np.std(w)) if w.size else math.nan


def xi(sigma_baseline: float, sigma_new: float) -> float:
    """Stability improvement ξ = (σ1 − σ2)/σ1 of eq. 15.

    Parameters
    ----------
    sigma_baseline : float
        σ1, the baseline's (the paper: DWA's) σ(ω), > 0.
    sigma_new : float
        σ2, the compared planner's (the paper: EDWA's) σ(ω), ≥ 0.

    Returns
    -------
    float
        ξ as a fraction (0.317 is the paper's 31.7 % in Scene 1); positive when the new planner
        is steadier, negative when it is less steady.

    Raises
    ------
    InputError
        When σ1 ≤ 0 (ξ is undefined for a baseline that never turns) or σ2 < 0, or either is
        not a finite number.

    Examples
    --------
    >>> round(xi(0.1123, 0.0767), 3)   # Table 1, Scene 1
    0.317
    """
    s1, s2 = float(sigma_baseline), float(sigma_new)
    if not math.isfinite(s1) or s1 <= 0:
        raise InputError(f"sigma_baseline must be a finite number > 0, got {sigma_baseline!r}")
    if not math.isfinite(s2) or s2 < 0:
        raise InputError(f"sigma_new must be a finite number >= 0, got {sigma_new!r}")
    return (s1 - s2) / s1


def _moving_average(x: np.ndarray, window: int) -> np.ndarray:
    # Centred, the ends padded with their own values (no fake dip or rise at the record's ends).
    half = window // 2
    padded = np.concatenate((np.full(half, x[0]), x, np.full(half, x[-1])))
    csum = np.concatenate(([0.0], np.cumsum(padded)))
    return (csum[window:] - csum[:-window]) / window


def dramatic_changes(signal, threshold: float = OMEGA_CHANGE_THRESHOLD, *,
                     rule: str = "threshold", window: int = EYE_WINDOW,
                     relative_prominence: float = EYE_PROMINENCE) -> int:
    """Number of dramatic changes of a signal (Table 2), by one of two counting rules.

    The paper "counted the number of drastic changes ... from Figures 4 and 5", by eye; a rule
    can only approximate that, and the two rules here bracket what a reader does.

    ``rule="threshold"`` (the default)
        The peaks plus troughs whose prominence is at least ``threshold``: a reversal of
        direction counts when the signal swings by at least ``threshold`` on both sides of it
        before rising above (for a trough: falling below) it again, which is the prominence of
        :func:`scipy.signal.find_peaks`. It reads the paper's "threshold value ... 0.005"
        literally and counts every such swing, however small on the figure's scale.
    ``rule="eye"``
        The turning points of the smoothed trace whose prominence is at least
        ``relative_prominence`` times the smoothed trace's range (max − min), and never less
        than ``threshold``; turning points alternate, so consecutive peaks with no such trough
        between them count once (a plateau with a shallow dip is one bump). The smoothing is a
        centred moving average over ``window`` samples (ends padded with the end values).
        Why these values: a figure's axes are scaled to the trace (the y-axis spans its
        range, the x-axis the run's ~400 steps), so what a reader sees is relative to both.
        ``window`` = 5 samples (0.5 s) is about 1 mm of a printed panel's ~8 cm for 400 steps,
        the width of the plotted line: wiggles narrower than that are not resolved. A swing of
        10 % of the axis height (~5 mm on a 5 cm panel) is an obvious bump; smaller ones read
        as the line's jitter. The floor ``threshold`` keeps the noise of a trace that hardly
        varies from counting.

    Flat extrema (plateaus) count once; the end points of the signal never count, since no
    reversal is seen there. Both rules approximate the paper's count by eye; neither is it.

    Parameters
    ----------
    signal : array_like, shape (n,)
        The applied ω (rad/s) or v (m/s) per control step.
    threshold : float
        Smallest prominence that counts, in the signal's units (> 0); the paper uses
        :data:`OMEGA_CHANGE_THRESHOLD` and :data:`V_CHANGE_THRESHOLD` (both 0.005).
    rule : {"threshold", "eye"}
        Counting rule (:data:`CHANGE_RULES`).
    window : int
        Odd number of samples of the ``"eye"`` rule's moving average (≥ 1; 1 is no smoothing).
    relative_prominence : float
        Fraction of the smoothed trace's range that a turning point's prominence must reach
        under the ``"eye"`` rule, in (0, 1].

    Returns
    -------
    int

    Examples
    --------
    Two full periods of a square wave of amplitude 0.1 reverse three times inside the record:

    >>> dramatic_changes([0, 0, 0.1, 0.1, 0, 0, 0.1, 0.1, 0, 0], 0.005)
    3
    """
    x = _signal("signal", signal)
    threshold = require_number("threshold", threshold, lo=0.0, lo_open=True)
    if rule not in CHANGE_RULES:
        raise ConfigurationError(f"rule must be one of {CHANGE_RULES}, got {rule!r}")
    if isinstance(window, bool) or not isinstance(window, int) or window < 1 or window % 2 == 0:
        raise ConfigurationError(f"window must be an odd integer >= 1, got {window!r}")
    relative_prominence = require_number("relative_prominence", relative_prominence, lo=0.0,
                                         hi=1.0, lo_open=True)
    if x.size < 3:
        return 0
    from scipy.signal import find_peaks  # scipy.signal takes ~0.7 s to import: only when used

    if rule == "threshold":
        peaks, _ = find_peaks(x, prominence=threshold)
        troughs, _ = find_peaks(-x, prominence=threshold)
        return int(peaks.size + troughs.size)
    x = _moving_average(x, window)
    prominence = max(threshold, relative_prominence * float(x.max() - x.min()))
    peaks, _ = find_peaks(x, prominence=prominence)
    troughs, _ = find_peaks(-x, prominence=prominence)
    # Turning points alternate: two peaks without a counted trough between them are one
    # raised stretch to the eye (a shallow dip on a plateau), so count the runs of one kind.
    kinds = np.r_[np.ones(peaks.size), -np.ones(troughs.size)][np.argsort(np.r_[peaks, troughs])]
    return int(kinds.size and 1 + np.count_nonzero(np.diff(kinds)))


def compute_time_stats(compute_times) -> dict[str, float]:
    """Median, 95th percentile and maximum of the per-step compute times.

    Parameters
    ----------
    compute_times : array_like, shape (n,)
        Wall-clock seconds of each ``plan`` call.

    Returns
    -------
    dict
        ``{"median": ..., "p95": ..., "max": ...}`` in seconds (the percentile interpolates
        linearly, numpy's default); NaN for an empty record.
    """
    t = _signal("compute_times", compute_times)
    if t.size == 0:
        return {"median": math.nan, "p95": math.nan, "max": math.nan}
    return {"median": float(np.median(t)), "p95": float(np.percentile(t, 95)),
            "max": float(t.max())}


def path_length(v, dt: float) -> float:
    """Length of the path driven: Σ |v_k|·dt.

    With each command held over a period and integrated exactly (arcs), this is the exact arc
    length of the robot's path, not the length of the polyline through the sampled poses
    (which cuts every arc's chord and is shorter by a factor sinc(ω·dt/2) per step).

    Parameters
    ----------
    v : array_like, shape (n,)
        Applied linear velocity per step, m/s.
    dt : float
        Control period, s (> 0).

    Returns
    -------
    float
        Metres.
    """
    v = _signal("v", v)
    dt = require_number("dt", dt, lo=0.0, lo_open=True)
    return float(np.abs(v).sum() * dt)


def min_clearance(clearance) -> float:
    """Smallest robot-to-obstacle gap over the episode, m (inf when nothing was near).

    Parameters
    ----------
    clearance : array_like, shape (n,)
        Per-step swept clearance recorded by the simulator (inf entries without obstacles).
    """
    c = np.asarray(clearance, dtype=float).reshape(-1)
    if np.any(np.isnan(c)):
        raise InputError("clearance must not contain NaN")
    return float(c.min()) if c.size else math.inf


def mean_abs_change(signal) -> float:
    """Mean absolute change per step, mean |x_k − x_{k−1}| (NaN with fewer than 2 samples).

    :func:`episode_metrics` applies it to the velocity sequence that starts with the episode's
    initial velocity, so that an n-step episode has n changes.
    """
    x = _signal("signal", signal)
    return float(np.mean(np.abs(np.diff(x)))) if x.size >= 2 else math.nan


#: A step shorter than this backwards, m, counts as standing still in :func:`back_off`
#: (braking to rest can end a hair below zero in floating point).
REVERSE_TOLERANCE = 1e-6


def signed_step_lengths(states) -> np.ndarray:
    """Signed length of each step of a trajectory along the robot's heading, m.

    Step k goes from pose k to pose k + 1; its length is the displacement projected on the mean
    heading θ̄_k = θ_k + wrap(θ_{k+1} − θ_k)/2: positive driving forwards, negative in reverse.
    For a command held over the step and integrated exactly (an arc, the simulator's plant) the
    chord points along θ̄_k, so this is ± the chord; with the Euler plant it is the step's
    v·dt times cos(ω·dt/2).

    Parameters
    ----------
    states : array_like, shape (n + 1, k ≥ 3)
        Poses ``[x, y, θ, ...]`` at the sample instants (an episode log's ``states``).

    Returns
    -------
    ndarray, shape (n,)
    """
    s = np.asarray(states, dtype=float)
    if s.ndim != 2 or s.shape[1] < 3:
        raise InputError(f"states must have shape (n + 1, >= 3) of [x, y, θ, ...], got "
                         f"{s.shape}")
    if not np.all(np.isfinite(s[:, :3])):
        raise InputError("states must be finite")
    d = np.diff(s[:, :2], axis=0)
    dth = np.diff(s[:, 2])
    mid = s[:-1, 2] + np.arctan2(np.sin(dth), np.cos(dth)) / 2
    return d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)


@dataclass(frozen=True, slots=True)
class BackOff:
    """How far a robot backed off (:func:`back_off`); times are NaN when it never reversed.

    Attributes
    ----------
    distance : float
        The largest retreat, m: the largest drop of the signed odometer (the cumulative signed
        step length along the heading) below its running maximum. 0 for a robot that never
        drives backwards.
    start_time, end_time : float
        When that retreat began (the last instant at the odometer's maximum before it) and when
        it was deepest, s.
    first_reverse_time : float
        When the robot first drove backwards (the start of the first backward step), s.
    reversed_distance : float
        Every backward step's length summed, m (≥ ``distance``).
    """

    distance: float
    start_time: float
    end_time: float
    first_reverse_time: float
    reversed_distance: float

    @property
    def reversed(self) -> bool:
        """Whether the robot drove backwards at all."""
        return self.reversed_distance > 0.0


def back_off(states, times=None, *, since: float | None = None,
             tolerance: float = REVERSE_TOLERANCE) -> BackOff:
    """How far the robot backed off: its largest retreat driven backwards (Section 5).

    The paper's robot "stops briefly and then retreats a long distance along the oblique rear"
    under DWA (Figure 9) and "backs up a short distance" under EDWA (Figure 10). The odometer
    S_t = Σ_{k<t} s_k sums the signed step lengths s_k of :func:`signed_step_lengths` (driving
    forwards adds, reversing subtracts); the back-off is max_t (max_{u≤t} S_u − S_t), the
    deepest drop of S below its running maximum. A single reverse of length L gives L; forward
    driving only gives 0; a wiggle (back a, forward b < a, back c) gives a − b + c, the net
    retreat from the farthest point, so a retreat that pauses or jitters forwards is measured
    whole. Turning round and driving forwards is not a back-off (see
    :func:`edwa_opt.navigation.metrics.progress_loss` for ground lost along a path).

    Parameters
    ----------
    states : array_like, shape (n + 1, k ≥ 3)
        Poses ``[x, y, θ, ...]`` at the sample instants (an episode log's ``states``).
    times : array_like, shape (n + 1,), optional
        Their times, s; the sample index when omitted.
    since : float, optional
        Measure only from this time on (e.g. when an obstacle appears): the running maximum
        starts there. From the start when omitted.
    tolerance : float
        Backward steps shorter than this, m (≥ 0), count as standing still
        (:data:`REVERSE_TOLERANCE`).

    Returns
    -------
    BackOff
    """
    s = signed_step_lengths(states)
    n = s.size
    t = np.arange(n + 1, dtype=float) if times is None else np.asarray(times, dtype=float)
    if t.shape != (n + 1,):
        raise InputError(f"times must have one value per state ({n + 1}), got shape {t.shape}")
    tolerance = require_number("tolerance", tolerance, lo=0.0)
    s = np.where(s < -tolerance, s, np.maximum(s, 0.0))
    if since is not None:
        s = np.where(t[:-1] >= require_number("since", since) - 1e-12, s, 0.0)
    back = s < 0
    if not back.any():
        return BackOff(0.0, math.nan, math.nan, math.nan, 0.0)
    odometer = np.concatenate(([0.0], np.cumsum(s)))
    drop = np.maximum.accumulate(odometer) - odometer
    end = int(np.argmax(drop))
    start = end - int(np.argmax(odometer[end::-1]))   # the last instant at the maximum
    return BackOff(float(drop[end]), float(t[start]), float(t[end]),
                   float(t[int(np.argmax(back))]), float(-s[back].sum()))


@dataclass(frozen=True, slots=True)
class EnergyModel:
    """Parameters of the differential-drive energy model of :func:`energy`.

    The robot is a rigid body of mass m and yaw inertia I on two driven wheels a track width b
    apart, each carrying half the weight; the wheels' speeds are v_r,l = v ± ω·b/2. Each
    control period holds a command (v, ω) (the simulator's model), and the change from one
    command to the next is made at constant acceleration.

    *Acceleration.* During a change from (v, ω) to (v', ω') the wheel forces are constant,
    F_r,l = m·v̇/2 ± I·ω̇/b, with the impulses J_r,l = ∫F dt = m·Δv/2 ± I·Δω/b, and each
    wheel's motor does the work

        W = J·(u + u')/2            (wheel speed u → u', not changing sign),

    whose sum over both wheels is the change of kinetic energy ½·m·v² + ½·I·ω². When the wheel
    reverses (u·u' < 0) the change splits at u = 0 into a braking and a driving part,
    W₁ = J·u·|u| / (2(|u| + |u'|)) and W₂ = J·u'·|u'| / (2(|u| + |u'|)). The result does not
    depend on how long the change takes.

    *Braking.* Negative motor work is recovered with the efficiency ``regeneration``; the
    default 0 means none. That is the usual case for small mobile robots, whose motor drivers
    dump back-EMF into a brake resistor, and the reading the paper's energy claim rests on
    (fewer dramatic velocity changes, less energy): with full regeneration the kinetic terms
    would telescope to the final minus the initial kinetic energy, and jitter would cost
    nothing but rolling losses. Each motor recovers (or wastes) its own braking work: a braking
    wheel does not power the accelerating one.

    *Rolling resistance.* Over a period dt at the commanded speeds each wheel loses
    C_rr·(m·g/2)·|u|·dt, which is C_rr·m·g·|v|·dt when driving straight and
    C_rr·m·g·max(|v|, |ω|·b/2)·dt in general (turning on the spot costs energy too).

    Parameters
    ----------
    mass : float
        m, kg (> 0). Default 10 kg, a small indoor robot.
    inertia : float
        I, yaw moment of inertia, kg·m² (≥ 0). Default 0.3 kg·m², about a uniform disc of
        10 kg and radius 0.25 m (½·m·r² = 0.3125).
    rolling_coefficient : float
        C_rr, dimensionless (≥ 0). Default 0.02, rubber wheels on an indoor floor.
    gravity : float
        g, m/s² (> 0).
    track_width : float
        b, distance between the wheels, m (> 0). Default 0.4 m.
    regeneration : float
        Fraction of negative motor work recovered, in [0, 1]. Default 0.

    Examples
    --------
    >>> EnergyModel(mass=-1.0)
    Traceback (most recent call last):
    ...
    edwa_opt.errors.ConfigurationError: mass must be in (0, inf], got -1.0
    """

    mass: float = 10.0
    inertia: float = 0.3
    rolling_coefficient: float = 0.02
    gravity: float = 9.81
    track_width: float = 0.4
    regeneration: float = 0.0

    def __post_init__(self) -> None:
        for name, kwargs in (("mass", dict(lo=0.0, lo_open=True)), ("inertia", dict(lo=0.0)),
                             ("rolling_coefficient", dict(lo=0.0)),
                             ("gravity", dict(lo=0.0, lo_open=True)),
                             ("track_width", dict(lo=0.0, lo_open=True)),
                             ("regeneration", dict(lo=0.0, hi=1.0))):
            value = require_number(name, getattr(self, name), **kwargs)
            if math.isinf(value):
                raise ConfigurationError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)


DEFAULT_ENERGY_MODEL = EnergyModel()


def _wheel_work(impulse: np.ndarray, before: np.ndarray, after: np.ndarray):
    """Driving and braking work of one wheel for each change (see :class:`EnergyModel`)."""
    reverses = before * after < 0
    total = np.abs(before) + np.abs(after)
    safe = np.where(reverses, total, 1.0)
    first = np.where(reverses, impulse * before * np.abs(before) / (2 * safe),
                     impulse * (before + after) / 2)
    second = np.where(reverses, impulse * after * np.abs(after) / (2 * safe), 0.0)
    pieces = np.stack((first, second))
    return np.maximum(pieces, 0.0).sum(), np.minimum(pieces, 0.0).sum()


def energy(log_or_v, omega=None, dt: float | None = None, *,
           model: EnergyModel = DEFAULT_ENERGY_MODEL, initial=(0.0, 0.0)) -> float:
    """Energy drawn by the drive over an episode, J, under :class:`EnergyModel`.

    E = Σ_k Σ_wheels [W⁺ + η·W⁻]_k + Σ_k C_rr·(m·g/2)·(|v_r| + |v_l|)_k·dt

    where W⁺ and W⁻ are the driving and braking work of the change from the velocity of
    step k − 1 (the initial velocity for k = 0) to the command of step k, and η is
    ``regeneration``.

    Parameters
    ----------
    log_or_v : EpisodeLog or array_like, shape (n,)
        An episode log (its applied commands, dt and initial velocity are used), or the
        applied linear velocity per step, m/s.
    omega : array_like, shape (n,), optional
        Applied angular velocity per step, rad/s (with arrays only).
    dt : float, optional
        Control period, s (with arrays only).
    model : EnergyModel
    initial : (float, float)
        Velocity (v, ω) before the first step (with arrays only), m/s and rad/s.

    Returns
    -------
    float
        Joules.

    Examples
    --------
    Accelerating 10 kg from rest to 1 m/s and holding it for 1 s, without rolling losses:

    >>> energy([1.0] * 10, [0.0] * 10, 0.1, model=EnergyModel(rolling_coefficient=0.0))
    5.0
    """
    if hasattr(log_or_v, "commands"):
        if omega is not None or dt is not None:
            raise InputError("pass either an EpisodeLog or arrays (v, omega, dt), not both")
        log = log_or_v
        v, w = log.commands[:, 0], log.commands[:, 1]
        dt, initial = log.dt, log.states[0, 3:5]
    elif omega is None or dt is None:
        raise InputError("energy(v, omega, dt) needs omega and dt with array input")
    else:
        v, w = log_or_v, omega
    v, w = _signal("v", v), _signal("omega", w)
    if v.shape != w.shape:
        raise InputError(f"v and omega must have the same length, got {v.size} and {w.size}")
    dt = require_number("dt", dt, lo=0.0, lo_open=True)
    v0, w0 = (float(c) for c in np.asarray(initial, dtype=float).reshape(2))
    m, inertia, half_b = model.mass, model.inertia, model.track_width / 2
    v_prev = np.concatenate(([v0], v[:-1]))
    w_prev = np.concatenate(([w0], w[:-1]))
    drive = rolling = 0.0
    for sign in (1.0, -1.0):  # right wheel, left wheel
        impulse = m * (v - v_prev) / 2 + sign * inertia * (w - w_prev) / model.track_width
        after = v + sign * half_b * w
        positive, negative = _wheel_work(impulse, v_prev + sign * half_b * w_prev, after)
        drive += positive + model.regeneration * negative
        rolling += np.abs(after).sum()
    rolling *= model.rolling_coefficient * m * model.gravity / 2 * dt
    return float(drive + rolling)


_STATUS_KEYS = tuple(f"n_{s.value}" for s in PlanStatus)


def longest_run(flags) -> int:
    """Length of the longest run of consecutive True values in ``flags`` (0 when none).

    Examples
    --------
    >>> longest_run([True, False, True, True, False])
    2
    """
    f = np.concatenate(([False], np.asarray(flags, dtype=bool).reshape(-1), [False]))
    edges = np.flatnonzero(np.diff(f.astype(np.int8)))   # starts and ends, alternating
    return int((edges[1::2] - edges[::2]).max(initial=0))

#: Every key of :func:`episode_metrics`, with its meaning and unit, in the order returned.
METRICS: Mapping[str, str] = MappingProxyType({
    "scenario": "scenario name (str)",
    "planner": "planner name (str)",
    "outcome": "why the episode ended: goal, collision, timeout, planner_error, observer_error, "
               "metric_error or stuck (str)",
    "success": "the goal was reached (bool)",
    "collision": "the robot touched an obstacle (bool)",
    "timeout": "the step cap was reached (bool; the episode was truncated)",
    "planner_error": "the planner raised or returned a non-finite command (bool)",
    "stuck": "no progress by the simulator's stuck criterion, when one was given (bool)",
    "recoveries": "recovery behaviours a wrapper started (edwa_opt.recovery; int)",
    "longest_standstill": "longest run of consecutive steps with planner status standstill "
                          "(at rest short of the goal, edwa_opt.protocol.is_standstill), s",
    "steps": "control steps taken; the paper's running time when success (int)",
    "sim_time": "simulated time, steps·dt, s",
    "final_goal_distance": "distance from the final position to the goal, m",
    "omega_std": "σ(ω) of the applied angular velocity, ddof 0, rad/s (Table 1)",
    "v_std": "σ(v) of the applied linear velocity, ddof 0, m/s",
    "omega_changes": "dramatic changes of ω, prominence ≥ 0.005 rad/s (Table 2) (int)",
    "v_changes": "dramatic changes of v, prominence ≥ 0.005 m/s (Table 2) (int)",
    "omega_changes_eye": "dramatic changes of ω, turning points of the 5-sample moving average "
                         "with prominence ≥ 10 % of its range (and ≥ 0.005 rad/s) (int)",
    "v_changes_eye": "dramatic changes of v, the same rule as omega_changes_eye (int)",
    "path_length": "length of the driven path, Σ|v|·dt, m",
    "min_clearance": "smallest swept robot-to-obstacle gap, m (inf without obstacles)",
    "mean_abs_dv": "mean |Δv| per step, from the initial velocity on, m/s",
    "mean_abs_domega": "mean |Δω| per step, from the initial velocity on, rad/s",
    "energy": "drive energy under EnergyModel (the defaults unless energy_model is given), J",
    "compute_median_ms": "median wall-clock compute time per planning step, ms",
    "compute_p95_ms": "95th percentile of the compute time per planning step, ms",
    "compute_max_ms": "largest compute time of a planning step, ms",
    "n_violations": "steps whose requested command left V_c ∩ V_d and was saturated (int)",
    **{key: f"steps with planner status {key[2:]!r} (int)" for key in _STATUS_KEYS},
})


def _log_from_arrays(states, commands, dt, *, goal=None, goal_tolerance=None, outcome=None,
                     compute_times=None, clearance=None, statuses=None, requested=None,
                     scenario="arrays", planner="unknown") -> "EpisodeLog":
    """An :class:`~edwa_opt.simulator.EpisodeLog` holding plain arrays, for the metrics."""
    from .simulator import OUTCOMES, EpisodeLog

    commands = np.asarray(commands, dtype=float)
    if commands.ndim != 2 or commands.shape[1] != 2:
        if commands.ndim == 2 and commands.shape[0] == 2:
            commands = commands.T  # (2, n)
        else:
            raise InputError(f"commands must have shape (n, 2) of [v, ω], got {commands.shape}")
    n = commands.shape[0]
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] not in (3, 5) or states.shape[0] != n + 1:
        raise InputError(f"states must have shape (n + 1, 5) or (n + 1, 3): the initial state "
                         f"and the state after each of the {n} commands, got {states.shape}")
    if states.shape[1] == 3:  # poses: the robot starts at rest, then moves with the commands
        states = np.hstack((states, np.vstack((np.zeros((1, 2)), commands))))
    if not (np.all(np.isfinite(states)) and np.all(np.isfinite(commands))):
        raise InputError("states and commands must be finite")
    dt = require_number("dt", dt, lo=0.0, lo_open=True)
    goal_arr = np.full(2, np.nan) if goal is None else np.asarray(goal, dtype=float).reshape(2)
    tol = 0.0 if goal_tolerance is None else require_number("goal_tolerance", goal_tolerance,
                                                            lo=0.0)

    def per_step(name, values, fill):
        if values is None:
            return np.full(n, fill, dtype=float)
        arr = np.asarray(values, dtype=float).reshape(-1)
        if arr.size != n:
            raise InputError(f"{name} must have one value per command ({n}), got {arr.size}")
        return arr

    gaps = per_step("clearance", clearance, math.inf)
    if outcome is None:  # documented inference: contact, then arrival, else not arrived
        reached = goal is not None and np.hypot(*(states[-1, :2] - goal_arr)) <= tol
        outcome = "collision" if np.any(gaps < 0) else ("goal" if reached else "timeout")
    if outcome not in OUTCOMES:
        raise InputError(f"outcome must be one of {', '.join(OUTCOMES)}, got {outcome!r}")
    req = commands if requested is None else np.asarray(requested, dtype=float).reshape(n, 2)
    status_values = ((PlanStatus.OK.value,) * n if statuses is None
                     else tuple(PlanStatus(s).value for s in statuses))
    if len(status_values) != n:
        raise InputError(f"statuses must have one entry per command ({n}), got "
                         f"{len(status_values)}")
    return EpisodeLog(
        scenario=str(scenario), planner=str(planner), times=dt * np.arange(n + 1),
        states=states, commands=commands, requested=req,
        violations=np.any(np.abs(commands - req) > 1e-9, axis=1), statuses=status_values,
        compute_times=per_step("compute_times", compute_times, math.nan),
        objectives=np.full(n, math.nan), clearance=gaps,
        obstacle_positions=np.zeros((n + 1, 0, 2)), obstacle_radii=np.zeros(0),
        outcome=outcome, terminated=outcome != "timeout", truncated=outcome == "timeout",
        message="", dt=dt, goal=goal_arr, start=states[0, :2].copy(), goal_tolerance=tol,
        robot_radius=0.0)


def episode_metrics(log: "EpisodeLog | None" = None, *, states=None, commands=None,
                    dt: float | None = None, energy_model: EnergyModel = DEFAULT_ENERGY_MODEL,
                    **arrays) -> dict:
    """Every metric of one episode as one flat dict of plain Python scalars.

    Pass either an :class:`~edwa_opt.simulator.EpisodeLog` or plain arrays (an episode run
    outside :func:`~edwa_opt.simulator.simulate`).

    Parameters
    ----------
    log : EpisodeLog, optional
        The result of :func:`edwa_opt.simulator.simulate`.
    states : array_like, shape (n + 1, 5) or (n + 1, 3), optional
        With arrays: the initial state ``[x, y, θ, v, ω]`` and the state after each command
        (poses only: the robot starts at rest and its velocities are the commands).
    commands : array_like, shape (n, 2), optional
        With arrays: the applied ``[v, ω]`` of each step.
    dt : float, optional
        With arrays: the control period, s.
    energy_model : EnergyModel
        Parameters of the ``energy`` entry.
    **arrays
        With arrays, optional: ``goal`` (2,), ``goal_tolerance`` (m), ``outcome`` (one of
        ``goal``, ``collision``, ``timeout``, ``planner_error``), ``compute_times`` (n,),
        ``clearance`` (n,), ``statuses`` (n,), ``requested`` (n, 2), ``scenario`` and
        ``planner`` names. Without ``outcome`` it is ``collision`` when a clearance is
        negative, ``goal`` when the final position is within ``goal_tolerance`` (0 by
        default) of ``goal``, else ``timeout``. Missing compute times and a missing goal give
        NaN entries; missing clearance gives inf.

    Returns
    -------
    dict
        The keys of :data:`METRICS`, in that order, with str, int, float or bool values.
        Signal statistics of an episode without steps are NaN (``steps`` is 0).

    Raises
    ------
    InputError
        For both a log and arrays, neither, or arrays of inconsistent lengths.

    Examples
    --------
    >>> from edwa_opt import get_fixture, make_planner, simulate
    >>> scene = get_fixture("classic").replace(obstacles=[], max_steps=400)
    >>> row = episode_metrics(simulate(make_planner("goal-seeking"), scene))
    >>> row["outcome"], row["success"], row["n_violations"]
    ('goal', True, 0)

    The same from arrays (two steps at 0.5 m/s, then 1 m/s, straight ahead):

    >>> row = episode_metrics(states=[[0, 0, 0], [0.05, 0, 0], [0.15, 0, 0]],
    ...                       commands=[[0.5, 0.0], [1.0, 0.0]], dt=0.1, goal=[0.15, 0.0])
    >>> row["outcome"], round(row["path_length"], 6)
    ('goal', 0.15)
    """
    given = states is not None or commands is not None or dt is not None or arrays
    if log is not None and given:
        raise InputError("pass either an EpisodeLog or arrays (states, commands, dt), not both")
    if log is None:
        if states is None or commands is None or dt is None:
            raise InputError("episode_metrics needs an EpisodeLog, or states, commands and dt")
        log = _log_from_arrays(states, commands, dt, **arrays)
    v, w = log.commands[:, 0], log.commands[:, 1]
    velocities = log.states[:, 3:5]  # initial velocity, then the applied commands
    measured = np.asarray(log.compute_times, dtype=float)
    times = compute_time_stats(measured[np.isfinite(measured)])  # NaN: not measured (arrays)
    n = log.n_steps
    statuses = [PlanStatus(s).value for s in log.statuses]
    counts = {f"n_{s.value}": statuses.count(s.value) for s in PlanStatus}
    row = {
        "scenario": str(log.scenario),
        "planner": str(log.planner),
        "outcome": str(log.outcome),
        "success": log.outcome == "goal",
        "collision": log.outcome == "collision",
        "timeout": log.outcome == "timeout",
        "planner_error": log.outcome == "planner_error",
        "stuck": log.outcome == "stuck",
        "recoveries": len(getattr(log, "recoveries", ())),
        "longest_standstill": longest_run(np.array(statuses) == PlanStatus.STANDSTILL.value)
        * float(log.dt),
        "steps": int(n),
        "sim_time": float(n * log.dt),
        "final_goal_distance": float(np.hypot(*(log.states[-1, :2] - np.asarray(log.goal)))),
        "omega_std": omega_std(w),
        "v_std": float(np.std(v)) if n else math.nan,
        "omega_changes": dramatic_changes(w, OMEGA_CHANGE_THRESHOLD),
        "v_changes": dramatic_changes(v, V_CHANGE_THRESHOLD),
        "omega_changes_eye": dramatic_changes(w, OMEGA_CHANGE_THRESHOLD, rule="eye"),
        "v_changes_eye": dramatic_changes(v, V_CHANGE_THRESHOLD, rule="eye"),
        "path_length": path_length(v, log.dt),
        "min_clearance": min_clearance(log.clearance),
        "mean_abs_dv": mean_abs_change(velocities[:, 0]),
        "mean_abs_domega": mean_abs_change(velocities[:, 1]),
        "energy": energy(log, model=energy_model),
        "compute_median_ms": 1e3 * times["median"],
        "compute_p95_ms": 1e3 * times["p95"],
        "compute_max_ms": 1e3 * times["max"],
        "n_violations": int(log.n_violations),
        **counts,
    }
    return row
