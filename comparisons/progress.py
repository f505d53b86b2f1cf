"""A one-line progress report on stderr, rewritten in place, shared by the benchmarks."""

from __future__ import annotations

import sys
import time
from typing import Callable

__all__ = ["progress_line"]


def progress_line(label: str, enabled: bool = True) -> Callable[[str], None] | None:
    """A function that writes ``"<label>: <text>"`` over the current stderr line (at most
    five times a second, so that a fast loop does not flood the terminal), or None when
    ``enabled`` is false."""
    if not enabled:
        return None
    last = [0.0]

    def say(text: str) -> None:
        now = time.perf_counter()
        if now - last[0] > 0.2:
            last[0] = now
            sys.stderr.write(f"\r\x1b[K{label}: {text}")
            sys.stderr.flush()
    return say
