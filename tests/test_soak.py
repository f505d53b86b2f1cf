"""Soak test (slow): many seeded scenes per planner, zero static collisions (issue 15).

``pytest -m slow tests/test_soak.py -s`` runs ≥ 1,000 seeded static scenes for each window
planner (dwa, edwa-error) and ≥ 100 for the NMPC, and asserts that none collides with a static
obstacle; on moving scenes the contact rate is measured and reported (printed, and written to
``$EDWA_SOAK_REPORT`` when set), not asserted: the planners are not designed for obstacles
whose motion they do not predict. ``EDWA_SOAK_SCALE`` (default 1) scales every count down for
a quick check, e.g. ``EDWA_SOAK_SCALE=0.02``. ``EDWA_SOAK_PRESET`` names the preset (default: the
library's, ``robust``, which predicts the obstacles at constant velocity; ``printed-values`` or
``paper`` score the paper's static snapshot); the episodes are simulated with its plant and
stuck criterion. (Under ``paper`` the static assertion fails by design: the program keeps
trajectories that pass through an obstacle as long as they end clear of it.) The contact rates per preset are in README's "Robustness" section
(``python -m comparisons.moving_contact`` measures them on these moving scenes).
"""

from __future__ import annotations

import json
import math
import os
import time

import pytest

from edwa_opt import DEFAULT_PRESET, get_preset, make_planner, random_scene, simulate
from edwa_opt.simulator import ERROR_OUTCOMES

pytestmark = pytest.mark.slow

SCALE = float(os.environ.get("EDWA_SOAK_SCALE", "1"))
STATIC = {"dwa": 1000, "edwa-error": 1000, "nmpc": 100}
MOVING = {"dwa": 200, "edwa-error": 200, "nmpc": 20}
STATIC_OBSTACLES, MOVING_SPLIT = 15, (10, 5)
BASE_SEED = 15_000  # scenes of this test are seeds BASE_SEED + k, k = 0 .. n-1
PRESET = get_preset(os.environ.get("EDWA_SOAK_PRESET", DEFAULT_PRESET))


def _count(n: int) -> int:
    return max(1, math.ceil(n * SCALE))


def _episodes(planner_name: str, n: int, n_static: int, n_moving: int) -> dict:
    planner = make_planner(planner_name, preset=PRESET)
    outcomes: dict[str, int] = {}
    failures = []
    t0 = time.perf_counter()
    for k in range(n):
        log = simulate(planner, random_scene(BASE_SEED + k, n_static, n_moving),
                       plant=PRESET.simulation.plant, stuck=PRESET.simulation.stuck)
        outcomes[log.outcome] = outcomes.get(log.outcome, 0) + 1
        if log.outcome == "collision" or log.outcome in ERROR_OUTCOMES:
            failures.append((BASE_SEED + k, log.outcome, log.message.splitlines()[-1]))
    return {"planner": planner_name, "preset": PRESET.name, "scenes": n, "n_static": n_static, "n_moving": n_moving,
            "outcomes": outcomes, "contact_rate": outcomes.get("collision", 0) / n,
            "failures": failures, "seconds": round(time.perf_counter() - t0, 1)}


def _report(entry: dict) -> None:
    print(json.dumps(entry))
    path = os.environ.get("EDWA_SOAK_REPORT")
    if path:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(entry) + "\n")


@pytest.mark.parametrize("planner_name", sorted(STATIC))
def test_no_static_collision_on_many_seeded_scenes(planner_name):
    entry = _episodes(planner_name, _count(STATIC[planner_name]), STATIC_OBSTACLES, 0)
    _report(entry)
    assert entry["outcomes"].get("collision", 0) == 0, entry["failures"]
    assert not any(entry["outcomes"].get(o) for o in ERROR_OUTCOMES), entry["failures"]


@pytest.mark.parametrize("planner_name", sorted(MOVING))
def test_contact_rate_on_moving_scenes_is_measured(planner_name):
    entry = _episodes(planner_name, _count(MOVING[planner_name]), *MOVING_SPLIT)
    _report(entry)
    # contacts with moving obstacles are measured, not forbidden; code errors are
    assert not any(entry["outcomes"].get(o) for o in ERROR_OUTCOMES), entry["failures"]
    assert sum(entry["outcomes"].values()) == entry["scenes"]
