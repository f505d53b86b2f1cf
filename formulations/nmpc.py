"""The NMPC program: EDWA's objective over continuous, piecewise-constant command sequences.

Where the window search scores a grid of constant commands held for the horizon, the NMPC
optimises N = T/dt commands, one per control period, over the same unicycle dynamics, the same
velocity box V_c, the same accelerations (as rate limits), the same obstacle prediction and the
same cost terms (:mod:`formulations.costs`). The program is built once as a CasADi ``nlpsol``
with parameters, and solved at every control step; this module writes it down like its
mathematics, under the banners *variables*, *dynamics*, *objective*, *constraints*, *initial
guess* and *solve* (the solvers themselves are in :mod:`formulations.nmpc_solvers`, the
specification in :mod:`formulations.nmpc_spec`, the numpy inputs in
:mod:`formulations.nmpc_inputs`; all are re-exported here).

Layout (``n`` obstacle slots, N steps)::

    state  x_k = [p_x, p_y, θ, v_prev, ω_prev, m (, σ)]    k = 0 … N
    input  u_k = [v, ω]                                      k = 0 … N-1
    w      = [x_0, u_0, x_1, u_1, …, x_{N-1}, u_{N-1}, x_N]  (the order Fatrop requires)
    p      = [x, y, θ, v, ω | goal (2) | start (2) | centres (n·2) | velocities (n·2) | radii (n)
              | approach (2) | normalisers (4, the "window" form only) | walls (S·w·3)]
             per stage (``slot_assignment="per_stage"``, S = N + 1 stages):
             centres (S·n·2, each stage's obstacles at t_k) | velocities (0) | radii (S·n)
             (written down once, as :class:`~formulations.nmpc_inputs.ParameterLayout`)

Obstacle slots hold, for the whole horizon, the n obstacles nearest the current position
(``"nearest"``), or for each stage k the n nearest the warm-start path's pose at t_k
(``"per_stage"``, :func:`~formulations.nmpc_inputs.stage_obstacle_slots`); ``max_walls`` = w
wall slots per stage hold half-plane rows n·p − b ≥ m chosen along the same path
(:func:`~formulations.nmpc_inputs.stage_wall_rows`), which enter like the obstacles' distances
(clearance, margin, slack, terminal braking).

The previous command rides in the state so that every constraint couples one stage only (the
rate limit |u_k − u_{k−1}| ≤ (a·dt, b·dt) is ``u_k − x_k[3:5]``), which is what the
structure-exploiting solvers need. ``m`` is an epigraph variable for eq. 6's l (the smallest
surface distance over the predicted states), carried constant along the horizon: the
constraints m ≤ d_kj make m the trajectory's clearance at the optimum, the objective rewards it
through :func:`formulations.costs.smooth_clearance` (eq. 6 itself, m ≤ L, in the ``"window"``
form), and its lower bound (the margin, or the margin minus an exactly-penalised slack σ ≥ 0)
is the collision constraint itself.

The objective has three forms (:data:`~formulations.nmpc_spec.OBJECTIVE_FORMS`), with
R = (1/N)·Σ_k (Δv_k/(a·dt))² + (Δω_k/(b·dt))² the mean squared command change (Δ_0 from the
current command)::

    progress:  J = −[α·Dh(x_N) + β·dist_s(m) + γ·vel(v̄) + w_p·(1 − mean_k Dist(x_k))] + w_s·R
    window:    J = −[α·aim(x_N)/S_a + β·dist(m)/S_c + γ·vel(v̄)/S_v (+ w_p·max(0, prog)/S_p)]
                   + w_s·R,   m ≤ L, S the step's window sums (the ``normalisers`` of p)
    smooth:    the progress form with w_s replaced by w_Δ = ``change_weight``

(+ w_σ·σ + w_T·eᵀPe in all three). With one constant command (``blocks=1``) the window form's
G is the window search's own score of that command, term by term, except that the program
measures l at the nodes x_0 … x_N where the search takes the minimum over the continuous
arc: l_nodes ≥ l_arc (by at most the sagitta between two nodes, < v·dt/2), so
G_program ≥ G_search by β·(dist(l_nodes) − dist(l_arc))/S_c and no more
(tests/formulations/test_nmpc_objective.py).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from . import backend as B
from .costs import (NORMALISED_TERMS, heading_error, normalised_objective, objective,
                    objective_terms, running_progress, smooth_clearance, trajectory_terms)
from .dynamics import rollout_sequence, unicycle_step
from .geometry import surface_distance
from .nmpc_inputs import (PARAMETER_FIELDS, SLOT_ASSIGNMENTS, ParameterLayout,
                          approach_parameters, obstacle_reach_gaps, obstacle_slots,
                          predict_obstacles, predicted_path, stage_obstacle_slots,
                          stage_wall_rows, wall_reach_gaps)
from .nmpc_solvers import BufferedCall, NmpcSolution, NmpcSolver
from .nmpc_spec import (OBJECTIVE_FORMS, NmpcSettings, NmpcSpec, block_starts,
                        terminal_cost_matrix)
from .window import braking_command, dynamic_window, window_samples

__all__ = [
    "NmpcSettings",
    "NmpcSpec",
    "OBJECTIVE_FORMS",
    "NmpcProgram",
    "build_program",
    "make_solver",
    "NmpcSolver",
    "NmpcSolution",
    "PARAMETER_FIELDS",
    "ParameterLayout",
    "terminal_cost_matrix",
    "block_starts",
    "rollout_sequence",
    "predict_obstacles",
    "obstacle_slots",
    "obstacle_reach_gaps",
    "SLOT_ASSIGNMENTS",
    "stage_obstacle_slots",
    "stage_wall_rows",
    "wall_reach_gaps",
    "predicted_path",
]


# ============================================================================ the program
class NmpcProgram:
    """The NLP, built once from an :class:`NmpcSpec` (see :func:`build_program`).

    Examples
    --------
    >>> from formulations.costs import ObjectiveWeights
    >>> weights = ObjectiveWeights(alpha=0.4, beta=0.3, gamma=0.4, heading_term="dh",
    ...                            reading="paper", safe_distance=1.0, progress=1.0,
    ...                            velocity_rule="affine")
    >>> settings = NmpcSettings(dt=0.1, horizon_steps=10, integrator="exact",
    ...                         prediction="static", collision_margin=0.01, max_obstacles=1,
    ...                         progress_mode="mean", slack_weight=1000.0, smoothness=1e-3,
    ...                         sharpness=20.0, kink_smoothing=0.05, terminal_braking=True,
    ...                         terminal_weight=0.0, objective_form="progress",
    ...                         change_weight=0.0, slot_assignment="nearest", max_walls=0)
    >>> program = build_program(NmpcSpec(v_min=0.0, v_max=1.0, omega_max=2.0, linear_accel=3.0,
    ...                                  angular_accel=4.0, robot_radius=0.0, weights=weights,
    ...                                  settings=settings))
    >>> p = program.parameters([0, 0, 0, 0, 0], goal=[5, 0], start=[0, 0],
    ...                        centers=[[2.5, 0.6]], velocities=[[0, 0]], radii=[0.3])
    >>> solution = make_solver(program).solve(p, program.braking_guess(p), cold=True)
    >>> solution.converged, bool(program.node_clearance(solution.poses, p) >= 0.01 - 1e-6)
    (True, True)

    Attributes
    ----------
    spec : NmpcSpec
    layout : ParameterLayout
        Where the state, goal, start and obstacle slots sit in the parameter vector p.
    nx, nu, n_w, n_g, n_p : int
        Sizes of a state, an input, the decision vector, the constraints and the parameters.
    nlp : dict
        ``{"x", "p", "f", "g"}`` as CasADi SX expressions, for ``nlpsol``.
    lbx, ubx, lbg, ubg : numpy.ndarray
        Bounds (constant: everything that changes per step is a parameter).
    equality : tuple of bool
        Which rows of g are equalities (Fatrop's ``equality`` option).
    x_index, u_index : numpy.ndarray of int, shapes (N+1, nx), (N, nu)
        Where each state and input sits in w.
    w_shift, g_shift : numpy.ndarray of int
        ``w[w_shift]`` (resp. ``lam_g[g_shift]``) is the vector moved one stage earlier, the
        last stage repeated: the warm start of the next step.
    """

    def __init__(self, spec: NmpcSpec):
        self.spec = spec
        s, n, N = spec, spec.max_obstacles, spec.n_steps
        self.state_names = ("x", "y", "theta", "v_prev", "omega_prev", "clearance") \
            + (("slack",) if s.has_slack else ()) \
            + (("heading_error",) if s.objective_form == "window" else ())
        nx, nu = len(self.state_names), 2
        self.nx, self.nu = nx, nu
        self.layout = ParameterLayout(
            n, len(NORMALISED_TERMS) if s.objective_form == "window" else 0,
            n_stages=N + 1, n_walls=s.max_walls, per_stage=s.per_stage)
        # rows per stage against obstacles and walls (m ≤ gap, terminal braking)
        self.n_gaps = n + s.max_walls
        # The window search's l is the minimum over the arc from t = 0: the window form
        # measures m from x_0 too (a constant row; the search has it in every sample).
        self._clears_start = s.objective_form == "window"
        # ... and carries eq. 7's |θ| at x_N as an epigraph variable e (rows e ≥ ±θ): G
        # decreases in |θ|, so e = |θ| at the optimum, exactly, without |θ|'s kink.
        self._e = self.state_names.index("heading_error") \
            if s.objective_form == "window" else None
        self.n_p = self.layout.size
        self._terminal_p = None if s.terminal_weight == 0 else terminal_cost_matrix(
            s.terminal_speed or s.v_max / 2, s.dt, r=(1 / s.v_max**2, 1 / s.omega_max**2))

        # ------------------------------------------------------------------ variables
        X = [ca.SX.sym(f"x_{k}", nx) for k in range(N + 1)]
        U = [ca.SX.sym(f"u_{k}", nu) for k in range(N)]
        P = ca.SX.sym("p", self.n_p)
        fields = self._split_parameters(P)
        x0, goal, start, approach, sums = (fields[k] for k in ("state", "goal", "start",
                                                                "approach", "normalisers"))

        # ------------------------------------------------------------------ dynamics
        def transition(x, u):
            """x_{k+1} = F(x_k, u_k): the shared unicycle step; u_k becomes 'previous'."""
            return ca.vertcat(unicycle_step(x[:3], u, s.dt, s.integrator), u, x[5:])

        # ------------------------------------------------------------------ objective
        # J = −G + w·(1/N)·Σ_k ‖(u_k − u_{k−1}) / (a·dt, b·dt)‖² + w_σ·σ (+ w_T·eᵀPe), G in
        # the spec's objective form (see the module's docstring), every term from
        # formulations.costs.
        slack = X[N][6] if s.has_slack else 0.0
        predicted = [X[k][:3] for k in range(1, N + 1)]
        previous = [X[k][3:5] for k in range(N)]   # u_{k-1}, carried in the state
        f, self._cost_parts = self._cost(predicted, U, previous, X[N][5], slack, goal, start,
                                         x0[:2], sums,
                                         None if self._e is None else X[N][self._e], approach)

        # ------------------------------------------------------------------ constraints
        # Stage by stage, the dynamics gap first, written x_{k+1} - F(x_k, u_k) (the order and
        # sign Fatrop's structure detection expects).
        starts = set(block_starts(N, s.n_blocks).tolist())
        rate = np.array(s.rate)
        w, g, lbg, ubg, eq, g_keys, w_keys = [], [], [], [], [], [], []

        def add(rows, lo, hi, kind, k):
            m = rows.shape[0]
            g.append(rows)
            lbg.extend(np.broadcast_to(lo, (m,)).tolist())
            ubg.extend(np.broadcast_to(hi, (m,)).tolist())
            eq.extend(np.broadcast_to(np.asarray(lo) == np.asarray(hi), (m,)).tolist())
            g_keys.extend((k, kind, i) for i in range(m))

        for k in range(N + 1):
            w.append(X[k])
            w_keys.extend((k, "x", i) for i in range(nx))
            if k < N:
                w.append(U[k])
                w_keys.extend((k, "u", i) for i in range(nu))
                add(X[k + 1] - transition(X[k], U[k]), 0.0, 0.0, "gap", k)
            if k == 0:
                # the current state [x, y, θ, v, ω] (v, ω are the 'previous' command of u_0)
                add(X[0][:5] - x0, 0.0, 0.0, "initial", k)
                if s.has_slack:
                    # m ≥ margin − σ, σ ≥ 0 penalised: the soft collision constraint
                    add(X[0][5:6] + X[0][6:7], s.collision_margin, ca.inf, "slack", k)
            if k < N:
                # V_d as rate limits, or a constant command inside a block (move blocking)
                if k in starts:
                    add(U[k] - X[k][3:5], -rate, rate, "rate", k)
                else:
                    add(U[k] - X[k][3:5], 0.0, 0.0, "rate", k)
                if s.approach_radius is not None:
                    # the goal approach's speed cap v_k ≤ cap (not binding far from the goal)
                    # (never below what braking from the current v reaches by stage k)
                    cap = ca.fmax(approach[1], x0[3] - rate[0] * (k + 1))
                    add(U[k][0:1] - cap, -ca.inf, 0.0, "approach", k)
            if n > 0 and (k >= 1 or self._clears_start):
                # m ≤ d_kj: every predicted state against every predicted obstacle (and the
                # current one in the window form, whose search starts its arcs there)
                d = self._obstacle_gaps(X[k][:2], k, fields)
                add(d - X[k][5], 0.0, ca.inf, "obstacle", k)
            if s.max_walls > 0 and (k >= 1 or self._clears_start):
                # m ≤ n·p_k − b: the stage's wall rows, linear in the position
                h = self._wall_gaps(X[k][:2], k, fields)
                add(h - X[k][5], 0.0, ca.inf, "wall", k)
            if k == N and self._e is not None:
                # e ≥ |θ_N|, θ_N the heading error of eq. 7 at the plan's end
                theta = B.wrap_angle(B.atan2(goal[1] - X[N][1], goal[0] - X[N][0]) - X[N][2])
                add(ca.vertcat(X[N][self._e] - theta, X[N][self._e] + theta), 0.0, ca.inf,
                    "heading", k)
            if k == N and n > 0 and s.terminal_braking:
                # d_Nj − v²/(2a) ≥ margin (− σ): able to stop after the horizon (cf. V_m, eq. 3)
                add(d - self._braking_distance(X[N][3]) + slack, s.collision_margin, ca.inf, "braking", k)
            if k == N and s.max_walls > 0 and s.terminal_braking:
                add(h - self._braking_distance(X[N][3]) + slack, s.collision_margin, ca.inf,
                    "wall_braking", k)

        self.nlp = {"x": ca.vertcat(*w), "p": P, "f": f, "g": ca.vertcat(*g)}
        self.n_w, self.n_g = self.nlp["x"].shape[0], self.nlp["g"].shape[0]
        self.lbg, self.ubg = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
        self.equality = tuple(bool(e) for e in eq)

        # ------------------------------------------------------------------ bounds
        lo_x = np.full(nx, -np.inf)
        hi_x = np.full(nx, np.inf)
        lo_x[5], hi_x[5] = (-np.inf if s.has_slack else s.collision_margin), s.clearance_cap
        if s.has_slack:
            lo_x[6] = 0.0
        if self._e is not None:
            lo_x[self._e], hi_x[self._e] = 0.0, math.pi
        lo_u = np.array([s.v_min, -s.omega_max])
        hi_u = np.array([s.v_max, s.omega_max])
        self.lbx = np.concatenate([lo_x] + [np.concatenate((lo_u, lo_x))] * N)
        self.ubx = np.concatenate([hi_x] + [np.concatenate((hi_u, hi_x))] * N)

        # ------------------------------------------------------------------ bookkeeping
        index = {key: i for i, key in enumerate(w_keys)}
        self.x_index = np.array([[index[(k, "x", i)] for i in range(nx)] for k in range(N + 1)])
        self.u_index = np.array([[index[(k, "u", i)] for i in range(nu)] for k in range(N)])
        self.w_shift = np.array([index.get((k + 1, kind, i), j)
                                 for j, (k, kind, i) in enumerate(w_keys)])
        g_index = {key: i for i, key in enumerate(g_keys)}
        self.g_shift = np.array([g_index.get((k + 1, kind, i), j)
                                 for j, (k, kind, i) in enumerate(g_keys)])
        self.g_keys = tuple(g_keys)
        self.constraints = ca.Function("constraints", [self.nlp["x"], P], [self.nlp["g"]])
        lam_g = ca.SX.sym("lam_g", self.n_g)
        self._lagrangian_gradient = ca.Function(
            "lagrangian_gradient", [self.nlp["x"], P, lam_g],
            [ca.gradient(f + ca.dot(lam_g, self.nlp["g"]), self.nlp["x"])])
        self.cost = ca.Function("cost", [self.nlp["x"], P], [f])
        self._parts = ca.Function("parts", [self.nlp["x"], P], [ca.vertcat(
            *[ca.SX(v) for v in self._cost_parts.values()])])
        self._sequence_cost = self._build_sequence_cost()
        self._mapped: dict[int | str, BufferedCall] = {}   # buffered calls, built on use
        self.helpers_compiled, self.helper_compile_time = False, 0.0

    # ---------------------------------------------------------------- building blocks
    def _split_parameters(self, p):
        """The fields of the symbolic p by :data:`PARAMETER_FIELDS` name, through the layout
        (stored in C order; CasADi reshapes column by column, hence the .T). A per-stage
        field of shape (S, a, b) (or (S, a)) becomes the list of its S stages' (a, b)
        matrices (or (a, 1) columns)."""
        out = {}
        for name, shape in self.layout.shapes.items():
            part = p[self.layout.slices[name]]
            per_stage = len(shape) == 3 or (len(shape) == 2 and self.layout.per_stage
                                            and name == "radii")
            if per_stage:
                size = math.prod(shape[1:])
                rows = shape[1]
                cols = shape[2] if len(shape) == 3 else 1
                part = [ca.reshape(part[k * size:(k + 1) * size], cols, rows).T if rows
                        else ca.SX(0, cols) for k in range(shape[0])]
            elif len(shape) == 2:
                part = ca.reshape(part, shape[1], shape[0]).T if shape[0] else ca.SX(0, shape[1])
            out[name] = part
        return out

    def _obstacle_gaps(self, position, k, fields):
        """d_kj = ‖p − c_j(t_k)‖ − r_j − r_robot against stage k's slots: the stage's own
        (already predicted) obstacles per stage, else the common slots with the spec's
        prediction."""
        s = self.spec
        if s.per_stage:
            c, radii = fields["centers"][k], fields["radii"][k]
        else:
            c, radii = fields["centers"], fields["radii"]
            if s.prediction != "static":
                c = c + (k * s.dt) * fields["velocities"]
        dx, dy = position[0] - c[:, 0], position[1] - c[:, 1]
        return B.sqrt(dx**2 + dy**2) - radii - s.robot_radius

    def _wall_gaps(self, position, k, fields):
        """n·p − b for stage k's wall rows (:func:`~formulations.nmpc_inputs.stage_wall_rows`):
        a lower bound of the disc's surface distance to each wall, linear in p."""
        rows = fields["walls"][k]
        return rows[:, 0] * position[0] + rows[:, 1] * position[1] - rows[:, 2]

    def _braking_distance(self, v):
        """v²/(2a): the distance to stop from speed v at the linear acceleration limit, m."""
        return v**2 / (2 * self.spec.linear_accel)

    def _cost(self, poses, commands, previous, clearance, slack, goal, start, origin, sums,
              heading_error=None, approach=None):
        """J = −G + change penalty + slack + terminal, G from the shared cost terms (eq. 5/9)
        in the spec's ``objective_form``.

        ``poses`` are the predicted poses x_1 … x_N, ``sums`` the window sums S (the
        ``normalisers`` of p; empty unless the form is ``"window"``), ``heading_error`` the
        window form's epigraph variable e of |θ| at x_N. Returns J and the named parts
        (expressions) that make it up. With ``approach_radius`` set, ``approach[0]`` = a blends
        G with the goal critic of the approach, G_a = β·clearance + progress·progress (no
        heading-like, no velocity reward): G ← (1 − a)·G + a·G_a.
        """
        s = self.spec
        N = len(commands)
        end_pose = poses[-1]
        v_mean = sum(u[0] for u in commands) / N
        # the window form has the paper's definitions (no kink smoothing; e replaces |θ|)
        eps = 0.0 if s.objective_form == "window" else s.kink_smoothing
        terms = objective_terms(end_pose, v_mean, clearance, goal, start, s.v_max, s.weights,
                                smoothing=eps, v_min=s.v_min, heading_error=heading_error)
        if s.progress_mode == "mean" and s.weights.progress > 0:
            terms["progress"] = running_progress(poses, goal, start, eps)
        if s.objective_form == "window":
            # EDWA's G after eq. 12-14 with the step's window sums as constants: eq. 6 exact
            # (m ≤ L, the search's cap), progress floored as the search scores it.
            terms["progress"] = B.fmax(terms["progress"], 0.0)
            gain = normalised_objective(terms, sums, s.weights)
        else:
            # eq. 6 in the smooth form that tends to it (a gradient everywhere)
            terms["clearance"] = smooth_clearance(clearance, s.weights.safe_distance,
                                                  s.sharpness)
            gain = objective(terms, s.weights, "none")
        if s.approach_radius is not None and approach is not None:
            goal_critic = s.weights.beta * terms["clearance"] \
                + s.weights.progress * terms["progress"]
            gain = (1 - approach[0]) * gain + approach[0] * goal_critic
        dv, dw = s.rate
        smooth = sum(((u[0] - q[0]) / dv) ** 2 + ((u[1] - q[1]) / dw) ** 2
                     for u, q in zip(commands, previous)) / N
        parts = {"G": gain, "smoothness": smooth, "slack": slack, "terminal": 0.0}
        change_weight = s.change_weight if s.objective_form == "smooth" else s.smoothness
        total = -gain + change_weight * smooth + s.slack_weight * slack
        if self._terminal_p is not None:
            parts["terminal"] = self._terminal(end_pose, goal, origin)
            total = total + s.terminal_weight * parts["terminal"]
        return total, parts

    def _terminal(self, end_pose, goal, origin):
        """eᵀPe with e the end pose's error from the goal in the frame of the line from the
        current position to the goal (along-track, cross-track, heading)."""
        phi = B.atan2(goal[1] - origin[1], goal[0] - origin[0])
        ex, ey = end_pose[0] - goal[0], end_pose[1] - goal[1]
        c, s_ = B.cos(phi), B.sin(phi)
        e = ca.vertcat(c * ex + s_ * ey, -s_ * ex + c * ey, B.wrap_angle(end_pose[2] - phi))
        return ca.bilin(ca.DM(self._terminal_p), e, e)

    def _build_sequence_cost(self):
        """J(U; p) of a command sequence with m and σ at their optimal values given U.

        Given the commands, the best m is min(2L, min_kj d_kj) (the objective increases with
        m) and the best σ is max(0, margin − m, margin − (min_j d_Nj − v²/(2a))) (the last term
        with ``terminal_braking``); so this is exactly the NLP's objective
        restricted to one command sequence: what the window search's samples score in the
        NMPC's own terms. Returns (J, feasible, l_min): feasible = 1 when the sequence meets
        the hard obstacle constraints (always, with the slack; rate limits are not checked
        here) and l_min is the smallest node distance.
        """
        s = self.spec
        N = s.n_steps
        U = ca.SX.sym("U", self.nu, N)
        P = ca.SX.sym("p", self.n_p)
        fields = self._split_parameters(P)
        x0, goal, start, approach, sums = (fields[k] for k in ("state", "goal", "start",
                                                                "approach", "normalisers"))
        pose, poses = x0[:3], []
        for k in range(N):
            pose = unicycle_step(pose, U[:, k], s.dt, s.integrator)
            poses.append(pose)
        if self.n_gaps:
            def stage_gaps(position, k):
                parts = []
                if s.max_obstacles:
                    parts.append(self._obstacle_gaps(position, k, fields))
                if s.max_walls:
                    parts.append(self._wall_gaps(position, k, fields))
                return ca.vertcat(*parts)

            gaps = [stage_gaps(poses[k][:2], k + 1) for k in range(N)]
            start_gap = [stage_gaps(x0[:2], 0)] if self._clears_start else []
            l_min = ca.mmin(ca.vertcat(*start_gap, *gaps))
            brake = ca.mmin(gaps[-1]) - self._braking_distance(U[0, N - 1]) \
                if s.terminal_braking else ca.DM(np.inf)
        else:
            l_min = brake = ca.DM(np.inf)
        m = ca.fmin(s.clearance_cap, l_min)
        slack = ca.fmax(0.0, s.collision_margin - ca.fmin(m, brake)) if s.has_slack else 0.0
        previous = [x0[3:5]] + [U[:, k] for k in range(N - 1)]
        # e at its best given U: |θ| itself
        e = heading_error(poses[-1], goal) if self._e is not None else None
        cost, _ = self._cost(poses, [U[:, k] for k in range(N)], previous, m, slack, goal,
                             start, x0[:2], sums, e, approach)
        feasible = ca.if_else(ca.fmin(l_min, brake) >= s.collision_margin - 1e-9, 1.0, 0.0) \
            if not s.has_slack else 1.0
        return ca.Function("sequence_cost", [U, P], [cost, feasible, l_min])

    # ---------------------------------------------------------------- numeric interface
    def parameters(self, state, goal, start, centers=(), velocities=(), radii=(),
                   approach=None, normalisers=(), walls=()) -> np.ndarray:
        """Pack the per-step data into p (:meth:`ParameterLayout.pack`); obstacles must fill
        exactly ``max_obstacles`` slots (see :func:`obstacle_slots`, per stage
        :func:`stage_obstacle_slots`), ``walls`` the wall slots' rows
        (:func:`stage_wall_rows`). ``approach`` (a, cap)
        defaults to :func:`~formulations.nmpc_inputs.approach_parameters` of the state (off
        without ``approach_radius``); ``normalisers``, the step's window sums
        (:func:`formulations.costs.window_sums`), are required by the ``"window"`` form and
        must be empty otherwise. :meth:`scene_parameters` fills the slots from a scene."""
        s = self.spec
        if approach is None:
            approach = approach_parameters(state[:2], goal, s.v_max, s.approach_radius)
        return self.layout.pack(state, goal, start, centers, velocities, radii, approach,
                                normalisers, walls)

    def scene_parameters(self, state, goal, start, centers, velocities, radii, walls=(),
                         path_commands=None, normalisers=()) -> tuple[np.ndarray, dict]:
        """p of one step from everything observed: the obstacles culled exactly
        (:func:`obstacle_reach_gaps` below the influence distance) and put into the slots
        as ``slot_assignment`` says, the walls (m, 2, 2) culled alike and turned into the
        stages' half-plane rows.

        Per stage, slots are chosen along the predicted path
        (:func:`~formulations.nmpc_inputs.predicted_path`): the rollout of ``path_commands``
        (N, 2), the warm start, from the current state, or the straight accelerating
        rollout of the current command when None (a cold start). Returns (p, culling
        counts: ``dropped_obstacles``, ``relevant_obstacles``, ``culling_exact``, and with
        wall slots ``dropped_walls``, ``relevant_walls``)."""
        s = self.spec
        state = np.asarray(state, dtype=float)
        reach = obstacle_reach_gaps(state[:3], centers, velocities, radii, s)
        cutoff = s.influence_distance
        relevant = reach < cutoff
        path = None
        if s.per_stage or s.max_walls:
            path = predicted_path(state, s.n_steps, s.dt, s.integrator, s.v_min, s.v_max,
                                  s.linear_accel, path_commands)
        if s.per_stage:
            slot_centers, slot_radii, _, dropped = stage_obstacle_slots(
                path, centers, velocities, radii, s.max_obstacles, s.dt, s.robot_radius,
                s.prediction, candidates=relevant)
            slot_velocities = ()
        else:
            slot_centers, slot_velocities, slot_radii, dropped = obstacle_slots(
                state[:3], centers, velocities, radii, s.max_obstacles, s.robot_radius,
                key=reach, cutoff=cutoff)
        culling = {"dropped_obstacles": dropped, "relevant_obstacles": int(relevant.sum()),
                   "culling_exact": dropped == 0}
        rows = ()
        if s.max_walls:
            walls = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
            near = wall_reach_gaps(state[:3], walls, s) < cutoff
            rows, _, dropped_walls = stage_wall_rows(path, walls, s.max_walls, s.robot_radius,
                                                     candidates=near)
            culling.update(dropped_walls=dropped_walls, relevant_walls=int(near.sum()))
        p = self.parameters(state, goal, start, slot_centers, slot_velocities, slot_radii,
                            normalisers=normalisers, walls=rows)
        return p, culling

    def unpack(self, w) -> dict:
        """Poses (N+1, 3), commands (N, 2), clearance m and slack σ from a decision vector."""
        w = np.asarray(w, dtype=float).reshape(-1)
        xs = w[self.x_index]
        return {"poses": xs[:, :3], "commands": w[self.u_index], "clearance": float(xs[-1, 5]),
                "slack": float(xs[-1, 6]) if self.spec.has_slack else 0.0}

    def sequence_cost(self, commands, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """J, feasibility and l_min (smallest node distance) of S command sequences.

        ``commands`` has shape (S, N, 2) or (N, 2); returns three arrays of shape (S,).
        """
        commands = np.asarray(commands, dtype=float)
        single = commands.ndim == 2
        commands = commands.reshape(-1, self.spec.n_steps, 2)
        s_count = commands.shape[0]
        call = self._mapped.get(s_count)
        if call is None:  # one mapped function per batch size, built on first use
            # p is the same for every sequence: passed once ("reduced"), not tiled S times
            call = self._mapped[s_count] = BufferedCall(self._sequence_cost.map(
                f"sequence_cost_{s_count}", "serial", s_count, [1], []))
        # map takes [U_1, U_2, ...] side by side, column blocks of width N: its nonzeros in
        # column-major order are the (S, N, 2) array's in C order
        call.inputs["i0"][:] = commands.reshape(-1)
        call.inputs["i1"][:] = np.asarray(p, dtype=float).reshape(-1)
        call()
        out = tuple(call.outputs[k].copy() for k in ("o0", "o1", "o2"))
        return tuple(a[:1] if single else a for a in out)

    def objective_value(self, w, p) -> float:
        """J at (w, p): the ``cost`` Function through a buffered call (no DM conversion of
        p's hundreds of entries: 0.09 against 0.75 ms under load, the grid check's cost)."""
        call = self._mapped.get("cost")
        if call is None:
            call = self._mapped["cost"] = BufferedCall(self.cost)
        call.inputs["i0"][:] = np.asarray(w, dtype=float).reshape(-1)
        call.inputs["i1"][:] = np.asarray(p, dtype=float).reshape(-1)
        call()
        return float(call.outputs["o0"][0])

    def compile_helpers(self, cache_dir=None) -> bool:
        """Run :meth:`sequence_cost` (the cold-start grid and the grid check score ~50
        sequences a step with it) as compiled C code, cached on disk like the solvers'
        (:func:`~formulations.nmpc_solvers.compiled_function`); done once per program, True
        if it is compiled. The compiled code does the virtual machine's operations in the same
        order (bit-identical costs on paper_scene_1), so the planners that share this program
        see the same numbers whether it is compiled or not."""
        if not self.helpers_compiled:
            from .nmpc_solvers import compiled_function

            function, seconds = compiled_function(self._sequence_cost, cache_dir)
            if function is not None:
                self._sequence_cost, self._mapped = function, {}
                self.helpers_compiled, self.helper_compile_time = True, seconds
        return self.helpers_compiled

    def predicted_obstacles(self, p) -> tuple[np.ndarray, np.ndarray]:
        """Predicted centres (N+1, n, 2) and radii encoded in a parameter vector: (n,) with
        one set of slots, (N+1, n) per stage (the stage's own obstacles)."""
        q = self.layout.unpack(p)
        if self.spec.per_stage:
            return q["centers"], q["radii"]
        return (predict_obstacles(q["centers"], q["velocities"], self.spec.n_steps, self.spec.dt,
                                  self.spec.prediction), q["radii"])

    def stage_gaps(self, poses, p, q=None) -> np.ndarray:
        """Gap of each pose k = 0 … (poses (K, 3) or (K, 2), K ≤ N + 1) to stage k's obstacle
        slots and wall rows, m, shape (K, n + w): what the program's rows m ≤ gap and
        terminal braking see. ``q``, the unpacked p if already at hand."""
        s = self.spec
        poses = np.asarray(poses, dtype=float)
        q = self.layout.unpack(p) if q is None else q
        n_poses = poses.shape[0]
        parts = []
        if s.max_obstacles:
            if s.per_stage:
                centers, radii = q["centers"][:n_poses], q["radii"][:n_poses]
            else:
                centers = predict_obstacles(q["centers"], q["velocities"], n_poses - 1, s.dt,
                                            s.prediction)
                radii = q["radii"]
            parts.append(surface_distance(poses[:, :2], centers, radii, s.robot_radius))
        if s.max_walls:
            rows = q["walls"][:n_poses]
            parts.append(rows[..., 0] * poses[:, None, 0] + rows[..., 1] * poses[:, None, 1]
                         - rows[..., 2])
        if not parts:
            return np.full((n_poses, 0), math.inf)
        return np.concatenate(parts, axis=1)

    def node_clearance(self, poses, p) -> float:
        """Smallest surface distance of the predicted states k = 1 … N to the obstacles, m."""
        return float(self.stage_clearance(poses, p)[1:].min(initial=math.inf))

    def stage_clearance(self, poses, p) -> np.ndarray:
        """Surface distance of each pose k = 0 … N (poses (N+1, 3)) to the nearest obstacle
        (or wall) the program sees at stage k, m (inf without slots)."""
        return self.stage_gaps(poses, p).min(axis=1, initial=math.inf)

    def braking_gap(self, poses, commands, p) -> float:
        """min_j d_Nj − v²/(2a) at the last predicted state (v the last command), m: what the
        terminal braking constraint requires to be at least the margin (inf without it)."""
        if self.n_gaps == 0 or not self.spec.terminal_braking:
            return math.inf
        poses = np.asarray(poses, dtype=float)
        gap = self.stage_gaps(poses, p)[-1].min()
        v = float(np.asarray(commands, dtype=float)[-1, 0])
        return float(gap) - v**2 / (2 * self.spec.linear_accel)

    def violation(self, w, p, g=None) -> float:
        """Largest violation of any bound or constraint at w (0 when feasible); ``g``, the
        constraint values at w if already known (a solver returns them), saves evaluating
        them again."""
        w = np.asarray(w, dtype=float).reshape(-1)
        g = np.asarray(self.constraints(w, p) if g is None else g, dtype=float).reshape(-1)
        worst = max(np.max(self.lbg - g, initial=0.0), np.max(g - self.ubg, initial=0.0),
                    np.max(self.lbx - w, initial=0.0), np.max(w - self.ubx, initial=0.0))
        return float(worst)

    def stage_structure(self) -> dict[str, list[int] | int]:
        """The stage sizes of the program as CasADi's structured QP solvers take them
        (``hpipm``'s ``N``, ``nx``, ``nu``, ``ng``): per stage k = 0 … N the state and input
        sizes and the number of constraint rows other than the dynamics gap (those rows of
        stage k follow its gap rows in g, the layout HPIPM expects)."""
        N = self.spec.n_steps
        ng = [0] * (N + 1)
        for k, kind, _ in self.g_keys:
            if kind != "gap":
                ng[k] += 1
        return {"N": N, "nx": [self.nx] * (N + 1), "nu": [self.nu] * N + [0], "ng": ng}

    def check_plan(self, commands, p, tolerance: float = 1e-6) -> tuple[bool, np.ndarray, str]:
        """Check a command sequence against every constraint of the program, independently
        of any solver: the rollout of the commands from the current state (so the dynamics
        gap is zero by construction), the velocity box V_c, the rate limits of V_d from the
        current command (and constant commands inside move blocks), the margin at every
        predicted state k = 1 … N and terminal braking (d_N − v²/(2a) ≥ margin).

        Returns (ok, poses (N+1, 3) of the rollout, why it failed: "" when ok). ``tolerance``
        absorbs the solver's bound relaxation (m, m/s, rad/s)."""
        s = self.spec
        q = self.layout.unpack(p)
        state = q["state"]
        u = np.asarray(commands, dtype=float).reshape(s.n_steps, 2)
        poses = rollout_sequence(state[:3], u, s.dt, s.integrator)
        if not np.all(np.isfinite(u)):
            return False, poses, "non-finite command"
        box = max(np.max(s.v_min - u[:, 0]), np.max(u[:, 0] - s.v_max),
                  np.max(np.abs(u[:, 1]) - s.omega_max))
        if box > tolerance:
            return False, poses, f"velocity box exceeded by {box:.2e}"
        du = np.abs(np.diff(np.vstack((state[3:5], u)), axis=0))
        limit = np.tile(np.asarray(s.rate), (s.n_steps, 1))
        inside = np.ones(s.n_steps, dtype=bool)
        inside[block_starts(s.n_steps, s.n_blocks)] = False
        limit[inside] = 0.0   # move blocking: no change inside a block
        rate = float(np.max(du - limit))
        if rate > tolerance:
            return False, poses, f"rate limit exceeded by {rate:.2e}"
        if self.n_gaps:
            # node_clearance and braking_gap, from one unpacking of p
            gaps = self.stage_gaps(poses, p, q)[1:]
            clearance = float(gaps.min())
            if clearance < s.collision_margin - tolerance:
                return False, poses, f"clearance {clearance:.4f} m below the margin"
            if s.terminal_braking:
                brake = float(gaps[-1].min()) - u[-1, 0] ** 2 / (2 * s.linear_accel)
                if brake < s.collision_margin - tolerance:
                    return False, poses, f"terminal braking gap {brake:.4f} m below the margin"
        return True, poses, ""

    def _last_stage_gaps(self, position, q) -> np.ndarray:
        """Gaps of one position to stage N's slots and wall rows (the shift's new last
        state), from the unpacked p."""
        s = self.spec
        parts = []
        if s.max_obstacles:
            centers = q["centers"][-1] if s.per_stage else (
                q["centers"] if s.prediction == "static"
                else q["centers"] + s.horizon * q["velocities"])
            radii = q["radii"][-1] if s.per_stage else q["radii"]
            parts.append(surface_distance(position, centers, radii, s.robot_radius))
        if s.max_walls:
            rows = q["walls"][-1]
            parts.append(rows[:, 0] * position[0] + rows[:, 1] * position[1] - rows[:, 2])
        return np.concatenate(parts)

    def stationarity(self, w, p, lam_x, lam_g) -> float:
        """‖∇f + ∇g·λ_g + λ_x‖∞ at (w, λ): the KKT stationarity residual (CasADi's sign
        convention for the multipliers)."""
        grad = np.asarray(self._lagrangian_gradient(w, p, lam_g), dtype=float).reshape(-1)
        return float(np.max(np.abs(grad + np.asarray(lam_x, dtype=float).reshape(-1))))

    def terms(self, w, p) -> dict[str, float]:
        """Raw values of the cost terms of the plan at w (:meth:`sequence_terms`)."""
        parts = self.unpack(w)
        return self.sequence_terms(parts["poses"], parts["commands"], p)

    def sequence_terms(self, poses, commands, p) -> dict[str, float]:
        """Raw values of the cost terms of a plan (poses (N+1, 3), commands (N, 2)), through
        the same :func:`~formulations.costs.trajectory_terms` every planner reports (the
        :data:`~formulations.costs.TERM_KEYS`, the paper's definitions: no smoothing; l the
        smallest node distance; ``progress`` as ``progress_mode`` measures it)."""
        s = self.spec
        q = self.layout.unpack(p)
        return trajectory_terms(poses, commands, self.node_clearance(poses, p), q["goal"],
                                q["start"], s.v_max, s.weights, v_min=s.v_min,
                                progress_mode=s.progress_mode)

    def cost_parts(self, w, p, terms=None) -> dict[str, float]:
        """What the NMPC optimises at w, beside the shared terms: ``G`` (eq. 9 of the raw
        terms; in the ``"window"`` form after eq. 12-14 with the step's sums), ``min_distance`` (l, the smallest node distance, m), ``braking_gap``
        (:meth:`braking_gap`, m), ``smooth_clearance`` (the smooth eq. 6 of the clearance
        variable m, as optimised) and the objective's parts ``nmpc_G``, ``nmpc_smoothness``,
        ``nmpc_slack``, ``nmpc_terminal``. ``terms``, :meth:`terms` of (w, p) if already
        computed."""
        s = self.spec
        parts = self.unpack(w)
        pv = np.asarray(p, dtype=float)
        if terms is None:
            terms = self.sequence_terms(parts["poses"], parts["commands"], pv)
        if s.objective_form == "window":  # the window search's G, with the step's sums
            gain = normalised_objective({**terms, "progress": max(terms["progress"], 0.0)},
                                        self.layout.unpack(pv)["normalisers"], s.weights)
        else:
            gain = objective(terms, s.weights, "none")
        out = {"G": float(gain),
               "min_distance": self.node_clearance(parts["poses"], pv),
               "braking_gap": self.braking_gap(parts["poses"], parts["commands"], pv),
               "smooth_clearance": float(smooth_clearance(parts["clearance"],
                                                          s.weights.safe_distance, s.sharpness))}
        values = np.asarray(self._parts(w, pv), dtype=float).reshape(-1)
        for key, value in zip(self._cost_parts, values):
            out[f"nmpc_{key}"] = float(value)
        return out

    # ============================================================================ initial guess
    def guess_from_commands(self, commands, p) -> np.ndarray:
        """A decision vector from a command sequence (N, 2) or one constant command (2,):
        its rollout from the current state, m and σ at their best values for it."""
        s = self.spec
        p = np.asarray(p, dtype=float)
        state = self.layout.unpack(p)["state"]
        commands = np.broadcast_to(np.asarray(commands, dtype=float), (s.n_steps, 2))
        poses = rollout_sequence(state[:3], commands, s.dt, s.integrator)
        m = min(s.clearance_cap, self.node_clearance(poses, p))
        if self._clears_start and self.n_gaps:
            m = min(m, float(self.stage_gaps(poses[:1], p)[0].min()))
        w = np.zeros(self.n_w)
        xs = np.zeros((s.n_steps + 1, self.nx))
        xs[:, :3] = poses
        xs[0, 3:5] = state[3:5]
        xs[1:, 3:5] = commands
        xs[:, 5] = m if s.has_slack else max(m, s.collision_margin)
        if s.has_slack:
            xs[:, 6] = max(0.0, s.collision_margin - m,
                           s.collision_margin - self.braking_gap(poses, commands, p))
        if self._e is not None:
            xs[:, self._e] = float(heading_error(poses[-1], self.layout.unpack(p)["goal"]))
        w[self.x_index] = xs
        w[self.u_index] = commands
        return w

    def braking_guess(self, p) -> np.ndarray:
        """The guess of holding the hardest braking command inside V_d."""
        v, omega = self.layout.unpack(p)["state"][3:5]
        return self.guess_from_commands(braking_command(v, omega, self.spec, self.spec.dt), p)

    def constant_command_grid(self, p, counts: tuple[int, int] = (5, 9)) -> np.ndarray:
        """The small grid over V_c ∩ V_d that :meth:`best_constant_command` scores, (S, 2):
        ``counts`` = (n_v, n_ω) points, plus the current and the hardest braking command."""
        v, omega = self.layout.unpack(p)["state"][3:5]
        window = dynamic_window(v, omega, self.spec, self.spec.dt)
        brake = braking_command(v, omega, self.spec, self.spec.dt)
        return window_samples(window, n_v=counts[0], n_omega=counts[1],
                              include=((v, omega), tuple(brake)))

    def best_constant_command(self, p, counts: tuple[int, int] = (5, 9),
                              grid=None) -> np.ndarray:
        """The constant command of a small grid over V_c ∩ V_d that scores best by this
        program's own objective (:meth:`sequence_cost`): a cold start that already avoids
        the obstacles and faces the right way. ``counts`` = (n_v, n_ω) grid points; ``grid``,
        the :meth:`constant_command_grid` of ``p`` if already built."""
        p = np.asarray(p, dtype=float)
        v, omega = self.layout.unpack(p)["state"][3:5]
        brake = braking_command(v, omega, self.spec, self.spec.dt)
        if grid is None:
            grid = self.constant_command_grid(p, counts)
        cost, feasible, _ = self.sequence_cost(
            np.repeat(grid[:, None, :], self.spec.n_steps, axis=1), p)
        cost = np.where(feasible > 0, cost, np.inf)
        return grid[int(np.argmin(cost))] if np.isfinite(cost).any() else brake

    def shift(self, w, lam_x, lam_g, p):
        """The warm start of the next step: primal and dual vectors moved one stage earlier,
        the initial state replaced by the current one, the last command repeated and the last
        state extrapolated with it (duals of the last stage repeated)."""
        q = self.layout.unpack(p)
        w = np.asarray(w, dtype=float)[self.w_shift]   # fancy indexing: already a copy
        w[self.x_index[0, :5]] = q["state"]
        # the repeated last stage would leave a gap of one step: extrapolate x_N instead
        last, u_last = w[self.x_index[-2]], w[self.u_index[-1]]
        w[self.x_index[-1, :3]] = unicycle_step(last[:3], u_last, self.spec.dt,
                                                self.spec.integrator)
        w[self.x_index[-1, 3:5]] = u_last
        # Unwrap the guess's headings against the observed one: a heading observed at −π + ε
        # after +π − ε would leave a 2π jump between stage 0 and stage 1. Stages 1…N move by
        # the multiple of 2π that brings stage 1 nearest to stage 0 (one step apart, far less
        # than π); θ enters the program only through 2π-periodic functions, so it is the
        # same plan.
        theta = self.x_index[:, 2]
        w[theta[1:]] += 2 * np.pi * np.round((w[theta[0]] - w[theta[1]]) / (2 * np.pi))
        # ... and keep m ≤ d at the new last state, so that the guess stays feasible
        s = self.spec
        if self.n_gaps:
            if s.per_stage or s.max_walls:
                d_last = float(self._last_stage_gaps(w[self.x_index[-1, :2]], q).min())
            else:
                # the obstacles at t_N only (what predicted_obstacles(p)[0][-1] is)
                centers = q["centers"] if s.prediction == "static" else \
                    q["centers"] + s.horizon * q["velocities"]
                d_last = float(surface_distance(w[self.x_index[-1, :2]], centers, q["radii"],
                                                s.robot_radius).min())
            m = min(float(w[self.x_index[0, 5]]), d_last)
            if not s.has_slack:
                m = max(m, s.collision_margin)
            w[self.x_index[:, 5]] = m
            if s.has_slack:
                # braking_gap at the new last state: d_N − v²/(2a), v the repeated command
                brake = d_last - float(u_last[0]) ** 2 / (2 * s.linear_accel) \
                    if s.terminal_braking else math.inf
                w[self.x_index[:, 6]] = max(float(w[self.x_index[0, 6]]), s.collision_margin - m,
                                            s.collision_margin - brake)
        return w, np.asarray(lam_x, dtype=float)[self.w_shift], \
            np.asarray(lam_g, dtype=float)[self.g_shift]


def build_program(spec: NmpcSpec) -> NmpcProgram:
    """Build the NLP once (0.3-0.7 s for N = 30 and 10 slots on this machine); the last
    few programs are kept, keyed on the (frozen, hashable) spec, so that the planners of a
    sweep's episodes share one program instead of rebuilding it every episode. A program
    is not changed by solving it (its only state is a cache of mapped functions)."""
    try:
        return _cached_program(spec)
    except TypeError:   # a spec holding something unhashable: build it afresh
        return NmpcProgram(spec)


_cached_program = functools.lru_cache(maxsize=8)(NmpcProgram)


# ============================================================================ solve
def make_solver(program: NmpcProgram, solver: str = "fatrop", options=None,
                **kwargs) -> NmpcSolver:
    """The solver of a program, built once; each step then calls
    ``solver.solve(program.parameters(...), guess, lam_x, lam_g)`` with the parameters of the
    step and a guess from :meth:`NmpcProgram.shift` (warm) or
    :meth:`NmpcProgram.guess_from_commands` (cold), see :mod:`formulations.nmpc_solvers`."""
    return NmpcSolver(program, solver, options, **kwargs)
