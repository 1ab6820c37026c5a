"""Greedy dispatch: valid schedules for every variant, earliest-finish choice, EU stats."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.decoder.greedy import greedy_assignment
from easdst.decoder.reference import Decoder, Plan, decode
from easdst.result import Variant
from easdst.solvers import solve
from easdst.verify import verify

VARIANTS = [
    Variant(),
    Variant(energy="unaware"),
    Variant(sequence="free"),
    Variant(charging="partial"),
]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.label())
def test_greedy_passes_verify(seed, variant):
    ci = synthetic(seed, robots=3, tasks=10, orders=3, chargers=2, deadline_slack=20)
    result = solve(ci, "greedy", variant)
    assert result.status == "feasible"
    report = verify(result.schedule, ci, variant)
    assert report.ok, report.errors
    assert report.makespan == result.objective
    assert result.verified


def test_greedy_gives_each_task_to_the_robot_that_finishes_it_first():
    ci = synthetic(7, robots=3, tasks=9, orders=2, deadline_slack=20, ordered_orders=False)
    assign = greedy_assignment(ci)
    decoder = Decoder(ci)
    for o in range(ci.n_tasks):
        ends = []
        for r in range(ci.n_robots):
            plan = decoder.plan(r, o)
            ends.append(plan.end if isinstance(plan, Plan) else np.inf)
        assert ends[assign[o]] == min(ends)
        decoder.commit(int(assign[o]), decoder.plan(int(assign[o]), o))  # type: ignore[arg-type]


def test_greedy_eu_reports_planned_and_executed_makespan():
    ci = synthetic(1, robots=2, tasks=8, orders=2, deadline_slack=20, battery=0.05)
    result = solve(ci, "greedy", Variant(energy="unaware"))
    assert result.execution is not None and result.execution.failures >= 0
    assert result.execution.planned_makespan == result.objective
    assert (
        result.execution.planned_makespan
        == decode(ci, greedy_assignment(ci, False), energy_aware=False).makespan
    )


def test_greedy_reports_infeasible_without_a_schedule():
    ci = synthetic(1, robots=2, tasks=5)
    heavy = ci.replace(task_energy=ci.task_energy * 1000)
    result = solve(heavy, "greedy")
    assert result.status == "infeasible" and result.schedule is None and result.message


def test_greedy_keeps_orders_in_sequence_where_earliest_finish_would_not():
    repaired = 0
    for seed in range(60):
        ci = synthetic(seed, robots=3, tasks=9, orders=3, deadline_slack=50, ordered_orders=False)
        ordered = ci.replace(ordered_orders=True)
        blind = decode(ordered, greedy_assignment(ci))
        if blind.reason and "sequence" in blind.reason:
            assert decode(ordered, greedy_assignment(ordered)).feasible
            repaired += 1
    assert repaired >= 1


def test_greedy_passes_verify_on_the_paper_validation_case():
    from easdst.compile import compile_instance
    from easdst.generate import generate

    ci = compile_instance(generate("paper-validation", seed=0))
    for variant in (Variant(), Variant(energy="unaware")):
        result = solve(ci, "greedy", variant)
        if result.status == "feasible":
            assert verify(result.schedule, ci, variant).ok
        else:
            assert result.schedule is None and result.message
