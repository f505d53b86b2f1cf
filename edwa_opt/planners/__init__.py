"""Built-in planners, registered in the factory when this package is imported.

Each spec names its class and configuration by import path, so importing this package is
cheap and imports no solver.
"""

from __future__ import annotations

from ..registry import PlannerSpec, register_planner

BUILTIN_SPECS = (
    PlannerSpec(
        name="goal-seeking",
        entry_point="edwa_opt.planners.goal_seeking:GoalSeekingPlanner",
        config="edwa_opt.planners.goal_seeking:GoalSeekingConfig",
        description="proportional goal seeking, no obstacle avoidance (baseline)",
    ),
    PlannerSpec(
        name="dwa",
        entry_point="edwa_opt.planners.window_planner:WindowSearchPlanner",
        config="edwa_opt.planners.window_planner:WindowSearchConfig",
        description="DWA: discrete search over the admissible window, heading term (eq. 1-8)",
    ),
    PlannerSpec(
        name="edwa",
        entry_point="edwa_opt.planners.window_planner:WindowSearchPlanner",
        config="edwa_opt.planners.window_planner:WindowSearchConfig",
        defaults={"heading_term": "dh"},
        description="EDWA: the DWA search with the distance-weighted heading Dh (eq. 9-14)",
    ),
    PlannerSpec(
        name="edwa-error",
        entry_point="edwa_opt.planners.window_planner:WindowSearchPlanner",
        config="edwa_opt.planners.window_planner:WindowSearchConfig",
        defaults={"heading_term": "dh", "reading": "error"},
        description="EDWA with eq. 10 read as the text intends: Dist weights the heading error",
    ),
    PlannerSpec(
        name="nmpc",
        entry_point="edwa_opt.planners.nmpc:NmpcPlanner",
        config="edwa_opt.planners.nmpc:NmpcConfig",
        description="CasADi NMPC over N = T/dt commands, EDWA's distance-weighted heading cost",
    ),
    PlannerSpec(
        name="nmpc-dwa",
        entry_point="edwa_opt.planners.nmpc:NmpcPlanner",
        config="edwa_opt.planners.nmpc:NmpcConfig",
        defaults={"heading_term": "heading"},
        description="CasADi NMPC with DWA's plain heading term (eq. 5)",
    ),
    PlannerSpec(
        name="nmpc-seeded",
        entry_point="edwa_opt.planners.nmpc:NmpcPlanner",
        config="edwa_opt.planners.nmpc:NmpcConfig",
        defaults={"seeding": "grid"},
        description="CasADi NMPC seeded each step from the best EDWA grid sample (hybrid)",
    ),
)

for _spec in BUILTIN_SPECS:
    register_planner(_spec)
