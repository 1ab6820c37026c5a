"""Statistics of a study across instances: bootstrap intervals, Wilcoxon tests, Holm correction.

The unit of every statistic here is an **instance** (a generator seed at one size), not a run:
runs on one instance are not independent samples of the method's quality on the family, the
instances are. Each method first gets one value per instance (e.g. its ARE over that instance's
runs), then:

* :func:`bootstrap_mean` gives the mean over the instances with a 95 % percentile bootstrap
  interval (Efron & Tibshirani 1993, ch. 13): ``B`` resamples of the instances with
  replacement, drawn from ``numpy.random.default_rng(seed)``, so the same values and seed give
  the same interval on every machine. Non-finite values are dropped first (a method without a
  schedule on an instance has no error there; the tables count those runs separately).
* :func:`wilcoxon_paired` compares two methods on the instances where both have a value
  (scipy.stats.wilcoxon, two-sided by default). Zero differences (ties, common when two methods
  both reach a proven optimum) use Pratt's method (``zero_method="pratt"``: zeros are ranked,
  then their ranks dropped), which keeps the test conservative without discarding how many
  instances showed no difference. scipy picks the exact null distribution for small n without
  ties and the normal approximation otherwise (``method="auto"``). With fewer than
  :data:`MIN_PAIRS` pairs the result says "too few instances" and carries no p-value. Even
  at n = 5 the smallest exact p is 2 / 2^5 = 0.0625 two-sided (1 / 2^5 = 0.031 one-sided), so a
  claim with a direction is tested one-sided (``alternative``) and over every instance of a
  scenario (all sizes pooled), not per size.
* :func:`holm` adjusts a family of p-values (Holm 1979, step-down, controls the family-wise
  error rate); tests without a p-value stay without one and are not counted in the family.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

B_DEFAULT = 10_000
SEED_DEFAULT = 20261217
MIN_PAIRS = 5
TOO_FEW = "too few instances"


@dataclass(frozen=True)
class Interval:
    """A mean over ``n`` instances with its bootstrap interval ``[low, high]`` (level ``level``)."""

    mean: float
    low: float
    high: float
    n: int
    level: float = 0.95

    def excludes_zero(self) -> str | None:
        """``"above"`` if the whole interval is > 0, ``"below"`` if < 0, else None."""
        if self.n == 0 or math.isnan(self.low):
            return None
        if self.low > 0:
            return "above"
        if self.high < 0:
            return "below"
        return None

    def text(self, digits: int = 2) -> str:
        """``12.30 [10.10, 14.50]`` (n/a without values)."""
        if self.n == 0:
            return "n/a"
        return f"{self.mean:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


@dataclass(frozen=True)
class PairedTest:
    """A Wilcoxon signed-rank test of ``a - b`` over ``n`` instances.

    ``p`` is None when the test was refused (``note`` says why); ``p_holm`` is filled by
    :func:`holm`. ``median_diff`` is the median of ``a - b`` (its sign says which is larger).
    """

    a: str
    b: str
    n: int
    statistic: float | None
    p: float | None
    median_diff: float
    alternative: str = "two-sided"
    note: str = ""
    p_holm: float | None = None

    @property
    def tested(self) -> bool:
        return self.p is not None


def _finite(values: Iterable[float]) -> np.ndarray:
    arr = np.asarray([float(v) for v in values if v is not None], dtype=float)
    return arr[np.isfinite(arr)]


def bootstrap_mean(
    values: Iterable[float],
    *,
    b: int = B_DEFAULT,
    seed: int = SEED_DEFAULT,
    level: float = 0.95,
) -> Interval:
    """Mean of ``values`` with a percentile bootstrap interval (module docstring).

    Parameters
    ----------
    values
        One value per instance; None and non-finite values are dropped.
    b
        Number of bootstrap resamples (10,000 by default).
    seed
        Seed of the ``numpy.random.Generator`` that draws the resamples.
    level
        Coverage of the interval (0.95: the 2.5 and 97.5 percentiles of the resampled means).
    """
    arr = _finite(values)
    n = int(arr.size)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, level)
    mean = float(arr.mean())
    if n == 1:
        return Interval(mean, mean, mean, 1, level)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(b, n))
    means = arr[idx].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return Interval(mean, float(low), float(high), n, level)


def wilcoxon_paired(
    a: Sequence[float | None],
    b: Sequence[float | None],
    *,
    names: tuple[str, str] = ("a", "b"),
    alternative: str = "two-sided",
) -> PairedTest:
    """Wilcoxon signed-rank test of the paired per-instance values ``a[i] - b[i]``.

    Pairs where either value is missing or not finite are dropped. Fewer than
    :data:`MIN_PAIRS` pairs: no test (``p`` None, ``note`` "too few instances"). All
    differences zero: no test either (``note`` "all differences zero"; the methods agree).
    """
    from scipy.stats import wilcoxon

    pairs = [
        (float(x), float(y))
        for x, y in zip(a, b, strict=True)
        if x is not None and y is not None and math.isfinite(float(x)) and math.isfinite(float(y))
    ]
    diff = np.asarray([x - y for x, y in pairs], dtype=float)
    n = int(diff.size)
    median = float(np.median(diff)) if n else math.nan
    if n < MIN_PAIRS:
        return PairedTest(*names, n, None, None, median, alternative, TOO_FEW)
    if not np.any(diff != 0):
        return PairedTest(*names, n, None, None, median, alternative, "all differences zero")
    res = wilcoxon(diff, zero_method="pratt", alternative=alternative)
    return PairedTest(*names, n, float(res.statistic), float(res.pvalue), median, alternative, "")


def holm(tests: Sequence[PairedTest]) -> list[PairedTest]:
    """The tests with ``p_holm``: Holm's step-down adjustment over those that have a p-value.

    Adjusted p of the k-th smallest of m p-values: ``max_{j <= k} min(1, (m - j + 1) p_(j))``.
    """
    tested = [i for i, t in enumerate(tests) if t.p is not None]
    order = sorted(tested, key=lambda i: (tests[i].p, i))
    m = len(order)
    adjusted: dict[int, float] = {}
    running = 0.0
    for rank, i in enumerate(order):
        p = tests[i].p
        assert p is not None
        running = max(running, min(1.0, (m - rank) * p))
        adjusted[i] = running
    return [PairedTest(**{**vars(t), "p_holm": adjusted.get(i)}) for i, t in enumerate(tests)]
