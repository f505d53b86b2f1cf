"""Recovery wrapper: pass-through when progressing, escapes a cup it is otherwise stuck in,
backs up only when it may, and never leaves V_c ∩ V_d."""

from __future__ import annotations

import numpy as np
import pytest

from edwa_opt import (ConfigurationError, RobotLimits, Scenario, StaticObstacle, get_fixture,
                      make_planner, simulate)
from edwa_opt.recovery import RecoveryConfig, RecoveryPlanner
from edwa_opt.stuck import StuckCriterion

STUCK = StuckCriterion(window=20.0)


def _robot(v_min):
    return RobotLimits(v_min=v_min, v_max=0.5, omega_max=1.5, linear_accel=1.0,
                       angular_accel=3.0, radius=0.2)


def _cup(deep: bool, goal=(4.0, 1.5)) -> Scenario:
    """Small discs in front of and beside the robot (and, when deep, beside it further back):
    open only behind."""
    cup = [(0.55, 0.0), (0.55, 0.35), (0.55, -0.35), (0.2, 0.5), (0.2, -0.5)]
    if deep:
        cup += [(-0.15, 0.5), (-0.15, -0.5), (-0.5, 0.5), (-0.5, -0.5)]
    return Scenario("cup", (-4, 6, -4, 5), (0.0, 0.0, 0.0), goal,
                    obstacles=[StaticObstacle(c, 0.1) for c in cup], max_steps=1200,
                    goal_tolerance=0.3)


@pytest.mark.parametrize("name", ["dwa", "edwa"])
def test_nosed_into_a_cup_recovery_escapes_and_the_bare_planner_is_stuck(name):
    robot, scene = _robot(0.0), _cup(deep=False)
    bare = simulate(make_planner(name, robot=robot, preset="printed-values"), scene, robot,
                    stuck=STUCK)
    assert bare.outcome == "stuck"
    wrapped = RecoveryPlanner(make_planner(name, robot=robot, preset="printed-values"))
    log = simulate(wrapped, scene, robot, stuck=STUCK)
    assert log.outcome == "goal" and wrapped.history[0][1] == "rotate"
    assert "recovery" in log.statuses and log.n_violations == 0    # inside V_c ∩ V_d


def test_a_reversing_robot_backs_out_of_a_deep_cup():
    robot, scene = _robot(-0.3), _cup(deep=True)
    config = RecoveryConfig(behaviours=("back_up", "rotate", "wait", "replan"),
                            backup_distance=0.6, max_cycles=1)
    wrapped = RecoveryPlanner(make_planner("dwa", robot=robot, preset="printed-values"), config)
    log = simulate(wrapped, scene, robot, stuck=STUCK)
    assert wrapped.history[0][1] == "back_up" and log.n_violations == 0
    assert log.recoveries == tuple(wrapped.history)     # the log says what ran, and when
    backing = np.array([s == "recovery" for s in log.statuses])
    # it drove backwards (v < 0, straight) out of the cup, clear of every disc
    first = np.flatnonzero(backing)[0]
    assert np.all(log.commands[first:first + 5, 0] < 0)
    assert log.states[:, 0].min() < -0.5 and log.clearance.min() > 0.0
    bare = simulate(make_planner("dwa", robot=robot, preset="printed-values"), scene, robot,
                    stuck=STUCK)
    assert bare.outcome == "stuck" and bare.states[:, 0].min() > -0.05


def test_back_up_is_skipped_when_the_robot_cannot_reverse_or_the_way_back_is_blocked():
    scene = _cup(deep=True)
    blocked = scene.replace(obstacles=list(scene.obstacles) + [StaticObstacle((-0.45, 0.0), 0.1)])
    config = RecoveryConfig(behaviours=("back_up", "wait"), max_cycles=1, wait_time=1.0)
    for robot, sc in ((_robot(0.0), scene), (_robot(-0.3), blocked)):
        wrapped = RecoveryPlanner(make_planner("dwa", robot=robot, preset="printed-values"),
                                  config)
        log = simulate(wrapped, sc, robot, max_steps=200)
        assert [b for _, b in wrapped.history] == ["back_up", "wait"]
        rec = np.array([s == "recovery" for s in log.statuses])
        assert np.all(log.commands[rec, 0] >= -1e-12)              # it never reversed
        assert log.clearance.min() > 0


def test_commands_are_passed_through_unchanged_while_progressing():
    scene = get_fixture("paper_scene_1")
    bare = simulate(make_planner("dwa", recovery=False), scene)
    wrapped = RecoveryPlanner(make_planner("dwa", recovery=False))
    log = simulate(wrapped, scene)
    assert bare.outcome == log.outcome == "goal" and wrapped.history == []
    np.testing.assert_array_equal(log.commands, bare.commands)
    assert log.statuses == bare.statuses


def test_wait_and_replan_report_what_ran():
    class Still:
        """A planner that stands still and counts its resets."""
        name, dt, robot, resets = "still", 0.1, _robot(0.0), 0

        def reset(self, observation=None):
            Still.resets += 1

        def plan(self, observation):
            from edwa_opt.protocol import PlanResult, PlanStatus
            return PlanResult(command=(0.0, 0.0), status=PlanStatus.OK)

    config = RecoveryConfig(behaviours=("wait", "replan"), wait_time=0.5, max_cycles=2,
                            trigger=StuckCriterion(window=1.0))
    wrapped = RecoveryPlanner(Still(), config)
    log = simulate(wrapped, _cup(deep=False), max_steps=100)
    assert [b for _, b in wrapped.history] == ["wait", "replan", "wait", "replan"]
    assert Still.resets == 1 + 2                                  # the episode's and 2 replans
    assert log.statuses.count("recovery") == 2 * 5                # 2 waits of 0.5 s


@pytest.mark.parametrize("kwargs, match", [
    (dict(behaviours=("spin",)), "behaviours must be"),
    (dict(behaviours=()), "behaviours must be"),
    (dict(behaviours=("wait", "wait")), "behaviours must be"),
    (dict(trigger=3.0), "trigger must be a StuckCriterion"),
    (dict(rotate_angle=7.0), "rotate_angle"),
    (dict(backup_speed=0.0), "backup_speed"),
    (dict(max_cycles=0), "max_cycles"),
    (dict(standstill_time=0.0), "standstill_time must be in"),
    (dict(standstill_time=3.5), "standstill_time must be at most trigger.window"),
    (dict(standstill_time=2.0, trigger=StuckCriterion(window=1.5)), "at most trigger.window"),
    (dict(rotate_clearance=-1.0), "rotate_clearance"),
])
def test_bad_configs_name_the_field(kwargs, match):
    with pytest.raises(ConfigurationError, match=match):
        RecoveryConfig(**kwargs)


def test_make_planner_wraps_in_recovery_when_asked():
    from edwa_opt import make_planner
    from edwa_opt.errors import ConfigurationError
    from edwa_opt.recovery import RecoveryConfig, RecoveryPlanner

    assert not isinstance(make_planner("dwa", recovery=False), RecoveryPlanner)
    assert not isinstance(make_planner("dwa", preset="printed-values"), RecoveryPlanner)
    wrapped = make_planner("edwa-error", recovery=True, horizon_steps=20)
    assert isinstance(wrapped, RecoveryPlanner) and wrapped.name == "edwa-error+recovery"
    assert wrapped.inner.config.search.horizon_steps == 20
    cfg = RecoveryConfig(behaviours=("rotate", "wait"))
    assert make_planner("dwa", recovery=cfg).recovery is cfg
    import pytest
    with pytest.raises(ConfigurationError, match="recovery"):
        make_planner("dwa", recovery="yes")


class _Circler:
    """Drives a circle of period 10 s: every 3 s window moves the robot ~1.3 m (the trigger
    never fires), but every 10 s it is back where it was (the simulator's criterion fires)."""
    name, dt, robot = "circler", 0.1, _robot(0.0)

    def reset(self, observation=None):
        pass

    def plan(self, observation):
        from edwa_opt.protocol import PlanResult, PlanStatus
        return PlanResult(command=(0.5, 2 * np.pi / 10), status=PlanStatus.OK)


_OPEN = Scenario("open", (-20, 20, -20, 20), (0.0, 0.0, 0.0), (10.0, 0.0), max_steps=400)
_DEADLINE = StuckCriterion(window=10.0, displacement=0.25, progress=0.1)


def test_no_episode_ends_stuck_before_its_recovery_was_started():
    # without a deadline the trigger never sees the loop and the episode ends stuck untried
    alone = RecoveryPlanner(_Circler(), RecoveryConfig(behaviours=("wait",)))
    log = simulate(alone, _OPEN, stuck=_DEADLINE)
    assert log.outcome == "stuck" and log.recoveries == () and alone.history == []
    # with the simulator's criterion as its deadline the wrapper acts before it fires
    guarded = RecoveryPlanner(_Circler(), RecoveryConfig(behaviours=("wait",),
                                                         deadline=_DEADLINE))
    log = simulate(guarded, _OPEN, stuck=_DEADLINE)
    assert log.recoveries and log.recoveries[0][0] < log.times[-1]
    assert log.recoveries == tuple(guarded.history)
    started = [i for i, s in enumerate(log.statuses) if s == "recovery"]
    assert started and log.times[started[0]] == pytest.approx(log.recoveries[0][0])


@pytest.mark.parametrize("trigger, deadline", [(3.0, 10.0), (5.0, 10.0), (4.0, 20.0)])
def test_the_trigger_must_fire_well_before_the_deadline(trigger, deadline):
    RecoveryConfig(trigger=StuckCriterion(window=trigger), deadline=StuckCriterion(deadline))
    with pytest.raises(ConfigurationError, match="trigger.window must be at most half"):
        RecoveryConfig(trigger=StuckCriterion(window=trigger),
                       deadline=StuckCriterion(window=1.9 * trigger))


def test_the_robust_presets_recovery_has_the_simulations_stuck_criterion_as_deadline():
    from edwa_opt import get_preset
    p = get_preset("robust")
    assert p.recovery.deadline == p.simulation.stuck is not None
    assert p.recovery.trigger.window <= p.simulation.stuck.window / 2
    wrapped = make_planner("dwa")                        # the library default: robust
    assert isinstance(wrapped, RecoveryPlanner) and wrapped.recovery == p.recovery
    # recovery=True under a preset without one: the default config, the preset's deadline
    assert make_planner("dwa", preset="paper", recovery=True).recovery == RecoveryConfig()
    assert not isinstance(make_planner("dwa", preset="paper"), RecoveryPlanner)


def test_the_wrapper_is_transparent_and_its_configuration_round_trips():
    import json

    from edwa_opt import check_planner, make_planner_from_config, resolved_config
    wrapped = make_planner("edwa-error", horizon_steps=20)
    assert wrapped.config is wrapped.inner.config and wrapped.preset == "robust"
    data = json.loads(json.dumps(resolved_config(wrapped)))
    assert data["planner"] == "edwa-error" and data["recovery"]["deadline"]["window"] == 20.0
    again = make_planner_from_config(data)
    assert isinstance(again, RecoveryPlanner) and again.recovery == wrapped.recovery
    assert resolved_config(again) == data
    # a bare planner's file has no recovery entry and rebuilds bare, whatever its preset
    bare = resolved_config(make_planner("dwa", recovery=False))
    assert "recovery" not in bare and not isinstance(make_planner_from_config(bare),
                                                     RecoveryPlanner)
    for name in ("dwa", "edwa-error", "goal-seeking"):
        assert check_planner(make_planner(name)).planner == f"{name}+recovery"


def test_back_up_keeps_clear_of_the_observations_walls():
    from edwa_opt.protocol import Observation
    robot = _robot(-0.3)
    wrapped = RecoveryPlanner(make_planner("dwa", robot=robot, preset="printed-values"))
    obs = dict(state=(0.0, 0.0, 0.0, 0.0, 0.0), goal=(4.0, 0.0), start=(0.0, 0.0))
    assert wrapped._backwards_clear(Observation(**obs), 0.1, 0.3)
    wall = np.array([[[-0.4, -1.0], [-0.4, 1.0]]])      # 0.4 m behind, the robot's radius 0.2
    assert not wrapped._backwards_clear(Observation(**obs, walls=wall), 0.1, 0.3)


def test_an_orbit_without_progress_is_caught_by_half_the_deadline():
    """A 5 s orbit: every 3 s window moves ~0.8 m (no standstill for the trigger), but the
    deadline's criterion at half its window (10 s) sees no net motion and starts a recovery
    10 s before the simulator would end the episode."""
    class Orbiter(_Circler):
        def plan(self, observation):
            from edwa_opt.protocol import PlanResult, PlanStatus
            return PlanResult(command=(0.5, 2 * np.pi / 5), status=PlanStatus.OK)

    deadline = StuckCriterion(window=20.0, displacement=0.25, progress=0.1)
    wrapped = RecoveryPlanner(Orbiter(), RecoveryConfig(behaviours=("wait",), max_cycles=1,
                                                        deadline=deadline))
    log = simulate(wrapped, _OPEN, stuck=deadline)
    assert log.recoveries[0][1] == "wait"
    assert 10.0 <= log.recoveries[0][0] <= 10.0 + 0.2      # half of the 20 s window


# ---------------------------------------------------------------- standstill trigger, rotate side
def test_a_standstill_starts_a_recovery_sooner_than_the_progress_window():
    """The issue's standstill: a reversing robot under the affine velocity rule stops on
    paper_scene_1 (status standstill from then on). With standstill_time = 1 s the recovery
    starts at the 10th consecutive standstill step; with the progress trigger alone (3 s of no
    progress) later."""
    from edwa_opt.presets import get_preset

    robot = get_preset("printed-values").robot.replace(v_min=-0.5)
    firsts = {}
    for still in (1.0, None):
        wrapped = RecoveryPlanner(make_planner("dwa", robot, "printed-values"),
                                  RecoveryConfig(standstill_time=still, max_cycles=1))
        log = simulate(wrapped, get_fixture("paper_scene_1"), max_steps=110)
        s = log.statuses
        k = s.index("standstill")
        firsts[still] = s.index("recovery")
        assert all(x == "standstill" for x in s[k:firsts[still]])
    assert firsts[1.0] == k + 9       # steps k … k+8 standstill, the 10th starts the rotate
    assert firsts[None] > firsts[1.0]


class _Resting:
    """An inner planner whose optimum is always to stop, as hard as V_c ∩ V_d allows (a
    standstill by the protocol once at rest)."""

    name, dt = "resting", 0.1

    def __init__(self, robot):
        self.robot = robot

    def reset(self, observation=None):
        pass

    def plan(self, observation):
        from edwa_opt.protocol import PlanResult, PlanStatus, mark_standstill
        from formulations.window import clip_to_window

        cmd = clip_to_window((0.0, 0.0), *observation.velocity, self.robot, self.dt)
        return mark_standstill(PlanResult(command=cmd, status=PlanStatus.OK,
                                          trajectory=observation.pose[None]), observation)


def _rotate_once(discs, clearance):
    from formulations.ray_casting import ray_cast_circles

    robot = _robot(0.0)
    scene = Scenario("pocket", (-4, 6, -4, 5), (0.0, 0.0, 0.0), (4.0, 0.0),
                     obstacles=[StaticObstacle(c, 0.1) for c in discs], max_steps=60,
                     goal_tolerance=0.3)
    config = RecoveryConfig(behaviours=("rotate",), max_cycles=1, rotate_clearance=clearance,
                            trigger=StuckCriterion(window=1.0))
    wrapped = RecoveryPlanner(_Resting(robot), config)
    log = simulate(wrapped, scene, robot)
    assert wrapped.history[0][1] == "rotate" and log.n_violations == 0
    heading = float(log.states[-1, 2])
    # the free straight path ahead, by ray casting against the discs grown by the robot's
    # radius and the margin (independent of the wrapper's closed-form arc clearance)
    free = ray_cast_circles(log.states[-1, :2], [[np.cos(heading), np.sin(heading)]],
                            np.array(discs), np.full(len(discs), 0.1 + robot.radius
                                                     + config.backup_margin))[0]
    return heading, free


def test_rotate_turns_to_the_side_that_faces_a_clear_path():
    # discs ahead and on the left (the goal's side, err = 0 -> counter-clockwise): open to
    # the right
    discs = [(0.55, y) for y in (-0.3, 0.0, 0.3)] + [(x, 0.55) for x in (-0.6, -0.3, 0.0, 0.3)]
    heading, free = _rotate_once(discs, clearance=1.0)
    assert heading == pytest.approx(-np.pi / 2, abs=0.1) and free >= 1.0
    heading, free = _rotate_once(discs, clearance=0.0)        # the plain quarter turn
    assert heading == pytest.approx(np.pi / 2, abs=0.1) and free < 1.0


def test_rotate_turns_on_until_a_dead_end_is_behind():
    # a cup open only behind: both quarter turns face a disc, the rotate goes on
    discs = [(0.55, y) for y in (-0.3, 0.0, 0.3)] + [(x, s * 0.55) for x in (-0.6, -0.3, 0.0, 0.3)
                                                     for s in (-1, 1)]
    heading, free = _rotate_once(discs, clearance=1.0)
    assert free >= 1.0 and abs(np.cos(heading)) > 0.5 and np.cos(heading) < 0


# ---------------------------------------------------------------- a robot wedged below the margin
# Two discs of radius 0.3 touching at (x_c, 0), the robot's disc (radius 0.2) at the origin
# facing the cusp, 0.02 m from both: closer than the 0.05 m backup_margin.
_WEDGE_GAP = 0.02
_XC = float(np.sqrt((0.3 + 0.2 + _WEDGE_GAP) ** 2 - 0.3 ** 2))
_CUSP = [(_XC, 0.3), (_XC, -0.3)]


def _wedged(config, robot, discs=_CUSP, heading=0.0, steps=120):
    scene = Scenario("wedge", (-4, 6, -4, 5), (0.0, 0.0, heading), (4.0, 0.0),
                     obstacles=[StaticObstacle(c, 0.3) for c in discs], max_steps=steps,
                     goal_tolerance=0.3)
    wrapped = RecoveryPlanner(_Resting(robot), config)
    log = simulate(wrapped, scene, robot)
    assert log.clearance[0] == pytest.approx(_WEDGE_GAP, abs=1e-9) and log.n_violations == 0
    return wrapped, log


def test_a_wedged_robot_turns_out_of_a_cusp_and_drives_on_along_the_clear_heading():
    """Every path ahead first gets closer to a disc, so no heading is clear by the 0.05 m
    margin; a path that never brings the robot closer than its 0.02 m now is allowed. The
    rotate turns (counter-clockwise, the goal's side) until the heading u points away from
    both centres c (u·c ≤ 0, the closed-form condition for the gap not to shrink), then drives
    ``drive_on_heading`` straight along it."""
    config = RecoveryConfig(behaviours=("rotate",), max_cycles=1, rotate_clearance=1.0,
                            drive_on_heading=0.3)
    wrapped, log = _wedged(config, _robot(0.0))
    assert [b for _, b in wrapped.history] == ["rotate"]
    rec = np.flatnonzero([s == "recovery" for s in log.statuses])
    driving = rec[log.commands[rec, 0] > 0]
    assert driving.size                                       # it drove, not only turned
    for heading in (log.states[driving[0], 2], log.states[-1, 2]):
        u = np.array([np.cos(heading), np.sin(heading)])
        assert np.all(np.array(_CUSP) @ u <= 1e-6)             # facing away from both discs
    xy = log.states[-1, :2]
    assert 0.3 <= float(np.hypot(*xy)) <= 0.33                 # 0.3 m, plus braking
    # straight on (the turn's last braking ω dies out in its first steps)
    assert float(np.arctan2(xy[1], xy[0])) == pytest.approx(log.states[-1, 2], abs=0.05)
    _never_closer(log)
    gap = np.hypot(*(np.array(_CUSP) - xy).T).min() - 0.5
    assert log.clearance[-1] == pytest.approx(gap, abs=1e-9) and gap > 0.15   # out of it


def _never_closer(log):
    """The true gap at every logged position, in closed form: never below the 0.02 m the
    robot started with."""
    d = np.hypot(*(log.states[:, None, :2] - np.array(_CUSP)[None]).transpose(2, 0, 1))
    assert (d - 0.5).min() >= _WEDGE_GAP - 1e-9


def test_without_drive_on_heading_the_rotate_only_turns():
    config = RecoveryConfig(behaviours=("rotate",), max_cycles=1, rotate_clearance=1.0,
                            drive_on_heading=0.0)
    wrapped, log = _wedged(config, _robot(0.0))
    assert wrapped.history and np.abs(log.states[:, :2]).max() < 1e-12
    heading = float(log.states[-1, 2])
    assert np.all(np.array(_CUSP) @ [np.cos(heading), np.sin(heading)] <= 1e-6)


@pytest.mark.parametrize("behind", [False, True])
def test_a_wedged_robot_backs_out_only_along_a_path_that_gets_no_closer(behind):
    """Backing away from the cusp (the discs ahead) increases the gap from 0.02 m: allowed
    below the margin, 0.3 m straight back. With the cusp behind it (heading π, the same
    discs), backing up would close the gap: skipped, the robot does not move."""
    robot = _robot(-0.3)
    config = RecoveryConfig(behaviours=("back_up",), max_cycles=1, backup_distance=0.3)
    wrapped, log = _wedged(config, robot, heading=np.pi if behind else 0.0, steps=80)
    assert [b for _, b in wrapped.history] == ["back_up"]
    if behind:
        assert np.abs(log.states[:, :2]).max() < 1e-12
        assert np.all(log.commands[:, 0] >= -1e-12)
    else:
        x = log.states[-1, 0]
        assert -0.33 <= x <= -0.3 and abs(log.states[-1, 1]) < 1e-9
        # straight back: the gap is |c − (x, 0)| − 0.5 in closed form, never below 0.02 m
        gap = np.hypot(*(np.array(_CUSP) - [x, 0.0]).T).min() - 0.5
        assert log.clearance[-1] == pytest.approx(gap, abs=1e-9)
        _never_closer(log)


def test_drive_on_heading_is_validated():
    with pytest.raises(ConfigurationError, match="drive_on_heading"):
        RecoveryConfig(drive_on_heading=-0.1)


def test_a_robot_with_room_is_left_to_the_planner_after_the_turn():
    """The same cusp 0.1 m further ahead (a gap of |(x_c + 0.1, 0.3)| − 0.5 ≈ 0.104 m, above the
    0.05 m margin): the rotate turns to a clear heading and hands back without driving on (the
    robot has not moved)."""
    robot = _robot(0.0)
    discs = [(x + 0.1, y) for x, y in _CUSP]
    scene = Scenario("room", (-4, 6, -4, 5), (0.0, 0.0, 0.0), (4.0, 0.0),
                     obstacles=[StaticObstacle(c, 0.3) for c in discs], max_steps=120,
                     goal_tolerance=0.3)
    wrapped = RecoveryPlanner(_Resting(robot), RecoveryConfig(behaviours=("rotate",),
                                                              max_cycles=1))
    log = simulate(wrapped, scene, robot)
    gap = float(np.hypot(_XC + 0.1, 0.3)) - 0.5
    assert gap > 0.05 and log.clearance[0] == pytest.approx(gap, abs=1e-9)
    assert wrapped.history and np.abs(log.states[:, :2]).max() < 1e-12
    heading = float(log.states[-1, 2])
    assert abs(heading) > 1.0                                  # it did turn away
