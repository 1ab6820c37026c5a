"""``lbbd`` proves the same optima as CP-SAT, within its time limit, with verified schedules."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
import pytest

from easdst.compiled import CompiledInstance, synthetic
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.result import Result, Variant
from easdst.solvers import solve
from easdst.stop import Stop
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


# ---------------------------------------------------------------- the stop rule (issue 32)
def _lbbd(ci: CompiledInstance, stop: Stop, params: dict[str, object] | None = None) -> Result:
    """lbbd called as the registry does, its schedule verified."""
    from formulation.lbbd import solve as lbbd_solve

    variant = Variant("fixed", "full")
    res = lbbd_solve(ci, SolveOptions(variant=variant, stop=stop, seed=0, params=params or {}))
    assert res.schedule is None or verify(res.schedule, ci, variant).ok
    return res


def _outcome(res: Result) -> dict[str, object]:
    """What a work budget makes reproducible: everything but the runtimes."""
    data = res.to_dict()
    return {k: data[k] for k in ("status", "stop_reason", "objective", "bound", "schedule")}


def _beside_two_cpu_burners(fn: Callable[[], Result]) -> Result:
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        return fn()
    finally:
        for p in burners:
            p.kill()
            p.wait()


WORK_CASES = [
    # the early rush climbs its stages and refutes by chain values and subproblems until the
    # budget binds (paper-c N = 6, M = 12, seed 0: 7 stages, about 4 s on a quiet machine)
    pytest.param("paper-c", {}, 3.0, id="rush"),
    # LNS, polish, the column bound, the master with DP cuts and subproblems, then the full
    # CP-SAT model (synthetic N = 3, M = 10, one charger slot: about 3 s)
    pytest.param("synthetic", {"rush": False, "partition": False}, 2.5, id="master"),
]


def _work_instance(kind: str) -> CompiledInstance:
    from easdst.compile import compile_instance
    from easdst.generate import generate

    if kind == "paper-c":
        return compile_instance(generate("paper-c", robots=6, tasks=12, seed=0))
    return synthetic(seed=4, robots=3, tasks=10, capacity=1, battery=0.1)


@pytest.mark.parametrize(("kind", "params", "work"), WORK_CASES)
def test_lbbd_under_a_work_budget_is_identical_on_a_loaded_machine(
    kind: str, params: dict[str, object], work: float
) -> None:
    ci = _work_instance(kind)
    quiet = _lbbd(ci, Stop(work=work), params)
    loaded = _beside_two_cpu_burners(lambda: _lbbd(ci, Stop(work=work), params))
    assert _outcome(quiet) == _outcome(loaded)
    assert quiet.stats["iterations"] == loaded.stats["iterations"]
    assert quiet.stats["subproblems"] == loaded.stats["subproblems"] > 0
    assert quiet.stop_reason in ("work", "proof")
    if kind == "paper-c":  # every step of the rush ran
        assert len(quiet.stats["rush"]["stages"]) > 1 and quiet.stats["chain_refuted"] > 0
        assert quiet.stats["rush"]["stages"] == [
            {**s, "search_s": quiet.stats["rush"]["stages"][i]["search_s"]}
            for i, s in enumerate(loaded.stats["rush"]["stages"])
        ]
    else:  # every phase of the master path ran
        assert "colgen" in quiet.stats and "cpsat_phase" in quiet.stats
        assert quiet.stats["iterations"] > 0 and quiet.stats["cuts"] == loaded.stats["cuts"]


def test_lbbd_without_a_schedule_or_a_proof_says_no_solution_and_work() -> None:
    from easdst.compile import compile_instance
    from easdst.generate import generate

    # paper-c N = 5, M = 10, seed 3: the greedy start fails; the master needs more than this
    ci = compile_instance(generate("paper-c", robots=5, tasks=10, seed=3))
    res = _lbbd(ci, Stop(work=0.1))
    assert res.status == "no_solution" and res.stop_reason == "work"
    assert res.schedule is None and res.bound is not None and res.trace == []


def _one_robot(**knobs: float) -> CompiledInstance:
    from easdst.compile import compile_instance
    from easdst.generate import generate

    return compile_instance(generate("random", robots=1, tasks=6, **knobs))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("knobs", "params"),
    [
        # the bounds refute it (CP-SAT's frame says so too: bound above the latest deadline)
        pytest.param({"seed": 3, "battery_wh": 0.5}, {}, id="bound-proof"),
        # without the partition bound the master proves it
        pytest.param(
            {"seed": 2, "battery_wh": 1.0, "deadline_slack": 5.0},
            {"partition": False, "rush": False},
            id="master-proof",
        ),
    ],
)
def test_lbbd_ends_within_its_wall_limit_on_an_infeasible_one_robot_instance(
    knobs: dict[str, float], params: dict[str, object]
) -> None:
    ci = _one_robot(**knobs)
    variant = Variant("fixed", "full")
    assert solve(ci, "cpsat", variant, time_limit=10).status == "infeasible"
    limit = 2.0
    solve(ci, "lbbd", variant, time_limit=limit, params=params)  # Numba's kernels loaded
    t0 = time.perf_counter()
    res = solve(ci, "lbbd", variant, time_limit=limit, params=params)
    assert time.perf_counter() - t0 <= 1.25 * limit + 1.0
    assert res.status == "infeasible" and res.stop_reason == "proof"
    assert res.schedule is None and res.objective is None


def test_lbbd_ends_at_the_wall_cap_of_a_work_rule_and_says_time() -> None:
    ci = _work_instance("paper-c")
    _lbbd(ci, Stop(work=0.5))  # Numba's kernels loaded
    limit = 2.0
    t0 = time.perf_counter()
    res = _lbbd(ci, Stop(work=1000.0, time_limit=limit))
    assert time.perf_counter() - t0 <= 1.25 * limit + 1.0
    assert res.status == "feasible" and res.stop_reason == "time"


@pytest.mark.parametrize("stop", [Stop(time_limit=5.0), Stop(work=2.0)], ids=["wall", "work"])
def test_lbbd_trace_is_not_empty_and_ends_at_its_objective(stop: Stop) -> None:
    ci = synthetic(seed=2, robots=3, tasks=10, capacity=1, battery=0.1)
    res = _lbbd(ci, stop)
    assert res.objective is not None and res.trace
    assert res.trace[-1][1] == res.objective
    values = [v for _, v in res.trace]
    assert values == sorted(values, reverse=True) and len(set(values)) == len(values)
    assert "incumbents" not in res.stats


def test_lbbd_stops_after_rounds_without_improvement_and_says_so() -> None:
    ci = synthetic(seed=2, robots=3, tasks=12, capacity=1, battery=0.1)
    res = _lbbd(ci, Stop(work=50.0, no_improvement=3), {"rush": False, "partition": False})
    # the master's first three rounds find nothing better than the LNS's schedule
    assert res.status == "feasible" and res.stop_reason == "no_improvement"
    assert res.stats["iterations"] == 3 and "cpsat_phase" not in res.stats
