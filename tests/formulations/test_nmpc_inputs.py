"""What the NMPC program is fed (formulations.nmpc_inputs): the named layout of its parameter
vector, obstacle prediction, the slot filling, and exact obstacle culling (the reach bound, the
influence distance, and the culled program's optimum against the program that sees every
obstacle)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.dynamics import rollout_sequence
from formulations.geometry import surface_distance
from formulations.nmpc import build_program, make_solver
from formulations.nmpc_inputs import (PARAMETER_FIELDS, ParameterLayout, obstacle_reach_gaps,
                                      obstacle_slots, predict_obstacles)
from tests import paper

from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.nmpc_inputs import PARAMETER_FIELDS, ParameterLayout


def _random_fields(rng, n, k=0):
    return {"state": rng.normal(size=5), "goal": rng.normal(size=2), "start": rng.normal(size=2),
            "centers": rng.normal(size=(n, 2)), "velocities": rng.normal(size=(n, 2)),
            "radii": rng.uniform(0.1, 2.0, n), "approach": rng.uniform(0.0, 1.0, 2),
            "normalisers": rng.uniform(0.0, 50.0, k), "walls": np.zeros(0)}


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 12), k=st.sampled_from([0, 4]), seed=st.integers(0, 2**32 - 1))
def test_pack_then_unpack_returns_the_inputs(n, k, seed):
    layout = ParameterLayout(n, k)
    fields = _random_fields(np.random.default_rng(seed), n, k)
    p = layout.pack(**fields)
    assert p.shape == (layout.size,) == (11 + 5 * n + k,)
    out = layout.unpack(p)
    assert tuple(out) == PARAMETER_FIELDS
    for name in PARAMETER_FIELDS:
        assert out[name].shape == layout.shapes[name]
        np.testing.assert_array_equal(out[name], fields[name])


@settings(max_examples=30, deadline=None)
@given(n=st.integers(0, 6), w=st.integers(0, 3), stages=st.integers(1, 6),
       per_stage=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_per_stage_and_wall_fields_pack_then_unpack(n, w, stages, per_stage, seed):
    layout = ParameterLayout(n, 0, n_stages=stages, n_walls=w, per_stage=per_stage)
    rng = np.random.default_rng(seed)
    fields = _random_fields(rng, n)
    if per_stage:
        fields.update(centers=rng.normal(size=(stages, n, 2)), velocities=np.zeros(0),
                      radii=rng.uniform(0.1, 2.0, (stages, n)))
    fields["walls"] = rng.normal(size=(stages, w, 3)) if w else np.zeros(0)
    p = layout.pack(**fields)
    size = 11 + (3 * stages * n if per_stage else 5 * n) + 3 * stages * w
    assert p.shape == (layout.size,) == (size,)
    out = layout.unpack(p)
    for name in PARAMETER_FIELDS:
        assert out[name].shape == layout.shapes[name]
        np.testing.assert_array_equal(out[name], np.reshape(fields[name], layout.shapes[name]))


def test_per_stage_layout_needs_the_stage_count():
    with pytest.raises(ValueError, match="n_stages"):
        ParameterLayout(2, per_stage=True)
    with pytest.raises(ValueError, match="n_stages"):
        ParameterLayout(2, n_walls=1, n_stages=0)


@pytest.mark.parametrize("n", [0, 1, 4])
def test_fields_tile_the_vector_in_order_row_by_row(n):
    layout = ParameterLayout(n)
    slices = layout.slices
    assert tuple(slices) == PARAMETER_FIELDS
    at = 0
    for name in PARAMETER_FIELDS:
        assert slices[name].start == at and slices[name].step is None
        at = slices[name].stop
    assert at == layout.size
    # the documented order: state | goal | start | centres (row by row) | velocities | radii
    p = layout.pack(np.arange(5), [5, 6], [7, 8], np.arange(2 * n).reshape(n, 2) + 9,
                    np.arange(2 * n).reshape(n, 2) + 9 + 2 * n, np.arange(n) + 9 + 4 * n + 1)
    np.testing.assert_array_equal(p[:9 + 4 * n], np.arange(9 + 4 * n))
    np.testing.assert_array_equal(p[9 + 4 * n:9 + 5 * n], np.arange(n) + 9 + 4 * n + 1)
    # approach (off by default: a = 0, a cap no speed reaches)
    assert p[9 + 5 * n] == 0.0 and p[10 + 5 * n] >= 1e3


def test_wrong_sizes_are_rejected():
    layout = ParameterLayout(2)
    fields = _random_fields(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="2 obstacle slots; got 1 centres"):
        layout.pack(**{**fields, "centers": fields["centers"][:1]})
    with pytest.raises(ValueError, match=r"goal must have shape \(2,\)"):
        layout.pack(**{**fields, "goal": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="has 21 entries, got 18"):
        layout.unpack(np.zeros(18))
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="max_obstacles must be an integer >= 0"):
            ParameterLayout(bad)
        with pytest.raises(ValueError, match="n_normalisers must be an integer >= 0"):
            ParameterLayout(2, bad)
    with pytest.raises(ValueError, match=r"normalisers must have shape \(4,\)"):
        ParameterLayout(2, 4).pack(**{**fields, "normalisers": [1.0, 2.0]})


def test_normalisers_sit_last_and_pack_from_a_mapping_by_term():
    """The window sums go after the obstacles (the other fields keep their places) and may be
    given by name, in the order of formulations.costs.NORMALISED_TERMS."""
    from formulations.costs import NORMALISED_TERMS

    layout = ParameterLayout(1, 4)
    assert layout.slices["radii"] == ParameterLayout(1).slices["radii"]
    assert layout.slices["normalisers"] == slice(16, 20)  # after the approach's 2 entries
    sums = {key: float(i + 1) for i, key in enumerate(NORMALISED_TERMS)}
    p = layout.pack([0] * 5, [5, 0], [0, 0], [[2, 1]], [[0, 0]], [0.5], normalisers=sums)
    assert p[16:].tolist() == [1.0, 2.0, 3.0, 4.0]


GOAL, START = np.array([8.0, 6.0]), np.array([0.0, 0.0])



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


def test_influence_distance_is_the_cap_or_the_braking_distance():
    spec = paper.nmpc_spec()  # L = 1, v_max = 1, a = 3: the cap 2·L dominates
    assert spec.influence_distance == pytest.approx(2.0)
    fast = paper.nmpc_spec(v_max=4.0, linear_accel=1.0, collision_margin=0.05)
    assert fast.influence_distance == pytest.approx(0.05 + 16.0 / 2.0)
    assert paper.nmpc_spec(v_max=4.0, linear_accel=1.0, terminal_braking=False).influence_distance \
        == pytest.approx(2.0)
    assert paper.nmpc_spec(v_min=-2.0, v_max=1.0).max_speed == 2.0


@pytest.mark.parametrize("prediction", ["static", "constant_velocity"])
def test_reach_gaps_bound_every_predicted_distance(prediction):
    """Random admissible command sequences never bring a predicted state closer to a
    predicted obstacle than the bound (triangle inequality over the horizon)."""
    rng = np.random.default_rng(7)
    spec = paper.nmpc_spec(horizon_steps=20, v_min=-0.5, prediction=prediction, robot_radius=0.2)
    centers = rng.uniform(-4.0, 4.0, (12, 2))
    velocities = rng.uniform(-0.8, 0.8, (12, 2))
    radii = rng.uniform(0.1, 0.6, 12)
    pose = np.array([0.3, -0.2, 0.4])
    bound = obstacle_reach_gaps(pose, centers, velocities, radii, spec)
    commands = np.stack((rng.uniform(spec.v_min, spec.v_max, (200, spec.n_steps)),
                         rng.uniform(-spec.omega_max, spec.omega_max, (200, spec.n_steps))),
                        axis=-1)
    commands[:50, :, 0] = spec.v_max  # straight runs at full speed are the extreme case
    commands[:50, :, 1] = 0.0
    poses = rollout_sequence(pose, commands, spec.dt)                  # (S, N+1, 3)
    predicted = predict_obstacles(centers, velocities, spec.n_steps, spec.dt, prediction)
    gaps = surface_distance(poses[:, :, None, :2], predicted[None], radii, spec.robot_radius)
    assert np.all(gaps.min(axis=(0, 1)) >= bound - 1e-12)
    # ... and the bound is tight for an obstacle straight ahead under static prediction
    if prediction == "static":
        ahead = obstacle_reach_gaps(pose, [[pose[0] + 5 * np.cos(0.4), pose[1] + 5 * np.sin(0.4)]],
                                    [[0.0, 0.0]], [0.5], spec)
        assert ahead[0] == pytest.approx(5.0 - 0.5 - 0.2 - spec.horizon * spec.max_speed)


def test_slots_leave_out_what_is_beyond_the_cutoff():
    centers = np.array([[6.0, 0.0], [1.0, 0.0], [3.0, 0.0], [2.0, 0.0]])
    key = np.array([5.0, 0.5, 2.5, 1.5])
    c, v, r, dropped = obstacle_slots([0.0, 0.0], centers, np.zeros((4, 2)), [0.5] * 4, 3,
                                      key=key, cutoff=2.0)
    assert dropped == 0 and c[:2].tolist() == [[1.0, 0.0], [2.0, 0.0]]
    assert np.all(np.linalg.norm(c[2:], axis=1) > 999)          # the rest is parked
    # more relevant obstacles than slots: the smallest keys win, and the count is reported
    c, v, r, dropped = obstacle_slots([0.0, 0.0], centers, np.zeros((4, 2)), [0.5] * 4, 1,
                                      key=key, cutoff=3.0)
    assert dropped == 2 and c.tolist() == [[1.0, 0.0]]


def _scene(rng, n_near=3, n_far=12):
    """Obstacles near the robot and obstacles beyond any influence over the horizon."""
    near = rng.uniform(0.8, 2.5, n_near)[:, None] * np.stack(
        (np.cos(a := rng.uniform(-0.6, 1.6, n_near)), np.sin(a)), axis=1)
    far = rng.uniform(5.0, 9.0, n_far)[:, None] * np.stack(
        (np.cos(b := rng.uniform(-np.pi, np.pi, n_far)), np.sin(b)), axis=1)
    centers = np.vstack((near, far))
    velocities = rng.uniform(-0.3, 0.3, centers.shape)
    return centers, velocities, rng.uniform(0.2, 0.4, centers.shape[0])


@pytest.mark.parametrize("prediction", ["static", "constant_velocity"])
def test_culled_program_has_the_same_optimum(prediction):
    """Where culling is exact (no relevant obstacle left out), the program with 4 slots and
    the program with a slot for every obstacle give every admissible plan the same objective,
    and the full program's optimum is the culled program's optimum."""
    weights = paper.weights(heading_term="dh", reading="paper", progress=1.0)
    common = dict(horizon_steps=15, weights=weights, prediction=prediction, robot_radius=0.1)
    full = build_program(paper.nmpc_spec(max_obstacles=15, **common))
    culled = build_program(paper.nmpc_spec(max_obstacles=4, **common))
    solvers = make_solver(full), make_solver(culled)
    rng = np.random.default_rng(3)
    spec = culled.spec
    for _ in range(6):
        centers, velocities, radii = _scene(rng)
        state = np.array([0.0, 0.0, rng.uniform(-0.5, 1.2), rng.uniform(0, 1), 0.0])
        key = obstacle_reach_gaps(state, centers, velocities, radii, spec)
        c, v, r, dropped = obstacle_slots(state, centers, velocities, radii, 4,
                                          spec.robot_radius, key=key,
                                          cutoff=spec.influence_distance)
        assert dropped == 0  # the scene is built so that at most 3 obstacles matter
        p_full = full.parameters(state, GOAL, START, centers, velocities, radii)
        p_cull = culled.parameters(state, GOAL, START, c, v, r)
        # the same objective on random plans inside V_c (m and σ at their best values)
        plans = np.stack((rng.uniform(spec.v_min, spec.v_max, (64, spec.n_steps)),
                          rng.uniform(-spec.omega_max, spec.omega_max, (64, spec.n_steps))),
                         axis=-1)
        j_full, ok_full, _ = full.sequence_cost(plans, p_full)
        j_cull, ok_cull, _ = culled.sequence_cost(plans, p_cull)
        assert np.allclose(j_full, j_cull, atol=1e-12) and np.array_equal(ok_full, ok_cull)
        # the full program's optimum, handed to the culled program, stays its optimum
        command = culled.best_constant_command(p_cull)
        a = solvers[0].solve(p_full, full.guess_from_commands(command, p_full), cold=True)
        b = solvers[1].solve(p_cull, culled.guess_from_commands(a.commands, p_cull))
        assert a.converged and b.converged
        assert b.cost == pytest.approx(a.cost, abs=1e-5)
        # u_0 up to the solver's tolerance on a flat objective (ω is weighted by little more
        # than the 1e-3 smoothness term near the optimum)
        assert np.max(np.abs(a.commands[0] - b.commands[0])) < 5e-3
        assert full.node_clearance(b.poses, p_full) >= spec.collision_margin - 1e-6


# ---------------------------------------------------------------- per-stage slots
from formulations.nmpc_inputs import stage_obstacle_slots, stage_wall_rows  # noqa: E402
from formulations.walls import point_segment_distance  # noqa: E402


def _brute_stage_slots(path, centers, velocities, radii, n_slots, dt, robot_radius, prediction,
                       candidates):
    """Stage by stage and obstacle by obstacle (a test may loop): the chosen sets."""
    out = []
    for k, point in enumerate(path):
        ranked = []
        for j in range(len(radii)):
            if not candidates[j]:
                continue
            c = centers[j] + (k * dt * velocities[j] if prediction == "constant_velocity" else 0)
            gap = math.hypot(*(point - c)) - radii[j] - robot_radius
            ranked.append((gap, j))
        ranked.sort()
        out.append({j for _, j in ranked[:n_slots]})
    return out


@pytest.mark.parametrize("seed", range(12))
def test_stage_slots_match_a_brute_force_selection(seed):
    rng = np.random.default_rng(seed)
    n_obs, n_slots, stages = int(rng.integers(0, 40)), int(rng.integers(0, 9)), 7
    dt = 0.3
    prediction = ("static", "constant_velocity")[seed % 2]
    centers = rng.uniform(-5, 5, (n_obs, 2))
    velocities = rng.uniform(-0.5, 0.5, (n_obs, 2))
    radii = rng.uniform(0.05, 0.4, n_obs)
    candidates = rng.uniform(size=n_obs) < 0.8
    path = np.cumsum(rng.uniform(-0.6, 0.8, (stages, 2)), axis=0)
    got_c, got_r, chosen, dropped = stage_obstacle_slots(
        path, centers, velocities, radii, n_slots, dt, 0.2, prediction, candidates=candidates)
    assert got_c.shape == (stages, n_slots, 2) and got_r.shape == (stages, n_slots)
    expected = _brute_stage_slots(path, centers, velocities, radii, n_slots, dt, 0.2,
                                  prediction, candidates)
    for k in range(stages):
        real = chosen[k] >= 0
        assert set(chosen[k][real].tolist()) == expected[k]
        moved = centers + (k * dt * velocities if prediction == "constant_velocity" else 0)
        np.testing.assert_allclose(got_c[k][real], moved[chosen[k][real]])
        np.testing.assert_array_equal(got_r[k][real], radii[chosen[k][real]])
        # parked slots are far beyond any reach
        assert np.all(np.hypot(*(got_c[k][~real] - path[k]).T) > 500)
    union = set().union(*expected)
    assert dropped == int(candidates.sum()) - len(union)


@pytest.mark.parametrize("seed", range(12))
def test_wall_rows_match_a_brute_force_selection_and_bound_the_distance(seed):
    rng = np.random.default_rng(100 + seed)
    n_walls, n_slots, stages = int(rng.integers(0, 12)), int(rng.integers(0, 5)), 6
    a = rng.uniform(-4, 4, (n_walls, 2))
    walls = np.stack((a, a + rng.uniform(-2, 2, (n_walls, 2))), axis=1)
    candidates = rng.uniform(size=n_walls) < 0.8
    path = np.cumsum(rng.uniform(-0.4, 0.4, (stages, 2)), axis=0)
    rows, chosen, dropped = stage_wall_rows(path, walls, n_slots, 0.2, candidates=candidates)
    assert rows.shape == (stages, n_slots, 3)
    dist = point_segment_distance(path, walls) if n_walls else np.zeros((stages, 0))
    points = rng.uniform(-6, 6, (200, 2))
    seen = set()
    for k in range(stages):
        ranked = sorted((dist[k, j], j) for j in range(n_walls) if candidates[j])
        real = chosen[k] >= 0
        assert set(chosen[k][real].tolist()) == {j for _, j in ranked[:n_slots]}
        seen |= set(chosen[k][real].tolist())
        for slot in np.flatnonzero(real):
            j = chosen[k][slot]
            nx, ny, b = rows[k, slot]
            # a lower bound of the disc's distance to the wall everywhere ...
            truth = point_segment_distance(points, walls[j:j + 1])[:, 0] - 0.2
            assert np.all(points @ [nx, ny] - b <= truth + 1e-9)
            crossed = any(_crosses(path[i], path[i + 1], walls[j]) for i in range(k))
            if not crossed:
                # ... exact at the stage's predicted position when the path did not cross it
                assert nx * path[k, 0] + ny * path[k, 1] - b == pytest.approx(
                    dist[k, j] - 0.2, abs=1e-9)
        assert np.all(rows[k][~real] == [0.0, 0.0, -1000.0])
    assert dropped == int(candidates.sum()) - len(seen)


def _crosses(p, q, wall):
    def orient(u, v, w):
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    a, b = wall
    return orient(a, b, p) * orient(a, b, q) <= 0 and orient(p, q, a) * orient(p, q, b) <= 0


def test_a_path_through_a_wall_gets_the_wall_line_facing_the_robot():
    wall = np.array([[[1.0, -1.0], [1.0, 1.0]]])
    path = np.array([[0.0, 0.0], [0.6, 0.0], [1.4, 0.0], [1.8, 0.1]])  # through the wall
    rows, chosen, _ = stage_wall_rows(path, wall, 1, 0.25)
    # before the crossing: the projection's normal (−x); after: the wall's line, facing
    # the current position (gap = 1 − x − r, negative beyond the wall)
    for k in range(4):
        nx, ny, b = rows[k, 0]
        assert (nx, ny) == pytest.approx((-1.0, 0.0))
        assert -b == pytest.approx(1.0 - 0.25)
