"""The option tables of :mod:`edwa_opt.option_docs` (``edwa-opt list --options``, the docs)."""

from __future__ import annotations

import ast
import math
import re

import pytest

from edwa_opt import ConfigurationError, make_config
from edwa_opt.option_docs import format_options, parameter_docs, plain_text, planner_options
from edwa_opt.registry import BUILTIN_SPECS, planner_spec
from formulations.search import SearchSettings

NAMES = [spec.name for spec in BUILTIN_SPECS]


def _value_at(config, path):
    for part in path.split("."):
        config = getattr(config, part)
    return config


@pytest.mark.parametrize("name", NAMES)
def test_every_flat_option_is_listed_with_its_preset_default_and_a_meaning(name):
    options = planner_options(name)
    assert tuple(o.name for o in options) == planner_spec(name).option_names()
    config = make_config(name)
    for o in options:
        assert o.default == _value_at(config, o.path), o.name
        assert o.meaning and o.type, o.name


def _outside(allowed: str):
    """A value the rule ``allowed`` rejects, or None when the rule rejects only types."""
    m = re.fullmatch(r"number in ([\[(])(\S+), (\S+)([\])])", allowed)
    if m:
        lo, hi = float(m[2]), float(m[3])
        return lo - 1.0 if math.isfinite(lo) else hi + 1.0
    m = re.fullmatch(r"(?:None or )?an integer (?:\[(-?\d+), (-?\d+)\]|>= (-?\d+))", allowed)
    if m:
        return int(m[1] or m[3]) - 1
    if allowed.startswith("one of "):
        return "not-" + "-".join(ast.literal_eval(allowed[len("one of "):]))
    if allowed == "True or False":
        return "yes"
    raise AssertionError(f"unparsed rule {allowed!r}")


@pytest.mark.parametrize("name", ["dwa", "nmpc-seeded", "goal-seeking"])
def test_the_allowed_values_are_the_ones_the_validators_enforce(name):
    checked = 0
    for o in planner_options(name):
        if not o.allowed:
            continue
        bad = _outside(o.allowed)
        with pytest.raises(ConfigurationError, match=o.name):
            make_config(name, **{o.name: bad})
        checked += 1
    assert checked >= 10


def test_parameter_docs_reads_grouped_numpydoc_entries():
    docs = parameter_docs(SearchSettings)
    assert docs["dv"][0] == docs["domega"][0] == "float"
    assert docs["dv"][1].startswith("Largest grid spacing")
    assert "progress_mode" in docs and "Parameters" not in docs


def test_plain_text_removes_markup():
    assert plain_text("see :func:`~formulations.costs.normalise` and ``x``") == \
        "see normalise and x"
    assert plain_text(":class:`formulations.nmpc_spec.NmpcSpec`") == \
        "formulations.nmpc_spec.NmpcSpec"


def test_format_options_fits_the_width_except_long_type_lines():
    text = format_options("nmpc", width=100)
    assert "solver " in text and "'fatrop'" in text and "('ipopt', 'fatrop', 'sqpmethod')" in text
    meaning_lines = [line for line in text.splitlines() if line.startswith("      ")]
    assert meaning_lines and max(map(len, meaning_lines)) <= 100
