"""The NMPC program's specification: everything that fixes the NLP's structure.

:class:`NmpcSpec` holds the horizon, the robot's box and rates, the objective's weights (the
window search's :class:`~formulations.costs.ObjectiveWeights`), the obstacle model and the
NMPC's own options; :func:`block_starts` lays out move blocking and
:func:`terminal_cost_matrix` gives the LQR terminal cost. No CasADi here.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Literal, Mapping

import numpy as np

from .checks import (ConfigurationError, require_bool, require_choice, require_int,
                     require_number, require_optional_bool)
from .costs import PROGRESS_MODES, ObjectiveWeights
from .dynamics import INTEGRATORS, PREDICTIONS
from .nmpc_inputs import SLOT_ASSIGNMENTS

__all__ = ["SOLVERS", "SCHEMES", "OBJECTIVE_FORMS", "SolverSettings", "NmpcSettings", "NmpcSpec",
           "block_starts",
           "terminal_cost_matrix"]

SOLVERS: tuple[str, ...] = ("ipopt", "fatrop", "sqpmethod")
"""CasADi ``nlpsol`` plugins the NMPC can use (see :mod:`formulations.nmpc_solvers`); defined
here, without CasADi, so that configurations can be checked without importing it."""

OBJECTIVE_FORMS: tuple[str, ...] = ("progress", "window", "smooth")
"""What the NMPC optimises (:class:`NmpcSettings` ``objective_form``; the formulas are in
:mod:`formulations.nmpc` and the README):

``"progress"``
    −G + w_s·R with G = α·Dh(x_N) + β·dist_s(m) + γ·vel(mean v) + w_p·progress, raw terms
    (no eq. 12-14), a smooth clearance and the goal-progress reward (the NMPC's original
    objective); R is the mean squared normalised rate, w_s = ``smoothness`` (a regulariser).
``"window"``
    −G_c + w_s·R with G_c EDWA's G after eq. 12-14, the denominators being the current step's
    window sums over the admissible samples (constants per step, NLP parameters), eq. 6
    exact (l capped at L) and progress floored as the window search scores it: with one
    constant command (``blocks=1``) the window search's own objective over the continuous
    window.
``"smooth"``
    ``"progress"`` with the command-change penalty raised from the regulariser w_s to
    ``change_weight``: smoothness optimised directly.
"""
SCHEMES: tuple[str, ...] = ("converged", "rti")
"""How each step is solved: to convergence, or by a guarded real-time iteration."""


@dataclass(frozen=True, slots=True)
class SolverSettings:
    """Which NLP solver solves the program, and how (see :mod:`formulations.nmpc_solvers`).

    Parameters
    ----------
    name : {"ipopt", "fatrop", "sqpmethod"}
        The CasADi ``nlpsol`` plugin (flat option ``solver``).
    options : Mapping
        Merged into the plugin's options; the key ``"casadi"`` holds ``nlpsol``'s own.
    scheme : {"converged", "rti"}
        ``"converged"``: every step solves the program to convergence with ``name``.
        ``"rti"``: a real-time iteration: ``rti_iterations`` SQP iterations (CasADi's
        ``sqpmethod``, QPs by HPIPM on the program's stage structure) from the previous
        step's shifted primal and dual solution, used only if the rollout of its commands
        passes :meth:`formulations.nmpc.NmpcProgram.check_plan`, else the step falls back
        to the converged solve.
    rti_iterations : int
        SQP iterations per step of the ``"rti"`` scheme (≥ 1).
    rti_options : Mapping
        Merged into the options of the RTI's ``sqpmethod`` (e.g.
        ``{"qpsol_options": {"hpipm": {"mode": "balance"}}}``).
    jit : bool or None
        Compile the NLP's functions to C, cached on disk (``cache_dir``). None means on,
        unless the environment variable ``EDWA_OPT_JIT`` is ``0`` (the test suite sets it:
        every program variant would compile once, 15-20 s each); see :attr:`use_jit`.
        Without a C compiler, or if compiling fails, the solver warns and runs without
        compiled code.
    cache_dir : str or None
        Compiled-code cache directory (``$EDWA_OPT_CACHE`` or ``~/.cache/edwa-opt`` if None).
    """

    name: str
    options: Mapping[str, Any]
    scheme: str
    rti_iterations: int
    rti_options: Mapping[str, Any]
    jit: bool | None = None   # None survives TOML (which drops None) as the default
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        require_choice("solver", self.name, SOLVERS)
        for name in ("options", "rti_options"):
            value = getattr(self, name)
            if not isinstance(value, Mapping):
                flat = "solver_options" if name == "options" else name
                raise ConfigurationError(
                    f"{flat} must be a mapping, got {type(value).__name__}")
            # A copy (a plain dict, so that the settings pickle for worker processes).
            object.__setattr__(self, name, dict(value))
        object.__setattr__(self, "jit", require_optional_bool("jit", self.jit))
        require_choice("scheme", self.scheme, SCHEMES)
        object.__setattr__(self, "rti_iterations",
                           require_int("rti_iterations", self.rti_iterations, 1))
        if self.cache_dir is not None and not isinstance(self.cache_dir, str):
            raise ConfigurationError(f"cache_dir must be a path string or None, got "
                                     f"{self.cache_dir!r}")

    @property
    def use_jit(self) -> bool:
        """Whether the solver compiles its functions: ``jit``, or when it is None, unless
        ``$EDWA_OPT_JIT`` is ``0``."""
        if self.jit is not None:
            return self.jit
        return os.environ.get("EDWA_OPT_JIT", "1").strip() != "0"

    def _key(self) -> tuple:
        return (self.name, repr(sorted(self.options.items())), self.jit, self.scheme,
                self.rti_iterations, repr(sorted(self.rti_options.items())), self.cache_dir)

    def __eq__(self, other) -> bool:
        if not isinstance(other, SolverSettings):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


@dataclass(frozen=True, slots=True)
class NmpcSettings:
    """The NMPC program's own settings: horizon, obstacle model, penalties (no robot, no
    objective weights). No defaults for preset quantities: the values come from a preset
    (:mod:`edwa_opt.presets`, where each has its reason).

    Parameters
    ----------
    dt : float
        Control period, s (> 0).
    horizon_steps : int
        N, control periods in the horizon (T = N·dt), ≥ 1.
    integrator : {"exact", "euler"}
        Discretisation of :func:`formulations.dynamics.unicycle_step`.
    prediction : {"static", "constant_velocity"}
        Obstacle positions over the horizon: the snapshot (the paper's) or c + t·v.
    collision_margin : float
        Required surface distance at every predicted state, m (≥ 0), on top of both radii.
    max_obstacles : int
        Obstacle slots (≥ 0); unused slots are parked far away.
    progress_mode : {"end", "mean"}
        Where the goal-progress reward 1 − Dist (weight ``weights.progress``) is measured: at
        the plan's end, as the window search does, or averaged over the predicted states.
    slack_weight : float
        Weight of the exactly-penalised (L1) slack σ on the obstacle constraints; 0 makes them
        hard. Any weight above the constraint's multiplier recovers the hard solution when one
        exists, so a value well above the objective's scale (≈ 1) keeps feasible plans exact.
    smoothness : float
        Weight of the mean squared rate (Δv/(a·dt))² + (Δω/(b·dt))², dimensionless (≥ 0). Small
        (1e-3): it regularises the Hessian and breaks ties between equally good plans without
        moving the optimum noticeably.
    sharpness : float
        s of :func:`~formulations.costs.smooth_clearance` (> 0).
    kink_smoothing : float
        ε ≥ 0 of the cost terms' ``smoothing`` (rad for the heading error, m for the distance
        to the goal): |θ| and ‖p − goal‖ have kinks exactly where the optimum likes to sit (the
        end pointing at the goal, or on it), which stalls Newton-type solvers; sqrt(·² + ε²) − ε
        moves the objective by less than ε/π in heading and ε/‖goal − start‖ in Dist.
        Unused by the ``"window"`` form, which keeps the paper's definitions (|θ| at x_N as
        an exact epigraph variable instead).
    terminal_braking : bool
        Require, at the last predicted state, a surface distance of at least
        ``collision_margin + v²/(2a)`` to every obstacle (v the last command): the robot can
        still brake to a stop beyond the horizon. It is the NMPC's form of DWA's braking
        admissibility V_m (eq. 3), and what keeps the receding horizon from driving into a
        state whose every continuation collides.
    terminal_weight : float
        Weight of the LQR terminal cost (:func:`terminal_cost_matrix`), 0 disables it.
    blocks : int or None
        K blocks of constant command (move blocking, 1 ≤ K ≤ N); None means K = N. K = 1 is
        the window search's decision space: one constant command inside V_c ∩ V_d.
    terminal_speed : float or None
        Reference speed of the terminal cost's linearisation, m/s (> 0; v_max/2 when None).
    approach_radius : float or None
        Goal approach (not in the paper; issue 12), m (> 0), or None (off). Within R of the
        goal every stage's speed is capped at v_max·d₀/R (d₀ the current distance to the goal)
        and the objective's heading-like and velocity rewards give way to clearance and
        progress (:func:`formulations.nmpc_inputs.approach_parameters`): the counterpart of
        the window search's option of the same name.
    objective_form : {"progress", "window", "smooth"}
        What the program optimises (:data:`OBJECTIVE_FORMS`).
    change_weight : float
        w_Δ ≥ 0, the weight of the mean squared command change
        (1/N)·Σ_k (Δv_k/(a·dt))² + (Δω_k/(b·dt))² (Δ from the current command included) in
        the ``"smooth"`` form, where it replaces ``smoothness``; > 0 there, unused otherwise.
    slot_assignment : {"nearest", "per_stage"}
        How the ``max_obstacles`` slots are filled (issue 12 item 3,
        :data:`formulations.nmpc_inputs.SLOT_ASSIGNMENTS`): ``"nearest"``, one set for the
        whole horizon, nearest to the current position first; ``"per_stage"``, one set per
        stage k = 0 … N, the obstacles nearest the warm-start path's pose at t_k (obstacles
        predicted to t_k), so that n slots per stage cover up to (N + 1)·n obstacles along
        the way.
    max_walls : int
        Wall slots per stage (≥ 0; issue 12 item 6): the walls nearest the warm-start path's
        pose at each stage enter as half-plane rows
        (:func:`formulations.nmpc_inputs.stage_wall_rows`) with the obstacles' clearance,
        margin, slack and terminal braking. 0 leaves walls out; a planner builds its program
        without wall slots for an observation without walls.
    """

    dt: float
    horizon_steps: int
    integrator: Literal["exact", "euler"]
    prediction: Literal["static", "constant_velocity"]
    collision_margin: float
    max_obstacles: int
    progress_mode: Literal["end", "mean"]
    slack_weight: float
    smoothness: float
    sharpness: float
    kink_smoothing: float
    terminal_braking: bool
    terminal_weight: float
    objective_form: Literal["progress", "window", "smooth"]
    change_weight: float
    slot_assignment: Literal["nearest", "per_stage"]
    max_walls: int
    blocks: int | None = None
    terminal_speed: float | None = None
    approach_radius: float | None = None

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("dt", require_number("dt", self.dt, 0.0, 10.0, lo_open=True))
        put("slot_assignment", require_choice("slot_assignment", self.slot_assignment,
                                              SLOT_ASSIGNMENTS))
        put("max_walls", require_int("max_walls", self.max_walls, 0))
        if self.approach_radius is not None:
            put("approach_radius", require_number("approach_radius", self.approach_radius,
                                                  0.0, 1e3, lo_open=True))
        put("objective_form", require_choice("objective_form", self.objective_form,
                                             OBJECTIVE_FORMS))
        put("change_weight", require_number("change_weight", self.change_weight, 0.0))
        if self.objective_form == "smooth" and self.change_weight == 0:
            raise ConfigurationError("change_weight must be > 0 with objective_form 'smooth' "
                                     "(with 0 it is the 'progress' form)")
        put("horizon_steps", require_int("horizon_steps", self.horizon_steps, 1, 10_000))
        put("integrator", require_choice("integrator", self.integrator, INTEGRATORS))
        put("prediction", require_choice("prediction", self.prediction, PREDICTIONS))
        put("max_obstacles", require_int("max_obstacles", self.max_obstacles, 0))
        put("progress_mode", require_choice("progress_mode", self.progress_mode,
                                            PROGRESS_MODES))
        for name in ("collision_margin", "slack_weight", "smoothness", "kink_smoothing",
                     "terminal_weight"):
            put(name, require_number(name, getattr(self, name), 0.0))
        put("sharpness", require_number("sharpness", self.sharpness, 0.0, lo_open=True))
        put("terminal_braking", require_bool("terminal_braking", self.terminal_braking))
        if self.blocks is not None:
            put("blocks", require_int("blocks", self.blocks, 1, self.horizon_steps))
        if self.terminal_speed is not None:
            put("terminal_speed", require_number("terminal_speed", self.terminal_speed, 0.0,
                                                 lo_open=True))

    @property
    def horizon(self) -> float:
        """T = horizon_steps · dt, s."""
        return self.horizon_steps * self.dt


_ROBOT_FIELDS = ("v_min", "v_max", "omega_max", "linear_accel", "angular_accel")


@dataclass(frozen=True, slots=True)
class NmpcSpec:
    """Everything that fixes the NLP's structure (the program is rebuilt only if this changes):
    the robot's box and rates, the objective, and the program's settings.

    Every attribute of :class:`NmpcSettings` reads through (``spec.dt``,
    ``spec.collision_margin``, ...); ``spec.n_steps`` is N = ``settings.horizon_steps``.

    Parameters
    ----------
    v_min, v_max, omega_max : float
        Velocity box V_c (eq. 1): v ∈ [v_min, v_max] m/s, |ω| ≤ omega_max rad/s.
    linear_accel, angular_accel : float
        a, b (m/s², rad/s²): rate limits |Δv| ≤ a·dt, |Δω| ≤ b·dt per period (V_d, eq. 2).
    robot_radius : float
        m (≥ 0).
    weights : ObjectiveWeights
        α, β, γ, heading term, reading of eq. 10, safe distance L, progress weight: the same
        object the window search takes.
    settings : NmpcSettings
        Horizon, obstacle model and the NMPC's own options.
    """

    v_min: float
    v_max: float
    omega_max: float
    linear_accel: float
    angular_accel: float
    robot_radius: float
    weights: ObjectiveWeights
    settings: NmpcSettings

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name in ("v_max", "omega_max", "linear_accel", "angular_accel"):
            put(name, require_number(name, getattr(self, name), 0.0, lo_open=True))
        put("v_min", require_number("v_min", self.v_min, hi=self.v_max))
        put("robot_radius", require_number("robot_radius", self.robot_radius, 0.0))
        if not isinstance(self.weights, ObjectiveWeights):
            raise ConfigurationError(f"weights must be an ObjectiveWeights, got {self.weights!r}")
        if not isinstance(self.settings, NmpcSettings):
            raise ConfigurationError(f"settings must be an NmpcSettings, got {self.settings!r}")

    @classmethod
    def from_parts(cls, limits, weights: ObjectiveWeights, settings: NmpcSettings,
                   robot_radius: float | None = None) -> "NmpcSpec":
        """A spec whose box and rates come from a limits object (``RobotLimits`` or any object
        with ``v_min, v_max, omega_max, linear_accel, angular_accel`` and optionally
        ``radius``), with the objective and the program's settings as given."""
        radius = getattr(limits, "radius", 0.0) if robot_radius is None else robot_radius
        return cls(**{name: getattr(limits, name) for name in _ROBOT_FIELDS},
                   robot_radius=radius, weights=weights, settings=settings)

    def replace_settings(self, **changes) -> "NmpcSpec":
        """A copy with some of the program's settings changed."""
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **changes))

    def __getattr__(self, name: str):
        # Only reached for names that are not the spec's own fields: the settings' fields.
        if name in NmpcSettings.__dataclass_fields__:
            return getattr(self.settings, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def n_steps(self) -> int:
        """N = ``settings.horizon_steps``."""
        return self.settings.horizon_steps

    @property
    def n_blocks(self) -> int:
        return self.n_steps if self.blocks is None else self.blocks

    @property
    def per_stage(self) -> bool:
        """Whether the obstacle slots are assigned per stage."""
        return self.slot_assignment == "per_stage"

    @property
    def has_slack(self) -> bool:
        return self.slack_weight > 0

    @property
    def rate(self) -> tuple[float, float]:
        """Largest change of (v, ω) in one period: (a·dt, b·dt)."""
        return (self.linear_accel * self.dt, self.angular_accel * self.dt)

    @property
    def clearance_cap(self) -> float:
        """Upper bound of m: 2·L, where the smooth clearance is 1 to within e^{-s}; L in the
        ``"window"`` form, whose eq. 6 is exact (min(l, L)/L, as the window search caps it)."""
        if self.objective_form == "window":
            return self.weights.safe_distance
        return 2.0 * self.weights.safe_distance

    @property
    def horizon(self) -> float:
        return self.n_steps * self.dt

    @property
    def influence_distance(self) -> float:
        """Surface distance beyond which an obstacle cannot touch the program, m.

        An obstacle farther than this from every predicted state meets m ≤ d_kj through m's
        bound 2·L (:attr:`clearance_cap`, where the clearance has saturated) and the terminal
        braking row through d_Nj ≥ collision_margin + v²/(2a) for every admissible v: its rows are
        implied by the others and removing it changes neither the feasible set nor the
        objective (see :func:`formulations.nmpc_inputs.obstacle_reach_gaps`).
        """
        cap = self.clearance_cap
        if not self.terminal_braking:
            return cap
        return max(cap, self.collision_margin + self.max_speed**2 / (2 * self.linear_accel))

    @property
    def max_speed(self) -> float:
        """max(|v_min|, v_max): the fastest the robot can move, m/s."""
        return max(abs(self.v_min), abs(self.v_max))


def block_starts(n_steps: int, n_blocks: int) -> np.ndarray:
    """First step of each of K blocks of (nearly) equal length: ⌊i·N/K⌋, i = 0 … K-1."""
    return (np.arange(n_blocks) * n_steps) // n_blocks


def terminal_cost_matrix(v_ref: float, dt: float, q=(1.0, 1.0, 1.0), r=(1.0, 1.0)) -> np.ndarray:
    """P of the terminal cost eᵀPe: the LQR cost-to-go of the unicycle's tracking error.

    Linearising the unicycle about a reference moving straight at ``v_ref`` (ω_ref = 0), the
    error e = [along-track, cross-track, heading] in the reference frame and the command
    deviation δu = [δv, δω] follow, exactly over one period (the system is nilpotent)::

        e⁺ = A e + B δu,   A = [[1, 0, 0], [0, 1, v_ref·dt], [0, 0, 1]],
                           B = [[dt, 0], [0, v_ref·dt²/2], [0, dt]]

    P solves the discrete algebraic Riccati equation (``control.dlqr``) for the weights
    Q = diag(q), R = diag(r), so eᵀPe is the cost of steering the error to zero beyond the
    horizon, the classic stabilising terminal cost of MPC.
    """
    import control

    a = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, v_ref * dt], [0.0, 0.0, 1.0]])
    b = np.array([[dt, 0.0], [0.0, v_ref * dt**2 / 2], [0.0, dt]])
    _, p, _ = control.dlqr(a, b, np.diag(q), np.diag(r))
    return np.asarray(p, dtype=float)
