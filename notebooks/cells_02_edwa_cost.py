"""Cells of ``02_edwa_cost.ipynb`` (written by ``build_notebooks.py``)."""

CELLS = [
    ("md", r"""
# 2. The EDWA cost

**What this notebook teaches.** Once the window is known (notebook 1), DWA and EDWA score every
admissible sample and take the best. This notebook draws each term of the score over the window,
shows what the paper's *sum normalisation* does (and does not do), what EDWA's per-sample Dist
weight does far from and near the goal, and compares the choices of DWA and EDWA, step by step
and over a whole run. It covers:

- eq. 5, DWA's objective $G = \alpha\,\mathrm{heading} + \beta\,\mathrm{dist} + \gamma\,\mathrm{vel}$, with
  eq. 6 (clearance $\mathrm{dist} = \min(l/L, 1)$), eq. 7 ($\mathrm{heading} = 1 - \theta/\pi$ at the
  arc's end) and eq. 8 ($\mathrm{vel} = v/v_{max}$);
- eq. 9-11, EDWA's objective $G = \alpha\,Dh + \beta\,\mathrm{dist} + \gamma\,\mathrm{vel}$ with
  $Dh = Dist \cdot \mathrm{heading}$ and $Dist$ = (distance from the arc's end to the goal) / (start-to-goal
  distance), and the two readings of eq. 10;
- eq. 12-14, each term divided by its sum over the samples.

The weights are the paper's: $\alpha = 0.4$, $\beta = 0.3$, $\gamma = 0.4$, with $L = 1$ m.
"""),
    ("code", r"""
%matplotlib inline
import math

import numpy as np

from edwa_opt import episode_metrics, get_fixture, make_planner, observe, simulate

# Section 4's numbers read as values, the planners as the paper defines them (the library's
# default preset, "robust", adds recovery, obstacle prediction and a goal approach)
PRESET = "printed-values"
from edwa_opt import teaching_plots as tp
from edwa_opt.plotting import plot_scene, plot_velocities
from formulations.costs import distance_weighted_heading, normalise
from formulations.search import score_samples, select_sample
"""),
    ("md", r"""
## Each term over the window

The state of notebook 1 (Scene 1, robot at (3.0, 3.2) heading $\pi/4$, driving at
(0.7 m/s, 0.3 rad/s)). The heat maps show the raw terms the search computed for every sample
(`SearchResult.terms`); hatched cells are outside $V_r$ and take no part in the choice. $G$ is
EDWA's score after normalisation.
"""),
    ("code", r"""
scene = get_fixture("paper_scene_1")
obs = observe(scene, np.array([3.0, 3.2, math.pi / 4, 0.7, 0.3]), 0.0)
dwa, edwa = make_planner("dwa", preset=PRESET), make_planner("edwa", preset=PRESET)
result = edwa.plan(obs)
search = result.info["search"]
weights = edwa.config.objective
print(weights)
tp.plot_cost_terms_over_window(result)
"""),
    ("md", r"""
Reading the maps: *heading* prefers arcs that end pointing at the goal (up-right, so small
$\omega$ here); *clearance* (eq. 6's dist) prefers arcs that stay clear of obstacles (it
saturates at 1 beyond $L = 1$ m); *velocity* (eq. 8's vel) prefers speed; *goal_distance_ratio*
($Dist$, eq. 11) is the arc end's distance to the goal relative to the start-to-goal distance;
*weighted_heading* is $Dh = Dist \cdot \mathrm{heading}$ as printed in eq. 10. After eq. 12-14
the terms that enter $G$ (*aim* is EDWA's $Dh$) look like this:
"""),
    ("code", r"""
tp.plot_cost_terms_over_window(result, ("aim", "clearance", "velocity", "G"), normalised=True,
                               ncols=4)
"""),
    ("md", r"""
## What the sum normalisation does (eq. 12-14)

Eq. 12-14 divide every term by its sum over the samples: $\hat h_i = h_i / \sum_j h_j$. Two
consequences follow, and the library shows both.

**A factor common to all samples cancels.** If every sample's term is multiplied by the same
$c > 0$, the normalised term does not change: $c\,h_i / \sum_j c\,h_j = \hat h_i$.
"""),
    ("code", r"""
mask = search.admissible
h = search.terms["heading"]
for c in (0.01, 3.0, 1000.0):
    change = np.max(np.abs(normalise(c * h, "sum", mask) - normalise(h, "sum", mask)))
    print(f"c = {c:>7}: largest change of the normalised heading = {change:.1e}")
"""),
    ("md", r"""
So only *how a term varies across the samples* matters, relative to its mean. The figure shows
it: on the left each term's normalised value is its raw value times one factor (a line through
the origin), so the ranking within a term is kept; on the right, the share of each term in the
spread of $G$ over the admissible samples, before and after. A term that barely varies across
the samples (relative to its mean) loses its say, whatever its size.
"""),
    ("code", r"""
tp.plot_normalisation_effect(result, weights)
"""),
    ("md", r"""
## The per-sample Dist weight far from and near the goal

Two states of Scene 2, both heading about 35° left of the goal's bearing at 0.6 m/s: one in the
middle of the map, 6 m from the goal, one 1.7 m from it. Along the row of samples at the chosen
$v$, the left panel is $Dist$ (the weight) and the right panel the heading term and both readings
of $Dh$ after normalisation, against $\omega$.
"""),
    ("code", r"""
scene2 = get_fixture("paper_scene_2")
far = observe(scene2, np.array([5.5, 5.5, math.pi / 4 + 0.6, 0.6, 0.0]), 0.0)
near = observe(scene2, np.array([8.6, 8.8, math.pi / 4 + 0.8, 0.6, 0.0]), 0.0)
tp.plot_dist_weight(edwa.plan(far), title="far from the goal")
"""),
    ("code", r"""
tp.plot_dist_weight(edwa.plan(near), title="near the goal")
"""),
    ("md", r"""
Far from the goal the arcs' ends are all at nearly the same distance from it, relative to that
distance: $Dist$ is nearly a common factor and both readings of $Dh$ rank the samples almost as
the heading term does. Near the goal the arcs (3 s long) end at very different distances from it,
relative to how close it is (the title of the left panel prints $Dist$'s relative spread over
$V_r$): the readings no longer rank the samples like the heading term. `"paper"` leans towards
samples whose arcs end farther from the goal, `"error"` is nearly flat.

"""),
    ("md", r"""
**Consequence for EDWA.** $Dh_i = Dist_i \cdot \mathrm{heading}_i$. If $Dist$ were the same for every
sample, it would be such a common factor: $Dh$ would normalise to exactly the normalised
heading, and EDWA would choose what DWA chooses. EDWA differs from DWA only through how $Dist$
varies *across the samples of one step*, not through its size. We replace $Dist$ by its mean over
$V_r$, re-score with the search's own `score_samples`, and compare with DWA, on both states:
"""),
    ("code", r"""
for label, state in (("far from the goal", far), ("near the goal", near)):
    res = edwa.plan(state)
    s = res.info["search"]
    ok = s.admissible
    constant = float(s.terms["goal_distance_ratio"][ok].mean())
    terms = dict(s.terms)
    terms["aim"] = distance_weighted_heading(s.terms["heading"], constant, "paper")
    _, scores = score_samples(terms, ok, weights, "sum")
    flat = s.commands[select_sample(scores, s.commands)]
    print(f"{label}: EDWA chooses {np.round(res.command, 3)}, EDWA with Dist flattened "
          f"{np.round(flat, 3)}, DWA {np.round(dwa.plan(state).command, 3)}")
"""),
    ("md", r"""
## The two readings of eq. 10, and why they differ

The library implements both (`formulations.costs.distance_weighted_heading`):

- **`"paper"`**: $Dh = Dist \cdot \mathrm{heading}$, exactly as printed. Read as a reward (all
  terms of $G$ are maximised), it is larger for arcs whose end is *farther* from the goal. Under
  the sum normalisation its overall size cancels (above) and what remains is
  $(Dist_i / \overline{Dist}) \cdot \mathrm{heading}_i$: among the samples of one step, those ending
  relatively farther from the goal are preferred. Far away this relative variation is small; near
  the goal it is large, and the term then favours arcs that end *farther* from the goal.
- **`"error"`**: $Dh = 1 - Dist\,(1 - \mathrm{heading})$: $Dist$ weights the heading *error*. Near the
  goal $Dist \to 0$ and $Dh \to 1$ for every sample, so after normalisation the term is almost flat:
  the pull towards the goal's bearing fades and clearance and velocity decide. This is what the
  paper's text says it wants: "the distance function is used as the weight coefficient of the
  target orientation to regulate the whole evaluation function, which alleviates the jitter of
  the mobile robot caused by the dramatic change of angular velocity when the DWA algorithm is
  close to the target point" (Section 1).

The readings agree wherever $Dist$ is nearly constant across the samples (far from the goal) and
differ most near it, so a closed-loop run shows the difference at the end of the path. The
choices for the near state, in the window and in the map:
"""),
    ("code", r"""
edwa_error = make_planner("edwa", preset=PRESET, reading="error")
choices = {"DWA": dwa.plan(near), "EDWA 'paper'": edwa.plan(near),
           "EDWA 'error'": edwa_error.plan(near)}
tp.plot_choices(near, choices, dwa.robot, dwa.config, title="the same state, three objectives")
"""),
    ("md", r"""
## DWA and EDWA over a whole run

The three planners on Scene 2, from the paper's start (step cap 800). The table printed below
gives each run's outcome, steps, $\sigma(\omega)$ (the paper's Table 1 measure) and the number of
dramatic changes of $\omega$ (Table 2); the figures show the paths and the $\omega$ traces.
"""),
    ("code", r"""
runs = {"dwa": dwa, "edwa": edwa, "edwa (error)": edwa_error}
logs = []
print(f"{'planner':<14}{'outcome':<10}{'steps':>6}{'σ(ω) rad/s':>12}{'ω changes':>11}")
for label, planner in runs.items():
    log = simulate(planner, scene2.replace(max_steps=800))
    m = episode_metrics(log)
    logs.append(log)
    print(f"{label:<14}{log.outcome:<10}{log.n_steps:>6}{m['omega_std']:>12.4f}{m['omega_changes']:>11}")
"""),
    ("code", r"""
plot_scene(scene2, logs, title="Scene 2: DWA, EDWA ('paper') and EDWA ('error')")
"""),
    ("code", r"""
fig = plot_velocities(logs[0], label="dwa")
for label, log in zip(list(runs)[1:], logs[1:]):
    plot_velocities(log, axes=fig.axes[:2], label=label)
fig
"""),
    ("md", r"""
**What to take away.**

- After eq. 12-14 a term's scale is gone; only its variation across the samples of a step, relative
  to its mean, moves the choice. A common factor cancels (the changes printed are at rounding level).
- EDWA differs from DWA only through the variation of $Dist$ across the samples of a step: with
  $Dist$ flattened to a constant, the re-scored EDWA choice is DWA's (the printed commands).
- Far from the goal that variation is small and the readings of eq. 10 rank the samples alike;
  near the goal they differ. Whether each planner reaches the goal, and how its $\omega$ varies, is
  in the table above for this scene; notebook 4 measures the paper's claims on both scenes and on
  random scenes.
"""),
]
