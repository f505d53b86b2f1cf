"""Statistics of a comparison: means with t intervals, Wilson intervals for rates, paired tests.

The functions here take plain sequences of numbers (or of per-episode row dicts for
:func:`summarise_planners` and :func:`paired_comparisons`) and return plain dicts, so that a
sweep's summary can be written as CSV or Markdown without further conversion. Non-finite values
(a metric that is undefined for an episode, e.g. an empty CSV cell) are left out of every
statistic and the number of values actually used is reported beside it.
"""

from __future__ import annotations

import math
import warnings
from typing import Iterable, Mapping, Sequence

import numpy as np
from scipy import stats as _st

from edwa_opt.errors import ConfigurationError

__all__ = [
    "mean_interval",
    "wilson_interval",
    "paired_wilcoxon",
    "paired_sign_test",
    "summarise_planners",
    "outcome_rates",
    "paired_comparisons",
    "DEFAULT_COMPARISONS",
    "SUMMARY_METRICS",
    "PAIRED_METRICS",
    "as_float",
]

# Pairs (planner, baseline) tested when both are present: the paper's claim (EDWA vs DWA) and
# the continuous optimiser against the discrete search with the same cost (NMPC vs EDWA).
# EDWA (both readings of eq. 10) over DWA, and the NMPC over each EDWA.
DEFAULT_COMPARISONS: tuple[tuple[str, str], ...] = (
    ("edwa", "dwa"), ("edwa-error", "dwa"), ("nmpc", "edwa"), ("nmpc", "edwa-error"))

# Trajectory-quality metrics whose per-planner means are reported. They are averaged over
# episodes that reached the goal: a collision after 20 steps has a small σω for the wrong reason.
SUMMARY_METRICS: tuple[str, ...] = (
    "omega_std", "v_std", "omega_changes", "v_changes", "steps", "sim_time", "path_length",
    "min_clearance", "mean_abs_domega", "mean_abs_dv", "energy", "compute_median_ms",
    "compute_p95_ms",
)

# Metrics tested pairwise on the scenes where both planners reached the goal (issue 5):
# stability (σω, Table 1), dramatic changes (Table 2), time to goal and energy.
PAIRED_METRICS: tuple[str, ...] = ("omega_std", "omega_changes", "v_changes", "sim_time", "energy")


def as_float(value) -> float:
    """``value`` as a float; empty strings, None and unparsable text become NaN (CSV cells)."""
    if value is None:
        return math.nan
    if isinstance(value, (bool, np.bool_)):
        return float(value)
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("", "nan", "none"):
            return math.nan
        if text in ("true", "false"):
            return 1.0 if text == "true" else 0.0
        try:
            return float(text)
        except ValueError:
            return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _check_confidence(confidence: float) -> float:
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) \
            or not 0.0 < confidence < 1.0:
        raise ConfigurationError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(confidence)


def mean_interval(values: Iterable[float], confidence: float = 0.95) -> dict:
    """Sample mean and its two-sided Student-t confidence interval.

    ``mean ± t_{(1+c)/2, n-1} · s / sqrt(n)`` with ``s`` the sample standard deviation
    (ddof = 1). Non-finite values are dropped.

    Parameters
    ----------
    values : iterable of float
    confidence : float
        Confidence level in (0, 1).

    Returns
    -------
    dict
        ``n``, ``mean``, ``std`` (ddof = 1), ``ci_low``, ``ci_high``. With n = 0 everything is
        NaN; with n = 1 the interval is NaN (no spread to estimate); with zero spread the
        interval collapses to the mean.

    Examples
    --------
    >>> r = mean_interval([1.0, 2.0, 3.0])
    >>> round(r["ci_low"], 4), round(r["ci_high"], 4)
    (-0.4841, 4.4841)
    """
    confidence = _check_confidence(confidence)
    x = np.array([as_float(v) for v in values], dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "ci_low": math.nan,
                "ci_high": math.nan}
    mean = float(x.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "std": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    std = float(x.std(ddof=1))
    half = float(_st.t.ppf(0.5 + confidence / 2, n - 1)) * std / math.sqrt(n)
    return {"n": n, "mean": mean, "std": std, "ci_low": mean - half, "ci_high": mean + half}


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> dict:
    """Proportion and its Wilson score interval.

    With ``p = k/n`` and ``z`` the two-sided normal quantile,
    ``(p + z²/2n ± z·sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n)``. Unlike the normal approximation
    it stays inside [0, 1] and is not degenerate at 0 % or 100 %.

    Parameters
    ----------
    successes : int
        Count k, 0 ≤ k ≤ n.
    n : int
        Number of trials (≥ 0); with n = 0 the rate and interval are NaN.
    confidence : float
        Confidence level in (0, 1).

    Returns
    -------
    dict
        ``k``, ``n``, ``rate``, ``ci_low``, ``ci_high``.

    Examples
    --------
    >>> r = wilson_interval(0, 10)
    >>> r["ci_low"], round(r["ci_high"], 4)
    (0.0, 0.2775)
    """
    confidence = _check_confidence(confidence)
    for name, value in (("successes", successes), ("n", n)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ConfigurationError(f"{name} must be an integer >= 0, got {value!r}")
    if successes > n:
        raise ConfigurationError(f"successes must be <= n, got {successes} > {n}")
    if n == 0:
        return {"k": 0, "n": 0, "rate": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    z = float(_st.norm.ppf(0.5 + confidence / 2))
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # Clip rounding noise at the ends (k = 0 or k = n give exactly 0 or 1 in exact arithmetic).
    return {"k": int(successes), "n": int(n), "rate": p,
            "ci_low": max(0.0, centre - half) if successes else 0.0,
            "ci_high": min(1.0, centre + half) if successes < n else 1.0}


def paired_wilcoxon(a: Sequence[float], b: Sequence[float]) -> dict:
    """Wilcoxon signed-rank test of the paired differences ``a - b``.

    Pairs with a non-finite member are dropped. Zero differences are dropped before ranking
    (``zero_method="wilcox"``, Wilcoxon's original treatment); ties among the remaining
    absolute differences get average ranks and then scipy uses the normal approximation,
    otherwise its exact distribution for small samples.

    Parameters
    ----------
    a, b : sequences of float, same length
        Paired observations (e.g. one planner's and its baseline's σω on the same scenes).

    Returns
    -------
    dict
        ``n_pairs`` (finite pairs), ``n_nonzero``, ``mean_diff``, ``median_diff``, ``statistic``
        (scipy's: the smaller of the signed-rank sums), ``p_value`` (two-sided) and ``note``.
        With no pair, statistic and p are NaN; with every difference zero, p = 1 (no evidence of
        a difference) and statistic NaN; fewer than 6 non-zero differences cannot give
        p < 0.05 and the note says so.

    Raises
    ------
    ConfigurationError
        When ``a`` and ``b`` differ in length.
    """
    x = np.array([as_float(v) for v in a], dtype=float)
    y = np.array([as_float(v) for v in b], dtype=float)
    if x.shape != y.shape:
        raise ConfigurationError(f"paired samples must have the same length, got {x.size} "
                                 f"and {y.size}")
    keep = np.isfinite(x) & np.isfinite(y)
    d = x[keep] - y[keep]
    n = int(d.size)
    nonzero = int(np.count_nonzero(d))
    out = {"n_pairs": n, "n_nonzero": nonzero,
           "mean_diff": float(d.mean()) if n else math.nan,
           "median_diff": float(np.median(d)) if n else math.nan,
           "statistic": math.nan, "p_value": math.nan, "note": ""}
    if n == 0:
        out["note"] = "no pairs"
        return out
    if nonzero == 0:
        out.update(p_value=1.0, note="all paired differences are zero")
        return out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = _st.wilcoxon(d, zero_method="wilcox", alternative="two-sided")
    out["statistic"], out["p_value"] = float(res.statistic), float(res.pvalue)
    if nonzero < 6:
        out["note"] = f"only {nonzero} non-zero differences: p < 0.05 is unreachable"
    return out


def paired_sign_test(a: Sequence[float], b: Sequence[float]) -> dict:
    """Sign test of the paired differences ``a - b``, and the matched-pairs rank-biserial
    correlation as the effect size.

    Pairs with a non-finite member and zero differences are dropped. The sign test's p is the
    two-sided exact binomial probability of the number of positive differences among the
    non-zero ones under p = 1/2. The rank-biserial correlation is ``(R⁺ − R⁻)/(R⁺ + R⁻)``
    with R± the sums of the average ranks of |d| over the positive and negative differences:
    +1 when every difference is positive, −1 when every one is negative.

    Returns
    -------
    dict
        ``n_positive``, ``n_negative``, ``sign_p_value`` (NaN without a non-zero difference)
        and ``rank_biserial`` (NaN likewise).

    Examples
    --------
    >>> r = paired_sign_test([1, 2, 3, 4, 5, 6], [0, 0, 0, 0, 0, 0])
    >>> r["n_positive"], round(r["sign_p_value"], 5), r["rank_biserial"]
    (6, 0.03125, 1.0)
    """
    x = np.array([as_float(v) for v in a], dtype=float)
    y = np.array([as_float(v) for v in b], dtype=float)
    if x.shape != y.shape:
        raise ConfigurationError(f"paired samples must have the same length, got {x.size} "
                                 f"and {y.size}")
    d = (x - y)[np.isfinite(x) & np.isfinite(y)]
    d = d[d != 0]
    pos, neg = int(np.count_nonzero(d > 0)), int(np.count_nonzero(d < 0))
    if d.size == 0:
        return {"n_positive": 0, "n_negative": 0, "sign_p_value": math.nan,
                "rank_biserial": math.nan}
    ranks = _st.rankdata(np.abs(d))
    r_pos, r_neg = float(ranks[d > 0].sum()), float(ranks[d < 0].sum())
    return {"n_positive": pos, "n_negative": neg,
            "sign_p_value": float(_st.binomtest(pos, pos + neg, 0.5).pvalue),
            "rank_biserial": (r_pos - r_neg) / (r_pos + r_neg)}


def _by(rows: Iterable[Mapping], key: str) -> dict[str, list[Mapping]]:
    out: dict[str, list[Mapping]] = {}
    for row in rows:
        out.setdefault(str(row[key]), []).append(row)
    return out


def _succeeded(row: Mapping) -> bool:
    return as_float(row.get("success")) == 1.0


def outcome_rates(rows: Iterable[Mapping], confidence: float = 0.95) -> list[dict]:
    """Success, collision and timeout rates per planner with Wilson intervals.

    Parameters
    ----------
    rows : iterable of mapping
        Episode rows with ``planner`` and boolean-like ``success``, ``collision``, ``timeout``.

    Returns
    -------
    list of dict
        One dict per (planner, outcome), sorted by planner then outcome order.
    """
    out = []
    for planner, group in sorted(_by(rows, "planner").items()):
        for outcome in ("success", "collision", "timeout"):
            k = sum(as_float(r.get(outcome)) == 1.0 for r in group)
            out.append({"planner": planner, "outcome": outcome,
                        **wilson_interval(int(k), len(group), confidence)})
    return out


def summarise_planners(rows: Iterable[Mapping], metrics: Sequence[str] = SUMMARY_METRICS,
                       confidence: float = 0.95) -> list[dict]:
    """Per-planner mean and t interval of each metric over the episodes that reached the goal.

    Returns
    -------
    list of dict
        ``planner``, ``metric``, ``n``, ``mean``, ``std``, ``ci_low``, ``ci_high``; metrics
        missing from the rows are skipped.
    """
    rows = list(rows)
    present = set().union(*(r.keys() for r in rows)) if rows else set()
    out = []
    for planner, group in sorted(_by(rows, "planner").items()):
        good = [r for r in group if _succeeded(r)]
        for metric in metrics:
            if metric not in present:
                continue
            out.append({"planner": planner, "metric": metric,
                        **mean_interval([r.get(metric) for r in good], confidence)})
    return out


def paired_comparisons(rows: Iterable[Mapping],
                       comparisons: Sequence[tuple[str, str]] = DEFAULT_COMPARISONS,
                       metrics: Sequence[str] = PAIRED_METRICS, *,
                       scene_key: str = "scene_id") -> list[dict]:
    """Paired Wilcoxon tests of ``planner - baseline`` on the scenes where both reached the goal.

    Parameters
    ----------
    rows : iterable of mapping
        Episode rows with ``planner``, ``success``, ``scene_key`` and the metrics.
    comparisons : sequence of (planner, baseline)
        Pairs whose planners are absent from ``rows`` are skipped.
    metrics : sequence of str

    Returns
    -------
    list of dict
        ``planner``, ``baseline``, ``metric`` and the fields of :func:`paired_wilcoxon`
        (differences are planner minus baseline: negative means the planner's value is lower).
    """
    by_planner = _by(rows, "planner")
    out = []
    for planner, baseline in comparisons:
        if planner not in by_planner or baseline not in by_planner:
            continue
        mine = {str(r[scene_key]): r for r in by_planner[planner] if _succeeded(r)}
        base = {str(r[scene_key]): r for r in by_planner[baseline] if _succeeded(r)}
        scenes = sorted(set(mine) & set(base))
        for metric in metrics:
            res = paired_wilcoxon([mine[s].get(metric) for s in scenes],
                                  [base[s].get(metric) for s in scenes])
            out.append({"planner": planner, "baseline": baseline, "metric": metric, **res})
    return out
