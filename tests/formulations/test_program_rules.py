"""The classic DWA sample program's rules (formulations/program_rules.py), each checked against
hand-computed cases from the rule's definition (DESIGN.md, "Paper parameters")."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from formulations.costs import ObjectiveWeights, heading, normalise
from formulations.dynamics import rollout
from formulations.program_rules import (PROGRAM_CLEARANCE_CAP, braking_admissible_end,
                                        braking_distance, end_clearance,
                                        evaluate_program_samples, program_axis, program_heading,
                                        program_samples)
from formulations.search import SearchSettings, evaluate_samples, score_samples
from formulations.window import dynamic_window
from tests import paper

DEG = math.pi / 180
# The program's robot (DESIGN.md): 1.0 m/s, 20°/s, 0.2 m/s², 50°/s².
PROGRAM = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=20 * DEG, linear_accel=0.2,
                          angular_accel=50 * DEG)


# -- a. end clearance ------------------------------------------------------------------------

def test_end_clearance_is_the_distance_to_the_nearest_surface_capped():
    centers = [[0.0, 0.0], [2.9, 0.0]]
    radii = [0.5, 0.5]
    # (2, 0): 1.5 m to the first surface, 0.4 m to the second.
    # (0.2, 0): inside the first disc, 0.3 m deep. (-5, 0): 4.5 m, capped at 1.0 m.
    got = end_clearance([[2.0, 0.0], [0.2, 0.0], [-5.0, 0.0]], centers, radii)
    np.testing.assert_allclose(got, [0.4, -0.3, 1.0], atol=1e-12)
    assert PROGRAM_CLEARANCE_CAP == 1.0
    np.testing.assert_allclose(end_clearance([[-5.0, 0.0]], centers, radii, cap=0.25), [0.25])
    np.testing.assert_allclose(end_clearance([[2.0, 0.0]], centers, radii, robot_radius=0.1),
                               [0.3], atol=1e-12)
    np.testing.assert_allclose(end_clearance([[2.0, 0.0], [9, 9]], np.zeros((0, 2)), []),
                               [1.0, 1.0])


def test_end_clearance_validates_its_arguments():
    with pytest.raises(ValueError, match="cap"):
        end_clearance([[0, 0]], [[1, 1]], [0.5], cap=0.0)
    with pytest.raises(ValueError, match="radii"):
        end_clearance([[0, 0]], [[1, 1]], [0.5, 0.5])


@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.05, 1.0), st.floats(-0.3, 0.3))
def test_end_clearance_is_never_below_the_minimum_along_the_trajectory(ox, oy, v, w):
    # The end is one point of the trajectory: its clearance bounds the swept minimum from above.
    traj = rollout([0.0, 0.0, 0.0], [[v, w]], 0.1, 30, "euler")[0]
    centers = np.array([[1.5 + ox, oy]])
    along = end_clearance(traj[:, :2], centers, [0.5]).min()
    assert end_clearance(traj[-1:, :2], centers, [0.5])[0] >= along


# -- b. braking distance ---------------------------------------------------------------------

def _braking_by_the_rule(v, a, dt):
    # The rule's words: add v·dt, lower v by a·dt, while v is still positive.
    v, total = abs(v), 0.0
    while v > 1e-15:
        total += v * dt
        v -= a * dt
    return total


def test_braking_distance_by_hand():
    # 0.05 m/s at 0.2 m/s², 0.1 s: speeds 0.05, 0.03, 0.01 -> (0.09)·0.1 = 0.009 m.
    assert braking_distance(0.05, 0.2, 0.1) == pytest.approx(0.009, abs=1e-15)
    # 0.1 m/s = 5 steps of 0.02: 0.1 + 0.08 + 0.06 + 0.04 + 0.02 = 0.3, times 0.1 s.
    assert braking_distance(0.1, 0.2, 0.1) == pytest.approx(0.03, abs=1e-15)
    assert braking_distance(0.0, 0.2, 0.1) == 0.0
    assert braking_distance(-0.1, 0.2, 0.1) == pytest.approx(0.03, abs=1e-15)   # |v|


@given(st.floats(0.0, 2.0), st.floats(0.05, 5.0), st.floats(0.01, 0.5))
def test_braking_distance_closed_form_equals_the_sum(v, a, dt):
    assert float(braking_distance(v, a, dt)) == pytest.approx(_braking_by_the_rule(v, a, dt),
                                                               rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("n", [1, 2, 7, 50])
def test_braking_distance_on_whole_steps_is_the_continuous_one_plus_half_a_period(n):
    a, dt = 0.2, 0.1
    v = n * a * dt
    assert braking_distance(v, a, dt) == pytest.approx(v * v / (2 * a) + v * dt / 2, rel=1e-12)


def test_braking_admissibility_is_strict():
    d = float(braking_distance(0.1, 0.2, 0.1))
    ok = braking_admissible_end([d + 1e-9, d, d - 1e-9, 0.0, 1e-9], [0.1, 0.1, 0.1, 0.0, 0.0],
                                0.2, 0.1)
    assert ok.tolist() == [True, False, False, False, True]
    with pytest.raises(ValueError, match="decel"):
        braking_distance(0.1, 0.0, 0.1)


# -- c. the grid -----------------------------------------------------------------------------

@pytest.mark.parametrize("lo, hi, step, count, last", [
    (0.0, 0.02, 0.01, 3, 0.02),
    (0.0, 0.04, 0.01, 5, 0.04),          # 0.04/0.01 = 4.000000000000001
    (0.0, 0.1, 0.01, 11, 0.1),           # 0.1/0.01 = 9.999999999999998
    (0.48, 0.52, 0.01, 5, 0.52),         # width 0.040000000000000036
    (0.97, 1.0, 0.01, 4, 1.0),
    (0.965, 1.0, 0.01, 4, 0.995),        # the upper edge is not on the grid
    (0.0, 0.025, 0.01, 3, 0.02),
    (0.3, 0.3, 0.01, 1, 0.3),
    (-5 * DEG, 5 * DEG, DEG, 11, 5 * DEG),
    (15 * DEG, 20 * DEG, DEG, 6, 20 * DEG),
    (14.5 * DEG, 20 * DEG, DEG, 6, 19.5 * DEG),
])
def test_program_axis_counts_by_hand(lo, hi, step, count, last):
    axis = program_axis(lo, hi, step)
    assert axis.size == count
    assert axis[0] == lo
    assert axis[-1] == pytest.approx(last, abs=1e-12)
    assert np.all(axis <= hi) and np.all(axis >= lo)


@pytest.mark.parametrize("step", [0.01, DEG, 0.1, 0.05])
def test_program_axis_keeps_the_upper_edge_of_every_whole_width(step):
    for k in range(1, 201):
        axis = program_axis(0.0, k * step, step)
        assert axis.size == k + 1 and axis[-1] == k * step


@given(st.floats(-2, 2), st.floats(0, 1), st.floats(0.005, 0.3))
def test_program_axis_steps_from_the_lower_edge(lo, width, step):
    hi = lo + width
    axis = program_axis(lo, hi, step)
    np.testing.assert_allclose(axis[:-1], lo + step * np.arange(axis.size - 1), atol=1e-12)
    assert np.all(np.diff(axis) > 0) and axis[-1] <= hi
    assert hi - axis[-1] < step * (1 + 1e-6)


def test_program_samples_at_rest_with_the_programs_window():
    window = dynamic_window(0.0, 0.0, PROGRAM, 0.1)       # v in [0, 0.02], ω in ±5°/s
    grid = program_samples(window, 0.01, DEG)
    assert grid.shape == (3 * 11, 2)
    assert grid[0].tolist() == pytest.approx([0.0, -5 * DEG])
    assert grid[-1].tolist() == pytest.approx([0.02, 5 * DEG])
    np.testing.assert_allclose(grid[:11, 1], np.arange(-5, 6) * DEG, atol=1e-15)


def test_program_axis_validates():
    with pytest.raises(ValueError, match="step"):
        program_axis(0, 1, 0)
    with pytest.raises(ValueError, match="lo <= hi"):
        program_axis(1, 0, 0.1)


# -- d. heading ------------------------------------------------------------------------------

poses = st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi))


@given(st.lists(poses, min_size=1, max_size=20))
def test_program_heading_is_180_times_eq_7(pose_list):
    p = np.array(pose_list)
    goal = (10.0, 10.0)
    np.testing.assert_allclose(program_heading(p, goal), 180 * heading(p, goal), atol=1e-9)


@given(st.lists(poses, min_size=2, max_size=20))
def test_program_heading_normalises_to_eq_7_so_it_ranks_the_same(pose_list):
    p = np.array(pose_list)
    a = normalise(program_heading(p, (10.0, 10.0)))
    b = normalise(heading(p, (10.0, 10.0)))
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_program_heading_by_hand_and_where_not_folding_breaks_it():
    goal = (0.0, -1.0)            # bearing from the origin: -90°
    assert program_heading([0, 0, -math.pi / 2], goal) == pytest.approx(180.0)
    assert program_heading([0, 0, 0.0], goal) == pytest.approx(90.0)
    # Heading 170°, bearing -170°: the directions are 20° apart.
    goal = (math.cos(-170 * DEG), math.sin(-170 * DEG))
    pose = [0.0, 0.0, 170 * DEG]
    assert program_heading(pose, goal) == pytest.approx(160.0)
    assert program_heading(pose, goal, fold=False) == pytest.approx(-160.0)
    # A heading that has turned a full revolution is the same direction, but not unfolded.
    pose = [0.0, 0.0, -170 * DEG + 2 * math.pi]
    assert program_heading(pose, goal) == pytest.approx(180.0)
    assert program_heading(pose, goal, fold=False) == pytest.approx(-180.0)


# -- evaluate_program_samples ----------------------------------------------------------------

def _evaluate(commands, centers, radii, limits=PROGRAM, weights=paper.weights(), **kw):
    return evaluate_program_samples(commands, [0.0, 0.0, 0.0], (10.0, 0.0), (0.0, 0.0),
                                    centers, radii, limits, weights, dt=0.1, horizon_steps=30,
                                    **kw)


def test_evaluation_by_hand():
    # Obstacle of radius 0.5 at (3.5, 0) ahead. v = 1 ends at (3, 0), on its surface;
    # v = 0.9 ends at (2.7, 0), 0.3 m clear but its braking distance (45 steps of 0.02 m/s:
    # 45·0.9·0.1 − 0.02·0.1·45·44/2 = 2.07 m) exceeds that; v = 0 stays 3 m away (capped 1).
    cmds = [[1.0, 0.0], [0.9, 0.0], [0.0, 0.0]]
    ev = _evaluate(cmds, [[3.5, 0.0]], [0.5])
    np.testing.assert_allclose(ev.end_poses, [[3, 0, 0], [2.7, 0, 0], [0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(ev.end_clearance, [0.0, 0.3, 1.0], atol=1e-12)
    np.testing.assert_allclose(ev.braking_distance, [2.55, 2.07, 0.0], atol=1e-12)
    assert ev.collision.tolist() == [True, False, False]
    assert ev.braking.tolist() == [False, True, False]
    assert ev.admissible.tolist() == [False, False, True]
    np.testing.assert_allclose(ev.terms["clearance"], [0.0, 0.3, 1.0], atol=1e-12)   # L = cap = 1
    np.testing.assert_allclose(ev.terms["velocity"], [1.0, 0.9, 0.0])
    np.testing.assert_allclose(ev.terms["heading"], [180.0] * 3)
    np.testing.assert_allclose(ev.terms["goal_distance_ratio"], [0.7, 0.73, 1.0], atol=1e-12)
    assert np.all(np.isinf(ev.contact_length))
    assert not ev.end_poses.flags.writeable


def test_a_trajectory_through_an_obstacle_that_ends_clear_is_admissible():
    # The program's rule looks at the end only; the project's swept check calls it a collision.
    hard = SimpleNamespace(**{**vars(PROGRAM), "linear_accel": 3.0})
    cmds = [[1.0, 0.0]]                                  # ends at (3, 0), 1.3 m past the disc
    ev = _evaluate(cmds, [[1.5, 0.0]], [0.2], limits=hard)
    assert ev.end_clearance[0] == pytest.approx(1.0)     # 1.3 m, capped
    assert ev.braking_distance[0] == pytest.approx(0.22)  # 0.1 + 0.07 + 0.04 + 0.01 m
    assert ev.admissible.tolist() == [True]
    swept = evaluate_samples(cmds, [0, 0, 0], (10, 0), (0, 0), [[1.5, 0.0]], [0.2], hard,
                             paper.weights(), paper.settings(dt=0.1, horizon_steps=30))
    assert swept.collision.tolist() == [True]


def test_evaluation_predicts_with_euler_steps():
    cmds = program_samples(dynamic_window(0.5, 0.1, PROGRAM, 0.1), 0.01, DEG)
    ev = _evaluate(cmds, [[4.0, 1.0]], [0.5])
    np.testing.assert_allclose(ev.end_poses, rollout([0, 0, 0], cmds, 0.1, 30, "euler")[:, -1])
    exact = _evaluate(cmds, [[4.0, 1.0]], [0.5], integrator="exact")
    np.testing.assert_allclose(exact.end_poses, rollout([0, 0, 0], cmds, 0.1, 30)[:, -1])


@pytest.mark.parametrize("weights", [paper.weights(),
                                     paper.weights(heading_term="dh", reading="paper")])
def test_program_heading_scores_exactly_like_eq_7_after_eq_12(weights):
    cmds = program_samples(dynamic_window(0.3, 0.0, PROGRAM, 0.1), 0.01, DEG)
    centers, radii = [[2.0, 0.4], [3.0, -1.0]], [0.5, 0.5]
    prog = _evaluate(cmds, centers, radii, weights=weights, heading_rule="program")
    eq7 = _evaluate(cmds, centers, radii, weights=weights, heading_rule="eq7")
    np.testing.assert_allclose(prog.terms["heading"], 180 * eq7.terms["heading"], atol=1e-9)
    np.testing.assert_allclose(prog.terms["heading_deg"], eq7.terms["heading_deg"])
    assert prog.admissible.any()
    _, s_prog = score_samples(prog.terms, prog.admissible, weights)
    _, s_eq7 = score_samples(eq7.terms, eq7.admissible, weights)
    np.testing.assert_allclose(s_prog, s_eq7, atol=1e-12)
    assert np.nanargmax(s_prog) == np.nanargmax(s_eq7)


def test_evaluation_rejects_the_program_heading_under_the_error_reading():
    with pytest.raises(ValueError, match="error"):
        _evaluate([[0.1, 0.0]], [], [], weights=paper.weights(heading_term="dh",
                                                                 reading="error"))
    with pytest.raises(ValueError, match="heading_rule"):
        _evaluate([[0.1, 0.0]], [], [], heading_rule="degrees")
    with pytest.raises(ValueError, match="horizon_steps"):
        evaluate_program_samples([[0.1, 0]], [0, 0, 0], (1, 1), (0, 0), [], [], PROGRAM,
                                 paper.weights(), dt=0.1, horizon_steps=0)


def test_evaluation_without_obstacles_scores_the_cap_everywhere():
    cmds = program_samples(dynamic_window(0.0, 0.0, PROGRAM, 0.1), 0.01, DEG)
    ev = _evaluate(cmds, np.zeros((0, 2)), [])
    np.testing.assert_allclose(ev.end_clearance, 1.0)
    assert ev.admissible.all()      # braking distances here are at most 0.003 m


def test_the_rules_compose_into_one_program_step_by_hand():
    # At rest at (0, 0, π/10) in an open field, goal (10, 10) at a bearing of 45°: every end
    # clearance is the cap, every braking distance at most 0.003 m, so all 33 samples are kept;
    # vel is largest at v = 0.02 and the heading best when turning left the most, +5°/s
    # (18° + 15° over 3 s is nearest 45°).
    from formulations.search import select_sample

    cmds = program_samples(dynamic_window(0.0, 0.0, PROGRAM, 0.1), 0.01, DEG)
    ev = evaluate_program_samples(cmds, [0.0, 0.0, math.pi / 10], (10.0, 10.0), (0.0, 0.0),
                                  np.zeros((0, 2)), [], PROGRAM, paper.weights(), dt=0.1,
                                  horizon_steps=30)
    assert ev.admissible.all()
    _, scores = score_samples(ev.terms, ev.admissible, paper.weights())
    best = ev.commands[select_sample(scores, ev.commands)]
    np.testing.assert_allclose(best, [0.02, 5 * DEG], atol=1e-15)


def test_evaluation_progress_modes_and_robot_radius():
    from formulations.costs import floored_progress, running_progress

    cmds = program_samples(dynamic_window(0.5, 0.0, PROGRAM, 0.1), 0.01, DEG)
    weights = paper.weights(progress=0.2)
    mean = _evaluate(cmds, [[2.2, 0.3]], [0.5], weights=weights, progress_mode="mean")
    states = rollout([0, 0, 0], cmds, 0.1, 30, "euler")[:, 1:]
    np.testing.assert_allclose(mean.terms["progress"],
                               floored_progress(running_progress(states, (10, 0), (0, 0))))
    end = _evaluate(cmds, [[2.2, 0.3]], [0.5], weights=weights)
    np.testing.assert_allclose(end.terms["progress"], np.maximum(1 - end.terms["goal_distance_ratio"], 0))
    fat = _evaluate(cmds, [[2.2, 0.3]], [0.5], robot_radius=0.2)
    raw = np.hypot(end.end_poses[:, 0] - 2.2, end.end_poses[:, 1] - 0.3) - 0.5
    np.testing.assert_allclose(end.end_clearance, np.minimum(raw, 1.0), atol=1e-12)
    np.testing.assert_allclose(fat.end_clearance, np.minimum(raw - 0.2, 1.0), atol=1e-12)
    assert np.any(raw - 0.2 < 1.0)           # the radius changes some samples' clearance
