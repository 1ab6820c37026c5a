"""Eq 32-34, references, paper mode and the below-optimum bug check."""

from __future__ import annotations

import math

import pytest

from easdst.bench.metrics import attach_references, error_table, runs_frame
from easdst.bench.reference import BelowOptimumBug, check_run_against_reference, true_reference
from easdst.bench.report import build_report
from easdst.bench.store import ReferenceRow, ResultStore, RunRow
from easdst.metrics import relative_errors

EA = "fixed/full/EA"


def test_relative_errors_follow_eq_32_to_34():
    errs = relative_errors([110, 120, 130, None], 100)
    assert (errs.ore, errs.are, errs.wre, errs.n) == pytest.approx((10.0, 20.0, 30.0, 3))
    assert math.isnan(relative_errors([], 100).ore)
    assert math.isnan(relative_errors([1, 2], None).are)


def test_true_reference_is_the_optimum_else_the_best_known_with_the_bound():
    proven = ReferenceRow("i", EA, "EA", "cpsat", "optimal", 100, 100)
    assert true_reference(proven, [120, 105]).value == 100
    open_ = ReferenceRow("i", EA, "EA", "cpsat", "time_limit", 130, 90)
    ref = true_reference(open_, [120, 125])
    assert (ref.value, ref.bound, ref.proven) == (120, 90, False)
    assert true_reference(None, [None]).value is None


def test_a_run_below_a_proven_optimum_or_bound_is_a_bug():
    proven = ReferenceRow("i", EA, "EA", "cpsat", "optimal", 100, 100)
    check_run_against_reference(proven, 100, "k")
    with pytest.raises(BelowOptimumBug, match="below the proven optimum"):
        check_run_against_reference(proven, 99, "k")
    with pytest.raises(BelowOptimumBug, match="bound"):
        check_run_against_reference(
            ReferenceRow("i", EA, "EA", "cpsat", "time_limit", 130, 90), 89, "k"
        )


def _run(key, alg, solver, objective, run, status="feasible"):
    return RunRow(
        key=key,
        config_hash="h",
        instance="i",
        algorithm=alg,
        solver=solver,
        setting="",
        params={"population": 100},
        variant=EA,
        energy="EA",
        run=run,
        seed=run,
        status=status,
        objective=objective,
        verified=None if objective is None else 1,
    )


def _store(tmp_path):
    store = ResultStore.create(tmp_path / "s.sqlite", "h", {"name": "t", "planned_runs": "6"})
    store.put_instance("i", {"digest": "d", "n_robots": 2, "n_tasks": 5, "n_orders": 1})
    store.put_reference(ReferenceRow("i", EA, "EA", "cpsat", "optimal", 100, 100))
    for k, obj in enumerate([105, 110]):
        store.put_run(_run(f"ga{k}", "GA", "ga", obj, k))
    for k, obj in enumerate([121, 132]):
        store.put_run(_run(f"pso{k}", "PSO", "pso", obj, k))
    store.put_run(_run("pso2", "PSO", "pso", None, 2, status="infeasible"))
    store.put_run(_run("pso3", "PSO", "pso", None, 3, status="error"))
    return store


def test_paper_mode_uses_gas_best_and_true_mode_the_optimum(tmp_path):
    with _store(tmp_path) as store:
        df = attach_references(runs_frame(store.runs(), store.instances()), store.references())
    true = error_table(df, "ref").set_index("algorithm")
    paper = error_table(df, "paper_ref").set_index("algorithm")
    assert true.loc["GA", "ORE"] == pytest.approx(5.0)
    assert paper.loc["GA", "ORE"] == 0.0
    assert paper.loc["PSO", "ORE"] == pytest.approx(100 * (121 - 105) / 105)
    assert true.loc["PSO", "WRE"] == pytest.approx(32.0)


def test_runs_without_a_schedule_are_counted_not_dropped(tmp_path):
    _store(tmp_path).close()
    rep = build_report(tmp_path / "s.sqlite")
    pso = rep.true_table.set_index("algorithm").loc["PSO"]
    assert (pso["runs"], pso["feasible"], pso["no_schedule"], pso["errors"]) == (4, 2, 1, 1)
    assert pso["ARE"] == pytest.approx(26.5)


def test_an_ea_reference_takes_the_stronger_bound_of_its_eu_relaxation(tmp_path):
    with ResultStore.create(tmp_path / "s.sqlite", "h", {}) as store:
        store.put_instance("i", {"digest": "d", "n_robots": 2, "n_tasks": 5, "n_orders": 1})
        store.put_reference(ReferenceRow("i", EA, "EA", "cpsat", "time_limit", 150, 80))
        store.put_reference(ReferenceRow("i", "fixed/EU", "EU", "cpsat", "time_limit", 130, 120))
        store.put_run(_run("ga0", "GA", "ga", 140, 0))
        df = attach_references(runs_frame(store.runs(), store.instances()), store.references())
    assert df.loc[0, "ref"] == 140 and df.loc[0, "ref_bound"] == 120
    assert not df.loc[0, "ref_proven"]
