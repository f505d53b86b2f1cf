"""The Section 5 comparison: table, CSV and figure; the full run is marked slow."""

from __future__ import annotations

import csv

import pytest

from comparisons.section5 import (BACK_OFF_COLUMNS, BACK_OFF_PLANNERS, PAPER_BACK_OFF,
                                  REVERSE_SPEED, SECTION5_COLUMNS, main, run_back_off,
                                  run_section5)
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


def test_back_off_table_structure_on_a_short_run(tmp_path, monkeypatch):
    import comparisons.section5 as section5

    calls = []

    def recording(name, exp, **kw):
        calls.append((name, exp.robot.v_min, kw.get("velocity_rule")))
        return navigate(name, exp, **kw)

    navigate = section5.navigate
    monkeypatch.setattr(section5, "navigate", recording)
    result = run_back_off(("dwa", "edwa"), reverse_speed=0.3, out=tmp_path, max_steps=40)
    # The forward-only robot as the default command; the reversing one with the forward rule.
    assert calls == [("dwa", 0.0, None), ("edwa", 0.0, None),
                     ("dwa", -0.3, "forward"), ("edwa", -0.3, "forward")]
    assert [(r["robot"], r["planner"]) for r in result.rows] == [
        ("forward-only", "dwa"), ("forward-only", "edwa"),
        ("reversing 0.3 m/s", "dwa"), ("reversing 0.3 m/s", "edwa")]
    assert all(set(BACK_OFF_COLUMNS) <= set(r) for r in result.rows)
    assert set(result.runs) == {"forward-only", "reversing 0.3 m/s"}
    for row in result.rows:
        assert row["steps"] == 40 and row["outcome"] == "timeout"
        assert row["back_off"] >= 0.0 and row["reverse_distance"] >= row["back_off"]
        assert row["paper"] == PAPER_BACK_OFF[row["planner"]][0]
        assert row["min_ball_gap"] > 0.0
    # The forward-only robot cannot back off.
    assert all(r["back_off"] == 0.0 and not r["reversed"] for r in result.rows[:2])
    assert result.appear_time == 3.0
    text = result.to_text()
    assert text.splitlines()[0].split() == list(BACK_OFF_COLUMNS)
    assert "retreats a long distance" in text and "backs up a short distance" in text
    with open(result.files["csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and list(rows[0]) == [*BACK_OFF_COLUMNS, "paper_statement"]
    assert result.files["figure"].exists()
    with pytest.raises(ValueError, match="reverse_speed"):
        run_back_off(("dwa",), reverse_speed=0.0, max_steps=2)


def test_reversing_option_of_the_command(tmp_path, capsys):
    assert main(["--reversing", "--planners", "dwa", "--max-steps", "5",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"reversing {REVERSE_SPEED:g} m/s" in out and "forward-only" in out
    assert (tmp_path / "back_off.csv").exists() and not (tmp_path / "section5.csv").exists()
    assert BACK_OFF_PLANNERS[:2] == ("dwa", "edwa")


@pytest.mark.slow
def test_full_back_off_table(tmp_path):
    result = run_back_off(out=tmp_path)
    planners = [p for p in BACK_OFF_PLANNERS if p in available_planners()]
    assert [r["planner"] for r in result.rows] == planners * 2
    for row in result.rows:
        assert row["back_off"] <= row["reverse_distance"] + 1e-9
        assert row["reversed"] == (row["reverse_distance"] > 0)
        if row["robot"] == "forward-only":       # v_min = 0: it cannot drive backwards
            assert row["back_off"] == 0.0 and not row["reversed"]
