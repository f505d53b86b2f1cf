"""The NMPC specification (formulations.nmpc_spec): validation, move blocks, terminal cost."""

from __future__ import annotations

import numpy as np
import pytest

from formulations.checks import ConfigurationError
from formulations.nmpc_spec import SolverSettings, block_starts, terminal_cost_matrix
from tests import paper


def test_block_starts_cover_the_horizon_in_equal_blocks():
    assert block_starts(30, 1).tolist() == [0]
    assert block_starts(30, 30).tolist() == list(range(30))
    starts = block_starts(30, 7)
    lengths = np.diff(np.append(starts, 30))
    assert starts[0] == 0 and lengths.sum() == 30 and lengths.max() - lengths.min() <= 1


def test_terminal_cost_matrix_solves_the_riccati_equation():
    v, dt = 0.5, 0.1
    p = terminal_cost_matrix(v, dt, q=(1.0, 2.0, 0.5), r=(1.0, 0.25))
    a = np.array([[1, 0, 0], [0, 1, v * dt], [0, 0, 1.0]])
    b = np.array([[dt, 0], [0, v * dt**2 / 2], [0, dt]])
    q, r = np.diag([1.0, 2.0, 0.5]), np.diag([1.0, 0.25])
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    residual = a.T @ p @ a - p - a.T @ p @ b @ k + q
    assert np.max(np.abs(residual)) < 1e-8
    assert np.all(np.linalg.eigvalsh(p) > 0) and p == pytest.approx(p.T)


@pytest.mark.parametrize("options, match", [
    ({"horizon_steps": 0}, "horizon_steps"), ({"dt": 0.0}, "dt"), ({"blocks": 31}, "blocks"),
    ({"prediction": "psychic"}, "prediction"), ({"collision_margin": -0.1}, "collision_margin"),
    ({"v_min": 2.0}, "v_min"), ({"progress_mode": "sometimes"}, "progress_mode"),
    ({"weights": 1.0}, "weights"), ({"integrator": "rk4"}, "integrator"),
    ({"max_obstacles": -1}, "max_obstacles"), ({"sharpness": 0.0}, "sharpness"),
])
def test_spec_rejects_bad_values(options, match):
    with pytest.raises(ValueError, match=match):
        paper.nmpc_spec(**options)



def _solver_settings(**changes) -> SolverSettings:
    base = dict(name="fatrop", options={}, jit=None, scheme="converged", rti_iterations=1,
                rti_options={})
    return SolverSettings(**{**base, **changes})


@pytest.mark.parametrize("options, match", [
    ({"jit": "yes"}, "jit must be True, False or None"),
    ({"scheme": "sqp"}, "scheme must be one of"),
    ({"rti_iterations": 0}, r"rti_iterations must be an integer >= 1"),
    ({"rti_iterations": 1.5}, "rti_iterations must be an integer"),
    ({"rti_options": [("max_iter", 2)]}, "rti_options must be a mapping"),
    ({"options": 3}, "solver_options must be a mapping"),
])
def test_solver_settings_reject_bad_values(options, match):
    with pytest.raises(ConfigurationError, match=match):
        _solver_settings(**options)


def test_solver_settings_compare_and_hash_by_value(monkeypatch):
    a = _solver_settings(scheme="rti", rti_options={"max_iter": 2})
    b = _solver_settings(scheme="rti", rti_options={"max_iter": 2})
    assert a == b and hash(a) == hash(b)
    assert a != _solver_settings(scheme="rti", rti_options={"max_iter": 3})
    assert a != _solver_settings(scheme="rti", rti_iterations=2, rti_options={"max_iter": 2})
    monkeypatch.setenv("EDWA_OPT_JIT", " 0 ")
    assert not a.use_jit and _solver_settings(jit=True).use_jit
    monkeypatch.setenv("EDWA_OPT_JIT", "1")
    assert a.use_jit and not _solver_settings(jit=False).use_jit
