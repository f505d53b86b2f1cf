"""Cells of ``04_comparison.ipynb`` (written by ``build_notebooks.py``)."""

CELLS = [
    ("md", r"""
# 4. The comparison

**What this notebook teaches.** How to test a paper's claims: run the planners on the paper's
scenes and set our numbers beside the paper's, then run them on many seeded random scenes and
compare them *pairwise*, scene by scene, with a paired test. It covers the paper's measures:

- Table 1: the standard deviation of the applied angular velocity $\sigma(\omega)$ and the running
  time;
- eq. 15: the stability improvement $\xi = (\sigma_1 - \sigma_2)/\sigma_1$ of EDWA ($\sigma_2$) over
  DWA ($\sigma_1$);
- Table 2: the number of dramatic changes of $\omega$ and $v$ (two counting rules, both
  approximations of the paper's count by eye);
- the planners DWA (eq. 5), EDWA (eq. 9) with eq. 10 as printed (`edwa`), and EDWA with eq. 10
  read as a weight on the heading error (`edwa-error`, see notebook 2).

Everything runs through `comparisons.paper`, the same code as the `edwa-opt paper` command, on
short settings so that the notebook runs in under a minute; the command runs the full
experiment.
"""),
    ("code", r"""
%matplotlib inline
import tempfile
from pathlib import Path

from edwa_opt import get_fixture, planner_spec
from comparisons.figures import bar_chart_figure, episode_figure
from comparisons.paper import PaperConfig, claim_lines, run_paper
from comparisons.sweep_plots import plot_paired
"""),
    ("md", r"""
## The planners

`edwa-error` is EDWA with the other reading of eq. 10. It is a built-in planner registered from
the same class and configuration as `edwa`, with one default changed (`reading="error"`), so it
is built by the same factory and run by the same experiment code.
"""),
    ("code", r"""
PLANNERS = ("dwa", "edwa", "edwa-error")
for name in PLANNERS:
    print(f"{name:<11}", planner_spec(name).description)
"""),
    ("md", r"""
## Two presets: the paper's program and the printed numbers

Section 4's "v_max = 1.0, ω_max = 2.0, a = 3.0, b = 4.0, dv = 5, dω = 6" are the parameter
indices 1-6 of the classic DWA program with moving obstacles that the paper's simulation is built
on. The `paper` preset is that program (its values and its rules: end-pose clearance capped at
1 m, "end clearance > braking distance", the grid from the window's lower edge, Euler steps for
prediction and for the simulated robot); `printed-values` reads the numbers as values, the
project's first reading. Every experiment below runs under both, so the sensitivity to the
reading is visible.
"""),
    ("code", r"""
from edwa_opt import get_preset
for name in ("paper", "printed-values"):
    p = get_preset(name)
    print(f"{name:<15} ω_max {p.robot.omega_max:.3f} rad/s, a {p.robot.linear_accel} m/s², "
          f"dv {p.search.dv} m/s, clearance {p.search.clearance_rule}, "
          f"admissibility {p.search.admissibility}, plant {p.simulation.plant}")
"""),
    ("md", r"""
## The paper's two scenes, and K scenes of the program's population

The paper's obstacle coordinates are not published: Scenes 1 and 2 are the first scenes of the
program's random population that match the text (`program_scene_1`, `program_scene_2`), so they
compare directions and orders of magnitude. Two scenes are two samples, so the claims are then
tested on K seeded scenes of the same population, *paired*: for each scene where both EDWA and
DWA reached the goal, the difference EDWA − DWA, tested with the Wilcoxon signed-rank test and
the sign test. This is `edwa-opt paper` without the NMPC and with K = 10 (the command's
default is 30; `-K` raises it).
"""),
    ("code", r"""
out = Path(tempfile.mkdtemp(prefix="edwa-paper-"))
paper = run_paper(PaperConfig(planners=PLANNERS, n_scenes=10, figures=False), out,
                  progress=False)
for table in paper.tables:
    print(table.to_text(), end="\n\n")
for line in paper.explanations:
    print(line)
"""),
    ("md", r"""
The tables, per preset: Table 1 with the paper's values in their own columns, eq. 15's $\xi$
over DWA, Table 2 with two counting rules (a threshold on each reversal's swing, and turning
points of the smoothed trace, closer to counting by eye; both only approximate the paper's count
by eye), and whether each claim holds on the two scenes. Then the population: success and
collision rates with 95 % Wilson intervals, and each claim's paired test with its number of
pairs. The runs under the `paper` preset, drawn like the paper's Figures 4 and 5:
"""),
    ("code", r"""
scenes = ("program_scene_1", "program_scene_2")
episode_figure(get_fixture(scenes[0]), [paper.logs[("paper", scenes[0], p)] for p in PLANNERS],
               title="Figure 4 (Scene 1) [paper]")
"""),
    ("code", r"""
episode_figure(get_fixture(scenes[1]), [paper.logs[("paper", scenes[1], p)] for p in PLANNERS],
               title="Figure 5 (Scene 2) [paper]")
"""),
    ("md", r"""
And like Figures 6 and 7, our bars beside the paper's (hatched) where it has values:
"""),
    ("code", r"""
scene_rows = [r for r in paper.rows if r["preset"] == "paper" and r["set"] == "scenes"]
bar_chart_figure(scene_rows, PLANNERS, scenes,
                 (("omega_std", "omega_std", "σ(ω) (rad/s)"),
                  ("steps", "running_time", "running time (steps)")),
                 "Figure 6: motion stability and running time [paper]")
"""),
    ("code", r"""
bar_chart_figure(scene_rows, PLANNERS, scenes,
                 (("omega_changes", "omega_changes", "dramatic changes of ω"),
                  ("v_changes", "v_changes", "dramatic changes of v")),
                 "Figure 7: dramatic changes (threshold rule) [paper]")
"""),
    ("md", r"""
## The pairs, one point per scene

Under the `paper` preset, the population's pairs for the paper's claim, EDWA against DWA (only
the scenes where both reached the goal):
"""),
    ("code", r"""
population = [r for r in paper.rows if r["preset"] == "paper" and r["set"] == "population"]
labels = {"omega_std": "σ(ω) (rad/s)", "omega_changes": "dramatic changes of ω",
          "steps": "steps to goal"}
plot_paired(population, "edwa", "dwa", labels=labels)
"""),
    ("code", r"""
for line in claim_lines(paper.claims):
    print(line)
"""),
    ("md", r"""
## What this says about the paper's claims

The paper claims that EDWA, compared with DWA, lowers $\sigma(\omega)$ (Table 1, eq. 15), needs a
somewhat longer running time (Table 1) and has fewer dramatic changes of $\omega$ and $v$
(Table 2). What `edwa-opt paper` measured with K = 30 (README, "What the comparison shows"):

- **Under the program (`paper`)**, on the 9 of 30 scenes where both EDWA (eq. 10 as printed) and
  DWA reach the goal, EDWA's $\sigma(\omega)$ is lower (p = 0.008) and it needs more steps
  (p = 0.004): Table 1's claims hold. Its dramatic changes are *more* by the threshold rule
  (p = 0.004) and equal by the eye rule: Table 2's claim does not hold by either rule. Most
  episodes of every planner end in a collision: the program's planner scores a static snapshot
  of obstacles that move at up to 0.5 m/s.
- **Under `printed-values`** EDWA as printed seldom reaches the goal (it parks short of it,
  notebook 2), so its claims cannot be tested; `edwa-error` has fewer dramatic changes but no
  lower $\sigma(\omega)$.
- **The reading matters**, of Section 4 (the two presets) and of eq. 10 (`edwa` vs
  `edwa-error`); the K = 10 run above has few pairs, and a claim with fewer than 6 non-zero
  differences is reported as *not testable*, not as false. A p-value above 0.05 means *not shown
  at this size*, not *no effect*.

Notebook 3 compares the NMPC, which optimises the same objective over continuous commands, with
EDWA; `edwa-opt paper` runs it on the two scenes.
"""),
]
