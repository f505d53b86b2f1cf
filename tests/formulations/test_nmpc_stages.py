"""The NMPC program with per-stage obstacle slots and wall rows (formulations.nmpc,
``slot_assignment="per_stage"``, ``max_walls``): the same optimum as the common slots when
every relevant obstacle fits, the margin to a wall held exactly, and the parameter layout
read by the builder."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from formulations.nmpc import build_program, make_solver
from tests import paper

GOAL, START = paper.NMPC_GOAL, paper.NMPC_START


def _solve(program, p, solver="ipopt"):
    sol = make_solver(program, solver).solve(
        p, program.guess_from_commands(program.best_constant_command(p), p), cold=True)
    assert sol.converged, sol.message
    return sol


def test_per_stage_slots_give_the_common_slots_optimum_when_every_obstacle_fits():
    """Four relevant obstacles, six slots: each stage's slots hold all four (at t_k), so the
    per-stage program is the common-slot program written differently."""
    common = build_program(paper.nmpc_spec(max_obstacles=6, prediction="constant_velocity"))
    staged = build_program(paper.nmpc_spec(max_obstacles=6, prediction="constant_velocity",
                                           slot_assignment="per_stage"))
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    velocities = np.array([[0.0, 0.2], [-0.1, 0.0], [0.1, 0.1], [0.0, 0.0]])
    args = (state, GOAL, START, paper.NMPC_OBSTACLES, velocities, paper.NMPC_RADII)
    p_common, info_common = common.scene_parameters(*args)
    p_staged, info_staged = staged.scene_parameters(*args)
    assert info_staged["dropped_obstacles"] == info_common["dropped_obstacles"] == 0
    a, b = _solve(common, p_common), _solve(staged, p_staged)
    np.testing.assert_allclose(b.commands, a.commands, atol=1e-5)
    assert b.cost == pytest.approx(a.cost, abs=1e-7)
    # the numeric helpers read the stage's own obstacles the same way
    np.testing.assert_allclose(staged.stage_clearance(b.poses, p_staged),
                               common.stage_clearance(b.poses, p_common), atol=1e-9)


def test_the_builder_reads_per_stage_fields_through_the_layout():
    program = build_program(paper.nmpc_spec(max_obstacles=2, max_walls=2, horizon_steps=4,
                                            slot_assignment="per_stage"))
    layout, rng = program.layout, np.random.default_rng(3)
    fields = {"centers": rng.normal(size=(5, 2, 2)), "radii": rng.uniform(0.1, 1, (5, 2)),
              "walls": rng.normal(size=(5, 2, 3))}
    p = program.parameters(rng.normal(size=5), [1.0, 2.0], [0.0, 0.0], fields["centers"], (),
                           fields["radii"], walls=fields["walls"])
    P = ca.SX.sym("p", program.n_p)
    parts = program._split_parameters(P)
    for name, value in fields.items():
        fn = ca.Function("f", [P], parts[name])
        got = np.stack([np.asarray(m, dtype=float).reshape(value.shape[1:]) for m in fn(p)])
        np.testing.assert_array_equal(got, value)
    assert layout.unpack(p)["walls"].shape == (5, 2, 3)


def test_the_plan_keeps_its_margin_to_a_wall_it_drives_along():
    """A wall along y = 0 and the goal behind it, no clearance reward: the robot (radius r)
    drives along the wall, and every predicted state keeps the surface distance
    y − r ≥ margin (the wall's closed-form distance for a foot inside the segment), with the
    margin active."""
    r = 0.2
    program = build_program(paper.nmpc_spec(paper.nmpc_weights(beta=0.0), max_obstacles=0,
                                            max_walls=1, robot_radius=r, terminal_braking=False))
    margin = program.spec.collision_margin
    wall = np.array([[[-5.0, 0.0], [30.0, 0.0]]])
    state = np.array([0.0, 0.35, 0.0, 0.5, 0.0])
    p, info = program.scene_parameters(state, [8.0, -1.0], [0.0, 0.6], np.zeros((0, 2)),
                                       np.zeros((0, 2)), np.zeros(0), walls=wall)
    assert info["relevant_walls"] == 1
    sol = _solve(program, p, "fatrop")
    y = sol.poses[1:, 1]
    assert np.all(y - r >= margin - 1e-6)
    assert (y - r).min() == pytest.approx(margin, abs=2e-3)   # it drives along the wall
    ok, _, why = program.check_plan(sol.commands, p)
    assert ok, why


def test_wall_less_observations_leave_the_program_unchanged():
    """max_walls > 0 with no walls: every wall slot is parked (its row 1 km slack)."""
    program = build_program(paper.nmpc_spec(max_obstacles=6, max_walls=2))
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p, _ = program.scene_parameters(state, GOAL, START, paper.NMPC_OBSTACLES,
                                    np.zeros((4, 2)), paper.NMPC_RADII)
    rows = program.layout.unpack(p)["walls"]
    assert np.all(rows == [0.0, 0.0, -1000.0])
