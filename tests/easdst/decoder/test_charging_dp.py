"""The per-robot charging DP equals an independent single-robot CP-SAT model.

The CP-SAT model below is written for this test only (one robot, its tasks in a given order,
one optional detour before each task, charges anywhere at or after arrival, other robots'
bookings as fixed intervals on the chargers' cumulative, release times, deadlines): it shares
no code with the DP, so agreement on many random sequences checks the DP's exactness (full
charging) and the bracket relaxation <= optimum <= restriction (partial charging).
"""

from __future__ import annotations

import numpy as np
import pytest
from ortools.sat.python import cp_model

from easdst.compiled import CompiledInstance, synthetic
from easdst.decoder.charging_dp import RobotDP, robot_dp
from easdst.result import RobotSchedule, Schedule, Variant
from easdst.verify import verify

FULL, PARTIAL, EU = (
    Variant("fixed", "full"),
    Variant("fixed", "partial"),
    Variant("fixed", "full", "unaware"),
)


def cpsat_single_robot(
    ci: CompiledInstance,
    robot: int,
    seq: list[int],
    variant: Variant,
    bookings: dict[int, list[tuple[int, int]]] | None = None,
    release: list[int] | None = None,
) -> int | None:
    """Optimum end of ``robot`` doing ``seq`` in order (None: infeasible), solved by CP-SAT."""
    md = cp_model.CpModel()
    h = ci.horizon() + sum(release or [0])
    net, tnet = ci.leg_net(), ci.task_net()
    emax = int(ci.e_max[robot])
    prev_t: cp_model.LinearExprT = 0
    prev_e: cp_model.LinearExprT = int(ci.e0[robot])
    node = int(ci.start_node[robot])
    intervals: dict[int, list[cp_model.IntervalVar]] = {c: [] for c in range(ci.n_chargers)}
    end = None
    for k, j in enumerate(seq):
        pick = int(ci.pick_node[j])
        start = md.new_int_var(0, h, f"s{k}")
        e_in = md.new_int_var(-4 * emax, emax, f"ein{k}")
        direct = md.new_bool_var(f"d{k}")
        choices = [direct]
        md.add(start >= prev_t + int(ci.leg_time[node, pick])).only_enforce_if(direct)
        md.add(e_in == prev_e - int(net[node, pick])).only_enforce_if(direct)
        for c in range(ci.n_chargers if variant.aware else 0):
            on = md.new_bool_var(f"c{k}{c}")
            choices.append(on)
            cn, rate = int(ci.charger_node[c]), int(ci.charge_rate[c])
            q = md.new_int_var(0, emax, f"q{k}{c}")
            dur = md.new_int_var(0, h, f"dur{k}{c}")
            cs = md.new_int_var(0, h, f"cs{k}{c}")
            ce = md.new_int_var(0, 2 * h, f"ce{k}{c}")
            arr = prev_e - int(net[node, cn])
            md.add(arr >= 0).only_enforce_if(on)
            md.add(arr + q <= emax).only_enforce_if(on)
            if variant.charging == "full":
                md.add(arr + q == emax).only_enforce_if(on)
            md.add(rate * dur >= q).only_enforce_if(on)
            md.add(rate * dur <= q + rate - 1).only_enforce_if(on)
            md.add(cs >= prev_t + int(ci.leg_time[node, cn])).only_enforce_if(on)
            md.add(start >= cs + dur + int(ci.leg_time[cn, pick])).only_enforce_if(on)
            md.add(e_in == arr + q - int(net[cn, pick])).only_enforce_if(on)
            intervals[c].append(md.new_optional_interval_var(cs, dur, ce, on, f"i{k}{c}"))
        md.add_exactly_one(choices)
        if release is not None:
            md.add(start >= release[k])
        end = start + int(ci.task_time[j])
        md.add(end <= int(ci.deadline[ci.order_of[j]]))
        after = e_in - int(tnet[j])
        if variant.aware:
            md.add(after >= int(ci.reserve[j]))
        prev_t, prev_e, node = end, after, int(ci.drop_node[j])
    for c, ivs in intervals.items():
        fixed = [
            md.new_fixed_size_interval_var(s, e - s, "b") for s, e in (bookings or {}).get(c, [])
        ]
        if ivs:
            md.add_cumulative(ivs + fixed, [1] * (len(ivs) + len(fixed)), int(ci.capacity[c]))
    if end is None:
        return 0
    md.minimize(end)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 20  # not the wall clock: a correctness check
    status = solver.solve(md)
    if status == cp_model.INFEASIBLE:
        return None
    assert status == cp_model.OPTIMAL
    return int(round(solver.objective_value))


def _case(
    seed: int,
) -> tuple[CompiledInstance, list[int], dict[int, list[tuple[int, int]]], list[int]]:
    rng = np.random.default_rng(1000 + seed)
    ci = synthetic(
        seed=seed,
        robots=2,
        tasks=int(rng.integers(3, 7)),
        chargers=int(rng.integers(1, 3)),
        capacity=int(rng.integers(1, 3)),
        battery=float(rng.uniform(0.08, 0.3)),
        deadline_slack=float(rng.uniform(1.5, 5)),
    )
    seq = sorted(
        int(j)
        for j in rng.choice(ci.n_tasks, size=int(rng.integers(2, ci.n_tasks + 1)), replace=False)
    )
    books: dict[int, list[tuple[int, int]]] = {}
    for c in range(ci.n_chargers):
        books[c] = []  # per slot of the charger, disjoint bookings (other robots respect it)
        for _slot in range(int(ci.capacity[c])):
            t = int(rng.integers(0, 400))
            for _ in range(int(rng.integers(0, 4))):
                length = int(rng.integers(50, 600))
                books[c].append((t, t + length))
                t += length + int(rng.integers(0, 500))
    release = [int(rng.integers(0, 1500)) if rng.random() < 0.3 else 0 for _ in seq]
    return ci, seq, books, release


@pytest.mark.parametrize("seed", range(40))
def test_full_charging_dp_equals_single_robot_cpsat_with_bookings_and_releases(seed: int) -> None:
    ci, seq, books, release = _case(seed)
    for bk, rel in ((None, None), (books, release)):
        plan = robot_dp(ci, 0, seq, FULL, bookings=bk, release=rel)
        want = cpsat_single_robot(ci, 0, seq, FULL, bk, rel)
        assert (plan.end if plan else None) == want


@pytest.mark.parametrize("seed", range(40))
def test_partial_relaxation_and_restriction_bracket_the_single_robot_optimum(seed: int) -> None:
    ci, seq, _, _ = _case(seed)
    dp = RobotDP(ci, PARTIAL)
    want = cpsat_single_robot(ci, 0, seq, PARTIAL)
    low, plan = dp.bound(0, seq), dp.solve(0, seq)
    if want is None:
        assert plan is None
        return
    assert low is not None and low <= want
    assert plan is None or plan.end >= want


@pytest.mark.parametrize("seed", range(20))
def test_energy_unaware_dp_is_the_chain_of_legs_and_tasks(seed: int) -> None:
    ci, seq, _, _ = _case(seed)
    plan = robot_dp(ci, 1, seq, EU)
    assert (plan.end if plan else None) == cpsat_single_robot(ci, 1, seq, EU)


@pytest.mark.parametrize("seed", range(20))
def test_plans_with_each_others_bookings_verify_together(seed: int) -> None:
    ci, _, _, _ = _case(seed)
    for variant in (FULL, PARTIAL):
        dp = RobotDP(ci, variant)
        tasks = [list(range(0, ci.n_tasks, 2)), list(range(1, ci.n_tasks, 2))]
        books: dict[int, list[tuple[int, int]]] = {}
        robots = []
        for r in range(ci.n_robots):
            plan = dp.solve(r, tasks[r], bookings=books)
            if plan is None:
                break
            for c, s, e in plan.bookings(ci):
                books.setdefault(c, []).append((s, e))
            robots.append(RobotSchedule(r, plan.events(ci)))
        else:
            report = verify(Schedule(robots), ci, variant)
            rules = report.rules() - {"order-sequence"}  # Eq 17 couples robots: not the DP's
            assert not rules, report.errors


@pytest.mark.parametrize("seed", range(20))
def test_monotone_bound_never_exceeds_the_exact_value_of_a_superset(seed: int) -> None:
    ci, seq, _, _ = _case(seed)
    for variant in (FULL, PARTIAL):
        mono = RobotDP(ci, variant, monotone=True)
        exact = RobotDP(ci, variant)
        superset = list(range(ci.n_tasks))
        want = cpsat_single_robot(ci, 0, superset, variant)
        if want is None:
            continue
        if variant == FULL:
            assert exact.bound(0, superset) == want
        for sub in (seq, seq[:1], seq[1:], superset):
            low = mono.bound(0, sub)
            assert low is not None and low <= want


def test_a_robot_without_tasks_ends_at_zero() -> None:
    ci = synthetic(seed=0)
    plan = robot_dp(ci, 0, [], FULL)
    assert plan is not None and plan.end == 0 and plan.events(ci) == []
