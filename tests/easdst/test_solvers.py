"""The registry's contract (issue 32, SPEC sections 6 and 13): one stop rule for every solver,
work budgets that no load can move, wall limits kept, never worse than the warm start, and one
incumbent log that ends at the objective."""

from __future__ import annotations

import time

import pytest

from easdst.compile import compile_instance
from easdst.generate import generate
from easdst.result import Status, Variant
from easdst.solvers import solve, warm_up
from easdst.stop import Stop, StopReason
from tests.load import cpu_burners


@pytest.fixture(scope="module")
def m15():
    return compile_instance(generate("paper-a", tasks=15, seed=0))


@pytest.fixture(scope="module")
def m40():
    return compile_instance(generate("paper-a", tasks=40, seed=0))


def _same(a, b) -> bool:
    """Two results agree on everything a work budget fixes (not on wall times)."""
    return (
        a.status == b.status
        and a.objective == b.objective
        and a.bound == b.bound
        and a.stop_reason == b.stop_reason
        and (a.schedule.to_list() if a.schedule else None)
        == (b.schedule.to_list() if b.schedule else None)
    )


#: per solver, a small work budget in its unit (WORK_UNITS) and params
WORK_RUNS = [
    ("cpsat", 1.0, {}),
    ("milp", 30, {}),
    ("ig", 20_000, {}),
    ("apso", 600, {"stall": 0, "iterations": 10**6, "population": 20}),
    ("pso", 600, {"stall": 0, "iterations": 10**6, "population": 20}),
    ("ga", 600, {"stall": 0, "iterations": 10**6, "population": 20}),
]


@pytest.mark.parametrize(("solver", "work", "params"), WORK_RUNS, ids=[r[0] for r in WORK_RUNS])
def test_a_work_budget_gives_the_same_result_on_a_quiet_and_on_a_loaded_machine(
    m15, solver, work, params
):
    quiet = solve(m15, solver, work=work, seed=3, params=params)
    with cpu_burners(2):
        loaded = solve(m15, solver, work=work, seed=3, params=params)
    assert quiet.verified and _same(quiet, loaded)
    assert quiet.stop_reason in (StopReason.WORK, StopReason.PROOF)


@pytest.mark.parametrize("solver", ["cpsat", "milp", "lbbd", "ig", "apso", "pso", "ga"])
def test_a_solve_given_a_warm_start_is_never_worse_than_it_even_with_no_time_to_build(m15, solver):
    good = solve(m15, "cpsat", work=2.0)
    assert good.objective is not None
    got = solve(m15, solver, time_limit=1e-6, warm_start=good, params=_short(solver))
    assert got.verified and got.objective is not None and got.objective <= good.objective
    assert got.status in (Status.FEASIBLE, Status.OPTIMAL)


def _short(solver: str) -> dict:
    return {"population": 10, "iterations": 2} if solver in ("apso", "pso", "ga") else {}


def test_cpsat_on_forty_tasks_logs_a_trace_that_ends_at_its_objective(m40):
    res = solve(m40, "cpsat", work=1.0)
    assert res.trace, "CP-SAT's incumbent log is empty"
    assert res.trace[-1][1] == res.objective
    values = [v for _, v in res.trace]
    assert values == sorted(values, reverse=True) and len(set(values)) == len(values)


@pytest.mark.parametrize("solver", ["greedy", "ig", "apso", "cpsat", "milp", "lbbd"])
def test_every_solver_fills_its_trace_and_says_what_stopped_it(m15, solver):
    res = solve(m15, solver, time_limit=2.0, params=_short(solver))
    assert res.stop_reason is not None
    assert res.trace and res.trace[-1][1] == res.objective


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["cpsat", "milp", "lbbd", "ig", "apso"])
def test_a_wall_limit_of_t_seconds_ends_within_one_and_a_quarter_t_plus_one(m40, solver):
    warm_up(solver)  # compilation happens before the clock (SPEC 13)
    limit = 3.0
    params = {"stall": 0, "iterations": 10**6} if solver == "apso" else {}
    t0 = time.perf_counter()
    res = solve(m40, solver, time_limit=limit, warm_start="ig", params=params)
    took = time.perf_counter() - t0
    assert took <= 1.25 * limit + 1.0 + 0.5  # 0.5 s for reading and verifying the answer
    assert res.runtime_s <= 1.25 * limit + 1.0


def test_a_named_warm_start_runs_inside_the_same_limit(m40):
    warm_up("ig")
    warm_up("cpsat")
    t0 = time.perf_counter()
    res = solve(m40, "cpsat", time_limit=2.0, warm_start="ig")
    assert time.perf_counter() - t0 <= 1.25 * 2.0 + 1.0 + 0.5
    assert res.objective is not None


def test_a_limit_above_a_week_is_refused_before_anything_runs(m15):
    from easdst.errors import SolverError

    with pytest.raises(SolverError, match="one week"):
        solve(m15, "ig", time_limit=1e12)


def test_an_explicit_stop_rule_and_the_shorthands_combine(m15):
    res = solve(m15, "ig", stop=Stop(work=50_000), work=5_000)
    assert res.evaluations is not None and res.evaluations <= 5_000 + 200
    assert res.stop_reason == StopReason.WORK


def test_statuses_mean_the_same_for_every_solver(m15):
    for solver in ("greedy", "ig", "cpsat"):
        res = solve(m15, solver, work=2.0 if solver == "cpsat" else 5_000)
        assert isinstance(res.status, Status)
        assert res.status is (Status.OPTIMAL if res.bound == res.objective else Status.FEASIBLE)


def test_a_solution_file_of_the_old_time_limit_status_reads_as_feasible():
    from easdst.result import Result

    old = {"solver": "cpsat", "status": "time_limit", "variant": {}, "schedule": []}
    assert Result.from_dict(old).status is Status.FEASIBLE
    old["schedule"] = None
    assert Result.from_dict(old).status is Status.NO_SOLUTION


def test_work_budget_variants_respect_the_energy_unaware_variant_too(m15):
    a = solve(m15, "ig", Variant(energy="unaware"), work=10_000, seed=1)
    b = solve(m15, "ig", Variant(energy="unaware"), work=10_000, seed=1)
    assert _same(a, b)


def test_a_part_of_the_rule_a_solver_cannot_honour_is_refused_in_one_line(m15):
    from easdst.errors import SolverError

    with pytest.raises(SolverError, match="cpsat cannot stop on no_improvement") as err:
        solve(m15, "cpsat", stop=Stop(no_improvement=5))
    assert "\n" not in err.value.one_line()


@pytest.mark.parametrize("solver", ["cpsat", "milp", "ig", "apso", "lbbd", "brute"])
def test_first_feasible_stops_at_a_schedule(m15, solver):
    small = m15 if solver != "brute" else compile_instance(generate("random", robots=2, tasks=6))
    res = solve(small, solver, stop=Stop(first_feasible=True, time_limit=30.0))
    assert res.schedule is not None and res.verified
    # or it proved optimality first, or (brute force) enumerated all 64 particles in one chunk
    assert res.stop_reason in (StopReason.FIRST_FEASIBLE, StopReason.PROOF, StopReason.COMPLETE)
