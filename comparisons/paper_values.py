"""The paper's published numbers, in one place, to print beside ours (never to tune against).

Source: Tables 1 and 2 and Section 4 of "Enhanced DWA algorithm for local path planning of
mobile robot" (Industrial Robot 50/1, 2023), as transcribed in ``DESIGN.md``. The paper only
compares DWA and EDWA; it has no NMPC, so NMPC rows carry no paper values.

Reading of "running time": Table 1 prints 376 / 340 (DWA) and 399 / 373 (EDWA) with the unit
"(s)", and Section 4 says the time increases by 6.12 % and 9.71 %. At dt = 0.1 s and the
paper's v ≤ 0.5 m/s on a 14.1 m diagonal, 376 s would mean an average speed of 0.04 m/s, while
376 control steps (37.6 s) means 0.37 m/s; the figures' time axes (0-400) count steps too.
We therefore compare the paper's running time with our number of control steps to the goal,
and report the simulated seconds beside it.

Table 2's third row is printed "DWA number of dramatic changes in angular velocity" but, by
its position and by Section 4's text (a 16.7 % and 60 % reduction in linear-velocity changes:
6 → 5, 5 → 2), it is DWA's count of linear-velocity changes.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["PAPER_DT", "PAPER_SCENES", "PAPER_PLANNERS", "PAPER_TABLE_1", "PAPER_TABLE_2", "PAPER_XI",
           "PAPER_TIME_INCREASE", "PAPER_ALIASES", "PAPER_SCENE_ALIASES", "paper_value"]

PAPER_SCENES = ("paper_scene_1", "paper_scene_2")
#: Fixtures that stand for the paper's Scenes 1 and 2 too: the program's population's scenes
#: that match the text (:func:`edwa_opt.fixtures.program_scene_1`), set beside the same values.
PAPER_SCENE_ALIASES = MappingProxyType({"program_scene_1": "paper_scene_1",
                                        "program_scene_2": "paper_scene_2"})
#: The paper's control period, s: its running times are steps of this period (see above).
PAPER_DT = 0.1
PAPER_PLANNERS = ("dwa", "edwa")
# Our planners that implement the paper's EDWA under another reading of eq. 10: they are set
# beside the paper's EDWA numbers too.
PAPER_ALIASES = MappingProxyType({"edwa-error": "edwa"})

# Table 1: standard deviation of ω (rad/s) and running time (read as control steps).
PAPER_TABLE_1 = MappingProxyType({
    ("dwa", "paper_scene_1"): MappingProxyType({"omega_std": 0.1123, "running_time": 376}),
    ("dwa", "paper_scene_2"): MappingProxyType({"omega_std": 0.0834, "running_time": 340}),
    ("edwa", "paper_scene_1"): MappingProxyType({"omega_std": 0.0767, "running_time": 399}),
    ("edwa", "paper_scene_2"): MappingProxyType({"omega_std": 0.0651, "running_time": 373}),
})

# Eq. 15, ξ = (σ_DWA − σ_EDWA)/σ_DWA, as stated in Section 4 ("about 31.7 % and 21.9 %").
PAPER_XI = MappingProxyType({"paper_scene_1": 0.317, "paper_scene_2": 0.219})

# Section 4: EDWA's running time is 6.12 % and 9.71 % longer than DWA's.
PAPER_TIME_INCREASE = MappingProxyType({"paper_scene_1": 0.0612, "paper_scene_2": 0.0971})

# Table 2: number of dramatic changes (threshold 0.005 rad/s and 0.005 m/s).
PAPER_TABLE_2 = MappingProxyType({
    ("dwa", "paper_scene_1"): MappingProxyType({"omega_changes": 7, "v_changes": 6}),
    ("dwa", "paper_scene_2"): MappingProxyType({"omega_changes": 4, "v_changes": 5}),
    ("edwa", "paper_scene_1"): MappingProxyType({"omega_changes": 6, "v_changes": 5}),
    ("edwa", "paper_scene_2"): MappingProxyType({"omega_changes": 2, "v_changes": 2}),
})


def paper_value(planner: str, scene: str, quantity: str):
    """The paper's value of ``quantity`` for ``planner`` on ``scene``, or None if it has none.

    ``quantity`` is one of ``omega_std``, ``running_time``, ``omega_changes``, ``v_changes``,
    ``xi`` (EDWA over DWA) or ``time_increase`` (EDWA over DWA).

    Examples
    --------
    >>> paper_value("edwa", "paper_scene_1", "omega_std")
    0.0767
    >>> paper_value("nmpc", "paper_scene_1", "omega_std") is None
    True
    >>> paper_value("edwa-error", "paper_scene_2", "v_changes")
    2
    """
    planner = PAPER_ALIASES.get(planner, planner)
    scene = PAPER_SCENE_ALIASES.get(scene, scene)
    if quantity == "xi":
        return PAPER_XI.get(scene) if planner == "edwa" else None
    if quantity == "time_increase":
        return PAPER_TIME_INCREASE.get(scene) if planner == "edwa" else None
    for table in (PAPER_TABLE_1, PAPER_TABLE_2):
        entry = table.get((planner, scene))
        if entry is not None and quantity in entry:
            return entry[quantity]
    return None
