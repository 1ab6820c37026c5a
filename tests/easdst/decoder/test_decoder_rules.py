"""Decoder rules beyond the paper's (SPEC section 5): charger gaps, wait repair, partial charging."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from easdst.compiled import synthetic
from easdst.decoder import common
from easdst.decoder.batch import evaluate
from easdst.decoder.plain import decode
from easdst.result import Variant
from easdst.verify import verify

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)


def issue_instance():
    """Issue 14's instance: ``easdst generate --preset random --robots 3 --tasks 6 --orders 1
    --chargers 1 --capacity 1 --battery-wh 0.8 --full-charge-s 300 --charge-min 0.2
    --charge-max 0.8 --deadline-slack 5.0 --seed 1230 --unordered``."""
    from easdst.compile import compile_instance
    from easdst.generate import generate

    return compile_instance(
        generate(
            "random",
            robots=3,
            tasks=6,
            orders=1,
            seed=1230,
            chargers=1,
            capacity=1,
            battery_wh=0.8,
            full_charge_s=300,
            charge_min=0.2,
            charge_max=0.8,
            deadline_slack=5.0,
            ordered_orders=False,
        )
    )


def test_a_charge_uses_an_idle_gap_before_a_later_booking_when_it_fits():
    later = [(2130, 3000)]
    assert common.earliest_start(later, 1, 274, 1000) == 274  # fits in [274, 2130)
    assert common.earliest_start(later, 1, 274, 2000) == 3000  # does not fit: after it
    assert common.earliest_start(later, 2, 274, 5000) == 274  # a second slot is free
    two = [(0, 100), (50, 400), (500, 600)]
    assert common.earliest_start(two, 2, 60, 80) == 100  # two overlap until 100
    assert common.earliest_start(two, 1, 60, 80) == 400  # the gap [400, 500) fits 80
    assert common.earliest_start(two, 1, 60, 150) == 600  # [400, 500) is too short
    assert common.earliest_start(two, 1, 60, 0) == 60  # a zero-length charge takes no slot


def test_brute_force_on_the_issue_instance_gives_5753_not_6788():
    from easdst.solvers import solve

    ci = issue_instance()
    full = solve(ci, "brute")
    assert full.objective == 5753 and full.stats["decoder_space_optimal"]
    partial = solve(ci, "brute", Variant(charging="partial"))
    assert partial.objective <= full.objective
    assert verify(partial.schedule, ci, Variant(charging="partial")).ok


@st.composite
def charging_cases(draw):
    """Small synthetic instances whose batteries force charging, with a random population."""
    robots = draw(st.integers(1, 4))
    tasks = draw(st.integers(2, 10))
    ci = synthetic(
        seed=draw(st.integers(0, 10_000)),
        robots=robots,
        tasks=tasks,
        orders=draw(st.integers(1, min(3, tasks))),
        chargers=draw(st.integers(1, 3)),
        capacity=draw(st.integers(1, 2)),
        battery=draw(st.sampled_from([0.05, 0.2, 0.6])),
        deadline_slack=draw(st.sampled_from([2.0, 20.0])),
        ordered_orders=draw(st.booleans()),
    )
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    pop = rng.integers(0, robots, size=(40, tasks))
    priority = rng.random((40, tasks)) if draw(st.booleans()) else None
    return ci, pop, priority, draw(st.booleans())


@SETTINGS
@given(charging_cases())
def test_partial_charging_never_gives_a_longer_makespan_than_full_for_the_same_particle(case):
    ci, pop, priority, wait_repair = case
    full = evaluate(ci, pop, priority, wait_repair=wait_repair)
    partial = evaluate(ci, pop, priority, wait_repair=wait_repair, partial=True)
    assert (partial.penalty <= full.penalty).all()
    ok = full.feasible
    assert partial.feasible[ok].all()
    assert (partial.makespan[ok] <= full.makespan[ok]).all()


def test_partial_charging_charges_less_than_full_on_a_short_battery():
    ci = synthetic(3, robots=2, tasks=8, orders=2, battery=0.05, deadline_slack=20)
    assign = np.array([0, 1] * 4)
    full = decode(ci, assign)
    part = decode(ci, assign, partial=True)
    assert full.feasible and part.feasible and part.makespan < full.makespan
    charges = [e for rs in part.schedule.robots for e in rs.events if e.kind == "charge"]
    assert any(e.energy_after < ci.e_max[0] for e in charges)
    assert verify(part.schedule, ci, Variant(charging="partial")).ok
    assert not verify(part.schedule, ci, Variant(charging="full")).ok  # not a full charge


def _out_of_sequence_particle():
    """A particle rejected only because an order completes before the previous one (Eq 17)."""
    for seed in range(200):
        ci = synthetic(seed, robots=3, tasks=6, orders=2, battery=1.5, deadline_slack=20)
        rng = np.random.default_rng(seed)
        for assign in rng.integers(0, 3, size=(50, 6)):
            if decode(ci, assign).reason == common.REASONS[common.SEQUENCE]:
                return ci, assign
    raise AssertionError("no out-of-sequence particle found")


def test_wait_repair_makes_an_out_of_sequence_particle_feasible_and_verifiable():
    ci, assign = _out_of_sequence_particle()
    repaired = decode(ci, assign, wait_repair=True)
    assert repaired.feasible
    assert verify(repaired.schedule, ci).ok
    waits = [e for rs in repaired.schedule.robots for e in rs.events if e.kind == "wait"]
    assert waits and all(e.charger is None for e in waits)  # the wait is at a pick node
    ends = {}
    for rs in repaired.schedule.robots:
        for e in rs.events:
            if e.kind == "task":
                m = int(ci.order_of[e.task])
                ends[m] = max(ends.get(m, 0), e.end)
    assert ends[1] == ends[0]  # the order completes exactly when the previous one did
    batch = evaluate(ci, assign[None, :], wait_repair=True)
    assert batch.feasible[0] and batch.makespan[0] == repaired.makespan


def test_wait_repair_is_off_by_default_as_in_the_paper():
    ci, assign = _out_of_sequence_particle()
    assert not decode(ci, assign).feasible
    assert not evaluate(ci, assign[None, :]).feasible[0]
