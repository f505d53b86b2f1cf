"""The one validator of configuration values, used by every layer (formulations, edwa_opt,
comparisons).

Numbers may be Python or numpy scalars (``numbers.Real`` / ``numbers.Integral``: a sweep draws
``numpy.int64``); bools, NaN and (unless allowed) infinities are rejected. Each check returns
the plain Python value (float, int, str, bool), so a configuration holds no numpy scalars and
compares, hashes and serialises as written. Messages name the field as the user typed it.
"""

from __future__ import annotations

import math
import numbers
from typing import Iterable

__all__ = ["ConfigurationError", "require_number", "require_int", "require_choice",
           "require_bool", "require_optional_int"]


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


def require_int(name: str, value, lo: int | None = 0, hi: int | None = None) -> int:
    """``value`` as a plain int when it is an integer (Python or numpy, not bool) in [lo, hi]."""
    if hi is not None and lo is not None:
        rng = f" [{lo}, {hi}]"
    elif lo is not None:
        rng = f" >= {lo}"
    else:
        rng = f" <= {hi}" if hi is not None else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigurationError(f"{name} must be an integer{rng}, got {value!r}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigurationError(f"{name} must be an integer{rng}, got {value!r}")
    return value


def require_optional_int(name: str, value, lo: int | None = 0, hi: int | None = None):
    """None, or :func:`require_int`."""
    return None if value is None else require_int(name, value, lo, hi)


def require_choice(name: str, value, choices: Iterable[str]) -> str:
    """``value`` when it is one of ``choices``."""
    choices = tuple(choices)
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

    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True or False, got {value!r}")
    return bool(value)
