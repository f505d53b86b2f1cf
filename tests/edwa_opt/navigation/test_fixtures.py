"""The Section 5 corridor: the ball appears to the sensor only once it has rolled out."""

from __future__ import annotations


import numpy as np

from edwa_opt.navigation.fixtures import corridor_sudden_obstacle


def test_sensor_sees_the_ball_only_once_it_has_rolled_out():
    exp = corridor_sudden_obstacle()
    observe = exp.observer()
    state = np.array([4.0, 2.75, 0.0, 0.0, 0.0])
    ball = exp.scenario.obstacles[0]

    def sees_ball(t):
        obs = observe(exp.scenario, state, t)
        centre = exp.scenario.obstacles.positions([t])[0, 0]
        return bool(np.any(np.hypot(*(obs.obstacle_centers - centre).T) < ball.radius + 1e-6))

    assert not sees_ball(0.0)                      # at rest behind the wall
    assert sees_ball(ball.appear_time + 4.0)       # in the corridor
