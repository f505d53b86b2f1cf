"""The navigation subpackage: its modules import one another in one direction only (no import
circle, no late imports), and its public names are importable from it and from edwa_opt."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import edwa_opt
import edwa_opt.navigation as navigation

PACKAGE = Path(navigation.__file__).parent


def _sibling_imports(path: Path) -> tuple[set[str], list[int]]:
    """Sibling modules ``path`` imports at top level, and the lines of imports inside
    functions (late imports, the usual way round an import circle)."""
    tree = ast.parse(path.read_text())
    top = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                top.add(node.module.split(".")[0])
            else:
                top.update(alias.name for alias in node.names)
    late = [node.lineno for fn in ast.walk(tree)
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
            for node in ast.walk(fn) if isinstance(node, (ast.Import, ast.ImportFrom))
            and (node.level > 0 or (node.module or "").startswith("edwa_opt"))]
    return top, late


def test_the_modules_import_each_other_without_a_circle_or_a_late_import():
    graph = {}
    for path in PACKAGE.glob("*.py"):
        if path.name == "__init__.py":
            continue
        top, late = _sibling_imports(path)
        assert late == [], f"{path.name} imports inside a function at lines {late}"
        graph[path.stem] = top
    assert set().union(*graph.values()) <= set(graph)
    order, done = [], set()
    while len(done) < len(graph):  # Kahn: each round takes the modules whose imports are done
        ready = sorted(m for m in graph if m not in done and graph[m] <= done)
        assert ready, f"import circle among {sorted(set(graph) - done)}"
        order += ready
        done |= set(ready)
    assert order.index("occupancy") < order.index("sensor") < order.index("experiment") \
        < order.index("fixtures") < order.index("episode")


def test_public_names_come_from_the_subpackage_and_from_edwa_opt():
    for name in navigation.__all__:
        assert getattr(navigation, name) is not None
    for name in edwa_opt._NAVIGATION_NAMES:
        assert getattr(edwa_opt, name) is getattr(navigation, name)
        assert name in edwa_opt.__all__ and name in dir(edwa_opt)


def test_importing_edwa_opt_loads_navigation_only_when_a_name_is_used():
    code = ("import sys, edwa_opt\n"
            "assert 'edwa_opt.navigation' not in sys.modules\n"
            "from edwa_opt import navigate\n"
            "assert navigate.__module__ == 'edwa_opt.navigation.episode'\n")
    subprocess.run([sys.executable, "-c", code], check=True)
