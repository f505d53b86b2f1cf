"""The resumable episode store: append, repair a truncated tail, never duplicate, sort."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.results import EpisodeStore, format_value, write_rows_csv
from edwa_opt.errors import ConfigurationError


def _row(scene, planner, x):
    return {"scene_id": scene, "planner": planner, "x": x, "ok": True, "name": "a b\nc"}


def test_append_then_reopen_reads_the_same_rows(tmp_path):
    path = tmp_path / "episodes.csv"
    store = EpisodeStore(path)
    assert store.append(_row("s1", "p", 0.1 + 0.2))
    assert store.append(_row("s0", "p", np.float64(1 / 3)))
    assert not store.append(_row("s1", "p", 99.0))       # same key: ignored
    again = EpisodeStore(path)
    assert again.done() == {("s1", "p"), ("s0", "p")}
    rows = again.rows()
    assert float(rows[0]["x"]) == 0.1 + 0.2               # round-trip repr
    assert float(rows[1]["x"]) == 1 / 3
    assert rows[0]["ok"] == "True" and rows[0]["name"] == "a b c"   # one line per record
    assert len(path.read_text().splitlines()) == 3


def test_truncated_last_line_is_cut_and_the_episode_rerun(tmp_path):
    path = tmp_path / "episodes.csv"
    store = EpisodeStore(path)
    store.append(_row("s0", "p", 1.0))
    store.append(_row("s1", "p", 2.0))
    with open(path, "a") as fh:                           # a writer killed mid-line
        fh.write("s2,p,3.0,Tr")
    reopened = EpisodeStore(path)
    assert reopened.repaired_bytes == len("s2,p,3.0,Tr")
    assert reopened.done() == {("s0", "p"), ("s1", "p")}
    assert reopened.append(_row("s2", "p", 3.0))
    final = EpisodeStore(path)
    assert [r["scene_id"] for r in final.rows()] == ["s0", "s1", "s2"]
    assert final.repaired_bytes == 0


def test_header_cut_mid_write_is_an_empty_store(tmp_path):
    path = tmp_path / "episodes.csv"
    path.write_text("scene_id,plan")
    store = EpisodeStore(path)
    assert len(store) == 0 and path.read_text() == ""
    store.append(_row("s0", "p", 1.0))
    assert EpisodeStore(path).done() == {("s0", "p")}


def test_finalise_sorts_whatever_the_completion_order(tmp_path):
    a, b = EpisodeStore(tmp_path / "a.csv"), EpisodeStore(tmp_path / "b.csv")
    rows = [_row(f"s{i}", p, i * 0.1) for i in range(4) for p in ("p", "q")]
    for r in rows:
        a.append(r)
    for r in reversed(rows):
        b.append(r)
    a.finalise()
    b.finalise()
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_a_row_with_unknown_columns_is_refused(tmp_path):
    store = EpisodeStore(tmp_path / "e.csv")
    store.append(_row("s0", "p", 1.0))
    with pytest.raises(ConfigurationError, match="column"):
        store.append({**_row("s1", "p", 1.0), "new": 1})


def test_a_file_without_key_columns_is_refused(tmp_path):
    path = tmp_path / "e.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(ConfigurationError, match="not an episode file"):
        EpisodeStore(path)


def test_format_value():
    assert format_value(None) == "" and format_value(math.nan) == ""
    assert format_value(np.int64(3)) == "3" and format_value(np.bool_(False)) == "False"
    assert format_value(math.inf) == "inf" and format_value(0.1) == "0.1"


def test_write_rows_csv_unions_columns(tmp_path):
    path = write_rows_csv(tmp_path / "t.csv", [{"a": 1}, {"b": 2.5}])
    assert path.read_text().splitlines() == ["a,b", "1,", ",2.5"]


def test_parquet_has_typed_columns(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed (the "
                             "[parquet] extra); Parquet output is optional")
    from comparisons.results import write_parquet

    store = EpisodeStore(tmp_path / "e.csv")
    store.append({"scene_id": "s0", "planner": "p", "steps": 3, "ok": True, "x": 0.5})
    store.append({"scene_id": "s1", "planner": "p", "steps": 4, "ok": False, "x": math.nan})
    table = pq.read_table(write_parquet(tmp_path / "e.parquet", store.rows(), store.columns))
    assert table.column("steps").to_pylist() == [3, 4]
    assert table.column("ok").to_pylist() == [True, False]
    x = table.column("x").to_pylist()
    assert x[0] == 0.5 and math.isnan(x[1])
