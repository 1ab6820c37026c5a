"""APSO, PSO and GA through the registry: verified results, reproducibility, stopping, EU."""

from __future__ import annotations

import json

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.decoder.results import NO_SOLUTION
from easdst.errors import SolverError
from easdst.result import Result, Variant
from easdst.solvers import solve
from heuristics.base import spawn_seeds

HEURISTICS = ("apso", "pso", "ga")
VARIANTS = (
    Variant(),
    Variant(energy="unaware"),
    Variant(sequence="free"),
    Variant(sequence="free", energy="unaware"),
)
SMALL = {"population": 20, "iterations": 12}


@pytest.fixture(scope="module")
def tight():
    """A 3-robot, 9-task instance whose batteries force charging."""
    return synthetic(seed=4, robots=3, tasks=9, orders=3, battery=0.3)


def _json_without_runtime(result: Result) -> str:
    data = result.to_dict()
    data.pop("runtime_s")  # wall-clock measurements are the only part allowed to differ
    data["history"].pop("time_s")
    data.pop("trace")  # (seconds, best) pairs: the same values, at other times
    return json.dumps(data, sort_keys=True, default=float)


@pytest.mark.parametrize("solver", HEURISTICS)
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.label())
def test_every_heuristic_result_passes_verify(tight, solver: str, variant: Variant) -> None:
    result = solve(tight, solver, variant, seed=1, params=SMALL)
    assert result.status == "feasible"
    assert result.verified is True  # the registry ran easdst.verify on it
    assert result.objective == result.execution.planned_makespan
    assert result.variant == variant


@pytest.mark.parametrize("solver", HEURISTICS)
def test_the_same_seed_gives_identical_json(tight, solver: str) -> None:
    for variant in (Variant(), Variant(sequence="free", energy="unaware")):
        a = solve(tight, solver, variant, seed=11, params=SMALL)
        b = solve(tight, solver, variant, seed=11, params=SMALL)
        assert _json_without_runtime(a) == _json_without_runtime(b)


@pytest.mark.parametrize("solver", HEURISTICS)
def test_different_seeds_give_different_searches(tight, solver: str) -> None:
    runs = [solve(tight, solver, seed=s, params=SMALL) for s in spawn_seeds(5, 3)]
    assert len({json.dumps(r.history.mean) for r in runs}) == 3


@pytest.mark.parametrize("solver", HEURISTICS)
def test_results_carry_typed_history_and_counters(tight, solver: str) -> None:
    r = solve(tight, solver, seed=2, params={"population": 10, "iterations": 7, "stall": 0})
    assert r.iterations == 7 and r.stats["stop_reason"] == "iterations"
    assert r.evaluations is not None and r.evaluations >= 7
    assert r.history is not None and len(r.history.best) == len(r.history.mean) == 7
    assert all(a >= b for a, b in zip(r.history.best, r.history.best[1:], strict=False))
    assert r.history.best[-1] == r.objective
    # the incumbent log: each feasible improvement once, ending at the objective
    improving = [v for i, v in enumerate(r.history.best) if i == 0 or v < r.history.best[i - 1]]
    assert r.trace is not None and [v for _, v in r.trace] == improving
    assert r.stop_reason == "work"  # its own iteration count: deterministic work
    assert r.execution is not None and r.execution.planned_makespan == r.objective
    assert r.execution.executed_makespan == r.objective and r.execution.failures == 0


def test_evaluations_count_one_per_decoded_candidate(tight) -> None:
    p = {"population": 10, "iterations": 6, "stall": 0}
    assert solve(tight, "pso", seed=0, params=p).evaluations == 60
    # GA: the elite is carried over, not re-evaluated
    assert solve(tight, "ga", seed=0, params=p).evaluations == 10 + 5 * 9
    # APSO: one extra evaluation per iteration in the convergence state (elitist learning)
    r = solve(tight, "apso", seed=0, params=p)
    assert r.evaluations == 60 + r.stats["apso_states"]["convergence"]


@pytest.mark.parametrize("solver", HEURISTICS)
def test_stall_rule_stops_at_the_first_run_of_identical_bests(tight, solver: str) -> None:
    r = solve(tight, solver, seed=3, params={"population": 10, "iterations": 500, "stall": 6})
    best = r.history.best
    assert r.stats["stop_reason"] == "stall"
    assert len(set(best[-6:])) == 1
    assert len(best) == 6 or best[-7] != best[-1]
    for end in range(6, len(best)):  # no earlier window of 6 equal values
        assert len(set(best[end - 6 : end])) > 1


def test_a_time_limit_stops_the_search_and_stall_zero_disables_the_stall_rule(tight) -> None:
    r = solve(tight, "ga", seed=0, time_limit=1e-9, params={"stall": 0})
    assert r.stats["stop_reason"] == "time_limit" and r.iterations == 1
    assert r.status == "feasible"


@pytest.mark.parametrize("solver", HEURISTICS)
def test_eu_result_has_the_planned_schedule_and_the_executed_makespan(tight, solver) -> None:
    r = solve(tight, solver, Variant(energy="unaware"), seed=0, params=SMALL)
    assert r.variant.energy == "unaware"
    assert r.objective == r.execution.planned_makespan
    assert isinstance(r.execution.executed_makespan, int)
    assert r.execution.failures >= 0
    assert r.schedule is not None
    assert not any(e.kind == "charge" for rs in r.schedule.robots for e in rs.events)


def test_reactive_execution_of_an_eu_plan_never_finishes_earlier_without_failures(tight) -> None:
    # Reactive charging only inserts detours, so a plan executed without depletion cannot end
    # before its planned makespan (SPEC section 5, EU).
    for seed in range(4):
        r = solve(tight, "ga", Variant(energy="unaware"), seed=seed, params=SMALL)
        if r.execution.failures == 0:
            assert r.execution.executed_makespan >= r.execution.planned_makespan


@pytest.mark.parametrize("solver", ("apso", "pso"))
def test_printed_form_of_eq_20_runs_and_differs_from_the_standard_form(tight, solver) -> None:
    a = solve(tight, solver, seed=0, params={**SMALL, "form": "printed"})
    b = solve(tight, solver, seed=0, params={**SMALL, "form": "standard"})
    assert a.stats["form"] == "printed" and b.stats["form"] == "standard"
    assert a.history.mean != b.history.mean


def test_paper_ga_runs_without_elitism(tight) -> None:
    r = solve(tight, "ga", seed=0, params={**SMALL, "paper_ga": True, "stall": 0})
    assert r.stats["paper_ga"] is True
    assert r.evaluations == 20 * 12  # full replacement: every child evaluated


def test_greedy_warm_start_is_never_beaten_by_the_first_population_best(tight) -> None:
    from easdst.decoder.greedy import greedy_assignment

    greedy = solve(tight, "greedy", seed=0)
    for solver in HEURISTICS:
        r = solve(tight, solver, seed=0, params={**SMALL, "seed_greedy": True})
        assert r.history.best[0] <= greedy.objective
    assert len(greedy_assignment(tight)) == tight.n_tasks


def test_unknown_or_bad_parameters_are_user_errors(tight) -> None:
    with pytest.raises(SolverError, match="params.popsize"):
        solve(tight, "pso", params={"popsize": 10})
    with pytest.raises(SolverError, match="params.form"):
        solve(tight, "apso", params={"form": "sideways"})
    with pytest.raises(SolverError, match="params.population"):
        solve(tight, "ga", params={"population": 1})
    with pytest.raises(SolverError, match="params.iterations"):
        solve(tight, "ga", params={"iterations": "many"})


def test_spawn_seeds_are_reproducible_and_distinct() -> None:
    a = spawn_seeds(2026, 25)
    assert a == spawn_seeds(2026, 25) and len(set(a)) == 25
    assert a[:5] == spawn_seeds(2026, 5)
    assert all(0 <= s < 2**63 for s in a)
    assert spawn_seeds(2027, 5) != a[:5]


def test_instances_without_a_found_schedule_report_no_solution_without_a_schedule() -> None:
    # deadlines far too tight: nothing can be feasible
    ci = synthetic(seed=1, robots=2, tasks=5, orders=2)
    ci = ci.replace(deadline=np.ones(ci.n_orders, dtype=np.int64))
    for solver in HEURISTICS:
        r = solve(ci, solver, seed=0, params={"population": 8, "iterations": 3})
        assert r.status == NO_SOLUTION and r.schedule is None and r.objective is None
        assert "no feasible" in (r.message or "")
