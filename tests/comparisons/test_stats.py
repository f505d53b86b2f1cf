"""The statistics of a comparison against values computed by hand or by enumeration."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from comparisons.stats import (as_float, mean_interval, outcome_rates, paired_comparisons,
                               paired_wilcoxon, summarise_planners, wilson_interval)
from edwa_opt.errors import ConfigurationError


def test_t_interval_matches_closed_form_for_two_degrees_of_freedom():
    # For 2 degrees of freedom the t CDF is 1/2 + t / (2 sqrt(2 + t²)), so the 97.5 % quantile
    # solves t / sqrt(2 + t²) = 0.95: t² = 2·0.9025 / (1 − 0.9025).
    t = math.sqrt(2 * 0.9025 / (1 - 0.9025))
    r = mean_interval([1.0, 2.0, 3.0])          # mean 2, s = 1
    assert r["n"] == 3 and r["mean"] == 2.0 and r["std"] == pytest.approx(1.0)
    assert r["ci_low"] == pytest.approx(2 - t / math.sqrt(3), rel=1e-9)
    assert r["ci_high"] == pytest.approx(2 + t / math.sqrt(3), rel=1e-9)


def test_t_interval_drops_missing_values_and_degenerates_gracefully():
    assert mean_interval([2.0, "", None, float("nan"), 4.0])["n"] == 2
    one = mean_interval([5.0])
    assert one["mean"] == 5.0 and math.isnan(one["ci_low"]) and math.isnan(one["ci_high"])
    none = mean_interval([])
    assert none["n"] == 0 and math.isnan(none["mean"])
    flat = mean_interval([3.0, 3.0, 3.0])
    assert flat["ci_low"] == flat["ci_high"] == 3.0


@pytest.mark.parametrize("k, n, low, high", [
    (3, 10, 0.1078, 0.6032),       # textbook Wilson 95 % interval for 3/10
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    (50, 100, 0.4038, 0.5962),
])
def test_wilson_interval_matches_published_values(k, n, low, high):
    r = wilson_interval(k, n)
    assert r["rate"] == pytest.approx(k / n)
    assert r["ci_low"] == pytest.approx(low, abs=1e-4)
    assert r["ci_high"] == pytest.approx(high, abs=1e-4)


def test_wilson_interval_by_hand_at_90_percent():
    z = 1.6448536269514722           # the 95th percentile of the standard normal
    k, n = 7, 20
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    r = wilson_interval(k, n, confidence=0.90)
    assert (r["ci_low"], r["ci_high"]) == pytest.approx((centre - half, centre + half))


@pytest.mark.parametrize("args, match", [
    ((3, 2), "successes must be <= n"),
    ((-1, 5), "successes must be an integer >= 0"),
    ((1, 2.5), "n must be an integer >= 0"),
])
def test_wilson_interval_rejects_bad_counts(args, match):
    with pytest.raises(ConfigurationError, match=match):
        wilson_interval(*args)


def test_confidence_out_of_range_is_an_error():
    with pytest.raises(ConfigurationError, match="confidence must be in"):
        mean_interval([1.0, 2.0], confidence=95)


def test_wilson_interval_of_no_trials_is_nan():
    r = wilson_interval(0, 0)
    assert math.isnan(r["rate"]) and math.isnan(r["ci_low"])


def _exact_signed_rank_p(d):
    """Two-sided exact p of the signed-rank statistic by enumerating every sign pattern."""
    ranks = np.argsort(np.argsort(np.abs(d))) + 1.0   # distinct |d| assumed
    observed = min(ranks[d > 0].sum(), ranks[d < 0].sum())
    count = 0
    for signs in itertools.product((1, -1), repeat=len(d)):
        w_plus = sum(r for r, s in zip(ranks, signs) if s > 0)
        count += min(w_plus, ranks.sum() - w_plus) <= observed
    return observed, count / 2 ** len(d)


@pytest.mark.parametrize("d", [
    [1.0, -2.0, 3.0, 4.0, 5.0, -6.0],
    [0.5, 1.5, 2.5, 3.5, -0.25, 4.5, 5.5],
    [-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0, -8.0],
])
def test_wilcoxon_matches_exact_enumeration(d):
    d = np.array(d)
    statistic, p = _exact_signed_rank_p(d)
    r = paired_wilcoxon(d + 10.0, np.full(d.size, 10.0))
    assert r["n_pairs"] == r["n_nonzero"] == d.size
    assert r["statistic"] == statistic
    assert r["p_value"] == pytest.approx(p)
    assert r["median_diff"] == pytest.approx(np.median(d))


def test_wilcoxon_edge_cases():
    zero = paired_wilcoxon([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert zero["p_value"] == 1.0 and "all paired differences are zero" in zero["note"]
    empty = paired_wilcoxon([], [])
    assert empty["n_pairs"] == 0 and math.isnan(empty["p_value"]) and empty["note"] == "no pairs"
    few = paired_wilcoxon([1.0, 2.0, 4.0], [0.0, 0.0, 0.0])
    assert few["p_value"] == pytest.approx(0.25) and "unreachable" in few["note"]
    # Zero differences are dropped before ranking; pairs with a missing member are dropped.
    some_zero = paired_wilcoxon([1, 2, 3, 4, 5, 6, 7, 7, math.nan], [0, 0, 0, 0, 0, 0, 0, 7, 1])
    assert some_zero["n_pairs"] == 8 and some_zero["n_nonzero"] == 7
    assert some_zero["p_value"] == pytest.approx(2 / 2 ** 7)
    tied = paired_wilcoxon([1, 1, 1, 2, 2, 3], [0] * 6)   # ties: normal approximation, finite
    assert 0 < tied["p_value"] < 1
    with pytest.raises(ConfigurationError, match="same length"):
        paired_wilcoxon([1.0], [1.0, 2.0])


def test_as_float_reads_csv_cells():
    assert as_float("True") == 1.0 and as_float("False") == 0.0 and as_float("2.5") == 2.5
    assert math.isnan(as_float("")) and math.isnan(as_float(None)) and as_float("inf") == math.inf


def _rows():
    # Two planners on four scenes; "b" fails on scene 3.
    out = []
    for s, (sa, sb, ok_b) in enumerate([(0.1, 0.2, True), (0.3, 0.5, True), (0.2, 0.1, True),
                                        (0.4, 0.9, False)]):
        out.append({"scene_id": f"s{s}", "planner": "a", "success": "True",
                    "collision": "False", "timeout": "False", "omega_std": sa})
        out.append({"scene_id": f"s{s}", "planner": "b", "success": str(ok_b),
                    "collision": str(not ok_b), "timeout": "False", "omega_std": sb})
    return out


def test_summaries_use_successful_episodes_and_paired_scenes():
    rows = _rows()
    summary = {(r["planner"], r["metric"]): r for r in summarise_planners(rows, ["omega_std"])}
    assert summary[("a", "omega_std")]["n"] == 4
    assert summary[("a", "omega_std")]["mean"] == pytest.approx(0.25)
    assert summary[("b", "omega_std")]["n"] == 3        # the collision is left out
    assert summary[("b", "omega_std")]["mean"] == pytest.approx(0.8 / 3)
    rates = {(r["planner"], r["outcome"]): r for r in outcome_rates(rows)}
    assert rates[("b", "success")]["k"] == 3 and rates[("b", "collision")]["k"] == 1
    assert rates[("a", "timeout")]["rate"] == 0.0
    paired = paired_comparisons(rows, [("b", "a"), ("c", "a")], ["omega_std"])
    assert len(paired) == 1                              # "c" is absent: skipped
    assert paired[0]["n_pairs"] == 3                     # scene 3: b failed
    assert paired[0]["mean_diff"] == pytest.approx((0.1 + 0.2 - 0.1) / 3)


def test_default_comparisons_cover_both_edwa_readings_and_skip_absent_planners():
    from comparisons.stats import DEFAULT_COMPARISONS, paired_comparisons

    assert {("edwa", "dwa"), ("edwa-error", "dwa"), ("nmpc", "edwa-error")} <= set(DEFAULT_COMPARISONS)
    rows = [{"planner": p, "scene_id": f"s{k}", "success": True, "outcome": "goal",
             "omega_std": 0.1 * k + (0.05 if p == "edwa-error" else 0.0)}
            for p in ("dwa", "edwa-error") for k in range(8)]
    out = paired_comparisons(rows, metrics=("omega_std",))
    assert [(r["planner"], r["baseline"]) for r in out] == [("edwa-error", "dwa")]
    assert out[0]["n_pairs"] == 8 and out[0]["median_diff"] == pytest.approx(0.05)
    assert out[0]["p_value"] == pytest.approx(2 / 2**8)  # exact: all 8 differences positive
