"""The NMPC's ``"window"`` objective form (formulations.nmpc) against the window search
(formulations.search): with one constant command it is EDWA's G over the continuous window.

What "exactly" means here, tested below:

* For every admissible grid command u, the K = 1 program's objective (``sequence_cost``, what
  the NLP minimises) satisfies  −J(u) = G_search(u) + β·(dist(l_nodes) − dist(l_arc))/S_c
  to 1e-12, where G_search(u) is the window search's own score (``SearchResult.scores``) and
  S_c the clearance sum. Every other term (Dh, vel, the eq. 12-14 divisions) is identical;
  the one difference is that the program measures l at the nodes x_0 … x_N, the search
  over the continuous arc (closed form), so 0 ≤ l_nodes − l_arc ≤ v·dt/2.
* Hence G_program ≥ G_search pointwise, and the certificate holds without tolerance on the
  search's side: EDWA's best grid score ≤ the program's continuous optimum of the same G
  (the same function with the same constants), and the gap → 0 as the grid refines.
* A perturbed objective (one weight changed, or another form) breaks the identity: the test
  fails if the objectives differ.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from formulations.costs import clearance, normalised_objective, window_sums
from formulations.geometry import surface_distance
from formulations.nmpc import build_program
from formulations.nmpc_solvers import NmpcSolver
from formulations.search import evaluate_samples, window_search
from formulations.window import dynamic_window, window_samples
from tests import paper

GOAL, START = paper.NMPC_GOAL, paper.NMPC_START
OBSTACLES = paper.NMPC_OBSTACLES
RADII = paper.NMPC_RADII
EDWA = paper.weights(heading_term="dh")   # the edwa planner's objective
SEARCH = paper.settings()                  # and its window search


def _window_spec(weights=EDWA, **changes):
    """K = 1 in the window form with nothing added to G: no rate regulariser, hard obstacle rows and no terminal braking row (so that every admissible
    grid command is feasible for the program)."""
    options = dict(objective_form="window", blocks=1, kink_smoothing=0.0, smoothness=0.0,
                   slack_weight=0.0, terminal_braking=False, max_obstacles=len(RADII))
    options.update(changes)
    return paper.nmpc_spec(weights, **options)


@pytest.fixture(scope="module")
def program():
    return build_program(_window_spec())


def _states(seed, count):
    """States clear of the obstacles by 0.2 m, moving, roughly towards the goal."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        pose = np.array([*rng.uniform(0.0, 5.0, 2), 0.0])
        if surface_distance(pose[:2], OBSTACLES, RADII).min() <= 0.2:
            continue
        pose[2] = math.atan2(*(GOAL - pose[:2])[::-1]) + rng.uniform(-0.8, 0.8)
        out.append(np.concatenate((pose, [rng.uniform(0.3, 1.0), rng.uniform(-1.0, 1.0)])))
    return out


def _step(program, state, weights=EDWA):
    """The window search of this state, its sums, and the program's parameters."""
    res = window_search(state[:3], state[3:], GOAL, START, OBSTACLES, RADII, paper.ROBOT,
                        weights, SEARCH, backend="numpy")
    sums = window_sums(res.terms, res.admissible)
    p = program.parameters(state, GOAL, START, OBSTACLES, np.zeros_like(OBSTACLES), RADII,
                           normalisers=sums)
    return res, sums, p


def _program_values(program, commands, p):
    """−J and l_nodes of constant commands (S, 2) under the program."""
    cost, feasible, l_nodes = program.sequence_cost(
        np.repeat(commands[:, None, :], program.spec.n_steps, axis=1), p)
    return -cost, feasible, l_nodes


def _residual(program, state, weights=EDWA) -> tuple[float, float]:
    """max |−J − G_search − clearance correction| over the admissible grid, and the largest
    l_nodes − l_arc (m)."""
    res, sums, p = _step(program, state, weights)
    ok = res.admissible
    gain, _, l_nodes = _program_values(program, res.commands[ok], p)
    L = weights.safe_distance
    l_arc = res.min_gap[ok]                         # min(l_arc, L), the search's eq. 6 input
    correction = weights.beta * (clearance(np.minimum(l_nodes, L), L)
                                 - clearance(l_arc, L)) / sums["clearance"]
    return (float(np.max(np.abs(gain - (res.scores[ok] + correction)))),
            float(np.max(np.minimum(l_nodes, L) - l_arc)))


# ------------------------------------------------------------------ the same objective
def test_the_constant_command_program_scores_every_grid_sample_as_the_search_does(program):
    for state in _states(1, 6):
        residual, node_excess = _residual(program, state)
        assert residual < 1e-12
        # the nodes lie on the arc: never closer than its minimum, at most half a step more
        assert -1e-12 <= node_excess <= paper.ROBOT.v_max * SEARCH.dt / 2


@pytest.mark.parametrize("change", [
    {"weights": dataclasses.replace(EDWA, alpha=EDWA.alpha + 0.05)},
    {"weights": dataclasses.replace(EDWA, reading="error")},
    {"objective_form": "progress"},
    {"weights": dataclasses.replace(EDWA, safe_distance=1.2)},
])
def test_a_perturbed_program_objective_is_caught(change):
    """The identity above fails as soon as the program's objective differs from the search's
    (one weight, the reading of eq. 10, the form, eq. 6's L)."""
    change = dict(change)
    prog = build_program(_window_spec(change.pop("weights", EDWA), **change))
    state = _states(1, 1)[0]
    if prog.spec.objective_form != "window":   # no sums in p: −J against the search's G
        res = window_search(state[:3], state[3:], GOAL, START, OBSTACLES, RADII, paper.ROBOT,
                            EDWA, SEARCH, backend="numpy")
        p = prog.parameters(state, GOAL, START, OBSTACLES, np.zeros_like(OBSTACLES), RADII)
        gain, _, _ = _program_values(prog, res.commands[res.admissible], p)
        assert np.max(np.abs(gain - res.scores[res.admissible])) > 1e-3
        return
    residual, _ = _residual(prog, state)
    assert residual > 1e-4


def test_the_window_sums_give_the_search_its_own_scores():
    """normalised_objective with window_sums is eq. 12-14 + eq. 9 as score_samples does it."""
    for state in _states(3, 4):
        res = window_search(state[:3], state[3:], GOAL, START, OBSTACLES, RADII, paper.ROBOT,
                            EDWA, SEARCH)   # the default backend (compiled when available)
        sums = window_sums(res.terms, res.admissible)
        g = normalised_objective(res.terms, sums, EDWA)
        ok = res.admissible
        np.testing.assert_allclose(g[ok], res.scores[ok], rtol=1e-13, atol=1e-15)


# ------------------------------------------------------------------ the certificate
def _solve(program, p, command):
    """The K = 1 program solved from ``command``; returns the constant command it ends at and
    whether it converged (the certificate needs only a command of the window and its value
    by the same function: any feasible command's value bounds the continuous optimum from
    below)."""
    sol = NmpcSolver(program, "ipopt", {"tol": 1e-10}).solve(
        p, program.guess_from_commands(command, p), cold=True)
    u = sol.commands
    assert np.ptp(u, axis=0).max() < 1e-7                         # one constant command
    window = dynamic_window(p[3], p[4], program.spec, program.spec.dt)
    u0 = np.clip(u[0], [window[0], window[2]], [window[1], window[3]])
    assert np.abs(u0 - u[0]).max() < 1e-6                          # inside V_c ∩ V_d
    return u0, sol.converged


def test_edwa_best_grid_score_never_exceeds_the_continuous_optimum(program):
    """K = 1 certificate: the program searches the continuous window with the same G
    (the same constants), started from EDWA's choice; the command it returns scores at least
    EDWA's best by that G (so the continuous optimum does), and the window search's own
    score of that command is within the node-versus-arc clearance term of it."""
    improvements, converged = [], 0
    for state in _states(2023, 10):
        res, sums, p = _step(program, state)
        if not res.feasible:   # EDWA brakes: nothing to certify
            continue
        u, ok = _solve(program, p, res.command)
        converged += ok
        gain, feasible, l_nodes = _program_values(program, u[None], p)
        assert feasible[0] == 1.0
        assert res.objective <= gain[0] + 1e-12                   # the certificate
        improvements.append(gain[0] - res.objective)
        ev = evaluate_samples(u[None], state[:3], GOAL, START, OBSTACLES, RADII, paper.ROBOT,
                              EDWA, SEARCH, backend="numpy")
        if ev.admissible[0]:  # the search's own G of the program's command
            g = float(normalised_objective(ev.terms, sums, EDWA)[0])
            L = EDWA.safe_distance
            excess = EDWA.beta * (clearance(min(l_nodes[0], L), L)
                                  - clearance(ev.min_gap[0], L)) / sums["clearance"]
            assert g == pytest.approx(gain[0] - excess, abs=1e-12)
    assert len(improvements) >= 6 and converged == len(improvements)
    assert max(improvements) > 1e-6   # the continuous optimum does lie between grid points


def test_the_grid_optimum_tends_to_the_continuous_one_as_the_grid_refines(program):
    """Nested grids over V_c ∩ V_d scored by the same G (the step's constants): the best
    never exceeds the continuous optimum, improves with refinement and closes the gap."""
    coarse, fine = [], []
    for state in _states(7, 5):
        res, sums, p = _step(program, state)
        if not res.feasible:
            continue
        u, _ = _solve(program, p, res.command)
        optimum = float(_program_values(program, u[None], p)[0][0])
        window = dynamic_window(state[3], state[4], paper.ROBOT, SEARCH.dt)
        gaps = []
        for n in (3, 5, 9, 17, 33, 65, 129):
            grid = window_samples(window, n_v=n, n_omega=n)
            gain, feasible, _ = _program_values(program, grid, p)
            gaps.append(optimum - float(np.max(np.where(feasible > 0, gain, -np.inf))))
        assert min(gaps) >= -1e-9
        assert all(b <= a + 1e-12 for a, b in zip(gaps, gaps[1:]))   # nested grids
        coarse.append(gaps[0])
        fine.append(gaps[-1])
    assert max(coarse) > 1e-3
    assert max(fine) < 0.05 * max(coarse)


# ------------------------------------------------------------------ the smooth form
def test_the_smooth_form_is_the_progress_form_with_the_change_penalty_raised():
    """J_smooth − J_progress = (w_Δ − w_s)·(1/N)·Σ_k (Δv_k/(a·dt))² + (Δω_k/(b·dt))², the change
    from the current command included, for any command sequence."""
    progress = build_program(paper.nmpc_spec(max_obstacles=4))
    smooth = build_program(paper.nmpc_spec(max_obstacles=4, objective_form="smooth",
                                           change_weight=0.7))
    s = progress.spec
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = progress.parameters(state, GOAL, START, OBSTACLES, np.zeros_like(OBSTACLES), RADII)
    rng = np.random.default_rng(9)
    commands = np.stack([np.column_stack((rng.uniform(0.2, 0.9, s.n_steps),
                                          rng.uniform(-1.0, 1.0, s.n_steps)))
                         for _ in range(3)])                       # (3, N, 2)
    j_progress = progress.sequence_cost(commands, p)[0]
    j_smooth = smooth.sequence_cost(commands, p)[0]
    previous = np.concatenate((np.broadcast_to(state[3:], (3, 1, 2)), commands[:, :-1]), axis=1)
    rate = (((commands - previous) / np.array(s.rate)) ** 2).sum(axis=2).mean(axis=1)
    np.testing.assert_allclose(j_smooth - j_progress, (0.7 - s.smoothness) * rate, atol=1e-12)
    assert np.all(rate > 0.1)
