"""The paper experiment: every table and figure written, the paper's columns printed."""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess

import pytest

from comparisons.cli import main
from comparisons.paper import PAPER_DEFAULT_PLANNERS, PaperConfig, paper_tables
from comparisons.paper_values import (PAPER_TABLE_1, PAPER_TABLE_2, PAPER_TIME_INCREASE,
                                      PAPER_XI, paper_value)
from edwa_opt import available_planners
from edwa_opt.registry import resolve_config
from edwa_opt.errors import ConfigurationError

# The paper command's real default: dwa, edwa and nmpc.
PLANNERS = PAPER_DEFAULT_PLANNERS

TABLE_FILES = ("episodes.csv", "table1.csv", "xi.csv", "table2.csv", "results.md", "claims.csv",
               "outcomes.csv")
FIGURES = ("figure4_program_scene_1.png", "figure5_program_scene_2.png",
           "figure6_stability_time.png", "figure7_changes.png")
PAPER_HEADERS = ("σ(ω) paper", "steps paper", "ξ paper", "time increase paper",
                 "ω changes paper", "v changes paper")


def test_paper_values_are_consistent_with_the_papers_own_arithmetic():
    # Section 4's ξ and time increases follow from Table 1 (eq. 15).
    for scene, xi in PAPER_XI.items():
        d, e = PAPER_TABLE_1[("dwa", scene)], PAPER_TABLE_1[("edwa", scene)]
        assert (d["omega_std"] - e["omega_std"]) / d["omega_std"] == pytest.approx(xi, abs=5e-4)
        assert (e["running_time"] - d["running_time"]) / d["running_time"] == \
            pytest.approx(PAPER_TIME_INCREASE[scene], abs=5e-4)
    # Section 4: ω changes fall by 14.3 % and 50 %, v changes by 16.7 % and 60 %.
    for scene, dw, dv in (("paper_scene_1", 0.143, 0.167), ("paper_scene_2", 0.5, 0.6)):
        d, e = PAPER_TABLE_2[("dwa", scene)], PAPER_TABLE_2[("edwa", scene)]
        assert 1 - e["omega_changes"] / d["omega_changes"] == pytest.approx(dw, abs=5e-4)
        assert 1 - e["v_changes"] / d["v_changes"] == pytest.approx(dv, abs=5e-4)
    assert paper_value("nmpc", "paper_scene_1", "omega_std") is None
    assert paper_value("edwa", "paper_scene_2", "xi") == 0.219


def test_paper_command_writes_every_table_and_figure(tmp_path, capsys):
    assert set(PLANNERS) <= set(available_planners())
    code = main(["paper", "--max-steps", "25", "-K", "2", "--out", str(tmp_path),
                 "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0
    for name in TABLE_FILES + FIGURES:
        assert (tmp_path / name).stat().st_size > 0, name
    for header in ("Table 1", "Eq. 15", "Table 2", "[paper]", "[printed-values]",
                   "two counting rules", "approximate the paper's count by eye",
                   "Outcomes on K = 2 scenes") + PAPER_HEADERS:
        assert header in out
    assert "0.1123" in out and "31.7%" in out and "399" in out   # the paper's numbers
    assert "nmpc" in out
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    scenes = [(r["preset"], r["scene_id"], r["planner"]) for r in rows if r["set"] == "scenes"]
    # The NMPC runs on the two scenes under the paper preset only.
    assert scenes == [(p, s, q) for p in ("paper", "printed-values")
                      for s in ("program_scene_1", "program_scene_2") for q in PLANNERS
                      if q != "nmpc" or p == "paper"]
    population = [(r["preset"], r["scene_id"], r["planner"]) for r in rows
                  if r["set"] == "population"]
    assert population == [(p, f"program_s2023_{i}", q) for p in ("paper", "printed-values")
                          for i in range(2) for q in ("dwa", "edwa", "edwa-error")]
    assert all(int(r["steps"]) <= 25 for r in rows)
    table1 = list(csv.DictReader(open(tmp_path / "table1.csv")))
    assert {"preset", "omega_std", "paper_omega_std", "steps", "paper_running_time"} <= set(table1[0])
    table2 = list(csv.DictReader(open(tmp_path / "table2.csv")))
    assert {"omega_changes", "omega_changes_eye", "v_changes", "v_changes_eye"} <= set(table2[0])
    claims = list(csv.DictReader(open(tmp_path / "claims.csv")))
    assert {(c["preset"], c["planner"]) for c in claims} == {
        (p, q) for p in ("paper", "printed-values") for q in ("edwa", "edwa-error")}
    assert {"n_pairs", "wilcoxon_p", "sign_p", "rank_biserial", "verdict"} <= set(claims[0])
    # 2 scenes cannot give 6 non-zero pairs: every claim is "not testable", and says so.
    assert {c["verdict"] for c in claims} == {"not testable"}
    assert "not testable" in out and "pairs" in out
    markdown = (tmp_path / "results.md").read_text()
    assert "| scene | planner |" in markdown and "σ(ω) paper" in markdown
    recorded = json.loads((tmp_path / "config.json").read_text())
    assert recorded["presets"] == ["paper", "printed-values"]
    assert recorded["planners"]["paper/edwa"] == resolve_config("edwa", preset="paper")
    assert recorded["planners"]["printed-values/dwa"] == resolve_config("dwa",
                                                                        preset="printed-values")


def test_population_claims_from_hand_made_rows():
    from comparisons.paper import population_claims

    # EDWA's σ(ω) is lower on 7 of 8 scenes where both reach the goal, higher on one; a
    # ninth scene where EDWA collides is left out of the pairs.
    rows = []
    for i in range(9):
        base = {"preset": "paper", "set": "population", "scene_id": f"s{i}", "steps": 100,
                "omega_changes": 5, "omega_changes_eye": 5, "v_changes": 5, "v_changes_eye": 5}
        rows.append({**base, "planner": "dwa", "outcome": "goal", "omega_std": 0.2})
        rows.append({**base, "planner": "edwa", "outcome": "goal" if i < 8 else "collision",
                     "omega_std": 0.1 + 0.01 * i if i != 7 else 0.201})
    claims = {c["metric"]: c for c in population_claims(rows, ("paper",), ("dwa", "edwa"))}
    sigma = claims["omega_std"]
    assert sigma["n_pairs"] == 8
    # Wilcoxon, 8 pairs, the one positive difference (+0.001) the smallest: W+ = 1, exact
    # two-sided p = 2·P(W ≤ 1) = 2·2/256; the sign test: 1 of 8 positive, p = 2·9/256.
    assert sigma["wilcoxon_p"] == pytest.approx(4 / 256)
    assert sigma["sign_p"] == pytest.approx(2 * 9 / 256)
    assert sigma["verdict"] == "holds" and sigma["wilcoxon_p"] < 0.05
    assert claims["steps"]["verdict"] == "not testable"          # every difference is zero
def test_console_script_paper_runs(tmp_path):
    exe = shutil.which("edwa-opt")
    if exe is None:
        pytest.skip("the edwa-opt console script is not installed (pip install -e .)")
    proc = subprocess.run([exe, "paper", "--max-steps", "10", "--no-figures",
                           "--no-progress", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "σ(ω) paper" in proc.stdout and "ω changes paper" in proc.stdout
    assert (tmp_path / "table2.csv").exists() and not (tmp_path / FIGURES[0]).exists()


def _row(scene, planner, omega_std, steps, outcome="goal", wc=3, vc=2):
    return {"scene_id": scene, "planner": planner, "outcome": outcome, "omega_std": omega_std,
            "steps": steps, "omega_changes": wc, "v_changes": vc}


def test_xi_and_claims_are_computed_from_our_rows():
    rows = [_row("paper_scene_1", "dwa", 0.2, 300, wc=5, vc=4),
            _row("paper_scene_1", "edwa", 0.15, 330, wc=5, vc=6),
            _row("paper_scene_1", "nmpc", 0.25, 280),
            _row("paper_scene_2", "dwa", 0.0, 100), _row("paper_scene_2", "edwa", 0.1, 120,
                                                          outcome="collision"),
            _row("paper_scene_2", "nmpc", 0.1, 120)]
    t1, t_xi, t2, claims = paper_tables(rows, ("dwa", "edwa", "nmpc"),
                                        ("paper_scene_1", "paper_scene_2"), "dwa")
    xi = {(r["scene"], r["planner"]): r for r in t_xi.rows}
    assert xi[("paper_scene_1", "edwa")]["xi"] == pytest.approx(0.25)
    assert xi[("paper_scene_1", "nmpc")]["xi"] == pytest.approx(-0.25)
    assert xi[("paper_scene_1", "edwa")]["time_increase"] == pytest.approx(0.1)
    assert xi[("paper_scene_1", "edwa")]["paper_xi"] == 0.317
    assert xi[("paper_scene_1", "nmpc")]["paper_xi"] is None
    assert math.isnan(xi[("paper_scene_2", "edwa")]["xi"])      # σ1 = 0: ξ undefined
    scene1 = [r["ours"] for r in claims.rows if r["scene"] == "paper_scene_1"]
    # σ lower, more steps, ω changes equal (not fewer), v changes more.
    assert scene1 == ["holds", "holds", "does not hold", "does not hold"]
    scene2 = [r["ours"] for r in claims.rows if r["scene"] == "paper_scene_2"]
    assert all(v.startswith("— (outcomes edwa collision") for v in scene2)
    assert {r["paper_omega_std"] for r in t1.rows if r["planner"] == "nmpc"} == {None}
    assert [r["paper_v_changes"] for r in t2.rows if r["planner"] == "dwa"] == [6, 5]


def test_every_edwa_reading_is_checked_against_the_paper_claims():
    rows = [_row("paper_scene_1", "dwa", 0.2, 300, wc=5, vc=4),
            _row("paper_scene_1", "edwa", 0.15, 330, wc=5, vc=6),
            _row("paper_scene_1", "edwa-error", 0.25, 280, wc=3, vc=3),
            _row("paper_scene_1", "nmpc", 0.25, 280)]
    t1, t_xi, t2, claims = paper_tables(rows, ("dwa", "edwa", "edwa-error", "nmpc"),
                                        ("paper_scene_1",), "dwa")
    ours = {}
    for r in claims.rows:
        ours.setdefault(r["claim"].split(" ")[0].rstrip("'s"), []).append(r["ours"])
    # nmpc is not the paper's EDWA (not DWA's window search): no claims for it.
    assert set(ours) == {"edwa", "edwa-error"}
    assert ours["edwa-error"] == ["does not hold", "does not hold", "holds", "holds"]
    # The paper's EDWA numbers stand beside both readings.
    paper = {r["planner"]: r["paper_omega_std"] for r in t1.rows}
    assert paper["edwa-error"] == paper["edwa"] == 0.0767
    assert {r["planner"]: r["paper_xi"] for r in t_xi.rows}["edwa-error"] == 0.317


@pytest.mark.parametrize("changes, match", [
    (dict(scenes=("paper_scene_7",)), "unknown fixture"),
    (dict(planners=()), "planners must be a non-empty list"),
    (dict(baseline="edwa"), "baseline must be one of"),
    (dict(max_steps=0), "max_steps must be an integer >= 1"),
])
def test_invalid_paper_configuration(changes, match):
    with pytest.raises((ConfigurationError, KeyError), match=match):
        PaperConfig(**{"planners": ("goal-seeking",), **changes})


def test_bars_of_episodes_that_missed_the_goal_are_labelled_with_their_outcome():
    from comparisons.figures import bar_chart_figure

    rows = [{"planner": "dwa", "scenario": "paper_scene_1", "outcome": "goal", "steps": 220},
            {"planner": "edwa", "scenario": "paper_scene_1", "outcome": "timeout", "steps": 1500}]
    fig = bar_chart_figure(rows, ("dwa", "edwa"), ("paper_scene_1",),
                           (("steps", "running_time", "running time (steps)"),), "t")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == ["timeout"]


def test_the_nmpc_runs_under_the_paper_preset_or_the_only_one():
    from comparisons.paper import paper_tasks

    assert PaperConfig().nmpc_presets == ("paper",)
    only = PaperConfig(presets=("printed-values",), n_scenes=1)
    assert only.nmpc_presets == ("printed-values",)
    tasks = paper_tasks(only)
    assert {(t.preset, t.planner) for t in tasks if t.planner == "nmpc"} == {
        ("printed-values", "nmpc")}
    assert [t.scene_id for t in tasks if t.columns[1] == ("set", "population")] == \
        ["program_s2023_0"] * 3
    with pytest.raises(Exception, match="preset"):
        PaperConfig(presets=("nope",))
