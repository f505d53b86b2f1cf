"""The one validator of configuration values, used by every layer (formulations, edwa_opt,
comparisons).

Numbers may be Python or numpy scalars (``numbers.Real`` / ``numbers.Integral``: a sweep draws
``numpy.int64``); bools, NaN and (unless allowed) infinities are rejected. Each check returns
the plain Python value (float, int, str, bool), so a configuration holds no numpy scalars and
compares, hashes and serialises as written. Messages name the field as the user typed it.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import numbers
from typing import Iterable, Iterator

__all__ = ["ConfigurationError", "require_number", "require_int", "require_choice",
           "require_bool", "require_optional_int", "recording_rules"]

# Where the checks below report the rule they apply (inside recording_rules() only), so that
# documentation lists each field's allowed range from the validators themselves.
_RULES: contextvars.ContextVar[list | None] = contextvars.ContextVar("rules", default=None)


@contextlib.contextmanager
def recording_rules() -> Iterator[list[tuple[str, str]]]:
    """Record ``(name, allowed)`` for every check run inside the block.

    ``allowed`` is the text of the check's error message (``"(0, inf)"``, ``"an integer >=
    1"``, ``"one of ('sum', 'none')"``, ``"True or False"``); constructing a configuration
    inside the block lists the rules of its fields.
    """
    rules: list[tuple[str, str]] = []
    token = _RULES.set(rules)
    try:
        yield rules
    finally:
        _RULES.reset(token)


def _note(name: str, allowed: str) -> None:
    rules = _RULES.get()
    if rules is not None:
        rules.append((name, allowed))


class ConfigurationError(ValueError):
    """Invalid configuration: a field outside its allowed range, an unknown option.

    Re-exported as :class:`edwa_opt.ConfigurationError` (the same class)."""


def _interval(lo, hi, lo_open, hi_open) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def require_number(name: str, value, lo: float = -math.inf, hi: float = math.inf,
                   lo_open: bool = False, hi_open: bool = False, *,
                   allow_inf: bool = False) -> float:
    """``value`` as a float when it is a real number (not bool, not NaN) in the interval.

    Infinity is rejected unless ``allow_inf`` (and then only where the interval reaches it).

    Examples
    --------
    >>> require_number("dt", 0.1, 0.0, lo_open=True)
    0.1
    >>> require_number("dt", 0.0, 0.0, lo_open=True)
    Traceback (most recent call last):
    ...
    formulations.checks.ConfigurationError: dt must be in (0, inf), got 0.0
    """
    hi_open = hi_open or (math.isinf(hi) and not allow_inf)
    lo_open = lo_open or (math.isinf(lo) and not allow_inf)
    interval = _interval(lo, hi, lo_open, hi_open)
    _note(name, interval)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigurationError(f"{name} must be a number in {interval}, got {value!r}")
    value = float(value)
    if math.isnan(value):
        raise ConfigurationError(f"{name} must be a number in {interval}, got nan")
    if math.isinf(value) and not allow_inf:
        raise ConfigurationError(f"{name} must be finite, in {interval}, got {value!r}")
    below = value <= lo if lo_open else value < lo
    above = value >= hi if hi_open else value > hi
    if below or above:
        raise ConfigurationError(f"{name} must be in {interval}, got {value!r}")
    return value


def _int_rule(lo: int | None, hi: int | None) -> str:
    if hi is not None and lo is not None:
        return f"an integer [{lo}, {hi}]"
    if lo is not None:
        return f"an integer >= {lo}"
    return f"an integer <= {hi}" if hi is not None else "an integer"


def require_int(name: str, value, lo: int | None = 0, hi: int | None = None) -> int:
    """``value`` as a plain int when it is an integer (Python or numpy, not bool) in [lo, hi]."""
    rule = _int_rule(lo, hi)
    _note(name, rule)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigurationError(f"{name} must be {rule}, got {value!r}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigurationError(f"{name} must be {rule}, got {value!r}")
    return value


def require_optional_int(name: str, value, lo: int | None = 0, hi: int | None = None):
    """None, or :func:`require_int`."""
    _note(name, "None or " + _int_rule(lo, hi))
    return None if value is None else require_int(name, value, lo, hi)


def require_choice(name: str, value, choices: Iterable[str]) -> str:
    """``value`` when it is one of ``choices``."""
    choices = tuple(choices)
    _note(name, f"one of {choices}")
    if not isinstance(value, str) or value not in choices:
        raise ConfigurationError(f"{name} must be one of {choices}, got {value!r}")
    return value


def require_optional_bool(name: str, value):
    """None, or :func:`require_bool`."""
    if value is None:
        return None
    import numpy as np

    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True, False or None, got {value!r}")
    return bool(value)


def require_bool(name: str, value) -> bool:
    """``value`` when it is True or False (numpy bools accepted, returned as bool)."""
    import numpy as np

    _note(name, "True or False")
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True or False, got {value!r}")
    return bool(value)
