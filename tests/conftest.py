"""Shared test configuration and fixture factories.

Figures are drawn without a display (``MPLBACKEND=Agg`` before anything imports matplotlib),
hypothesis runs without per-example deadlines (the machine is shared and timings are noisy),
and the factories below return ready objects so that each test states only what it varies.
"""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
# The NMPC compiles each program variant on first use (15-20 s each): the suite builds dozens
# of variants, so it runs them uncompiled; the jit tests ask for jit=True explicitly.
os.environ.setdefault("EDWA_OPT_JIT", "0")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

from edwa_opt.protocol import PlanResult, PlanStatus  # noqa: E402
from edwa_opt.robot import RobotLimits  # noqa: E402
from edwa_opt.scenario import Scenario  # noqa: E402

settings.register_profile("edwa", deadline=None)
# CI replays the same examples every run (a red CI must be reproducible, not a new draw).
settings.register_profile("ci", deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "edwa")


class ScriptedPlanner:
    """A planner that replays a fixed list of commands (the last one repeats), optionally
    raising at a given step, and records every observation it was given."""

    def __init__(self, commands, *, name="scripted", dt=None, raise_at=None,
                 status=PlanStatus.OK, error=RuntimeError("scripted failure")):
        self.commands = np.atleast_2d(np.asarray(commands, dtype=float))
        self.name, self.raise_at, self.status, self.error = name, raise_at, status, error
        if dt is not None:
            self.dt = dt
        self.observations = []
        self.resets = 0

    def reset(self, observation=None):
        self.resets += 1
        self.observations = []

    def plan(self, observation):
        k = len(self.observations)
        self.observations.append(observation)
        if self.raise_at is not None and k >= self.raise_at:
            raise self.error
        cmd = self.commands[min(k, len(self.commands) - 1)]
        return PlanResult(command=cmd, status=self.status, trajectory=observation.pose[None],
                          objective=float(k), compute_time=1e-3 * (k + 1))


@pytest.fixture
def scripted_planner():
    """Factory: ``scripted_planner(commands, raise_at=None, dt=None, status=...)``."""
    return ScriptedPlanner


@pytest.fixture
def make_scenario():
    """Factory of scenarios: an empty 10 m × 10 m map from (0, 0) heading 0 to (10, 10);
    any field can be overridden by keyword."""

    def factory(**changes) -> Scenario:
        fields = dict(name="test", bounds=(0.0, 10.0, 0.0, 10.0), start=(0.0, 0.0, 0.0),
                      goal=(10.0, 10.0), obstacles=(), goal_tolerance=0.5, dt=0.1,
                      max_steps=500)
        fields.update(changes)
        return Scenario(**fields)

    return factory


@pytest.fixture
def robot() -> RobotLimits:
    """The paper's robot limits."""
    return RobotLimits.paper()


@pytest.fixture
def rng():
    """A seeded generator (every random test input flows from it)."""
    return np.random.default_rng(20230101)


@pytest.fixture
def make_log():
    """Factory of episode logs from applied commands, without running the simulator:
    ``make_log(commands, dt=0.1, initial=(0, 0), statuses=None, **fields)``. Poses are
    integrated exactly from the origin; other fields take neutral values unless given."""
    from formulations.dynamics import unicycle_step
    from edwa_opt.simulator import EpisodeLog

    def factory(commands, *, dt=0.1, initial=(0.0, 0.0), statuses=None, **fields) -> EpisodeLog:
        commands = np.asarray(commands, dtype=float).reshape(-1, 2)
        n = commands.shape[0]
        poses = [np.zeros(3)]
        for c in commands:
            poses.append(unicycle_step(poses[-1], c, dt))
        velocities = np.vstack((np.asarray(initial, dtype=float)[None], commands))
        base = dict(
            scenario="test", planner="scripted", times=dt * np.arange(n + 1),
            states=np.hstack((np.array(poses), velocities)), commands=commands,
            requested=commands.copy(), violations=np.zeros(n, dtype=bool),
            statuses=tuple(statuses) if statuses is not None else ("ok",) * n,
            compute_times=np.full(n, 1e-3), objectives=np.zeros(n),
            clearance=np.full(n, np.inf), obstacle_positions=np.zeros((n + 1, 0, 2)),
            obstacle_radii=np.zeros(0), outcome="timeout", terminated=False, truncated=True,
            message="", dt=dt, goal=np.array([10.0, 10.0]), start=np.zeros(2),
            goal_tolerance=0.5, robot_radius=0.0)
        base.update(fields)
        return EpisodeLog(**base)

    return factory
