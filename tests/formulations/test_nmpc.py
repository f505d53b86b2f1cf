"""The NMPC program (formulations.nmpc): its layout, its cost built from the shared terms, its
constraints at the solution, move blocking, the optimality certificate against the grid,
obstacle prediction and the terminal cost."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from formulations.costs import objective, objective_terms, running_progress, smooth_clearance
from formulations.dynamics import rollout_sequence
from formulations.geometry import surface_distance
from formulations.nmpc import block_starts, build_program, predict_obstacles
from formulations.nmpc_solvers import NmpcSolver
from formulations.window import dynamic_window, window_samples
from tests import paper

GOAL, START = paper.NMPC_GOAL, paper.NMPC_START
OBSTACLES = paper.NMPC_OBSTACLES
RADII = paper.NMPC_RADII


_parameters = paper.nmpc_parameters


def _random_state(rng):
    """A state whose pose lies at least 0.2 m away from every obstacle."""
    while True:
        pose = np.array([*rng.uniform(0.0, 5.0, 2), rng.uniform(-math.pi, math.pi)])
        if surface_distance(pose[:2], OBSTACLES, RADII).min() > 0.2:
            return np.concatenate((pose, [rng.uniform(0.0, 1.0), rng.uniform(-2.0, 2.0)]))


@pytest.fixture(scope="module")
def program():
    return build_program(paper.nmpc_spec(max_obstacles=6))


@pytest.fixture(scope="module")
def constant_program():
    """K = 1: one constant command inside V_c ∩ V_d, DWA's decision space."""
    return build_program(paper.nmpc_spec(max_obstacles=6, blocks=1))


# ------------------------------------------------------------------ the program
def test_program_layout(program):
    s = program.spec
    assert program.nx == 7 and program.nu == 2
    assert program.n_w == (s.n_steps + 1) * program.nx + s.n_steps * program.nu
    assert program.n_p == 11 + 5 * s.max_obstacles
    # gaps, initial state and interior-of-block rates are the equality rows
    assert sum(program.equality) == s.n_steps * program.nx + 5
    # the stage shift moves stage k+1 into stage k and repeats the last stage
    w = np.zeros(program.n_w)
    for k in range(s.n_steps + 1):
        w[program.x_index[k]] = k
    for k in range(s.n_steps):
        w[program.u_index[k]] = k
    shifted = w[program.w_shift]
    assert shifted[program.x_index[:-1]].tolist() == (w[program.x_index[1:]]).tolist()
    assert shifted[program.u_index[-1]].tolist() == [s.n_steps - 1] * 2


def test_objective_value_is_the_cost_function_and_the_sequence_cost(program):
    """The buffered J(w, p) equals the cost Function's DM call, and at the guess of a command
    sequence (m and σ at their best values for it) the sequence's own cost."""
    rng = np.random.default_rng(11)
    p = _parameters(program, np.array([0.5, 0.2, 0.6, 0.4, 0.1]))
    for _ in range(3):
        commands = np.column_stack((rng.uniform(0.1, 0.9, program.spec.n_steps),
                                    rng.uniform(-1, 1, program.spec.n_steps)))
        w = program.guess_from_commands(commands, p)
        assert program.objective_value(w, p) == float(program.cost(w, p))
        assert program.objective_value(w, p) == pytest.approx(
            float(program.sequence_cost(commands, p)[0][0]), abs=1e-9)


def test_sequence_cost_is_the_objective_built_from_the_shared_terms(program):
    """J(U) recomputed by hand from formulations.costs for one command sequence."""
    s = program.spec
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    rng = np.random.default_rng(5)
    commands = np.column_stack((rng.uniform(0.2, 0.9, s.n_steps), rng.uniform(-1, 1, s.n_steps)))
    cost, feasible, l_min = program.sequence_cost(commands, p)
    poses = rollout_sequence(state[:3], commands, s.dt)
    gaps = surface_distance(poses[1:, None, :2], OBSTACLES[None], RADII)
    assert l_min[0] == pytest.approx(gaps.min(), abs=1e-12) and feasible[0] == 1.0
    m = min(s.clearance_cap, gaps.min())
    terms = objective_terms(poses[-1], commands[:, 0].mean(), m, GOAL, START, s.v_max,
                            s.weights, smoothing=s.kink_smoothing)
    terms["clearance"] = smooth_clearance(m, s.weights.safe_distance, s.sharpness)
    terms["progress"] = running_progress(poses[1:], GOAL, START, s.kink_smoothing)
    previous = np.vstack((state[3:], commands[:-1]))
    rate = np.mean(((commands - previous) / np.array(s.rate)) ** 2 @ np.ones(2))
    braking = gaps[-1].min() - commands[-1, 0] ** 2 / (2 * s.linear_accel)   # d_N − v²/(2a)
    assert program.braking_gap(poses, commands, p) == pytest.approx(braking, abs=1e-12)
    expected = -objective(terms, s.weights) + s.smoothness * rate + s.slack_weight * max(
        0.0, s.collision_margin - m, s.collision_margin - braking)
    assert cost[0] == pytest.approx(expected, abs=1e-10)


def test_every_constraint_holds_at_the_solution(program):
    s = program.spec
    solver = NmpcSolver(program, "fatrop")
    rng = np.random.default_rng(11)
    for _ in range(4):
        state = _random_state(rng)
        p = _parameters(program, state)
        sol = solver.solve(p, program.guess_from_commands(program.best_constant_command(p), p))
        assert sol.converged, sol.message
        u = sol.commands
        assert np.all(u[:, 0] >= s.v_min - 1e-6) and np.all(u[:, 0] <= s.v_max + 1e-6)
        assert np.all(np.abs(u[:, 1]) <= s.omega_max + 1e-6)
        steps = np.abs(np.diff(np.vstack((state[3:], u)), axis=0))
        assert np.all(steps <= np.array(s.rate) + 1e-6)
        # dynamics gaps within the solver's tolerance, accumulated over N steps
        assert sol.poses == pytest.approx(rollout_sequence(state[:3], u, s.dt), abs=2e-5)
        gaps = surface_distance(sol.poses[1:, None, :2], OBSTACLES[None], RADII)
        assert gaps.min() >= s.collision_margin - 1e-5 and sol.slack <= 1e-6
        # able to stop after the horizon: d_N ≥ margin + v²/(2a)
        assert gaps[-1].min() - u[-1, 0] ** 2 / (2 * s.linear_accel) >= s.collision_margin - 1e-5
        # m is eq. 6's l: no larger than the smallest gap and, where the smooth clearance
        # still has a slope, equal to it (beyond L the term is flat and m may lag behind)
        assert sol.clearance <= gaps.min() + 1e-6
        L, sharp = s.weights.safe_distance, s.sharpness
        assert smooth_clearance(sol.clearance, L, sharp) == pytest.approx(
            smooth_clearance(gaps.min(), L, sharp), abs=1e-5)


def test_move_blocking_holds_the_command_inside_each_block():
    program = build_program(paper.nmpc_spec(max_obstacles=6, blocks=3))
    state = np.array([0.0, 0.0, 0.3, 0.2, 0.0])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "fatrop").solve(p, program.guess_from_commands([0.3, 0.0], p))
    assert sol.converged, sol.message
    blocks = np.split(sol.commands, block_starts(30, 3)[1:])
    assert all(np.ptp(b, axis=0).max() < 1e-6 for b in blocks)
    assert np.ptp([b[0, 0] for b in blocks]) > 1e-3  # the blocks do differ


# ------------------------------------------------------------------ optimality certificate
def _best_grid_sample(program, p, n):
    window = dynamic_window(p[3], p[4], program.spec, program.spec.dt)
    grid = window_samples(window, n_v=n, n_omega=n)
    cost, feasible, _ = program.sequence_cost(
        np.repeat(grid[:, None, :], program.spec.n_steps, axis=1), p)
    cost = np.where(feasible > 0, cost, np.inf)
    return grid[int(np.argmin(cost))], float(np.min(cost))


def test_constant_command_nmpc_is_never_worse_than_the_grid(constant_program):
    """K = 1, un-normalised objective, seeded from the best DWA grid sample: the NMPC searches
    a superset of the grid, so its optimum scores at least as well by the same function."""
    prog = constant_program
    # a tight tolerance: an interior point stops within ~tol of an active bound, and the best
    # grid sample often sits on the window's edge
    solver = NmpcSolver(prog, "fatrop", {"tol": 1e-10})
    rng = np.random.default_rng(2023)
    improvements = []
    for _ in range(25):
        state = _random_state(rng)
        p = _parameters(prog, state)
        command, best = _best_grid_sample(prog, p, 11)
        sol = solver.solve(p, prog.guess_from_commands(command, p))
        assert sol.converged, sol.message
        assert np.ptp(sol.commands, axis=0).max() < 1e-6          # still one constant command
        achieved = float(prog.sequence_cost(sol.commands, p)[0][0])
        assert achieved == pytest.approx(sol.cost, abs=1e-4)  # slack weight × tolerance
        assert achieved <= best + 1e-7
        improvements.append(best - achieved)
    assert max(improvements) > 1e-4  # the continuous optimiser does find better commands


def test_grid_optimum_approaches_the_nmpc_optimum_as_the_grid_is_refined(constant_program):
    prog = constant_program
    solver = NmpcSolver(prog, "fatrop", {"tol": 1e-10})
    rng = np.random.default_rng(7)
    coarse_gaps, fine_gaps = [], []
    for _ in range(4):
        # at full speed, roughly facing the goal: the best ω lies inside the window
        state = _random_state(rng)
        bearing = math.atan2(*(GOAL - state[:2])[::-1])
        state[2:] = bearing + rng.uniform(-0.3, 0.3), 1.0, 0.0
        p = _parameters(prog, state)
        command, _ = _best_grid_sample(prog, p, 33)
        sol = solver.solve(p, prog.guess_from_commands(command, p))
        assert sol.converged, sol.message
        optimum = float(prog.sequence_cost(sol.commands, p)[0][0])
        gaps = [_best_grid_sample(prog, p, n)[1] - optimum for n in (3, 5, 9, 17, 33, 65, 129)]
        assert min(gaps) >= -1e-7
        assert all(b <= a + 1e-12 for a, b in zip(gaps, gaps[1:]))  # nested grids
        assert gaps[-1] <= 0.25 * gaps[0] + 1e-6
        coarse_gaps.append(gaps[0])
        fine_gaps.append(gaps[-1])
    assert max(coarse_gaps) > 1e-3  # some optimum lies between the coarse grid's points
    assert max(fine_gaps) < 0.05 * max(coarse_gaps)


# ------------------------------------------------------------------ solvers
def test_constant_velocity_prediction_keeps_clear_of_the_moved_obstacles():
    program = build_program(paper.nmpc_spec(max_obstacles=2, prediction="constant_velocity"))
    # an obstacle crossing the straight path to the goal
    centers, velocities = np.array([[3.0, 0.5], [8.0, 8.0]]), np.array([[0.0, 0.3], [0.0, 0.0]])
    state = np.array([0.0, 2.0, 0.0, 1.0, 0.0])
    p = _parameters(program, state, centers, np.array([0.5, 0.5]), velocities)
    sol = NmpcSolver(program, "fatrop").solve(
        p, program.guess_from_commands(program.best_constant_command(p), p), cold=True)
    assert sol.converged, sol.message
    moved = predict_obstacles(centers, velocities, 30, 0.1, "constant_velocity")
    gaps = surface_distance(sol.poses[1:, None, :2], moved[1:], np.array([0.5, 0.5]))
    assert gaps.min() >= program.spec.collision_margin - 1e-5
    static = surface_distance(sol.poses[1:, None, :2], centers[None], np.array([0.5, 0.5]))
    assert not np.allclose(gaps, static)  # the prediction did move them


def test_terminal_cost_enters_the_objective():
    base = paper.nmpc_spec(max_obstacles=1)
    with_terminal = paper.nmpc_spec(max_obstacles=1, terminal_weight=1.0)
    state = np.array([1.0, 1.0, 0.3, 0.5, 0.0])
    costs = []
    for spec in (base, with_terminal):
        program = build_program(spec)
        p = _parameters(program, state, np.array([[6.0, 1.0]]), np.array([0.5]))
        commands = np.tile([[0.5, 0.0]], (30, 1))
        costs.append(float(program.sequence_cost(commands, p)[0][0]))
        w = program.guess_from_commands(commands, p)
        terminal = program.cost_parts(w, p)["nmpc_terminal"]
        assert terminal == 0.0 if spec is base else terminal > 1e-3
    assert costs[1] > costs[0]  # eᵀPe > 0 away from the goal


def test_the_builder_reads_p_through_the_same_layout(program):
    """The symbols the NLP is built from are the fields :meth:`parameters` packs."""
    n = program.spec.max_obstacles
    rng = np.random.default_rng(11)
    fields = {"state": rng.normal(size=5), "goal": rng.normal(size=2),
              "start": rng.normal(size=2), "centers": rng.normal(size=(n, 2)),
              "velocities": rng.normal(size=(n, 2)), "radii": rng.uniform(0.1, 1.0, n)}
    p = program.parameters(**fields)
    P = ca.SX.sym("p", program.n_p)
    parts = program._split_parameters(P)
    split = ca.Function("split", [P], [parts[name] for name in fields])
    for name, value in zip(fields, split(p)):
        np.testing.assert_array_equal(np.asarray(value, dtype=float).reshape(
            np.shape(fields[name])), fields[name])
    np.testing.assert_array_equal(program.predicted_obstacles(p)[1], fields["radii"])
def test_shift_unwraps_the_guess_heading_against_the_observed_one(program):
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "ipopt").solve(
        p, program.guess_from_commands(program.best_constant_command(p), p), cold=True)
    moved = np.concatenate((sol.poses[1], sol.commands[0]))
    theta = program.x_index[:, 2]
    plain = program.shift(sol.w, sol.lam_x, sol.lam_g, _parameters(program, moved))[0]
    for turns in (-1, 1, 3):   # the same heading observed 2π·turns away
        wrapped = moved + np.array([0, 0, 2 * math.pi * turns, 0, 0])
        w = program.shift(sol.w, sol.lam_x, sol.lam_g, _parameters(program, wrapped))[0]
        np.testing.assert_allclose(w[theta], plain[theta] + 2 * math.pi * turns, atol=1e-12)
        other = np.setdiff1d(np.arange(w.size), theta)
        np.testing.assert_array_equal(w[other], plain[other])
        # no 2π jump between stage 0 (observed) and stage 1 (guess)
        assert abs(w[theta[1]] - w[theta[0]]) < 1.0


# ---------------------------------------------------------------- issue 13: guard and structure
def test_stage_structure_partitions_the_constraints(program):
    """Every row of g is a dynamics gap (nx per stage 0 … N-1) or a stage-k row counted in
    ng[k]; stage 0 holds the initial state (5), the slack row and the rate limits."""
    s = program.stage_structure()
    N, n = program.spec.n_steps, program.spec.max_obstacles
    assert s["N"] == N and len(s["nx"]) == len(s["nu"]) == len(s["ng"]) == N + 1
    assert sum(s["nx"][1:]) + sum(s["ng"]) == program.n_g
    assert sum(s["nx"]) + sum(s["nu"]) == program.n_w
    assert s["ng"][0] == 5 + 1 + 2 and s["ng"][1] == 2 + n and s["ng"][N] == 2 * n


def _solved(program, state):
    p = _parameters(program, state)
    sol = NmpcSolver(program, "fatrop").solve(p, program.braking_guess(p), cold=True)
    assert sol.converged
    return p, sol


def test_check_plan_accepts_a_converged_plan_and_returns_its_rollout(program):
    state = np.array([0.0, 0.0, 0.6, 0.5, 0.0])
    p, sol = _solved(program, state)
    ok, poses, why = program.check_plan(sol.commands, p)
    assert ok and why == ""
    # the rollout is the plan the solver predicted (its dynamics gap is ~0)
    np.testing.assert_allclose(poses, sol.poses, atol=1e-5)


def test_check_plan_rejects_each_violated_constraint(program):
    state = np.array([0.0, 0.0, 0.6, 0.5, 0.0])
    p, sol = _solved(program, state)
    s = program.spec
    too_fast = sol.commands.copy()
    too_fast[5, 0] = s.v_max + 0.01
    assert "box" in program.check_plan(too_fast, p)[2]
    jump = sol.commands.copy()
    jump[0, 1] = state[4] + s.angular_accel * s.dt + 0.01   # |Δω| above b·dt at k = 0
    assert "rate" in program.check_plan(jump, p)[2]
    # straight at the first obstacle at full speed: the rollout crosses it
    heading = math.atan2(OBSTACLES[0, 1], OBSTACLES[0, 0])
    p_at = _parameters(program, np.array([0.0, 0.0, heading, 1.0, 0.0]))
    ok, poses, why = program.check_plan(np.tile([1.0, 0.0], (s.n_steps, 1)), p_at)
    assert not ok and "clearance" in why
    assert surface_distance(poses[1:, :2][:, None], OBSTACLES, RADII).min() < \
        s.collision_margin


def test_check_plan_checks_terminal_braking():
    """A plan that ends at full speed just clear of an obstacle (d_N < margin + v²/2a) breaks
    the terminal braking row although every node keeps the margin."""
    program = build_program(paper.nmpc_spec(horizon_steps=10, max_obstacles=1))
    s = program.spec
    commands = np.tile([1.0, 0.0], (10, 1))
    # end at x = 1.0; an obstacle surface 0.1 m ahead: 0.1 < 0.01 + 1/6
    p = program.parameters([0, 0, 0, 1.0, 0], GOAL, START, [[1.6, 0.0]], [[0, 0]], [0.5])
    ok, _, why = program.check_plan(commands, p)
    assert not ok and "braking" in why
    poses = rollout_sequence([0, 0, 0], commands, s.dt)
    assert program.node_clearance(poses, p) >= s.collision_margin
    assert program.braking_gap(poses, commands, p) < s.collision_margin


def test_check_plan_holds_commands_inside_move_blocks():
    """With K blocks a command may change only at a block start: a change inside a block
    breaks the plan although it is well inside the rate limits."""
    program = build_program(paper.nmpc_spec(horizon_steps=6, max_obstacles=1, blocks=2))
    p = program.parameters([0, 0, 0, 0.2, 0], GOAL, START, [[50.0, 50.0]], [[0, 0]], [0.5])
    held = np.tile([0.2, 0.0], (6, 1))
    assert program.check_plan(held, p)[0]
    inside = held.copy()
    inside[1:3, 0] = 0.25      # changes at k = 1, inside the first block (starts 0 and 3)
    ok, _, why = program.check_plan(inside, p)
    assert not ok and "rate" in why
    at_start = held.copy()
    at_start[3:, 0] = 0.25     # changes at k = 3, a block start, by less than a·dt
    assert program.check_plan(at_start, p)[0]


def test_shift_matches_the_reference_on_the_last_stage(program):
    """The shift's own arithmetic at t_N (obstacles at t_N, braking gap of the repeated
    command) agrees with the program's general functions on the shifted guess."""
    rng = np.random.default_rng(13)
    state = _random_state(rng)
    p, sol = _solved(program, state)
    w, _, _ = program.shift(sol.w, sol.lam_x, sol.lam_g, p)
    parts = program.unpack(w)
    centers, radii = program.predicted_obstacles(p)
    d_last = surface_distance(parts["poses"][-1, :2], centers[-1], radii,
                              program.spec.robot_radius).min()
    m = w[program.x_index[:, 5]]
    assert np.all(m == m[0]) and m[0] <= d_last + 1e-12
    brake = program.braking_gap(parts["poses"], parts["commands"], p)
    s = program.spec
    assert w[program.x_index[0, 6]] >= s.collision_margin - brake - 1e-12


def test_build_program_shares_one_program_per_spec():
    a = build_program(paper.nmpc_spec(horizon_steps=4, max_obstacles=1))
    b = build_program(paper.nmpc_spec(horizon_steps=4, max_obstacles=1))
    c = build_program(paper.nmpc_spec(horizon_steps=4, max_obstacles=2))
    assert a is b and c is not a and c.spec.max_obstacles == 2
