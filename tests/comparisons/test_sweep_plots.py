"""Figures from sweep rows: the paired plot uses only the scenes both planners solved."""

from __future__ import annotations

import numpy as np

from comparisons.sweep_plots import plot_paired
from edwa_opt.plotting import save_figure


def test_paired_uses_only_scenes_both_solved(tmp_path):
    rows = [  # text cells, as a sweep's CSV gives them back
        {"scene_id": "s1", "planner": "edwa", "success": "True", "omega_std": "0.1"},
        {"scene_id": "s1", "planner": "dwa", "success": "True", "omega_std": "0.2"},
        {"scene_id": "s2", "planner": "edwa", "success": "True", "omega_std": "0.3"},
        {"scene_id": "s2", "planner": "dwa", "success": "True", "omega_std": "0.2"},
        {"scene_id": "s3", "planner": "edwa", "success": "False", "omega_std": "0.01"},
        {"scene_id": "s3", "planner": "dwa", "success": "True", "omega_std": "0.2"},
        {"scene_id": "s4", "planner": "edwa", "success": "True", "omega_std": ""},
        {"scene_id": "s4", "planner": "dwa", "success": "True", "omega_std": "0.2"},
    ]
    fig = plot_paired(rows, "edwa", "dwa", ("omega_std",))
    out = save_figure(fig, tmp_path / "paired.png", dpi=60)
    assert out.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.collections[0].get_offsets(), [[0.2, 0.1], [0.2, 0.3]])
    assert ax.get_title() == "2 pairs: 1 lower, 1 higher, 0 equal"
    assert ax.get_xlabel() == "dwa: omega_std" and ax.get_ylabel() == "edwa: omega_std"
