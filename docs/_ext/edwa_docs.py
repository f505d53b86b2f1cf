"""Sphinx directives that write the documentation's tables from the library itself.

``.. edwa-presets::``
    Every registered preset: each value's path, value and reason (:class:`edwa_opt.Preset`).
``.. edwa-planners::``
    The registered planners with their one-line descriptions.
``.. edwa-planner-options:: NAME``
    Every flat option of planner ``NAME`` (:func:`edwa_opt.option_docs.planner_options`, the
    source of ``edwa-opt list --options``).
``.. edwa-cli::``
    ``edwa-opt --help`` and every subcommand's, from :func:`comparisons.cli.build_parser`.
``.. edwa-fields:: module:Class``
    The fields of a configuration dataclass: name, type, default and the description of its
    numpydoc ``Parameters`` section (the scenario file format).

Nothing is copied by hand: a changed default, range or reason changes the page.
"""

from __future__ import annotations

import dataclasses
import re
import typing

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList


def _table(title: str, header: list[str], rows: list[list[str]], widths: str) -> list[str]:
    """A reStructuredText ``list-table`` (cells are parsed, so roles and literals work)."""
    out = [f".. list-table:: {title}", "   :header-rows: 1", f"   :widths: {widths}", ""]
    for row in [header] + rows:
        out.append("   * - " + (row[0] or " "))
        out.extend("     - " + (cell or " ") for cell in row[1:])
    return out + [""]


def _literal(value) -> str:
    text = repr(value)
    return f"``{text}``" if text else " "


def _one_line(text: str) -> str:
    """Prose for a table cell: one line, ``|`` escaped outside literals (see _escape_bars)."""
    lines = [" ".join(str(text).split())]
    _escape_bars(lines)
    return lines[0]


class _Generated(Directive):
    has_content = False

    def lines(self) -> list[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    def run(self):
        from sphinx.util.nodes import nested_parse_with_titles

        node = nodes.section()
        node.document = self.state.document
        source = StringList(self.lines(), source=f"<{self.name}>")
        nested_parse_with_titles(self.state, source, node)
        return node.children


class PresetsDirective(_Generated):
    def lines(self):
        from edwa_opt.presets import available_presets, get_preset

        out = []
        for name in available_presets():
            preset = get_preset(name)
            out += [f"``{name}``", "~" * (len(name) + 4), "", _one_line(preset.description), ""]
            rows = [[f"``{p}``", _literal(preset.value(p)), _one_line(preset.reasons.get(p, ""))]
                    for p in preset.paths()]
            out += _table(f"Preset ``{name}``", ["path", "value", "reason"], rows, "22 14 64")
        return out


class PlannersDirective(_Generated):
    def lines(self):
        from edwa_opt.registry import available_planners, planner_spec

        rows = [[f"``{n}``", _one_line(planner_spec(n).description)]
                for n in available_planners()]
        return _table("Registered planners", ["name", "description"], rows, "20 80")


class PlannerOptionsDirective(_Generated):
    """One planner's options table; without an argument, a section per built-in planner."""

    optional_arguments = 1

    def lines(self):
        from edwa_opt.option_docs import planner_options
        from edwa_opt.registry import BUILTIN_SPECS

        if self.arguments:
            names, titled = [self.arguments[0]], False
        else:
            names, titled = [spec.name for spec in BUILTIN_SPECS], True
        out = []
        for name in names:
            rows = [[f"``{o.name}``", f"``{o.type}``", _literal(o.default), o.allowed and
                     f"``{o.allowed}``", _one_line(o.meaning)] for o in planner_options(name)]
            if titled:
                out += [name, "-" * len(name), ""]
            out += _table(f"Options of ``{name}`` (defaults of the ``paper`` preset)",
                          ["option", "type", "default", "allowed", "meaning"], rows,
                          "16 12 12 18 42")
        return out


class CliDirective(_Generated):
    """``edwa-opt --help`` and every subcommand's ``--help``, from the parser itself."""

    def lines(self):
        import argparse
        import os

        from comparisons.cli import build_parser

        os.environ.setdefault("COLUMNS", "92")  # argparse wraps to the terminal's width
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        out = []
        for name, text in [("edwa-opt", parser.format_help())] + [
                (f"edwa-opt {cmd}", p.format_help()) for cmd, p in sub.choices.items()]:
            out += [f"``{name}``", "-" * (len(name) + 4), "", ".. code-block:: text", ""]
            out += ["   " + line for line in text.rstrip().splitlines()] + [""]
        return out


class FieldsDirective(_Generated):
    required_arguments = 1

    def lines(self):
        from edwa_opt.option_docs import _type_text, parameter_docs
        from edwa_opt.planner_spec import resolve_target

        cls = resolve_target(self.arguments[0])
        docs = parameter_docs(cls)
        hints = typing.get_type_hints(cls)
        rows = []
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            if f.default is not dataclasses.MISSING:
                default = _literal(f.default)
            elif f.default_factory is not dataclasses.MISSING:
                default = _literal(f.default_factory())
            else:
                default = "required"
            kind, text = docs.get(f.name, ("", ""))
            rows.append([f"``{f.name}``", f"``{kind or _type_text(hints.get(f.name))}``",
                         default, _one_line(text)])
        return _table(f"Fields of ``{cls.__name__}``", ["field", "type", "default", "meaning"],
                      rows, "16 22 14 48")


_SPAN = re.compile(r"(`+[^`]*`+)")


def _escape_bars(lines: list[str]) -> None:
    """Escape ``|`` in prose, in place: the docstrings write norms and absolute values as
    ``|v|`` and ``|ω|``, which reStructuredText would read as substitution references. Inline
    literals and roles (``:math:`|x|```), literal blocks after ``::`` and doctests are left
    as they are."""
    literal_indent = None
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if stripped.startswith((">>>", "...")) or "|" not in line:
            pass
        else:
            parts = _SPAN.split(line)
            lines[i] = "".join(part if j % 2 else part.replace("|", r"\|")
                               for j, part in enumerate(parts))
        if line.rstrip().endswith("::"):
            literal_indent = indent


def _process_docstring(app, what, name, obj, options, lines) -> None:
    _escape_bars(lines)


def setup(app):
    app.connect("autodoc-process-docstring", _process_docstring)
    app.add_directive("edwa-presets", PresetsDirective)
    app.add_directive("edwa-planners", PlannersDirective)
    app.add_directive("edwa-planner-options", PlannerOptionsDirective)
    app.add_directive("edwa-fields", FieldsDirective)
    app.add_directive("edwa-cli", CliDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
