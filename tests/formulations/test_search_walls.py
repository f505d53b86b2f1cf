"""Walls in the window search: closed-form clearance against hand values and dense sampling,
admissibility, the program's end-pose rule, backends, and no change without walls."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations import search_kernel
from formulations.dynamics import arc_pose, rollout
from formulations.search import evaluate_samples, window_search
from formulations.walls import point_segment_distance
from tests import paper

LIM = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0, angular_accel=4.0)
DWA = paper.weights()
WALL_AHEAD = [[[2.0, -1.0], [2.0, 1.0]]]       # across the +x axis, 2 m ahead
MARGIN, RADIUS = 0.01, 0.2


def _eval(commands, walls, *, integrator="exact", safe=1.0, pose=(0.0, 0.0, 0.0), **kw):
    s = paper.settings(integrator=integrator, collision_margin=MARGIN, horizon_steps=30,
                       dt=0.1, **kw)
    w = paper.weights(safe_distance=safe)
    return evaluate_samples(commands, pose, [10.0, 0.0], [0.0, 0.0], [], [], LIM, w, s,
                            robot_radius=RADIUS, walls=walls, backend="numpy")


@pytest.mark.parametrize("integrator", ["exact", "euler"])
def test_straight_at_a_wall_gets_the_closed_form_clearance(integrator):
    # 0.5 m/s for 3 s covers 1.5 m: the robot's disc ends 2 - 1.5 - r from the wall, and it
    # would first touch the wall (inflated by r + margin) after 2 - r - margin metres.
    ev = _eval([[0.5, 0.0], [0.62, 0.0]], WALL_AHEAD, integrator=integrator, safe=5.0)
    assert ev.min_gap[0] == pytest.approx(2.0 - 1.5 - RADIUS, abs=1e-12)
    assert not ev.collision[0] and not ev.braking[0]
    # The arc's contact is unbounded in time; the Euler polyline's only within the horizon.
    reach = 2.0 - RADIUS - MARGIN
    assert ev.contact_length[0] == (pytest.approx(reach, abs=1e-12) if integrator == "exact"
                                    else math.inf)
    # 0.62 m/s covers 1.86 m: within r + margin of the wall, after the same arc length.
    assert ev.contact_length[1] == pytest.approx(reach, abs=1e-12)
    assert ev.min_gap[1] == pytest.approx(2.0 - 1.86 - RADIUS, abs=1e-12)
    assert ev.collision[1]


@pytest.mark.parametrize("integrator", ["exact", "euler"])
def test_a_sample_whose_arc_crosses_a_wall_is_inadmissible(integrator):
    cmds = [[1.0, 0.0], [1.0, 1.5]]     # straight through the wall; turning away before it
    ev = _eval(cmds, WALL_AHEAD, integrator=integrator)
    assert ev.collision.tolist() == [True, False]
    assert ev.min_gap[0] == pytest.approx(-RADIUS, abs=1e-12)   # the path crosses: distance 0
    free = _eval(cmds, None, integrator=integrator)
    assert not free.collision.any()


def _random_walls(rng, n):
    a = rng.uniform(-3, 3, (n, 2))
    b = a + rng.normal(size=(n, 2)) * rng.uniform(0.2, 3, (n, 1))
    return np.stack((a, b), axis=1)


def _random_case(seed):
    """(walls, pose, commands) of one seeded case: 1-4 walls, a random heading, 12 commands."""
    rng = np.random.default_rng(seed)
    walls = _random_walls(rng, int(rng.integers(1, 5)))
    pose = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
    cmds = np.column_stack((rng.uniform(-0.5, 1.0, 12), rng.uniform(-2, 2, 12)))
    return walls, pose, cmds


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1))
def test_wall_clearance_matches_dense_sampling_of_the_arc(seed):
    walls, pose, cmds = _random_case(seed)
    ev = _eval(cmds, walls, pose=pose, safe=100.0)            # L = 100: nothing saturates
    t = np.linspace(0.0, 3.0, 6001)
    x, y, _ = arc_pose(0.0, 0.0, pose[2], cmds[:, :1], cmds[:, 1:], t[None])
    d = point_segment_distance(np.stack((x, y), -1), walls).min(axis=(1, 2))
    spacing = np.abs(cmds[:, 0]) * (t[1] - t[0])
    truth = np.minimum(d - RADIUS, 100.0 - MARGIN + MARGIN)   # l of eq. 6, saturated at L
    assert np.all(ev.min_gap <= truth + 1e-9)                 # a true minimum is never above
    assert np.all(ev.min_gap >= truth - spacing / 2 - 1e-9)   # ... and within half a sample
    np.testing.assert_array_equal(ev.collision, ev.min_gap - MARGIN <= 0.0)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1))
def test_euler_wall_clearance_matches_dense_sampling_of_the_polyline(seed):
    walls, pose, cmds = _random_case(seed)
    ev = _eval(cmds, walls, pose=pose, safe=100.0, integrator="euler")
    pos = rollout(pose, cmds, 0.1, 30, "euler")[..., :2]      # (S, 31, 2)
    tau = np.linspace(0.0, 1.0, 201)[:-1]
    dense = pos[:, :-1, None] + tau[:, None] * (pos[:, 1:, None] - pos[:, :-1, None])
    dense = np.concatenate((dense.reshape(len(cmds), -1, 2), pos[:, -1:]), axis=1)
    d = point_segment_distance(dense, walls).min(axis=(1, 2))
    spacing = np.abs(cmds[:, 0]) * 0.1 * (tau[1] - tau[0])
    truth = d - RADIUS
    assert np.all(ev.min_gap <= truth + 1e-9)
    assert np.all(ev.min_gap >= truth - spacing / 2 - 1e-9)
    # The first contact within r + margin, from the same dense samples.
    inside = point_segment_distance(dense, walls).min(axis=2) <= RADIUS + MARGIN
    s = np.abs(cmds[:, :1]) * 0.1 * np.concatenate(
        (np.add.outer(np.arange(30), tau).ravel(), [30.0]))[None]
    first = np.where(inside.any(axis=1), s[np.arange(len(cmds)), inside.argmax(axis=1)], np.inf)
    hit = np.isfinite(first)
    assert np.all(np.isfinite(ev.contact_length[hit]))
    assert np.all(np.abs(ev.contact_length[hit] - first[hit]) <= 2 * spacing[hit] + 1e-9)
    assert np.all(np.isinf(ev.contact_length[~hit]))         # none within the horizon


def test_the_program_end_rule_counts_the_walls_capped():
    # The end pose of 0.5 m/s for 3 s is 1.5 m ahead: 0.5 - r from the wall, under the cap;
    # a wall far away gives the cap, as obstacles do.
    kw = dict(clearance_rule="end", admissibility="end_braking", clearance_cap=1.0)
    near = _eval([[0.5, 0.0]], WALL_AHEAD, **kw)
    far = _eval([[0.5, 0.0]], [[[20.0, -1.0], [20.0, 1.0]]], **kw)
    assert near.min_gap[0] == pytest.approx(0.5 - RADIUS, abs=1e-12)
    assert far.min_gap[0] == 1.0
    through = _eval([[0.5, 0.0]], [[[1.55, -1.0], [1.55, 1.0]]], **kw)   # ends 5 cm short
    assert through.collision[0]


def _scene(seed):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-3, 3, (8, 2))
    centers = centers[np.hypot(*centers.T) > 1.0]
    return (centers, rng.uniform(0.1, 0.4, len(centers)), _random_walls(rng, 4),
            rng.uniform(-5, 5, 2), [rng.uniform(0, 1), rng.uniform(-1, 1)])


@pytest.mark.parametrize("integrator", ["exact", "euler"])
@pytest.mark.parametrize("seed", range(8))
def test_far_walls_change_no_choice_and_empty_walls_change_nothing(seed, integrator):
    centers, radii, _, goal, vel = _scene(seed)
    s = paper.settings(integrator=integrator)
    args = ([0, 0, 0.3], vel, goal, [0, 0], centers, radii, LIM, DWA, s)
    base = window_search(*args, robot_radius=RADIUS, backend="numpy")
    empty = window_search(*args, robot_radius=RADIUS, backend="numpy", walls=np.zeros((0, 2, 2)))
    far = window_search(*args, robot_radius=RADIUS, backend="numpy",
                        walls=[[[-100.0, 60.0], [100.0, 60.0]]])
    for other in (empty, far):
        np.testing.assert_array_equal(other.scores, base.scores)
        np.testing.assert_array_equal(other.min_gap, base.min_gap)
        assert other.chosen == base.chosen
    np.testing.assert_array_equal(empty.contact_length, base.contact_length)


@pytest.mark.skipif(not search_kernel.available(), reason="numba is not installed")
@pytest.mark.parametrize("integrator", ["exact", "euler"])
@pytest.mark.parametrize("seed", range(10))
def test_numpy_and_numba_choose_the_same_command_with_walls(seed, integrator):
    centers, radii, walls, goal, vel = _scene(seed)
    s = paper.settings(integrator=integrator)
    args = ([0, 0, 0.3], vel, goal, [0, 0], centers, radii, LIM, DWA, s)
    res = {b: window_search(*args, robot_radius=RADIUS, backend=b, walls=walls)
           for b in ("numpy", "numba")}
    assert res["numpy"].chosen == res["numba"].chosen
    np.testing.assert_array_equal(res["numpy"].command, res["numba"].command)
    np.testing.assert_array_equal(res["numpy"].admissible, res["numba"].admissible)
    np.testing.assert_allclose(res["numpy"].scores, res["numba"].scores, rtol=0, atol=1e-12)
