"""Tables as data: a title, column headers and rows, printed aligned or written as Markdown/CSV.

A :class:`Table` keeps the raw values (numbers stay numbers for the CSV) and formats them only
when printed, with a per-column format so that the paper's columns and ours line up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .results import write_rows_csv

__all__ = ["Column", "Table", "format_cell", "format_rows"]


def format_cell(value, fmt: str = "") -> str:
    """Text of one cell: ``—`` for a missing value (None, NaN), else ``format(value, fmt)``."""
    if value is None or (isinstance(value, (float, np.floating)) and math.isnan(value)):
        return "—"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if fmt and isinstance(value, (int, float, np.integer, np.floating)):
        return format(value, fmt)
    return str(value)


@dataclass(frozen=True, slots=True)
class Column:
    """One column: the row key it shows, its header and its number format."""

    key: str
    header: str
    fmt: str = ""


@dataclass(frozen=True, slots=True)
class Table:
    """A titled table of rows (mappings from column keys to values)."""

    title: str
    columns: tuple[Column, ...]
    rows: tuple[Mapping, ...] = field(default_factory=tuple)
    note: str = ""

    def cells(self) -> list[list[str]]:
        return [[format_cell(r.get(c.key), c.fmt) for c in self.columns] for r in self.rows]

    def to_text(self) -> str:
        """Aligned plain text: text columns left-aligned, numeric columns right-aligned."""
        headers = [c.header for c in self.columns]
        body = self.cells()
        widths = [max([len(h)] + [len(row[i]) for row in body]) for i, h in enumerate(headers)]
        numeric = [bool(c.fmt) for c in self.columns]

        def line(cells):
            return "  ".join(s.rjust(w) if num else s.ljust(w)
                             for s, w, num in zip(cells, widths, numeric)).rstrip()

        rule = "  ".join("-" * w for w in widths)
        out = [self.title, line(headers), rule] + [line(r) for r in body]
        if self.note:
            out.append(self.note)
        return "\n".join(out)

    def to_markdown(self) -> str:
        """A GitHub-flavoured Markdown table under a ``###`` heading."""
        headers = [c.header for c in self.columns]
        align = ["---:" if c.fmt else ":---" for c in self.columns]
        out = [f"### {self.title}", "", "| " + " | ".join(headers) + " |",
               "|" + "|".join(align) + "|"]
        out += ["| " + " | ".join(r) + " |" for r in self.cells()]
        if self.note:
            out += ["", self.note]
        return "\n".join(out)

    def write_csv(self, path) -> Path:
        """The raw values (not the formatted text) with the column keys as header."""
        return write_rows_csv(path, [{c.key: r.get(c.key) for c in self.columns}
                                     for r in self.rows], [c.key for c in self.columns])


def format_rows(rows: Sequence[Mapping], keys: Sequence[str]) -> str:
    """Rows of a benchmark as right-aligned plain text, one column per key (floats to four
    significant digits, ``-`` where a row has no value)."""
    def text(value) -> str:
        if value is None:
            return "-"
        return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)

    body = [[text(r.get(k)) for k in keys] for r in rows]
    widths = [max([len(k)] + [len(row[i]) for row in body]) for i, k in enumerate(keys)]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(cells, widths))
                     for cells in [list(keys)] + body)


def markdown_document(title: str, tables: Sequence[Table], preamble: str = "") -> str:
    """Several tables as one Markdown document."""
    parts = [f"# {title}", ""]
    if preamble:
        parts += [preamble, ""]
    for t in tables:
        parts += [t.to_markdown(), ""]
    return "\n".join(parts)
