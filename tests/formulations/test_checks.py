"""The one validator of configuration values (formulations.checks)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from formulations.checks import (ConfigurationError, require_bool, require_choice, require_int,
                                 recording_rules, require_number, require_optional_int)


@pytest.mark.parametrize("value", [0.5, 1, np.float64(0.5), np.float32(0.25), np.int64(1)])
def test_python_and_numpy_numbers_are_accepted_as_plain_floats(value):
    out = require_number("x", value, 0.0, 1.0)
    assert type(out) is float and out == float(value)


@pytest.mark.parametrize("value, message", [
    (True, r"x must be a number in \[0, 1\], got True"),
    (np.bool_(True), "x must be a number"),
    ("0.5", "x must be a number"),
    (None, "x must be a number"),
    (math.nan, "got nan"),
    (np.float64("nan"), "got nan"),
    (1.5, r"x must be in \[0, 1\], got 1.5"),
    (-0.1, r"x must be in \[0, 1\], got -0.1"),
])
def test_bad_numbers_name_the_field_and_the_range(value, message):
    with pytest.raises(ConfigurationError, match=message):
        require_number("x", value, 0.0, 1.0)


def test_open_bounds_and_infinity():
    assert require_number("x", 1e-9, 0.0, lo_open=True) == 1e-9
    with pytest.raises(ConfigurationError, match=r"x must be in \(0, inf\), got 0.0"):
        require_number("x", 0.0, 0.0, lo_open=True)
    with pytest.raises(ConfigurationError, match="x must be finite"):
        require_number("x", math.inf, 0.0)
    assert require_number("x", math.inf, 0.0, allow_inf=True) == math.inf
    with pytest.raises(ConfigurationError, match=r"x must be in \[0, 1\)"):
        require_number("x", 1.0, 0.0, 1.0, hi_open=True)


def test_integers():
    out = require_int("n", np.int64(20), 1, 100)
    assert out == 20 and type(out) is int
    for bad in (True, 2.0, np.float64(2.0), "2"):
        with pytest.raises(ConfigurationError, match=r"n must be an integer \[1, 100\]"):
            require_int("n", bad, 1, 100)
    with pytest.raises(ConfigurationError, match="n must be an integer >= 1, got 0"):
        require_int("n", 0, 1)
    assert require_optional_int("n", None, 1) is None and require_optional_int("n", 3, 1) == 3


def test_choices_and_bools():
    assert require_choice("mode", "end", ("end", "mean")) == "end"
    with pytest.raises(ConfigurationError, match=r"mode must be one of \('end', 'mean'\), got 1"):
        require_choice("mode", 1, ("end", "mean"))
    assert require_bool("flag", np.bool_(False)) is False
    with pytest.raises(ConfigurationError, match="flag must be True or False, got 1"):
        require_bool("flag", 1)


def test_the_error_is_a_value_error():
    assert issubclass(ConfigurationError, ValueError)


def test_recording_rules_reports_each_check_as_its_message_states_it():
    with recording_rules() as rules:
        require_number("x", 0.5, 0.0, 1.0, lo_open=True)
        require_int("n", 3, 1)
        require_optional_int("m", None, 2, 9)
        require_choice("c", "a", ("a", "b"))
        require_bool("b", True)
    assert rules == [("x", "(0, 1]"), ("n", "an integer >= 1"),
                     ("m", "None or an integer [2, 9]"), ("c", "one of ('a', 'b')"),
                     ("b", "True or False")]
    with pytest.raises(ConfigurationError, match=re.escape("x must be in (0, 1], got 0.0")):
        require_number("x", 0.0, 0.0, 1.0, lo_open=True)
    assert len(rules) == 5  # nothing is recorded outside the block
