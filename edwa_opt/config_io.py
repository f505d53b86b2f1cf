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
from .robot import RobotLimits

__all__ = ["to_plain", "from_plain", "drop_none", "section_types", "resolved_config",
           "config_view", "ReadOnlyConfig"]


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


def resolved_config(planner) -> dict:
    """The fully resolved configuration of a planner, as plain data.

    ``{"planner": name, "preset": preset name, "robot": {...}, "config": {section: {...}}}``,
    with only dicts, lists, str, float, int, bool and None (it round-trips through JSON; for
    TOML drop the None entries with :func:`drop_none`, which
    :func:`edwa_opt.make_planner_from_config` restores). A planner without some of the attributes
    (a third-party one) gives what it has, at least ``{"planner": name}``. A wrapper describes
    itself through its own ``resolved_config()`` method (the recovery wrapper: its inner
    planner's configuration and a ``"recovery"`` entry).
    """
    own = getattr(type(planner), "resolved_config", None)
    if callable(own):
        return own(planner)
    out: dict[str, Any] = {"planner": str(getattr(planner, "name", type(planner).__name__))}
    preset = getattr(planner, "preset", None)
    if isinstance(preset, str):
        out["preset"] = preset
    robot = getattr(planner, "robot", None)
    if isinstance(robot, RobotLimits):
        out["robot"] = to_plain(robot)
    config = getattr(planner, "config", None)
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        out["config"] = to_plain(config)
    return out


class ReadOnlyConfig(Mapping):
    """A read-only, picklable view of a resolved configuration (nested mappings read-only too,
    lists as tuples); ``dict(view)`` or :meth:`to_dict` gives plain data back."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any]):
        object.__setattr__(self, "_data", {k: _freeze(v) for k, v in data.items()})

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __setattr__(self, name, value):
        raise AttributeError("a ReadOnlyConfig cannot be changed")

    def __reduce__(self):
        return (ReadOnlyConfig, (self.to_dict(),))

    def __repr__(self) -> str:
        return f"ReadOnlyConfig({self.to_dict()!r})"

    def to_dict(self) -> dict:
        """Plain nested dicts and lists (JSON-ready)."""
        return {k: _thaw(v) for k, v in self._data.items()}


def _freeze(value):
    if isinstance(value, Mapping):
        return ReadOnlyConfig(value)
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value):
    if isinstance(value, ReadOnlyConfig):
        return value.to_dict()
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


def config_view(planner) -> Mapping[str, Any]:
    """:func:`resolved_config` as a read-only mapping (built once per planner, shared by every
    :class:`~edwa_opt.protocol.PlanResult` it returns)."""
    return ReadOnlyConfig(resolved_config(planner))
