"""Navigation experiments: maps with a global path to follow, for :func:`~edwa_opt.navigation.navigate`.

:func:`corridor_sudden_obstacle` rebuilds the paper's Section 5 robot experiment (Figures 8-11)
from its text: a small differential-drive robot with a LiDAR follows an A*-like global path
along a corridor; a ball rolls out of a side room across its way, towards it, at a set time;
the robot slows, stops, backs off, goes past and re-plans. The paper gives no map, so the
layout is this module's, documented below. :data:`NAVIGATION_FIXTURES` lists the experiments
by name for the command line and for tests.
"""

from __future__ import annotations

import math
from typing import Callable

from ..robot import RobotLimits
from ..scenario import Scenario
from ..sudden_obstacle import SuddenObstacle
from ..validation import unknown_name
from .experiment import NavigationExperiment
from .occupancy import OccupancyGrid
from .path_following import NavigationConfig
from .sensor import RangeSensor

__all__ = ["SECTION5_ROBOT", "corridor_sudden_obstacle", "NAVIGATION_FIXTURES",
           "get_navigation_fixture"]

# A small indoor differential-drive robot like the paper's ROS platform: slower than the
# simulated robot of Section 4, with a 0.2 m disc. v_min = 0 as in Section 4, so a "retreat"
# can only be a turn away (navigation metric progress_loss); pass ``reverse_speed`` > 0 to
# corridor_sudden_obstacle for a robot that may reverse (metrics.back_off measures it).
SECTION5_ROBOT = RobotLimits(v_min=0.0, v_max=0.6, omega_max=1.5, linear_accel=2.0,
                             angular_accel=4.0, radius=0.2)

CORRIDOR_BOUNDS = (0.0, 16.0, 0.0, 6.5)
CORRIDOR_RESOLUTION = 0.05


def corridor_map(resolution: float = CORRIDOR_RESOLUTION) -> OccupancyGrid:
    """The corridor of :func:`corridor_sudden_obstacle` as an occupancy grid.

    A 16 m × 6.5 m map framed by 0.1 m walls: a corridor 2.5 m wide (y from 1.5 to 4.0 m)
    along x, solid below it; above it a 0.2 m wall with a 1 m doorway (x from 6.5 to 7.5 m)
    into a side room (x from 6 to 9.5 m, y from 4.2 m up), solid elsewhere; a 0.6 m × 1.2 m
    box against the lower wall at x = 10-10.6 m that the path has to go round.
    """
    boxes = [
        (0.0, 16.0, 0.0, 1.5),              # below the corridor
        (0.0, 6.5, 4.0, 4.2), (7.5, 16.0, 4.0, 4.2),     # upper wall, doorway 6.5-7.5 m
        (0.0, 6.0, 4.2, 6.5), (9.5, 16.0, 4.2, 6.5),     # solid either side of the room
        (10.0, 10.6, 1.5, 2.7),             # a box in the corridor
    ]
    return OccupancyGrid.from_rectangles(CORRIDOR_BOUNDS, resolution, boxes, border=0.1)


def corridor_sudden_obstacle(appear_time: float = 3.0, ball_speed: float = 0.5,
                             reverse_speed: float = 0.0) -> NavigationExperiment:
    """The paper's Section 5 experiment: a ball appears across the robot's way in a corridor.

    The robot (:data:`SECTION5_ROBOT`, 0.2 m radius, v ∈ [-reverse_speed, 0.6] m/s) starts at
    (0.8, 2.75) facing +x and must reach (13.0, 2.75) at the far end of the corridor
    (:func:`corridor_map`); the global path runs along the corridor and bends over the box.
    A ball of radius 0.12 m (a basketball) waits in the side room at (7.6, 5.3), hidden from
    the robot by the wall beside the doorway; at ``appear_time`` seconds it rolls at
    ``ball_speed`` m/s through the doorway and obliquely across the corridor, towards the
    robot (direction (-1.5, -3.5)), crossing the robot's path 5.6 s later (with the defaults)
    near x = 6.5 m, when the robot is 1-2 m away, and stops at (6.1, 1.8) by the lower wall.
    The robot sees the world through a 360° LiDAR (4 m range, 180 beams); the local planner
    gets its returns only. The goal counts as reached within 0.5 m (Section 4's tolerance).

    The global path is the shortest one (the paper's A*, ``NavigationConfig(clearance_weight=0)``),
    not the library's clearance-aware default.
    """
    scenario = Scenario(
        name="corridor_sudden_obstacle", bounds=CORRIDOR_BOUNDS, start=(0.8, 2.75, 0.0),
        goal=(13.0, 2.75),
        obstacles=[SuddenObstacle(start=(7.6, 5.3), end=(6.1, 1.8), speed=ball_speed,
                                  appear_time=appear_time, radius=0.12)],
        goal_tolerance=0.5, dt=0.1, max_steps=1200,
        description="Section 5: corridor, ball rolling out of a side room towards the robot")
    return NavigationExperiment(
        name="corridor_sudden_obstacle", grid=corridor_map(), scenario=scenario,
        robot=SECTION5_ROBOT.replace(v_min=-float(reverse_speed)),
        sensor=RangeSensor(max_range=4.0, field_of_view=2 * math.pi, n_beams=180,
                           point_radius=0.05),
        # the paper's A*-like global path: the shortest one (the library's default path keeps
        # away from obstacles; clearance_weight=0 keeps this experiment, and the README's
        # Section 5 measurements, on the path it was built and measured with)
        navigation=NavigationConfig(clearance_weight=0.0),
        # A scan gives up to 180 point returns, far more than the paper scenes' 20 discs: with
        # the NMPC's default 10 obstacle slots its nearest-first culling dropped wall points
        # that mattered and the robot stalled (1057 of 1200 steps infeasible); 20 reach the goal.
        planner_defaults={"max_obstacles": 20},
        description=" ".join(corridor_sudden_obstacle.__doc__.split("\n\n")[1].split()))


NAVIGATION_FIXTURES: dict[str, Callable[[], NavigationExperiment]] = {
    "corridor_sudden_obstacle": corridor_sudden_obstacle,
}


def get_navigation_fixture(name: str) -> NavigationExperiment:
    """A fresh navigation experiment by name (unknown names raise with the nearest match)."""
    try:
        factory = NAVIGATION_FIXTURES[name]
    except KeyError:
        raise unknown_name("navigation fixture", name, NAVIGATION_FIXTURES) from None
    return factory()
