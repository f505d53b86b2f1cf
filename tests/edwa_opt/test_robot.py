"""Robot limits: validation naming the field and range, the paper preset."""

from __future__ import annotations

import math

import pytest

from edwa_opt import PAPER_ROBOT, ConfigurationError, RobotLimits


def test_paper_robot_has_section_4_printed_values():
    r = RobotLimits.paper()
    assert (r.v_min, r.v_max, r.omega_max) == (0.0, 1.0, 2.0)
    assert (r.linear_accel, r.angular_accel) == (3.0, 4.0)
    assert r.radius == 0.0          # point robot: the 0.5 m obstacle radius includes it
    assert PAPER_ROBOT == r


@pytest.mark.parametrize("changes, match", [
    (dict(v_max=0.0), r"v_max must be in \(0, inf\), got 0.0"),
    (dict(v_max=-1.0), r"v_max must be in \(0, inf\)"),
    (dict(v_max=math.inf), r"v_max must be finite"),
    (dict(v_max="1"), r"v_max must be a number"),
    (dict(v_max=math.nan), r"v_max must be a number"),
    (dict(v_min=1.5), r"v_min must be in \(-inf, 1\], got 1.5"),
    (dict(v_min=-math.inf), r"v_min must be finite"),
    (dict(omega_max=0.0), r"omega_max must be in \(0, inf\)"),
    (dict(omega_max=True), r"omega_max must be a number"),
    (dict(linear_accel=-3.0), r"linear_accel must be in \(0, inf\)"),
    (dict(linear_accel=None), r"linear_accel must be a number"),
    (dict(angular_accel=0), r"angular_accel must be in \(0, inf\)"),
    (dict(radius=-0.1), r"radius must be in \[0, inf\)"),
    (dict(radius=math.inf), r"radius must be finite"),
])
def test_bad_limits_are_rejected_naming_the_field(changes, match):
    with pytest.raises(ConfigurationError, match=match):
        RobotLimits.paper().replace(**changes)


def test_configuration_error_is_a_value_error():
    with pytest.raises(ValueError):
        RobotLimits.paper().replace(v_max=-1)


def test_valid_limits_and_reverse_driving():
    r = RobotLimits.paper().replace(v_min=-0.5, v_max=0.5, omega_max=1.0, linear_accel=1.0,
                    angular_accel=2.0, radius=0.2)
    assert r.v_min == -0.5 and r.radius == 0.2
    assert RobotLimits.paper().replace(v_min=1.0, v_max=1.0).v_min == 1.0  # a degenerate box


def test_limits_are_frozen_and_replace_validates():
    r = RobotLimits.paper()
    with pytest.raises(AttributeError):
        r.v_max = 2.0
    assert r.replace(v_max=2.0).v_max == 2.0 and r.v_max == 1.0
    with pytest.raises(ConfigurationError, match="omega_max"):
        r.replace(omega_max=-1.0)


def test_to_dict_round_trips():
    r = RobotLimits.paper().replace(radius=0.3, v_max=0.8)
    d = r.to_dict()
    assert set(d) == {"v_min", "v_max", "omega_max", "linear_accel", "angular_accel", "radius"}
    assert RobotLimits(**d) == r
