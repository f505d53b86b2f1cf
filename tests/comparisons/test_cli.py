"""The edwa-opt command line: help, working defaults, outputs, and one-line errors."""

from __future__ import annotations

import csv
import json
import re
import shutil
import subprocess

import pytest

from comparisons.cli import main, parse_options
from edwa_opt.errors import ConfigurationError
from edwa_opt.fixtures import get_fixture
from edwa_opt.registry import resolve_config
from edwa_opt.scenario import save_scenario


def run_cli(args, capsys):
    """Exit status, stdout and stderr of ``main(args)`` (argparse errors exit via SystemExit)."""
    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command", ["paper", "run", "sweep", "cylinders", "bench", "list"])
def test_every_subcommand_has_help(command, capsys):
    code, out, _ = run_cli([command, "--help"], capsys)
    assert code == 0 and f"usage: edwa-opt {command}" in out


def _bad_files(tmp_path):
    garbage = tmp_path / "garbage.toml"
    garbage.write_text("bounds = [0, 10\n")
    missing_field = tmp_path / "missing.json"
    missing_field.write_text(json.dumps({"name": "x", "bounds": [0, 10, 0, 10]}))
    bad_value = tmp_path / "bad_value.json"
    data = get_fixture("classic").to_dict()
    data["goal_tolerance"] = -1
    bad_value.write_text(json.dumps(data))
    return {"garbage": garbage, "missing": missing_field, "bad_value": bad_value,
            "absent": tmp_path / "absent.toml", "suffix": tmp_path / "scene.yaml"}


BAD_ARGUMENTS = [
    (["run", "--planner", "dwaa", "--no-plots"], "unknown planner 'dwaa'"),
    (["run", "--planner", "goal-seeking", "--scenario", "paper_scene_3"],
     "unknown fixture 'paper_scene_3'. Did you mean"),
    (["run", "--planner", "goal-seeking", "--scenario", "{garbage}"], "not valid TOML"),
    (["run", "--planner", "goal-seeking", "--scenario", "{missing}"], "missing field"),
    (["run", "--planner", "goal-seeking", "--scenario", "{bad_value}"], "goal_tolerance"),
    (["run", "--planner", "goal-seeking", "--scenario", "{absent}"], "cannot read"),
    (["run", "--planner", "goal-seeking", "--scenario", "{suffix}"], "must end in .toml"),
    (["run", "--planner", "goal-seeking", "--set", "k_v=-1", "--no-plots"], "k_v must be in"),
    (["run", "--planner", "goal-seeking", "--set", "gain", "--no-plots"], "--set expects"),
    (["sweep", "-K", "-3"], "-K/--n-scenes: expected an integer >= 1, got -3"),
    (["sweep", "-K", "three"], "expected an integer >= 1, got 'three'"),
    (["sweep", "--planners", "goal-seeking,nope"], "unknown planner 'nope'"),
    (["sweep", "--planners", "goal-seeking", "--densities", "4,0"], "expected an integer >= 1"),
    (["sweep", "--planners", "goal-seeking", "--motions", "flying"], "motions must be among"),
    (["sweep", "--planners", "goal-seeking", "--workers", "0"], "--workers"),
    (["sweep", "--planners", "goal-seeking", "--compare", "goal-seeking:dwa"],
     "planner 'dwa' is not in the sweep"),
    (["sweep", "--planners", "goal-seeking", "--compare", "goal-seeking"], "PLANNER:BASELINE"),
    (["paper", "--planners", "goal-seeking", "--scenes", "nowhere"], "unknown fixture 'nowhere'"),
    (["paper", "--planners", "goal-seeking", "--set", "nmpc.dv=0.1"], "is not being run"),
    (["cylinders", "--modes", "flying"], "modes must be among"),
    (["cylinders", "-K", "0"], "-K/--n-fields: expected an integer >= 1, got 0"),
    (["cylinders", "--reverse-speed", "-1"], "reverse_speed must be"),
    (["cylinders", "--planners", "dwa", "--set", "nmpc.dv=0.1"], "is not being run"),
    (["frobnicate"], "invalid choice"),
]


@pytest.mark.parametrize("args, message", BAD_ARGUMENTS, ids=lambda v: " ".join(v)
                         if isinstance(v, list) else None)
def test_bad_arguments_exit_nonzero_with_one_line(args, message, tmp_path, capsys):
    files = _bad_files(tmp_path)
    args = [a.format(**files) for a in args] + ["--out", str(tmp_path / "out")] \
        if args[0] != "frobnicate" else args
    code, out, err = run_cli(args, capsys)
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert message in err
    assert err.startswith("edwa-opt")


def test_console_script_reports_errors_in_one_line(tmp_path):
    exe = shutil.which("edwa-opt")
    if exe is None:
        pytest.skip("the edwa-opt console script is not installed (pip install -e .)")
    proc = subprocess.run([exe, "run", "--planner", "goal-seeking", "--scenario", "paper_scene_9",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert lines[0].startswith("edwa-opt run: error: unknown fixture 'paper_scene_9'.")
    assert "Valid fixtures: " in lines[0] and "paper_scene_1" in lines[0]


def test_run_prints_metrics_and_writes_plot_and_gif(tmp_path, capsys):
    scene = save_scenario(get_fixture("classic").replace(name="mine"), tmp_path / "mine.toml")
    code, out, _ = run_cli(["run", "--planner", "goal-seeking", "--scenario", str(scene),
                            "--max-steps", "40", "--frames", "5", "--out", str(tmp_path)], capsys)
    assert code == 0
    lines = {line.split()[0]: line.split()[1] for line in out.splitlines() if line.strip()}
    assert lines["scenario"] == "mine" and lines["planner"] == "goal-seeking"
    assert lines["outcome"] in ("goal", "collision", "timeout")
    assert int(lines["steps"]) <= 40 and "omega_std" in lines
    assert (tmp_path / "mine_goal-seeking.png").stat().st_size > 0
    assert (tmp_path / "mine_goal-seeking.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    recorded = json.loads((tmp_path / "config.json").read_text())
    assert recorded == {"preset": "robust",               # the library default
                        "planners": {"goal-seeking": resolve_config("goal-seeking")}}


def test_sweep_command_prints_the_summary(tmp_path, capsys):
    code, out, _ = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--max-steps", "30", "--no-progress", "--out", str(tmp_path)], capsys)
    assert code == 0
    assert "Outcomes (all scenes)" in out and "ran 2 episodes, skipped 0" in out
    code, out, _ = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--max-steps", "30", "--no-progress", "--out", str(tmp_path)], capsys)
    assert "ran 0 episodes, skipped 2" in out
    recorded = json.loads((tmp_path / "config.json").read_text())
    assert recorded["planners"]["goal-seeking"] == resolve_config("goal-seeking")


def test_cylinders_command_prints_the_summary_and_writes_the_rows(tmp_path, capsys):
    code, out, _ = run_cli(["cylinders", "--planners", "goal-seeking", "-K", "1", "--modes",
                            "bare", "--no-progress", "--out", str(tmp_path)], capsys)
    assert code == 0
    assert "Cylinder fields, seeds 0-0 (robust)" in out and "ran 1 episodes" in out
    with open(tmp_path / "cylinder_episodes.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    assert (row["planner"], row["mode"], row["seed"]) == ("goal-seeking", "bare", "0")
    assert "goal-seeking" in (tmp_path / "cylinder_summary.md").read_text()


def test_interrupt_exits_130_with_a_resume_hint(tmp_path, capsys, monkeypatch):
    import comparisons.sweep as sweep

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_tasks", interrupted)
    code, _, err = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--out", str(tmp_path)], capsys)
    assert code == 130 and "rerun the same command to resume" in err


def test_list_names_planners_and_fixtures(capsys):
    code, out, _ = run_cli(["list"], capsys)
    assert code == 0 and "goal-seeking" in out and "paper_scene_1" in out


def test_list_options_prints_every_option_of_one_planner(capsys):
    from edwa_opt.registry import planner_spec

    code, out, _ = run_cli(["list", "--options", "nmpc"], capsys)
    assert code == 0
    listed = [line.split()[0] for line in out.splitlines()
              if line.startswith("  ") and not line.startswith("      ")]
    assert tuple(listed) == planner_spec("nmpc").option_names()
    assert re.search(r"\n  solver +str  default 'fatrop'  \(one of \('ipopt', 'fatrop', "
                     r"'sqpmethod'\)\)\n", out)
    assert "default 'dh'" in out  # the nmpc spec's own heading term over the preset's
    code, _, err = run_cli(["list", "--options", "nmcp"], capsys)
    assert code == 2 and "unknown planner 'nmcp'. Did you mean 'nmpc'?" in err
    code, _, err = run_cli(["list", "--options", "dwa", "--preset", "papr"], capsys)
    assert code == 2 and "unknown preset 'papr'" in err


def test_parse_options():
    assert parse_options(["dwa.dv=0.05", "dwa.reading=error", "edwa.n=3"], ("dwa", "edwa")) == \
        {"dwa": {"dv": 0.05, "reading": "error"}, "edwa": {"n": 3}}
    assert parse_options(["dv=0.1"], ("dwa",), allow_bare=True) == {"dwa": {"dv": 0.1}}
    with pytest.raises(ConfigurationError, match="name the planner"):
        parse_options(["dv=0.1"], ("dwa", "edwa"))


def test_bench_merges_the_benchmarks_into_one_table(tmp_path, capsys, monkeypatch):
    import sys
    import types

    import comparisons.cli as cli

    calls = []
    window = types.ModuleType("fake_bench_window")
    window.run = lambda quick=False: calls.append(("window", quick)) or [
        {"case": "closed loop", "planner": "dwa", "median_ms": 0.5, "p95_ms": 0.9}]
    nmpc = types.ModuleType("fake_bench_nmpc")
    nmpc.run = lambda quick=False: calls.append(("nmpc", quick)) or [
        {"case": "closed_loop", "planner": "nmpc", "solver": "fatrop", "median_ms": 2.0}]
    monkeypatch.setitem(sys.modules, "fake_bench_window", window)
    monkeypatch.setitem(sys.modules, "fake_bench_nmpc", nmpc)
    monkeypatch.setattr(cli, "BENCH_MODULES",
                        ("fake_bench_window", "fake_bench_nmpc", "fake_bench_absent"))
    code, out, _ = run_cli(["bench", "--quick", "--out", str(tmp_path)], capsys)
    assert code == 0 and calls == [("window", True), ("nmpc", True)]
    assert "not installed: fake_bench_absent" in out
    rows = list(__import__("csv").DictReader(open(tmp_path / "bench.csv")))
    assert [(r["benchmark"], r["planner"], r["median_ms"]) for r in rows] == [
        ("fake_bench_window", "dwa", "0.5"), ("fake_bench_nmpc", "nmpc", "2.0")]
    assert rows[0]["solver"] == "" and (tmp_path / "bench.md").exists()


def test_scheduler_without_dask_installed_gives_an_install_hint(tmp_path, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)   # import distributed -> ImportError
    code, _, err = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--scheduler", "tcp://127.0.0.1:8786", "--out", str(tmp_path)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "pip install 'edwa-opt[dask]'" in err


# -- widths and the paper verdict ------------------------------------------------------------
def test_paper_output_fits_100_columns_and_ends_with_a_verdict(tmp_path, capsys):
    args = ["paper", "--planners", "dwa,edwa-error,goal-seeking", "--no-figures", "--no-progress",
            "-K", "2", "--max-steps", "80", "--out", str(tmp_path)]
    code, out, _ = run_cli(args, capsys)
    assert code == 0
    lines = out.rstrip("\n").splitlines()
    assert max(len(line) for line in lines) <= 100
    assert lines[-1].startswith("verdict: ") and "episodes reached the goal" in lines[-1]
    assert "--wide shows every column" in out              # something was hidden, and said so
    code, wide, _ = run_cli(args + ["--wide"], capsys)
    assert code == 0 and max(len(line) for line in wide.splitlines()) > 100
    assert "compute p95 ms" in wide and "--wide shows" not in wide and "(hidden: " not in wide


def test_table_hides_detail_columns_first_then_from_the_right():
    from comparisons.tables import Column, Table

    cols = (Column("a", "first"), Column("b", "b" * 30), Column("c", "c" * 30, detail=True),
            Column("d", "d" * 30))
    table = Table("T " * 80, cols, ({"a": "x", "b": 1, "c": 2, "d": 3},))
    text = table.to_text(70)
    assert all(len(line) <= 70 for line in text.splitlines())
    header = next(line for line in text.splitlines() if line.startswith("first"))
    assert "b" * 30 in header and "d" * 30 in header and "c" * 30 not in header
    narrow = table.to_text(40)
    narrow_header = next(line for line in narrow.splitlines() if line.startswith("first"))
    assert "d" * 30 not in narrow_header and "b" * 30 in narrow_header
    assert f"(hidden: {'c' * 30}, {'d' * 30};" in narrow.replace("\n", " ")
    assert all(len(line) <= 40 for line in narrow.splitlines())
    assert table.to_text(None).splitlines()[0] == "T " * 80  # unwrapped, every column
    assert "c" * 30 in table.to_text(None)
# -- issue 15: bad input where it enters ------------------------------------------------------

def test_unknown_top_level_option_names_it_with_the_usage(capsys):
    code, _, err = run_cli(["--bogus"], capsys)
    assert code == 2 and "Traceback" not in err
    assert err.startswith("usage: edwa-opt") and "COMMAND" in err.splitlines()[0]
    assert err.strip().splitlines()[-1] == "edwa-opt: error: unrecognized arguments: --bogus"


def test_missing_command_comes_with_the_usage(capsys):
    code, _, err = run_cli([], capsys)
    assert code == 2 and err.startswith("usage: edwa-opt")
    assert "required: COMMAND" in err


def test_out_below_a_regular_file_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    code, _, err = run_cli(["run", "--planner", "goal-seeking", "--no-plots",
                            "--out", str(blocker / "sub")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "is a regular file, not a directory" in err and "a_file" in err


def test_unwritable_out_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import comparisons.cli as cli

    # root may write anywhere, so the permission is simulated at the one place it is asked
    monkeypatch.setattr(cli.os, "access", lambda path, mode: False)
    code, _, err = run_cli(["sweep", "--out", str(tmp_path / "x")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "is not writable" in err


def test_a_write_failing_after_parsing_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import comparisons.sweep as sweep

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(tmp_path / "episodes.csv"))

    monkeypatch.setattr(sweep, "run_tasks", denied)
    code, _, err = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--out", str(tmp_path)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "cannot write" in err and "episodes.csv" in err and "Permission denied" in err


def test_non_utf8_scenario_file_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "caf\xe9"\nbounds = [0, 10, 0, 10]\n'.encode("latin-1"))
    code, _, err = run_cli(["run", "--planner", "goal-seeking", "--scenario", str(path),
                            "--no-plots", "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "latin1.toml: not UTF-8" in err


def test_non_utf8_episodes_csv_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "episodes.csv").write_bytes(b"scene_id,planner\n\xff\xfe,dwa\n")
    code, _, err = run_cli(["sweep", "--planners", "goal-seeking", "-K", "1", "--densities", "4",
                            "--no-progress", "--out", str(tmp_path)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "episodes.csv: not UTF-8" in err


def test_sweep_with_an_option_fatrop_rejects_exits_2_before_any_episode(tmp_path, capsys):
    code, _, err = run_cli(["sweep", "--planners", "nmpc", "-K", "1", "--densities", "4",
                            "--set", "nmpc.solver_options={'bogus_opt': 1}", "--no-progress",
                            "--out", str(tmp_path)], capsys)
    assert code == 2 and "bogus_opt" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "episodes.csv").exists()
