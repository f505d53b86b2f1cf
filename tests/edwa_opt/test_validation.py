"""require_valid_observation: NaN or inf in any array of an observation is an InputError that
names the array; finite observations pass untouched."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edwa_opt import InputError, Observation
from edwa_opt.validation import require_valid_observation


def _observation():
    return Observation(state=[0.0, 0.0, 0.0, 0.5, 0.1], goal=[5.0, 0.0], start=[0.0, 0.0],
                       obstacle_centers=[[2.0, 1.0]], obstacle_radii=[0.5],
                       obstacle_velocities=[[0.1, 0.0]])


def test_a_finite_observation_passes():
    assert require_valid_observation(_observation()) is None


@pytest.mark.parametrize("name, index", [("state", 4), ("goal", 0), ("start", 1),
                                         ("obstacle_centers", (0, 1)), ("obstacle_radii", 0),
                                         ("obstacle_velocities", (0, 0))])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_value_smuggled_into_any_array_is_named(name, index, bad):
    obs = _observation()
    array = np.array(getattr(obs, name))
    array[index] = bad
    object.__setattr__(obs, name, array)  # the constructor would have rejected it
    with pytest.raises(InputError, match=f"observation.{name} must be finite"):
        require_valid_observation(obs)
