"""Shared unicycle dynamics: exact arc and Euler steps, rollouts, numpy and CasADi agree."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from formulations.dynamics import INTEGRATORS, arc_pose, rollout, rollout_sequence, unicycle_step

finite = dict(allow_nan=False, allow_infinity=False)
coords = st.floats(-20, 20, **finite)
angles = st.floats(-math.pi, math.pi, **finite)
speeds = st.floats(-2, 2, **finite)
turns = st.floats(-4, 4, **finite)
periods = st.floats(1e-3, 1.0, **finite)


def unicycle_ode(t, s, v, w):
    return [v * math.cos(s[2]), v * math.sin(s[2]), w]


def reference_step(pose, command, dt):
    """The ODE integrated by DOP853 at tolerances far below the test's.

    The displacement is integrated from the origin and added to (x, y) afterwards: the
    dynamics do not depend on position, and small magnitudes keep a 1e-12 tolerance above the
    spacing of floats (at |x| = 20 DOP853 can fail with "step size less than spacing").
    """
    x, y, th = pose
    sol = solve_ivp(unicycle_ode, (0.0, dt), [0.0, 0.0, th], method="DOP853",
                    args=tuple(command), rtol=1e-12, atol=1e-12)
    assert sol.success, sol.message
    return sol.y[:, -1] + np.array([x, y, 0.0])


# -- exact step ---------------------------------------------------------------------------

@pytest.mark.parametrize("pose, command, dt", [
    ((0.0, 0.0, 0.0), (1.0, 0.0), 0.1),
    ((1.0, -2.0, 0.3), (0.8, 1.5), 0.1),
    ((-3.0, 4.0, 2.9), (1.0, -2.0), 0.5),
    ((0.5, 0.5, -1.2), (0.3, 4.0), 1.0),
    ((2.0, 1.0, math.pi), (-0.7, 0.9), 2.0),
    ((0.0, 0.0, 0.1 * math.pi), (1.0, 1e-7), 0.1),
])
def test_exact_step_matches_solve_ivp(pose, command, dt):
    got = unicycle_step(pose, command, dt, integrator="exact")
    np.testing.assert_allclose(got, reference_step(pose, command, dt), rtol=0, atol=1e-9)


@given(x=coords, y=coords, th=angles, v=speeds, w=turns, dt=periods)
def test_exact_step_matches_solve_ivp_property(x, y, th, v, w, dt):
    got = unicycle_step([x, y, th], [v, w], dt)
    np.testing.assert_allclose(got, reference_step([x, y, th], [v, w], dt), rtol=0, atol=1e-9)


@pytest.mark.parametrize("v", [0.0, 0.5, -1.0])
def test_omega_to_zero_limit_is_continuous(v):
    pose, dt = np.array([1.0, 2.0, 0.7]), 0.1
    straight = unicycle_step(pose, [v, 0.0], dt)
    # Straight segment by hand.
    np.testing.assert_allclose(straight, [1.0 + v * dt * math.cos(0.7),
                                          2.0 + v * dt * math.sin(0.7), 0.7], atol=1e-15)
    for w in (1e-4, 1e-8, 1e-12, -1e-12, 1e-300):
        near = unicycle_step(pose, [v, w], dt)
        assert np.all(np.isfinite(near))
        # The displacement differs from the straight one by O(v·ω·dt²).
        assert np.max(np.abs(near - straight)) <= abs(v * w) * dt**2 + abs(w) * dt + 1e-15


@pytest.mark.parametrize("v, w", [(1.0, 0.5), (0.4, -2.0), (-0.5, 1.0), (2.0, 0.1)])
def test_constant_command_traces_circle_about_the_right_centre(v, w):
    x0, y0, th0 = 1.0, -1.0, 0.4
    radius = v / w
    # The centre of curvature is a signed radius to the left of the heading.
    cx, cy = x0 - radius * math.sin(th0), y0 + radius * math.cos(th0)
    traj = rollout([x0, y0, th0], [[v, w]], 0.05, 400)[0]
    dist = np.hypot(traj[:, 0] - cx, traj[:, 1] - cy)
    np.testing.assert_allclose(dist, abs(radius), rtol=0, atol=1e-12)
    # The heading stays tangent: perpendicular to the radius vector.
    radial = np.stack((traj[:, 0] - cx, traj[:, 1] - cy), axis=1)
    tangent = np.stack((np.cos(traj[:, 2]), np.sin(traj[:, 2])), axis=1)
    np.testing.assert_allclose(np.sum(radial * tangent, axis=1), 0.0, atol=1e-12)


def test_quarter_turn_by_hand():
    p = unicycle_step([0.0, 0.0, 0.0], [math.pi / 2, math.pi / 2], 1.0)
    np.testing.assert_allclose(p, [1.0, 1.0, math.pi / 2], atol=1e-15)


def test_euler_step_by_hand():
    # Position along the current heading, then the heading update (classic DWA program).
    p = unicycle_step([1.0, 2.0, 0.5], [2.0, 1.0], 0.1, integrator="euler")
    np.testing.assert_allclose(p, [1.0 + 0.2 * math.cos(0.5), 2.0 + 0.2 * math.sin(0.5), 0.6],
                               atol=1e-15)


@given(x=coords, y=coords, th=angles, v=speeds, w=turns, dt=st.floats(1e-3, 0.2, **finite))
def test_euler_is_first_order_close_to_exact(x, y, th, v, w, dt):
    e = unicycle_step([x, y, th], [v, w], dt, integrator="euler")
    a = unicycle_step([x, y, th], [v, w], dt, integrator="exact")
    # |exact − euler| = |v|·dt·|sinc(ω dt/2) e^{iω dt/2} − 1| ≤ |v|·|ω|·dt²/2.
    assert np.hypot(*(e[:2] - a[:2])) <= abs(v * w) * dt**2 / 2 + 1e-12
    assert e[2] == pytest.approx(a[2], abs=1e-15)


def test_step_broadcasts_over_batches(rng):
    poses = rng.uniform(-5, 5, (7, 3))
    commands = rng.uniform(-1, 1, (7, 2))
    batch = unicycle_step(poses, commands, 0.1)
    one_by_one = np.array([unicycle_step(p, c, 0.1) for p, c in zip(poses, commands)])
    np.testing.assert_array_equal(batch, one_by_one)


def test_unknown_integrator_raises():
    with pytest.raises(ValueError, match="integrator must be one of"):
        unicycle_step([0, 0, 0], [1, 0], 0.1, integrator="rk4")
    with pytest.raises(ValueError, match="integrator must be one of"):
        rollout([0, 0, 0], [[1, 0]], 0.1, 3, integrator="midpoint")


# -- properties of the exact step ---------------------------------------------------------

@given(x=coords, y=coords, th=angles, v=speeds, w=turns, dt=periods)
def test_exact_step_composes(x, y, th, v, w, dt):
    """Two half steps equal one full step (the flow of a constant command is a semigroup)."""
    half = unicycle_step(unicycle_step([x, y, th], [v, w], dt / 2), [v, w], dt / 2)
    np.testing.assert_allclose(half, unicycle_step([x, y, th], [v, w], dt), atol=1e-11)


@given(th=angles, v=speeds, w=turns, dt=periods, shift=st.tuples(coords, coords),
       rot=angles)
def test_exact_step_is_equivariant_under_rigid_motions(th, v, w, dt, shift, rot):
    c, s = math.cos(rot), math.sin(rot)
    p = np.array([0.3, -0.2, th])
    q = np.array([c * p[0] - s * p[1] + shift[0], s * p[0] + c * p[1] + shift[1], th + rot])
    p1, q1 = unicycle_step(p, [v, w], dt), unicycle_step(q, [v, w], dt)
    moved = [c * p1[0] - s * p1[1] + shift[0], s * p1[0] + c * p1[1] + shift[1], p1[2] + rot]
    np.testing.assert_allclose(q1, moved, atol=1e-11)


@given(v=speeds, w=turns, dt=periods)
def test_chord_never_exceeds_arc_length(v, w, dt):
    p = unicycle_step([0.0, 0.0, 0.0], [v, w], dt)
    assert math.hypot(p[0], p[1]) <= abs(v) * dt + 1e-15


# -- rollouts ----------------------------------------------------------------------------

@pytest.mark.parametrize("method", INTEGRATORS)
def test_rollout_equals_repeated_steps(method, rng):
    pose = np.array([0.5, -1.0, 0.3])
    commands = np.column_stack((rng.uniform(-1, 1, 9), rng.uniform(-2, 2, 9)))
    commands[0, 1] = 0.0  # include a straight line
    traj = rollout(pose, commands, 0.1, 30, integrator=method)
    assert traj.shape == (9, 31, 3)
    for s, cmd in enumerate(commands):
        p = pose.copy()
        np.testing.assert_array_equal(traj[s, 0], pose)
        for k in range(1, 31):
            p = unicycle_step(p, cmd, 0.1, integrator=method)
            np.testing.assert_allclose(traj[s, k], p, rtol=0, atol=1e-12)


def test_euler_rollout_equals_the_classic_recursion():
    """The classic DWA program's motion(): x += v·dt·cos θ; y += v·dt·sin θ; θ += ω·dt."""
    x, y, th = 0.0, 0.0, math.pi / 2
    v, w, dt = 0.8, -0.6, 0.1
    traj = rollout([x, y, th], [[v, w]], dt, 50, integrator="euler")[0]
    for k in range(1, 51):
        x += v * dt * math.cos(th)
        y += v * dt * math.sin(th)
        th += w * dt
        np.testing.assert_allclose(traj[k], [x, y, th], rtol=0, atol=1e-12)


def test_rollout_arc_pose_agree_at_every_instant():
    traj = rollout([1.0, 1.0, 0.2], [[0.7, 1.1]], 0.1, 20)[0]
    t = 0.1 * np.arange(21)
    np.testing.assert_allclose(np.stack(arc_pose(1.0, 1.0, 0.2, 0.7, 1.1, t), axis=1), traj,
                               atol=1e-15)


def test_rollout_zero_steps_and_shapes():
    traj = rollout([1.0, 2.0, 3.0], [[1.0, 0.0], [0.0, 1.0]], 0.1, 0)
    assert traj.shape == (2, 1, 3)
    np.testing.assert_array_equal(traj[:, 0], [[1.0, 2.0, 3.0]] * 2)
    assert rollout([0, 0, 0], [1.0, 0.5], 0.1, 4).shape == (1, 5, 3)  # one command as (2,)


@pytest.mark.parametrize("n_steps, match", [(-1, "n_steps"), (2.5, "n_steps")])
def test_rollout_rejects_bad_horizon(n_steps, match):
    with pytest.raises(ValueError, match=match):
        rollout([0, 0, 0], [[1, 0]], 0.1, n_steps)


def test_rollout_rejects_bad_commands():
    with pytest.raises(ValueError, match=r"commands must have shape \(S, 2\)"):
        rollout([0, 0, 0], [[1, 0, 0]], 0.1, 3)


# -- numpy and CasADi ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def casadi_steps():
    ca = pytest.importorskip("casadi")
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    dt = ca.SX.sym("dt")
    funcs = {m: ca.Function(f"step_{m}", [x, u, dt], [unicycle_step(x, u, dt, integrator=m)])
             for m in INTEGRATORS}
    jacs = {m: ca.Function(f"jac_{m}", [x, u, dt],
                           [ca.jacobian(unicycle_step(x, u, dt, integrator=m), ca.vertcat(x, u))])
            for m in INTEGRATORS}
    return ca, funcs, jacs


@pytest.mark.parametrize("method", INTEGRATORS)
def test_numpy_and_casadi_agree(method, casadi_steps, rng):
    ca, funcs, _ = casadi_steps
    poses = rng.uniform([-5, -5, -math.pi], [5, 5, math.pi], (40, 3))
    commands = rng.uniform([-1, -3], [1, 3], (40, 2))
    commands[:4, 1] = [0.0, 1e-9, -1e-5, 5e-3]  # straight, and either side of the Taylor switch
    for p, c in zip(poses, commands):
        sym = np.array(funcs[method](p, c, 0.1)).ravel()
        np.testing.assert_allclose(sym, unicycle_step(p, c, 0.1, integrator=method), rtol=0,
                                   atol=1e-14)


def test_casadi_step_accepts_dm_and_stays_smooth_at_zero_turn(casadi_steps):
    ca, funcs, jacs = casadi_steps
    out = unicycle_step(ca.DM([0.0, 0.0, 0.0]), ca.DM([1.0, 0.0]), 0.1)
    np.testing.assert_allclose(np.array(out).ravel(), [0.1, 0.0, 0.0], atol=1e-16)
    for w in (0.0, 1e-12, 1e-3, -1e-3):
        jac = np.array(jacs["exact"]([0.2, 0.1, 0.3], [1.0, w], 0.1))
        assert np.all(np.isfinite(jac))
    # ∂x⁺/∂ω at ω = 0 is −v·dt²/2·sin θ (first order of the arc).
    jac0 = np.array(jacs["exact"]([0.0, 0.0, 0.3], [1.0, 0.0], 0.1))
    assert jac0[0, 4] == pytest.approx(-0.1**2 / 2 * math.sin(0.3), abs=1e-12)
    assert jac0[1, 4] == pytest.approx(0.1**2 / 2 * math.cos(0.3), abs=1e-12)


@pytest.mark.parametrize("method", ["exact", "euler"])
def test_rollout_sequence_is_the_step_recursion(method):
    rng = np.random.default_rng(1)
    commands = np.column_stack((rng.uniform(0, 1, 12), rng.uniform(-2, 2, 12)))
    poses = rollout_sequence([1.0, -2.0, 0.3], commands, 0.1, method)
    pose = np.array([1.0, -2.0, 0.3])
    for k, u in enumerate(commands):
        pose = unicycle_step(pose, u, 0.1, method)
        assert poses[k + 1] == pytest.approx(pose, abs=1e-12)
    constant = np.tile([[0.6, -0.7]], (12, 1))
    assert rollout_sequence([1.0, -2.0, 0.3], constant, 0.1, method) == pytest.approx(
        rollout([1.0, -2.0, 0.3], [[0.6, -0.7]], 0.1, 12, method)[0], abs=1e-12)
