"""Checks used by the configuration dataclasses: the number validator of
:mod:`formulations.checks` (one implementation for every layer) and the unknown-name error."""

from __future__ import annotations

import difflib
from typing import Iterable

import numpy as np

from formulations.checks import (require_bool, require_choice, require_int, require_number,
                                 require_optional_int)

from .errors import ConfigurationError, InputError, UnknownNameError

__all__ = ["require_number", "require_int", "require_optional_int", "require_choice",
           "require_bool", "observation_fault", "require_valid_observation", "WORKSPACE_LIMIT",
           "require_in_workspace", "unknown_name"]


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
    arr = np.asarray(values, dtype=float)
    if arr.size and not np.all(np.abs(arr) <= WORKSPACE_LIMIT):  # False for NaN too
        raise error(f"{name} must be finite with |value| <= {WORKSPACE_LIMIT:g} "
                    f"(the workspace limit), got {arr.tolist()}")


_OBSERVATION_ARRAYS = ("state", "goal", "start", "obstacle_centers", "obstacle_radii",
                       "obstacle_velocities", "walls")


def observation_fault(observation) -> str:
    """Why an observation must not reach a planner, or "" when it may.

    :class:`~edwa_opt.protocol.Observation` validates at construction, but a caller can bypass
    that (``object.__setattr__``, a duck-typed object): a NaN, or a coordinate beyond
    :data:`WORKSPACE_LIMIT` (1e155 once made Fatrop loop forever), would otherwise become a NaN
    command, a silent ``ok`` or a solver that never returns.
    """
    # The common case in one pass (a planner checks every step): float64 arrays, all within
    # the limit, radii positive. Anything else takes the per-array checks that name the fault.
    try:
        parts = []
        for name in _OBSERVATION_ARRAYS:
            a = getattr(observation, name, None)
            if a is not None:
                if type(a) is not np.ndarray or a.dtype != np.float64:
                    break
                parts.append(a.ravel())
        else:
            flat = np.concatenate(parts)
            radii = getattr(observation, "obstacle_radii", None)
            inside = not flat.size or -WORKSPACE_LIMIT <= flat.min() <= flat.max() \
                <= WORKSPACE_LIMIT    # False for NaN too
            if inside and (radii is None or not radii.size or radii.min() > 0):
                return ""
    except (TypeError, ValueError):
        pass
    for name in _OBSERVATION_ARRAYS:
        value = getattr(observation, name, None)
        if value is None:
            continue
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return f"observation.{name} is not numeric ({type(value).__name__})"
        if arr.size and not np.all(np.abs(arr) <= WORKSPACE_LIMIT):  # False for NaN too
            bad = "non-finite" if not np.all(np.isfinite(arr)) else "out-of-workspace"
            return (f"observation.{name} must be finite with |value| <= {WORKSPACE_LIMIT:g} "
                    f"(it has {bad} entries), got {arr.tolist()}")
    radii = np.asarray(getattr(observation, "obstacle_radii", ()), dtype=float)
    if radii.size and not np.all(radii > 0):
        return "observation.obstacle_radii has entries <= 0"
    return ""


def require_valid_observation(observation) -> None:
    """Raise :class:`~edwa_opt.errors.InputError` when :func:`observation_fault` finds a fault.

    Every built-in planner calls this at the top of ``plan``: malformed input is an error with
    a clear message (inside :func:`edwa_opt.simulate` it ends the episode as
    ``planner_error``, with a recorded braking step), never a command computed from it.
    """
    fault = observation_fault(observation)
    if fault:
        raise InputError(fault)
