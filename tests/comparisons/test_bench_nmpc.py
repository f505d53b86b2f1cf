"""The NMPC benchmark's rows and table (a few steps only: timings are not asserted)."""

from __future__ import annotations

from comparisons.bench_nmpc import COLUMNS, closed_loop, format_table, main, run


def test_closed_loop_row_has_every_column_and_counts_the_steps():
    row = closed_loop("fatrop", "paper_scene_1", max_steps=5)
    assert set(COLUMNS) <= set(row)
    assert row["steps"] == 5 and row["outcome"] == "timeout" and row["obstacles"] == 20
    assert row["horizon_steps"] == 30 and row["not_converged"] == 0
    assert 0 < row["median_ms"] <= row["p95_ms"] <= row["max_ms"]
    assert row["iter_median"] >= 1 and row["compile_s"] == 0.0


def test_run_and_table(capsys):
    rows = run(solvers=("ipopt",), scenes=("random_1",), max_steps=3)
    assert [r["scene"] for r in rows] == ["random_1"] and rows[0]["obstacles"] == 20
    table = format_table(rows)
    assert table.splitlines()[0].split()[:3] == ["case", "planner", "solver"]
    assert main(["--solvers", "fatrop", "--scenes", "classic", "--max-steps", "2"]) == 0
    assert "classic" in capsys.readouterr().out
