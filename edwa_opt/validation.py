"""Small checks used by the configuration dataclasses; messages name the field and the range."""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Iterable

import numpy as np

from .errors import ConfigurationError, InputError, UnknownNameError


def require_number(name: str, value, *, lo: float = -math.inf, hi: float = math.inf,
                   lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``value`` as a float when it is a finite number inside the given interval."""
    lo_b, hi_b = ("(" if lo_open else "["), (")" if hi_open else "]")
    interval = f"{lo_b}{lo:g}, {hi:g}{hi_b}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise ConfigurationError(f"{name} must be a number in {interval}, got {value!r}")
    value = float(value)
    below = value <= lo if lo_open else value < lo
    above = value >= hi if hi_open else value > hi
    if below or above or (math.isinf(value) and not (math.isinf(lo) or math.isinf(hi))):
        raise ConfigurationError(f"{name} must be in {interval}, got {value!r}")
    return value


def require_int(name: str, value, *, lo: int = 0, hi: int | None = None) -> int:
    """Return ``value`` as a plain int when it is an integer in [lo, hi] (numpy integers, as
    drawn by a sweep, are accepted; bools and floats are not)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigurationError(f"{name} must be an integer >= {lo}, got {value!r}")
    value = int(value)
    if value < lo or (hi is not None and value > hi):
        rng = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise ConfigurationError(f"{name} must be an integer {rng}, got {value!r}")
    return value


def require_choice(name: str, value, choices: Iterable[str]) -> str:
    choices = tuple(choices)
    if value not in choices:
        raise ConfigurationError(f"{name} must be one of {choices}, got {value!r}")
    return value


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """An error for an unknown name that suggests the nearest valid one and lists them all."""
    valid = sorted(valid)
    near = difflib.get_close_matches(str(name), valid, n=1)
    hint = f" Did you mean {near[0]!r}?" if near else ""
    return UnknownNameError(f"unknown {kind} {name!r}.{hint} Valid {kind}s: {', '.join(valid)}")


_OBSERVATION_ARRAYS = ("state", "goal", "start", "obstacle_centers", "obstacle_radii",
                       "obstacle_velocities")


def require_finite_observation(observation) -> None:
    """Raise :class:`~edwa_opt.errors.InputError` when an observation's arrays hold NaN or inf.

    :class:`~edwa_opt.protocol.Observation` rejects them at construction; planners call this
    at the top of ``plan`` too, so that arrays replaced behind the constructor's back give a
    clear error instead of a NaN command (or a solver that never returns).
    """
    for name in _OBSERVATION_ARRAYS:
        value = getattr(observation, name, None)
        if value is not None and not np.all(np.isfinite(value)):
            raise InputError(f"observation.{name} must be finite, got {np.asarray(value).tolist()}")
