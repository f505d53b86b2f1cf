"""The built-in planners, as data: the registry (:mod:`edwa_opt.registry`) imports this.

Each spec names its class and configuration by import path, so importing this module is
cheap and imports no solver. ``defaults`` are flat options over the preset.
"""

from __future__ import annotations

from ..planner_spec import PlannerSpec

__all__ = ["BUILTIN_SPECS"]

_WINDOW = ("edwa_opt.planners.window_planner:WindowSearchPlanner",
           "edwa_opt.planners.window_planner:WindowSearchConfig")
_NMPC = ("edwa_opt.planners.nmpc:NmpcPlanner", "edwa_opt.planners.nmpc:NmpcConfig")

BUILTIN_SPECS: tuple[PlannerSpec, ...] = (
    PlannerSpec(
        name="goal-seeking",
        entry_point="edwa_opt.planners.goal_seeking:GoalSeekingPlanner",
        config="edwa_opt.planners.goal_seeking:GoalSeekingConfig",
        description="proportional goal seeking, no obstacle avoidance (baseline)",
    ),
    PlannerSpec(
        name="dwa", entry_point=_WINDOW[0], config=_WINDOW[1],
        description="DWA: discrete search over the admissible window, heading term (eq. 1-8)",
    ),
    PlannerSpec(
        name="edwa", entry_point=_WINDOW[0], config=_WINDOW[1],
        defaults={"heading_term": "dh"},
        description="EDWA: the DWA search with the distance-weighted heading Dh (eq. 9-14)",
    ),
    PlannerSpec(
        name="edwa-error", entry_point=_WINDOW[0], config=_WINDOW[1],
        defaults={"heading_term": "dh", "reading": "error", "heading_rule": "eq7"},
        description="EDWA with eq. 10 read as the text intends: Dist weights the heading error",
    ),
    PlannerSpec(
        name="nmpc", entry_point=_NMPC[0], config=_NMPC[1],
        defaults={"heading_term": "dh"},
        description="CasADi NMPC over N = T/dt commands, EDWA's distance-weighted heading cost",
    ),
    PlannerSpec(
        name="nmpc-dwa", entry_point=_NMPC[0], config=_NMPC[1],
        defaults={"heading_term": "heading"},
        description="CasADi NMPC with DWA's plain heading term (eq. 5)",
    ),
    PlannerSpec(
        name="nmpc-window", entry_point=_NMPC[0], config=_NMPC[1],
        # EDWA's objective: the window search's weights (its progress weight, 0 in the
        # presets, not the NMPC's), normalised by the step's window sums
        defaults={"heading_term": "dh", "objective_form": "window", "progress": 0.0},
        description="CasADi NMPC optimising EDWA's own G (eq. 9, normalised by the step's "
                    "window sums, eq. 12-14)",
    ),
    PlannerSpec(
        name="nmpc-smooth", entry_point=_NMPC[0], config=_NMPC[1],
        defaults={"heading_term": "dh", "objective_form": "smooth"},
        description="CasADi NMPC (nmpc's objective) with a penalty on command changes",
    ),
    PlannerSpec(
        name="nmpc-seeded", entry_point=_NMPC[0], config=_NMPC[1],
        defaults={"heading_term": "dh", "seeding": "grid"},
        description="CasADi NMPC seeded each step from the best EDWA grid sample (hybrid)",
    ),
)
