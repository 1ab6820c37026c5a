"""Iterated greedy (``ig``): verified schedules, reproducible, never worse than its start, and
it reaches the optimum of the space it searches on small instances."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from easdst.compile import compile_instance, load_compiled
from easdst.compiled import synthetic
from easdst.errors import SolverError
from easdst.generate import generate
from easdst.result import Variant
from easdst.solvers import solve
from easdst.verify import verify

ROOT = Path(__file__).resolve().parents[2]
SMALL = sorted((ROOT / "instances" / "small").glob("*.json"))
OPTIMA = json.loads((ROOT / "instances" / "optima" / "small.json").read_text())["instances"]
BUDGET = {"evaluations": 5000}

VARIANTS = [
    Variant(),
    Variant(sequence="free"),
    Variant(charging="partial"),
    Variant(sequence="free", charging="partial"),
    Variant(energy="unaware"),
]


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.label())
@pytest.mark.parametrize("seed", range(3))
def test_ig_schedules_pass_verify_and_are_no_worse_than_greedy(variant, seed):
    ci = synthetic(seed, robots=3, tasks=9, orders=3, chargers=2, battery=0.2, deadline_slack=20)
    greedy = solve(ci, "greedy", variant)
    result = solve(ci, "ig", variant, seed=seed, params=BUDGET)
    assert result.status == "feasible" and result.verified
    report = verify(result.schedule, ci, variant)
    assert report.ok, report.errors
    assert result.objective == report.makespan
    assert result.objective <= greedy.objective


def test_ig_is_reproducible_under_an_evaluation_budget():
    ci = synthetic(4, robots=3, tasks=12, orders=3, battery=0.3, deadline_slack=20)
    a = solve(ci, "ig", seed=7, params=BUDGET)
    b = solve(ci, "ig", seed=7, params=BUDGET)
    assert a.objective == b.objective and a.stats["assignment"] == b.stats["assignment"]
    assert a.evaluations is not None and a.evaluations >= BUDGET["evaluations"]


def test_ig_stops_at_its_time_limit_and_records_an_anytime_history():
    ci = compile_instance(generate("paper-a", tasks=40, seed=0))
    result = solve(ci, "ig", time_limit=1.0, seed=0)
    assert result.status == "feasible"
    assert result.runtime_s < 3.0  # chunks of at most ~0.1 s after the first
    assert result.history is not None and result.trace
    best, when = result.history.best, result.history.time_s
    assert len(best) == len(when) >= 1
    assert all(x >= y for x, y in zip(best, best[1:], strict=False))  # never gets worse
    assert best[-1] == result.objective


def test_ig_starts_from_a_warm_start_and_keeps_it_at_zero_iterations():
    ci = synthetic(2, robots=3, tasks=8, orders=2, deadline_slack=20)
    warm = solve(ci, "ig", seed=1, params=BUDGET)
    again = solve(ci, "ig", seed=2, warm_start=warm, params={"iterations": 1})
    assert again.objective <= warm.objective


def test_ig_refuses_unknown_parameters_and_values():
    ci = synthetic(0)
    with pytest.raises(SolverError, match="unknown parameter 'popsize' for ig"):
        solve(ci, "ig", params={"popsize": 3})
    with pytest.raises(SolverError, match="charge_rule"):
        solve(ci, "ig", params={"charge_rule": "exact"})
    with pytest.raises(SolverError, match="acceptance"):
        solve(ci, "ig", params={"acceptance": "greedy"})


def test_ig_parameters_from_the_command_line_are_strings_and_are_converted():
    ci = synthetic(1, robots=2, tasks=6)
    result = solve(ci, "ig", params={"evaluations": "2000", "wait_repair": "false"})
    assert result.evaluations is not None and result.evaluations >= 2000
    assert result.stats["wait_repair"] is False


def random_small(k: int):
    """The k-th random small instance of this test (its own seeds 1000 + k; odd k: short
    batteries, so charging decisions matter)."""
    rng = np.random.default_rng(1000 + k)
    knobs = {
        "robots": int(rng.integers(2, 4)),
        "tasks": int(rng.integers(4, 8)),
        "orders": int(rng.integers(1, 3)),
        "seed": 1000 + k,
    }
    if k % 2:
        knobs.update(
            battery_wh=float(rng.choice([0.8, 1.0, 1.5])),
            full_charge_s=300.0,
            charge_min=0.1,
            charge_max=0.5,
            deadline_slack=5.0,
        )
    return compile_instance(generate("random", **knobs))


def _small_cases():
    """(instance, proven fixed/full/EA optimum) for instances/small and 30 random ones."""
    cases = []
    for path in SMALL:
        entry = OPTIMA[path.stem]["variants"]["fixed/full/EA"]
        cases.append((load_compiled(path), entry["optimum"]))
    for k in range(30):
        ci = random_small(k)
        exact = solve(ci, "cpsat", work=30.0)  # deterministic: the same cases on any machine
        if exact.status == "optimal":  # two of the 30 are infeasible (proven)
            cases.append((ci, exact.objective))
    return cases


@pytest.fixture(scope="module")
def small_cases():
    return _small_cases()


@pytest.mark.slow
def test_ig_on_the_decoder_reaches_the_decoder_space_optimum_in_95_percent_of_runs(small_cases):
    hits = runs = 0
    params = {**BUDGET, "charge_rule": "decoder"}
    for ci, _ in small_cases:
        best = solve(ci, "brute", params={"wait_repair": True}).objective
        for seed in range(3):
            runs += 1
            hits += solve(ci, "ig", seed=seed, params=params).objective == best
    assert hits >= 0.95 * runs, f"{hits} of {runs}"


@pytest.mark.slow
def test_ig_with_dp_charging_reaches_the_proven_fixed_sequence_optimum_in_95_percent_of_runs(
    small_cases,
):
    """Measured 106 of 108 runs (98.1 %; 104 without the DP-scored swaps); 102 of 108 before the DP-scored ruin and recreate
    (``heuristics.ig.Search._dp_propose``): the proven optimum of two short-battery instances
    lies in ig's space (its assignment scored by the DP gives it) but the decoder-guided
    proposals never reached it. With seeds 3-5 instead of 0-2: 105 of 108."""
    hits = runs = 0
    for ci, optimum in small_cases:
        for seed in range(3):
            runs += 1
            hits += solve(ci, "ig", seed=seed, params=BUDGET).objective == optimum
    assert hits >= 0.95 * runs, f"{hits} of {runs}"


@pytest.mark.parametrize(("free", "seed"), [(False, 1), (False, 4), (True, 4)])
def test_every_ig_proposal_scores_what_a_full_decode_of_it_gives_under_the_wait_repair(free, seed):
    """The moves re-decode from the first changed position: the records before it must hold.
    A task that joins or leaves an order changes whether earlier tasks are the last of their
    order (the wait repair, Eq 17), so those records do not. Before the fix ig scored some
    proposals below their decode (with these seeds from iteration 96 and 64 on, fixed
    sequences; in the equal-time benchmark a ScheduleBug on paper-b N = 6: 19841 against
    19895 ds)."""
    from easdst.options import SolveOptions
    from heuristics import ig

    ci = compile_instance(generate("paper-a", tasks=40, seed=0))
    assert ci.ordered_orders
    p = ig.IgParams.parse("ig", {})
    flags = (True, 1.0, True, False)
    state, scratch = ig.Search(ci, flags, free), ig.Search(ci, flags, free)
    assign, order = ig._start(ci, SolveOptions(variant=Variant()), p, free)
    state.begin(assign, order, ig._temperature(ci, p), p, seed)
    settings = np.array([p.ruin_min, p.ruin_max, 0, p.ls_rounds, int(free)], dtype=np.int64)
    wrong = []
    for it in range(150):
        pen, sec = ig._propose(settings, state.assign, state.order, state.pos, state.inst,
                               state.flags, state.work, state.rec, state.cur, state.count,
                               state.end, state.near, state.cand, state.removed, *state.keep)  # fmt: skip
        scratch.count[3] = 0  # decode from scratch, on other arrays
        full = ig._decode(0, state.assign, state.order, scratch.inst, flags, scratch.work,
                          scratch.rec, scratch.count)[:2]  # fmt: skip
        if (pen, sec) != full:
            wrong.append((it, pen, full[0]))
        ig._settle(0, pen, sec, state.assign, state.order, state.pos, state.rec, state.cur,
                   state.score, state.count, state.end, state.late, state.best_assign,
                   state.best_order, *state.keep)  # fmt: skip
    assert not wrong
