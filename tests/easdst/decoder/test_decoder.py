"""The decoder (SPEC section 5): reference and batch agree; decoded schedules keep every rule."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from easdst.compiled import synthetic
from easdst.decoder import execute_eu, to_result
from easdst.decoder.batch import evaluate
from easdst.decoder.plain import decode
from easdst.decoder.results import NO_SOLUTION
from easdst.errors import EasdstError
from easdst.result import Variant
from easdst.verify import verify

SETTINGS = settings(max_examples=100, deadline=None, derandomize=True)


@st.composite
def cases(draw):
    """A random synthetic instance and a small random population over it."""
    robots = draw(st.integers(1, 4))
    tasks = draw(st.integers(1, 10))
    ci = synthetic(
        seed=draw(st.integers(0, 10_000)),
        robots=robots,
        tasks=tasks,
        orders=draw(st.integers(1, min(3, tasks))),
        chargers=draw(st.integers(1, 3)),
        capacity=draw(st.integers(1, 2)),
        battery=draw(st.sampled_from([0.05, 0.2, 0.6, 1.5])),
        deadline_slack=draw(st.sampled_from([0.5, 2.0, 20.0])),
        ordered_orders=draw(st.booleans()),
        harvest=draw(st.booleans()),
    )
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    stress = draw(st.sampled_from(["none", "none", "low start", "heavy tasks"]))
    if stress == "low start":  # some robots cannot reach any charger
        ci = ci.replace(e0=ci.e0 * rng.integers(0, 2, size=robots) // 20)
    elif stress == "heavy tasks":  # some tasks are infeasible even from a full battery
        factor = np.where(rng.random(tasks) < 0.2, 4, 1)
        ci = ci.replace(task_energy=ci.task_energy * factor)
    pop = rng.integers(0, robots, size=(8, tasks))
    priority = rng.random((8, tasks)) if draw(st.booleans()) else None
    if priority is not None and draw(st.booleans()):
        priority = np.round(priority * 3) / 3  # ties: the stable tie-break must agree
    safety = draw(st.sampled_from([1.0, 1.15]))
    return ci, pop, priority, safety


@SETTINGS
@given(cases(), st.booleans(), st.booleans(), st.booleans())
def test_reference_and_batch_decoder_agree_exactly(case, energy_aware, wait_repair, partial):
    ci, pop, priority, safety = case
    rules = {"wait_repair": wait_repair, "partial": partial}
    batch = evaluate(ci, pop, priority, energy_aware=energy_aware, safety_factor=safety, **rules)
    for s in range(len(pop)):
        keys = None if priority is None else priority[s]
        ref = decode(ci, pop[s], keys, energy_aware=energy_aware, safety_factor=safety, **rules)
        assert ref.feasible == bool(batch.feasible[s])
        assert ref.makespan == int(batch.makespan[s])
        assert ref.penalty == float(batch.penalty[s])
        assert (ref.reason is None) == (batch.reason[s] == 0)


@SETTINGS
@given(cases())
def test_decoder_never_lets_energy_drop_below_reserve(case):
    ci, pop, priority, safety = case
    for s in range(len(pop)):
        d = decode(ci, pop[s], None if priority is None else priority[s], safety_factor=safety)
        for rs in d.schedule.robots:
            for ev in rs.events:
                assert ev.energy_after >= 0
                if ev.kind == "task":
                    assert ev.energy_after >= ci.reserve[ev.task] * safety


@SETTINGS
@given(cases())
def test_decoder_never_overfills_a_charger(case):
    ci, pop, priority, _ = case
    for s in range(len(pop)):
        d = decode(ci, pop[s], None if priority is None else priority[s])
        for c in range(ci.n_chargers):
            spans = [
                (e.start, e.end)
                for rs in d.schedule.robots
                for e in rs.events
                if e.kind == "charge" and e.charger == c and e.end > e.start
            ]
            for t in {a for a, _ in spans}:
                assert sum(a <= t < b for a, b in spans) <= ci.capacity[c]


@SETTINGS
@given(cases(), st.booleans(), st.booleans(), st.booleans())
def test_feasible_decoded_schedules_pass_verify_and_makespan_is_latest_event(
    case, aware, wait_repair, partial
):
    ci, pop, priority, safety = case
    variant = Variant(
        sequence="fixed" if priority is None else "free",
        charging="partial" if partial else "full",
        energy="aware" if aware else "unaware",
    )
    rules = {"wait_repair": wait_repair, "partial": partial}
    for s in range(len(pop)):
        keys = None if priority is None else priority[s]
        d = decode(ci, pop[s], keys, energy_aware=aware, safety_factor=safety, **rules)
        latest_task = max(
            (e.end for r in d.schedule.robots for e in r.events if e.kind == "task"), default=0
        )
        assert d.makespan == latest_task
        assert max((r.end() for r in d.schedule.robots), default=0) == latest_task
        if d.feasible:
            report = verify(d.schedule, ci, variant)
            assert report.ok, report.errors
            assert report.makespan == d.makespan
            assert d.penalty == d.makespan
        else:
            assert d.penalty > ci.deadline.max()


def test_infeasible_penalty_is_graded_by_undecoded_tasks():
    ci = synthetic(0, robots=2, tasks=6, orders=2)
    # tasks too heavy for a full battery: decoding stops at the first task
    tiny = ci.replace(task_energy=ci.task_energy * 1000)
    d = decode(tiny, np.zeros(6, dtype=int))
    assert not d.feasible and d.undecoded == 6
    assert "full battery" in (d.reason or "")
    batch = evaluate(tiny, np.zeros((1, 6), dtype=int))
    assert batch.penalty[0] == d.penalty and batch.reason[0] == 2


def test_execute_eu_counts_depletions_and_completes_with_a_big_battery():
    ci = synthetic(3, robots=2, tasks=8, orders=2, deadline_slack=50)
    particle = np.array([0, 1] * 4)
    big = ci.replace(e_max=ci.e_max * 100, e0=ci.e_max * 100)
    ok = execute_eu(big, particle)
    assert ok.completed and ok.failures == 0
    assert ok.makespan == decode(big, particle, energy_aware=False).makespan
    assert verify(ok.schedule, big, Variant(energy="unaware")).ok
    starved = ci.replace(e0=np.full(2, 1))
    bad = execute_eu(starved, particle)
    assert not bad.completed and bad.failures >= 1
    for rs in bad.schedule.robots:
        assert all(e.energy_after >= 0 for e in rs.events)


def test_execute_eu_charges_a_robot_below_ten_percent():
    ci = synthetic(3, robots=1, tasks=4, orders=1, deadline_slack=50)
    low = ci.replace(e0=ci.e_max * 9 // 100)  # below 10 %, enough to reach the charger
    ex = execute_eu(low, np.zeros(4, dtype=int))
    assert ex.charges >= 1
    events = ex.schedule.robots[0].events
    assert events[1].kind == "charge" and events[1].energy_after == ci.e_max[0]
    assert ex.completed


def test_to_result_reports_feasible_and_no_solution_without_proof():
    ci = synthetic(1, robots=2, tasks=5, deadline_slack=50)
    d = decode(ci, np.array([0, 1, 0, 1, 0]))
    res = to_result(ci, d, "test", Variant())
    assert res.status == "feasible" and res.objective == d.makespan and res.schedule
    tiny = ci.replace(e_max=np.full(2, 10), e0=np.full(2, 10))
    bad = to_result(tiny, decode(tiny, np.zeros(5, dtype=int)), "test", Variant())
    assert bad.status == NO_SOLUTION and bad.schedule is None and bad.message
    assert NO_SOLUTION == "no_solution"


def test_decoder_rejects_particles_of_the_wrong_shape_or_robot():
    ci = synthetic(1, robots=2, tasks=5)
    with pytest.raises(EasdstError):
        decode(ci, np.zeros(4, dtype=int))
    with pytest.raises(EasdstError):
        evaluate(ci, np.full((2, 5), 2))


def test_robots_wait_for_the_earliest_free_charger_slot():
    ci = synthetic(6, robots=4, tasks=12, orders=2, chargers=1, capacity=1, deadline_slack=50)
    low = ci.replace(e0=ci.e_max // 4)
    d = decode(low, np.arange(12) % 4)
    assert d.feasible
    charges = sorted(
        (e.start, e.end) for rs in d.schedule.robots for e in rs.events if e.kind == "charge"
    )
    waits = [e for rs in d.schedule.robots for e in rs.events if e.kind == "wait"]
    assert waits, "four low robots on one single-slot charger must queue"
    ends = {end for _, end in charges}
    for wait in waits:
        assert wait.end in ends  # a robot waits exactly until the slot frees
    for (_, end), (start, _) in zip(charges, charges[1:], strict=False):
        assert start >= end  # capacity 1: charges never overlap


def test_reference_and_batch_agree_on_a_warehouse_instance():
    from easdst.compile import compile_instance
    from easdst.generate import generate

    ci = compile_instance(generate("paper-a", tasks=20, seed=0))
    rng = np.random.default_rng(0)
    pop = rng.integers(0, ci.n_robots, size=(30, ci.n_tasks))
    keys = rng.random((30, ci.n_tasks))
    for aware in (True, False):
        for priority in (None, keys):
            batch = evaluate(ci, pop, priority, energy_aware=aware)
            for s in range(len(pop)):
                ref = decode(ci, pop[s], None if priority is None else priority[s], aware)
                assert (ref.makespan, ref.feasible, ref.penalty) == (
                    batch.makespan[s],
                    batch.feasible[s],
                    batch.penalty[s],
                )
