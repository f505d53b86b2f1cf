"""Configurations as plain data: frozen dataclasses to nested dicts and back.

:func:`to_plain` gives dicts, lists, str, float, int, bool and None only, so the result
round-trips through JSON; TOML has no null, so :func:`drop_none` removes None entries before
writing and :func:`from_plain` restores them (a missing field whose default is None).
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, Mapping

from .errors import ConfigurationError

__all__ = ["to_plain", "from_plain", "drop_none", "section_types"]


def to_plain(value: Any) -> Any:
    """Dataclasses, mappings and sequences as dicts and lists of plain scalars."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalar
        return value.item()
    return value


def drop_none(value: Any) -> Any:
    """``value`` with every None entry of every dict removed (for TOML)."""
    if isinstance(value, Mapping):
        return {k: drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [drop_none(v) for v in value]
    return value


def section_types(cls: type) -> dict[str, type]:
    """Fields of the dataclass ``cls`` whose type is itself a dataclass: its sections."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)
            if f.init and isinstance(hints.get(f.name), type)
            and dataclasses.is_dataclass(hints[f.name])}


def from_plain(cls: type, data: Mapping[str, Any]):
    """Rebuild the dataclass ``cls`` from :func:`to_plain`'s dict (None restored for missing
    fields whose default is None; nested sections rebuilt as their dataclasses)."""
    if not isinstance(data, Mapping):
        raise ConfigurationError(f"{cls.__name__}: expected a table of fields, got {data!r}")
    sections = section_types(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigurationError(f"{cls.__name__}: unknown field(s) {unknown}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if f.name in data:
            value = data[f.name]
            kwargs[f.name] = from_plain(sections[f.name], value) if f.name in sections \
                else value
        elif f.default is None:
            kwargs[f.name] = None
    return cls(**kwargs)
