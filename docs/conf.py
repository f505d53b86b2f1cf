"""Sphinx configuration of the edwa-opt documentation.

Build (warnings are errors, as in CI)::

    pip install -e ".[docs]"
    sphinx-build -W --keep-going -b html docs docs/_build/html

The preset, planner-option and scenario-field tables are generated from the library at build
time (``_ext/edwa_docs.py``); the notebooks are copied from ``notebooks/`` and rendered
without being executed (the test suite executes them).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(ROOT), str(HERE / "_ext")]

project = "edwa-opt"
author = "edwa-opt contributors"
copyright = "2026, edwa-opt contributors"
release = version = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "edwa_docs",
]

# -- the notebooks: copied in (Sphinx reads only its source tree), never executed ------------
NOTEBOOKS = HERE / "notebooks"
NOTEBOOKS.mkdir(exist_ok=True)
for _nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
    _dest = NOTEBOOKS / _nb.name
    if not _dest.exists() or _dest.read_bytes() != _nb.read_bytes():
        shutil.copyfile(_nb, _dest)
nb_execution_mode = "off"
myst_enable_extensions = ["dollarmath", "amsmath"]

source_suffix = {".rst": "restructuredtext", ".ipynb": "myst-nb", ".md": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints"]
templates_path = ["_templates"]

# -- API reference --------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
# Each object is documented once, on its defining module's page: re-exports in __all__
# (edwa_opt's top level, edwa_opt.navigation, registry's PlannerSpec) are not repeated.
autodoc_default_options = {"members": True, "show-inheritance": True,
                           "ignore-module-all": True}
autodoc_typehints = "none"          # the numpydoc Parameters sections state the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autosummary lists members; no stub warnings
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = "edwa-opt"
html_theme_options = {"navigation_depth": 2, "show_toc_level": 2}
html_static_path: list[str] = []
