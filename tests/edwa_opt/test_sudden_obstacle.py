"""SuddenObstacle: motion and scenario-file round trip."""

from __future__ import annotations


import numpy as np
import pytest

from edwa_opt import Scenario
from edwa_opt.errors import ConfigurationError
from edwa_opt.scenario import load_scenario, save_scenario
from edwa_opt.sudden_obstacle import SuddenObstacle


def test_sudden_obstacle_motion_and_file_round_trip(tmp_path):
    ball = SuddenObstacle(start=(0.0, 0.0), end=(3.0, 4.0), speed=1.0, appear_time=2.0,
                          radius=0.1)
    pos, vel = ball.positions([0.0, 2.0, 4.5, 7.0, 9.0]), ball.velocities([1.0, 4.5, 9.0])
    np.testing.assert_allclose(pos, [[0, 0], [0, 0], [1.5, 2.0], [3, 4], [3, 4]])
    np.testing.assert_allclose(vel, [[0, 0], [0.6, 0.8], [0, 0]])
    assert ball.arrival_time == pytest.approx(7.0)
    # the start is off the ball (at t = 0 it rests on (0, 0); a start inside it is refused)
    sc = Scenario("s", (0, 5, 0, 5), (4, 0.5, 0), (5, 5), obstacles=[ball])
    for suffix in (".toml", ".json"):
        assert load_scenario(save_scenario(sc, tmp_path / f"s{suffix}")) == sc
    with pytest.raises(ConfigurationError, match="start and end must differ"):
        SuddenObstacle((1, 1), (1, 1), speed=1.0)
