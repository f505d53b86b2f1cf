"""Scenarios: validation naming the field, TOML/JSON round-trips, malformed files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from edwa_opt import (FIXTURES, BouncingObstacle, ConfigurationError, ObstacleField, Scenario,
                      ScenarioFileError, StaticObstacle, WaypointObstacle, load_scenario,
                      save_scenario)


@pytest.mark.parametrize("changes, match", [
    (dict(name=""), r"name must be a non-empty string"),
    (dict(name=3), r"name must be a non-empty string"),
    (dict(bounds=(0, 10, 0)), r"bounds must be 4 finite numbers"),
    (dict(bounds="abcd"), r"bounds must be 4 numbers"),
    (dict(bounds=(10, 0, 0, 10)), r"bounds must satisfy xmin < xmax and ymin < ymax"),
    (dict(bounds=(0, 10, 5, 5)), r"bounds must satisfy xmin < xmax and ymin < ymax"),
    (dict(start=(0, 0)), r"start must be 3 finite numbers"),
    (dict(start=(0, 0, math.nan)), r"start must be 3 finite numbers"),
    (dict(goal=(1, 2, 3)), r"goal must be 2 finite numbers"),
    (dict(goal=None), r"goal must be 2 numbers"),
    (dict(start_velocity=(0.0,)), r"start_velocity must be 2 finite numbers"),
    (dict(goal_tolerance=0.0), r"goal_tolerance must be in \(0, inf\)"),
    (dict(goal_tolerance="big"), r"goal_tolerance must be a number"),
    (dict(dt=0.0), r"dt must be in \(0, 10\]"),
    (dict(dt=11.0), r"dt must be in \(0, 10\]"),
    (dict(max_steps=0), r"max_steps must be an integer >= 1"),
    (dict(max_steps=10.5), r"max_steps must be an integer >= 1"),
    (dict(obstacles=[(1, 2)]), r"obstacles\[0\] must be an Obstacle"),
])
def test_bad_scenarios_are_rejected_naming_the_field(make_scenario, changes, match):
    with pytest.raises(ConfigurationError, match=match):
        make_scenario(**changes)


def test_numpy_integers_are_stored_as_plain_ints(make_scenario, tmp_path):
    s = make_scenario(max_steps=np.int64(42))
    assert s.max_steps == 42 and type(s.max_steps) is int
    assert load_scenario(save_scenario(s, tmp_path / "n.toml")) == s
    assert json.dumps(s.to_dict())


def test_scenario_normalises_and_derives(make_scenario):
    s = make_scenario(start=[1, 2, 0.5], goal=[3, 4], start_velocity=[0.2, 0.1],
                      obstacles=[StaticObstacle((5, 5))])
    assert s.start == (1.0, 2.0, 0.5) and s.goal == (3.0, 4.0)
    assert isinstance(s.obstacles, ObstacleField) and len(s.obstacles) == 1
    np.testing.assert_array_equal(s.start_state, [1, 2, 0.5, 0.2, 0.1])
    np.testing.assert_array_equal(s.start_xy, [1, 2])
    np.testing.assert_array_equal(s.goal_xy, [3, 4])
    with pytest.raises(ConfigurationError, match="dt"):
        s.replace(dt=-1.0)
    assert s.replace(max_steps=7).max_steps == 7 and s.max_steps == 500


def _rich_scenario(make_scenario):
    return make_scenario(
        name="rich", description="every obstacle kind, \"quotes\" and ünïcode",
        start=(0.5, 0.25, 0.1 * math.pi), start_velocity=(0.3, -0.2), goal_tolerance=0.25,
        dt=0.05, max_steps=321,
        obstacles=[StaticObstacle((1.0, 2.0), 0.5),
                   BouncingObstacle((5.0, 5.0), (0.1, -0.3), 0.4, (0, 10, 0, 10)),
                   WaypointObstacle([(1, 1), (4, 1), (4, 3)], 0.3, 0.6, 1.5)])


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip_of_every_obstacle_kind(tmp_path, make_scenario, suffix):
    s = _rich_scenario(make_scenario)
    path = save_scenario(s, tmp_path / f"rich{suffix}")
    assert path.exists() and path.stat().st_size > 0
    assert load_scenario(path) == s


@pytest.mark.parametrize("name", sorted(FIXTURES))
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip_of_every_fixture(tmp_path, name, suffix):
    s = FIXTURES[name]()
    back = load_scenario(save_scenario(s, tmp_path / f"{name}{suffix}"))
    assert back == s
    # Same obstacle motion after the round trip, not just equal fields.
    t = np.linspace(0, 30, 7)
    np.testing.assert_array_equal(back.obstacles.positions(t), s.obstacles.positions(t))


def test_dict_round_trip(make_scenario):
    s = _rich_scenario(make_scenario)
    assert Scenario.from_dict(s.to_dict()) == s
    # to_dict is plain data (JSON-serialisable).
    json.dumps(s.to_dict())


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


GOOD_TOML = """
name = "ok"
bounds = [0, 10, 0, 10]
start = [0, 0, 0]
goal = [10, 10]
"""


@pytest.mark.parametrize("filename, text, match", [
    ("bad.toml", "name = \"x\"\nbounds = [0, 10", r"bad\.toml: not valid TOML"),
    ("bad.json", "{\"name\": \"x\",", r"bad\.json: not valid JSON"),
    ("missing.toml", "name = \"x\"\nbounds = [0, 10, 0, 10]\nstart = [0, 0, 0]\n",
     r"missing\.toml: missing field\(s\) \['goal'\]"),
    ("unknown.toml", GOOD_TOML + "speed_limit = 3\n",
     r"unknown\.toml: unknown field\(s\) \['speed_limit'\]"),
    ("badfield.toml", GOOD_TOML.replace("[10, 10]", "[10, \"far\"]"),
     r"badfield\.toml: goal must be 2 numbers"),
    ("badstep.toml", GOOD_TOML + "max_steps = -3\n",
     r"badstep\.toml: max_steps must be an integer >= 1"),
    ("badobs.toml", GOOD_TOML + "[[obstacles]]\nkind = \"static\"\ncenter = [1, 2]\nradius = -1\n",
     r"badobs\.toml: field 'obstacles\[0\]': radius must be in \(0, 1e\+06\]"),
    ("badkind.toml", GOOD_TOML + "[[obstacles]]\nkind = \"ghost\"\ncenter = [1, 2]\n",
     r"badkind\.toml: field 'obstacles\[0\]': obstacle kind must be one of"),
    ("obsfield.toml", GOOD_TOML + "[[obstacles]]\ncenter = [1, 2]\nsize = 3\n",
     r"obsfield\.toml: field 'obstacles\[0\]': unknown field\(s\) \['size'\]"),
    ("obslist.json", json.dumps({"name": "x", "bounds": [0, 10, 0, 10], "start": [0, 0, 0],
                                 "goal": [1, 1], "obstacles": {"center": [1, 1]}}),
     r"obslist\.json: field 'obstacles' must be a list of tables"),
    ("array.json", "[1, 2, 3]", r"array\.json: expected a table of scenario fields"),
])
def test_malformed_files_name_the_file_and_the_field(tmp_path, filename, text, match):
    path = _write(tmp_path, filename, text)
    with pytest.raises(ScenarioFileError, match=match):
        load_scenario(path)


def test_good_minimal_file_loads_with_defaults(tmp_path):
    s = load_scenario(_write(tmp_path, "ok.toml", GOOD_TOML))
    assert s.name == "ok" and s.dt == 0.1 and len(s.obstacles) == 0
    assert s.start_velocity == (0.0, 0.0)


def test_missing_file_and_bad_suffix(tmp_path, make_scenario):
    with pytest.raises(ScenarioFileError, match=r"nowhere\.toml: cannot read"):
        load_scenario(tmp_path / "nowhere.toml")
    with pytest.raises(ScenarioFileError, match=r"scene\.yaml: scenario files must end in"):
        load_scenario(_write(tmp_path, "scene.yaml", "name: x"))
    with pytest.raises(ScenarioFileError, match=r"scene\.txt: scenario files must end in"):
        save_scenario(make_scenario(), tmp_path / "scene.txt")


def test_scenario_file_error_is_a_value_error(tmp_path):
    with pytest.raises(ValueError):
        load_scenario(_write(tmp_path, "bad.json", "{"))


def test_a_file_with_a_sudden_obstacle_loads_in_a_fresh_interpreter(tmp_path):
    # The "sudden" kind is registered by `import edwa_opt`, not only by its own module.
    import subprocess
    import sys

    from edwa_opt import Scenario, SuddenObstacle, save_scenario

    path = save_scenario(Scenario(name="s", bounds=(0, 10, 0, 10), start=(0, 0, 0), goal=(9, 9),
                                  obstacles=[SuddenObstacle((5, 5), (5, 1), 0.5, 2.0, 0.2)]),
                         tmp_path / "s.toml")
    code = ("from edwa_opt import load_scenario; s = load_scenario(%r); "
            "print(type(s.obstacles[0]).__name__)" % str(path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "SuddenObstacle"


# -- walls -------------------------------------------------------------------------------------
def test_walls_round_trip_through_toml_and_json(make_scenario, tmp_path):
    from formulations.walls import map_bounds_walls

    walls = np.concatenate((map_bounds_walls(0, 10, 0, 10), [[[2.0, 1.0], [2.0, 4.5]]]))
    s = make_scenario(walls=walls)
    assert len(s.walls) == 5 and s.walls[4] == ((2.0, 1.0), (2.0, 4.5))
    np.testing.assert_array_equal(s.wall_array, walls)
    for suffix in (".toml", ".json"):
        back = load_scenario(save_scenario(s, tmp_path / f"w{suffix}"))
        assert back == s
        np.testing.assert_array_equal(back.wall_array, walls)


def test_scenes_without_walls_keep_their_files(make_scenario):
    s = make_scenario()
    assert s.walls == () and s.wall_array.shape == (0, 2, 2) and "walls" not in s.to_dict()


@pytest.mark.parametrize("walls, match", [
    ([[0, 0, 1]], r"walls: walls must have shape \(N, 2, 2\)"),
    ([[[1, 1], [1, 1]]], r"walls: walls \[0\] have zero length"),
    ([[[0, 0], [math.inf, 1]]], r"walls: walls must have finite coordinates"),
    ("ab", r"walls:"),
])
def test_bad_walls_are_rejected_naming_the_field(make_scenario, walls, match):
    with pytest.raises(ConfigurationError, match=match):
        make_scenario(walls=walls)


def test_bounds_as_walls_adds_the_map_edges_and_round_trips(make_scenario, tmp_path):
    from formulations.walls import map_bounds_walls

    inner = [[[2.0, 1.0], [2.0, 4.5]]]
    s = make_scenario(walls=inner, bounds_as_walls=True)
    assert len(s.walls) == 1 and s.has_walls                       # stored as the flag
    np.testing.assert_array_equal(s.wall_array,
                                  np.concatenate((inner, map_bounds_walls(*s.bounds))))
    assert s.to_dict()["bounds_as_walls"] is True and len(s.to_dict()["walls"]) == 1
    for suffix in (".toml", ".json"):
        back = load_scenario(save_scenario(s, tmp_path / f"b{suffix}"))
        assert back == s
    plain = make_scenario()
    assert not plain.has_walls and "bounds_as_walls" not in plain.to_dict()
    with pytest.raises(ConfigurationError, match="bounds_as_walls must be True or False"):
        make_scenario(bounds_as_walls="yes")


def test_bounds_as_walls_reach_the_planner_and_the_collision_check(make_scenario):
    from edwa_opt.simulator import observe, simulate
    from tests.conftest import ScriptedPlanner

    s = make_scenario(bounds_as_walls=True, start=(5.0, 5.0, math.pi), goal=(9.0, 9.0))
    assert observe(s, s.start_state, 0.0).n_walls == 4
    assert observe(s.replace(bounds_as_walls=False), s.start_state, 0.0).n_walls == 0
    # driving straight out of the map (-x): a wall contact with the flag, free without it
    log = simulate(ScriptedPlanner([[0.5, 0.0]], dt=s.dt), s, max_steps=400)
    assert log.outcome == "collision" and "wall" in log.message
    assert log.states[-1][0] < 1.0
    free = simulate(ScriptedPlanner([[0.5, 0.0]], dt=s.dt), s.replace(bounds_as_walls=False),
                    max_steps=400)
    assert free.outcome != "collision"


def test_bad_walls_in_a_file_name_the_file(make_scenario, tmp_path):
    path = tmp_path / "bad.json"
    data = make_scenario().to_dict()
    data["walls"] = [[[0, 0], [0, 0]]]
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioFileError, match=r"bad.json: walls: .*zero length"):
        load_scenario(path)


# -- issue 15: the workspace limit, blocked start or goal, file encodings ----------------------

@pytest.mark.parametrize("changes, field", [
    (dict(start=(1e155, 0.0, 0.0)), "start"),
    (dict(goal=(0.0, -2e6)), "goal"),
    (dict(bounds=(0.0, 1e7, 0.0, 10.0)), "bounds"),
    (dict(start_velocity=(1e300, 0.0)), "start_velocity"),
])
def test_coordinates_beyond_the_workspace_limit_are_rejected(make_scenario, changes, field):
    with pytest.raises(ConfigurationError, match=rf"{field} must be finite with \|value\| <= "
                                                 r"1e\+06 \(the workspace limit\)"):
        make_scenario(**changes)


def test_start_inside_an_obstacle_is_rejected(make_scenario):
    with pytest.raises(ConfigurationError, match=r"start \(0\.0, 0\.0\) lies inside "
                                                 r"obstacles\[1\].*allow_blocked=True"):
        make_scenario(obstacles=[StaticObstacle((5, 5), 0.5), StaticObstacle((0.2, 0.1), 0.5)])


def test_goal_inside_a_static_obstacle_is_rejected_or_warned_when_allowed(make_scenario):
    blocking = [StaticObstacle((9.8, 10.0), 0.5)]
    with pytest.raises(ConfigurationError, match=r"goal \(10\.0, 10\.0\) lies inside obstacles"):
        make_scenario(obstacles=blocking)
    with pytest.warns(UserWarning, match=r"goal .* lies inside obstacles\[0\]"):
        scene = make_scenario(obstacles=blocking, allow_blocked=True)
    assert scene.allow_blocked and scene.to_dict()["allow_blocked"] is True
    # a moving disc that covers the goal at t = 0 moves on: not an error
    moving = BouncingObstacle((10.0, 9.8), (0.1, 0.0), 0.5, (-1, 11, -1, 11))
    assert len(make_scenario(obstacles=[moving]).obstacles) == 1


def test_a_disc_that_only_comes_near_is_not_blocking(make_scenario):
    scene = make_scenario(obstacles=[StaticObstacle((0.0, 0.5 + 1e-9), 0.5)])
    assert len(scene.obstacles) == 1 and "allow_blocked" not in scene.to_dict()


def test_every_fixture_passes_the_blocked_check():
    for name, factory in FIXTURES.items():
        assert not factory().allow_blocked, name


def test_non_utf8_scenario_file_is_a_scenario_file_error(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes('{"name": "caf\xe9"}'.encode("latin-1"))
    with pytest.raises(ScenarioFileError, match=r"latin1\.json: not UTF-8 text"):
        load_scenario(path)


def test_infinite_numbers_in_a_file_name_the_field(tmp_path):
    data = FIXTURES["classic"]().to_dict()
    data["obstacles"][0]["radius"] = 1e400  # JSON reads it as inf
    path = tmp_path / "inf.json"
    path.write_text(json.dumps(data).replace("Infinity", "1e400"))
    with pytest.raises(ScenarioFileError, match=r"inf\.json: field 'obstacles\[0\]': radius"):
        load_scenario(path)
