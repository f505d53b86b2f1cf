"""Solvers for the NMPC program: construction (once), options, compiled-code cache, one solve.

Three CasADi ``nlpsol`` plugins are offered, chosen by name:

``"ipopt"``
    Interior point with MUMPS, warm started from the shifted primal *and* dual solution
    (``warm_start_init_point``). Options measured on this kind of machine (NMPC-NOTES.md):
    ``mu_init 1e-3`` and warm-start pushes of 1e-6 so that a good guess is not pushed back into
    the interior, ``mu_strategy adaptive``, ``tol 1e-6``, no NLP scaling.
``"fatrop"``
    Fatrop, which exploits the stage structure (``structure_detection auto`` with the
    ``equality`` flags of the program); primal warm start only (CasADi creates a fresh Fatrop
    solver on every call and passes it no duals), so ``mu_init 1e-5`` and bound pushes of 1e-6
    (on paper_scene_1: median 14 iterations per step against 18 with 1e-4 and 18 with Fatrop's
    warm-start option); a separate cold-start solver keeps Fatrop's usual 0.1.
``"sqpmethod"``
    CasADi's SQP with HPIPM (structure-exploiting QPs) on the exact Hessian made positive
    definite by ``eigen-clip``. Its status can be stale when a
    call returns early, so a solve counts as converged only if it also iterated (or the
    warm start already satisfied the constraints) and the returned point is feasible.

``options`` passed by the caller are merged into the plugin's own options (``ipopt`` and
``fatrop``: the nested dict; ``sqpmethod``: its top level); the key ``"casadi"`` holds options
for ``nlpsol`` itself (e.g. ``{"casadi": {"expand": False}}``).

Calls: every solve goes through CasADi's ``Function.buffer`` on arrays the solver owns (its
inputs copied in, its outputs copied out), not through the dict call, whose conversion of the
arguments and results to and from ``DM`` cost about 0.6 ms a step here (paired, paper_scene_1,
N = 30); the finiteness check of the guess likewise (0.42 ms as a DM call, 0.04 ms so).

Compiled code: with ``jit=True`` the NLP's functions are generated as C, compiled once with the
system C compiler and cached on disk in ``cache_dir`` under a hash of the program's expressions,
options and CasADi version; later builds (tests, the main job) load the cached library.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import casadi as ca
import numpy as np

__all__ = ["SOLVERS", "default_options", "cold_start_options", "NmpcSolver", "NmpcSolution",
           "default_cache_dir", "BufferedCall", "compiled_function"]

from .nmpc_spec import SOLVERS  # noqa: E402  (defined without CasADi)

#: Wall-clock bound of one IPOPT call, s (a step's solve takes 5-100 ms here).
SOLVE_TIME_LIMIT = 5.0
# -O1: the generated code is straight-line arithmetic; -O2 compiled slower for no gain here
_CFLAGS: tuple[str, ...] = ("-O1", "-fPIC", "-shared")


def default_options(solver: str) -> dict:
    """The plugin options each solver starts from (before the caller's are merged in)."""
    # Every call is bounded: IPOPT by iterations and wall-clock seconds (max_wall_time);
    # Fatrop by iterations only (it has no time option); SQP by max_iter and CasADi's default
    # of 3 line-search steps (sqpmethod has no time option either). A NaN or a coordinate near
    # 1e155 once made Fatrop loop forever despite max_iter: the planner stops such inputs
    # before they reach any solver.
    if solver == "ipopt":
        return {"print_level": 0, "sb": "yes", "max_iter": 100, "max_wall_time": SOLVE_TIME_LIMIT,
                "tol": 1e-6,
                "mu_strategy": "adaptive", "nlp_scaling_method": "none",
                "warm_start_init_point": "yes", "mu_init": 1e-3,
                "warm_start_bound_push": 1e-6, "warm_start_bound_frac": 1e-6,
                "warm_start_slack_bound_push": 1e-6, "warm_start_slack_bound_frac": 1e-6,
                "warm_start_mult_bound_push": 1e-6, "linear_solver": "mumps"}
    if solver == "fatrop":
        # Fatrop restarts its barrier every call (no dual warm start through CasADi): a small
        # mu_init and bound push keep a good primal guess near the central path.
        return {"print_level": 0, "max_iter": 100, "tol": 1e-6, "mu_init": 1e-5,
                "bound_push": 1e-6, "bound_frac": 1e-6}
    if solver == "sqpmethod":
        # HPIPM exploits the stage structure; eigen-clip keeps the QP's Hessian positive
        # definite without the large uniform shift of "regularize" or the sign flips of
        # "eigen-reflect" (both crawled here, linearly convergent, > 300 iterations).
        return {"qpsol": "hpipm", "hessian_approximation": "exact",
                "convexify_strategy": "eigen-clip", "max_iter": 100, "tol_pr": 1e-6,
                "tol_du": 1e-6, "print_header": False, "print_iteration": False,
                "print_status": False, "error_on_fail": False}
    raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")


def cold_start_options(solver: str) -> dict:
    """The options of the solver used when there is no warm start (the first step of an
    episode, or a retry after a failure): the warm-start tuning (a small initial barrier
    parameter, tiny bound pushes) suits a guess that is nearly optimal and slows a cold
    solve down (Fatrop from a grid seed: 93 iterations with mu_init 1e-3, 32 with 0.1)."""
    options = default_options(solver)
    if solver == "ipopt":
        for key in [k for k in options if k.startswith("warm_start")] + ["mu_init"]:
            options.pop(key)
    elif solver == "fatrop":
        options.update(mu_init=0.1, bound_push=1e-2, bound_frac=1e-2)
    return options


def default_cache_dir() -> Path:
    """Where compiled NMPC code is cached: ``$EDWA_OPT_CACHE`` or ``~/.cache/edwa-opt``."""
    return Path(os.environ.get("EDWA_OPT_CACHE", Path.home() / ".cache" / "edwa-opt"))


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def _build_library(generate, lib: Path, compiler: str, what: str) -> bool:
    """Write C source with ``generate(filename)`` (run inside a temporary directory of the
    cache), compile it to ``lib`` (atomically: a concurrent build never sees half a library);
    False, with a warning, if that fails."""
    try:
        with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
            cwd = os.getcwd()
            try:
                os.chdir(tmp)
                generate("source.c")
            finally:
                os.chdir(cwd)
            partial = Path(tmp) / lib.name
            subprocess.run([compiler, *_CFLAGS, str(Path(tmp) / "source.c"), "-o", str(partial)],
                           check=True, capture_output=True)
            os.replace(partial, lib)
    except (OSError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, "stderr", b"") or b""
        warnings.warn(f"compiling {what} failed ({exc}; "
                      f"{detail.decode(errors='replace').strip()[:200]}); it runs without "
                      "compiled code", RuntimeWarning, stacklevel=4)
        return False
    return True


def compiled_function(function: ca.Function, cache_dir: str | os.PathLike | None = None
                      ) -> tuple[ca.Function | None, float]:
    """``function`` as compiled C code, cached on disk like the solvers' (a hash of its
    serialised expressions, CasADi's version, the compiler and its flags), and the seconds
    spent compiling (0 on a cache hit); (None, 0) with a warning when there is no C compiler
    or compiling fails. The compiled function computes the same operations in the same order
    as CasADi's virtual machine (no -ffast-math, no FMA contraction at these flags)."""
    compiler = _compiler()
    if compiler is None:
        warnings.warn(f"compiling {function.name()} needs a C compiler (gcc or cc, or $CC) on "
                      "PATH; it runs without compiled code", RuntimeWarning, stacklevel=2)
        return None, 0.0
    key = hashlib.sha256()
    for part in (ca.__version__, compiler, " ".join(_CFLAGS), function.serialize()):
        key.update(part.encode())
        key.update(b"\0")
    cache = Path(cache_dir) if cache_dir else default_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    lib = cache / f"{function.name()}_{key.hexdigest()[:20]}.so"
    t0 = time.perf_counter()
    if not lib.exists() and not _build_library(
            lambda name: function.generate(name), lib, compiler, function.name()):
        return None, 0.0
    elapsed = time.perf_counter() - t0
    return ca.external(function.name(), str(lib)), elapsed


def _merge(base: dict, extra: Mapping) -> dict:
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


class BufferedCall:
    """One CasADi Function evaluated through ``Function.buffer`` on numpy arrays it owns.

    ``inputs[name]`` and ``outputs[name]`` are the bound arrays (an input left unset is read
    as zeros, as the dict call defaults it); :meth:`__call__` evaluates once and raises
    ``RuntimeError`` when the Function reports a non-zero return code. The buffer holds raw
    pointers into the arrays: a pickled copy binds arrays of its own.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self.inputs = {name: np.zeros(function.nnz_in(i))
                       for i, name in enumerate(function.name_in())}
        self.outputs = {name: np.zeros(function.nnz_out(i))
                        for i, name in enumerate(function.name_out())}
        for i, name in enumerate(function.name_in()):
            self._buffer.set_arg(i, memoryview(self.inputs[name]))
        for i, name in enumerate(function.name_out()):
            self._buffer.set_res(i, memoryview(self.outputs[name]))

    def __call__(self) -> None:
        self._evaluate()
        code = self._buffer.ret()
        if code != 0:
            raise RuntimeError(f"{self.function.name()} returned code {code}")

    def __reduce__(self):
        return (type(self), (self.function,))

    def stats(self) -> dict:
        """The statistics of the last evaluation (the buffer's own memory, not the
        Function's: ``Function.stats()`` does not see buffered calls)."""
        return dict(self._buffer.stats())


@dataclass(frozen=True)
class NmpcSolution:
    """One solve of the program.

    Attributes
    ----------
    w, lam_x, lam_g : numpy.ndarray
        Primal and dual vectors returned (the non-converged iterate when ``converged`` is False).
    cost : float
        The minimised objective J (the planner reports −J).
    poses, commands : numpy.ndarray, shapes (N+1, 3), (N, 2)
    clearance, slack : float
        m and σ at the solution.
    converged : bool
        The solver reports success, it iterated (or the start was already optimal), the
        objective is finite and every constraint holds within ``tolerance``.
    status, message : str
        The solver's own return status, and why the solve was judged as it was.
    iterations : int
    solve_time : float
        Wall-clock seconds of the solver call.
    cpu_time : float
        Process CPU seconds of the solver call (immune to being descheduled).
    max_violation : float
        Largest bound or constraint violation at w.
    """

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    cost: float
    poses: np.ndarray
    commands: np.ndarray
    clearance: float
    slack: float
    converged: bool
    status: str
    message: str
    iterations: int
    solve_time: float
    max_violation: float
    stats: Mapping[str, Any] = field(default_factory=dict)
    cpu_time: float = 0.0


class NmpcSolver:
    """A solver for one :class:`~formulations.nmpc.NmpcProgram`, built once.

    Parameters
    ----------
    program : NmpcProgram
    solver : {"ipopt", "fatrop", "sqpmethod"}
    options : Mapping, optional
        Merged into the plugin's options (see the module docstring).
    jit : bool
        Compile the NLP's functions to C (cached on disk, see ``cache_dir``).
    cache_dir : str or Path, optional
        Directory of the compiled-code cache (:func:`default_cache_dir` when None).
    tolerance : float
        Largest constraint violation a converged solution may have.

    Attributes
    ----------
    construction_time : float
        Seconds spent building the solver (including any compilation).
    compile_time : float
        Seconds spent compiling (0 when jit is off or the cache was hit).
    cache_hit : bool
    """

    def __init__(self, program, solver: str = "fatrop", options: Mapping | None = None, *,
                 jit: bool = False, cache_dir: str | os.PathLike | None = None,
                 tolerance: float = 1e-5):
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        t0 = time.perf_counter()
        self.program, self.solver_name, self.tolerance = program, solver, float(tolerance)
        options = dict(options or {})
        casadi_options = options.pop("casadi", {})
        self.options = self._options(solver, default_options(solver), options, casadi_options)
        cold = self._options(solver, cold_start_options(solver), options, casadi_options)
        # Fatrop takes a primal guess only; IPOPT and SQP take the duals too.
        self.uses_duals = solver != "fatrop"
        self.compile_time, self.cache_hit = 0.0, False
        nlp = program.nlp
        warm_opts, cold_opts = self.options, cold
        self.jit = False
        if jit:
            cache = Path(cache_dir) if cache_dir else default_cache_dir()
            library = self._compiled(self.options, cache)
            if library is not None:
                nlp, self.jit = library, True
                # the library already holds every derivative; there is nothing left to expand
                warm_opts = {**warm_opts, "expand": False}
                cold_opts = {**cold_opts, "expand": False}
        # f and ∇f at the initial guess, checked before every call: Fatrop never returns once
        # an evaluation is NaN (e.g. a guess whose every node sits on the goal, where the
        # heading's atan2 has no derivative), and regularity_check does not stop it.
        expr = program.nlp
        # f, ∇f, g and the nonzeros of ∂g/∂x at the guess: a NaN in any of them (e.g. the
        # gradient of a distance at its kink, a robot exactly on an obstacle's centre) makes
        # Fatrop loop for ever, so such a guess never reaches a solver.
        jac = ca.jacobian(expr["g"], expr["x"])
        self._guess_check = ca.Function("nmpc_guess_check", [expr["x"], expr["p"]],
                                        [ca.vertcat(expr["f"], ca.gradient(expr["f"], expr["x"]),
                                                    expr["g"], jac.nz[:])])
        self._solver = ca.nlpsol(f"nmpc_{solver}", solver, nlp, warm_opts)
        self._cold_solver = ca.nlpsol(f"nmpc_{solver}_cold", solver, nlp, cold_opts)
        self._calls: dict[str, BufferedCall] = {}   # bound on first use (_call)
        self.construction_time = time.perf_counter() - t0

    def _call(self, key: str) -> BufferedCall:
        """The buffered call of the warm (``"warm"``) or cold (``"cold"``) solver or of the
        guess check (``"check"``), bound on first use with the constant bounds written in."""
        call = self._calls.get(key)
        if call is None:
            function = {"warm": self._solver, "cold": self._cold_solver,
                        "check": self._guess_check}[key]
            call = self._calls[key] = BufferedCall(function)
            if key != "check":
                for name in ("lbx", "ubx", "lbg", "ubg"):
                    call.inputs[name][:] = getattr(self.program, name)
        return call

    def _options(self, solver: str, plugin_defaults: dict, options: Mapping,
                 casadi_options: Mapping) -> dict:
        top = _merge({"expand": True, "print_time": False, "error_on_fail": False},
                     casadi_options)
        plugin = _merge(plugin_defaults, options)
        if solver == "sqpmethod":
            opts = _merge(top, plugin)
            qp_defaults = {"error_on_fail": False}
            if opts["qpsol"] == "qpoases":
                qp_defaults["printLevel"] = "none"
            opts["qpsol_options"] = _merge(qp_defaults, opts.get("qpsol_options", {}))
        else:
            opts = {**top, solver: plugin}
        if solver == "fatrop":
            opts["structure_detection"] = "auto"
            opts["equality"] = list(self.program.equality)
        return opts

    # ---------------------------------------------------------------- compiled code
    def _compiled(self, opts: dict, cache_dir: Path) -> str | None:
        """Path of a shared library with the NLP's functions, compiled on first use; None
        (with a warning) when there is no C compiler or the compilation fails, and the
        solver then runs the functions in CasADi's virtual machine.

        The cache key is a hash of everything that changes the generated code: the program
        itself (x, p, f and g as one serialised CasADi Function, so every spec field that
        reaches the expressions), the plugin and its options (they decide which derivative
        functions are generated), CasADi's version, the compiler and its flags."""
        compiler = _compiler()
        if compiler is None:
            warnings.warn("jit=True needs a C compiler (gcc or cc, or $CC) on PATH; the NMPC "
                          "runs without compiled code", RuntimeWarning, stacklevel=3)
            return None
        nlp = self.program.nlp
        key = hashlib.sha256()
        for part in (ca.__version__, self.solver_name, compiler, " ".join(_CFLAGS),
                     repr(sorted((k, repr(v)) for k, v in opts.items()))):
            key.update(part.encode())
            key.update(b"\0")
        key.update(ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).serialize()
                   .encode())
        digest = key.hexdigest()[:20]
        cache_dir.mkdir(parents=True, exist_ok=True)
        lib = cache_dir / f"nmpc_{self.solver_name}_{digest}.so"
        if lib.exists():
            self.cache_hit = True
            return str(lib)
        t0 = time.perf_counter()
        builder = ca.nlpsol("nmpc_codegen", self.solver_name, nlp, opts)
        if not _build_library(builder.generate_dependencies, lib, compiler,
                              "the NMPC's functions"):
            return None
        self.compile_time = time.perf_counter() - t0
        return str(lib)

    # ---------------------------------------------------------------- solve
    def solve(self, p, w0, lam_x0=None, lam_g0=None, *, cold: bool = False) -> NmpcSolution:
        """Solve once from a guess. Never raises for a numerical failure: a solver exception
        becomes a non-converged solution whose message says what happened.

        ``cold=True`` uses the cold-start options (:func:`cold_start_options`) and ignores
        any multipliers given."""
        prog = self.program
        p = np.asarray(p, dtype=float)
        call = self._call("cold" if cold else "warm")
        x0, lam_x_in, lam_g_in = call.inputs["x0"], call.inputs["lam_x0"], call.inputs["lam_g0"]
        x0[:] = np.asarray(w0, dtype=float).reshape(-1)
        call.inputs["p"][:] = p.reshape(-1)
        if self.uses_duals and not cold and lam_x0 is not None and lam_g0 is not None:
            lam_x_in[:], lam_g_in[:] = np.ravel(lam_x0), np.ravel(lam_g0)
        else:   # what the dict call passes when no multipliers are given
            lam_x_in.fill(0.0)
            lam_g_in.fill(0.0)
        check = self._call("check")
        check.inputs["i0"][:] = x0
        check.inputs["i1"][:] = call.inputs["p"]
        t0, c0 = time.perf_counter(), time.process_time()
        check()
        if not np.isfinite(check.outputs["o0"]).all():
            ran, error = False, ("non-finite objective or gradient (or constraint Jacobian) at "
                                 "the initial guess; not passed to the solver")
        else:
            try:
                call()
                ran, error = True, ""
            except Exception as exc:  # a numerical failure must not escape the control loop
                ran, error = False, f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1]}"
        elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
        stats = call.stats() if ran else {}
        if not ran:
            w = x0.copy()
            lam_x = np.zeros(prog.n_w)
            lam_g = np.zeros(prog.n_g)
            cost = math.nan
            g = None
        else:
            out = call.outputs
            w, lam_x, lam_g = out["x"].copy(), out["lam_x"].copy(), out["lam_g"].copy()
            cost = float(out["f"][0])
            g = out["g"]   # the solver's own g at w: no second evaluation of the constraints
        iterations = int(stats.get("iter_count", 0) or 0)
        status = str(stats.get("return_status", "exception" if error else "unknown"))
        violation = prog.violation(w, p, g) if np.all(np.isfinite(w)) else math.inf
        reasons = []
        if error:
            reasons.append(error)
        elif not stats.get("success", False):
            reasons.append(f"solver status {status}")
        if not math.isfinite(cost):
            reasons.append("non-finite objective")
        if violation > self.tolerance:
            reasons.append(f"constraint violation {violation:.2e} > {self.tolerance:.0e}")
        if self.solver_name == "sqpmethod" and iterations == 0 and not reasons:
            # a stale early return leaves the guess unchanged: accept it only if it is optimal
            residual = prog.stationarity(w, p, lam_x, lam_g)
            if not residual <= 1e-5:
                reasons.append(f"returned without iterating, stationarity {residual:.1e}")
        parts = prog.unpack(w)
        return NmpcSolution(
            w=w, lam_x=lam_x, lam_g=lam_g, cost=cost, poses=parts["poses"],
            commands=parts["commands"], clearance=parts["clearance"], slack=parts["slack"],
            converged=not reasons, status=status,
            message="; ".join(reasons) if reasons else f"converged ({status})",
            iterations=iterations, solve_time=elapsed, max_violation=violation, stats=stats,
            cpu_time=cpu)
