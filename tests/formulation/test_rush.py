"""The early-rush enumeration never loses an optimal assignment and its bounds never overstate."""

from __future__ import annotations

import time

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.result import Variant
from easdst.solvers import solve
from formulation.rush import CompiledRush, RushEnumeration, _rush_value
from tests.formulation.optima_cases import SEEDS, Case, proven_optima, random_case

FIXED = [c for c in proven_optima() if c.variant.sequence == "fixed" and c.ci.n_tasks <= 12]


def _check(case: Case) -> None:
    en = RushEnumeration(case.ci, case.variant)
    assert en.partition_bound() <= case.optimum
    cands = en.candidates(case.optimum + 1, time.perf_counter() + 60)
    assert cands is not None and cands, "the optimal assignment must be a candidate"
    assert cands[0].value <= case.optimum
    fast = CompiledRush(case.ci, case.variant).search(case.optimum + 1, 10**9)
    assert fast is not None
    assert sorted(c.value for c in fast) == sorted(c.value for c in cands)
    opt = solve(case.ci, "cpsat", case.variant, time_limit=20)
    assert opt.schedule is not None
    assign = np.array(opt.schedule.assignment(case.ci.n_tasks))
    # CP-SAT's optimal assignment is listed, with a bound that does not exceed the optimum
    mine = [c.value for c in cands if (c.assign == assign).all()]
    assert mine and mine[0] <= case.optimum


@pytest.mark.parametrize("case", FIXED, ids=lambda c: c.id)
def test_rush_keeps_the_optimal_assignment_of_every_shipped_instance(case: Case) -> None:
    _check(case)


@pytest.mark.parametrize("seed", SEEDS)
def test_rush_keeps_the_optimal_assignment_on_random_instances(seed: int) -> None:
    case = random_case(seed)
    if case is None:
        pytest.skip("CP-SAT proves this instance infeasible")
    _check(case)


def test_rush_value_orders_the_intervals_on_the_free_slots() -> None:
    n_opt = np.array([1, 1])
    rel, dur, tail = np.array([[0], [0]]), np.array([[10], [10]]), np.array([[5], [0]])
    # one slot: the interval with the tail goes first (15, then 20), not last (25)
    assert _rush_value(n_opt, rel, dur, tail, 1, 1 << 40) == 20
    # two slots: both at once
    assert _rush_value(n_opt, rel, dur, tail, 2, 1 << 40) == 15
    # a release time and a second option that is shorter but later
    n_opt = np.array([2, 1])
    rel, dur, tail = np.array([[0, 12], [0, 0]]), np.array([[10, 2], [10, 0]]), np.zeros((2, 2))
    assert _rush_value(n_opt, rel, dur, tail.astype(np.int64), 1, 1 << 40) == 14


def test_rush_raises_the_bound_when_robots_queue_for_one_slot() -> None:
    ci = synthetic(seed=4, robots=3, tasks=7, capacity=1, battery=0.1)
    variant = Variant("fixed", "full")
    en = RushEnumeration(ci, variant)
    res = solve(ci, "cpsat", variant, time_limit=20)
    assert res.status == "optimal" and res.objective is not None
    cands = en.candidates(int(res.objective) + 1, time.perf_counter() + 60)
    assert cands is not None and cands
    # measured: partition bound 959, rush 1007 = the optimum
    assert en.partition_bound() < cands[0].value <= res.objective
