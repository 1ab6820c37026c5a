"""The results store: one row per run key, durable rows, refusals that protect results."""

from __future__ import annotations

import pytest

from easdst.bench.store import ReferenceRow, ResultStore, RunRow, StoreError


def _row(key: str, status: str = "feasible", objective: int | None = 100) -> RunRow:
    return RunRow(
        key=key,
        config_hash="h",
        instance="i",
        algorithm="APSO",
        solver="apso",
        setting="",
        params={"population": 10},
        variant="fixed/full/EA",
        energy="EA",
        run=0,
        seed=1,
        status=status,
        objective=objective,
        history={"best": [120, 100]},
        verified=1 if objective is not None else None,
    )


def test_a_run_key_is_stored_once_and_a_second_write_is_refused(tmp_path):
    with ResultStore.create(tmp_path / "s.sqlite", "h", {}) as store:
        store.put_run(_row("a"))
        with pytest.raises(Exception, match="UNIQUE"):
            store.put_run(_row("a"))
        assert store.count_runs() == 1
        assert store.runs()[0]["history"] == {"best": [120, 100]}


def test_an_error_row_is_retried_on_resume_and_replaced(tmp_path):
    with ResultStore.create(tmp_path / "s.sqlite", "h", {}) as store:
        store.put_run(_row("a", status="error", objective=None))
        assert store.done_keys() == set()
        store.put_run(_row("a"))
        assert store.count_runs() == 1 and store.done_keys() == {"a"}


def test_rows_survive_closing_without_any_explicit_commit(tmp_path):
    path = tmp_path / "s.sqlite"
    store = ResultStore.create(path, "h", {})
    store.put_run(_row("a"))
    store.put_reference(ReferenceRow("i", "fixed/full/EA", "EA", "cpsat", "optimal", 90, 90))
    del store  # no close: each row was its own committed transaction
    with ResultStore.open(path) as again:
        assert again.done_keys() == {"a"}
        assert again.references()[("i", "fixed/full/EA")].proven


def test_resuming_with_another_config_is_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultStore.create(path, "h1", {}) as store:
        store.put_run(_row("a"))
    with pytest.raises(StoreError, match="different config"):
        ResultStore.resume(path, "h2", {})
    with pytest.raises(StoreError, match="exists already"):
        ResultStore.create(path, "h1", {})


def test_an_instance_whose_data_changed_is_refused(tmp_path):
    with ResultStore.create(tmp_path / "s.sqlite", "h", {}) as store:
        store.put_instance("i", {"digest": "d1", "n_robots": 2, "n_tasks": 4})
        store.put_instance("i", {"digest": "d1", "n_robots": 2, "n_tasks": 4})
        with pytest.raises(StoreError, match="different data"):
            store.put_instance("i", {"digest": "d2", "n_robots": 2, "n_tasks": 4})


def test_opening_a_file_that_is_not_a_store_names_the_file(tmp_path):
    bad = tmp_path / "x.sqlite"
    bad.write_text("not sqlite at all, just text" * 100)
    with pytest.raises(StoreError) as info:
        ResultStore.open(bad)
    assert str(bad) in str(info.value)
    with pytest.raises(StoreError, match="no such"):
        ResultStore.open(tmp_path / "missing.sqlite")
