"""The NMPC program's inputs (formulations.nmpc_inputs): the named layout of its parameter
vector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formulations.nmpc_inputs import PARAMETER_FIELDS, ParameterLayout


def _random_fields(rng, n):
    return {"state": rng.normal(size=5), "goal": rng.normal(size=2), "start": rng.normal(size=2),
            "centers": rng.normal(size=(n, 2)), "velocities": rng.normal(size=(n, 2)),
            "radii": rng.uniform(0.1, 2.0, n)}


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 12), seed=st.integers(0, 2**32 - 1))
def test_pack_then_unpack_returns_the_inputs(n, seed):
    layout = ParameterLayout(n)
    fields = _random_fields(np.random.default_rng(seed), n)
    p = layout.pack(**fields)
    assert p.shape == (layout.size,) == (9 + 5 * n,)
    out = layout.unpack(p)
    assert tuple(out) == PARAMETER_FIELDS
    for name in PARAMETER_FIELDS:
        assert out[name].shape == layout.shapes[name]
        np.testing.assert_array_equal(out[name], fields[name])


@pytest.mark.parametrize("n", [0, 1, 4])
def test_fields_tile_the_vector_in_order_row_by_row(n):
    layout = ParameterLayout(n)
    slices = layout.slices
    assert tuple(slices) == PARAMETER_FIELDS
    at = 0
    for name in PARAMETER_FIELDS:
        assert slices[name].start == at and slices[name].step is None
        at = slices[name].stop
    assert at == layout.size
    # the documented order: state | goal | start | centres (row by row) | velocities | radii
    p = layout.pack(np.arange(5), [5, 6], [7, 8], np.arange(2 * n).reshape(n, 2) + 9,
                    np.arange(2 * n).reshape(n, 2) + 9 + 2 * n, np.arange(n) + 9 + 4 * n + 1)
    np.testing.assert_array_equal(p[:9 + 4 * n], np.arange(9 + 4 * n))
    np.testing.assert_array_equal(p[9 + 4 * n:], np.arange(n) + 9 + 4 * n + 1)


def test_wrong_sizes_are_rejected():
    layout = ParameterLayout(2)
    fields = _random_fields(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="2 obstacle slots; got 1 centres"):
        layout.pack(**{**fields, "centers": fields["centers"][:1]})
    with pytest.raises(ValueError, match=r"goal must have shape \(2,\)"):
        layout.pack(**{**fields, "goal": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="has 19 entries, got 18"):
        layout.unpack(np.zeros(18))
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="max_obstacles must be an integer >= 0"):
            ParameterLayout(bad)
