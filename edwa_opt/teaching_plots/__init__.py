"""Teaching figures: the dynamic window, the cost terms over it, and the NMPC's certificates.

The figures of the teaching notebooks (``notebooks/``), kept in the library so that no notebook
cell holds plotting or mathematics. Every function *draws* data that the library computed —
a window search (:class:`formulations.search.SearchResult`, or the :class:`PlanResult` of a
``dwa``/``edwa`` planner, whose ``info["search"]`` holds it), an episode log of
:func:`edwa_opt.simulate`, or numbers measured by the caller — and calls library functions
(:func:`formulations.window.dynamic_window`, :func:`formulations.dynamics.rollout`,
:func:`formulations.costs.normalise`, ...) where a drawing needs a derived quantity, so that
the mathematics stays written once.

Like :mod:`edwa_opt.plotting` (whose helpers it reuses), matplotlib is imported only when a
function is called, figures are :class:`matplotlib.figure.Figure` objects built without
pyplot, and every function returns the Figure; pass ``ax``/``axes`` to draw into existing ones.

Samples are coloured by why they are (not) in V_r = V_c ∩ V_d ∩ V_m (eq. 1-4), the same way in
every figure: :data:`CATEGORY_COLORS`.

Examples
--------
>>> import math
>>> from edwa_opt import get_fixture, make_planner, observe
>>> from edwa_opt import teaching_plots as tp
>>> scene = get_fixture("paper_scene_1")
>>> planner = make_planner("dwa")
>>> obs = observe(scene, [3.0, 3.2, math.pi / 4, 0.7, 0.3], 0.0)
>>> result = planner.plan(obs)
>>> fig = tp.plot_velocity_window(obs, result, planner.robot, planner.config)
>>> fig = tp.plot_sampled_arcs(obs, result, planner.config)
"""

from ._common import CATEGORIES, CATEGORY_COLORS, TERM_LABELS, sample_categories, search_of
from .cost import (plot_choices, plot_cost_terms_over_window, plot_dist_weight,
                   plot_normalisation_effect)
from .nmpc import plot_certificate, plot_grid_convergence, plot_solver_comparison
from .window import plot_sampled_arcs, plot_velocity_window, plot_window_over_steps

__all__ = [
    "CATEGORIES", "CATEGORY_COLORS", "TERM_LABELS", "search_of", "sample_categories",
    "plot_velocity_window", "plot_sampled_arcs", "plot_window_over_steps",
    "plot_cost_terms_over_window", "plot_normalisation_effect", "plot_dist_weight",
    "plot_choices", "plot_grid_convergence", "plot_certificate", "plot_solver_comparison",
]
