"""CP-SAT model: warm starts, hints, limits, infeasibility, symmetry breaking."""

from __future__ import annotations

import numpy as np
import pytest
from ortools.sat.python import cp_model

from easdst.compiled import CompiledInstance, synthetic
from easdst.decoder import to_result
from easdst.decoder.plain import decode
from easdst.errors import SolverError
from easdst.result import Result, Variant
from easdst.solvers import solve
from formulation.common import canonical_robot_order, plan_to_schedule, schedule_to_plan
from formulation.cpsat import CpSatModel

#: Deterministic budgets for the tests that expect a proof (SPEC 13: no wall clock decides a
#: correctness test): CP-SAT deterministic seconds, HiGHS branch-and-bound nodes.
PROOF_WORK = {"cpsat": 30.0, "milp": 100_000}
FIXED_FULL = Variant("fixed", "full")


def feasible_particles(compiled: CompiledInstance, count: int, seed: int = 0) -> list[Result]:
    """Decoded random particles that are feasible (fixed sequence, full charging)."""
    rng = np.random.default_rng(seed)
    out: list[Result] = []
    for _ in range(200):
        decoded = decode(compiled, rng.integers(0, compiled.n_robots, size=compiled.n_tasks))
        if decoded.feasible:
            out.append(to_result(compiled, decoded, "decoder", FIXED_FULL))
        if len(out) == count:
            break
    assert out, "no feasible particle to warm-start from"
    return out


@pytest.mark.parametrize("variant", [FIXED_FULL, Variant("free", "partial")])
def test_cpsat_accepts_a_decoder_schedule_as_a_complete_feasible_hint(variant: Variant) -> None:
    compiled = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    for hint in feasible_particles(compiled, 3):
        fixed = solve(
            compiled,
            "cpsat",
            variant,
            warm_start=hint,
            work=10.0,
            params={"fix_variables_to_their_hinted_value": True},
        )
        assert fixed.stats["start"] == "warm_start"
        assert fixed.stats["cp_status"] == "OPTIMAL"  # the hint satisfies every constraint
        assert fixed.objective is not None and hint.objective is not None
        assert fixed.objective <= hint.objective


def test_warm_started_cpsat_is_never_worse_than_its_hint() -> None:
    compiled = synthetic(seed=5, robots=4, tasks=12, capacity=1, battery=0.2)
    for hint in feasible_particles(compiled, 3, seed=1):
        for limit in (0.01, 0.5):
            res = solve(
                compiled, "cpsat", Variant("free", "full"), warm_start=hint, time_limit=limit
            )
            assert res.objective is not None and hint.objective is not None
            assert res.objective <= hint.objective
            assert res.bound is not None and res.bound <= res.objective


def test_hint_round_trips_through_schedule_and_plan() -> None:
    compiled = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    hint = feasible_particles(compiled, 1)[0]
    plan = schedule_to_plan(compiled, hint.schedule)  # type: ignore[arg-type]
    assert plan is not None
    again = schedule_to_plan(compiled, plan_to_schedule(compiled, plan))
    assert again == plan


def test_time_limited_run_reports_a_bound_below_its_objective() -> None:
    compiled = synthetic(seed=11, robots=3, tasks=14, capacity=1, battery=0.2)
    res = solve(compiled, "cpsat", Variant("free", "partial"), time_limit=0.5)
    assert res.status in ("feasible", "optimal")
    assert res.objective is not None and res.bound is not None
    assert res.bound <= res.objective
    assert (res.status == "optimal") == (res.bound == res.objective)


def test_impossible_deadline_is_reported_infeasible() -> None:
    compiled = synthetic(seed=2, robots=2, tasks=4)
    tight = compiled.replace(deadline=np.full(compiled.n_orders, int(compiled.task_time.max()) + 1))
    for solver in ("cpsat", "milp"):
        res = solve(tight, solver, FIXED_FULL, work=PROOF_WORK[solver])
        assert res.status == "infeasible" and res.schedule is None


def test_deadline_that_only_search_can_refute_is_reported_infeasible() -> None:
    compiled = synthetic(seed=1, robots=2, tasks=5, battery=0.3)
    best = solve(compiled, "cpsat", FIXED_FULL, work=PROOF_WORK["cpsat"])
    assert best.status == "optimal" and best.objective is not None
    # every order due one ds before the optimum: the bounds alone cannot see it
    tight = compiled.replace(
        deadline=np.full(compiled.n_orders, best.objective - 1), ordered_orders=False
    )
    for solver in ("cpsat", "milp"):
        res = solve(tight, solver, FIXED_FULL, work=PROOF_WORK[solver])
        assert res.status == "infeasible"


def test_unknown_cpsat_parameter_is_a_solver_error() -> None:
    with pytest.raises(SolverError, match="no_such_parameter"):
        solve(synthetic(seed=0), "cpsat", FIXED_FULL, params={"no_such_parameter": 1})


def _optimum(model: CpSatModel) -> int:
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 30  # SPEC 13: no wall clock in a correctness test
    assert solver.solve(model.model) == cp_model.OPTIMAL
    return int(solver.objective_value)


def test_symmetry_breaking_keeps_the_optimum_of_identical_robots() -> None:
    base = synthetic(seed=6, robots=3, tasks=5, capacity=1, battery=0.15)
    compiled = base.replace(start_node=[0, 0, 0], e0=[int(base.e0[0])] * 3)
    for variant in (FIXED_FULL, Variant("free", "partial")):
        args = (compiled, variant, int(compiled.deadline.max()), 0)
        assert _optimum(CpSatModel(*args)) == _optimum(CpSatModel(*args, symmetry=False))


def test_canonical_robot_order_sorts_identical_robots_by_first_task() -> None:
    base = synthetic(seed=6, robots=3, tasks=6)
    compiled = base.replace(start_node=[0, 0, 0], e0=[int(base.e0[0])] * 3)
    plan = schedule_to_plan(compiled, feasible_particles(compiled, 1)[0].schedule)  # type: ignore[arg-type]
    assert plan is not None
    firsts = [
        min((v.task for v in s), default=compiled.n_tasks)
        for s in canonical_robot_order(compiled, plan).robots
    ]
    assert firsts == sorted(firsts)


@pytest.mark.parametrize("variant", [FIXED_FULL, Variant("free", "partial")])
def test_optional_workload_constraints_keep_the_optimum(variant: Variant) -> None:
    compiled = synthetic(seed=1, robots=2, tasks=5, capacity=1, battery=0.12)
    plain = solve(compiled, "cpsat", variant, work=30.0)
    strong = solve(compiled, "cpsat", variant, work=30.0, params={"workload": True})
    assert plain.status == strong.status == "optimal"
    assert plain.objective == strong.objective


def test_workload_constraints_accept_a_complete_hint() -> None:
    compiled = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    for hint in feasible_particles(compiled, 2):
        fixed = solve(
            compiled,
            "cpsat",
            FIXED_FULL,
            warm_start=hint,
            work=10.0,
            params={"fix_variables_to_their_hinted_value": True, "workload": True},
        )
        assert fixed.stats["cp_status"] == "OPTIMAL"


def test_root_bound_of_an_aware_variant_includes_its_unaware_relaxation() -> None:
    from formulation.bounds import lower_bound
    from formulation.common import root_bound

    compiled = synthetic(seed=5, robots=4, tasks=12, capacity=1, battery=0.2)
    for variant in (FIXED_FULL, Variant("free", "partial")):
        eu = Variant(variant.sequence, variant.charging, "unaware")
        assert root_bound(compiled, variant) == max(
            lower_bound(compiled, variant), lower_bound(compiled, eu)
        )


@pytest.mark.parametrize("solver", ["cpsat", "milp"])
def test_time_limit_is_wall_time_of_the_whole_solve(solver: str) -> None:
    import time

    from easdst.solvers import get_solver

    get_solver(solver)  # import the module (and its solver library) before the clock starts
    # and load what a first solve of a process loads (HiGHS, the DP kernels from Numba's cache:
    # the first CP-SAT call measured 1.22-1.27 s against 1.03-1.05 s for the next ones)
    solve(synthetic(seed=1, robots=2, tasks=4), solver, Variant("free", "partial"), time_limit=1.0)
    compiled = synthetic(seed=5, robots=6, tasks=40, capacity=1, battery=0.2)
    t0 = time.perf_counter()
    res = solve(compiled, solver, Variant("free", "partial"), time_limit=1.0)
    # the contract (issue 32): a limit of T ends within 1.25 T + 1 s, also on a loaded machine
    # (CP-SAT took 1.56 s here beside two study workers); before, the MILP spent its whole
    # limit in HiGHS after building the model (Scenario B: 71 s for --time-limit 20)
    assert res.runtime_s <= 1.25 * 1.0 + 1.0
    assert time.perf_counter() - t0 < 1.25 * 1.0 + 1.0 + 0.5  # the registry's verify included
    assert res.objective is not None and res.bound is not None and res.bound <= res.objective


@pytest.mark.parametrize("solver", ["cpsat", "milp"])
def test_a_limit_spent_before_the_solver_starts_returns_the_start_plan(solver: str) -> None:
    compiled = synthetic(seed=5, robots=4, tasks=12, capacity=1, battery=0.2)
    res = solve(compiled, solver, FIXED_FULL, time_limit=1e-6)
    assert res.stats["start"] == "greedy"
    assert res.stats["termination"].startswith("time limit while")
    assert res.status == "feasible" and res.schedule is not None
    assert res.verified is True


def _budget(seconds: float) -> object:
    from easdst.stop import Clock, Stop
    from formulation.common import Budget

    return Budget(Clock(Stop(time_limit=seconds)))


def _frame(plan: object, bound: int) -> object:
    from formulation.common import Frame

    return Frame(plan, "greedy" if plan is not None else "horizon", 900, bound)  # type: ignore[arg-type]


def test_exact_result_without_plan_or_proof_is_no_solution_with_the_root_bound() -> None:
    from formulation.common import NO_SOLUTION, Outcome, exact_result

    compiled = synthetic(seed=3, robots=3, tasks=7)
    res = exact_result(
        compiled, "cpsat", FIXED_FULL, _frame(None, 400), Outcome(bound=350), _budget(1.0), {}
    )  # type: ignore[arg-type]
    assert res.status == NO_SOLUTION and res.schedule is None and res.objective is None
    assert res.bound == 400  # the largest valid bound: the root bound beats the solver's


def test_exact_result_is_optimal_only_when_the_bound_meets_the_objective() -> None:
    from formulation.common import Outcome, exact_result

    compiled = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    plan = schedule_to_plan(compiled, feasible_particles(compiled, 1)[0].schedule)  # type: ignore[arg-type]
    assert plan is not None
    span = plan.makespan(compiled)
    fr = _frame(plan, span - 10)
    below = exact_result(compiled, "cpsat", FIXED_FULL, fr, Outcome(plan, span - 5), _budget(1), {})  # type: ignore[arg-type]
    assert below.status == "feasible" and below.bound == span - 5
    met = exact_result(compiled, "cpsat", FIXED_FULL, fr, Outcome(plan, span), _budget(1), {})  # type: ignore[arg-type]
    assert met.status == "optimal" and met.bound == met.objective == span
    with pytest.raises(RuntimeError, match="bound"):
        exact_result(compiled, "cpsat", FIXED_FULL, fr, Outcome(plan, span + 1), _budget(1), {})  # type: ignore[arg-type]
    with pytest.raises(RuntimeError, match="infeasible"):
        exact_result(compiled, "cpsat", FIXED_FULL, fr, Outcome(infeasible=True), _budget(1), {})  # type: ignore[arg-type]
