"""Equal footing by construction: every planner's defaults come from one shared preset."""

from __future__ import annotations

import math

import pytest

from edwa_opt import make_config
from edwa_opt.planners.preset import PAPER_PRESET


@pytest.mark.parametrize("name", ["dwa", "edwa", "edwa-error"])
def test_window_search_defaults_are_the_shared_preset(name):
    c = make_config(name)
    assert (c.dt, c.alpha, c.beta, c.gamma, c.safe_distance, c.collision_margin) == (
        PAPER_PRESET.dt, PAPER_PRESET.alpha, PAPER_PRESET.beta, PAPER_PRESET.gamma,
        PAPER_PRESET.safe_distance, PAPER_PRESET.margin)
    assert math.isclose(c.horizon_steps * c.dt, PAPER_PRESET.horizon)


@pytest.mark.parametrize("name", ["nmpc", "nmpc-dwa", "nmpc-seeded"])
def test_nmpc_defaults_are_the_shared_preset(name):
    c = make_config(name)
    assert (c.dt, c.horizon, c.alpha, c.beta, c.gamma, c.safe_distance, c.margin) == (
        PAPER_PRESET.dt, PAPER_PRESET.horizon, PAPER_PRESET.alpha, PAPER_PRESET.beta,
        PAPER_PRESET.gamma, PAPER_PRESET.safe_distance, PAPER_PRESET.margin)


def test_the_preset_is_the_papers_section_4():
    assert (PAPER_PRESET.dt, PAPER_PRESET.alpha, PAPER_PRESET.beta, PAPER_PRESET.gamma) == \
        (0.1, 0.4, 0.3, 0.4)
    assert PAPER_PRESET.horizon_steps == 30
