"""Stored histories stay compact and keep their shape (easdst.bench.runner.thin_history)."""

from __future__ import annotations

import json

import pandas as pd

from easdst.bench.figures import _history_curves
from easdst.bench.runner import HISTORY_POINTS, incumbent_trace, thin_history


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


def test_incumbent_trace_keeps_each_new_value_and_the_end() -> None:
    trace = [(0.0, 9.0), (0.1, 9.0), (0.2, 7.0), (0.3, 7.0), (0.4, float("inf")), (0.5, 7.0)]
    assert incumbent_trace(trace) == [[0.0, 9.0], [0.2, 7.0], [0.5, 7.0]]
    assert incumbent_trace([(0.0, float("nan"))]) is None


def test_a_thinned_history_thinned_again_keeps_the_product_stride() -> None:
    once = thin_history(list(range(10_000)), None)
    assert once is not None
    again = thin_history(once["best"], None, once["stride"])
    assert again == once or again["stride"] % once["stride"] == 0


def test_compacting_a_store_keeps_every_table_and_is_idempotent(tmp_path) -> None:
    import sqlite3

    from easdst.bench.compact import compact_store
    from easdst.bench.report import write_report
    from tests.easdst.bench.study_store import make_study_store

    store = make_study_store(tmp_path / "s.sqlite", seeds=2, runs=2)
    con = sqlite3.connect(store)
    with con:  # a store written before thinning: a long history, a trace with repeats
        con.execute(
            "UPDATE runs SET history = ?, incumbents = ?",
            (json.dumps({"best": list(range(5000, 0, -1))}), json.dumps([[0, 5], [1, 5], [2, 4]])),
        )
    con.close()
    write_report(store, tmp_path / "before", figures_too=False)
    compact_store(store)
    rows = sqlite3.connect(store).execute("SELECT history, incumbents FROM runs").fetchall()
    assert all(len(json.loads(h)["best"]) <= HISTORY_POINTS + 1 for h, _ in rows)
    assert all(json.loads(i) == [[0, 5], [2, 4]] for _, i in rows)
    write_report(store, tmp_path / "after", figures_too=False)
    for table in sorted((tmp_path / "before" / "tables").iterdir()):
        assert table.read_bytes() == (tmp_path / "after" / "tables" / table.name).read_bytes()
    snapshot = sqlite3.connect(store).execute("SELECT history, incumbents FROM runs").fetchall()
    compact_store(store)
    assert (
        sqlite3.connect(store).execute("SELECT history, incumbents FROM runs").fetchall()
        == snapshot
    )
