"""Use a planner from your own control loop, without edwa_opt.simulate.

The robot here is a plain forward-Euler unicycle written in this file (it stands for a real
robot or another simulator); the planner only sees what the loop hands it through
``Observation.from_arrays``, which accepts column vectors, lists and numpy scalars, and the
episode's metrics come from plain arrays.

Run: ``python examples/custom_loop.py [PLANNER]`` (default ``edwa-error``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from edwa_opt import Observation, RobotLimits, episode_metrics, load_scenario, make_planner
from formulations.geometry import surface_distance

SCENE = Path(__file__).parent / "scenarios" / "every_obstacle_kind.toml"


def main(planner_name: str = "edwa-error", max_steps: int = 600) -> dict:
    scene = load_scenario(SCENE)
    planner = make_planner(planner_name, robot=RobotLimits.paper())
    dt = scene.dt
    # The robot's own state, as a column vector (the layout many simulators use).
    pose = np.array(scene.start, dtype=float).reshape(3, 1)
    velocity = np.array(scene.start_velocity, dtype=float).reshape(2, 1)
    states, commands, gaps = [np.vstack((pose, velocity)).ravel()], [], []
    for k in range(max_steps):
        t = np.float64(k * dt)                                   # a numpy scalar time
        centers, obstacle_velocities = scene.obstacles.state([t])   # what a tracker reports
        obs = Observation.from_arrays(state=np.vstack((pose, velocity)), goal=scene.goal,
                                      start=scene.start, centers=centers[0].T,   # (2, n)
                                      radii=scene.obstacles.radii,
                                      velocities=obstacle_velocities[0], time=t)
        if k == 0:
            planner.reset(obs)
        command = planner.plan(obs).command
        # The plant: forward Euler, commands held for dt (the robot, not the planner, owns it).
        v, w = float(command[0]), float(command[1])
        th = pose[2, 0]
        pose = pose + dt * np.array([[v * np.cos(th)], [v * np.sin(th)], [w]])
        velocity = np.array([[v], [w]])
        commands.append([v, w])
        states.append(np.vstack((pose, velocity)).ravel())
        # Contact at the sample instants (the built-in simulator sweeps each step instead).
        after = scene.obstacles.positions([t + dt])[0]
        gaps.append(float(surface_distance(pose[:2, 0], after, scene.obstacles.radii).min()))
        if gaps[-1] < 0:
            break
        if np.hypot(*(pose[:2, 0] - scene.goal)) <= scene.goal_tolerance:
            break
    row = episode_metrics(states=np.array(states), commands=np.array(commands), dt=dt,
                          goal=scene.goal, goal_tolerance=scene.goal_tolerance,
                          clearance=gaps, scenario=scene.name, planner=planner_name)
    print(f"{planner_name} on {scene.name}: {row['outcome']} after {row['steps']} steps, "
          f"σ(ω) = {row['omega_std']:.4f} rad/s, path {row['path_length']:.2f} m")
    return row


if __name__ == "__main__":
    main(*sys.argv[1:2])
