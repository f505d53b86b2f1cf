"""A conformance check for planners, like Gymnasium's ``check_env``.

:func:`check_planner` runs a planner on a few small, fixed observations and checks the rules of
the :class:`~edwa_opt.protocol.Planner` protocol that every planner (built-in or third-party)
must keep for the simulator and the comparisons to treat it on an equal footing. It raises
:class:`PlannerConformanceError`, whose message names the broken rule (one of :data:`RULES`), at
the first rule broken, and returns a :class:`ConformanceReport` when all hold.

The rules, in the order they are checked:

``attributes``
    ``name`` (str), ``dt`` (a positive finite number of seconds), ``robot``
    (:class:`~edwa_opt.robot.RobotLimits`), and callable ``reset`` and ``plan``.
``result_types``
    ``plan`` returns a :class:`~edwa_opt.protocol.PlanResult` whose ``command`` is a finite
    array of shape (2,), ``status`` a :class:`~edwa_opt.protocol.PlanStatus`, ``message`` a str
    and ``compute_time`` a finite float ≥ 0.
``trajectory``
    The predicted trajectory has ``T + 1`` finite rows ``[x, y, θ]``, row 0 the current pose,
    with T ≥ 1 the planner's prediction steps (``horizon_steps``, on the planner, its config or
    a config section).
``open_field``
    With no obstacle and the goal ahead the status is ``ok`` and the command lies in
    V_c ∩ V_d (eq. 1-2, :func:`formulations.window.dynamic_window`).
``boxed_in``
    Inside a ring of overlapping discs that every command collides with, the status is
    ``infeasible`` and the command is the braking command of V_c ∩ V_d
    (:func:`formulations.window.braking_command`). A planner that declares
    ``avoids_obstacles = False`` (the goal-seeking baseline) skips this rule; the report says so.
``nan_input``
    Building an :class:`~edwa_opt.protocol.Observation` with NaN raises
    :class:`~edwa_opt.errors.InputError`; and ``plan`` on an observation whose arrays were
    replaced by NaN behind the constructor's back either raises ``InputError`` or returns a
    non-``ok`` status with a finite command inside V_c ∩ V_d, never a NaN command.
``determinism``
    Equal observations after ``reset()`` give equal results (command, status, trajectory).
``reset``
    ``reset()`` forgets everything and is idempotent: after other plans, ``reset()`` twice
    gives the same next plan as one ``reset()`` did on a fresh start.
``standstill``
    Status ``standstill`` is optional (a planner may report its resting optimum as ``ok``), but
    a planner that reports it does so only when :func:`edwa_opt.protocol.is_standstill` holds
    for the observation and the command, checked on every plan of the check and on a robot at
    rest on its goal (the goal is reached: not a standstill).

A planner that hangs on an input cannot be interrupted from here; the check then hangs too.

Examples
--------
>>> from edwa_opt import check_planner, make_planner
>>> report = check_planner(make_planner("dwa"))
>>> report.passed[:3]
('attributes', 'result_types', 'trajectory')
"""

from __future__ import annotations

import dataclasses

import math
import numbers
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

from formulations.window import braking_command, dynamic_window

from .errors import InputError
from .protocol import Observation, PlanResult, PlanStatus, is_standstill
from .robot import RobotLimits

__all__ = ["PlannerConformanceError", "ConformanceReport", "RULES", "check_planner"]

RULES: tuple[str, ...] = ("attributes", "result_types", "trajectory", "open_field", "boxed_in",
                          "nan_input", "determinism", "reset", "standstill")

_WINDOW_TOL = 1e-6   # a solver's constraint tolerance (m/s, rad/s, m), far below any grid spacing
_EQUAL_TOL = 1e-9    # equal results: identical up to the last few bits


class PlannerConformanceError(AssertionError):
    """A planner breaks a rule of the protocol; ``rule`` is its name (one of :data:`RULES`).

    A subclass of AssertionError, as Gymnasium's ``check_env`` raises: it is a failed check of
    the planner's code, not bad input to the library, and pytest reports it as a failure.
    """

    def __init__(self, rule: str, planner_name: str, detail: str):
        self.rule, self.planner_name, self.detail = rule, planner_name, detail
        super().__init__(f"planner {planner_name!r} breaks the {rule!r} rule: {detail}")


@dataclass(frozen=True, slots=True)
class ConformanceReport:
    """What :func:`check_planner` checked.

    Attributes
    ----------
    planner : str
        The planner's name.
    passed : tuple of str
        Rules that hold, in :data:`RULES` order.
    skipped : Mapping[str, str]
        Rules not applicable to this planner, with the reason.
    horizon_steps : int
        T of the trajectory rule (the trajectory has T + 1 rows).
    """

    planner: str
    passed: tuple[str, ...]
    skipped: Mapping[str, str] = field(default_factory=dict)
    horizon_steps: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "skipped", MappingProxyType(dict(self.skipped)))


def _horizon_steps(planner) -> int | None:
    """T of the planner's predictions: ``horizon_steps`` on the planner, on its config, or on
    one of its config's sections (``config.search``, ``config.program``); None when the planner
    declares none."""
    config = getattr(planner, "config", None)
    owners = [planner, config]
    if config is not None and dataclasses.is_dataclass(config):
        owners += [getattr(config, f.name) for f in dataclasses.fields(config)]
    for owner in owners:
        value = getattr(owner, "horizon_steps", None) if owner is not None else None
        if isinstance(value, numbers.Integral) and not isinstance(value, bool):
            return int(value)
    return None


def _in_window(command, window, tol: float = _WINDOW_TOL) -> bool:
    v_lo, v_hi, w_lo, w_hi = window
    return bool(v_lo - tol <= command[0] <= v_hi + tol and w_lo - tol <= command[1] <= w_hi + tol)


def _same(a: PlanResult, b: PlanResult) -> str | None:
    """Why two results differ (None when command, status and trajectory are equal)."""
    if a.status is not b.status:
        return f"status {a.status.value!r} then {b.status.value!r}"
    if not np.allclose(a.command, b.command, rtol=0.0, atol=_EQUAL_TOL):
        return f"command {a.command.tolist()} then {b.command.tolist()}"
    ta, tb = np.asarray(a.trajectory), np.asarray(b.trajectory)
    if ta.shape != tb.shape or not np.allclose(ta, tb, rtol=0.0, atol=_EQUAL_TOL,
                                               equal_nan=True):
        return "a different predicted trajectory"
    return None


class _Checker:
    def __init__(self, planner, robot: RobotLimits | None):
        self.planner = planner
        self.name = str(getattr(planner, "name", type(planner).__name__))
        self.robot = robot
        self._standstill_claims = []   # (observation, result) of every plan, for the rule

    def fail(self, rule: str, detail: str):
        raise PlannerConformanceError(rule, self.name, detail)

    # ------------------------------------------------------------ observations
    def start_velocity(self) -> tuple[float, float]:
        """A velocity inside V_c that makes V_d a real restriction (not the rest state)."""
        r = self.robot
        return (r.v_min + 0.5 * (r.v_max - r.v_min), 0.1 * r.omega_max)

    def open_field(self) -> Observation:
        v, w = self.start_velocity()
        return Observation(state=[1.0, -0.5, 0.1, v, w], goal=[6.0, 0.0], start=[1.0, -0.5])

    def one_obstacle(self) -> Observation:
        v, w = self.start_velocity()
        return Observation(state=[1.0, -0.5, 0.1, v, w], goal=[6.0, 0.0], start=[1.0, -0.5],
                           obstacle_centers=[[3.0, -0.2]], obstacle_radii=[0.5])

    def boxed_in(self) -> Observation:
        # Sixteen discs that each contain the robot's centre: every pose is in contact, so no
        # command is admissible. The robot moves at a speed it can shed within one period
        # (and turns faster than that), so that braking is also the command keeping the most
        # clearance, whatever else a planner weighs (the NMPC's slack, for instance).
        r, dt = self.robot, self.planner.dt
        v = min(max(r.v_min, r.linear_accel * dt), r.v_max)
        w = min(r.omega_max, 1.25 * r.angular_accel * dt)
        radius = 0.5 + self.robot.radius
        angles = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
        centers = 0.9 * radius * np.column_stack((np.cos(angles), np.sin(angles)))
        return Observation(state=[0.0, 0.0, 0.0, v, w], goal=[6.0, 0.0], start=[0.0, 0.0],
                           obstacle_centers=centers, obstacle_radii=np.full(16, radius))

    # ------------------------------------------------------------ calls
    def plan(self, rule: str, observation: Observation) -> PlanResult:
        try:
            result = self.planner.plan(observation)
        except Exception as exc:
            self.fail(rule, f"plan() raised {type(exc).__name__}: {exc}")
        if not isinstance(result, PlanResult):
            self.fail("result_types", f"plan() returned {type(result).__name__}, not PlanResult")
        self._standstill_claims.append((observation, result))
        return result

    def standstill_rule(self) -> None:
        # a robot at rest on its goal (reached, by the tolerance): no standstill to report
        self.reset("standstill")
        self.plan("standstill", Observation(state=[6.0, 0.0, 0.0, 0.0, 0.0], goal=[6.0, 0.0],
                                            start=[1.0, -0.5], goal_tolerance=0.5))
        for obs, result in self._standstill_claims:
            if result.status is PlanStatus.STANDSTILL and not is_standstill(obs,
                                                                             result.command):
                self.fail("standstill", f"status 'standstill' with the command "
                                        f"{np.asarray(result.command).tolist()} at the velocity "
                                        f"{obs.velocity.tolist()}, "
                                        f"{float(np.hypot(*(obs.pose[:2] - obs.goal))):.3g} m "
                                        f"from the goal (tolerance {obs.goal_tolerance}): "
                                        f"edwa_opt.protocol.is_standstill does not hold")

    def reset(self, rule: str) -> None:
        # ``rule`` is the rule being checked; a reset() that raises breaks the reset rule.
        try:
            self.planner.reset()
        except Exception as exc:
            self.fail("reset", f"reset() raised {type(exc).__name__} while checking {rule!r}: "
                               f"{exc}")

    # ------------------------------------------------------------ rules
    def attributes(self) -> None:
        p = self.planner
        if not isinstance(getattr(p, "name", None), str):
            self.fail("attributes", "needs a str attribute 'name'")
        dt = getattr(p, "dt", None)
        if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not math.isfinite(dt) \
                or dt <= 0:
            self.fail("attributes", f"dt must be a positive finite number of seconds, got {dt!r}")
        if not isinstance(getattr(p, "robot", None), RobotLimits):
            self.fail("attributes", f"robot must be a RobotLimits, got "
                                    f"{type(getattr(p, 'robot', None)).__name__}")
        for method in ("reset", "plan"):
            if not callable(getattr(p, method, None)):
                self.fail("attributes", f"needs a method {method}()")
        if self.robot is None:
            self.robot = p.robot

    def result_types(self, result: PlanResult) -> None:
        cmd = result.command
        if not isinstance(cmd, np.ndarray) or cmd.shape != (2,) or not np.all(np.isfinite(cmd)):
            self.fail("result_types", f"command must be a finite array of shape (2,), got "
                                      f"{np.asarray(cmd).tolist()}")
        if not isinstance(result.status, PlanStatus):
            self.fail("result_types", f"status must be a PlanStatus, got {result.status!r}")
        if not isinstance(result.message, str):
            self.fail("result_types", f"message must be a str, got "
                                      f"{type(result.message).__name__}")
        ct = result.compute_time
        if isinstance(ct, bool) or not isinstance(ct, float) or not math.isfinite(ct) or ct < 0:
            self.fail("result_types", f"compute_time must be a finite float >= 0 s, got {ct!r}")

    def trajectory(self, result: PlanResult, observation: Observation) -> int:
        traj = np.asarray(result.trajectory)
        steps = _horizon_steps(self.planner)
        rows = (steps + 1) if steps is not None else None
        if traj.ndim != 2 or traj.shape[1] != 3 or traj.shape[0] < 2 \
                or (rows is not None and traj.shape[0] != rows):
            want = f"({rows}, 3)" if rows is not None else "(T + 1, 3) with T >= 1"
            self.fail("trajectory", f"trajectory must have shape {want} (horizon_steps + 1 rows "
                                    f"of [x, y, θ]), got {traj.shape}")
        if not np.all(np.isfinite(traj)):
            self.fail("trajectory", "trajectory must be finite")
        if not np.allclose(traj[0], observation.pose, rtol=0.0, atol=_WINDOW_TOL):
            self.fail("trajectory", f"trajectory must start at the current pose "
                                    f"{observation.pose.tolist()}, got {traj[0].tolist()}")
        return traj.shape[0] - 1

    def open_field_rule(self, result: PlanResult, observation: Observation) -> None:
        if result.status is not PlanStatus.OK:
            self.fail("open_field", f"status must be 'ok' with no obstacle and the goal ahead, "
                                    f"got {result.status.value!r} ({result.message})")
        window = dynamic_window(*observation.velocity, self.robot, self.planner.dt)
        if not _in_window(result.command, window):
            self.fail("open_field", f"command {result.command.tolist()} lies outside "
                                    f"V_c ∩ V_d = {tuple(round(c, 9) for c in window)}")

    def boxed_in_rule(self) -> None:
        obs = self.boxed_in()
        self.reset("boxed_in")
        result = self.plan("boxed_in", obs)
        self.result_types(result)
        if result.status is not PlanStatus.INFEASIBLE:
            self.fail("boxed_in", f"status must be 'infeasible' when every command collides, got "
                                  f"{result.status.value!r} ({result.message})")
        window = dynamic_window(*obs.velocity, self.robot, self.planner.dt)
        brake = braking_command(*obs.velocity, self.robot, self.planner.dt)
        if not _in_window(result.command, window) or not np.allclose(
                result.command, brake, rtol=0.0, atol=_WINDOW_TOL):
            self.fail("boxed_in", f"command must be the braking command {brake.tolist()} of "
                                  f"V_c ∩ V_d, got {result.command.tolist()}")

    def nan_input(self) -> None:
        base = self.one_obstacle()
        try:
            Observation(state=[math.nan, *base.state[1:]], goal=base.goal, start=base.start)
        except InputError:
            pass
        else:  # pragma: no cover - the library's own guarantee
            self.fail("nan_input", "an Observation with a NaN state was accepted")
        for name, index in (("state", 0), ("state", 3), ("goal", 1), ("obstacle_centers", (0, 0))):
            obs = self.one_obstacle()
            bad = np.array(getattr(obs, name))
            bad[index] = math.nan
            object.__setattr__(obs, name, bad)  # behind the constructor's back
            self.reset("nan_input")
            try:
                result = self.planner.plan(obs)
            except InputError:
                continue
            except Exception as exc:
                self.fail("nan_input", f"plan() on NaN in {name}{list(np.atleast_1d(index))} "
                                       f"raised {type(exc).__name__} ({exc}), not InputError")
            cmd = np.asarray(getattr(result, "command", [math.nan, math.nan]), dtype=float)
            if not np.all(np.isfinite(cmd)):
                self.fail("nan_input", f"plan() on NaN in {name} returned the command "
                                       f"{cmd.tolist()}; raise InputError or brake")
            if getattr(result, "status", None) in (PlanStatus.OK, PlanStatus.STANDSTILL):
                self.fail("nan_input", f"plan() on NaN in {name} returned status "
                                       f"{result.status.value!r} (the planner's optimum); raise "
                                       f"InputError or return a non-ok status")
            v, w = base.velocity
            if not _in_window(cmd, dynamic_window(v, w, self.robot, self.planner.dt)):
                self.fail("nan_input", f"plan() on NaN in {name} returned {cmd.tolist()}, "
                                       f"outside V_c ∩ V_d")

    def determinism(self) -> PlanResult:
        obs = self.one_obstacle()
        twin = Observation(state=obs.state.copy(), goal=obs.goal.copy(), start=obs.start.copy(),
                           obstacle_centers=obs.obstacle_centers.copy(),
                           obstacle_radii=obs.obstacle_radii.copy())
        self.reset("determinism")
        first = self.plan("determinism", obs)
        self.reset("determinism")
        second = self.plan("determinism", twin)
        why = _same(first, second)
        if why is not None:
            self.fail("determinism", f"equal observations after reset() gave {why}")
        return first

    def reset_rule(self, after_one_reset: PlanResult) -> None:
        obs = self.one_obstacle()
        # Leave state behind (warm starts, counters): a few steps on other observations.
        self.plan("reset", self.open_field())
        self.plan("reset", self.boxed_in())
        self.reset("reset")
        self.reset("reset")
        again = self.plan("reset", obs)
        why = _same(after_one_reset, again)
        if why is not None:
            self.fail("reset", f"the plan after reset() twice differs from the plan after one "
                               f"reset(): {why}")


def check_planner(planner, *, robot: RobotLimits | None = None) -> ConformanceReport:
    """Check that ``planner`` keeps the rules of the planner protocol (:data:`RULES`).

    Parameters
    ----------
    planner : Planner
        Any object meant to satisfy :class:`edwa_opt.protocol.Planner`; it is reset and planned
        on a handful of small observations (its state after the check is that of a reset).
    robot : RobotLimits, optional
        The limits V_c and V_d (eq. 1-2) are checked against; ``planner.robot`` when omitted.

    Returns
    -------
    ConformanceReport
        The rules that hold and those skipped, with the reason.

    Raises
    ------
    PlannerConformanceError
        At the first rule broken; the message (and ``.rule``) names it.
    """
    check = _Checker(planner, robot)
    check.attributes()
    passed, skipped = ["attributes"], {}

    obs = check.open_field()
    check.reset("result_types")
    result = check.plan("result_types", obs)
    check.result_types(result)
    passed.append("result_types")
    steps = check.trajectory(result, obs)
    passed.append("trajectory")
    check.open_field_rule(result, obs)
    passed.append("open_field")

    if getattr(planner, "avoids_obstacles", True):
        check.boxed_in_rule()
        passed.append("boxed_in")
    else:
        skipped["boxed_in"] = "the planner declares avoids_obstacles = False"

    check.nan_input()
    passed.append("nan_input")
    first = check.determinism()
    passed.append("determinism")
    check.reset_rule(first)
    passed.append("reset")
    check.standstill_rule()
    passed.append("standstill")
    check.reset("reset")
    return ConformanceReport(planner=check.name, passed=tuple(passed), skipped=skipped,
                             horizon_steps=steps)
