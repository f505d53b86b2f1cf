"""The built-in planners: the window search (``dwa``, ``edwa``, ``edwa-error``), the NMPC
(``nmpc``, ``nmpc-dwa``, ``nmpc-seeded``) and ``goal-seeking``.

Their specs are data in :mod:`edwa_opt.planners.builtin`, which the registry imports; this
package imports nothing of the registry (no import cycle) and no solver.
"""

from .builtin import BUILTIN_SPECS

__all__ = ["BUILTIN_SPECS"]
