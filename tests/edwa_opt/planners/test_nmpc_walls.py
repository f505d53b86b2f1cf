"""The NMPC with walls and per-stage obstacle slots in closed loop (issue 12 items 3 and 6):
a walled corridor driven without wall contact, wall-less scenes unchanged by wall slots, and
per-stage slots along the warm-start path in a field with more obstacles than slots."""

from __future__ import annotations

import numpy as np
import pytest

from edwa_opt import get_fixture, make_planner, simulate
from edwa_opt.fixtures import _static
from edwa_opt.robot import RobotLimits
from edwa_opt.scenario import Scenario
from edwa_opt.simulator import observe

ROBOT = RobotLimits(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0,
                    radius=0.2)
# A corridor 1.6 m wide; a disc above the centre line leaves only the lower gap, 0.55 m wide
# between the disc and the lower wall, so the robot passes close to that wall.
CORRIDOR = ((( -1.0, -0.8), (9.0, -0.8)), ((-1.0, 0.8), (9.0, 0.8)))


def _corridor(**changes):
    return Scenario(name="corridor", bounds=(-1, 9, -1, 1), start=(0.0, 0.0, 0.0),
                    goal=(7.0, 0.0), obstacles=_static([(3.5, 0.25)], radius=0.3),
                    walls=CORRIDOR, max_steps=400, **changes)


@pytest.mark.parametrize("preset, options", [
    ("printed-values", dict(max_walls=2, slot_assignment="per_stage")),
    # the library default: walls, per-stage slots and the grid check are on; without the
    # check its (inactive) goal-approach rows let the warm start park before the disc
    ("robust", dict(recovery=False)),
])
def test_nmpc_drives_a_walled_corridor_without_wall_contact(preset, options):
    planner = make_planner("nmpc", robot=ROBOT, preset=preset, **options)
    log = simulate(planner, _corridor(), ROBOT)
    assert log.success, log.message
    # the simulator's clearance is the exact swept gap to the discs and the walls
    assert log.clearance.min() > 0
    ys = log.states[:, 1]
    assert ys.min() > -0.8 + ROBOT.radius and ys.max() < 0.8 - ROBOT.radius
    assert ys[np.argmin(np.abs(log.states[:, 0] - 3.5))] < 0.0   # below the disc


def test_wall_slots_change_nothing_without_walls():
    scene = get_fixture("classic")
    a = simulate(make_planner("nmpc", preset="printed-values"), scene, max_steps=40)
    b = simulate(make_planner("nmpc", preset="printed-values", max_walls=4), scene, max_steps=40)
    np.testing.assert_array_equal(a.states, b.states)


def test_per_stage_slots_see_obstacles_along_the_path_in_a_dense_row():
    """Thirty small discs in two rows along the way, three slots: nearest-first slots hold the
    three discs around the robot, per-stage slots the ones along the warm-start path, so the
    per-stage planner reaches the goal without contact and sees more distinct obstacles."""
    xs = np.arange(1.0, 8.5, 0.5)
    centres = [(x, y) for x in xs for y in (-0.6, 0.6)]
    scene = Scenario(name="row", bounds=(-1, 10, -3, 3), start=(0.0, 0.0, 0.0),
                     goal=(9.0, 0.0), obstacles=_static(centres, radius=0.1), max_steps=400)
    planner = make_planner("nmpc", robot=ROBOT, preset="printed-values", max_obstacles=3,
                           slot_assignment="per_stage")
    log = simulate(planner, scene, ROBOT)
    assert log.success, log.message
    assert log.clearance.min() > 0
    obs = observe(scene, np.zeros(5), 0.0)
    staged = make_planner("nmpc", robot=ROBOT, preset="printed-values", max_obstacles=3,
                          slot_assignment="per_stage")
    nearest = make_planner("nmpc", robot=ROBOT, preset="printed-values", max_obstacles=3)
    a, b = staged.plan(obs).info, nearest.plan(obs).info
    assert a["relevant_obstacles"] == b["relevant_obstacles"] > 3
    assert a["dropped_obstacles"] < b["dropped_obstacles"]
