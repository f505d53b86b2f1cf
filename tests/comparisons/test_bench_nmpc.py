"""The NMPC benchmark's rows and table (a few steps only: timings are not asserted)."""

from __future__ import annotations

from comparisons.bench_nmpc import (COLUMNS, PAIRED_COLUMNS, VARIANTS, closed_loop, format_table,
                                    main, outcomes, paired, run)


def test_closed_loop_row_has_every_column_and_counts_the_steps():
    row = closed_loop("fatrop", "paper_scene_1", max_steps=5)
    assert set(COLUMNS) <= set(row)
    assert row["steps"] == 5 and row["outcome"] == "timeout" and row["obstacles"] == 20
    assert row["horizon_steps"] == 30 and row["not_converged"] == 0
    assert 0 < row["median_ms"] <= row["p95_ms"] <= row["max_ms"]
    assert row["iter_median"] >= 1 and row["compile_s"] == 0.0


def test_closed_loop_rows_of_the_default_preset_split_the_step():
    row = closed_loop("fatrop", "classic", max_steps=3, preset="robust")
    assert row["preset"] == "robust" and row["steps"] == 3
    # every step here is a converged solve (the first one cold), split into the solver's CPU
    # time and the rest (no timing values asserted: only that each part was measured)
    assert row["converged_steps"] == 3 and row["not_converged"] == 0
    assert row["solve_cpu_median_ms"] > 0 and row["cpu_ms_per_iter"] > 0
    assert row["python_cpu_median_ms"] >= 0 and row["iter_median"] >= 1


def test_run_and_table(capsys):
    rows = run(solvers=("ipopt",), scenes=("random_1",), max_steps=3, variants=())
    assert [r["scene"] for r in rows] == ["random_1"] and rows[0]["obstacles"] == 20
    table = format_table(rows)
    assert table.splitlines()[0].split()[:3] == ["case", "planner", "solver"]
    assert main(["--solvers", "fatrop", "--scenes", "classic", "--max-steps", "2",
                 "--no-paired", "--no-progress"]) == 0
    assert "classic" in capsys.readouterr().out



def test_quick_runs_uncompiled_even_where_compiled_code_is_the_default(monkeypatch):
    # --quick must finish in under a minute on a cold cache: nothing is compiled
    monkeypatch.delenv("EDWA_OPT_JIT", raising=False)
    rows = run(quick=True, solvers=("fatrop",), scenes=("random_1",), max_steps=2,
               presets=("printed-values",), variants=VARIANTS[2:3], progress=False)
    assert [r["case"] for r in rows] == ["closed_loop", "paired"]
    assert all(r["jit"] is False for r in rows)


def test_a_cylinder_field_with_per_stage_slots_and_walls(capsys):
    assert main(["--solvers", "fatrop", "--scenes", "cylinder_0", "--max-steps", "3",
                 "--no-paired", "--no-progress", "--slot-assignment", "per_stage",
                 "--max-walls", "4"]) == 0
    out = capsys.readouterr().out
    assert "cylinder_0" in out
    row = closed_loop("fatrop", "cylinder_0", max_steps=2, slot_assignment="per_stage",
                      max_walls=4, jit=False)
    assert row["obstacles"] > 100 and row["not_converged"] == 0


# uncompiled variants: the suite must not compile (the benchmark's own VARIANTS do)
VARIANTS = (("before", {"jit": False}, True), ("converged", {"jit": False}, False),
            ("rti", {"jit": False, "scheme": "rti"}, False))


def test_paired_rows_time_every_variant_on_the_same_steps():
    seen = []
    rows = paired("classic", VARIANTS, max_steps=4, progress=seen.append)
    assert [r["variant"] for r in rows] == ["before", "converged", "rti"]
    assert all(r["steps"] == 4 and r["case"] == "paired" for r in rows)
    assert rows[0]["cpu_ratio"] == 1.0 and all(r["cpu_ratio"] > 0 for r in rows)
    # every variant planned every step; the RTI's first step is a converged solve
    for r in rows:
        assert r["converged"] + r["guarded_iterate"] + r["fallback"] + r["no_solve"] == 4
    assert rows[2]["converged"] >= 1 and rows[0]["guarded_iterate"] == 0
    assert len(seen) == 4 and seen[-1].endswith("step 4")
    assert set(PAIRED_COLUMNS) - {"min_clearance", "same_as_converged"} <= set(rows[0])


def test_outcome_rows_compare_with_the_converged_variant():
    rows = outcomes(("classic",), VARIANTS[1:], max_steps=5)
    assert [r["variant"] for r in rows] == ["converged", "rti"]
    assert rows[0]["same_as_converged"] is True       # itself
    assert all(r["outcome"] == "timeout" and r["steps"] == 5 for r in rows)
    assert "outcome" in format_table(rows)
