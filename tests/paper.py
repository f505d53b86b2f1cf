"""The ``printed-values`` preset's values for tests that call formulations directly.

The formulations dataclasses carry no preset values; tests take them from one preset
(:data:`edwa_opt.presets.PRINTED_VALUES`, the values these tests were written for, the
``paper`` preset's before it became the classic program) instead of retyping numbers,
changing only what they test.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from edwa_opt.presets import PRINTED_VALUES as PAPER
from formulations.costs import ObjectiveWeights
from formulations.nmpc_spec import NmpcSpec
from formulations.search import SearchSettings

ROBOT = PAPER.robot
_SPEC_ROBOT = ("v_min", "v_max", "omega_max", "linear_accel", "angular_accel", "robot_radius")


def weights(**changes) -> ObjectiveWeights:
    """The paper preset's objective (DWA's heading term, no progress) with ``changes``."""
    return dataclasses.replace(PAPER.objective, **changes)


def settings(**changes) -> SearchSettings:
    """The paper preset's window-search settings with ``changes``."""
    return dataclasses.replace(PAPER.search_settings(), **changes)


def nmpc_weights(**changes) -> ObjectiveWeights:
    """The ``nmpc`` planner's objective (Dh, progress 1) with ``changes``."""
    return dataclasses.replace(PAPER.nmpc_objective(), heading_term="dh", **changes)


def nmpc_spec(weights: ObjectiveWeights | None = None, **changes) -> NmpcSpec:
    """The ``nmpc`` planner's spec for the paper robot, with robot fields (``v_max``,
    ``robot_radius``, ...) and program settings (``horizon_steps``, ``max_obstacles``, ...)
    changed."""
    robot = {k: changes.pop(k) for k in list(changes) if k in _SPEC_ROBOT}
    radius = robot.pop("robot_radius", None)
    limits = dataclasses.replace(ROBOT, **robot)
    return NmpcSpec.from_parts(limits, weights or nmpc_weights(),
                               dataclasses.replace(PAPER.nmpc_settings(), **changes),
                               robot_radius=radius)


# -- the NMPC program tests' scene: four discs between the start and the goal -----------------
NMPC_GOAL, NMPC_START = np.array([10.0, 10.0]), np.array([0.0, 0.0])
NMPC_OBSTACLES = np.array([[2.0, 1.2], [3.5, 3.0], [1.0, 3.0], [5.0, 5.5]])
NMPC_RADII = np.full(4, 0.5)


def nmpc_parameters(program, state, centers=NMPC_OBSTACLES, radii=NMPC_RADII, velocities=None):
    """The program's parameter vector for ``state`` in that scene, the obstacles in its slots."""
    from formulations.nmpc_inputs import obstacle_slots

    velocities = np.zeros_like(centers) if velocities is None else velocities
    c, v, r, _ = obstacle_slots(state[:2], centers, velocities, radii,
                                program.spec.max_obstacles)
    return program.parameters(state, NMPC_GOAL, NMPC_START, c, v, r)
