"""Exceptions of edwa-opt. Each subclasses the built-in a caller would expect to catch."""

from __future__ import annotations

__all__ = [
    "ConfigurationError",
    "InputError",
    "UnknownNameError",
    "ScenarioFileError",
    "OptionalDependencyError",
    "PathPlanningError",
]


# One class for every layer: a range error raised in formulations is an edwa_opt error too.
from formulations.checks import ConfigurationError  # noqa: E402


class InputError(ValueError):
    """Malformed runtime input to a planner or the simulator (NaN state, negative radius, ...)."""


class UnknownNameError(KeyError):
    """A planner or fixture name that is not registered; the message lists valid names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ScenarioFileError(ValueError):
    """A scenario file that cannot be read; the message names the file and the field."""


class OptionalDependencyError(ImportError):
    """An optional dependency is missing; the message says how to install it."""


class PathPlanningError(ValueError):
    """No global path: the start or goal lies in an obstacle or off the map, or the goal is
    unreachable; raised before a navigation episode starts."""
