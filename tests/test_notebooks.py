"""The teaching notebooks: stored without outputs, built by their script, importing only the
public API, and executed top to bottom (a failing cell fails the test).

The notebooks run in a ``python3`` kernel started with *this* interpreter: a kernel spec named
``python3`` pointing at ``sys.executable`` is put first on ``JUPYTER_PATH`` for the run, so the
test uses the environment it runs in (a fresh venv with ``pip install -e ".[test]"`` needs no
``ipykernel install``), whatever other ``python3`` kernel specs the machine has.
"""

from __future__ import annotations

import ast
import importlib
import json
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"


def _builder():
    sys.path.insert(0, str(NOTEBOOK_DIR))
    try:
        return importlib.import_module("build_notebooks")
    finally:
        sys.path.remove(str(NOTEBOOK_DIR))


BUILDER = _builder()
NOTEBOOKS = tuple(BUILDER.NOTEBOOKS)

# What a cell may import. Project modules are the public API: the top-level edwa_opt package,
# its plotting modules, the formulations that the notebooks show the mathematics of, and the
# comparisons' public modules; names imported from them must be public (in ``__all__`` when the
# module has one). No matplotlib: every figure comes from the library.
ALLOWED_MODULES = {
    "math", "time", "tempfile", "pathlib", "collections", "numpy",
    "edwa_opt", "edwa_opt.plotting", "edwa_opt.teaching_plots",
    "formulations.costs", "formulations.dynamics", "formulations.geometry",
    "formulations.window", "formulations.search", "formulations.nmpc",
    "comparisons.paper", "comparisons.sweep", "comparisons.stats", "comparisons.figures",
    "comparisons.tables", "comparisons.bench_nmpc", "comparisons.sweep_plots",
}
PROJECT = ("edwa_opt", "formulations", "comparisons")


def _load(name: str):
    return nbformat.read(NOTEBOOK_DIR / name, as_version=4)


def _code(source: str) -> str:
    """A cell's Python, without IPython line magics (``%matplotlib inline``)."""
    return "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("%"))


def _imports(source: str):
    """(module, name or None) for every import statement of a cell."""
    for node in ast.walk(ast.parse(_code(source))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                yield "." * node.level + (node.module or ""), None
            for alias in node.names:
                yield node.module, alias.name


def _import_problems(source: str) -> list[str]:
    problems = []
    for module, name in _imports(source):
        if module not in ALLOWED_MODULES:
            problems.append(f"imports from {module!r}, which is not in the allowed public API")
            continue
        if name is None or not module.startswith(PROJECT):
            continue
        if name == "*" or name.startswith("_"):
            problems.append(f"imports the private or wildcard name {module}.{name}")
            continue
        if f"{module}.{name}" in ALLOWED_MODULES:  # a public submodule
            continue
        public = getattr(importlib.import_module(module), "__all__", None)
        if public is not None and name not in public:
            problems.append(f"imports {module}.{name}, which is not in {module}.__all__")
    return problems


@pytest.fixture(scope="module")
def python3_kernel(tmp_path_factory):
    """A ``python3`` kernel spec that runs this interpreter, first on JUPYTER_PATH."""
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (edwa-opt tests)", "language": "python"}))
    with pytest.MonkeyPatch.context() as mp:
        import os

        mp.setenv("JUPYTER_PATH", os.pathsep.join(
            [str(root)] + [p for p in os.environ.get("JUPYTER_PATH", "").split(os.pathsep) if p]))
        mp.setenv("MPLBACKEND", "Agg")
        mp.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")
        yield "python3"


def test_every_notebook_is_present():
    found = sorted(p.name for p in NOTEBOOK_DIR.glob("*.ipynb"))
    assert found == sorted(NOTEBOOKS)
    assert set(NOTEBOOKS) == {"01_dynamic_window.ipynb", "02_edwa_cost.ipynb",
                              "03_nmpc.ipynb", "04_comparison.ipynb"}


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_stored_without_outputs(name):
    nb = _load(name)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{name} cell {i} has stored outputs"
            assert cell.execution_count is None, f"{name} cell {i} has an execution count"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_built_by_the_script(name):
    """The stored notebook is exactly what ``notebooks/build_notebooks.py`` writes."""
    built = BUILDER.build(BUILDER.NOTEBOOKS[name])
    stored = _load(name)
    assert [(c.cell_type, c.source) for c in stored.cells] == \
        [(c.cell_type, c.source) for c in built.cells], \
        f"{name} differs from its cells module: run python notebooks/build_notebooks.py"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_opens_with_what_it_teaches_and_its_equations(name):
    first = _load(name).cells[0]
    assert first.cell_type == "markdown"
    assert "What this notebook teaches" in first.source
    assert "eq." in first.source


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_cells_import_only_the_public_api(name):
    problems = []
    for i, cell in enumerate(_load(name).cells):
        if cell.cell_type != "code":
            continue
        assert not any(line.lstrip().startswith("!") for line in cell.source.splitlines()), \
            f"{name} cell {i} runs a shell command"
        problems += [f"cell {i}: {p}" for p in _import_problems(cell.source)]
    assert not problems, f"{name}: " + "; ".join(problems)


@pytest.mark.parametrize("source, message", [
    ("import matplotlib.pyplot as plt", "'matplotlib.pyplot', which is not"),
    ("from edwa_opt.simulator import simulate", "'edwa_opt.simulator', which is not"),
    ("from formulations.costs import _smooth_abs", "private or wildcard"),
    ("from edwa_opt import plotting, nonexistent_name", "not in edwa_opt.__all__"),
    ("from . import x", "'.', which is not"),
])
def test_the_import_check_rejects(source, message):
    problems = _import_problems(source)
    assert any(message in p for p in problems), problems


def test_the_import_check_accepts_the_public_api():
    ok = ("%matplotlib inline\nimport numpy as np\nfrom edwa_opt import teaching_plots as tp\n"
          "from edwa_opt import make_planner\nfrom formulations.costs import normalise")
    assert _import_problems(ok) == []


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_runs_top_to_bottom(name, python3_kernel, tmp_path):
    nb = _load(name)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name=python3_kernel,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError naming the failing cell
    images = sum("image/png" in out.get("data", {})
                 for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs)
    assert images >= 1, f"{name} drew no figure"
    errors = [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs
              if out.get("output_type") == "error"]
    assert not errors


def test_the_kernel_runs_this_interpreter(python3_kernel, tmp_path):
    from nbformat.v4 import new_code_cell, new_notebook

    nb = new_notebook(cells=[new_code_cell("import sys; print(sys.executable)")])
    nbclient.NotebookClient(nb, timeout=60, kernel_name=python3_kernel,
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    printed = nb.cells[0].outputs[0]["text"].strip()
    # Not resolved: a venv's python is a symlink to the base interpreter, which has other
    # packages; the kernel must start through the venv's own path.
    assert printed == sys.executable
