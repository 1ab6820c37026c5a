"""Stored histories stay compact and keep their shape (easdst.bench.runner.thin_history)."""

from __future__ import annotations

import pandas as pd

from easdst.bench.figures import _history_curves
from easdst.bench.runner import HISTORY_POINTS, thin_history


def test_short_history_is_stored_unchanged() -> None:
    assert thin_history([5, 4, 3], [6, 5, 4]) == {"best": [5, 4, 3], "mean": [6, 5, 4]}
    assert thin_history(None, []) is None


def test_long_history_is_thinned_with_first_last_and_stride() -> None:
    best = list(range(10_000, 0, -1))
    out = thin_history(best, None)
    assert out is not None and "mean" not in out
    assert len(out["best"]) <= HISTORY_POINTS + 1
    assert out["best"][0] == best[0] and out["best"][-1] == best[-1]
    stride = out["stride"]
    assert out["best"][1] == best[stride]


def test_thinned_history_is_redrawn_on_the_iteration_axis() -> None:
    best = [float(v) for v in range(3000, 0, -1)]
    curve = _history_curves(pd.Series([thin_history(best, None)]))[0]
    assert abs(len(curve) - len(best)) <= thin_history(best, None)["stride"]
    assert curve[0] == best[0] and min(curve) == best[-1]
