"""Planner plugins (entry-point group ``edwa_opt.planners``) in :mod:`edwa_opt.registry`.

Each test writes a real distribution (a ``*.dist-info`` directory with ``entry_points.txt``
and a module) into a temporary directory on ``sys.path``, so ``importlib.metadata`` discovers
it exactly as it discovers an installed package; the registry's discovery state is reset
around each test.
"""

from __future__ import annotations

import importlib
import sys
import textwrap
import warnings

import pytest

from edwa_opt import make_planner, registry, simulate
from edwa_opt.errors import UnknownNameError
from edwa_opt.fixtures import FIXTURES
from edwa_opt.planners.builtin import BUILTIN_SPECS
from edwa_opt.registry import PLUGIN_GROUP, PluginWarning, available_planners, planner_spec

BUILTIN = tuple(spec.name for spec in BUILTIN_SPECS)  # every built-in, whatever their number

# A plugin module: a planner that reuses the built-in goal-seeking class under its own name.
GOOD = '''
from edwa_opt import PlannerSpec

SPEC = PlannerSpec(name="{name}",
                   entry_point="edwa_opt.planners.goal_seeking:GoalSeekingPlanner",
                   config="edwa_opt.planners.goal_seeking:GoalSeekingConfig",
                   description="a plugin for the tests")

def make_spec():
    return SPEC
'''


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """``install(dist, {planner: "module:attr"}, {module: source})``: a distribution on
    ``sys.path``; the registry forgets what it discovered before and after the test."""
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_PENDING", None)
    monkeypatch.syspath_prepend(str(tmp_path))
    added: list[str] = []

    def install(dist: str, entries: dict[str, str], modules: dict[str, str]) -> None:
        info = tmp_path / f"{dist}-0.1.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
        lines = "\n".join(f"{k} = {v}" for k, v in entries.items())
        (info / "entry_points.txt").write_text(f"[{PLUGIN_GROUP}]\n{lines}\n")
        for module, source in modules.items():
            (tmp_path / f"{module}.py").write_text(textwrap.dedent(source))
            added.append(module)
        importlib.invalidate_caches()

    yield install
    for module in added:
        sys.modules.pop(module, None)


def test_a_plugin_appears_builds_and_runs(plugins):
    plugins("good_dist", {"plug-good": "plug_good:SPEC"},
            {"plug_good": GOOD.format(name="plug-good")})
    assert set(available_planners()) == set(BUILTIN) | {"plug-good"}
    planner = make_planner("plug-good", k_v=0.5)          # wrapped like every planner
    assert planner.name == "plug-good+recovery" and planner.config.k_v == 0.5
    log = simulate(planner, FIXTURES["program_scene_1"]())
    assert log.n_steps > 0 and log.planner == "plug-good+recovery"
    assert make_planner("plug-good", recovery=False).name == "plug-good"


def test_a_callable_entry_point_gives_the_spec(plugins):
    plugins("callable_dist", {"plug-good": "plug_call:make_spec"},
            {"plug_call": GOOD.format(name="plug-good")})
    assert planner_spec("plug-good").description == "a plugin for the tests"


def test_plugins_load_lazily_one_name_at_a_time(plugins):
    plugins("lazy_dist", {"plug-a": "plug_a:SPEC", "plug-b": "plug_b:SPEC"},
            {"plug_a": GOOD.format(name="plug-a"), "plug_b": GOOD.format(name="plug-b")})
    make_planner("dwa")
    assert "plug_a" not in sys.modules and "plug_b" not in sys.modules
    make_planner("plug-a")
    assert "plug_a" in sys.modules and "plug_b" not in sys.modules
    assert {"plug-a", "plug-b"} <= set(available_planners())


@pytest.mark.parametrize("entry, source, why", [
    ("plug_bad:SPEC", "raise ImportError('no module named scipy_extra')", "ImportError"),
    ("plug_bad:SPEC", "SPEC = 42", "gives a int, not a PlannerSpec"),
    ("plug_bad:SPEC", GOOD.format(name="another-name"), "its spec 'another-name'"),
    ("plug_bad:SPEC", "from edwa_opt import PlannerSpec\nSPEC = PlannerSpec(name='plug-bad', "
     "entry_point='plug_bad:Missing', config='plug_bad:Missing')", "AttributeError"),
    ("plug_bad:NOPE", GOOD.format(name="plug-bad"), "AttributeError"),
])
def test_a_broken_plugin_warns_with_its_name_and_leaves_the_rest(plugins, entry, source, why):
    plugins("bad_dist", {"plug-bad": entry}, {"plug_bad": source})
    plugins("fine_dist", {"plug-good": "plug_good:SPEC"},
            {"plug_good": GOOD.format(name="plug-good")})
    with pytest.warns(PluginWarning) as caught:
        names = available_planners()
    message = str(caught[0].message)
    assert "'plug-bad'" in message and entry in message and "bad_dist" in message
    assert why in message
    assert set(names) == set(BUILTIN) | {"plug-good"}
    assert make_planner("dwa", recovery=False).name == "dwa"
    with pytest.raises(UnknownNameError, match="unknown planner 'plug-bad'"):
        planner_spec("plug-bad")


def test_a_plugin_cannot_replace_a_built_in(plugins):
    plugins("shadow_dist", {"dwa": "plug_shadow:SPEC"},
            {"plug_shadow": GOOD.format(name="dwa")})
    with pytest.warns(PluginWarning, match="'dwa'.*built-in"):
        available_planners()
    assert planner_spec("dwa").entry_point.endswith("WindowSearchPlanner")


def test_unknown_names_list_the_plugins_too(plugins):
    plugins("good_dist", {"plug-good": "plug_good:SPEC"},
            {"plug_good": GOOD.format(name="plug-good")})
    with pytest.raises(UnknownNameError, match="Did you mean 'plug-good'.*plug-good"):
        planner_spec("plug-god")


def test_no_plugin_installed_means_the_built_ins_only(plugins):
    with warnings.catch_warnings():
        warnings.simplefilter("error", PluginWarning)
        assert set(available_planners()) >= set(BUILTIN)
