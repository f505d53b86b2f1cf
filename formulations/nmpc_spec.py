"""The NMPC program's specification: everything that fixes the NLP's structure.

:class:`NmpcSpec` holds the horizon, the robot's box and rates, the objective's weights (the
window search's :class:`~formulations.costs.ObjectiveWeights`), the obstacle model and the
NMPC's own options; :func:`block_starts` lays out move blocking and
:func:`terminal_cost_matrix` gives the LQR terminal cost. No CasADi here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .costs import ObjectiveWeights
from .dynamics import METHODS

__all__ = ["PREDICTIONS", "PROGRESS_MODES", "NmpcSpec", "block_starts", "terminal_cost_matrix"]

PREDICTIONS: tuple[str, ...] = ("static", "constant_velocity")
PROGRESS_MODES: tuple[str, ...] = ("end", "mean")


@dataclass(frozen=True, slots=True)
class NmpcSpec:
    """Everything that fixes the NLP's structure (the program is rebuilt only if this changes).

    Parameters
    ----------
    n_steps : int
        N, control periods in the horizon (T = N·dt), ≥ 1.
    dt : float
        Control period, s (> 0).
    v_min, v_max, omega_max : float
        Velocity box V_c (eq. 1): v ∈ [v_min, v_max] m/s, |ω| ≤ omega_max rad/s.
    linear_accel, angular_accel : float
        a, b (m/s², rad/s²): rate limits |Δv| ≤ a·dt, |Δω| ≤ b·dt per period (V_d, eq. 2).
    robot_radius : float
        m (≥ 0).
    weights : ObjectiveWeights
        α, β, γ, heading term, reading of eq. 10, safe distance L, progress weight: the same
        object the window search takes (default: EDWA's eq. 9, the printed reading, progress
        1, as the ``nmpc`` planner's preset).
    n_obstacles : int
        Obstacle slots (≥ 0); unused slots are parked far away.
    prediction : {"static", "constant_velocity"}
        Obstacle positions over the horizon: the snapshot (the paper's) or c + t·v.
    margin : float
        Required surface distance at every predicted state, m (≥ 0), on top of both radii.
    blocks : int or None
        K blocks of constant command (move blocking, 1 ≤ K ≤ N); None means K = N. K = 1 is
        the window search's decision space: one constant command inside V_c ∩ V_d.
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
    progress_mode : {"end", "mean"}
        Where the goal-progress reward 1 − Dist (weight ``weights.progress``) is measured: at
        the plan's end, as the window search does, or averaged over the predicted states.
    terminal_braking : bool
        Require, at the last predicted state, a surface distance of at least
        ``margin + v²/(2a)`` to every obstacle (v the last command): the robot can still brake
        to a stop beyond the horizon. It is the NMPC's form of DWA's braking admissibility V_m
        (eq. 3), and what keeps the receding horizon from driving into a state whose every
        continuation collides (seen without it: a plan hugging an obstacle at full speed).
    terminal_weight : float
        Weight of the LQR terminal cost (:func:`terminal_cost_matrix`), 0 disables it.
    terminal_speed : float or None
        Reference speed of the terminal cost's linearisation, m/s (> 0; v_max/2 when None).
    method : {"exact", "euler"}
        Discretisation of :func:`formulations.dynamics.unicycle_step`.
    """

    n_steps: int = 30
    dt: float = 0.1
    v_min: float = 0.0
    v_max: float = 1.0
    omega_max: float = 2.0
    linear_accel: float = 3.0
    angular_accel: float = 4.0
    robot_radius: float = 0.0
    weights: ObjectiveWeights = field(
        default_factory=lambda: ObjectiveWeights(heading_term="dh", reading="paper",
                                                 progress=1.0))
    n_obstacles: int = 20
    prediction: Literal["static", "constant_velocity"] = "static"
    margin: float = 0.01
    blocks: int | None = None
    slack_weight: float = 1000.0
    smoothness: float = 1e-3
    sharpness: float = 20.0
    kink_smoothing: float = 0.05
    progress_mode: Literal["end", "mean"] = "mean"
    terminal_braking: bool = True
    terminal_weight: float = 0.0
    terminal_speed: float | None = None
    method: Literal["exact", "euler"] = "exact"

    def __post_init__(self) -> None:
        def number(name, lo, lo_open=False):
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
                and math.isfinite(value) and (value > lo if lo_open else value >= lo)
            if not ok:
                raise ValueError(f"{name} must be a finite number {'>' if lo_open else '>='} "
                                 f"{lo:g}, got {value!r}")

        if isinstance(self.n_steps, bool) or not isinstance(self.n_steps, int) or self.n_steps < 1:
            raise ValueError(f"n_steps must be an integer >= 1, got {self.n_steps!r}")
        if isinstance(self.n_obstacles, bool) or not isinstance(self.n_obstacles, int) \
                or self.n_obstacles < 0:
            raise ValueError(f"n_obstacles must be an integer >= 0, got {self.n_obstacles!r}")
        for name in ("dt", "v_max", "omega_max", "linear_accel", "angular_accel", "sharpness"):
            number(name, 0.0, lo_open=True)
        for name in ("robot_radius", "margin", "slack_weight", "smoothness", "terminal_weight",
                     "kink_smoothing"):
            number(name, 0.0)
        number("v_min", -math.inf)
        if self.v_min > self.v_max:
            raise ValueError(f"v_min must be <= v_max = {self.v_max}, got {self.v_min!r}")
        if not isinstance(self.weights, ObjectiveWeights):
            raise ValueError(f"weights must be an ObjectiveWeights, got {self.weights!r}")
        if self.prediction not in PREDICTIONS:
            raise ValueError(f"prediction must be one of {PREDICTIONS}, got {self.prediction!r}")
        if self.progress_mode not in PROGRESS_MODES:
            raise ValueError(f"progress_mode must be one of {PROGRESS_MODES}, got "
                             f"{self.progress_mode!r}")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if not isinstance(self.terminal_braking, bool):
            raise ValueError(f"terminal_braking must be True or False, got "
                             f"{self.terminal_braking!r}")
        if self.blocks is not None and (isinstance(self.blocks, bool)
                                        or not isinstance(self.blocks, int)
                                        or not 1 <= self.blocks <= self.n_steps):
            raise ValueError(f"blocks must be None or an integer in [1, {self.n_steps}], "
                             f"got {self.blocks!r}")
        if self.terminal_speed is not None:
            number("terminal_speed", 0.0, lo_open=True)

    @classmethod
    def from_limits(cls, limits, robot_radius: float | None = None, **options) -> "NmpcSpec":
        """A spec whose box and rates come from a limits object (``RobotLimits`` or any object
        with ``v_min, v_max, omega_max, linear_accel, angular_accel`` and optionally ``radius``)."""
        radius = getattr(limits, "radius", 0.0) if robot_radius is None else robot_radius
        return cls(v_min=limits.v_min, v_max=limits.v_max, omega_max=limits.omega_max,
                   linear_accel=limits.linear_accel, angular_accel=limits.angular_accel,
                   robot_radius=radius, **options)

    @property
    def n_blocks(self) -> int:
        return self.n_steps if self.blocks is None else self.blocks

    @property
    def has_slack(self) -> bool:
        return self.slack_weight > 0

    @property
    def rate(self) -> tuple[float, float]:
        """Largest change of (v, ω) in one period: (a·dt, b·dt)."""
        return (self.linear_accel * self.dt, self.angular_accel * self.dt)

    @property
    def clearance_cap(self) -> float:
        """Upper bound of m: 2·L, where the smooth clearance is 1 to within e^{-s}."""
        return 2.0 * self.weights.safe_distance

    @property
    def horizon(self) -> float:
        return self.n_steps * self.dt

    @property
    def influence_distance(self) -> float:
        """Surface distance beyond which an obstacle cannot touch the program, m.

        An obstacle farther than this from every predicted state meets m ≤ d_kj through m's
        bound 2·L (:attr:`clearance_cap`, where the clearance has saturated) and the terminal
        braking row through d_Nj ≥ margin + v²/(2a) for every admissible v: its rows are
        implied by the others and removing it changes neither the feasible set nor the
        objective (see :func:`formulations.nmpc_inputs.obstacle_reach_gaps`).
        """
        cap = self.clearance_cap
        if not self.terminal_braking:
            return cap
        return max(cap, self.margin + self.max_speed**2 / (2 * self.linear_accel))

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
