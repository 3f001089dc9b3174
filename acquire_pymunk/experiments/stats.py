"""Statistics for comparing agents over runs, as reviewers of RL papers expect them.

Following Agarwal et al. (2021, "Deep RL at the edge of the statistical precipice"): a mean is
reported with a 95 % bootstrap confidence interval and beside the interquartile mean (IQM, robust
to a few collapsed or lucky runs); two agents are compared by the difference of their means with
its bootstrap CI, a Welch t-test and a Mann-Whitney U test, and the probability of improvement
P(X > Y) + ½ P(X = Y), the U statistic over n·m.

SciPy does the work (``scipy.stats.bootstrap``, ``trim_mean``, ``ttest_ind``, ``mannwhitneyu``):
it is already a dependency for the connected-region labelling of subgoals, and the rliable
library would add PyTorch-era dependencies for the single-task case, where its estimators reduce
to these. Bootstraps use the percentile method (as rliable does) with 10,000 resamples and a
generator seeded from a ``SeedSequence``, so a report is reproducible.

>>> import numpy as np
>>> s = summarise(np.array([1.0, 2.0, 3.0, 4.0, 100.0]), np.random.SeedSequence(0))
>>> s.mean, s.iqm
(22.0, 3.0)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["CONFIDENCE", "Comparison", "Summary", "compare", "iqm", "mean_ci", "summarise"]

CONFIDENCE = 0.95
"""Level of every confidence interval."""

RESAMPLES = 10_000
"""Bootstrap resamples."""


def iqm(x: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % of the values (25 % trimmed each side)."""
    return float(stats.trim_mean(np.asarray(x, dtype=float), 0.25))


def _bootstrap(data: tuple[np.ndarray, ...], statistic, seed: np.random.SeedSequence, paired: bool):
    with warnings.catch_warnings():
        # constant samples give a degenerate interval; we report it as the point itself
        warnings.simplefilter("ignore", RuntimeWarning)
        res = stats.bootstrap(
            data,
            statistic,
            n_resamples=RESAMPLES,
            confidence_level=CONFIDENCE,
            method="percentile",
            paired=paired,
            vectorized=True,
            rng=np.random.default_rng(seed),
        )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def mean_ci(x: np.ndarray, seed: np.random.SeedSequence) -> tuple[float, float]:
    """95 % percentile-bootstrap CI of the mean; ``(mean, mean)`` for fewer than two values."""
    x = np.asarray(x, dtype=float)
    if len(x) < 2 or np.all(x == x[0]):
        m = float(x.mean()) if len(x) else math.nan
        return m, m
    return _bootstrap((x,), _mean, seed, paired=False)


@dataclass(frozen=True)
class Summary:
    """One agent's runs."""

    n: int
    mean: float
    ci: tuple[float, float]
    """95 % bootstrap CI of the mean."""
    iqm: float
    std: float


def summarise(x: np.ndarray, seed: np.random.SeedSequence) -> Summary:
    """Mean with its 95 % CI, IQM and sample standard deviation of ``x``."""
    x = np.asarray(x, dtype=float)
    std = float(x.std(ddof=1)) if len(x) > 1 else 0.0
    return Summary(len(x), float(x.mean()), mean_ci(x, seed), iqm(x), std)


@dataclass(frozen=True)
class Comparison:
    """Agent B against agent A on one measure."""

    difference: float
    """mean(B) − mean(A)."""
    ci: tuple[float, float]
    """95 % bootstrap CI of the difference (paired by run when both have the same runs)."""
    paired: bool
    welch_p: float
    """Two-sided Welch t-test p-value (nan when both samples are constant)."""
    mannwhitney_p: float
    """Two-sided Mann-Whitney U p-value."""
    p_improvement: float
    """P(B > A) + ½ P(B = A) over all pairs of runs."""


def _mean_difference(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(b, axis=axis) - np.mean(a, axis=axis)


def _paired_difference(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(b - a, axis=axis)


def compare(
    a: np.ndarray, b: np.ndarray, seed: np.random.SeedSequence, paired: bool = False
) -> Comparison:
    """Compare B with A. ``paired``: element i of both come from the same seed (run index)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if paired and len(a) != len(b):
        raise ValueError("paired samples must have the same length")
    diff = float(b.mean() - a.mean())
    constant = np.all(a == a[0]) and np.all(b == b[0])
    if len(a) < 2 or len(b) < 2 or constant or (paired and np.all(b - a == (b - a)[0])):
        ci = (diff, diff)
    elif paired:
        ci = _bootstrap((a, b), _paired_difference, seed, paired=True)
    else:
        ci = _bootstrap((a, b), _mean_difference, seed, paired=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        testable = len(a) > 1 and len(b) > 1 and not constant
        welch = float(stats.ttest_ind(b, a, equal_var=False).pvalue) if testable else math.nan
    u = stats.mannwhitneyu(b, a, alternative="two-sided")
    return Comparison(
        difference=diff,
        ci=ci,
        paired=paired,
        welch_p=welch,
        mannwhitney_p=float(u.pvalue),
        p_improvement=float(u.statistic) / (len(a) * len(b)),
    )
