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
- Table 2: the number of dramatic changes of $\omega$ and $v$ (direction reversals whose swing
  reaches 0.005);
- the planners DWA (eq. 5), EDWA (eq. 9) with eq. 10 as printed (`edwa`), and EDWA with eq. 10
  read as a weight on the heading error (`edwa-error`, see notebook 2).

Everything runs through `comparisons.paper` and `comparisons.sweep`, the same code as the
`edwa-opt paper` and `edwa-opt sweep` commands, on short settings so that the notebook runs in
under a minute; the commands run the full experiments.
"""),
    ("code", r"""
%matplotlib inline
import tempfile
from pathlib import Path

from edwa_opt import get_fixture, planner_spec
from comparisons.figures import bar_chart_figure, episode_figure
from comparisons.paper import PaperConfig, run_paper
from comparisons.sweep import SweepConfig, run_sweep, summarise, summary_tables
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
## The paper's two scenes

The paper's obstacle coordinates are not published: Scenes 1 and 2 are rebuilt from its text
(`edwa_opt.fixtures`), so the comparison is of directions and orders of magnitude, not of the
exact numbers. Each planner runs once on each scene (step cap 1500, 150 s of simulated time).
"""),
    ("code", r"""
out = Path(tempfile.mkdtemp(prefix="edwa-paper-"))
paper = run_paper(PaperConfig(planners=PLANNERS, figures=False), out, progress=False)
for table in paper.tables:
    print(table.to_text(), end="\n\n")
"""),
    ("md", r"""
The first table is Table 1 with the paper's values in their own columns; the second is eq. 15's
$\xi$ of each planner over DWA; the third is Table 2; the last says, scene by scene, whether each
of the paper's qualitative claims holds on our fixtures (it is only judged when both planners
reached the goal). The runs themselves, drawn like the paper's Figures 4 and 5:
"""),
    ("code", r"""
scenes = ("paper_scene_1", "paper_scene_2")
episode_figure(get_fixture(scenes[0]), [paper.logs[(scenes[0], p)] for p in PLANNERS],
               title="Figure 4 (Scene 1), our fixture")
"""),
    ("code", r"""
episode_figure(get_fixture(scenes[1]), [paper.logs[(scenes[1], p)] for p in PLANNERS],
               title="Figure 5 (Scene 2), our fixture")
"""),
    ("md", r"""
And like Figures 6 and 7, our bars beside the paper's (hatched) where it has values:
"""),
    ("code", r"""
bar_chart_figure(paper.rows, PLANNERS, scenes,
                 (("omega_std", "omega_std", "σ(ω) (rad/s)"),
                  ("steps", "running_time", "running time (steps)")),
                 "Figure 6: motion stability and running time")
"""),
    ("code", r"""
bar_chart_figure(paper.rows, PLANNERS, scenes,
                 (("omega_changes", "omega_changes", "dramatic changes of ω"),
                  ("v_changes", "v_changes", "dramatic changes of v")),
                 "Figure 7: dramatic changes (threshold 0.005)")
"""),
    ("md", r"""
## A small sweep: many scenes, paired

Two scenes are two samples. A sweep draws seeded random scenes (here 5 scenes with 15 static
obstacles and 5 with 15 obstacles of which about a quarter move) and runs every planner on every
scene. Because all planners see the same scenes, the right comparison is *paired*: for each
scene where both planners reached the goal, the difference planner − baseline, tested with the
Wilcoxon signed-rank test. The full sweep (`edwa-opt sweep`) uses more scenes and densities;
this one is short (step cap 800).
"""),
    ("code", r"""
sweep_config = SweepConfig(planners=PLANNERS, n_scenes=5, densities=(15,),
                           motions=("static", "moving"), max_steps=800, base_seed=2023)
comparisons = (("edwa", "dwa"), ("edwa-error", "dwa"), ("edwa-error", "edwa"))
sweep = run_sweep(sweep_config, Path(tempfile.mkdtemp(prefix="edwa-sweep-")), progress=False,
                  log=lambda message: None, comparisons=comparisons)
summary = summarise(sweep.rows, comparisons)
for table in summary_tables(summary, "all"):
    print(table.to_text(), end="\n\n")
"""),
    ("md", r"""
How to read the tables: *Outcomes* gives each planner's success, collision and timeout rates with
95 % Wilson intervals (with 10 scenes these intervals are wide). *Per-planner means* averages each
metric over the episodes that reached the goal. *Paired Wilcoxon* gives, for each pair and
metric, the number of scenes both solved, the median and mean of the differences (negative: the
planner's value is lower than the baseline's) and the two-sided p-value; the note column says
when there are too few non-zero differences for p < 0.05 to be reachable at all.

The pairs for the paper's claim, EDWA against DWA, one point per scene:
"""),
    ("code", r"""
labels = {"omega_std": "σ(ω) (rad/s)", "omega_changes": "dramatic changes of ω",
          "sim_time": "time to goal (s)"}
plot_paired(sweep.rows, "edwa", "dwa", labels=labels)
"""),
    ("code", r"""
plot_paired(sweep.rows, "edwa-error", "dwa", labels=labels)
"""),
    ("md", r"""
## What this says about the paper's claims

The paper claims that EDWA, compared with DWA, lowers $\sigma(\omega)$ (Table 1, eq. 15), needs a
somewhat longer running time (Table 1) and has fewer dramatic changes of $\omega$ and $v$
(Table 2). The evidence this notebook computed, and how far it reaches:

- **On the two rebuilt scenes**, the claims table printed above says for each claim whether it
  holds, and marks a claim as not judged when a planner did not reach the goal. A planner that
  stops short of the goal (a timeout) can have a small $\sigma(\omega)$ for the wrong reason, which
  is why the claims are only judged on runs that reached it. Two runs are single samples on
  fixtures that are not the paper's: they show whether the direction of an effect can be
  reproduced, not its size.
- **On the random scenes**, the outcome table says how often each planner reaches the goal, and
  the paired table says whether the differences in $\sigma(\omega)$, dramatic changes and time are
  consistent across scenes (sign of the median difference) and whether they are distinguishable
  from chance at this sample size (p-value). The paired comparison only uses scenes both planners
  solved; a planner that solves fewer scenes is compared on the easier ones.
- **The reading of eq. 10 matters.** Comparing the `edwa` and `edwa-error` rows of every table
  shows how much of any difference from DWA depends on which reading of eq. 10 is implemented
  (notebook 2 explains why the printed reading behaves differently near the goal).

With 10 scenes, a p-value above 0.05 means *not shown at this size*, not *no effect*; rerun with
`edwa-opt sweep` and more scenes (`-K`) to narrow the intervals. Notebook 3 compares the NMPC,
which optimises the same objective over continuous commands, with EDWA; it is left out here
only to keep this notebook short (`edwa-opt sweep --planners dwa,edwa,nmpc` includes it, and its
paired test against EDWA).
"""),
]
