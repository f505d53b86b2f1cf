"""Episode export: the per-step CSV/Parquet table and the metrics JSON read back equal the log."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from edwa_opt import get_fixture, make_planner, simulate
from edwa_opt.errors import OptionalDependencyError
from edwa_opt.export import (STEP_COLUMNS, episode_columns, export_episode, write_steps_parquet)
from edwa_opt.metrics import episode_metrics


@pytest.fixture(scope="module")
def log():
    scene = get_fixture("paper_scene_1").replace(max_steps=30)
    return simulate(make_planner("dwa"), scene)


def test_columns_hold_the_log_row_by_row(log):
    cols = episode_columns(log)
    n = log.n_steps
    assert list(cols) == list(STEP_COLUMNS)
    assert all(c.shape == (n + 1,) for c in cols.values())
    np.testing.assert_array_equal(np.column_stack([cols[k] for k in
                                                   ("x", "y", "theta", "v", "omega")]), log.states)
    np.testing.assert_array_equal(cols["v_cmd"][:n], log.commands[:, 0])
    np.testing.assert_array_equal(cols["omega_req"][:n], log.requested[:, 1])
    np.testing.assert_array_equal(cols["clearance"][:n], log.clearance)
    assert tuple(cols["status"][:n]) == log.statuses and cols["status"][n] == ""
    assert math.isnan(cols["v_cmd"][n]) and math.isnan(cols["compute_time"][n])
    np.testing.assert_allclose(cols["time"], log.dt * np.arange(n + 1))


def test_export_writes_csv_and_json_that_read_back_exactly(log, tmp_path):
    files = export_episode(log, tmp_path / "run", parquet=False)
    assert set(files) == {"steps_csv", "metrics"}
    with files["steps_csv"].open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == log.n_steps + 1 and list(rows[0]) == list(STEP_COLUMNS)
    x = np.array([float(r["x"]) for r in rows])
    np.testing.assert_array_equal(x, log.states[:, 0])            # repr: exact round trip
    assert rows[-1]["v_cmd"] == "" and rows[-1]["status"] == ""
    assert [r["saturated"] for r in rows[:-1]] == \
        ["true" if b else "false" for b in log.violations]
    doc = json.loads(files["metrics"].read_text())
    expected = episode_metrics(log)
    assert list(doc["metrics"]) == list(expected)
    for key, value in expected.items():
        got = doc["metrics"][key]
        if isinstance(value, float) and math.isinf(value):
            assert got == ("inf" if value > 0 else "-inf")
        elif isinstance(value, float) and math.isnan(value):
            assert got is None
        elif isinstance(value, float):
            assert got == pytest.approx(value, rel=1e-15)
        else:
            assert got == value
    assert doc["units"]["omega_std"].endswith("rad/s (Table 1)")


def test_parquet_matches_the_columns_or_names_the_extra(log, tmp_path):
    try:
        import pyarrow.parquet as pq
    except ImportError:
        with pytest.raises(OptionalDependencyError, match=r"edwa-opt\[parquet\]"):
            write_steps_parquet(log, tmp_path / "steps.parquet")
        assert "steps_parquet" not in export_episode(log, tmp_path)
        return
    files = export_episode(log, tmp_path)
    table = pq.read_table(files["steps_parquet"]).to_pydict()
    cols = episode_columns(log)
    np.testing.assert_array_equal(table["y"], cols["y"])
    assert table["status"] == [str(s) for s in cols["status"]]
    assert table["saturated"] == cols["saturated"].tolist()


def test_metrics_from_arrays_equal_metrics_of_the_log(log):
    from_log = episode_metrics(log)
    from_arrays = episode_metrics(states=log.states, commands=log.commands, dt=log.dt,
                                  goal=log.goal, goal_tolerance=log.goal_tolerance,
                                  outcome=log.outcome, compute_times=log.compute_times,
                                  clearance=log.clearance, statuses=log.statuses,
                                  requested=log.requested, scenario=log.scenario,
                                  planner=log.planner)
    assert from_arrays == from_log or all(
        from_arrays[k] == v or (isinstance(v, float) and math.isnan(v)
                                and math.isnan(from_arrays[k])) for k, v in from_log.items())


def test_metrics_from_poses_and_inferred_outcomes():
    # A straight drive at 1 m/s for 10 steps of 0.1 s: 1 m, arrives at a goal 1 m ahead.
    commands = np.tile([1.0, 0.0], (10, 1))
    poses = np.column_stack((np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)))
    row = episode_metrics(states=poses, commands=commands, dt=0.1, goal=[1.0, 0.0],
                          goal_tolerance=0.01)
    assert row["outcome"] == "goal" and row["steps"] == 10
    assert row["path_length"] == pytest.approx(1.0) and row["omega_std"] == 0.0
    assert row["mean_abs_dv"] == pytest.approx(0.1)      # 0 → 1 m/s once over 10 steps
    assert math.isnan(row["compute_median_ms"]) and row["min_clearance"] == math.inf
    gaps = np.full(10, 0.5)
    gaps[4] = -0.01
    assert episode_metrics(states=poses, commands=commands, dt=0.1,
                           clearance=gaps)["outcome"] == "collision"
    assert episode_metrics(states=poses, commands=commands, dt=0.1)["outcome"] == "timeout"


@pytest.mark.parametrize("kwargs, match", [
    (dict(states=np.zeros((3, 5)), commands=np.zeros((3, 2)), dt=0.1), r"\(n \+ 1, 5\)"),
    (dict(states=np.zeros((2, 5)), commands=np.zeros((1, 3)), dt=0.1), r"commands must"),
    (dict(states=np.zeros((2, 5)), commands=np.zeros((1, 2))), r"needs an EpisodeLog"),
    (dict(states=np.zeros((2, 5)), commands=np.zeros((1, 2)), dt=0.1, outcome="arrived"),
     r"outcome must be one of"),
    (dict(states=np.zeros((2, 5)), commands=np.zeros((1, 2)), dt=0.1, clearance=[1, 2]),
     r"clearance must have one value per command"),
])
def test_metrics_from_bad_arrays_are_clear_errors(kwargs, match):
    from edwa_opt import InputError

    with pytest.raises(InputError, match=match):
        episode_metrics(**kwargs)


def test_log_and_arrays_together_is_an_error(log):
    from edwa_opt import InputError

    with pytest.raises(InputError, match="not both"):
        episode_metrics(log, dt=0.1)


def test_metrics_json_takes_numpy_scalars_and_names_the_units(tmp_path):
    from edwa_opt.export import write_metrics_json

    path = write_metrics_json({"steps": np.int64(3), "min_clearance": np.float32(np.inf),
                               "extra": np.float64(np.nan)}, tmp_path / "m.json",
                              units={"extra": "something, m"})
    doc = json.loads(path.read_text())
    assert doc["metrics"] == {"steps": 3, "min_clearance": "inf", "extra": None}
    assert doc["units"] == {"extra": "something, m"}
