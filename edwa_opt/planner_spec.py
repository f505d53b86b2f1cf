"""How a registered planner is built (:class:`PlannerSpec`), and its flat option names.

A planner's configuration is a frozen dataclass composed of sections (``objective``,
``search``, ``program``, ``solver``: dataclasses of :mod:`formulations`) and plain top-level
fields. Users may still write flat keywords (``make_planner("dwa", horizon_steps=20)``): the
one alias table, :func:`option_paths`, maps each flat name to its path in the composed
configuration. It is derived from the dataclasses' fields, where leaf names are unique; the
only explicit entries are in :data:`LEAF_ALIASES`. A flat name that would map to two places
raises when the table is built (every registered planner's table is built by the tests).

This module imports nothing of the registry or of the planners, so the import order has no
cycle: ``registry -> planners.builtin -> planner_spec``.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

from .config_io import section_types
from .errors import ConfigurationError

__all__ = ["PlannerSpec", "LEAF_ALIASES", "RENAMED_OPTIONS", "option_paths", "resolve_target"]

LEAF_ALIASES: Mapping[str, str] = MappingProxyType({
    "solver.name": "solver",            # make_planner("nmpc", solver="ipopt")
    "solver.options": "solver_options",
})
"""Flat names that are not the leaf's own field name, by path."""

RENAMED_OPTIONS: Mapping[str, str] = MappingProxyType({
    "dynamics": "integrator",
    "method": "integrator",
    "horizon": "horizon_steps",
    "n_steps": "horizon_steps",
    "margin": "collision_margin",
    "n_obstacles": "max_obstacles",
})
"""Old option names and the one name each idea has now."""


def resolve_target(target: str | Callable) -> Any:
    """``"module:attr"`` imported, or the object itself."""
    if not isinstance(target, str):
        return target
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def option_paths(config_cls: type) -> dict[str, str]:
    """The flat option names of a configuration dataclass and their paths.

    Top-level fields map to themselves; each field of a section maps from its own name (or
    :data:`LEAF_ALIASES`, or with the section's ``flat_prefix`` field metadata) to
    ``"section.field"``.

    Raises
    ------
    ConfigurationError
        When two paths would share one flat name.
    """
    out: dict[str, str] = {}

    def add(flat: str, path: str) -> None:
        if flat in out:
            raise ConfigurationError(f"{config_cls.__name__}: flat option {flat!r} would map to "
                                     f"both {out[flat]!r} and {path!r}")
        out[flat] = path

    sections = section_types(config_cls)
    for f in dataclasses.fields(config_cls):
        if not f.init:
            continue
        if f.name in sections:
            # A section may prefix its leaves' flat names (the NMPC's ``seed_grid``: seed_dv).
            prefix = f.metadata.get("flat_prefix", "")
            for g in dataclasses.fields(sections[f.name]):
                if g.init:
                    path = f"{f.name}.{g.name}"
                    add(LEAF_ALIASES.get(path, prefix + g.name), path)
        else:
            add(f.name, f.name)
    return out


@dataclass(frozen=True, slots=True)
class PlannerSpec:
    """How to build one registered planner.

    Parameters
    ----------
    name : str
        The name passed to :func:`edwa_opt.make_planner`.
    entry_point : str or callable
        ``"module:Class"`` or a callable ``(robot=..., config=..., name=...) -> Planner``
        (``preset=`` is passed too when it accepts it).
    config : str or type
        ``"module:Config"`` or the frozen dataclass holding the planner's options. A
        ``from_preset(preset)`` classmethod gives its defaults from a preset; without one the
        dataclass's own defaults are used.
    defaults : Mapping[str, Any]
        Flat options that differ from the preset for this name (``edwa``:
        ``{"heading_term": "dh"}``).
    description : str
        One line shown by ``edwa-opt`` and in error messages.
    """

    name: str
    entry_point: str | Callable
    config: str | type
    defaults: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "defaults", MappingProxyType(dict(self.defaults)))

    def config_class(self) -> type:
        cls = resolve_target(self.config)
        if not dataclasses.is_dataclass(cls):
            raise ConfigurationError(f"planner {self.name!r}: config must be a dataclass")
        return cls

    def option_paths(self) -> dict[str, str]:
        """Flat option name → path in the configuration (see :func:`option_paths`)."""
        return option_paths(self.config_class())

    def option_names(self) -> tuple[str, ...]:
        """The flat option names :func:`edwa_opt.make_planner` accepts for this planner."""
        return tuple(self.option_paths())
