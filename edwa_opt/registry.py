"""The planner factory: a registry of small specs, ``make_planner`` and ``register_planner``.

A spec names a planner class and its configuration dataclass by import path, so that building
one planner never imports another's dependencies (CasADi is imported only when an NMPC planner
is built). A configuration starts from a preset (:mod:`edwa_opt.presets`, ``DEFAULT_PRESET`` =
``"robust"`` unless another is named); a spec may override some flat options (``edwa`` is ``dwa``'s search with
``heading_term="dh"``), and keyword options passed to :func:`make_planner` override both.
Flat options map to the composed configuration through one alias table
(:func:`edwa_opt.planner_spec.option_paths`).

The built-in specs are data (:mod:`edwa_opt.planners.builtin`), imported here: the registry
imports the planners package, never the other way round.

Other packages add planners through the entry-point group ``edwa_opt.planners``
(:data:`PLUGIN_GROUP`): each entry's name is the planner's name and its object a
:class:`PlannerSpec` or a callable returning one. Plugins are loaded lazily: a name is
imported when it is first asked for (:func:`planner_spec`, :func:`make_planner`) and every
plugin when the names are listed (:func:`available_planners`). A plugin that cannot be loaded
gives a :class:`PluginWarning` naming it and is left out; the built-ins never depend on it.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.metadata
import inspect
import warnings
from typing import Any, Mapping

from .config_io import from_plain, resolved_config, section_types, to_plain
from .errors import ConfigurationError
from .planner_spec import RENAMED_OPTIONS, PlannerSpec, resolve_target
from .planners.builtin import BUILTIN_SPECS
from .presets import DEFAULT_PRESET, Preset, get_preset
from .robot import RobotLimits
from .validation import unknown_name

__all__ = [
    "PlannerSpec",
    "register_planner",
    "unregister_planner",
    "make_planner",
    "make_config",
    "make_planner_from_config",
    "resolved_config",
    "resolve_config",
    "available_planners",
    "planner_spec",
    "PLUGIN_GROUP",
    "PluginWarning",
    "load_plugins",
]

PLUGIN_GROUP = "edwa_opt.planners"
"""The entry-point group other packages declare their planners in."""


class PluginWarning(UserWarning):
    """A planner plugin that could not be loaded (it is left out; the message names it)."""


_REGISTRY: dict[str, PlannerSpec] = {spec.name: spec for spec in BUILTIN_SPECS}
_BUILTIN_NAMES = frozenset(_REGISTRY)
# Entry points found but not loaded yet, by planner name (None: not discovered yet).
_PENDING: dict[str, importlib.metadata.EntryPoint] | None = None


def _discover() -> dict[str, importlib.metadata.EntryPoint]:
    global _PENDING
    if _PENDING is None:
        _PENDING = {}
        for ep in importlib.metadata.entry_points(group=PLUGIN_GROUP):
            if ep.name in _BUILTIN_NAMES:
                _warn(ep, "its name is a built-in planner's")
            elif ep.name in _REGISTRY:
                continue  # registered in Python (register_planner) before discovery
            elif ep.name in _PENDING and _PENDING[ep.name].value != ep.value:
                _warn(ep, f"planner {ep.name!r} is also declared as {_PENDING[ep.name].value}")
            else:
                _PENDING.setdefault(ep.name, ep)
    return _PENDING


def _origin(ep: importlib.metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return f" from {dist.name} {dist.version}" if dist is not None else ""


def _warn(ep: importlib.metadata.EntryPoint, why: str) -> None:
    warnings.warn(f"planner plugin {ep.name!r} ({ep.value}{_origin(ep)}) is skipped: {why}",
                  PluginWarning, stacklevel=4)


def _load(ep: importlib.metadata.EntryPoint) -> PlannerSpec | None:
    """The entry point's spec, checked (its config and planner resolve), or None after a
    warning naming the plugin."""
    try:
        obj = ep.load()
        spec = obj if isinstance(obj, PlannerSpec) else obj() if callable(obj) else obj
        if not isinstance(spec, PlannerSpec):
            raise TypeError(f"it gives a {type(spec).__name__}, not a PlannerSpec")
        if spec.name != ep.name:
            raise ValueError(f"the entry point is named {ep.name!r} but its spec {spec.name!r}")
        spec.option_paths()  # the configuration dataclass imports and its flat names are unique
        if not callable(resolve_target(spec.entry_point)):
            raise TypeError(f"entry_point {spec.entry_point!r} is not callable")
    except Exception as exc:  # noqa: BLE001 - any failure of third-party code: skip it
        _warn(ep, f"{type(exc).__name__}: {exc}")
        return None
    return spec


def load_plugins(name: str | None = None) -> None:
    """Load the plugin planner ``name`` (every pending plugin when None) into the registry.

    Called by :func:`planner_spec` and :func:`available_planners`; a plugin that fails gives
    a :class:`PluginWarning` and is dropped.
    """
    pending = _discover()
    for key in ([name] if name is not None else list(pending)):
        ep = pending.pop(key, None)
        if ep is not None and key not in _REGISTRY:
            spec = _load(ep)
            if spec is not None:
                _REGISTRY[key] = spec


def register_planner(spec: PlannerSpec) -> PlannerSpec:
    """Add a planner to the registry; registering a name twice raises."""
    if not isinstance(spec, PlannerSpec):
        raise TypeError(f"register_planner expects a PlannerSpec, got {type(spec).__name__}")
    if spec.name in _REGISTRY:
        raise ConfigurationError(f"a planner named {spec.name!r} is already registered")
    _REGISTRY[spec.name] = spec
    return spec


def unregister_planner(name: str) -> None:
    """Remove a planner (mainly for tests that register temporary ones)."""
    if name not in _REGISTRY:
        raise unknown_name("planner", name, _REGISTRY)
    del _REGISTRY[name]


def available_planners() -> tuple[str, ...]:
    """Names of every registered planner, plugins included, sorted."""
    load_plugins()
    return tuple(sorted(_REGISTRY))


def planner_spec(name: str) -> PlannerSpec:
    """The spec registered under ``name`` (unknown names raise with the nearest match)."""
    if isinstance(name, str) and name not in _REGISTRY:
        load_plugins(name)
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        load_plugins()  # the error lists every name, plugins included
        raise unknown_name("planner", name, _REGISTRY) from None


def _base_config(cls: type, preset: Preset):
    from_preset = getattr(cls, "from_preset", None)
    return from_preset(preset) if from_preset is not None else cls()


def _check_names(name: str, options: Mapping[str, Any], paths: Mapping[str, str],
                 sections: Mapping[str, type]) -> None:
    for key, value in options.items():
        if key in sections and key not in paths and not isinstance(value, sections[key]):
            raise ConfigurationError(f"{key} must be a {sections[key].__name__} (a whole section) "
                                     f"for planner {name!r}, got {type(value).__name__}")
        if key in paths or key in sections:
            continue
        if key in RENAMED_OPTIONS and RENAMED_OPTIONS[key] in paths:
            raise ConfigurationError(
                f"option {key!r} was renamed {RENAMED_OPTIONS[key]!r} (planner {name!r})")
        valid = sorted(paths)
        near = difflib.get_close_matches(key, valid, n=1)
        hint = f" Did you mean {near[0]!r}?" if near else ""
        raise ConfigurationError(f"unknown option {key!r} for planner {name!r}.{hint} "
                                 f"Valid options: {', '.join(valid)}")


def _apply(config, options: Mapping[str, Any], paths: Mapping[str, str],
           sections: Mapping[str, type]):
    """``config`` with whole sections, then flat options, replaced (each validated)."""
    whole = {k: v for k, v in options.items()
             if k in sections and isinstance(v, sections[k])}
    flat = {k: v for k, v in options.items() if k not in whole}
    top: dict[str, Any] = dict(whole)
    nested: dict[str, dict[str, Any]] = {}
    for key, value in flat.items():
        section, _, leaf = paths[key].rpartition(".")
        if section:
            nested.setdefault(section, {})[leaf] = value
        else:
            top[key] = value
    config = dataclasses.replace(config, **top) if top else config
    changes = {s: dataclasses.replace(getattr(config, s), **leaves)
               for s, leaves in nested.items()}
    return dataclasses.replace(config, **changes) if changes else config


def make_config(name: str, preset: str | Preset = DEFAULT_PRESET, **options):
    """The configuration a planner named ``name`` would be built with (validated).

    Parameters
    ----------
    name : str
        A registered planner.
    preset : str or Preset
        Where the defaults come from (:func:`edwa_opt.available_presets`).
    **options
        Flat options (see :meth:`PlannerSpec.option_names`), or whole sections
        (``objective=ObjectiveWeights(...)``).

    Raises
    ------
    ConfigurationError
        For an unknown option (the message names the nearest and lists the valid ones), an
        old option name (the message names the new one) or a value out of range.
    """
    spec = planner_spec(name)
    cls = spec.config_class()
    paths, sections = spec.option_paths(), section_types(cls)
    _check_names(name, spec.defaults, paths, sections)
    _check_names(name, options, paths, sections)
    config = _base_config(cls, get_preset(preset))
    config = _apply(config, spec.defaults, paths, sections)
    return _apply(config, options, paths, sections)


def _build(spec: PlannerSpec, robot: RobotLimits, config, preset_name: str):
    factory = resolve_target(spec.entry_point)
    kwargs = {"robot": robot, "config": config, "name": spec.name}
    try:
        accepts_preset = "preset" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        accepts_preset = False
    if accepts_preset:
        kwargs["preset"] = preset_name
    return factory(**kwargs)


def make_planner(name: str, robot: RobotLimits | None = None,
                 preset: str | Preset = DEFAULT_PRESET, *, recovery=None, **options):
    """Build a registered planner by name.

    Parameters
    ----------
    name : str
        One of :func:`available_planners`.
    robot : RobotLimits, optional
        Robot limits; the preset's robot when omitted.
    preset : str or Preset
        The defaults (:data:`~edwa_opt.presets.DEFAULT_PRESET`, ``"robust"``: constant-velocity
        prediction, goal approach, recovery; the paper's program is ``"paper"``, Section 4's
        numbers read as values ``"printed-values"``; see :func:`edwa_opt.available_presets`).
    **options
        Flat options overriding the preset (``horizon_steps=20``, ``alpha=0.5``, ...), or
        whole sections (``objective=ObjectiveWeights(...)``).
    recovery : None, bool or RecoveryConfig
        Wrap the planner in :class:`edwa_opt.recovery.RecoveryPlanner` (rotate, back up,
        wait, re-plan when it stops making progress). None (the default): as the preset says
        (:attr:`Preset.recovery <edwa_opt.presets.Preset.recovery>`; ``"robust"`` wraps,
        ``"paper"`` and ``"printed-values"`` do not). ``True``: wrap, with the preset's
        :class:`~edwa_opt.recovery.RecoveryConfig` or else the default one (its deadline the
        preset's ``simulation.stuck``). A RecoveryConfig: wrap with it. ``False``: the bare
        planner.

    Raises
    ------
    UnknownNameError
        For an unknown planner or preset name (the message suggests the nearest, lists all).
    ConfigurationError
        For an unknown option or an option outside its allowed range.

    Examples
    --------
    >>> from edwa_opt import make_planner
    >>> make_planner("goal-seeking", recovery=False).name
    'goal-seeking'
    >>> make_planner("dwa").name          # the robust preset wraps it in recovery
    'dwa+recovery'
    >>> make_planner("dwa", horizon_steps=20).config.search.horizon_steps
    20
    >>> make_planner("dwa", preset="paper").name
    'dwa'
    """
    preset_obj = get_preset(preset)
    robot = preset_obj.robot if robot is None else robot
    if not isinstance(robot, RobotLimits):
        raise ConfigurationError(f"robot must be a RobotLimits, got {type(robot).__name__}")
    spec = planner_spec(name)
    config = make_config(name, preset_obj, **options)
    planner = _build(spec, robot, config, preset_obj.name)
    return _with_recovery(planner, recovery, preset_obj)


def _with_recovery(planner, recovery, preset: Preset):
    """``planner``, wrapped in a RecoveryPlanner when ``recovery`` (or, when None, the
    preset) asks for one."""
    from .recovery import RecoveryPlanner

    config = _recovery_config(recovery, preset)
    return planner if config is None else RecoveryPlanner(planner, config)


def _recovery_config(recovery, preset: Preset):
    """The RecoveryConfig that ``recovery`` (see :func:`make_planner`) asks for under
    ``preset``, or None for a bare planner."""
    from .recovery import RecoveryConfig

    if recovery is None:
        return preset.recovery
    if recovery is False:
        return None
    if recovery is True:
        return preset.recovery if preset.recovery is not None else \
            RecoveryConfig(deadline=preset.simulation.stuck)
    if isinstance(recovery, RecoveryConfig):
        return recovery
    raise ConfigurationError(f"recovery must be None, True, False or a RecoveryConfig, got "
                             f"{recovery!r}")


def resolve_config(name: str, robot: RobotLimits | None = None,
                   preset: str | Preset = DEFAULT_PRESET, *, recovery=None, **options) -> dict:
    """What :func:`resolved_config` of ``make_planner(name, robot, preset, recovery=recovery,
    **options)`` gives, without building the planner (no solver is constructed)."""
    preset_obj = get_preset(preset)
    robot = preset_obj.robot if robot is None else robot
    out = {"planner": name, "preset": preset_obj.name, "robot": to_plain(robot),
           "config": to_plain(make_config(name, preset_obj, **options))}
    wrap = _recovery_config(recovery, preset_obj)
    if wrap is not None:
        out["recovery"] = to_plain(wrap)
    return out


def make_planner_from_config(data: Mapping[str, Any]):
    """Rebuild a planner from :func:`resolved_config`'s dict (after JSON or TOML).

    The configuration is rebuilt field by field (no preset is consulted, so a planner made
    with an unregistered preset rebuilds too); the preset's name is kept as a label. A
    ``"recovery"`` entry (what :meth:`RecoveryPlanner.resolved_config
    <edwa_opt.recovery.RecoveryPlanner.resolved_config>` writes) wraps the planner in its
    recovery again; without one the planner is bare, whatever the preset says.
    """
    if not isinstance(data, Mapping) or "planner" not in data:
        raise ConfigurationError("a planner configuration needs at least a 'planner' entry")
    spec = planner_spec(data["planner"])
    preset_name = data.get("preset", DEFAULT_PRESET)
    robot = RobotLimits(**data["robot"]) if "robot" in data else get_preset(preset_name).robot
    recovery = data.get("recovery")
    if recovery is not None:
        from .recovery import RecoveryConfig

        recovery = from_plain(RecoveryConfig, recovery)
    if "config" not in data:
        return make_planner(spec.name, robot=robot, preset=preset_name,
                            recovery=False if recovery is None else recovery)
    config = from_plain(spec.config_class(), data["config"])
    planner = _build(spec, robot, config, preset_name)
    if recovery is None:
        return planner
    from .recovery import RecoveryPlanner

    return RecoveryPlanner(planner, recovery)
