"""Checks used by the configuration dataclasses: the number validator of
:mod:`formulations.checks` (one implementation for every layer) and the unknown-name error."""

from __future__ import annotations

import difflib
from typing import Iterable

import numpy as np

from formulations.checks import (require_bool, require_choice, require_int, require_number,
                                 require_optional_int)

from .errors import InputError, UnknownNameError

__all__ = ["require_number", "require_int", "require_optional_int", "require_choice",
           "require_bool", "require_finite_observation", "unknown_name"]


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
