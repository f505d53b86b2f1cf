"""Cells of ``01_dynamic_window.ipynb`` (written by ``build_notebooks.py``)."""

CELLS = [
    ("md", r"""
# 1. The dynamic window

**What this notebook teaches.** DWA (Fox et al. 1997) and the paper's EDWA choose the robot's next
command by a *discrete search over a window of velocities*. Before any cost is evaluated, the
search keeps only the commands that are allowed:

| set | equation in the paper | meaning |
|---|---|---|
| $V_c$ | eq. 1 | the velocity box: $v \in [v_{min}, v_{max}]$, $\omega \in [-\omega_{max}, \omega_{max}]$ |
| $V_d$ | eq. 2 | what the motors can reach within one period: $[v_0 \pm a_{max}\Delta t] \times [\omega_0 \pm \delta_{max}\Delta t]$ |
| $V_m$ | eq. 3 | commands the robot could still stop from before hitting an obstacle: $v \le \sqrt{2\,\mathrm{dist}(v,\omega)\,a_{max}}$, $\omega \le \sqrt{2\,\mathrm{dist}(v,\omega)\,\delta_{max}}$ |
| $V_r$ | eq. 4 | the admissible window $V_c \cap V_d \cap V_m$ |

We draw these sets for a concrete state of the paper's Scene 1, look at the sampled arcs in the
map coloured *admissible* / *colliding* / *too fast to brake*, and watch the window move over a
few control steps. Each command is held constant over the prediction horizon (the paper's
simplification), so every sample is a circular arc of the unicycle model.

Every number and figure below is computed by the library: `formulations.window` (the sets),
`formulations.search` (the search), `edwa_opt` (scenes, planners, simulator) and
`edwa_opt.teaching_plots` (the drawings).
"""),
    ("code", r"""
%matplotlib inline
import math

import numpy as np

from edwa_opt import PAPER_ROBOT, get_fixture, make_planner, observe, simulate

# Section 4's numbers read as values, the planners as the paper defines them (the library's
# default preset, "robust", adds recovery, obstacle prediction and a goal approach)
PRESET = "printed-values"
from edwa_opt import teaching_plots as tp
from edwa_opt.plotting import plot_scene
from formulations.window import braking_admissible, dynamic_window, velocity_box
"""),
    ("md", r"""
## The robot and $V_c$ (eq. 1)

The paper's Section 4 gives $v_{max} = 1$ m/s, $\omega_{max} = 2$ rad/s, $a = 3$ m/s²,
$b = 4$ rad/s² and $\Delta t = 0.1$ s. The robot is a point: the obstacles' "influence radius"
of 0.5 m already includes it. `velocity_box` is eq. 1.
"""),
    ("code", r"""
robot = PAPER_ROBOT
print(robot)
print("V_c = (v_lo, v_hi, ω_lo, ω_hi) =", velocity_box(robot))
"""),
    ("md", r"""
## A concrete state and $V_d$ (eq. 2)

We place the robot in the paper's Scene 1 at $(x, y, \theta) = (3.0, 3.2, \pi/4)$, driving at
$(v_0, \omega_0) = (0.7, 0.3)$, and observe the scene there. Within one period of 0.1 s the
motors can change $v$ by at most $a\,\Delta t = 0.3$ m/s and $\omega$ by $b\,\Delta t = 0.4$ rad/s:
that is $V_d$. `dynamic_window` returns $V_c \cap V_d$, the box the search samples.
"""),
    ("code", r"""
scene = get_fixture("paper_scene_1")
state = np.array([3.0, 3.2, math.pi / 4, 0.7, 0.3])       # x, y, θ, v, ω
obs = observe(scene, state, 0.0)
planner = make_planner("dwa", preset=PRESET)
search_settings = planner.config.search                    # formulations.search.SearchSettings
print("dt =", search_settings.dt, "s, horizon =", search_settings.horizon_steps, "steps,",
      "grid spacing dv =", search_settings.dv, "m/s, dω =", round(search_settings.domega, 4), "rad/s")
print("V_c ∩ V_d =", np.round(dynamic_window(0.7, 0.3, robot, search_settings.dt), 3))
"""),
    ("md", r"""
## The search: which samples are admissible

`planner.plan(obs)` runs one window search. Its result holds every sample, why it was rejected
(collision within the horizon, or outside $V_m$) and the chosen command; `info["search"]` is the
full `formulations.search.SearchResult`.
"""),
    ("code", r"""
result = planner.plan(obs)
search = result.info["search"]
print(result.status.value, "·", result.message)
print("samples:", search.n_samples,
      "| admissible:", int(search.admissible.sum()),
      "| colliding:", int(search.collision.sum()),
      "| too fast to brake only:", int((search.braking & ~search.collision).sum()))
print("chosen command (v, ω) =", np.round(result.command, 3))
"""),
    ("code", r"""
tp.plot_velocity_window(obs, result, planner.robot, planner.config)
"""),
    ("md", r"""
The dashed box is $V_d$, centred on the current velocity (×); the solid line is the edge of
$V_c$, which clips $V_d$ wherever $V_d$ reaches beyond the limits; the shaded box is $V_c \cap V_d$, gridded
at the spacings printed above (the paper's "dv = 5, dω = 6" read as cm/s and °/s: 0.05 m/s and
$\pi/30$ rad/s). The same window inside the whole of $V_c$ shows how local the search is:
"""),
    ("code", r"""
tp.plot_velocity_window(obs, result, planner.robot, planner.config, zoom=False)
"""),
    ("md", r"""
## The sampled arcs in the map

Each sample $(v, \omega)$ held for the horizon $T = 3$ s is a circular arc. Drawn in the map with
the same colours, the red arcs are those that meet an obstacle within the horizon; the search
keeps the green ones and picks the best by the cost of eq. 5 (next notebook). The chosen arc is
black.
"""),
    ("code", r"""
tp.plot_sampled_arcs(obs, result, planner.config)
"""),
    ("md", r"""
## $V_m$ (eq. 3): too fast to brake

$V_m$ removes commands from which the robot could not stop before its first contact along the
arc: $v^2 \le 2\,\mathrm{dist}(v, \omega)\,a_{max}$, with dist the arc length before contact
(`formulations.window.braking_admissible`; $\omega$'s condition is taken as printed). With the
paper's 3 s horizon, a sample that fails the linear condition meets the obstacle within the
horizon anyway ($T \ge v_{max}/2a_{max}$, see the notes of `braking_admissible`), so $V_m$ removes
few samples, if any, that the collision check keeps: the count "too fast to brake only" printed
above says how many in this state. $V_m$ matters when the look-ahead is shorter than the
stopping distance. Below, the robot brakes
at only 1 m/s² and the search looks 0.4 s ahead: some arcs reach no obstacle within 0.4 s, yet
the robot could not stop before the obstacle ahead (orange).
"""),
    ("code", r"""
weak_brakes = PAPER_ROBOT.replace(linear_accel=1.0, angular_accel=2.0)
short = make_planner("dwa", preset=PRESET, robot=weak_brakes, horizon_steps=4, dv=0.02,
                     domega=0.04)
obs_v = observe(scene, np.array([3.25, 1.75, math.pi / 4, 0.8, 0.0]), 0.0)
result_v = short.plan(obs_v)
search_v = result_v.info["search"]
print("admissible:", int(search_v.admissible.sum()), "| colliding:", int(search_v.collision.sum()),
      "| too fast to brake only:", int((search_v.braking & ~search_v.collision).sum()),
      "of", search_v.n_samples)
# The search's V_m is formulations.window.braking_admissible of the arc lengths to contact:
recomputed = braking_admissible(search_v.commands[:, 0], search_v.commands[:, 1],
                                search_v.contact_length, weak_brakes, short.config.search.omega_rule)
print("braking_admissible agrees with the search:", bool(np.array_equal(~recomputed, search_v.braking)))
"""),
    ("code", r"""
tp.plot_velocity_window(obs_v, result_v, weak_brakes, short.config)
"""),
    ("code", r"""
tp.plot_sampled_arcs(obs_v, result_v, short.config)
"""),
    ("md", r"""
The orange samples are the fastest ones: at higher $v$ the stopping distance $v^2/2a$ exceeds the
arc length left before the obstacle ahead, although the 0.4 s look-ahead ends before contact.

## How the window moves over a few steps

Now run DWA in closed loop from the paper's start (at rest, heading $0.1\pi$) and look at the
windows of a few steps. The simulator applies each chosen command for one period, so the next
window is centred on it: the window travels with the robot's velocity, by at most
$a\,\Delta t$ and $b\,\Delta t$ per step. DWA keeps no state between steps, so re-running it on the
logged states gives the logged commands back (checked below), and the lower panels show each
step's samples.
"""),
    ("code", r"""
log = simulate(planner, scene.replace(max_steps=40))
steps = [0, 1, 2, 3, 5, 10, 20]
replayed = [planner.plan(observe(scene, log.states[k], float(log.times[k]))) for k in steps]
print("replayed commands equal the logged ones:",
      all(np.allclose(r.command, log.commands[k]) for r, k in zip(replayed, steps)))
tp.plot_window_over_steps(log, planner.robot, steps, results=replayed)
"""),
    ("code", r"""
plot_scene(scene, [log], title="the 40 steps driven above")
"""),
    ("md", r"""
**What to take away.**

- The search never leaves $V_c \cap V_d$: the chosen command is always within one period's
  acceleration of the current velocity, so the robot's velocity changes gradually however the
  cost ranks the samples.
- Near obstacles a large part of the window is inadmissible; what is left can be a thin region,
  and the best admissible sample can lie on its edge.
- With a 3 s horizon the collision check already excludes every sample that $V_m$ excludes; $V_m$
  is the safety argument that survives a short look-ahead.
- From one step to the next the chosen command can jump across the window (look at the arrows
  in the early steps): that step-to-step variation is what the paper's EDWA tries to reduce,
  through the cost (notebook 2).
"""),
]
