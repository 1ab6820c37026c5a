"""``lbbd`` proves the same optima as CP-SAT, within its time limit, with verified schedules."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.errors import SolverError
from easdst.result import Variant
from easdst.solvers import solve
from easdst.verify import verify
from formulation.lbbd import Evaluator, solve_fixed_assignment
from tests.formulation.optima_cases import SEEDS, Case, proven_optima, random_case

FIXED = [c for c in proven_optima() if c.variant.sequence == "fixed"]


@pytest.mark.parametrize("case", FIXED, ids=lambda c: c.id)
def test_lbbd_proves_the_shipped_optimum(case: Case) -> None:
    res = solve(case.ci, "lbbd", case.variant, time_limit=30)  # solve() verifies the schedule
    assert res.status == "optimal" and res.objective == case.optimum == res.bound


@pytest.mark.parametrize("partition", [True, False], ids=["partition-rush", "master-only"])
@pytest.mark.parametrize("seed", SEEDS)
def test_lbbd_proves_the_cpsat_optimum_on_random_instances(seed: int, partition: bool) -> None:
    case = random_case(seed)
    if case is None:
        pytest.skip("CP-SAT proves this instance infeasible")
    params = {"partition": partition, "rush": partition}
    res = solve(case.ci, "lbbd", case.variant, time_limit=30, params=params)
    assert res.status == "optimal" and res.objective == case.optimum
    assert res.schedule is not None and verify(res.schedule, case.ci, case.variant).ok


def test_fixed_assignment_subproblem_matches_the_dp_when_capacity_is_loose() -> None:
    ci = synthetic(seed=5, robots=2, tasks=6, capacity=2, battery=0.15)
    variant = Variant("fixed", "full")
    assign = np.array([0, 1, 0, 1, 0, 1])
    ev = Evaluator(ci, variant)
    got = ev.evaluate(assign)
    status, value, _, sched = solve_fixed_assignment(ci, variant, assign, 0, ci.horizon(), 10)
    assert status == "optimal" and sched is not None and got is not None
    assert value is not None and value <= got.makespan
    assert verify(sched.schedule(ci), ci, variant).ok


def test_lbbd_respects_its_time_limit_as_wall_time() -> None:
    ci = synthetic(seed=2, robots=3, tasks=14, capacity=1, battery=0.1)
    # Numba compiles on first use (then cached): warm up along the same path with time to
    # spare, so no kernel is left to the timed call (on a cold cache a 2 s warm-up stopped
    # inside compilation, and the timed call compiled the rush's kernels: 22 s)
    solve(ci, "lbbd", Variant(), time_limit=60.0)
    t0 = time.perf_counter()
    res = solve(ci, "lbbd", Variant(), time_limit=2.0)
    assert time.perf_counter() - t0 < 4.0
    assert res.bound is not None and res.objective is not None and res.bound <= res.objective


def test_lbbd_refuses_free_sequences_with_a_fix() -> None:
    with pytest.raises(SolverError, match="sequence=fixed"):
        solve(synthetic(seed=0), "lbbd", Variant("free", "full"), time_limit=1)


def test_registry_chain_ig_then_lbbd_keeps_the_limit_and_never_loses_igs_schedule() -> None:
    ci = synthetic(seed=3, robots=3, tasks=12, capacity=1, battery=0.2)
    variant = Variant("fixed", "full")
    solve(ci, "ig", variant, time_limit=0.2)  # Numba compiles on first use (then cached)
    solve(ci, "lbbd", variant, time_limit=0.5)
    ig = solve(ci, "ig", variant, time_limit=0.5, seed=0)
    t0 = time.perf_counter()
    res = solve(ci, "lbbd", variant, time_limit=2.0, seed=0, params={"warm_ig": 0.5})
    assert time.perf_counter() - t0 < 4.0
    info = res.stats["warm_ig"]
    assert info["seconds"] == 0.5 and info["objective"] is not None
    assert res.objective is not None and ig.objective is not None
    assert res.objective <= info["objective"]
    assert res.bound is not None and res.bound <= res.objective
    assert res.schedule is not None and verify(res.schedule, ci, variant).ok


@pytest.mark.parametrize("bad", [-1, "soon", True])
def test_registry_refuses_a_bad_warm_ig_with_the_field(bad: object) -> None:
    with pytest.raises(SolverError, match="warm_ig"):
        solve(synthetic(seed=0), "lbbd", Variant("fixed", "full"), params={"warm_ig": bad})


def test_lbbd_takes_its_parameters_as_strings_from_the_command_line() -> None:
    ci = synthetic(seed=0, robots=2, tasks=4)
    params = {"partition": "false", "rush": "false", "warm_ig": "0"}
    res = solve(ci, "lbbd", Variant("fixed", "full"), time_limit=5, params=params)
    assert res.status == "optimal" and res.stats["warm_ig"]["seconds"] == 0.0


@pytest.mark.slow  # about 10 s: CP-SAT's proof, then lbbd's
def test_lbbd_proves_the_cpsat_optimum_with_six_robots_by_the_early_rush() -> None:
    from easdst.compile import compile_instance
    from easdst.generate import generate

    # paper-c N = 6 (above the old rush limit of 4): CP-SAT proves 3785 in about 5 s
    ci = compile_instance(generate("paper-c", robots=6, tasks=7, seed=1))
    variant = Variant("fixed", "full")
    opt = solve(ci, "cpsat", variant, time_limit=60)
    assert opt.status == "optimal"
    res = solve(ci, "lbbd", variant, time_limit=30)
    assert res.status == "optimal" and res.objective == opt.objective == res.bound
    assert res.stats["rush"]["stages"], "the early rush ran"
    assert res.schedule is not None and verify(res.schedule, ci, variant).ok


def test_rush_stages_jump_only_as_far_as_the_last_two_predict_and_never_past_the_incumbent():
    from formulation.lbbd import RUSH_JUMP_MAX_STEPS, RUSH_JUMP_SHARE, _next_target

    # fewer than two stages done, or stages too short to extrapolate: one step
    assert _next_target(5000, 50, 5200, [(5000, 10**6, 1.0)], 100.0) == 5050
    tiny = [(4950, 5 * 10**3, 0.01), (5000, 10**6, 1.0)]
    assert _next_target(5000, 50, 6000, tiny, 100.0) == 5050
    # nodes double per 50 ds at 5e5 nodes/s: 1e6 * 2^k <= share * 100 s * 5e5/s
    done = [(4950, 5 * 10**5, 1.0), (5000, 10**6, 2.0)]
    reach = 5000 + int(math.log2(RUSH_JUMP_SHARE * 100.0 / 2) * 50)
    assert _next_target(5000, 50, 6000, done, 100.0) == min(reach, 5000 + 50 * RUSH_JUMP_MAX_STEPS)
    assert _next_target(5000, 50, 6000, done, 100.0) > 5050
    assert _next_target(5000, 50, 6000, done, 10**6) == 5000 + 50 * RUSH_JUMP_MAX_STEPS
    assert _next_target(5000, 50, 5120, done, 100.0) == 5120  # capped at the incumbent
    assert _next_target(5000, 50, 6000, done, 0.1) == 5050  # no time to jump: one step
    flat = [(4950, 10**6, 2.0), (5000, 10**6, 2.0)]
    assert _next_target(5000, 50, 6000, flat, 100.0) == 5050  # no growth measured: one step
