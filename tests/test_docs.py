"""The documentation builds without a single warning (``sphinx-build -W``), and its generated
tables hold what the library holds."""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _text(path: Path) -> str:
    return html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", path.read_text())))


@pytest.mark.docs
def test_docs_build_without_warnings_and_show_the_library_tables(tmp_path):
    pytest.importorskip("sphinx", reason="the docs extra: pip install -e '.[docs]'")
    out = tmp_path / "html"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                           "html", str(ROOT / "docs"), str(out)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-5000:]
    for page in ("index", "getting_started", "cli", "scenarios", "presets", "planners",
                 "plugins", "dask", "notebooks", "api"):
        assert (out / f"{page}.html").is_file(), page
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert (out / "notebooks" / f"{nb.stem}.html").is_file(), nb.name

    from edwa_opt.option_docs import planner_options
    from edwa_opt.presets import PAPER

    presets = _text(out / "presets.html")
    for path in PAPER.paths():
        assert path in presets, path
    # Sphinx turns straight quotes and apostrophes into typographic ones
    plain = presets.translate(str.maketrans({"“": None, "”": None, "‘": "'", "’": "'"}))
    assert PAPER.reasons["search.dv"].split(":")[0].replace('"', "") in plain
    planners = _text(out / "planners.html")
    for option in planner_options("nmpc-seeded"):
        assert option.name in planners, option.name
    scenarios = _text(out / "scenarios.html")
    for kind in ("StaticObstacle", "LinearObstacle", "BouncingObstacle", "WaypointObstacle",
                 "SuddenObstacle", "Scenario"):
        assert f"Fields of {kind}" in scenarios, kind
    assert (out / "api" / "edwa_opt.registry.html").is_file()
    cli = html.unescape(re.sub(r"<[^>]+>", "", (out / "cli.html").read_text()))
    assert "usage: edwa-opt list [-h] [--options PLANNER]" in " ".join(cli.split())
