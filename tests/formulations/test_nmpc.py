"""The NMPC program (formulations.nmpc, formulations.nmpc_solvers) and the cost-term additions
it relies on (smooth clearance, kink smoothing, running progress)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from formulations.costs import (clearance, goal_distance_ratio, heading,
                                heading_error, objective, objective_terms, running_progress,
                                smooth_clearance)
from formulations.dynamics import rollout, unicycle_step
from formulations.geometry import surface_distance
from formulations.nmpc import (block_starts, build_program, obstacle_slots,
                               predict_obstacles, rollout_sequence, terminal_cost_matrix)
from formulations.nmpc_solvers import NmpcSolver, default_options
from formulations.window import dynamic_window, window_samples
from tests import paper

GOAL, START = np.array([10.0, 10.0]), np.array([0.0, 0.0])
OBSTACLES = np.array([[2.0, 1.2], [3.5, 3.0], [1.0, 3.0], [5.0, 5.5]])
RADII = np.full(4, 0.5)


def _parameters(program, state, centers=OBSTACLES, radii=RADII, velocities=None):
    n = program.spec.max_obstacles
    velocities = np.zeros_like(centers) if velocities is None else velocities
    c, v, r, _ = obstacle_slots(state[:2], centers, velocities, radii, n)
    return program.parameters(state, GOAL, START, c, v, r)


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


# ------------------------------------------------------------------ cost-term additions
def test_smooth_clearance_tends_to_eq6():
    l = np.linspace(-1.0, 3.0, 401)
    errors = [np.max(np.abs(smooth_clearance(l, 1.0, s) - clearance(l, 1.0)))
              for s in (5.0, 20.0, 100.0, 1e4)]
    assert all(e <= math.log(2) / s + 1e-12 for e, s in zip(errors, (5.0, 20.0, 100.0, 1e4)))
    assert errors == sorted(errors, reverse=True) and errors[-1] < 1e-4
    values = smooth_clearance(np.linspace(-0.5, 1.5, 201), 1.0, 20.0)  # before rounding to 1
    assert np.all(np.diff(values) > 0) and np.all((values > 0) & (values < 1))


def test_smooth_clearance_no_overflow_and_symbolic_matches_numeric():
    assert smooth_clearance(np.array([1e6, -1e6]), 1.0).tolist() == [1.0, 0.0]
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [smooth_clearance(x, 0.7, 20.0)])
    for value in (-0.3, 0.0, 0.35, 0.7, 2.0):
        assert float(f(value)) == pytest.approx(float(smooth_clearance(value, 0.7, 20.0)),
                                                abs=1e-14)


@pytest.mark.parametrize("call, match", [
    (lambda: smooth_clearance(0.5, 0.0), "safe_distance"),
    (lambda: smooth_clearance(0.5, 1.0, sharpness=0.0), "sharpness"),
    (lambda: heading([0, 0, 0], GOAL, smoothing=-1.0), "smoothing"),
    (lambda: goal_distance_ratio([0, 0, 0], GOAL, START, smoothing=-1.0), "smoothing"),
])
def test_cost_additions_reject_bad_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_kink_smoothing_is_bounded_and_zero_is_the_paper_definition():
    rng = np.random.default_rng(3)
    poses = np.column_stack((rng.uniform(0, 10, (200, 2)), rng.uniform(-4, 4, 200)))
    eps = 0.05
    assert np.array_equal(heading(poses, GOAL, 0.0), heading(poses, GOAL))
    gap = heading(poses, GOAL) - heading(poses, GOAL, eps)
    assert np.all(gap <= 1e-15) and np.all(gap >= -eps / math.pi - 1e-15)
    span = np.hypot(*(GOAL - START))
    d_gap = goal_distance_ratio(poses, GOAL, START) - goal_distance_ratio(poses, GOAL, START, eps)
    assert np.all((d_gap >= -1e-15) & (d_gap <= eps / span + 1e-15))
    # the smoothed error is 0 (not ε) when the pose points at the goal
    assert heading_error([0.0, 0.0, math.pi / 4], GOAL, eps) == pytest.approx(0.0, abs=1e-12)


def test_symbolic_goal_and_start_give_the_numeric_dist():
    pose, goal, start = ca.SX.sym("q", 3), ca.SX.sym("g", 2), ca.SX.sym("s", 2)
    f = ca.Function("f", [pose, goal, start], [goal_distance_ratio(pose, goal, start, 0.01)])
    q = np.array([3.0, 4.0, 0.2])
    assert float(f(q, GOAL, START)) == pytest.approx(
        float(goal_distance_ratio(q, GOAL, START, 0.01)), rel=1e-14)


def test_running_progress_is_one_minus_mean_dist():
    poses = np.array([[[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [10.0, 10.0, 0.0]]])
    assert running_progress(poses, GOAL, START).tolist() == pytest.approx([0.5])
    sym = [ca.SX.sym(f"q{k}", 3) for k in range(3)]
    f = ca.Function("f", sym, [running_progress(sym, GOAL, START)])
    assert float(f(*poses[0])) == pytest.approx(0.5)


# ------------------------------------------------------------------ numeric helpers
@pytest.mark.parametrize("method", ["exact", "euler"])
def test_rollout_sequence_is_the_step_recursion(method):
    rng = np.random.default_rng(1)
    commands = np.column_stack((rng.uniform(0, 1, 12), rng.uniform(-2, 2, 12)))
    poses = rollout_sequence([1.0, -2.0, 0.3], commands, 0.1, method)
    pose = np.array([1.0, -2.0, 0.3])
    for k, u in enumerate(commands):
        pose = unicycle_step(pose, u, 0.1, method)
        assert poses[k + 1] == pytest.approx(pose, abs=1e-12)
    constant = np.tile([[0.6, -0.7]], (12, 1))
    assert rollout_sequence([1.0, -2.0, 0.3], constant, 0.1, method) == pytest.approx(
        rollout([1.0, -2.0, 0.3], [[0.6, -0.7]], 0.1, 12, method)[0], abs=1e-12)


def test_block_starts_cover_the_horizon_in_equal_blocks():
    assert block_starts(30, 1).tolist() == [0]
    assert block_starts(30, 30).tolist() == list(range(30))
    starts = block_starts(30, 7)
    lengths = np.diff(np.append(starts, 30))
    assert starts[0] == 0 and lengths.sum() == 30 and lengths.max() - lengths.min() <= 1


def test_terminal_cost_matrix_solves_the_riccati_equation():
    v, dt = 0.5, 0.1
    p = terminal_cost_matrix(v, dt, q=(1.0, 2.0, 0.5), r=(1.0, 0.25))
    a = np.array([[1, 0, 0], [0, 1, v * dt], [0, 0, 1.0]])
    b = np.array([[dt, 0], [0, v * dt**2 / 2], [0, dt]])
    q, r = np.diag([1.0, 2.0, 0.5]), np.diag([1.0, 0.25])
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    residual = a.T @ p @ a - p - a.T @ p @ b @ k + q
    assert np.max(np.abs(residual)) < 1e-8
    assert np.all(np.linalg.eigvalsh(p) > 0) and p == pytest.approx(p.T)


def test_obstacle_slots_keep_the_nearest_and_park_the_rest():
    centers = np.array([[5.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    c, v, r, dropped = obstacle_slots([0.0, 0.0], centers, np.zeros((3, 2)), [0.5] * 3, 2)
    assert dropped == 1 and c.tolist() == [[1.0, 0.0], [3.0, 0.0]]
    c, v, r, dropped = obstacle_slots([0.0, 0.0], centers, np.zeros((3, 2)), [0.5] * 3, 5)
    assert dropped == 0 and c.shape == (5, 2)
    assert np.all(surface_distance([0.0, 0.0], c[3:], r[3:]) > 1e3 - 2)


def test_predict_obstacles_moves_them_at_constant_velocity():
    out = predict_obstacles([[1.0, 2.0]], [[0.5, -1.0]], 3, 0.1, "constant_velocity")
    assert np.allclose(out[:, 0], [[1.0, 2.0], [1.05, 1.9], [1.1, 1.8], [1.15, 1.7]])
    assert np.all(predict_obstacles([[1.0, 2.0]], [[0.5, -1.0]], 3, 0.1, "static") == [1, 2])


# ------------------------------------------------------------------ the program
def test_program_layout(program):
    s = program.spec
    assert program.nx == 7 and program.nu == 2
    assert program.n_w == (s.n_steps + 1) * program.nx + s.n_steps * program.nu
    assert program.n_p == 9 + 5 * s.max_obstacles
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


@pytest.mark.parametrize("options, match", [
    ({"horizon_steps": 0}, "horizon_steps"), ({"dt": 0.0}, "dt"), ({"blocks": 31}, "blocks"),
    ({"prediction": "psychic"}, "prediction"), ({"collision_margin": -0.1}, "collision_margin"),
    ({"v_min": 2.0}, "v_min"), ({"progress_mode": "sometimes"}, "progress_mode"),
    ({"weights": 1.0}, "weights"), ({"integrator": "rk4"}, "integrator"),
    ({"max_obstacles": -1}, "max_obstacles"), ({"sharpness": 0.0}, "sharpness"),
])
def test_spec_rejects_bad_values(options, match):
    with pytest.raises(ValueError, match=match):
        paper.nmpc_spec(**options)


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
@pytest.mark.parametrize("solver", ["ipopt", "sqpmethod"])
def test_every_solver_converges_and_agrees_at_a_local_optimum(program, solver):
    """The NLP is not convex, so from a cold guess the solvers may find different local
    optima; started at one solver's optimum, the others must stay on it."""
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    w0 = program.guess_from_commands(program.best_constant_command(p), p)
    cold = NmpcSolver(program, solver).solve(p, w0, cold=True)
    assert cold.converged, cold.message
    assert cold.iterations > 0 and program.violation(cold.w, p) <= 1e-5
    fatrop = NmpcSolver(program, "fatrop")
    reference = fatrop.solve(p, w0, cold=True)
    assert reference.converged, reference.message
    # each started at the other's optimum stays there
    sol = NmpcSolver(program, solver).solve(p, reference.w, reference.lam_x, reference.lam_g)
    assert sol.converged, sol.message
    assert sol.cost == pytest.approx(reference.cost, abs=1e-5)
    back = fatrop.solve(p, cold.w)
    assert back.converged, back.message
    assert back.cost == pytest.approx(cold.cost, abs=1e-5)


def test_iteration_limit_gives_a_non_converged_solution_not_an_exception(program):
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "ipopt", {"max_iter": 1}).solve(p, program.braking_guess(p))
    assert not sol.converged and sol.iterations <= 1
    assert "Maximum_Iterations_Exceeded" in sol.message and sol.w.shape == (program.n_w,)


def test_unknown_solver_and_merged_options():
    with pytest.raises(ValueError, match="solver must be one of"):
        default_options("cplex")
    program = build_program(paper.nmpc_spec(horizon_steps=5, max_obstacles=1))
    solver = NmpcSolver(program, "ipopt", {"tol": 1e-4, "casadi": {"print_time": False}})
    assert solver.options["ipopt"]["tol"] == 1e-4
    assert solver.options["ipopt"]["mu_strategy"] == "adaptive"  # defaults kept
    assert NmpcSolver(program, "sqpmethod", {"qpsol": "qpoases"}).options[
        "qpsol_options"]["printLevel"] == "none"


def test_cold_start_options_drop_the_warm_start_tuning():
    from formulations.nmpc_solvers import cold_start_options
    ipopt = cold_start_options("ipopt")
    assert not any(k.startswith("warm_start") for k in ipopt) and "mu_init" not in ipopt
    assert cold_start_options("fatrop")["mu_init"] > default_options("fatrop")["mu_init"]
    assert cold_start_options("sqpmethod") == default_options("sqpmethod")


def test_stationarity_vanishes_at_a_solution_and_not_at_a_shifted_guess(program):
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "ipopt").solve(
        p, program.guess_from_commands(program.best_constant_command(p), p), cold=True)
    assert sol.converged and program.stationarity(sol.w, p, sol.lam_x, sol.lam_g) < 1e-5
    moved = np.concatenate((sol.poses[1], sol.commands[0]))
    p_next = _parameters(program, moved)
    shifted = program.shift(sol.w, sol.lam_x, sol.lam_g, p_next)
    assert program.stationarity(shifted[0], p_next, shifted[1], shifted[2]) > 1e-3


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


@pytest.mark.slow
def test_compiled_code_is_cached_on_disk(tmp_path):
    program = build_program(paper.nmpc_spec(horizon_steps=3, max_obstacles=1))
    first = NmpcSolver(program, "ipopt", jit=True, cache_dir=tmp_path)
    second = NmpcSolver(program, "ipopt", jit=True, cache_dir=tmp_path)
    assert not first.cache_hit and first.compile_time > 0
    assert second.cache_hit and second.compile_time == 0.0
    assert len(list(tmp_path.glob("nmpc_ipopt_*.so"))) == 1
    p = _parameters(program, np.array([0.0, 0.0, 0.5, 0.0, 0.0]), OBSTACLES[:1], RADII[:1])
    w0 = program.guess_from_commands([0.2, 0.0], p)
    a, b = NmpcSolver(program, "ipopt").solve(p, w0), second.solve(p, w0)
    assert a.converged and b.converged and b.cost == pytest.approx(a.cost, abs=1e-9)


def test_the_builder_reads_p_through_the_same_layout(program):
    """The symbols the NLP is built from are the fields :meth:`parameters` packs."""
    n = program.spec.max_obstacles
    rng = np.random.default_rng(11)
    fields = {"state": rng.normal(size=5), "goal": rng.normal(size=2),
              "start": rng.normal(size=2), "centers": rng.normal(size=(n, 2)),
              "velocities": rng.normal(size=(n, 2)), "radii": rng.uniform(0.1, 1.0, n)}
    p = program.parameters(**fields)
    P = ca.SX.sym("p", program.n_p)
    split = ca.Function("split", [P], list(program._split_parameters(P)))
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
