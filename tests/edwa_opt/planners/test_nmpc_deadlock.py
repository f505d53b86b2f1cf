"""The NMPC's braking deadlock (issue 12 item 3): a robot that starts a step inside the
collision margin next to an obstacle must take a plan that restores the margin rather than
brake for ever (braking keeps the gap it has)."""

from __future__ import annotations

import numpy as np

from edwa_opt import make_planner, simulate
from edwa_opt.fixtures import _static
from edwa_opt.protocol import Observation, PlanStatus
from edwa_opt.scenario import Scenario

OBSTACLE = _static([(1.0, 0.3)], radius=0.5)
# 5 mm from the disc (margin 1 cm), heading 1.2 rad: every forward arc first skims it
START = (1.0 - 0.505, 0.3, 1.2)


def test_a_robot_inside_the_margin_moves_out_instead_of_braking():
    sc = Scenario(name="graze", bounds=(-2, 8, -4, 4), start=START, goal=(6, 0.3),
                  obstacles=OBSTACLE, max_steps=300)
    log = simulate(make_planner("nmpc"), sc)
    assert log.success, log.message
    assert "infeasible" not in log.statuses
    assert log.clearance.min() > 0


def test_restoring_plan_is_preferred_on_the_first_step():
    p = make_planner("nmpc", preset="printed-values")   # the nearest-first slots of _slots
    obs = Observation(state=list(START) + [0.0, 0.0], goal=[6, 0.3], start=START[:2],
                      obstacle_centers=[[1.0, 0.3]], obstacle_radii=[0.5])
    r = p.plan(obs)
    assert r.status is PlanStatus.OK
    gaps = p.program.stage_clearance(r.trajectory, p.program.parameters(
        obs.state, obs.goal, obs.start, *_slots(p, obs)))
    assert gaps[-1] >= p.spec.collision_margin - 1e-4
    assert gaps[1:].min() >= gaps[0] - 1e-4


def _slots(p, obs):
    from formulations.nmpc import obstacle_slots
    centers, velocities, radii, _ = obstacle_slots(
        obs.pose, obs.obstacle_centers, obs.obstacle_velocities, obs.obstacle_radii,
        p.spec.max_obstacles, p.spec.robot_radius)
    return centers, velocities, radii


def test_stage_clearance_matches_the_node_clearance():
    p = make_planner("nmpc", preset="printed-values")   # the nearest-first slots of _slots
    obs = Observation(state=[0, 0, 0, 0.5, 0], goal=[6, 0], start=[0, 0],
                      obstacle_centers=[[2.0, 0.6], [4.0, -1.0]], obstacle_radii=[0.5, 0.4])
    r = p.plan(obs)
    prm = p.program.parameters(obs.state, obs.goal, obs.start, *_slots(p, obs))
    gaps = p.program.stage_clearance(r.trajectory, prm)
    d = np.linalg.norm(r.trajectory[:, None, :2] - np.array([[2.0, 0.6], [4.0, -1.0]]),
                       axis=-1) - np.array([0.5, 0.4])
    np.testing.assert_allclose(gaps, d.min(axis=1), atol=1e-12)
    assert p.program.node_clearance(r.trajectory, prm) == gaps[1:].min()
