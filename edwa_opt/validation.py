"""Checks used by the configuration dataclasses: the number validator of
:mod:`formulations.checks` (one implementation for every layer) and the unknown-name error."""

from __future__ import annotations

import difflib
from typing import Iterable

from formulations.checks import (require_bool, require_choice, require_int, require_number,
                                 require_optional_int)

from .errors import UnknownNameError

__all__ = ["require_number", "require_int", "require_optional_int", "require_choice",
           "require_bool", "unknown_name"]


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """An error for an unknown name that suggests the nearest valid one and lists them all."""
    valid = sorted(valid)
    near = difflib.get_close_matches(str(name), valid, n=1)
    hint = f" Did you mean {near[0]!r}?" if near else ""
    return UnknownNameError(f"unknown {kind} {name!r}.{hint} Valid {kind}s: {', '.join(valid)}")
