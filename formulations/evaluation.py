"""What the window search's evaluation step returns, and the read-only arrays it is made of.

:class:`SampleEvaluation` is shared by the project's rules (:func:`formulations.search.
evaluate_samples`) and the classic program's (:class:`formulations.program_rules.
ProgramEvaluation` adds its end clearance and braking distance), so that the scoring and the
selection take either.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

__all__ = ["SampleEvaluation", "frozen", "frozen_terms"]


def frozen(array, copy: bool = False) -> np.ndarray:
    """``array`` as a read-only ndarray (a copy when ``copy``)."""
    out = np.array(array) if copy else np.asarray(array)
    out.setflags(write=False)
    return out


def frozen_terms(terms: Mapping) -> Mapping[str, np.ndarray]:
    """Read-only float arrays of the shape of ``terms["velocity"]`` (scalars broadcast)."""
    shape = np.shape(terms["velocity"])
    out = {}
    for key, value in terms.items():
        value = np.asarray(value, dtype=float)
        out[key] = frozen(value if value.shape == shape else np.broadcast_to(value, shape))
    return MappingProxyType(out)


@dataclass(frozen=True, slots=True)
class SampleEvaluation:
    """Prediction, admissibility and raw terms of S commands (steps 2-4, before normalising).

    Attributes
    ----------
    commands : ndarray (S, 2)
    end_poses : ndarray (S, 3)
        Pose at the end of each predicted trajectory.
    min_gap : ndarray (S,)
        Smallest robot-to-obstacle gap over the horizon, saturated at the safe distance L,
        m: ``min(l, L)``, all that eq. 6 uses (pairs that cannot come within L are skipped).
    contact_length : ndarray (S,)
        Arc length before the first contact (dist(v, ω) of eq. 3), m; ``inf`` when none.
        Static obstacles beyond the braking length (:func:`~formulations.window.braking_length`)
        that stay farther than L from the whole arc are skipped, so contacts that far, which
        cannot change admissibility, may show as ``inf``.
    collision : ndarray (S,) of bool
        ``min_gap <= collision_margin``.
    braking : ndarray (S,) of bool
        Fails V_m (eq. 3).
    terms : Mapping[str, ndarray (S,)]
        Raw terms of :func:`formulations.costs.objective_terms` (the keys of
        :data:`formulations.costs.TERM_KEYS`); ``progress`` as ``settings.progress_mode``
        measures it, floored at 0.
    """

    commands: np.ndarray
    end_poses: np.ndarray
    min_gap: np.ndarray
    contact_length: np.ndarray
    collision: np.ndarray
    braking: np.ndarray
    terms: Mapping[str, np.ndarray]

    @property
    def admissible(self) -> np.ndarray:
        """Samples in V_r: no collision and braking-admissible."""
        return ~(self.collision | self.braking)
