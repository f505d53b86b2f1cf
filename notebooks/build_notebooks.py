"""Write the teaching notebooks of this folder from the cell texts below (stored without outputs).

Run ``python notebooks/build_notebooks.py`` after editing a cell here; the notebooks are never
edited by hand, so that the test suite (``tests/test_notebooks.py``) checks exactly what this
script writes. Every figure a cell shows comes from the library (``edwa_opt.plotting``,
``edwa_opt.teaching_plots``, ``comparisons.figures``); cells hold no plotting or mathematics.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from cells_01_dynamic_window import CELLS as NB1  # noqa: E402
from cells_02_edwa_cost import CELLS as NB2  # noqa: E402
from cells_03_nmpc import CELLS as NB3  # noqa: E402
from cells_04_comparison import CELLS as NB4  # noqa: E402

NOTEBOOKS = {
    "01_dynamic_window.ipynb": NB1,
    "02_edwa_cost.ipynb": NB2,
    "03_nmpc.ipynb": NB3,
    "04_comparison.ipynb": NB4,
}

KERNEL = {"display_name": "Python 3", "language": "python", "name": "python3"}


def build(cells) -> nbformat.NotebookNode:
    """A notebook from ``[("md" | "code", text), ...]``, without outputs."""
    nb = new_notebook(metadata={"kernelspec": KERNEL,
                                "language_info": {"name": "python"}})
    for kind, text in cells:
        text = text.strip("\n")
        if kind == "md":
            nb.cells.append(new_markdown_cell(text))
        elif kind == "code":
            nb.cells.append(new_code_cell(text))
        else:
            raise ValueError(f"cell kind must be 'md' or 'code', got {kind!r}")
    for i, cell in enumerate(nb.cells):  # stable ids: rebuilding gives the same file
        cell["id"] = f"cell-{i:02d}"
    nbformat.validate(nb)
    return nb


def main(out: Path = HERE) -> list[Path]:
    written = []
    for name, cells in NOTEBOOKS.items():
        path = out / name
        nbformat.write(build(cells), path)
        written.append(path)
    return written


if __name__ == "__main__":
    for p in main():
        print(p)
