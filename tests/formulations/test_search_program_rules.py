"""The program's rules as options of the window search (formulations.search wiring of
formulations.program_rules): each option changes what the search chooses as the rule's
definition says, on hand-built cases whose numbers are worked out here."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from formulations.checks import ConfigurationError
from formulations.search import SearchSettings, check_rules, window_search
from tests import paper

LIM = SimpleNamespace(v_min=0.0, v_max=1.0, omega_max=math.radians(20), linear_accel=0.2,
                      angular_accel=math.radians(50))
DEG = math.pi / 180


def _settings(**changes) -> SearchSettings:
    base = dict(dt=0.1, horizon_steps=30, dv=0.01, domega=DEG, integrator="euler",
                prediction="static", collision_margin=0.0)
    base.update(changes)
    return paper.settings(**base)


def _search(commands, centers, radii, weights, settings, goal=(10.0, 0.0), pose=(0, 0, 0),
            velocity=(0.0, 0.0)):
    return window_search(list(pose), list(velocity), list(goal), [0.0, 0.0], centers, radii,
                         LIM, weights, settings, commands=commands)


# Straight commands from (0, 0, 0) held 3 s end at (3 v, 0) whatever the integrator.
SLOW, FAST = [0.1, 0.0], [0.3, 0.0]          # ends (0.3, 0) and (0.9, 0)
DISC = ([[0.55, 0.55]], [0.5])               # passes 0.05 m from both paths at x = 0.55


def test_end_clearance_scores_where_the_trajectory_ends_not_where_it_passes():
    # Clearance only (α = γ = 0). Swept: SLOW keeps |(0.25, 0.55)| − 0.5 = 0.1042 m, FAST
    # passes the disc at 0.05 m, so SLOW wins. End: SLOW ends 0.1042 m away, FAST ends
    # |(0.35, 0.55)| − 0.5 = 0.1519 m away, so FAST wins.
    w = paper.weights(alpha=0.0, beta=1.0, gamma=0.0, safe_distance=1.0)
    swept = _search([SLOW, FAST], *DISC, w, _settings())
    end = _search([SLOW, FAST], *DISC, w, _settings(clearance_rule="end",
                                                     clearance_cap=1.0))
    slow_gap, fast_end = math.hypot(0.25, 0.55) - 0.5, math.hypot(0.35, 0.55) - 0.5
    assert swept.min_gap == pytest.approx([slow_gap, 0.05], abs=1e-9)
    assert end.min_gap == pytest.approx([slow_gap, fast_end], abs=1e-9)
    assert swept.chosen == 0 and end.chosen == 1


def test_end_clearance_is_capped_at_the_cap():
    w = paper.weights(alpha=0.0, beta=1.0, gamma=0.0, safe_distance=2.0)
    r = _search([SLOW], [[0.3, 3.0]], [0.5], w, _settings(clearance_rule="end",
                                                          clearance_cap=0.75))
    assert r.min_gap[0] == pytest.approx(0.75)            # 2.5 m away, capped at 0.75 m


def test_end_braking_keeps_a_trajectory_that_passes_through_a_disc_but_ends_clear():
    # A 0.1 m disc at (0.45, 0) lies on FAST's path; FAST ends 0.9 − 0.45 − 0.1 = 0.35 m from
    # it. Braking 0.3 m/s at 0.2 m/s² in 0.1 s periods: 15 periods, Σ v dt = 0.45 − 0.21 =
    # 0.24 m < 0.35 m, so the program keeps it; the project's horizon check removes it.
    disc = ([[0.45, 0.0]], [0.1])
    w = paper.weights()
    window = _search([FAST], *disc, w, _settings())
    program = _search([FAST], *disc, w, _settings(admissibility="end_braking"))
    assert window.collision[0] and not window.feasible
    assert program.admissible[0] and program.feasible
    # At 0.2 m (end 0.6 − 0.45 − 0.1 = 0.05 m away from it)... on a path ending 0.05 m clear:
    # braking 0.2 m/s: 10 periods, 0.2 − 0.09 = 0.11 m > 0.05 m: inadmissible (braking).
    short = _search([[0.2, 0.0]], [[0.75, 0.0]], [0.1], w, _settings(admissibility="end_braking"))
    assert short.braking[0] and not short.collision[0]


def test_end_braking_alone_keeps_the_swept_clearance_term():
    w = paper.weights(alpha=0.0, beta=1.0, gamma=0.0, safe_distance=1.0)
    r = _search([SLOW, FAST], *DISC, w, _settings(admissibility="end_braking"))
    assert r.min_gap[1] == pytest.approx(0.05, abs=1e-9)  # swept, not the end's 0.1519 m
    assert r.chosen == 0


def test_program_grid_steps_from_the_lower_edges():
    # At rest: v ∈ [0, 0.02] (a·dt), ω ∈ [−5°, 5°] (b·dt); steps 0.01 m/s and 1°/s give
    # 3 × 11 samples and nothing else (no extra current or braking command).
    r = window_search([0, 0, 0], [0, 0], [10, 0], [0, 0], [], [], LIM, paper.weights(),
                      _settings(grid_rule="program"))
    assert r.n_samples == 33
    assert sorted(set(np.round(r.commands[:, 0], 12))) == [0.0, 0.01, 0.02]
    assert np.allclose(sorted(set(np.round(r.commands[:, 1] / DEG, 9))), np.arange(-5, 6))
    assert r.command.tolist() == pytest.approx([0.02, 0.0])   # straight at the goal ahead


def test_program_heading_is_degrees_and_ranks_like_eq7_after_eq12():
    # Goal straight up: an end pose facing +x is 90° off, so the program scores 180 − 90 = 90
    # where eq. 7 scores 1 − 1/2 = 0.5.
    cmds = [[0.0, 0.0], [0.0, 0.1], [0.0, -0.1]]
    w = paper.weights()
    eq7 = _search(cmds, [], [], w, _settings(), goal=(0.0, 10.0))
    deg = _search(cmds, [], [], w, _settings(heading_rule="program"), goal=(0.0, 10.0))
    assert eq7.terms["heading"][0] == pytest.approx(0.5)
    assert deg.terms["heading"][0] == pytest.approx(90.0)
    assert deg.terms["heading"] == pytest.approx(180 * eq7.terms["heading"])
    assert deg.chosen == eq7.chosen == 1                    # turning towards +y (ω > 0)
    assert np.allclose(deg.scores, eq7.scores, rtol=1e-12)  # eq. 12 cancels the factor 180
    # Without normalisation the degrees outweigh the other terms: the rankings can differ.
    raw = _search(cmds, [], [], w, _settings(heading_rule="program", normalisation="none"),
                  goal=(0.0, 10.0))
    assert raw.scores[1] - raw.scores[2] == pytest.approx(180 * (eq7.terms["heading"][1]
                                                                 - eq7.terms["heading"][2]) * 0.4)


def test_all_rules_together_are_evaluate_program_samples():
    from formulations.program_rules import evaluate_program_samples, program_samples

    s = _settings(clearance_rule="end", admissibility="end_braking", grid_rule="program",
                  heading_rule="program")
    w = paper.weights(heading_term="dh")
    centers, radii = [[1.0, 0.4], [0.5, -0.8]], [0.5, 0.5]
    r = window_search([0, 0, 0.3], [0.3, 0.1], [10, 10], [0, 0], centers, radii, LIM, w, s)
    ev = evaluate_program_samples(program_samples(r.window, 0.01, DEG), [0, 0, 0.3], [10, 10],
                                  [0, 0], centers, radii, LIM, w, dt=0.1, horizon_steps=30)
    assert np.array_equal(r.commands, ev.commands)
    assert np.array_equal(r.admissible, ev.admissible)
    assert np.allclose(r.min_gap, ev.end_clearance)


def test_rule_names_are_validated_and_the_degrees_refuse_the_error_reading():
    for name in ("clearance_rule", "admissibility", "grid_rule", "heading_rule"):
        with pytest.raises(ConfigurationError, match=name):
            _settings(**{name: "nope"})
    with pytest.raises(ConfigurationError, match="clearance_cap"):
        _settings(clearance_cap=0.0)
    with pytest.raises(ConfigurationError, match="n_v"):
        _settings(grid_rule="program", n_v=5)
    with pytest.raises(ConfigurationError, match="error"):
        check_rules(paper.weights(heading_term="dh", reading="error"),
                    _settings(heading_rule="program"))


# -- the planners get the rules ------------------------------------------------------------

def test_every_window_search_planner_gets_the_rules_from_the_paper_preset():
    from edwa_opt import make_config

    for name in ("dwa", "edwa"):
        s = make_config(name, preset="paper").search
        assert (s.clearance_rule, s.admissibility, s.grid_rule, s.heading_rule) == (
            "end", "end_braking", "program", "program")
    # edwa-error reads eq. 10 with the heading error, defined for eq. 7's heading only.
    assert make_config("edwa-error", preset="paper").search.heading_rule == "eq7"
    seed = make_config("nmpc-seeded", preset="paper").seed_search()
    assert (seed.clearance_rule, seed.grid_rule) == ("end", "program")
    with pytest.raises(ConfigurationError, match="error"):
        make_config("edwa-error", preset="paper", heading_rule="program")


def test_a_planner_with_the_end_rule_chooses_by_end_clearance():
    from edwa_opt import make_planner
    from edwa_opt.protocol import Observation

    # Moving at 0.3 m/s straight at the goal; a disc beside the path ahead. Every sample's
    # clearance is the distance from its end point to the disc's surface, capped at 1 m.
    obs = Observation(state=np.array([0.0, 0.0, 0.0, 0.3, 0.0]), goal=np.array([10.0, 0.0]),
                      start=np.zeros(2), obstacle_centers=np.array([[0.9, 0.6]]),
                      obstacle_radii=np.array([0.5]))
    p = make_planner("dwa", preset="paper")
    res = p.plan(obs).info["search"]
    ends = res.end_poses[:, :2]
    by_hand = np.minimum(np.hypot(ends[:, 0] - 0.9, ends[:, 1] - 0.6) - 0.5, 1.0)
    assert np.allclose(res.min_gap, by_hand)
    brake = np.array([n * v * 0.1 - 0.02 * 0.1 * n * (n - 1) / 2
                      for v in res.commands[:, 0] for n in [math.ceil(v / 0.02 - 1e-9)]])
    assert np.array_equal(res.admissible, by_hand > brake)
    swept = make_planner("dwa", preset="paper", clearance_rule="swept",
                         admissibility="window").plan(obs).info["search"]
    assert np.all(swept.min_gap <= res.min_gap + 1e-12)    # the minimum along the path
