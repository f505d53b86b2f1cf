"""Elementwise maths that works on numpy arrays and on CasADi symbols alike.

The dynamics and the cost terms are written once against these helpers, so that the window
search (numpy, vectorised over samples) and the NMPC (CasADi SX/MX symbols) evaluate the same
expressions. CasADi is never imported here: a value is treated as symbolic when its type comes
from the ``casadi`` module, which is only possible once the caller has imported CasADi itself.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

__all__ = [
    "is_symbolic",
    "sin",
    "cos",
    "sqrt",
    "fabs",
    "exp",
    "log1p",
    "atan2",
    "fmin",
    "fmax",
    "if_else",
    "wrap_angle",
    "sinc",
]


def is_symbolic(*values: Any) -> bool:
    """Return True when any value is a CasADi symbol or matrix (SX, MX, DM)."""
    return any(type(v).__module__.split(".")[0] == "casadi" for v in values)


def _ca():
    # Only reached for symbolic input, so casadi is already imported by the caller.
    return sys.modules["casadi"]


def sin(x):
    return _ca().sin(x) if is_symbolic(x) else np.sin(x)


def cos(x):
    return _ca().cos(x) if is_symbolic(x) else np.cos(x)


def sqrt(x):
    return _ca().sqrt(x) if is_symbolic(x) else np.sqrt(x)


def fabs(x):
    return _ca().fabs(x) if is_symbolic(x) else np.abs(x)


def exp(x):
    return _ca().exp(x) if is_symbolic(x) else np.exp(x)


def log1p(x):
    """log(1 + x), accurate for small x."""
    return _ca().log1p(x) if is_symbolic(x) else np.log1p(x)


def atan2(y, x):
    return _ca().atan2(y, x) if is_symbolic(y, x) else np.arctan2(y, x)


def fmin(a, b):
    return _ca().fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def fmax(a, b):
    return _ca().fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def if_else(cond, a, b):
    """``a`` where ``cond`` holds, else ``b`` (both branches are evaluated)."""
    if is_symbolic(cond, a, b):
        return _ca().if_else(cond, a, b)
    return np.where(cond, a, b)


def wrap_angle(angle):
    """Wrap an angle to [-π, π] (smooth away from ±π: atan2 of its sine and cosine)."""
    return atan2(sin(angle), cos(angle))


def sinc(x):
    """Unnormalised sinc, sin(x)/x, equal to 1 at x = 0 and smooth there.

    On symbols the small-|x| branch is the Taylor series 1 - x²/6 + x⁴/120, whose error below
    |x| = 1e-3 is under 1e-19, so the switch is invisible to value and derivative alike.
    """
    if is_symbolic(x):
        ca = _ca()
        small = 1 - x**2 / 6 + x**4 / 120
        # Guard the division so that the unused branch never produces NaN derivatives.
        safe = ca.if_else(ca.fabs(x) < 1e-3, 1.0, x)
        return ca.if_else(ca.fabs(x) < 1e-3, small, ca.sin(safe) / safe)
    return np.sinc(np.asarray(x, dtype=float) / np.pi)
