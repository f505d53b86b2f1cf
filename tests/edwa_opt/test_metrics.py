"""Metrics on signals whose answers are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from edwa_opt import (METRICS, OMEGA_CHANGE_THRESHOLD, V_CHANGE_THRESHOLD, ConfigurationError,
                      EnergyModel, InputError, PlanStatus, StaticObstacle, compute_time_stats,
                      dramatic_changes, energy, episode_metrics, mean_abs_change, min_clearance,
                      omega_std, path_length, simulate, xi)
from edwa_opt.metrics import CHANGE_RULES, EYE_PROMINENCE, EYE_WINDOW
from formulations.dynamics import rollout

finite = dict(allow_nan=False, allow_infinity=False)


# -- σ(ω) and ξ -----------------------------------------------------------------------------

@pytest.mark.parametrize("signal, expected", [
    ([0.1, -0.1] * 10, 0.1),
    ([0.3] * 7, 0.0),
    ([0.0, 1.0], 0.5),                                # ddof = 0 (ddof = 1 would give 0.707)
    (np.arange(10.0), math.sqrt((10**2 - 1) / 12)),   # discrete uniform: (N² − 1)/12
])
def test_omega_std_by_hand(signal, expected):
    assert omega_std(signal) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_omega_std_empty_and_malformed():
    assert math.isnan(omega_std([]))
    with pytest.raises(InputError, match="omega must be finite"):
        omega_std([0.1, math.nan])
    with pytest.raises(InputError, match="omega must be a 1-D signal"):
        omega_std([[0.1, 0.2]])


@pytest.mark.parametrize("s1, s2, expected", [
    (0.1123, 0.0767, (0.1123 - 0.0767) / 0.1123),    # Table 1, Scene 1: 31.7 %
    (0.0834, 0.0651, (0.0834 - 0.0651) / 0.0834),    # Table 1, Scene 2: 21.9 %
    (1.0, 1.0, 0.0),
    (2.0, 0.0, 1.0),
    (1.0, 2.0, -1.0),                                # a less steady planner: negative
])
def test_xi_closed_form(s1, s2, expected):
    assert xi(s1, s2) == pytest.approx(expected, rel=1e-15)


def test_xi_reproduces_the_papers_percentages():
    assert round(100 * xi(0.1123, 0.0767), 1) == 31.7
    assert round(100 * xi(0.0834, 0.0651), 1) == 21.9


@pytest.mark.parametrize("s1, s2, match", [
    (0.0, 0.1, r"sigma_baseline must be a finite number > 0, got 0.0"),
    (-0.1, 0.1, r"sigma_baseline must be a finite number > 0"),
    (math.nan, 0.1, r"sigma_baseline must be a finite number > 0"),
    (0.1, -0.01, r"sigma_new must be a finite number >= 0"),
    (0.1, math.inf, r"sigma_new must be a finite number >= 0"),
])
def test_xi_rejects_undefined_inputs(s1, s2, match):
    with pytest.raises(InputError, match=match):
        xi(s1, s2)


# -- dramatic changes -------------------------------------------------------------------------

def test_thresholds_are_the_papers():
    assert OMEGA_CHANGE_THRESHOLD == 0.005 and V_CHANGE_THRESHOLD == 0.005


def test_square_wave_reversals():
    # Plateaus low-high-low-high-low-high-low: 3 high plateaus (peaks) and 2 interior low
    # plateaus (troughs); the end plateaus are not reversals.
    wave = np.repeat([0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0], 5)
    assert dramatic_changes(wave, 0.005) == 5
    assert dramatic_changes(wave, 0.1) == 5          # prominence exactly 0.1 counts
    assert dramatic_changes(wave, 0.1 + 1e-9) == 0


@pytest.mark.parametrize("signal", [
    np.linspace(0.0, 1.0, 50),                        # ramp up
    np.linspace(1.0, -1.0, 50),                       # ramp down
    np.r_[np.linspace(0, 1, 20), np.ones(10)],        # ramp then hold
    np.full(30, 0.7),                                 # constant
])
def test_monotone_signals_have_no_changes(signal):
    assert dramatic_changes(signal, 0.005) == 0


def test_sine_peak_count_and_edge_prominence():
    k, amplitude = 4, 0.1
    t = np.linspace(0.0, k, 400, endpoint=False)      # k full periods from sin(0) = 0
    x = amplitude * np.sin(2 * np.pi * t)
    assert dramatic_changes(x, 0.005) == 2 * k        # k peaks and k troughs
    # Interior extrema have prominence 2A; the first peak and the last trough only A (their
    # outer base is the record's end near 0), so a threshold between A and 2A drops them.
    assert dramatic_changes(x, 1.5 * amplitude) == 2 * k - 2
    assert dramatic_changes(x, 2.5 * amplitude) == 0


@pytest.mark.parametrize("height, expected", [
    (0.005 * (1 - 1e-6), 0),      # just below the threshold
    (0.005, 1),                   # prominence equal to the threshold counts
    (0.005 * (1 + 1e-6), 1),      # just above
])
def test_prominence_just_below_and_above_the_threshold(height, expected):
    assert dramatic_changes([0.0, 0.0, height, 0.0, 0.0], 0.005) == expected
    assert dramatic_changes([0.0, 0.0, -height, 0.0, 0.0], 0.005) == expected   # a trough


def test_zigzag_and_small_jitter_on_a_ramp():
    m = 6
    zigzag = [0.0, 0.01] * m + [0.0]
    assert dramatic_changes(zigzag, 0.005) == 2 * m - 1        # m peaks, m − 1 troughs
    ramp = np.linspace(0.0, 0.02, 41)                          # rises 0.0005 per step
    jitter = ramp + 0.001 * (-1.0) ** np.arange(41)            # swings of 0.0015-0.0025
    assert dramatic_changes(jitter, 0.005) == 0
    assert dramatic_changes(jitter, 0.0001) > 10                # but they are reversals


def test_bump_and_dip_like_an_avoidance_manoeuvre():
    omega = np.r_[np.zeros(5), np.full(5, 0.4), np.zeros(5), np.full(5, -0.4), np.zeros(5)]
    assert dramatic_changes(omega, OMEGA_CHANGE_THRESHOLD) == 2


# -- the "eye" rule ---------------------------------------------------------------------------

def test_eye_rule_constants():
    assert CHANGE_RULES == ("threshold", "eye")
    assert EYE_WINDOW == 5 and EYE_PROMINENCE == 0.1


def test_eye_rule_counts_a_noisy_sines_turning_points_not_its_noise():
    # 3 periods of amplitude 0.2 rad/s over 400 steps, with 2 % noise (σ = 0.004 rad/s): a
    # reader sees 3 peaks and 3 troughs. The noise's swings exceed 0.005, so the threshold
    # rule counts them too.
    rng = np.random.default_rng(5)
    k = 3
    t = np.arange(400) / 400 * k
    x = 0.2 * np.sin(2 * np.pi * t + 0.3) + rng.normal(0.0, 0.004, t.size)
    assert dramatic_changes(x, 0.005, rule="eye") == 2 * k
    assert dramatic_changes(x, 0.005) > 4 * k


@pytest.mark.parametrize("levels, expected", [
    ([0.0, 0.3], 0),                              # one step up: no turning point
    ([0.0, 0.3, 0.0], 1),                         # up then down: one peak (a plateau)
    ([0.0, 0.3, 0.0, 0.3, 0.0], 3),               # two bumps: two peaks and the trough between
    ([0.0, 0.1, 0.2, 0.3], 0),                    # a staircase
    ([0.0, 0.3, 0.29, 0.3, 0.0], 1),             # a 3 % dip on a plateau: one bump to the eye
])
def test_eye_rule_on_steps(levels, expected):
    x = np.repeat(levels, 40)
    assert dramatic_changes(x, 0.005, rule="eye") == expected
    # The threshold rule agrees where every swing is large; it counts the 0.01 dip and the
    # plateau's two halves as peak, trough, peak.
    extra = 2 if levels == [0.0, 0.3, 0.29, 0.3, 0.0] else 0
    assert dramatic_changes(x, 0.005) == expected + extra


def test_eye_rule_on_ramps():
    rng = np.random.default_rng(8)
    ramp = np.linspace(0.0, 0.5, 300)
    assert dramatic_changes(ramp, 0.005, rule="eye") == 0
    noisy = ramp + rng.normal(0.0, 0.003, ramp.size)      # jitter 0.6 % of the range
    assert dramatic_changes(noisy, 0.005, rule="eye") == 0
    assert dramatic_changes(noisy, 0.005) > 0
    # Up then down, with the same jitter: one peak.
    tent = np.r_[ramp, ramp[::-1]] + rng.normal(0.0, 0.003, 2 * ramp.size)
    assert dramatic_changes(tent, 0.005, rule="eye") == 1


def test_eye_rule_floor_keeps_a_nearly_flat_traces_noise_out():
    # Range ~0.004: 10 % of it is far below the paper's 0.005, which is the floor.
    rng = np.random.default_rng(2)
    x = 0.3 + rng.normal(0.0, 0.001, 200)
    assert dramatic_changes(x, 0.005, rule="eye") == 0
    assert dramatic_changes(x, 0.0001, rule="eye") > 0       # without the floor it would count


def test_eye_rule_window_and_prominence_are_parameters():
    x = np.repeat([0.0, 0.3, 0.0, 0.03, 0.0], 20)            # a big bump and a 10 % one
    assert dramatic_changes(x, 0.005, rule="eye") == 3       # 0.03 ≥ 10 % of 0.3 counts
    assert dramatic_changes(x, 0.005, rule="eye", relative_prominence=0.2) == 1
    spike = np.r_[np.zeros(20), 0.3, np.zeros(20)]
    assert dramatic_changes(spike, 0.005, rule="eye", window=1) == 1
    assert dramatic_changes(spike, 0.005, rule="eye", window=EYE_WINDOW) == 1
    with pytest.raises(ConfigurationError, match="rule must be one of"):
        dramatic_changes(x, 0.005, rule="by-eye")
    with pytest.raises(ConfigurationError, match="window must be an odd integer"):
        dramatic_changes(x, 0.005, rule="eye", window=4)
    with pytest.raises(ConfigurationError, match=r"relative_prominence must be in \(0, 1\]"):
        dramatic_changes(x, 0.005, rule="eye", relative_prominence=0.0)


def test_dramatic_changes_edge_cases():
    assert dramatic_changes([], 0.005) == 0
    assert dramatic_changes([0.0, 1.0], 0.005) == 0
    with pytest.raises(ConfigurationError, match=r"threshold must be in \(0, inf\)"):
        dramatic_changes([0, 1, 0], 0.0)
    with pytest.raises(InputError, match="signal must be finite"):
        dramatic_changes([0, math.inf, 0], 0.005)


# -- compute time, path length, clearance, |Δ| ----------------------------------------------

def test_compute_time_stats_by_hand():
    stats = compute_time_stats(np.arange(1.0, 101.0))
    # numpy's linear percentile: position 0.95 · 99 = 94.05 between 95 and 96.
    assert stats == {"median": 50.5, "p95": pytest.approx(95.05), "max": 100.0}
    assert compute_time_stats([0.002]) == {"median": 0.002, "p95": 0.002, "max": 0.002}
    assert all(math.isnan(v) for v in compute_time_stats([]).values())


def test_path_length_is_the_arc_length():
    assert path_length([1.0] * 10, 0.1) == pytest.approx(1.0)
    assert path_length([-0.5] * 4 + [0.5] * 4, 0.25) == pytest.approx(1.0)   # |v| counts
    # A quarter circle of radius 2: v = 1, ω = 0.5, for π/2 / 0.5 = π seconds.
    n = 1000
    dt = math.pi / n
    assert path_length([1.0] * n, dt) == pytest.approx(2 * math.pi / 2, rel=1e-12)
    # The polyline through finely sampled poses converges to it from below.
    traj = rollout([0, 0, 0], [[1.0, 0.5]], dt / 10, 10 * n)[0]
    chords = np.hypot(*np.diff(traj[:, :2], axis=0).T).sum()
    assert chords < math.pi and chords == pytest.approx(math.pi, rel=1e-6)
    with pytest.raises(ConfigurationError, match="dt must be in"):
        path_length([1.0], 0.0)


def test_min_clearance_and_mean_abs_change():
    assert min_clearance([np.inf, 0.3, 0.2, 0.5]) == 0.2
    assert min_clearance([]) == math.inf
    assert min_clearance([np.inf, np.inf]) == math.inf
    with pytest.raises(InputError, match="clearance must not contain NaN"):
        min_clearance([0.1, math.nan])
    assert mean_abs_change([0.0, 1.0, 0.0, 1.0]) == 1.0
    assert mean_abs_change(np.linspace(0.0, 1.0, 11)) == pytest.approx(0.1)
    assert mean_abs_change([0.0, 0.3, 0.1]) == pytest.approx(0.25)
    assert math.isnan(mean_abs_change([0.5]))


# -- energy --------------------------------------------------------------------------------------

NO_ROLL = EnergyModel(mass=10.0, inertia=0.3, rolling_coefficient=0.0, track_width=0.4)


def test_energy_model_validation():
    for kwargs, match in [(dict(mass=0.0), r"mass must be in \(0, inf\)"),
                          (dict(inertia=-1.0), r"inertia must be in \[0, inf\)"),
                          (dict(rolling_coefficient=-0.1), r"rolling_coefficient must be in"),
                          (dict(gravity=0.0), r"gravity must be in \(0, inf\)"),
                          (dict(track_width=0.0), r"track_width must be in \(0, inf\)"),
                          (dict(regeneration=1.5), r"regeneration must be in \[0, 1\]"),
                          (dict(mass=math.inf), r"mass must be finite"),
                          (dict(mass="heavy"), r"mass must be a number")]:
        with pytest.raises(ConfigurationError, match=match):
            EnergyModel(**kwargs)
    with pytest.raises(AttributeError):
        EnergyModel().mass = 3.0


@pytest.mark.parametrize("v", [
    [1.0] * 10,                                   # one jump
    [0.25, 0.5, 0.75, 1.0] + [1.0] * 6,           # a ramp
    [0.6, 0.2, 1.0, 1.0],                         # overshoot down, then up: the dip costs
])
def test_speeding_up_costs_the_positive_kinetic_increments(v):
    rises = np.clip(np.diff(np.r_[0.0, v]), 0, None)
    # ½·m·Δ(v²) summed over the rises only.
    prev = np.r_[0.0, v[:-1]]
    expected = sum(0.5 * 10.0 * (b * b - a * a) for a, b, r in zip(prev, v, rises) if r > 0)
    assert energy(v, [0.0] * len(v), 0.1, model=NO_ROLL) == pytest.approx(expected)


def test_braking_without_and_with_regeneration():
    v = [0.5, 1.0, 0.5, 0.0]
    w = [0.0] * 4
    assert energy(v, w, 0.1, model=NO_ROLL) == pytest.approx(5.0)           # ½·10·1²
    full = EnergyModel(mass=10.0, rolling_coefficient=0.0, regeneration=1.0)
    assert energy(v, w, 0.1, model=full) == pytest.approx(0.0, abs=1e-12)
    half = EnergyModel(mass=10.0, rolling_coefficient=0.0, regeneration=0.5)
    assert energy(v, w, 0.1, model=half) == pytest.approx(2.5)
    # Oscillating costs each rise again: 0 → 1 → 0 → 1 → 0 m/s is twice ½·m·v².
    assert energy([1.0, 0.0, 1.0, 0.0], [0.0] * 4, 0.1, model=NO_ROLL) == pytest.approx(10.0)


def test_turning_costs_rotational_energy_and_reversing_the_spin_costs_it_again():
    # ½·I·ω² = ½ · 0.3 · 2² = 0.6 J to spin up on the spot.
    assert energy([0.0, 0.0], [1.0, 2.0], 0.1, model=NO_ROLL) == pytest.approx(0.6)
    # Reversing +1 → −1 rad/s: both wheels brake to 0 (lost) and drive up again: ½·I·1².
    assert energy([0.0], [-1.0], 0.1, model=NO_ROLL, initial=(0.0, 1.0)) == pytest.approx(0.15)


def test_turning_while_driving_uses_each_wheels_own_work():
    # From (1 m/s, 0) to (1 m/s, 1 rad/s): impulses ±I·Δω/b = ±0.75 N·s; the right wheel
    # speeds up from 1 to 1.2 m/s (+0.75·1.1 = 0.825 J), the left slows from 1 to 0.8 m/s
    # (−0.75·0.9 = −0.675 J, lost without regeneration). Their sum is ½·I·ω² = 0.15 J.
    assert energy([1.0], [1.0], 0.1, model=NO_ROLL, initial=(1.0, 0.0)) == pytest.approx(0.825)
    full = EnergyModel(mass=10.0, inertia=0.3, rolling_coefficient=0.0, regeneration=1.0)
    assert energy([1.0], [1.0], 0.1, model=full, initial=(1.0, 0.0)) == pytest.approx(0.15)


def test_rolling_resistance_by_hand():
    model = EnergyModel(mass=10.0, inertia=0.0, rolling_coefficient=0.02, gravity=9.81,
                        track_width=0.4)
    # Straight at 1 m/s for 1 s (no acceleration): C_rr·m·g·|v|·t.
    assert energy([1.0] * 10, [0.0] * 10, 0.1, model=model, initial=(1.0, 0.0)) \
        == pytest.approx(0.02 * 10 * 9.81 * 1.0)
    # Spinning on the spot at 1 rad/s for 1 s: both wheels at b/2·|ω| = 0.2 m/s.
    assert energy([0.0] * 10, [1.0] * 10, 0.1, model=model, initial=(0.0, 1.0)) \
        == pytest.approx(0.02 * 10 * 9.81 * 0.2)
    # A gentle arc: wheels at 1 ± 0.1 m/s, mean |u| = 1 m/s: the same as straight.
    assert energy([1.0] * 10, [0.5] * 10, 0.1, model=model, initial=(1.0, 0.5)) \
        == pytest.approx(0.02 * 10 * 9.81 * 1.0)


def _brute_force_energy(v, w, dt, model, initial, n_sub=4000):
    """Integrate each wheel's power F·u(t) over every change at constant acceleration (of
    unit duration) on a fine grid, keeping positive and negative parts apart."""
    m, inertia, b = model.mass, model.inertia, model.track_width
    total = 0.0
    prev = np.asarray(initial, dtype=float)
    s = (np.arange(n_sub) + 0.5) / n_sub                       # midpoints of the ramp
    for vk, wk in zip(v, w):
        dv, dw = vk - prev[0], wk - prev[1]
        for sign in (1.0, -1.0):
            force = m * dv / 2 + sign * inertia * dw / b        # over a ramp of 1 s
            u = (prev[0] + s * dv) + sign * b / 2 * (prev[1] + s * dw)
            power = force * u
            total += (np.clip(power, 0, None).sum()
                      + model.regeneration * np.clip(power, None, 0).sum()) / n_sub
            total += model.rolling_coefficient * m * model.gravity / 2 * abs(vk + sign * b / 2 * wk) * dt
        prev = np.array([vk, wk])
    return total


@given(v=st.lists(st.floats(-1, 1, **finite), min_size=1, max_size=8),
       w_seed=st.integers(0, 2**32 - 1), regeneration=st.floats(0, 1, **finite))
def test_energy_matches_brute_force_integration_of_wheel_power(v, w_seed, regeneration):
    w = np.random.default_rng(w_seed).uniform(-2, 2, len(v))
    model = EnergyModel(regeneration=regeneration)
    got = energy(v, w, 0.1, model=model, initial=(0.2, -0.5))
    assert got == pytest.approx(_brute_force_energy(v, w, 0.1, model, (0.2, -0.5)), rel=1e-5,
                                abs=1e-6)


def test_energy_argument_errors(make_log):
    with pytest.raises(InputError, match="needs omega and dt"):
        energy([1.0, 1.0])
    with pytest.raises(InputError, match="same length"):
        energy([1.0, 1.0], [0.0], 0.1)
    with pytest.raises(InputError, match="not both"):
        energy(make_log([(0.5, 0.0)]), [0.0], 0.1)


def test_energy_of_a_log_uses_its_commands_dt_and_initial_velocity(make_log):
    log = make_log([(0.6, 0.2), (0.8, 0.0), (0.3, -0.3)], dt=0.2, initial=(0.5, 0.1))
    assert energy(log) == energy([0.6, 0.8, 0.3], [0.2, 0.0, -0.3], 0.2, initial=(0.5, 0.1))


# -- episode_metrics ------------------------------------------------------------------------------

PLAIN = (str, int, float, bool)


def test_episode_metrics_is_one_flat_row_of_plain_scalars_in_documented_order(make_log):
    row = episode_metrics(make_log([(0.3, 0.1), (0.6, -0.1)]))
    assert list(row) == list(METRICS)
    assert all(type(v) in PLAIN for v in row.values()), {k: type(v) for k, v in row.items()}
    required = {"scenario", "planner", "outcome", "success", "collision", "timeout",
                "planner_error", "steps", "sim_time", "omega_std", "v_std", "omega_changes",
                "v_changes", "path_length", "min_clearance", "mean_abs_dv", "mean_abs_domega",
                "energy", "compute_median_ms", "compute_p95_ms", "compute_max_ms",
                "n_violations", "n_ok", "n_fallback", "n_infeasible", "n_solver_failure"}
    assert required <= set(row)
    assert {f"n_{s.value}" for s in PlanStatus} <= set(row)
    assert all(isinstance(text, str) and text for text in METRICS.values())


def test_episode_metrics_by_hand(make_log):
    # ω: a bump and a dip (2 dramatic changes); v: ramps up and holds (none).
    w = np.r_[np.zeros(3), np.full(3, 0.3), np.zeros(3), np.full(3, -0.3), np.zeros(3)]
    v = np.r_[0.2, 0.4, 0.6, np.full(12, 0.8)]
    statuses = ["ok"] * 10 + ["fallback"] * 3 + ["infeasible", "solver_failure"]
    violations = np.zeros(15, dtype=bool)
    violations[[2, 7]] = True
    log = make_log(np.column_stack((v, w)), dt=0.1, statuses=statuses, violations=violations,
                   compute_times=np.arange(1, 16) * 1e-3, clearance=np.linspace(2.0, 0.5, 15),
                   scenario="hand", planner="by-hand", outcome="goal", terminated=True,
                   truncated=False)
    row = episode_metrics(log)
    assert (row["scenario"], row["planner"], row["outcome"]) == ("hand", "by-hand", "goal")
    assert row["success"] and not (row["collision"] or row["timeout"] or row["planner_error"])
    assert row["steps"] == 15 and row["sim_time"] == pytest.approx(1.5)
    assert row["omega_std"] == pytest.approx(np.std(w)) and row["v_std"] == pytest.approx(np.std(v))
    assert row["omega_changes"] == 2 and row["v_changes"] == 0
    assert row["path_length"] == pytest.approx(0.1 * v.sum())
    assert row["min_clearance"] == pytest.approx(0.5)
    # From the initial (0, 0): |Δv| = 0.2, 0.2, 0.2, 0.2, 0, ...; |Δω| = 0.3 four times.
    assert row["mean_abs_dv"] == pytest.approx(0.8 / 15)
    assert row["mean_abs_domega"] == pytest.approx(4 * 0.3 / 15)
    assert row["energy"] == pytest.approx(energy(log))
    assert row["compute_median_ms"] == pytest.approx(8.0)
    assert row["compute_p95_ms"] == pytest.approx(14.3)
    assert row["compute_max_ms"] == pytest.approx(15.0)
    assert row["n_violations"] == 2
    assert (row["n_ok"], row["n_fallback"], row["n_infeasible"], row["n_solver_failure"]) \
        == (10, 3, 1, 1)
    expected_final = math.hypot(*(log.states[-1, :2] - [10.0, 10.0]))
    assert row["final_goal_distance"] == pytest.approx(expected_final)


def test_episode_metrics_uses_applied_not_requested_commands(make_log):
    applied = [(0.3, 0.0), (0.6, 0.0), (0.9, 0.0)]
    log = make_log(applied, requested=np.array([(5.0, 3.0)] * 3),
                   violations=np.ones(3, dtype=bool))
    row = episode_metrics(log)
    assert row["path_length"] == pytest.approx(0.18) and row["omega_std"] == 0.0
    assert row["n_violations"] == 3


@pytest.mark.parametrize("outcome", ["goal", "collision", "timeout", "planner_error", "stuck"])
def test_outcome_flags(make_log, outcome):
    row = episode_metrics(make_log([(0.3, 0.0)], outcome=outcome))
    flags = {"goal": "success", "collision": "collision", "timeout": "timeout",
             "planner_error": "planner_error", "stuck": "stuck"}
    assert [k for k in flags.values() if row[k]] == [flags[outcome]]


def test_episode_metrics_of_an_episode_without_steps(make_scenario, scripted_planner):
    # a start inside the goal tolerance (a planner error now records one braking step)
    log = simulate(scripted_planner([(0.5, 0.0)]), make_scenario(goal=(0.1, 0.0)))
    row = episode_metrics(log)
    assert row["outcome"] == "goal" and row["steps"] == 0 and row["sim_time"] == 0.0
    assert math.isnan(row["omega_std"]) and math.isnan(row["compute_median_ms"])
    assert row["path_length"] == 0.0 and row["energy"] == 0.0 and row["omega_changes"] == 0
    assert all(type(v) in PLAIN for v in row.values())


def test_episode_metrics_of_a_simulated_collision(make_scenario, scripted_planner):
    scene = make_scenario(start_velocity=(1.0, 0.0), goal=(5.0, 0.0),
                          obstacles=[StaticObstacle((0.95, 0.0), 0.2)])
    # the disc's surface at x = 0.75 is crossed during step 7 (x 0.7 -> 0.8); touching exactly
    # at a step's end would be a gap of 0, which the exact contact check does not count
    row = episode_metrics(simulate(scripted_planner([(1.0, 0.0)]), scene))
    assert row["collision"] and row["min_clearance"] < 0 and row["steps"] == 8
    assert row["compute_max_ms"] == pytest.approx(8.0)   # the scripted planner's own timing


# -- back-off (Section 5) -------------------------------------------------------------------

def _poses(xs, theta=0.0, y=0.0):
    """Poses along the x axis at the given x, all with heading ``theta``."""
    xs = np.asarray(xs, float)
    return np.column_stack((xs, np.full_like(xs, y), np.full_like(xs, theta)))


def test_back_off_of_a_straight_reverse_of_known_length():
    from edwa_opt.metrics import back_off

    # Facing +x: forward to x = 2, then 1.2 m straight back in 0.1 m steps, then stand.
    xs = np.concatenate((np.linspace(0, 2, 11), 2 - 0.1 * np.arange(1, 13), [0.8, 0.8]))
    times = 0.1 * np.arange(xs.size)
    b = back_off(_poses(xs), times)
    assert b.distance == pytest.approx(1.2)
    assert b.reversed_distance == pytest.approx(1.2)
    assert b.reversed
    assert b.start_time == pytest.approx(1.0) and b.first_reverse_time == pytest.approx(1.0)
    assert b.end_time == pytest.approx(2.2)
    # Facing −x, the same motion along +x is reversing from the start: 0.8 m back.
    assert back_off(_poses([0.0, 0.4, 0.8], theta=math.pi)).distance == pytest.approx(0.8)


def test_back_off_of_a_forward_only_run_is_zero():
    from edwa_opt.metrics import back_off

    # An arc driven forwards, exactly integrated, then a stop and a turn on the spot.
    arc = rollout([0.0, 0.0, 0.3], [[0.5, 0.8]], 0.1, 40)[0]
    spin = np.column_stack((np.repeat(arc[-1:, :2], 5, axis=0),
                            arc[-1, 2] + 0.3 * np.arange(1, 6)))
    b = back_off(np.vstack((arc, spin)))
    assert b.distance == 0.0 and b.reversed_distance == 0.0 and not b.reversed
    assert math.isnan(b.start_time) and math.isnan(b.first_reverse_time)
    # Turning round and driving forwards the way it came is not a back-off either.
    assert back_off(np.vstack((_poses([0, 1, 2]), _poses([2, 1, 0], theta=math.pi)))
                    ).distance == 0.0


def test_back_off_of_a_wiggle_is_the_net_retreat_from_the_farthest_point():
    from edwa_opt.metrics import back_off

    # Forward 1.0, back 0.3, forward 0.2, back 0.3, forward 2.0: deepest drop 1.0 − 0.6 = 0.4.
    xs = [0.0, 0.5, 1.0, 0.85, 0.7, 0.9, 0.75, 0.6, 1.6, 2.6]
    b = back_off(_poses(xs), 0.5 * np.arange(len(xs)))
    assert b.distance == pytest.approx(0.4)
    assert b.reversed_distance == pytest.approx(0.6)
    assert (b.start_time, b.first_reverse_time, b.end_time) == pytest.approx((1.0, 1.0, 3.5))
    # Measured only from t = 2.0 (x = 0.7): forward 0.2, then back 0.3 below that maximum.
    late = back_off(_poses(xs), 0.5 * np.arange(len(xs)), since=2.0)
    assert late.distance == pytest.approx(0.3) and late.first_reverse_time == pytest.approx(2.5)


def test_back_off_of_a_reversing_arc_matches_its_length_and_ignores_float_noise():
    from edwa_opt.metrics import back_off, signed_step_lengths

    # 30 steps of (v, ω) = (−0.2, 0.5) exactly integrated: chords of 2|v/ω|·sin(ω·dt/2).
    arc = rollout([1.0, 2.0, 0.7], [[-0.2, 0.5]], 0.1, 30)[0]
    chord = 2 * 0.2 / 0.5 * math.sin(0.5 * 0.1 / 2)
    assert signed_step_lengths(arc) == pytest.approx(np.full(30, -chord))
    assert back_off(arc).distance == pytest.approx(30 * chord)
    # A stop that ends 1e-12 m behind its position is standing still, not a back-off.
    noisy = _poses([0.0, 1.0, 1.0 - 1e-12, 1.0 - 2e-12])
    assert back_off(noisy).distance == 0.0 and not back_off(noisy).reversed


@given(st.lists(st.floats(-1.0, 1.0, **finite), min_size=1, max_size=30))
def test_back_off_is_bounded_by_the_reversed_distance(steps):
    from edwa_opt.metrics import back_off

    b = back_off(_poses(np.concatenate(([0.0], np.cumsum(steps)))))
    backwards = -sum(s for s in steps if s < -1e-6)
    assert 0.0 <= b.distance <= b.reversed_distance + 1e-9
    assert b.reversed_distance == pytest.approx(backwards, abs=1e-9)
    assert b.distance >= max([-s for s in steps if s < -1e-6], default=0.0) - 1e-9


def test_back_off_rejects_malformed_input():
    from edwa_opt.metrics import back_off

    with pytest.raises(InputError, match="states"):
        back_off(np.zeros((4, 2)))
    with pytest.raises(InputError, match="times"):
        back_off(_poses([0.0, 1.0]), times=[0.0])
    with pytest.raises(ConfigurationError, match="tolerance"):
        back_off(_poses([0.0, 1.0]), tolerance=-1.0)


def test_longest_standstill_is_the_longest_run_of_standstill_steps(make_log):
    from edwa_opt.metrics import longest_run

    statuses = ["ok"] * 3 + ["standstill"] * 4 + ["recovery"] * 2 + ["standstill"] * 6 + ["ok"]
    log = make_log(np.zeros((len(statuses), 2)), dt=0.1, statuses=statuses)
    row = episode_metrics(log)
    assert row["longest_standstill"] == pytest.approx(0.6) and row["n_standstill"] == 10
    assert longest_run([]) == 0 and longest_run([False, False]) == 0
    assert longest_run([True] * 5) == 5


@given(st.lists(st.booleans(), max_size=60))
def test_longest_run_by_brute_force(flags):
    from edwa_opt.metrics import longest_run

    best = run = 0
    for f in flags:
        run = run + 1 if f else 0
        best = max(best, run)
    assert longest_run(flags) == best
