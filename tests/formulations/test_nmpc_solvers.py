"""The NMPC solvers (formulations.nmpc_solvers): every solver converges and agrees, iteration
limits, options, the stationarity certificate, the on-disk cache of compiled code."""

from __future__ import annotations


import numpy as np
import pytest

from formulations.nmpc import build_program
from formulations.nmpc_solvers import NmpcSolver, default_options
from tests import paper


GOAL, START = paper.NMPC_GOAL, paper.NMPC_START


OBSTACLES = paper.NMPC_OBSTACLES


RADII = paper.NMPC_RADII


_parameters = paper.nmpc_parameters


@pytest.fixture(scope="module")
def program():
    return build_program(paper.nmpc_spec(max_obstacles=6))


@pytest.mark.parametrize("solver", ["ipopt", "sqpmethod"])
def test_every_solver_converges_and_agrees_at_a_local_optimum(program, solver):
    """The NLP is not convex, so from a cold guess the solvers may find different local
    optima; started at one solver's optimum, the others must stay on it."""
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    w0 = program.guess_from_commands(program.best_constant_command(p), p)
    cold = NmpcSolver(program, solver).solve(p, w0, cold=True)
    assert cold.converged, cold.message
    assert cold.iterations > 0 and program.violation(cold.w, p) <= 1e-5
    fatrop = NmpcSolver(program, "fatrop")
    reference = fatrop.solve(p, w0, cold=True)
    assert reference.converged, reference.message
    # each started at the other's optimum stays there
    sol = NmpcSolver(program, solver).solve(p, reference.w, reference.lam_x, reference.lam_g)
    assert sol.converged, sol.message
    assert sol.cost == pytest.approx(reference.cost, abs=1e-5)
    back = fatrop.solve(p, cold.w)
    assert back.converged, back.message
    assert back.cost == pytest.approx(cold.cost, abs=1e-5)


def test_iteration_limit_gives_a_non_converged_solution_not_an_exception(program):
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "ipopt", {"max_iter": 1}).solve(p, program.braking_guess(p))
    assert not sol.converged and sol.iterations <= 1
    assert "Maximum_Iterations_Exceeded" in sol.message and sol.w.shape == (program.n_w,)


def test_unknown_solver_and_merged_options():
    with pytest.raises(ValueError, match="solver must be one of"):
        default_options("cplex")
    program = build_program(paper.nmpc_spec(horizon_steps=5, max_obstacles=1))
    solver = NmpcSolver(program, "ipopt", {"tol": 1e-4, "casadi": {"print_time": False}})
    assert solver.options["ipopt"]["tol"] == 1e-4
    assert solver.options["ipopt"]["mu_strategy"] == "adaptive"  # defaults kept
    assert NmpcSolver(program, "sqpmethod", {"qpsol": "qpoases"}).options[
        "qpsol_options"]["printLevel"] == "none"


def test_cold_start_options_drop_the_warm_start_tuning():
    from formulations.nmpc_solvers import cold_start_options
    ipopt = cold_start_options("ipopt")
    assert not any(k.startswith("warm_start") for k in ipopt) and "mu_init" not in ipopt
    assert cold_start_options("fatrop")["mu_init"] > default_options("fatrop")["mu_init"]
    assert cold_start_options("sqpmethod") == default_options("sqpmethod")


def test_stationarity_vanishes_at_a_solution_and_not_at_a_shifted_guess(program):
    state = np.array([0.5, 0.2, 0.6, 0.4, 0.1])
    p = _parameters(program, state)
    sol = NmpcSolver(program, "ipopt").solve(
        p, program.guess_from_commands(program.best_constant_command(p), p), cold=True)
    assert sol.converged and program.stationarity(sol.w, p, sol.lam_x, sol.lam_g) < 1e-5
    moved = np.concatenate((sol.poses[1], sol.commands[0]))
    p_next = _parameters(program, moved)
    shifted = program.shift(sol.w, sol.lam_x, sol.lam_g, p_next)
    assert program.stationarity(shifted[0], p_next, shifted[1], shifted[2]) > 1e-3


@pytest.mark.slow
def test_compiled_code_is_cached_on_disk(tmp_path):
    program = build_program(paper.nmpc_spec(horizon_steps=3, max_obstacles=1))
    first = NmpcSolver(program, "ipopt", jit=True, cache_dir=tmp_path)
    second = NmpcSolver(program, "ipopt", jit=True, cache_dir=tmp_path)
    assert not first.cache_hit and first.compile_time > 0
    assert second.cache_hit and second.compile_time == 0.0
    assert len(list(tmp_path.glob("nmpc_ipopt_*.so"))) == 1
    p = _parameters(program, np.array([0.0, 0.0, 0.5, 0.0, 0.0]), OBSTACLES[:1], RADII[:1])
    w0 = program.guess_from_commands([0.2, 0.0], p)
    a, b = NmpcSolver(program, "ipopt").solve(p, w0), second.solve(p, w0)
    assert a.converged and b.converged and b.cost == pytest.approx(a.cost, abs=1e-9)



# ---------------------------------------------------------------- issue 13: compiled code
def test_jit_without_a_compiler_warns_and_solves_uncompiled(program, tmp_path, monkeypatch):
    import shutil

    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.warns(RuntimeWarning, match="C compiler"):
        solver = NmpcSolver(program, "fatrop", jit=True, cache_dir=tmp_path)
    assert not solver.jit and solver.compile_time == 0.0
    assert not list(tmp_path.glob("*.so"))
    p = _parameters(program, np.array([0.0, 0.0, 0.6, 0.5, 0.0]))
    assert solver.solve(p, program.braking_guess(p), cold=True).converged


def test_a_failed_compilation_warns_and_solves_uncompiled(tmp_path, monkeypatch):
    import subprocess

    def fail(*args, **kwargs):
        raise subprocess.CalledProcessError(1, args[0], stderr=b"cc: fatal error")

    program = build_program(paper.nmpc_spec(horizon_steps=3, max_obstacles=1))
    monkeypatch.setattr(subprocess, "run", fail)
    with pytest.warns(RuntimeWarning, match="compiling"):
        solver = NmpcSolver(program, "fatrop", jit=True, cache_dir=tmp_path)
    assert not solver.jit and not list(tmp_path.glob("*.so"))


class _NoSolver:
    """Stands in for ca.nlpsol when only the code-generation path is exercised."""

    def generate_dependencies(self, name):
        with open(name, "w") as f:
            f.write("")


def test_the_cache_key_changes_with_the_program(tmp_path, monkeypatch):
    """Programs that differ in any expression get different libraries; the same program
    built twice (new symbols, same expressions) gets the same one, and so does one that
    differs only in bounds (the margin sits in lbg, passed at every call, not compiled).
    Compilation is stubbed: only the file names are compared."""
    import subprocess
    from pathlib import Path

    import casadi as ca

    from formulations.nmpc import NmpcProgram

    def fake(cmd, **kwargs):
        Path(cmd[cmd.index("-o") + 1]).write_bytes(b"")
        return subprocess.CompletedProcess(cmd, 0)

    monkeypatch.setattr(subprocess, "run", fake)
    monkeypatch.setattr(ca, "nlpsol", lambda *a, **k: _NoSolver())
    names = []
    for spec in (paper.nmpc_spec(horizon_steps=3, max_obstacles=1),
                 paper.nmpc_spec(horizon_steps=3, max_obstacles=1),
                 paper.nmpc_spec(horizon_steps=3, max_obstacles=1, collision_margin=0.02),
                 paper.nmpc_spec(horizon_steps=3, max_obstacles=1, robot_radius=0.1),
                 paper.nmpc_spec(horizon_steps=3, max_obstacles=1, slack_weight=500.0)):
        NmpcSolver(NmpcProgram(spec), "fatrop", jit=True, cache_dir=tmp_path)  # new symbols
        names.append(sorted(p.name for p in tmp_path.glob("*.so")))
    assert len(names[0]) == 1 and names[1] == names[0] and names[2] == names[0]
    assert len(names[3]) == 2 and len(names[4]) == 3


def test_solutions_report_their_cpu_time(program):
    p = _parameters(program, np.array([0.0, 0.0, 0.6, 0.5, 0.0]))
    sol = NmpcSolver(program, "fatrop").solve(p, program.braking_guess(p), cold=True)
    assert sol.converged and sol.cpu_time > 0.0
    assert isinstance(sol.w, np.ndarray) and sol.w.shape == (program.n_w,)


def test_compiled_sequence_costs_equal_the_virtual_machines(tmp_path):
    """NmpcProgram.compile_helpers: the compiled sequence costs are the uncompiled ones, bit
    for bit, on seeded random command sequences; a second program of the same spec loads
    the cached library instead of compiling again."""
    from formulations.nmpc import NmpcProgram

    spec = paper.nmpc_spec(horizon_steps=4, max_obstacles=2)
    plain, compiled, again = NmpcProgram(spec), NmpcProgram(spec), NmpcProgram(spec)
    assert compiled.compile_helpers(tmp_path) and compiled.helpers_compiled
    assert len(list(tmp_path.glob("sequence_cost_*.so"))) == 1
    assert again.compile_helpers(tmp_path)
    assert len(list(tmp_path.glob("*.so"))) == 1
    rng = np.random.default_rng(7)
    p = _parameters(plain, np.array([0.0, 0.0, 0.6, 0.5, 0.0]), OBSTACLES[:2], RADII[:2])
    commands = np.column_stack((rng.uniform(0, 1, 4 * 9), rng.uniform(-2, 2, 4 * 9)))
    commands = commands.reshape(9, 4, 2)
    for a, b, c in zip(plain.sequence_cost(commands, p), compiled.sequence_cost(commands, p),
                       again.sequence_cost(commands, p)):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    # one sequence at a time is the same as the batch
    single = [plain.sequence_cost(u, p)[0][0] for u in commands]
    assert np.array_equal(single, plain.sequence_cost(commands, p)[0])
