"""The planner factory: a registry of small specs, ``make_planner`` and ``register_planner``.

A spec names a planner class and its configuration dataclass by import path, so that building
one planner never imports another's dependencies (CasADi is imported only when an NMPC planner
is built). The configuration dataclass's defaults are the ``paper`` preset; a spec may override
some of them (``edwa`` is ``dwa``'s search with ``heading_term="dh"``), and keyword options
passed to :func:`make_planner` override both.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

from .errors import ConfigurationError
from .robot import PAPER_ROBOT, RobotLimits
from .validation import unknown_name

__all__ = [
    "PlannerSpec",
    "register_planner",
    "unregister_planner",
    "make_planner",
    "make_config",
    "available_planners",
    "planner_spec",
]


def _resolve(target: str | Callable) -> Any:
    if not isinstance(target, str):
        return target
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True, slots=True)
class PlannerSpec:
    """How to build one registered planner.

    Parameters
    ----------
    name : str
        The name passed to :func:`make_planner`.
    entry_point : str or callable
        ``"module:Class"`` or a callable ``(robot=..., config=..., name=...) -> Planner``.
    config : str or type
        ``"module:Config"`` or the frozen dataclass holding the planner's options.
    defaults : Mapping[str, Any]
        Option values that differ from the config dataclass's defaults for this name.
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
        cls = _resolve(self.config)
        if not dataclasses.is_dataclass(cls):
            raise ConfigurationError(f"planner {self.name!r}: config must be a dataclass")
        return cls

    def option_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(self.config_class()) if f.init)


_REGISTRY: dict[str, PlannerSpec] = {}


def register_planner(spec: PlannerSpec) -> PlannerSpec:
    """Add a planner to the registry; registering a name twice raises."""
    if not isinstance(spec, PlannerSpec):
        raise TypeError(f"register_planner expects a PlannerSpec, got {type(spec).__name__}")
    # Load the built-ins first, so that a clash with one is reported here, not later.
    _ensure_builtins()
    if spec.name in _REGISTRY:
        raise ConfigurationError(f"a planner named {spec.name!r} is already registered")
    _REGISTRY[spec.name] = spec
    return spec


def unregister_planner(name: str) -> None:
    """Remove a planner (mainly for tests that register temporary ones)."""
    _ensure_builtins()
    if name not in _REGISTRY:
        raise unknown_name("planner", name, _REGISTRY)
    del _REGISTRY[name]


def _ensure_builtins() -> None:
    # The built-in planners register themselves when edwa_opt.planners is imported.
    importlib.import_module("edwa_opt.planners")


def available_planners() -> tuple[str, ...]:
    """Names of every registered planner, sorted."""
    _ensure_builtins()
    return tuple(sorted(_REGISTRY))


def planner_spec(name: str) -> PlannerSpec:
    """The spec registered under ``name`` (unknown names raise with the nearest match)."""
    _ensure_builtins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise unknown_name("planner", name, _REGISTRY) from None


def make_config(name: str, **options):
    """The configuration a planner named ``name`` would be built with (validated)."""
    spec = planner_spec(name)
    valid = spec.option_names()
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise ConfigurationError(
            f"unknown option(s) {unknown} for planner {name!r}; valid options: {', '.join(valid)}")
    return spec.config_class()(**{**spec.defaults, **options})


def make_planner(name: str, robot: RobotLimits | None = None, **options):
    """Build a registered planner by name.

    Parameters
    ----------
    name : str
        One of :func:`available_planners`.
    robot : RobotLimits, optional
        Robot limits; the paper's (:data:`edwa_opt.robot.PAPER_ROBOT`) when omitted.
    **options
        Fields of the planner's configuration dataclass, overriding the paper preset.

    Raises
    ------
    UnknownNameError
        For an unknown name (the message suggests the nearest and lists all).
    ConfigurationError
        For an unknown option or an option outside its allowed range.

    Examples
    --------
    >>> from edwa_opt import make_planner
    >>> make_planner("goal-seeking").name
    'goal-seeking'
    """
    robot = PAPER_ROBOT if robot is None else robot
    if not isinstance(robot, RobotLimits):
        raise ConfigurationError(f"robot must be a RobotLimits, got {type(robot).__name__}")
    spec = planner_spec(name)
    config = make_config(name, **options)
    return _resolve(spec.entry_point)(robot=robot, config=config, name=name)
