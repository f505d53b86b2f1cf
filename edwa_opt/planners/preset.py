"""The paper preset shared by every planner, written once so that equal footing holds by
construction: the window search (``dwa``, ``edwa``) and the NMPC take their defaults for the
control period, horizon, weights, safe distance and collision margin from here.

Why each value is what it is: see the preset table in :mod:`edwa_opt.planners.window_planner`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SharedPreset", "PAPER_PRESET"]


@dataclass(frozen=True, slots=True)
class SharedPreset:
    """Values every planner shares by default.

    Attributes
    ----------
    dt : float
        Control period, s (Section 4).
    horizon : float
        Prediction time T, s (the classic DWA program's 3.0 s).
    alpha, beta, gamma : float
        Weights of heading (or Dh), clearance and velocity (Section 4).
    safe_distance : float
        L of eq. 6, m.
    margin : float
        A predicted gap below this counts as contact, m (above the simulator's 1 mm check).
    """

    dt: float = 0.1
    horizon: float = 3.0
    alpha: float = 0.4
    beta: float = 0.3
    gamma: float = 0.4
    safe_distance: float = 1.0
    margin: float = 0.01

    @property
    def horizon_steps(self) -> int:
        """T / dt control periods."""
        return round(self.horizon / self.dt)


PAPER_PRESET = SharedPreset()
