"""A bridge to IR-SIM (the Python robot simulator, pip ``ir-sim``): export a scenario as an
IR-SIM world file, and run any planner inside IR-SIM.

Install with ``pip install 'edwa-opt[irsim]'``. IR-SIM is imported only when a function here
is called.

What the bridge does
--------------------
:func:`scenario_to_world` writes a YAML world: the map box, a differential-drive circular
robot with the scenario's start, start velocity and goal (``goal_threshold`` = the goal
tolerance), and one circle per obstacle at t = 0 (static ones ``static: true``; moving ones
with omnidirectional kinematics, placed by the bridge).

:func:`run_in_irsim` drives a planner in that world. At every step the observation is built
from IR-SIM's robot state and velocity and its obstacles' positions, radii and velocities
(:meth:`edwa_opt.Observation.from_arrays`); the planner's command is saturated to
V_c ∩ V_d exactly as :func:`edwa_opt.simulate` does and sent through ``env.step``. Moving
obstacles follow the scenario's motion: before each step the bridge sets each one to its
scenario position at t_(k+1) (IR-SIM's omnidirectional obstacles without a goal do not keep
moving under a velocity command), and the planner is told the mean velocity over the step.
IR-SIM judges the episode: ``robot.collision`` ends it as ``"collision"``,
``robot.arrive`` as ``"goal"``.

The plant: "the same plant" and what differs
--------------------------------------------
IR-SIM moves a differential-drive robot by one forward-Euler step per period,
``x += v·cos θ·dt, y += v·sin θ·dt, θ += ω·dt``, i.e.
``formulations.dynamics.unicycle_step(..., integrator="euler")``; :func:`edwa_opt.simulate`
integrates the arc exactly (``integrator="exact"``). The velocity limits and the saturation are
the same (the bridge saturates, IR-SIM's own limits are set wide enough never to act), the
control period is the same, and the start, goal tolerance and obstacles are the same at the
sample instants. The differences are the integrator (the position error is O(v·ω·dt²) per
step) and the collision check: IR-SIM tests shapes at the sample instants, the built-in
simulator sweeps each step continuously. A point robot (radius 0) is a 1 mm disc in IR-SIM,
which needs an area. With these differences the outcomes agree when the runs have margin
(the test runs the paper's scenes); trajectories agree to the Euler-vs-exact error.
"""

from __future__ import annotations

import math
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

from formulations.dynamics import unicycle_step
from formulations.geometry import surface_distance
from formulations.window import clip_to_window

from ..errors import ConfigurationError, OptionalDependencyError
from ..protocol import Observation, PlanResult
from ..robot import PAPER_ROBOT, RobotLimits
from ..scenario import Scenario
from ..simulator import EpisodeLog
from ..validation import require_int

__all__ = ["PLANTS", "POINT_ROBOT_RADIUS", "scenario_to_world", "world_dict", "run_in_irsim",
           "import_irsim"]

#: Radius of a point robot in IR-SIM, m (IR-SIM's shapes need an area).
POINT_ROBOT_RADIUS = 1e-3
# IR-SIM's own limits, wide enough never to act: the bridge saturates as simulate does.
_WIDE = 1e6
_HINT = "the IR-SIM bridge needs ir-sim: pip install 'edwa-opt[irsim]' (or pip install ir-sim)"


def import_irsim():
    """``import irsim``, or :class:`OptionalDependencyError` with the install line."""
    import contextlib
    import io

    # Importing irsim tries matplotlib's interactive backends in turn and prints each failure
    # to stdout; that noise would land in a caller's output (a CLI table, a CSV on stdout).
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            import irsim
        except ImportError:
            raise OptionalDependencyError(_HINT) from None
    return irsim


def _name(kind: str, i: int) -> str:
    return f"{kind}_{i}"


def world_dict(scenario: Scenario, robot: RobotLimits | None = None) -> dict:
    """The IR-SIM world of ``scenario`` as a dict (what :func:`scenario_to_world` writes)."""
    robot = robot or PAPER_ROBOT
    xmin, xmax, ymin, ymax = (float(b) for b in scenario.bounds)
    x, y, th = (float(c) for c in scenario.start)
    gx, gy = (float(c) for c in scenario.goal)
    obstacles = scenario.obstacles
    world = {
        "world": {"width": xmax - xmin, "height": ymax - ymin, "offset": [xmin, ymin],
                  "step_time": float(scenario.dt), "sample_time": float(scenario.dt),
                  "collision_mode": "stop", "control_mode": "auto"},
        "robot": [{
            "name": "robot", "kinematics": {"name": "diff"},
            "shape": {"name": "circle", "radius": max(float(robot.radius), POINT_ROBOT_RADIUS)},
            "state": [x, y, th], "velocity": [float(v) for v in scenario.start_velocity],
            "goal": [gx, gy, 0.0], "goal_threshold": float(scenario.goal_tolerance),
            "vel_min": [-_WIDE, -_WIDE], "vel_max": [_WIDE, _WIDE], "acce": [_WIDE, _WIDE],
        }],
        "obstacle": [],
    }
    if len(obstacles):
        centers = obstacles.positions([0.0])[0]
        for i, (c, r, moving) in enumerate(zip(centers, obstacles.radii, obstacles.moving_mask)):
            entry = {"name": _name("obstacle", i), "shape": {"name": "circle",
                                                             "radius": float(r)},
                     "state": [float(c[0]), float(c[1]), 0.0]}
            if moving:
                entry.update({"kinematics": {"name": "omni"}, "vel_min": [-_WIDE, -_WIDE],
                              "vel_max": [_WIDE, _WIDE], "acce": [_WIDE, _WIDE]})
            else:
                entry["static"] = True
            world["obstacle"].append(entry)
    return world


def scenario_to_world(scenario: Scenario, path, robot: RobotLimits | None = None) -> Path:
    """Write ``scenario`` as an IR-SIM world YAML file (see the module docstring).

    Moving obstacles are written at their t = 0 position with omnidirectional kinematics;
    :func:`run_in_irsim` drives them along the scenario's motion (a standalone IR-SIM run
    of the file leaves them standing).

    Returns
    -------
    pathlib.Path
    """
    import_irsim()  # PyYAML comes with it
    import yaml

    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigurationError(f"an IR-SIM world file ends in .yaml, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(world_dict(scenario, robot), sort_keys=False))
    return path


def _column(values) -> np.ndarray:
    return np.asarray(values, dtype=float).reshape(-1)


PLANTS = ("irsim", "exact")


def run_in_irsim(planner, scenario: Scenario, robot: RobotLimits | None = None, *,
                 max_steps: int | None = None, plant: str = "irsim", world_file=None,
                 record_predictions: bool = False) -> EpisodeLog:
    """Run ``planner`` on ``scenario`` inside IR-SIM, with IR-SIM judging arrival and
    collision; the result is an :class:`~edwa_opt.simulator.EpisodeLog` like
    :func:`edwa_opt.simulate`'s, so every metric and figure applies.

    Parameters
    ----------
    planner : Planner
        Any registered or user planner (``reset`` and ``plan``).
    scenario : Scenario
    robot : RobotLimits, optional
        The planner's own (``planner.robot``) or the paper's.
    max_steps : int, optional
        Overrides ``scenario.max_steps``.
    plant : {"irsim", "exact"}
        ``"irsim"``: IR-SIM moves the robot (its forward-Euler differential-drive step) and
        the moving obstacles (sent their mean velocity over the step). ``"exact"``: IR-SIM's
        external step mode; the bridge moves the robot along the exact arc
        (:func:`formulations.dynamics.unicycle_step`, the built-in simulator's plant) and the
        obstacles to their scenario positions, and IR-SIM still judges arrival and collision.
    world_file : path, optional
        Where to write the world YAML (a temporary file by default).
    record_predictions : bool

    Returns
    -------
    EpisodeLog
        ``clearance`` is the gap at the end of each step (IR-SIM checks at the sample
        instants), ``message`` says which IR-SIM flag ended the episode.

    Raises
    ------
    OptionalDependencyError
        Without ir-sim.
    """
    irsim = import_irsim()
    if plant not in PLANTS:
        raise ConfigurationError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    robot = robot or getattr(planner, "robot", None) or PAPER_ROBOT
    dt = float(scenario.dt)
    if not math.isclose(getattr(planner, "dt", dt), dt, rel_tol=1e-12, abs_tol=1e-15):
        raise ConfigurationError(f"planner dt={planner.dt} differs from scenario "
                                 f"{scenario.name!r} dt={dt}; they must match")
    cap = require_int("max_steps", scenario.max_steps if max_steps is None else max_steps,
                      lo=1)
    with tempfile.TemporaryDirectory(prefix="edwa_irsim_") as tmp:
        path = Path(world_file) if world_file is not None else Path(tmp) / "world.yaml"
        scenario_to_world(scenario, path, robot)
        env = irsim.make(str(path), headless=True, log_level="WARNING",
                         step_mode="external" if plant == "exact" else "internal")
        try:
            return _drive(env, planner, scenario, robot, dt, cap, record_predictions,
                          exact=plant == "exact")
        finally:
            env.end(ending_time=0.0)


def _drive(env, planner, scenario, robot, dt, cap, record_predictions, *,
           exact: bool) -> EpisodeLog:
    bot = env.robot_list[0]
    obstacles = list(env.obstacle_list)
    moving = scenario.obstacles.moving_mask if len(scenario.obstacles) else np.zeros(0, bool)
    radii = np.array([float(o.radius) for o in obstacles])
    name = getattr(planner, "name", type(planner).__name__)
    velocity = np.asarray(scenario.start_velocity, dtype=float)   # IR-SIM's is zero at t = 0
    # Obstacle velocities at t = 0 as the scenario states them; later, the mean over a step.
    obstacle_velocity = (scenario.obstacles.velocities([0.0])[0] if len(obstacles)
                         else np.zeros((0, 2)))

    def read(t):
        pose = _column(bot.state)[:3]
        state = np.concatenate((pose, velocity))
        centers = (np.array([_column(o.state)[:2] for o in obstacles]) if obstacles
                   else np.zeros((0, 2)))
        obs = Observation.from_arrays(state=state, goal=scenario.goal,
                                      start=scenario.start[:2], centers=centers, radii=radii,
                                      velocities=obstacle_velocity, time=t)
        return obs, centers

    states, commands, requested, violations = [], [], [], []
    statuses, compute, objectives, clearance, predictions, positions = [], [], [], [], [], []
    outcome, message = "timeout", f"step cap of {cap} steps reached"
    obs, centers = read(0.0)
    states.append(obs.state.copy())
    positions.append(centers)
    try:
        planner.reset(obs)
    except Exception:
        outcome, message, cap = "planner_error", traceback.format_exc(limit=8), 0
    if cap and np.hypot(*(obs.state[:2] - scenario.goal)) <= scenario.goal_tolerance:
        outcome, message, cap = "goal", "started within the goal tolerance", 0
    for k in range(cap):
        t = k * dt
        if k:
            obs, _ = read(t)
        t0 = time.perf_counter()
        try:
            result = planner.plan(obs)
            if not isinstance(result, PlanResult):
                raise TypeError(f"plan() returned {type(result).__name__}, not PlanResult")
        except Exception:
            outcome, message = "planner_error", traceback.format_exc(limit=8)
            break
        elapsed = time.perf_counter() - t0
        req = np.asarray(result.command, dtype=float)
        if not np.all(np.isfinite(req)):
            outcome, message = "planner_error", f"planner returned a non-finite command {req}"
            break
        cmd = clip_to_window(req, velocity[0], velocity[1], robot, dt)
        if np.any(moving):
            # Moving obstacles are placed where the scenario has them at t_(k+1), before the
            # step, so that IR-SIM checks the robot's new pose against them; the planner is
            # told the mean velocity over the step (a bounce inside the step included).
            p0, p1 = scenario.obstacles.positions([t, t + dt])
            obstacle_velocity = np.where(moving[:, None], (p1 - p0) / dt, 0.0)
            for i in np.flatnonzero(moving):
                obstacles[i].set_state(np.array([[p1[i, 0]], [p1[i, 1]], [0.0]]))
                obstacles[i].set_velocity(np.zeros((2, 1)))
        if exact:  # the built-in simulator's plant; IR-SIM only judges
            pose = unicycle_step(_column(bot.state)[:3], cmd, dt)
            bot.set_state(pose.reshape(3, 1))
            bot.set_velocity(cmd.reshape(2, 1))
            env.step()
        else:      # IR-SIM's own differential-drive step
            env.step({bot.name: cmd.reshape(2, 1)})
        velocity = cmd
        obs_next, centers = read(t + dt)
        requested.append(req)
        commands.append(cmd)
        violations.append(bool(np.any(np.abs(cmd - req) > 1e-9)))
        statuses.append(result.status.value)
        compute.append(result.compute_time if result.compute_time > 0 else elapsed)
        objectives.append(result.objective)
        if record_predictions:
            predictions.append(np.array(result.trajectory))
        states.append(obs_next.state.copy())
        positions.append(centers)
        gap = (float(surface_distance(obs_next.state[:2], centers, radii, robot.radius).min())
               if len(radii) else math.inf)
        clearance.append(gap)
        if bot.collision:
            outcome, message = "collision", f"IR-SIM reported a collision after step {k}"
            break
        if bot.arrive:
            outcome, message = "goal", f"IR-SIM reported arrival after {k + 1} steps"
            break
    n = len(commands)
    return EpisodeLog(
        scenario=scenario.name, planner=name, times=dt * np.arange(n + 1),
        states=np.array(states), commands=np.array(commands).reshape(n, 2),
        requested=np.array(requested).reshape(n, 2),
        violations=np.array(violations, dtype=bool), statuses=tuple(statuses),
        compute_times=np.array(compute), objectives=np.array(objectives, dtype=float),
        clearance=np.array(clearance, dtype=float),
        obstacle_positions=np.array(positions).reshape(n + 1, len(radii), 2),
        obstacle_radii=radii, outcome=outcome, terminated=outcome != "timeout",
        truncated=outcome == "timeout", message=message, dt=dt,
        goal=np.array(scenario.goal, dtype=float), start=np.array(scenario.start[:2]),
        goal_tolerance=scenario.goal_tolerance, robot_radius=robot.radius,
        predictions=tuple(predictions))
