"""Small checks used by the configuration dataclasses; messages name the field and the range."""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Iterable

from .errors import ConfigurationError, UnknownNameError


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


#: Largest coordinate magnitude accepted anywhere a position, radius or bound enters (m):
#: scenarios, obstacles, observations and scenario files. Beyond it float64 squares of
#: distances lose every digit the collision checks need (and at about 1e155 they overflow,
#: which once made a solver loop forever); no map of a ground robot comes near 1 000 km.
WORKSPACE_LIMIT = 1e6


def require_in_workspace(name: str, values, error=ConfigurationError) -> None:
    """Raise ``error`` unless every entry of ``values`` is finite with magnitude at most
    :data:`WORKSPACE_LIMIT` metres (or m/s for velocities)."""
    import numpy as np

    arr = np.asarray(values, dtype=float)
    if arr.size and not np.all(np.abs(arr) <= WORKSPACE_LIMIT):  # False for NaN too
        raise error(f"{name} must be finite with |value| <= {WORKSPACE_LIMIT:g} "
                    f"(the workspace limit), got {arr.tolist()}")
