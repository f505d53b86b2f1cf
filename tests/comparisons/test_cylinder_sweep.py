"""The cylinder-field family of the sweep (issue 12 item 7)."""

from __future__ import annotations

import csv

import pytest

from comparisons.sweep import (CYLINDER_COLUMNS, CylinderSweepConfig, run_cylinder_sweep,
                               summarise_cylinder_rows)
from edwa_opt.cylinder_fields import traversal_score
from edwa_opt.errors import ConfigurationError


def test_config_validates_and_gives_every_planner_the_forward_velocity_rule():
    c = CylinderSweepConfig(planners=("dwa", "nmpc"), n_fields=2,
                            options={"dwa": {"horizon_steps": 20}})
    assert c.options["dwa"] == {"velocity_rule": "forward", "horizon_steps": 20}
    assert c.options["nmpc"] == {"velocity_rule": "forward"}
    assert c.robot().v_min == -0.2 and c.robot().radius == c.cylinders.robot_radius
    assert len(c.tasks()) == 2 * 2 * 2
    with pytest.raises(ConfigurationError, match="modes"):
        CylinderSweepConfig(modes=("teleport",))
    with pytest.raises(ConfigurationError, match="unknown option"):
        CylinderSweepConfig(planners=("dwa",), options={"dwa": {"alhpa": 1}})
    from edwa_opt.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="robust"):
        CylinderSweepConfig(preset="robustt")
    with pytest.raises(ConfigurationError, match="lookahead"):
        CylinderSweepConfig(lookahead=0.0)
    with pytest.raises(ConfigurationError, match="clearance_weight"):
        CylinderSweepConfig(clearance_weight=-0.5)
    with pytest.raises(ConfigurationError, match="preferred_clearance"):
        CylinderSweepConfig(preferred_clearance=0.0)
    with pytest.raises(ConfigurationError, match="goal_distance"):
        CylinderSweepConfig(goal_distance="far")
    with pytest.raises(ConfigurationError, match="min_lookahead"):
        CylinderSweepConfig(lookahead=1.0, lookahead_time=3.0, min_lookahead=1.2)
    with pytest.raises(ConfigurationError, match="lookahead_time"):
        CylinderSweepConfig(lookahead_time=-1.0)


def test_the_family_runs_the_default_preset_with_one_recovery_wrapper():
    """What a user runs: the library's default preset; the recovery wraps the path follower
    (so re-planning re-plans the global path) and nothing inside it is wrapped again."""
    from comparisons.sweep import CYLINDER_PRESET, cylinder_planner
    from edwa_opt.cylinder_fields import passage_grid
    from edwa_opt.navigation import PathFollowingPlanner
    from edwa_opt.presets import DEFAULT_PRESET, get_preset
    from edwa_opt.recovery import RecoveryPlanner
    from edwa_opt.scenario import Scenario

    assert CYLINDER_PRESET == DEFAULT_PRESET == CylinderSweepConfig().preset
    c = CylinderSweepConfig(planners=("dwa",), line_of_sight=True, lookahead_time=2.5,
                            min_lookahead=0.6, extend_past_goal=False)
    scene = Scenario("open", c.cylinders.bounds, (0, 0, 0), (10, 0), walls=c.cylinders.walls)
    grid = passage_grid(scene, c.cylinders)
    planner, stuck = cylinder_planner("dwa", "global_path", c, scene, grid)
    assert isinstance(planner, RecoveryPlanner)
    assert planner.recovery == get_preset(DEFAULT_PRESET).recovery
    assert stuck == get_preset(DEFAULT_PRESET).simulation.stuck
    follower = planner.inner
    assert isinstance(follower, PathFollowingPlanner) and follower.config.line_of_sight
    assert (follower.config.lookahead_time, follower.config.min_lookahead,
            follower.config.extend_past_goal) == (2.5, 0.6, False)
    assert not isinstance(follower.local, RecoveryPlanner)
    assert follower.global_planner.grid is grid
    # the clearance-aware path, its gaps the field's exact ones beyond radius + margin
    import numpy as np

    gp = follower.global_planner
    assert gp.clearance_weight == c.clearance_weight > 0
    np.testing.assert_array_equal(gp.gaps, grid.scenario_gaps(
        scene, c.cylinders.robot_radius + c.cylinders.passage_margin))
    shortest, _ = cylinder_planner("dwa", "global_path",
                                   CylinderSweepConfig(planners=("dwa",), clearance_weight=0.0),
                                   scene, grid)
    assert shortest.inner.global_planner.clearance_weight == 0.0
    bare, _ = cylinder_planner("dwa", "bare", CylinderSweepConfig(planners=("dwa",),
                                                                   recovery=False), scene, grid)
    assert not isinstance(bare, (RecoveryPlanner, PathFollowingPlanner))
    # a preset without recovery or stuck criterion: the default's stuck, a default recovery
    pv = CylinderSweepConfig(planners=("dwa",), preset="printed-values")
    planner, stuck = cylinder_planner("dwa", "bare", pv, scene, grid)
    assert stuck == get_preset(DEFAULT_PRESET).simulation.stuck
    assert planner.recovery.deadline == stuck


def test_one_field_with_the_global_path(tmp_path):
    c = CylinderSweepConfig(planners=("edwa-error",), n_fields=1, modes=("global_path",),
                            base_seed=2)
    rows, summary = run_cylinder_sweep(c, tmp_path)
    (row,) = rows
    assert set(row) == set(CYLINDER_COLUMNS)
    assert row["success"] + row["collision"] + row["stuck"] <= 1
    assert row["score"] == pytest.approx(traversal_score(bool(row["success"]), row["time"],
                                                         row["optimal_time"]))
    with open(tmp_path / "cylinder_episodes.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 1
    assert "edwa-error" in (tmp_path / "cylinder_summary.md").read_text()
    assert summary[0]["fields"] == 1 and summary[0]["success"] == row["success"]


def test_summary_rates():
    rows = [{"planner": "dwa", "mode": "bare", "success": s, "collision": c, "stuck": k,
             "time": t, "score": sc, "recoveries": r}
            for s, c, k, t, sc, r in ((1, 0, 0, 40.0, 0.5, 0), (0, 1, 0, 3.0, 0.0, 0),
                                      (0, 0, 1, 30.0, 0.0, 2), (1, 0, 0, 60.0, 0.4, 1))]
    (s,) = summarise_cylinder_rows(rows)
    assert (s["success"], s["collision"], s["stuck"]) == (0.5, 0.25, 0.25)
    assert s["time_success"] == 50.0 and s["score"] == pytest.approx(0.225)
    assert s["stuck_with_recovery"] == 1


def test_bare_nmpc_does_not_drive_into_a_cylinder_after_a_replan():
    """Field 24, bare, under robust: after a ``replan`` recovery reset it (44.2 s), the
    NMPC's cold solve cut through a cylinder (slack 0.097 m) and was used because braking,
    predicted as the first braking command held for the whole horizon (a robot that never
    stops), looked even worse; its first step touched the cylinder (-0.004 m). Braking is
    now predicted to rest (formulations.window.braking_sequence) and wins there."""
    from comparisons.sweep import _cylinder_field, cylinder_planner
    from edwa_opt.presets import get_preset
    from edwa_opt.simulator import simulate

    c = CylinderSweepConfig(planners=("nmpc",), n_fields=1, modes=("bare",))
    scene, _, grid = _cylinder_field(24, c.cylinders)
    planner, stuck = cylinder_planner("nmpc", "bare", c, scene, grid)
    log = simulate(planner, scene, c.robot(), plant=get_preset(c.preset).simulation.plant,
                   stuck=stuck, max_steps=460)
    assert log.outcome != "collision", log.message
    assert log.clearance.min() > 0
    assert any(b == "replan" and t < 46.0 for t, b in log.recoveries)
