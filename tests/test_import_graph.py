"""The import graph of the project's modules, read from their top-level import statements.

Imports point down (comparisons -> edwa_opt -> formulations), and the planner registry has no
import circle: the registry imports the built-in specs (data), the planners never import the
registry at module level.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("formulations", "edwa_opt", "comparisons")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _top_level_imports(name: str, path: Path, known) -> set[str]:
    """Project modules imported when ``name`` is imported (module level only, not inside
    functions, which import lazily by design)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return out


def _graph():
    modules = _modules()
    return {name: _top_level_imports(name, path, modules) for name, path in modules.items()}


def _cycles_through(graph, start):
    """Whether ``start`` can reach itself."""
    seen, stack = set(), list(graph.get(start, ()))
    while stack:
        node = stack.pop()
        if node == start:
            return True
        if node not in seen:
            seen.add(node)
            stack.extend(graph.get(node, ()))
    return False


@pytest.mark.parametrize("module", ["edwa_opt.registry", "edwa_opt.planners",
                                    "edwa_opt.planners.builtin", "edwa_opt.planner_spec",
                                    "edwa_opt.presets", "edwa_opt.robot", "edwa_opt.config_io",
                                    "formulations.checks", "formulations.nmpc_spec"])
def test_configuration_modules_are_on_no_import_cycle(module):
    assert not _cycles_through(_graph(), module)


def test_no_planner_module_imports_the_registry_even_lazily():
    """The old circle: the registry imported the planners lazily, and they imported it."""
    for name, path in _modules().items():
        if name.startswith("edwa_opt.planners"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom):
                    assert "registry" not in (node.module or ""), name
                if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == \
                        "import_module":
                    pytest.fail(f"{name} imports a module by name")


def test_imports_point_down_the_layers():
    rank = {"formulations": 0, "edwa_opt": 1, "comparisons": 2}
    bad = [(a, b) for a, targets in _graph().items() for b in targets
           if rank[b.split(".")[0]] > rank[a.split(".")[0]]]
    assert bad == []


def test_the_cycle_check_sees_a_cycle():
    assert _cycles_through({"a": {"b"}, "b": {"a"}}, "a")
    assert not _cycles_through({"a": {"b"}, "b": set()}, "a")


@pytest.mark.parametrize("first", ["edwa_opt.planners", "edwa_opt.registry", "edwa_opt.presets",
                                   "edwa_opt.robot", "edwa_opt.planners.nmpc",
                                   "formulations.search"])
def test_each_module_imports_first_in_a_fresh_interpreter(first):
    code = f"import {first}, edwa_opt; print(len(edwa_opt.available_planners()))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout
    assert int(out) >= 7
