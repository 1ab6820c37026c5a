"""Lower bounds of formulation.bounds are valid: never above a proven optimum."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.result import Variant
from easdst.solvers import solve
from formulation.bounds import (
    bound_ladder,
    charger_bound,
    lower_bound,
    partition_bound,
    shortest_times,
    single_task_bound,
    work_bound,
)
from formulation.flow_lp import first_charge_floor, flow_lp_bound, split_bounds, splits
from tests.formulation.optima_cases import SEEDS, Case, proven_optima, random_case

VARIANTS = [
    Variant("fixed", "full"),
    Variant("free", "partial"),
    Variant("fixed", "full", "unaware"),
    Variant("free", "full", "unaware"),
]


def test_shortest_times_obey_the_triangle_inequality_and_never_exceed_a_leg() -> None:
    ci = synthetic(seed=3, robots=2, tasks=5)
    dist = shortest_times(ci)
    assert (dist <= ci.leg_time).all()
    n = ci.n_nodes
    for k in range(n):
        assert (dist <= dist[:, [k]] + dist[[k], :]).all()


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.label())
def test_lower_bound_never_exceeds_the_proven_optimum(seed: int, variant: Variant) -> None:
    ci = synthetic(seed=seed, robots=1 + seed % 3, tasks=5, capacity=1, battery=0.1 + 0.05 * seed)
    res = solve(ci, "cpsat", variant, time_limit=20)
    assert res.status == "optimal" and res.objective is not None
    assert single_task_bound(ci) <= res.objective
    assert work_bound(ci, variant) <= res.objective
    assert charger_bound(ci, variant) <= res.objective
    assert lower_bound(ci, variant) <= res.objective


def test_work_bound_counts_forced_charging() -> None:
    ci = synthetic(seed=0, robots=2, tasks=5, battery=0.1)
    empty = ci.replace(e0=np.zeros(ci.n_robots, dtype=np.int64))
    ea, eu = Variant("fixed", "full"), Variant("fixed", "full", "unaware")
    # with empty batteries all energy must be charged, so the EA bound grows; EU ignores energy
    assert work_bound(empty, ea) > work_bound(ci, ea)
    assert work_bound(empty, eu) == work_bound(ci, eu)


def test_charger_bound_grows_when_the_fleet_must_charge_more() -> None:
    ci = synthetic(seed=0, robots=2, tasks=5, battery=0.1)
    empty = ci.replace(e0=np.zeros(ci.n_robots, dtype=np.int64))
    ea = Variant("fixed", "full")
    assert charger_bound(empty, ea) > charger_bound(ci, ea) >= 0
    assert charger_bound(empty, Variant("fixed", "full", "unaware")) == 0


# ------------------------------------------------------------------ issue 13: the ladder


@pytest.mark.parametrize("case", proven_optima(), ids=lambda c: c.id)
def test_every_rung_of_the_ladder_is_at_most_the_shipped_optimum(case: Case) -> None:
    for rung in bound_ladder(case.ci, case.variant):
        assert rung.value is None or rung.value <= case.optimum, rung


@pytest.mark.parametrize("seed", SEEDS)
def test_every_rung_is_at_most_the_cpsat_optimum_on_random_instances(seed: int) -> None:
    case = random_case(seed)
    if case is None:
        pytest.skip("CP-SAT proves this instance infeasible")
    for rung in bound_ladder(case.ci, case.variant):
        assert rung.value is None or rung.value <= case.optimum, rung
    assert lower_bound(case.ci, case.variant) <= case.optimum


def test_flow_lp_is_at_least_the_work_bound_without_energy() -> None:
    ci = synthetic(seed=4, robots=3, tasks=7)
    eu = Variant("fixed", "full", "unaware")
    assert flow_lp_bound(ci, eu) >= work_bound(ci, eu) - 1


def _unordered_case() -> Case:
    return next(c for c in proven_optima() if c.id == "unordered-r3-t7-s8:fixed/full/EA")


def test_the_charge_split_rises_far_above_the_flow_lp_where_charges_are_long_and_stays_valid():
    case = _unordered_case()
    rungs = {b.name: b.value for b in bound_ladder(case.ci, case.variant)}
    # measured: flow LP 2853, split 7420, optimum 8486 (a charge costs a robot 40 % of it)
    assert rungs["flow-lp"] is not None and rungs["flow-split"] is not None
    assert rungs["flow-lp"] + 1000 < rungs["flow-split"] <= case.optimum


def test_a_charge_split_stopped_early_still_gives_at_least_the_lp():
    case = _unordered_case()
    lp, _, split, _ = split_bounds(case.ci, case.variant)
    assert split > lp
    _, _, early, _ = split_bounds(case.ci, case.variant, seconds=0.0)
    assert early in (0, lp) or lp <= early <= split  # 0: not even the LP in time


def test_the_charge_split_applies_only_to_full_charging_with_a_positive_first_charge():
    ci = _unordered_case().ci
    assert first_charge_floor(ci).max() > 0 and splits(ci, Variant("fixed", "full"))
    assert not splits(ci, Variant("fixed", "partial"))
    assert not splits(ci, Variant("fixed", "full", "unaware"))
    full = ci.replace(e0=ci.e_max.copy())  # a full battery: a charge may be as short as a leg
    assert not splits(full, Variant("fixed", "full"))


def test_partition_bound_is_only_offered_for_fixed_sequences() -> None:
    ci = synthetic(seed=1, robots=2, tasks=5)
    assert partition_bound(ci, Variant("free", "full")) is None
    assert partition_bound(ci, Variant("fixed", "full")) is not None


@pytest.mark.parametrize("seed", SEEDS)
def test_column_generation_bound_never_exceeds_the_optimum(seed: int) -> None:
    from formulation.colgen import ColumnBound

    case = random_case(seed)
    if case is None or (case.variant.aware and case.variant.charging == "partial"):
        pytest.skip("infeasible, or partial charging (not covered by the column bound)")
    cb = ColumnBound(case.ci, case.variant)
    value = cb.bound(lower_bound(case.ci, case.variant), case.optimum + 200, 20)
    assert value <= case.optimum


def test_bound_ladder_under_a_work_rule_is_identical_on_a_loaded_machine() -> None:
    import subprocess
    import sys

    from easdst.compile import compile_instance
    from easdst.generate import generate
    from easdst.stop import Stop

    # paper-c N = 6, M = 16: the flow LP and part of the charge split's branch and bound fit
    # in 0.13 deterministic seconds (the whole split needs about 0.15)
    ci = compile_instance(generate("paper-c", robots=6, tasks=16, seed=0))
    variant = Variant("fixed", "full")

    def ladder() -> list[tuple[str, int | None, float | None]]:
        rungs = bound_ladder(ci, variant, stop=Stop(work=0.13))
        return [(b.name, b.value, b.work) for b in rungs]

    quiet = ladder()
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        loaded = ladder()
    finally:
        for p in burners:
            p.kill()
            p.wait()
    assert quiet == loaded
    values = {name: value for name, value, _ in quiet}
    whole = {b.name: b.value for b in bound_ladder(ci, variant, lp_seconds=None)}
    assert values["flow-lp"] == whole["flow-lp"]
    assert values["flow-lp"] < values["flow-split"] < whole["flow-split"]  # the budget binds
    work = {name: w for name, _, w in quiet}
    assert work["flow-split"] is not None and work["flow-split"] <= 0.13 * 1.05
    assert work["dp-single"] is None  # the rungs that always run to their end
