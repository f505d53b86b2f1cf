"""Tables as data: a title, column headers and rows, printed aligned or written as Markdown/CSV.

A :class:`Table` keeps the raw values (numbers stay numbers for the CSV) and formats them only
when printed, with a per-column format so that the paper's columns and ours line up.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .results import write_rows_csv

__all__ = ["Column", "Table", "format_cell", "format_rows", "TEXT_WIDTH"]

#: Width of printed tables by default, characters (``--wide`` prints every column).
TEXT_WIDTH = 100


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
    """One column: the row key it shows, its header and its number format. A ``detail``
    column is the first to be hidden when a printed table must fit a width."""

    key: str
    header: str
    fmt: str = ""
    detail: bool = False


@dataclass(frozen=True, slots=True)
class Table:
    """A titled table of rows (mappings from column keys to values)."""

    title: str
    columns: tuple[Column, ...]
    rows: tuple[Mapping, ...] = field(default_factory=tuple)
    note: str = ""

    def cells(self) -> list[list[str]]:
        return [[format_cell(r.get(c.key), c.fmt) for c in self.columns] for r in self.rows]

    def to_text(self, width: int | None = TEXT_WIDTH) -> str:
        """Aligned plain text: text columns left-aligned, numeric columns right-aligned.

        Parameters
        ----------
        width : int or None
            Fit the table into this many characters: the detail columns are hidden first (all
            of them), then columns from the right (never the first), and a last line names
            what was hidden;
            the title and note are wrapped. None prints every column on one line each.
        """
        headers = [c.header for c in self.columns]
        body = self.cells()
        widths = [max([len(h)] + [len(row[i]) for row in body]) for i, h in enumerate(headers)]
        shown = list(range(len(self.columns)))
        if width is not None:

            def fits():
                return sum(widths[j] for j in shown) + 2 * (len(shown) - 1) <= width

            # Detail columns go all together (a table keeps or drops all its intervals), then
            # the others from the right; the first column always stays.
            if not fits():
                shown = [i for i in shown if not self.columns[i].detail]
            for i in reversed(shown[1:]):
                if fits():
                    break
                shown.remove(i)
        numeric = [bool(c.fmt) for c in self.columns]

        def line(cells):
            return "  ".join(cells[i].rjust(widths[i]) if numeric[i] else cells[i].ljust(widths[i])
                             for i in shown).rstrip()

        def wrap(text):
            return textwrap.wrap(text, width) if width is not None else [text]

        rule = "  ".join("-" * widths[i] for i in shown)
        out = wrap(self.title) + [line(headers), rule] + [line(r) for r in body]
        if self.note:
            out += wrap(self.note)
        hidden = list(dict.fromkeys(self.columns[i].header for i in range(len(self.columns))
                                    if i not in shown))
        if hidden:
            out += wrap(f"(hidden: {', '.join(hidden)}; --wide shows every column, the CSV "
                        f"and Markdown files hold them)")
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
