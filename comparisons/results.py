"""A resumable, append-only CSV of episode rows, keyed by (scene id, planner).

Each finished episode is appended as one line and forced to disk (flush + fsync) before the
next is handled, so a killed process loses at most the episode it was writing. On reopening,
a last line without its newline (the trace of a kill mid-write) is cut off, the finished keys
are read back, and the caller skips them: rerunning the same command never duplicates or loses
an episode. :meth:`EpisodeStore.finalise` rewrites the file sorted by a stable key, from the
text already on disk, so the final file is byte-for-byte the same whatever the order in which
episodes finished or how many times the run was interrupted.

Values are written as ``str(value)`` (the shortest round-trip repr for floats) and must not
contain newlines (strings are flattened), so one CSV record is always one physical line.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from edwa_opt.errors import ConfigurationError

__all__ = ["EpisodeStore", "format_value", "write_rows_csv", "write_parquet", "run_configuration",
           "write_config_json", "first_differences"]


def format_value(value) -> str:
    """One CSV cell: numbers as their round-trip repr, NaN/None as empty, text on one line."""
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "True" if value else "False"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return "" if math.isnan(value) else repr(value)
    return " ".join(str(value).split())


def _line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


class EpisodeStore:
    """Episode rows in ``path``, appended one by one and keyed by ``key`` columns.

    Parameters
    ----------
    path : path-like
        The CSV file (created with its header on the first append).
    key : sequence of str
        Columns identifying an episode.
    """

    def __init__(self, path, key: Sequence[str] = ("scene_id", "planner")):
        self.path = Path(path)
        self.key = tuple(key)
        self.columns: list[str] | None = None
        self._rows: dict[tuple, dict[str, str]] = {}
        self._repaired = 0
        self._load()

    # -- reading ----------------------------------------------------------------------------
    def _load(self) -> None:
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):  # a killed writer left half a line: cut it off
            self._repaired = len(data) - end
            with open(self.path, "r+b") as fh:
                fh.truncate(end)
                fh.flush()
                os.fsync(fh.fileno())
            data = data[:end]
        if not data:
            return
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:  # a one-line error naming the file, no traceback
            raise ConfigurationError(
                f"{self.path}: not UTF-8 text (byte {exc.start}: {exc.reason}); not an episode "
                "file written by edwa-opt, use another --out directory") from None
        reader = csv.reader(io.StringIO(text))
        header = next(reader)
        missing = [k for k in self.key if k not in header]
        if missing:
            raise ConfigurationError(f"{self.path}: not an episode file (no column(s) {missing})")
        self.columns = header
        for record in reader:
            if len(record) != len(header):  # cannot happen with whole-line writes; be safe
                continue
            row = dict(zip(header, record))
            self._rows.setdefault(self._key(row), row)  # first copy wins, never duplicate

    def _key(self, row: Mapping) -> tuple[str, ...]:
        return tuple(format_value(row[k]) for k in self.key)

    @property
    def repaired_bytes(self) -> int:
        """Bytes of a truncated last line cut off when the file was opened (0 if none)."""
        return self._repaired

    def done(self) -> set[tuple[str, ...]]:
        """Keys of the episodes already on disk (as CSV text)."""
        return set(self._rows)

    def key_of(self, values: Mapping) -> tuple[str, ...]:
        """The key of a row or of a task's key fields, comparable with :meth:`done`."""
        return self._key(values)

    def rows(self) -> list[dict[str, str]]:
        """Every stored row as text, in file order."""
        return list(self._rows.values())

    def __len__(self) -> int:
        return len(self._rows)

    # -- writing ----------------------------------------------------------------------------
    def append(self, row: Mapping) -> bool:
        """Write one row and force it to disk; a row whose key is stored already is ignored.

        Returns
        -------
        bool
            True when the row was written.

        Raises
        ------
        ConfigurationError
            When the row has columns the file's header does not.
        """
        text = {k: format_value(v) for k, v in row.items()}
        key = self._key(text)
        if key in self._rows:
            return False
        new_file = self.columns is None
        if new_file:
            self.columns = list(text)
        extra = [k for k in text if k not in self.columns]
        if extra:
            raise ConfigurationError(
                f"{self.path}: row has column(s) {extra} that the file does not; "
                "write to a new --out directory")
        full = {c: text.get(c, "") for c in self.columns}
        chunk = (_line(self.columns) if new_file else "") + _line([full[c] for c in self.columns])
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", encoding="utf-8", newline="") as fh:
            fh.write(chunk)
            fh.flush()
            os.fsync(fh.fileno())
        self._rows[key] = full
        return True

    def finalise(self, sort_key: Callable[[dict[str, str]], object] | None = None
                 ) -> list[dict[str, str]]:
        """Rewrite the file with its rows sorted (atomically, through a temporary file).

        Parameters
        ----------
        sort_key : callable, optional
            Key of a text row; the store's key columns when omitted.

        Returns
        -------
        list of dict
            The sorted rows as text.
        """
        rows = sorted(self._rows.values(), key=sort_key or (lambda r: self._key(r)))
        if self.columns is None:
            return rows
        write_rows_csv(self.path, rows, self.columns)
        return rows


def write_rows_csv(path, rows: Iterable[Mapping], columns: Sequence[str] | None = None) -> Path:
    """Write rows as CSV atomically (temporary file, fsync, rename); returns the path."""
    path = Path(path)
    rows = list(rows)
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(_line(list(columns)))
        for r in rows:
            fh.write(_line([format_value(r.get(c)) for c in columns]))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def _column(values: list[str]):
    """Typed column for Parquet: bools, ints, floats, else text."""
    present = [v for v in values if v != ""]
    if present and all(v in ("True", "False") for v in present):
        return [None if v == "" else v == "True" for v in values]
    try:
        ints = [None if v == "" else int(v) for v in values]
        return ints
    except ValueError:
        pass
    try:
        return [math.nan if v == "" else float(v) for v in values]
    except ValueError:
        return values


def write_parquet(path, rows: Sequence[Mapping[str, str]], columns: Sequence[str]) -> Path | None:
    """Write text rows as a typed Parquet file when pyarrow is installed (None otherwise)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    table = pa.table({c: _column([str(r.get(c, "")) for r in rows]) for c in columns})
    path = Path(path)
    pq.write_table(table, path)
    return path


def run_configuration(planners: Sequence[str], options: Mapping[str, Mapping[str, Any]] | None = None,
                      preset: str | None = None) -> dict:
    """The resolved configuration of every planner of a run (:func:`edwa_opt.resolve_config`),
    as written to ``config.json``: ``{"preset": name, "planners": {planner: {...}}}``."""
    from edwa_opt.registry import resolve_config

    from edwa_opt.presets import DEFAULT_PRESET

    options = options or {}
    preset = DEFAULT_PRESET if preset is None else preset
    return {"preset": preset,
            "planners": {name: resolve_config(name, preset=preset, **dict(options.get(name, {})))
                         for name in planners}}


def write_config_json(path, configuration: Mapping[str, Any]) -> Path:
    """Write a run's resolved configuration as indented, key-sorted JSON."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(configuration, indent=2, sort_keys=True) + "\n")
    return path


def first_differences(old: Any, new: Any, prefix: str = "", limit: int = 3) -> list[str]:
    """Dotted paths of the first entries (in sorted key order) where two nested dicts differ."""
    out: list[str] = []

    def walk(a, b, path):
        if len(out) >= limit:
            return
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            for key in sorted(set(a) | set(b), key=str):
                walk(a.get(key, _MISSING), b.get(key, _MISSING), f"{path}.{key}" if path else
                     str(key))
        elif a != b:
            out.append(path or "(root)")

    walk(old, new, prefix)
    return out


_MISSING = object()
