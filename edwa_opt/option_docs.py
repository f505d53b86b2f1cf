"""Every flat option of a planner, with its type, default, allowed values and meaning.

Nothing here is written twice: the names and paths come from the one alias table
(:func:`edwa_opt.planner_spec.option_paths`), the types from the configuration dataclasses'
annotations, the defaults from the preset (:func:`edwa_opt.make_config`), the allowed values
from the validators themselves (:func:`formulations.checks.recording_rules` records the rule
each ``require_*`` check applies while a section is rebuilt) and the meaning from the
numpydoc ``Parameters`` sections of the dataclasses. ``edwa-opt list --options PLANNER`` and
the documentation's option tables are both made from :func:`planner_options`.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import textwrap
import typing
from dataclasses import dataclass
from typing import Any

from formulations.checks import recording_rules

from .config_io import section_types
from .presets import DEFAULT_PRESET, Preset

__all__ = ["OptionDoc", "planner_options", "parameter_docs", "format_options", "plain_text"]


@dataclass(frozen=True, slots=True)
class OptionDoc:
    """One flat option of a planner.

    Parameters
    ----------
    name : str
        The flat name (``make_planner(planner, name=...)``, ``--set name=...``).
    path : str
        Where it lives in the composed configuration (``"search.dv"``).
    type : str
        The field's annotation, as text.
    default : Any
        Its value in the preset, with the planner spec's own defaults applied.
    allowed : str
        The allowed values, as the validator states them (empty when no ``require_*`` check
        covers the field).
    meaning : str
        The field's description from the dataclass's numpydoc ``Parameters`` section.
    """

    name: str
    path: str
    type: str
    default: Any
    allowed: str
    meaning: str


_HEAD = re.compile(r"^(?P<names>[A-Za-z_][\w, ]*?)\s*(?::\s*(?P<type>.*))?$")


def parameter_docs(cls: type) -> dict[str, tuple[str, str]]:
    """``{field: (type text, description)}`` from the numpydoc ``Parameters`` section of
    ``cls``'s docstring (grouped entries such as ``dv, domega : float`` give each name)."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    lines = doc.splitlines()
    out: dict[str, tuple[str, str]] = {}
    try:
        start = next(i for i, line in enumerate(lines[:-1])
                     if line.strip() == "Parameters" and set(lines[i + 1].strip()) == {"-"})
    except StopIteration:
        return out
    names: list[str] = []
    kind, text = "", []

    def flush() -> None:
        for n in names:
            out[n] = (kind, " ".join(" ".join(text).split()))

    for line in lines[start + 2:]:
        if not line.strip():
            if text:
                text.append("")
            continue
        if not line.startswith(" "):
            match = _HEAD.match(line.strip())
            if match is None:  # the next section's title, or prose after the list
                break
            flush()
            names = [n.strip() for n in match["names"].split(",") if n.strip()]
            kind, text = (match["type"] or "").strip(), []
        else:
            text.append(line.strip())
    flush()
    return out


def _type_text(annotation: Any) -> str:
    if isinstance(annotation, type):
        return annotation.__name__
    text = str(annotation).replace("typing.", "")
    return re.sub(r"\b(?:[a-z_]+\.)+([A-Z]\w*)", r"\1", text)  # module paths off


def _rules(section) -> dict[str, str]:
    """The rule each check applies while ``section`` is rebuilt from its own values (first
    rule per name)."""
    with recording_rules() as recorded:
        dataclasses.replace(section)
    out: dict[str, str] = {}
    for name, allowed in recorded:
        out.setdefault(name, allowed)
    return out


def _documented_leaves() -> dict[str, str]:
    """Descriptions of the sections' fields of every built-in planner's configuration, for a
    section documented where it is used rather than where it is defined (the NMPC's
    ``seed_grid`` holds the window search's grid fields)."""
    from .registry import BUILTIN_SPECS

    out: dict[str, str] = {}
    for spec in BUILTIN_SPECS:
        for section in section_types(spec.config_class()).values():
            for leaf, (_, text) in parameter_docs(section).items():
                if text:
                    out.setdefault(leaf, text)
    return out


def plain_text(text: str) -> str:
    """``text`` without reStructuredText markup (for a terminal): ````x```` and roles such as
    ``:func:`~a.b.c``` become ``x`` and ``c``."""
    text = re.sub(r":\w+(?::\w+)?:`~?(?:[^`<]*<)?([^`>]+)>?`",
                  lambda m: m[1].rpartition(".")[2] if "~" in m[0] else m[1], text)
    return text.replace("``", "")


def _allowed(rule: str) -> str:
    return f"number in {rule}" if rule[:1] in "([" else rule


def planner_options(name: str, preset: str | Preset = DEFAULT_PRESET) -> tuple[OptionDoc, ...]:
    """Every flat option of the registered planner ``name``, in the configuration's order.

    Examples
    --------
    >>> from edwa_opt.option_docs import planner_options
    >>> dv = next(o for o in planner_options("dwa") if o.name == "dv")
    >>> dv.path, dv.default, dv.allowed
    ('search.dv', 0.05, 'number in (0, inf)')
    """
    from .registry import make_config, planner_spec

    spec = planner_spec(name)
    cls = spec.config_class()
    config = make_config(name, preset)
    sections = section_types(cls)
    top_hints = typing.get_type_hints(cls)
    top_docs = parameter_docs(cls)
    top_rules = _rules(config)  # the top level's own checks (and any it runs on sections)
    cache: dict[str, tuple[dict, dict, dict]] = {}
    elsewhere: dict[str, str] | None = None
    out = []
    for flat, path in spec.option_paths().items():
        section, _, leaf = path.rpartition(".")
        if section:
            if section not in cache:
                sub = getattr(config, section)
                cache[section] = (typing.get_type_hints(sections[section]),
                                  parameter_docs(sections[section]), _rules(sub))
            hints, docs, rules = cache[section]
            value = getattr(getattr(config, section), leaf)
            # A check names the field as the user types it: the leaf, else the flat name;
            # a section without checks of its own is checked by its owner (seed_grid).
            allowed = rules.get(leaf) or rules.get(flat) or top_rules.get(leaf, "")
        else:
            hints, docs, value = top_hints, top_docs, getattr(config, leaf)
            allowed = top_rules.get(leaf, "")
        kind, meaning = docs.get(leaf, ("", ""))
        if not meaning and section:
            elsewhere = _documented_leaves() if elsewhere is None else elsewhere
            meaning = elsewhere.get(leaf, "")
        out.append(OptionDoc(name=flat, path=path, type=_type_text(hints.get(leaf, kind)),
                             default=value, allowed=_allowed(allowed) if allowed else "",
                             meaning=meaning or kind))
    return tuple(out)


def format_options(name: str, preset: str | Preset = DEFAULT_PRESET, width: int = 100) -> str:
    """The text ``edwa-opt list --options NAME`` prints: one line per option (name, type,
    default, allowed values), its meaning wrapped below it."""
    from .presets import get_preset
    from .registry import planner_spec

    options = planner_options(name, preset)
    preset_name = get_preset(preset).name
    head = [f"options of planner {name!r} ({planner_spec(name).description}); defaults from "
            f"preset {preset_name!r}; set with make_planner({name!r}, OPTION=VALUE) or "
            f"edwa-opt run --set OPTION=VALUE:"]
    lines = textwrap.wrap(head[0], width)
    w_name = max(len(o.name) for o in options)
    for o in options:
        lines.append("")
        lines.append(f"  {o.name:<{w_name}}  {o.type}  default {o.default!r}"
                     + (f"  ({o.allowed})" if o.allowed else ""))
        if o.meaning:
            lines.extend(textwrap.wrap(plain_text(o.meaning), width, initial_indent="      ",
                                       subsequent_indent="      "))
    return "\n".join(lines)
