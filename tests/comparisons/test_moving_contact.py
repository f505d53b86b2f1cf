"""The moving-scene contact-rate measurement: its tasks, its summary and its command."""

from __future__ import annotations

import json

import pytest

from comparisons.moving_contact import BASE_SEED, SPLIT, format_table, main, summarise, tasks
from edwa_opt import UnknownNameError


def test_tasks_are_the_soak_tests_moving_scenes_per_preset_and_planner():
    todo = tasks(["paper", "robust"], ["dwa", "nmpc"], scenes=3, nmpc_scenes=1)
    assert len(todo) == 2 * (3 + 1)
    dwa = [t for t in todo if t.planner == "dwa" and t.preset == "robust"]
    assert [t.scene.seed for t in dwa] == [BASE_SEED, BASE_SEED + 1, BASE_SEED + 2]
    assert all((t.scene.n_static, t.scene.n_moving) == SPLIT for t in todo)
    with pytest.raises(UnknownNameError):
        tasks(["no-such-preset"], ["dwa"], 1, 1)


def test_summary_counts_outcomes_and_stuck_episodes_with_their_recovery():
    rows = [{"preset": "robust", "planner": "dwa", "seed": s, "outcome": o, "recoveries": r}
            for s, o, r in [(1, "goal", 0), (2, "collision", 0), (3, "stuck", 2),
                            (4, "stuck", 0)]]
    (s,) = summarise(rows)
    assert (s["scenes"], s["contact_rate"], s["goal_rate"], s["stuck"],
            s["stuck_with_recovery"], s["contacts"], s["errors"]) == (4, 0.25, 0.25, 2, 1,
                                                                     [2], 0)
    assert "| robust | dwa | 4 | 25.0% | 25.0% | 0.0% | 2 (1) |" in format_table([s])


def test_the_command_runs_and_writes_its_rows(tmp_path, capsys):
    out = tmp_path / "contact.json"
    assert main(["--presets", "printed-values,robust", "--planners", "goal-seeking",
                 "--scenes", "1", "--nmpc-scenes", "0", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert [r["preset"] for r in data["rows"]] == ["printed-values", "robust"]
    assert {s["preset"] for s in data["summary"]} == {"printed-values", "robust"}
    assert "| preset | planner |" in capsys.readouterr().out
