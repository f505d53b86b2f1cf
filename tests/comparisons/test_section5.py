"""The Section 5 comparison: table, CSV and figure; the full run is marked slow."""

from __future__ import annotations

import csv

import pytest

from comparisons.section5 import SECTION5_COLUMNS, main, run_section5
from edwa_opt import available_planners


def test_short_run_writes_table_csv_and_figure(tmp_path):
    result = run_section5(("dwa", "goal-seeking"), out=tmp_path, max_steps=30)
    assert [r["planner"] for r in result.rows] == ["dwa", "goal-seeking"]
    text = result.to_text()
    assert all(c in text.splitlines()[0] for c in SECTION5_COLUMNS)
    with open(result.files["csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and rows[0]["planner"] == "dwa"
    assert result.files["figure"].stat().st_size > 10_000


def test_constant_velocity_variant_passes_the_option_and_tracks_the_ball():
    result = run_section5(("dwa",), max_steps=5, prediction="constant_velocity")
    run = result.runs["dwa"]
    assert run.log.n_steps == 5 and result.rows[0]["planner"] == "dwa"
    back = run_section5(("dwa",), max_steps=5, reverse_speed=0.2)
    assert back.rows[0]["outcome"] == "timeout"
    with pytest.raises(ValueError, match="prediction"):
        run_section5(("dwa",), max_steps=5, prediction="psychic")


@pytest.mark.slow
def test_full_comparison_every_planner_reaches_the_goal(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--prediction", "constant_velocity"]) == 0
    out = capsys.readouterr().out
    planners = [p for p in ("dwa", "edwa", "nmpc") if p in available_planners()]
    for name in planners:
        line = next(l for l in out.splitlines() if l.split()[:1] == [name])
        assert line.split()[1] == "goal"


def test_cli_runs_the_navigation_fixture(tmp_path, capsys):
    from comparisons.cli import main as cli_main

    status = cli_main(["run", "--planner", "dwa", "--scenario", "corridor_sudden_obstacle",
                       "--max-steps", "20", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0
    assert "back_off" in out and "replans" in out
    assert (tmp_path / "corridor_sudden_obstacle_dwa.png").exists()
