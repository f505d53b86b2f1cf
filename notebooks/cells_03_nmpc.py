"""Cells of ``03_nmpc.ipynb`` (written by ``build_notebooks.py``)."""

CELLS = [
    ("md", r"""
# 3. The NMPC

**What this notebook teaches.** The window search of DWA/EDWA picks the best of a grid of
*constant* commands. A nonlinear model predictive controller (NMPC) optimises over *continuous*
command sequences instead, with the same model, limits, obstacles and cost. This notebook writes
the NMPC's program out, matches each line to the code that builds it (CasADi, in
`formulations.nmpc`), checks that it stands on equal footing with EDWA, shows the *optimality
certificate* that relates the two (a continuous optimiser restricted to one constant command can
never do worse than the grid, and the grid's best approaches it as the grid is refined), and
compares solvers and the effect of warm starting.

Equations of the paper it covers: eq. 1-2 (the velocity box and the reachable window, here as
bounds and rate limits), eq. 5 and 9-11 (the objective, with Dh in its `"error"` reading by
default, see notebook 2), eq. 6 (clearance, in a smooth form that tends to it) and eq. 8.
"""),
    ("code", r"""
%matplotlib inline
import collections

import numpy as np

from edwa_opt import PAPER_ROBOT, compute_time_stats, get_fixture, make_planner, observe, simulate

# Section 4's numbers read as values, the planners as the paper defines them (the library's
# default preset, "robust", adds recovery, obstacle prediction and a goal approach)
PRESET = "printed-values"
from edwa_opt import teaching_plots as tp
from edwa_opt.plotting import plot_scene
from formulations.dynamics import unicycle_step
from formulations.nmpc import obstacle_slots
from formulations.window import dynamic_window, window_samples
"""),
    ("md", r"""
## The program

With the state $x_k = (p_x, p_y, \theta)_k$, the commands $u_k = (v_k, \omega_k)$ held over each period
$\Delta t$, $N = T/\Delta t$ steps and obstacles $j$ with predicted centres $c_j(t)$ and radii $r_j$:

$$
\begin{aligned}
\max_{u_0, \dots, u_{N-1},\; m,\; \sigma}\quad & G = \alpha\, Dh(x_N) + \beta\, \mathrm{dist}_s(m) + \gamma\, \frac{\bar v}{v_{max}}
  \;-\; \varepsilon \frac1N \sum_k \Big\|\Big(\tfrac{v_k - v_{k-1}}{a\Delta t}, \tfrac{\omega_k - \omega_{k-1}}{b\Delta t}\Big)\Big\|^2 \;-\; \rho\,\sigma \\
\text{s.t.}\quad & x_{k+1} = F(x_k, u_k) \quad\text{(the exact unicycle arc over } \Delta t\text{)} \\
& v_{min} \le v_k \le v_{max},\quad |\omega_k| \le \omega_{max} \quad (V_c,\ \text{eq. 1}) \\
& |v_k - v_{k-1}| \le a\,\Delta t,\quad |\omega_k - \omega_{k-1}| \le b\,\Delta t \quad (V_d,\ \text{eq. 2, at every step}) \\
& m \le \|p_k - c_j(k\Delta t)\| - r_j - r_{robot} \quad \forall k \ge 1, j \quad (m \text{ is the trajectory's clearance } l) \\
& m \ge \text{margin} - \sigma,\quad \sigma \ge 0 \quad \text{(collision avoidance, exactly penalised)}
\end{aligned}
$$

with $(v_{-1}, \omega_{-1})$ the current velocity, $\bar v$ the mean of the $v_k$, $Dh$ and $Dist$ of
eq. 10-11 at the end pose $x_N$, and $\mathrm{dist}_s$ a smooth clearance that tends to eq. 6.
Where each line lives in the code:

| line of the program | code |
|---|---|
| variables $x_k, u_k, m, \sigma$ | `NmpcProgram.__init__`, banner *variables*; the state also carries $u_{k-1}$ so that each constraint couples one stage only |
| $x_{k+1} = F(x_k, u_k)$ | `formulations.dynamics.unicycle_step`, the function the window search's arcs and the simulator use (banner *dynamics*) |
| $G$ | `formulations.costs.objective_terms` and `objective`, the functions the window search scores with; `smooth_clearance` for eq. 6 (banner *objective*) |
| $V_c$ | bounds `lbx`, `ubx` (banner *bounds*) |
| $V_d$ | rows of kind `"rate"` (banner *constraints*) |
| clearance and collision | rows of kind `"obstacle"` and `"slack"` |
| the solver | `formulations.nmpc_solvers.NmpcSolver`: IPOPT, Fatrop or SQP, built once; each step only changes the parameters $p$ (state, goal, start, obstacles) |

The planner builds the program once; its sizes and constraint rows:
"""),
    ("code", r"""
nmpc = make_planner("nmpc", preset=PRESET)
program = nmpc.program
print(f"N = {nmpc.spec.n_steps} steps of dt = {nmpc.spec.dt} s (T = {nmpc.spec.horizon} s), "
      f"{nmpc.spec.max_obstacles} obstacle slots")
print(f"state size {program.nx} {program.state_names}, input size {program.nu}")
print(f"decision variables {program.n_w}, constraints {program.n_g}, parameters {program.n_p}")
print("constraint rows by kind:", dict(collections.Counter(kind for _, kind, _ in program.g_keys)))
print("built in", round(nmpc.construction_time, 2), "s")
"""),
    ("md", r"""
The dynamics inside the program *are* the shared function: evaluating the program's transition
on numbers gives what `unicycle_step` gives (the NMPC's own rollout of its plan is checked
against it below).

## Equal footing with EDWA

Both planners are built from the same factory with the same robot limits, control period and
horizon. The NMPC's objective is an `ObjectiveWeights`, the class EDWA's configuration makes, so
EDWA is built here with the NMPC's weights: the same α, β, γ, the same reading of eq. 10 (the
NMPC's default is `"error"`) and the same weight of the goal-progress reward $1 - Dist$ (not in
the paper; a continuous optimiser without it tends to park short of the goal, see
`NMPC-NOTES.md`).
"""),
    ("code", r"""
edwa = make_planner("edwa", preset=PRESET, objective=nmpc.config.objective)  # its objective
print("same robot limits:      ", nmpc.robot == edwa.robot == PAPER_ROBOT)
print("same control period:    ", nmpc.dt == edwa.dt)
print("same horizon (steps):   ", nmpc.config.program.horizon_steps == edwa.config.search.horizon_steps)
print("same objective weights: ", nmpc.config.objective == edwa.config.objective)
print(nmpc.config.objective)
"""),
    ("md", r"""
Both plan from the same observation; the NMPC's `PlanResult.terms` are the raw cost terms of its
plan computed by the same `objective_terms` as EDWA's, under the same names, so the two plans can
be scored side by side.
The NMPC's predicted poses are the shared dynamics applied to its commands:
"""),
    ("code", r"""
scene = get_fixture("paper_scene_1")
obs = observe(scene, np.array([3.0, 3.2, np.pi / 4, 0.7, 0.3]), 0.0)
plan_nmpc, plan_edwa = nmpc.plan(obs), edwa.plan(obs)
print(f"{'term':<20}{'EDWA':>9}{'NMPC':>9}")
for key in plan_edwa.terms:   # the same keys for every planner
    print(f"{key:<20}{plan_edwa.terms[key]:>9.4f}{plan_nmpc.terms[key]:>9.4f}")
print("NMPC status:", plan_nmpc.status.value, "|", plan_nmpc.n_iterations, "iterations,",
      round(1e3 * plan_nmpc.info["solve_time"], 1), "ms")
poses = [obs.pose]
for command in plan_nmpc.info["commands"]:
    poses.append(unicycle_step(poses[-1], command, nmpc.dt))
print("predicted poses = shared dynamics of its commands:",
      bool(np.allclose(np.array(poses), plan_nmpc.trajectory, atol=1e-6)))
tp.plot_choices(obs, {"EDWA": plan_edwa, "NMPC": plan_nmpc}, PAPER_ROBOT, edwa.config,
                title="one state, the grid's choice and the continuous plan")
"""),
    ("md", r"""
## The optimality certificate

Restrict the NMPC to **one constant command** over the horizon (move blocking with $K = 1$ block,
`blocks=1`). Its decision space is then $V_c \cap V_d$ itself, the box the window search grids, and
it optimises over all of it rather than a grid of it. Scored by *the same function* — the
program's own objective of a command sequence, `program.sequence_cost` (un-normalised: the sum
normalisation of eq. 12-14 depends on the set of samples, so it cannot be compared across
grids) — the continuous optimum, started from the grid's best sample, should never be worse
than that sample, since the sample is one of the points it optimises over and the solver starts
there; the figure below checks it. And as the grid is refined its best sample approaches the
continuous optimum.

For a few states of Scene 1 (taken from an EDWA run), we grid the window at $n \times n$ commands
for increasing $n$, score each grid point by `sequence_cost`, and solve the $K = 1$ program from
the finest grid's best point.
"""),
    ("code", r"""
k1 = make_planner("nmpc", preset=PRESET, blocks=1)
run = simulate(edwa, scene.replace(max_steps=120))
steps = [5, 30, 60, 90]
counts = [3, 5, 9, 17, 33]
grid_best, continuous = [], []
for k in steps:
    o = observe(scene, run.states[k], float(run.times[k]))
    # the program's obstacle slots and parameter vector, filled as the planner fills them
    centers, velocities, radii, _ = obstacle_slots(o.pose, o.obstacle_centers,
                                                   o.obstacle_velocities, o.obstacle_radii,
                                                   k1.spec.max_obstacles, k1.spec.robot_radius)
    p = k1.program.parameters(o.state, o.goal, o.start, centers, velocities, radii)
    window = dynamic_window(o.state[3], o.state[4], k1.robot, k1.dt)
    best_per_grid, best_command = [], None
    for n in counts:
        grid = window_samples(window, n_v=n, n_omega=n)
        cost, feasible, _ = k1.program.sequence_cost(
            np.repeat(grid[:, None, :], k1.spec.n_steps, axis=1), p)
        objective = np.where(feasible > 0, -cost, -np.inf)   # the planner maximises -J
        best_per_grid.append(objective.max())
        best_command = grid[np.argmax(objective)]
    solution = k1.solver.solve(p, k1.program.guess_from_commands(best_command, p))
    grid_best.append(best_per_grid)
    continuous.append(-solution.cost if solution.converged else np.nan)
    print(f"step {k:>3}: grid best {best_per_grid[-1]:.6f}, K = 1 NMPC {continuous[-1]:.6f} "
          f"(converged: {solution.converged}, {solution.iterations} iterations)")
grid_best, continuous = np.array(grid_best), np.array(continuous)
"""),
    ("code", r"""
tp.plot_certificate(grid_best[:, -1], continuous, labels=[f"step {k}" for k in steps],
                    tolerance=1e-6, xlabel=f"best of the {counts[-1]}×{counts[-1]} grid",
                    ylabel="K = 1 NMPC (same objective)")
"""),
    ("code", r"""
tp.plot_grid_convergence(np.array(counts) ** 2, grid_best, continuous,
                         labels=[f"step {k}" for k in steps], ylabel="objective −J")
"""),
    ("md", r"""
The first figure is the certificate: every point on or above the diagonal is a state where the
continuous optimum is at least the grid's best (the legend counts any violation, which would
point at a solver failure). The second shows the grid's best value rising towards the continuous
optimum as the grid is refined, and the gap on log-log axes.

## The full NMPC in closed loop

With $N = 30$ free commands instead of one, the NMPC can also plan to turn *later*. The same
scene, EDWA and NMPC with the same objective (step cap 300, the printed outcomes say whether
each reached the goal within it):
"""),
    ("code", r"""
short = scene.replace(max_steps=300)
logs = [simulate(edwa, short), simulate(nmpc, short)]
for log in logs:
    print(f"{log.planner:<6} {log.outcome:<8} {log.n_steps:>4} steps, compute median "
          f"{1e3 * compute_time_stats(log.compute_times)['median']:.2f} ms/step")
plot_scene(scene, logs, title="EDWA and NMPC, same objective")
"""),
    ("md", r"""
## Solvers and warm starting

Each NMPC step solves a fresh NLP whose parameters changed a little since the previous step.
Starting from the previous solution shifted by one step (*warm start*) saves iterations; a
structure-exploiting solver (Fatrop) saves time per iteration. Short runs (30 steps from the
paper's start on Scene 1) of IPOPT and Fatrop, warm and cold; the bars are the median and 95th
percentile of the wall-clock time per planning step on this machine (shared, so timings are
noisy). The third solver the planner offers, CasADi's `sqpmethod`, and longer runs are measured by
the benchmark `python -m comparisons.bench_nmpc`.
"""),
    ("code", r"""
configs = {
    "ipopt, warm": dict(solver="ipopt"),
    "ipopt, cold": dict(solver="ipopt", warm_start=False),
    "fatrop, warm": dict(solver="fatrop"),
    "fatrop, cold": dict(solver="fatrop", warm_start=False),
}
brief = scene.replace(max_steps=30)
timings = {}
for label, options in configs.items():
    log = simulate(make_planner("nmpc", preset=PRESET, **options), brief)
    timings[label] = compute_time_stats(log.compute_times)
    print(f"{label:<16} {log.outcome:<8} statuses {dict(collections.Counter(log.statuses))}")
tp.plot_solver_comparison(timings, title="NMPC time per step, 30 steps of Scene 1")
"""),
    ("md", r"""
**What to take away.**

- The NMPC is EDWA's objective optimised over continuous command sequences, with $V_c$ as bounds,
  $V_d$ as rate limits at *every* step of the horizon, and the obstacles as constraints on every
  predicted state; the model and the cost terms are the very functions the window search uses.
- Scored by one function, a continuous optimiser over the window can only match or beat any grid
  of it (the certificate), and the grid's best converges to it as the grid is refined (the
  printed values and the figure). With the *sum-normalised* objective of eq. 12-14 no such
  comparison exists, since that objective changes with the set of samples.
- Per-step cost depends on the solver and on warm starting: the printed statuses and the bars
  above are this machine's numbers for these short runs.
"""),
]
