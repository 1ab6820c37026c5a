"""The early-rush enumeration never loses an optimal assignment and its bounds never overstate."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.result import Variant
from easdst.solvers import solve
from formulation.rush import CompiledRush, RushEnumeration, _rush_bb, _rush_value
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


def _brute_rush(n_opt, rel, dur, tail, late, chg, caps):  # type: ignore[no-untyped-def]
    """Every option choice and every order, list-scheduled on each charger's slots."""
    best = 1 << 62
    n = len(n_opt)
    for choice in itertools.product(*[range(k) for k in n_opt]):
        for order in itertools.permutations(range(n)):
            free = [[0] * int(c) for c in caps]
            worst = 0
            for i in order:
                o, c = choice[i], int(chg[i, choice[i]])
                if not free[c]:
                    worst = 1 << 62
                    break
                s = min(range(len(free[c])), key=lambda q: free[c][q])
                free[c][s] = max(free[c][s], int(rel[i, o])) + int(dur[i, o])
                if free[c][s] > late[i, o]:
                    worst = 1 << 62
                    break
                worst = max(worst, free[c][s] + int(tail[i, o]))
            best = min(best, worst)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_rush_branch_and_bound_equals_every_order_list_scheduled(seed: int) -> None:
    rng = np.random.default_rng(seed)
    work = np.zeros(1, dtype=np.int64)
    for _ in range(100):
        n, n_ch, k = int(rng.integers(1, 5)), int(rng.integers(1, 3)), 3
        caps = rng.integers(0 if n_ch > 1 else 1, 3, n_ch).astype(np.int64)
        n_opt = rng.integers(1, k + 1, n).astype(np.int64)
        rel, dur = rng.integers(0, 20, (n, k)), rng.integers(0, 15, (n, k))
        tail, late = rng.integers(0, 20, (n, k)), rng.integers(10, 60, (n, k))
        chg = rng.integers(0, n_ch, (n, k))
        want = _brute_rush(n_opt, rel, dur, tail, late, chg, caps)
        stop = int(rng.integers(want - 5, want + 10)) if want < 1 << 40 else 1 << 40
        got = _rush_bb(n_opt, rel, dur, tail, late, chg, caps, stop, -1, work)
        assert got == min(want, stop)
        # with a floor: some schedule value <= floor, or the exact value above it
        floor = int(rng.integers(0, 60))
        got = _rush_bb(n_opt, rel, dur, tail, late, chg, caps, 1 << 40, floor, work)
        want = min(want, 1 << 40)
        assert (want <= got <= floor) if want <= floor else got == want


def _paper_c(robots: int, tasks: int, seed: int) -> Case:
    from easdst.compile import compile_instance
    from easdst.generate import generate

    ci = compile_instance(generate("paper-c", robots=robots, tasks=tasks, seed=seed))
    variant = Variant("fixed", "full")
    res = solve(ci, "cpsat", variant, time_limit=60)
    assert res.status == "optimal" and res.objective is not None
    return Case(f"paper-c-n{robots}-m{tasks}-s{seed}", ci, variant, int(res.objective))


def test_rush_keeps_the_optimal_assignment_with_six_robots_on_two_chargers() -> None:
    # paper-c: 6 robots that all must charge, 2 chargers of capacity 2 (CP-SAT: 2-3 s)
    case = _paper_c(6, 6, 1)
    _check(case)
    en = CompiledRush(case.ci, case.variant)
    cands = en.search(case.optimum + 1, 10**9)
    assert cands is not None and cands
    # measured: partition bound 3344; the rush (per charger) reaches the optimum 3449
    assert en.partition_bound() < cands[0].value <= case.optimum
