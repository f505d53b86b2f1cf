"""The velocity rule of eq. 8 for robots that reverse (formulations.costs.velocity, issue 12)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from formulations.costs import VELOCITY_RULES, velocity
from formulations.search import window_search
from tests.paper import ROBOT, settings, weights


def test_forward_rule_is_eq8_for_forward_and_zero_for_reversing():
    v = np.array([-0.5, -0.1, 0.0, 0.2, 1.0])
    np.testing.assert_allclose(velocity(v, 1.0, -0.5, "forward"), [0, 0, 0, 0.2, 1.0])
    # the affine rule maps the box onto [0, 1]
    np.testing.assert_allclose(velocity(v, 1.0, -0.5, "affine"), (v + 0.5) / 1.5)


@given(st.floats(-2.0, 2.0), st.floats(0.1, 3.0), st.floats(0.0, 0.2))
def test_rules_equal_eq8_without_reversing(v, v_max, eps):
    for rule in VELOCITY_RULES:
        assert velocity(v, v_max, 0.0, rule, eps) == pytest.approx(v / v_max)


@given(st.floats(-1.0, 1.0), st.floats(1e-3, 0.2))
def test_smoothed_forward_rule_is_close_and_below(v, eps):
    exact = max(v, 0.0)
    smooth = velocity(v, 1.0, -1.0, "forward", eps)
    assert exact - eps / 2 - 1e-12 <= smooth <= exact + 1e-12


def test_forward_rule_on_symbols_matches_numbers():
    x = ca.SX.sym("v")
    f = ca.Function("f", [x], [velocity(x, 1.0, -0.5, "forward", 0.05)])
    for v in (-0.4, 0.0, 0.3):
        assert float(f(v)) == pytest.approx(velocity(v, 1.0, -0.5, "forward", 0.05))


def test_weights_reject_unknown_rule():
    with pytest.raises(ValueError, match="velocity_rule"):
        dataclasses.replace(weights(), velocity_rule="signed")


@pytest.mark.parametrize("heading_term,reading", [("heading", "paper"), ("dh", "error")])
@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-3.1, 3.1), v0=st.floats(0, 1),
       w0=st.floats(-2, 2))
@hsettings(max_examples=25, deadline=None)
def test_forward_only_robot_scores_identically(heading_term, reading, x, y, th, v0, w0):
    """v_min = 0: both rules give the same raw terms, normalised scores and choice."""
    obstacles = np.array([[1.5, 0.5], [3.0, -1.0], [0.5, 2.0]])
    radii = np.full(3, 0.5)
    out = []
    for rule in VELOCITY_RULES:
        w = weights(heading_term=heading_term, reading=reading, velocity_rule=rule)
        out.append(window_search([x, y, th], [v0, w0], [6.0, 4.0], [0.0, 0.0], obstacles,
                                 radii, ROBOT, w, settings(), backend="numpy"))
    a, b = out
    np.testing.assert_array_equal(a.scores, b.scores)
    np.testing.assert_array_equal(a.terms["velocity"], b.terms["velocity"])
    assert a.chosen == b.chosen


def test_reversing_robot_prefers_forward_in_the_open():
    """An obstacle ahead-left, goal ahead: with the forward rule a robot that can reverse still
    accelerates forwards (the closed-loop standstill of the affine rule is in
    tests/edwa_opt/planners/test_reversing.py)."""
    robot = ROBOT.replace(v_min=-0.5)
    # an obstacle ahead-left: forward arcs lose a little clearance
    obstacles, radii = np.array([[2.2, 0.6]]), np.array([0.5])
    chosen = {}
    for rule in VELOCITY_RULES:
        w = weights(velocity_rule=rule)
        r = window_search([0, 0, 0], [0.05, 0], [8, 0], [0, 0], obstacles, radii, robot, w,
                          settings(), backend="numpy")
        chosen[rule] = r.command
    assert chosen["forward"][0] > 0.1


def test_reversing_when_it_helps():
    """Obstacles just ahead, the goal behind: every forward arc is inadmissible and EDWA's
    distance-weighted heading rewards backing towards the goal, so the robot reverses (the
    velocity term is zero on every admissible sample and carries no preference).

    Eq. 6's clearance is the minimum along the trajectory, which includes the current
    position, so backing off never raises it by itself: escape from a graze is the recovery
    wrapper's ``back_up`` (edwa_opt.recovery), not the velocity rule's."""
    robot = ROBOT.replace(v_min=-0.5)
    obstacles = np.array([[0.6, y] for y in np.linspace(-2, 2, 9)])
    radii = np.full(len(obstacles), 0.5)
    w = weights(heading_term="dh", reading="error", velocity_rule="forward")
    r = window_search([0, 0, 0], [0.0, 0], [-8, 0.5], [0, 0], obstacles, radii, robot, w,
                      settings(), backend="numpy")
    assert r.feasible
    assert np.all(r.commands[r.admissible, 0] <= 1e-12)
    assert r.command[0] < 0
