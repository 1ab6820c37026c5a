"""Relative-error metrics of the source study (Eq 32-34, SPEC section 7).

For R runs of one algorithm on one instance, with a reference value ``ref`` (a proven optimum,
else the best known solution):

* ORE = |best - ref| / |ref| x 100 %   (Eq 32, "optimal relative error": best of the R runs)
* ARE = |mean - ref| / |ref| x 100 %   (Eq 33, "average relative error")
* WRE = |worst - ref| / |ref| x 100 %  (Eq 34, "worst relative error")

The objective is a makespan to minimise, so best = min and worst = max. Runs that found no
feasible schedule have no objective: they are left out of these figures and counted apart by the
caller (the report shows them), never scored as a number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass


def relative_error(value: float, ref: float) -> float:
    """|value - ref| / |ref| in percent (NaN when the reference is unknown or zero)."""
    if ref is None or value is None or not math.isfinite(ref) or ref == 0:
        return math.nan
    return abs(value - ref) / abs(ref) * 100.0


@dataclass(frozen=True)
class RelativeErrors:
    """ORE, ARE and WRE in percent (Eq 32-34) of ``n`` feasible objective values."""

    ore: float
    are: float
    wre: float
    n: int


def relative_errors(values: Iterable[float], ref: float | None) -> RelativeErrors:
    """ORE, ARE and WRE (Eq 32-34) of the feasible objective ``values`` against ``ref``.

    Parameters
    ----------
    values
        Objective values (makespans, minimised) of the feasible runs; ``None`` and NaN entries
        (runs without a feasible schedule) are ignored.
    ref
        The reference value: a proven optimum, the best known solution, or (paper mode) the best
        of GA's runs. ``None`` gives NaN errors.
    """
    vals = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    if not vals or ref is None:
        return RelativeErrors(math.nan, math.nan, math.nan, len(vals))
    best, worst, mean = min(vals), max(vals), sum(vals) / len(vals)
    return RelativeErrors(
        relative_error(best, ref), relative_error(mean, ref), relative_error(worst, ref), len(vals)
    )


def gap_to_bound(value: float | None, bound: float | None) -> float:
    """(value - bound) / |value| in percent: how far ``value`` may be from the optimum."""
    if value is None or bound is None or value == 0:
        return math.nan
    return max(0.0, (value - bound) / abs(value) * 100.0)
