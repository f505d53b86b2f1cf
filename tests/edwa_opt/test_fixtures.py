"""Fixtures: the paper's scenes as the text describes them, the classic scene, random scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import (FIXTURES, ConfigurationError, Scenario, StaticObstacle, UnknownNameError,
                      classic, get_fixture, paper_scene_1, paper_scene_2, random_scene)
from edwa_opt.fixtures import (PROGRAM_BOUNDS, PROGRAM_SEED, is_scene_1_like, is_scene_2_like,
                               program_population, program_scene, program_scene_1,
                               program_scene_2, route_thirds)
from edwa_opt.obstacles import BouncingObstacle, LinearObstacle


def _gaps_to(field, point, t=0.0):
    centers = field.positions([t])[0]
    return np.hypot(*(centers - np.asarray(point)).T) - field.radii


@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_every_fixture_is_a_fresh_valid_scenario(name):
    a, b = get_fixture(name), FIXTURES[name]()
    assert isinstance(a, Scenario) and a == b and a is not b
    assert a.name == name
    assert a.description
    # Neither the start nor the goal is covered by an obstacle at t = 0.
    assert np.all(_gaps_to(a.obstacles, a.start[:2]) > 0)
    assert np.all(_gaps_to(a.obstacles, a.goal) > a.goal_tolerance)


@pytest.mark.parametrize("build", [paper_scene_1, paper_scene_2])
def test_paper_scenes_follow_section_4(build):
    s = build()
    assert s.bounds == (0.0, 10.0, 0.0, 10.0)
    assert s.start == (0.0, 0.0, 0.1 * math.pi) and s.start_velocity == (0.0, 0.0)
    assert s.goal == (10.0, 10.0) and s.dt == 0.1
    np.testing.assert_array_equal(s.obstacles.radii, 0.5)
    # Paper runs take 340-399 steps; the cap leaves room.
    assert s.max_steps >= 600
    # Moving obstacles stay in the map and keep off the start and goal over a long run.
    t = np.linspace(0.0, 150.0, 1501)
    moving = s.obstacles.moving_mask
    pos = s.obstacles.positions(t)[:, moving]
    assert np.all((pos >= 0.5 - 1e-9) & (pos <= 9.5 + 1e-9))
    for point in (s.start[:2], s.goal):
        gaps = np.hypot(*(pos - np.asarray(point)).transpose(2, 0, 1)) - 0.5
        assert gaps.min() > 0


def test_scene_1_has_20_obstacles_several_moving_dense_half_way():
    s = paper_scene_1()
    assert len(s.obstacles) == 20
    assert 3 <= int(s.obstacles.moving_mask.sum()) < 20
    # "denser near the half-way of travel": more obstacles whose centre projects onto the
    # middle third of the start-goal diagonal than onto either outer third.
    along = s.obstacles.positions([0.0])[0] @ (np.ones(2) / math.sqrt(2)) / (10 * math.sqrt(2))
    thirds = np.histogram(along, bins=[-1, 1 / 3, 2 / 3, 2])[0]
    assert thirds[1] > thirds[0] and thirds[1] > thirds[2]


def test_scene_2_has_fewer_obstacles_dense_first_half_empty_middle():
    s1, s2 = paper_scene_1(), paper_scene_2()
    assert 0 < len(s2.obstacles) < len(s1.obstacles)
    assert int(s2.obstacles.moving_mask.sum()) >= 2
    along = s2.obstacles.positions([0.0])[0] @ (np.ones(2) / math.sqrt(2)) / (10 * math.sqrt(2))
    assert np.sum(along < 0.5) > np.sum(along >= 0.5)
    # "almost no obstacles in the middle part of the route"
    assert np.sum((along > 0.5) & (along < 0.7)) <= 1


def test_classic_scene_is_the_sample_programs():
    s = classic()
    assert s.start == (0.0, 0.0, math.pi / 2) and s.goal == (10.0, 10.0)
    expected = {(0, 2), (4, 2), (4, 4), (5, 4), (5, 5), (5, 6), (5, 9), (8, 8), (8, 9), (7, 9)}
    assert {tuple(o.center) for o in s.obstacles} == {(float(x), float(y)) for x, y in expected}
    assert all(isinstance(o, StaticObstacle) and o.radius == 0.5 for o in s.obstacles)


def test_unknown_fixture_suggests_the_nearest():
    with pytest.raises(UnknownNameError, match=r"unknown fixture 'paper_scene1'\. Did you mean "
                                               r"'paper_scene_1'\?.*Valid fixtures: classic"):
        get_fixture("paper_scene1")
    with pytest.raises(KeyError):
        get_fixture("nothing-like-it")


# -- random scenes ------------------------------------------------------------------------------

def test_random_scene_is_deterministic_bit_for_bit():
    a = random_scene(7, n_static=12, n_moving=4, radius=(0.2, 0.6))
    b = random_scene(7, n_static=12, n_moving=4, radius=(0.2, 0.6))
    assert a == b
    t = np.linspace(0, 20, 11)
    assert a.obstacles.positions(t).tobytes() == b.obstacles.positions(t).tobytes()
    assert a.to_dict() == b.to_dict()
    c = random_scene(8, n_static=12, n_moving=4, radius=(0.2, 0.6))
    assert c != a


@pytest.mark.parametrize("seed", range(6))
def test_random_scene_keeps_clear_and_respects_min_gap(seed):
    clear, gap = 1.2, 0.4
    s = random_scene(seed, n_static=14, n_moving=5, radius=(0.3, 0.6), clear_radius=clear,
                     min_gap=gap, speed=(0.1, 0.3))
    assert len(s.obstacles) == 19 and int(s.obstacles.moving_mask.sum()) == 5
    assert all(isinstance(o, BouncingObstacle) for o in s.obstacles.obstacles[14:])
    # No disc within clear_radius of the start or goal at t = 0 (so none overlaps the robot).
    assert np.all(_gaps_to(s.obstacles, s.start[:2]) >= clear)
    assert np.all(_gaps_to(s.obstacles, s.goal) >= clear)
    c = s.obstacles.positions([0.0])[0]
    r = s.obstacles.radii
    d = np.hypot(*(c[:, None] - c[None]).transpose(2, 0, 1)) - r[:, None] - r[None]
    np.fill_diagonal(d, np.inf)
    assert d.min() >= gap
    assert np.all((r >= 0.3) & (r <= 0.6))
    speeds = np.hypot(*s.obstacles.velocities([0.0])[0][14:].T)
    assert np.all((speeds >= 0.1) & (speeds <= 0.3))
    # Whole discs inside the map.
    assert np.all(c - r[:, None] >= 0) and np.all(c + r[:, None] <= 10)


def test_random_scene_accepts_numpy_integer_seeds():
    seeds = np.arange(3)
    assert random_scene(seeds[2], n_static=np.int64(5)) == random_scene(2, n_static=5)


def test_random_scene_too_dense_raises():
    with pytest.raises(ValueError, match="could not place 200 obstacles"):
        random_scene(0, n_static=200, max_tries=500)


@pytest.mark.parametrize("kwargs, match", [
    (dict(seed=-1), r"seed must be an integer >= 0"),
    (dict(seed=1.5), r"seed must be an integer"),
    (dict(seed=0, n_static=-2), r"n_static must be an integer >= 0"),
    (dict(seed=0, n_moving=1.0), r"n_moving must be an integer"),
    (dict(seed=0, clear_radius=-1.0), r"clear_radius must be in \[0, inf\)"),
    (dict(seed=0, min_gap=-0.1), r"min_gap must be in \[0, inf\)"),
    (dict(seed=0, radius=0.0), r"radius must be in \(0, inf\)"),
    (dict(seed=0, radius=(0.5, 0.2)), r"radius \(upper\) must be in \[0.5, inf\)"),
    (dict(seed=0, speed=(0.3, 0.1)), r"speed \(upper\) must be in \[0.3, inf\)"),
])
def test_random_scene_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        random_scene(**kwargs)


# -- the classic program's population -------------------------------------------------------------

def _pooled(n_scenes=150, seed=11):
    scenes = program_population(n_scenes, seed)
    centres = np.concatenate([s.obstacles.positions([0.0])[0] for s in scenes])
    vel = np.concatenate([s.obstacles.velocities([0.0])[0] for s in scenes])
    return scenes, centres, vel


def test_program_scene_follows_the_program():
    s = program_scene(3, 4)
    assert s.name == "program_s3_4" and s.bounds == PROGRAM_BOUNDS
    assert s.start == (0.0, 0.0, 0.1 * math.pi) and s.start_velocity == (0.0, 0.0)
    assert s.goal == (10.0, 10.0) and s.goal_tolerance == 0.5 and s.dt == 0.1
    assert len(s.obstacles) == 20
    assert all(isinstance(o, LinearObstacle) for o in s.obstacles)
    np.testing.assert_array_equal(s.obstacles.radii, 0.5)


def test_program_population_distribution():
    # 3000 obstacles: each marginal is tested against its uniform law (Kolmogorov-Smirnov, a
    # fixed seed, so the p-values are fixed numbers; 1e-3 is far below what uniform draws give).
    from scipy import stats

    scenes, centres, vel = _pooled()
    assert centres.shape == (3000, 2)
    assert np.all((centres >= 1.0) & (centres <= 9.0))
    speed = np.hypot(vel[:, 0], vel[:, 1])
    heading = np.mod(np.arctan2(vel[:, 1], vel[:, 0]), 2 * math.pi)
    assert np.all((speed >= 0.0) & (speed <= 0.5))
    for sample, lo, width in ((centres[:, 0], 1.0, 8.0), (centres[:, 1], 1.0, 8.0),
                              (heading, 0.0, 2 * math.pi), (speed, 0.0, 0.5)):
        assert stats.kstest(sample, "uniform", args=(lo, width)).pvalue > 1e-3
        # and the mean within 4 standard errors of the law's
        se = width / math.sqrt(12 * sample.size)
        assert abs(sample.mean() - (lo + width / 2)) < 4 * se
    # Coordinates and speed are drawn independently: correlations near 0 (|r| < 4/√n).
    r = np.corrcoef(np.stack((centres[:, 0], centres[:, 1], speed)))
    assert np.all(np.abs(r[np.triu_indices(3, 1)]) < 4 / math.sqrt(3000))


def test_program_obstacles_move_in_straight_lines_and_leave_the_map():
    s = program_scene(PROGRAM_SEED, 5)
    t = np.array([0.0, 10.0, 300.0])
    pos, vel = s.obstacles.state(t)
    np.testing.assert_allclose(pos[1], pos[0] + 10.0 * vel[0], atol=1e-12)
    np.testing.assert_array_equal(vel[0], vel[2])
    fast = np.hypot(*vel[0].T) > 0.1           # 30 m or more by t = 300 s: off the 12 m map
    xmin, xmax, ymin, ymax = PROGRAM_BOUNDS
    far = pos[2][fast]
    assert fast.any()
    assert np.all((far[:, 0] < xmin) | (far[:, 0] > xmax) | (far[:, 1] < ymin) | (far[:, 1] > ymax))


def test_program_population_is_deterministic_and_spawned_per_scene():
    a, b = program_population(4, 9), program_population(4, 9)
    assert a == b
    t = np.linspace(0, 30, 7)
    assert all(x.obstacles.positions(t).tobytes() == y.obstacles.positions(t).tobytes()
               for x, y in zip(a, b))
    assert program_scene(9, 2) == a[2]                        # each scene reproducible alone
    assert len({tuple(s.obstacles.positions([0.0])[0].ravel()) for s in a}) == 4
    assert program_population(2, 10) != program_population(2, 9)
    # The scene's generator is the index-th child of SeedSequence(seed).
    child = np.random.SeedSequence(9).spawn(3)[2]
    xy = np.random.default_rng(child).uniform(1.0, 9.0, size=(20, 2))
    np.testing.assert_array_equal(a[2].obstacles.positions([0.0])[0], xy)


@pytest.mark.parametrize("kwargs, match", [
    (dict(seed=-1), r"seed must be an integer >= 0"),
    (dict(seed=0, index=1.0), r"index must be an integer"),
    (dict(seed=0, n_obstacles=-1), r"n_obstacles must be an integer >= 0"),
])
def test_program_scene_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        program_scene(**kwargs)


def test_route_thirds_by_hand(make_scenario):
    # On the diagonal at 20 %, 50 % and 90 % of the way; (5.5, 4.5) is 0.71 m off the route
    # (0.21 m from the disc's surface: on it); (8, 2) is 4.2 m off it.
    centres = [(2, 2), (5, 5), (5.5, 4.5), (8, 2), (9, 9)]
    scene = make_scenario(obstacles=[StaticObstacle(c, 0.5) for c in centres])
    assert route_thirds(scene) == (1, 2, 1)
    assert route_thirds(scene, reach=0.1) == (1, 1, 1)


def test_program_scenes_1_and_2_are_the_first_matches_of_the_text():
    population = program_population(40, PROGRAM_SEED)
    first_1 = next(i for i, s in enumerate(population) if is_scene_1_like(s))
    s1 = program_scene_1()
    assert s1.obstacles == population[first_1].obstacles
    first_2 = next(i for i, s in enumerate(population) if is_scene_2_like(s, s1))
    s2 = program_scene_2()
    assert s2.obstacles == population[first_2].obstacles
    assert s1.name == "program_scene_1" and s2.name == "program_scene_2"
    # What the text says, in counts of obstacles on the route by thirds.
    a, b, c = route_thirds(s1)
    assert b > a and b > c
    a2, b2, c2 = route_thirds(s2)
    assert a2 >= 2 and b2 <= 1 and c2 >= 1 and a2 + b2 + c2 < a + b + c
    assert len(s1.obstacles) == len(s2.obstacles) == 20
