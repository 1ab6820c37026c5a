"""verify (SPEC section 6): decoded schedules pass; a schedule broken in one rule names it."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from easdst.compiled import CompiledInstance, synthetic
from easdst.decoder.plain import decode
from easdst.result import Event, RobotSchedule, Schedule, Variant
from easdst.verify import RULES, verify


def _charging_case() -> tuple[CompiledInstance, Schedule]:
    """A feasible decoded schedule in which robots charge and wait for the charger."""
    ci = synthetic(2, robots=3, tasks=9, orders=3, chargers=1, capacity=1, deadline_slack=50)
    rng = np.random.default_rng(0)
    for _ in range(200):
        d = decode(ci, rng.integers(0, 3, 9))
        kinds = {e.kind for r in d.schedule.robots for e in r.events}
        if d.feasible and {"charge", "wait"} <= kinds:
            return ci, d.schedule
    raise AssertionError("no particle with charging and waiting found")


@pytest.fixture(scope="module")
def case() -> tuple[CompiledInstance, Schedule]:
    return _charging_case()


def _events(schedule: Schedule, kind: str) -> list[tuple[int, int]]:
    return [
        (r, i)
        for r, rs in enumerate(schedule.robots)
        for i, e in enumerate(rs.events)
        if e.kind == kind
    ]


def _broken(case, edit) -> set[str]:
    ci, schedule = case
    sched = copy.deepcopy(schedule)
    ci2 = edit(ci, sched) or ci
    report = verify(sched, ci2)
    assert not report.ok
    return report.rules()


def test_decoded_schedule_passes_verify(case):
    ci, schedule = case
    report = verify(schedule, ci)
    assert report.ok, report.errors
    assert report.makespan == max(
        e.end for r in schedule.robots for e in r.events if e.kind == "task"
    )


def test_verify_names_coverage_when_a_task_is_done_twice(case):
    def edit(ci, s):
        r, i = _events(s, "task")[0]
        r2, i2 = _events(s, "task")[-1]
        s.robots[r2].events.append(copy.deepcopy(s.robots[r].events[i]))

    assert "coverage" in _broken(case, edit)


def test_verify_names_coverage_when_a_task_is_missing(case):
    def edit(ci, s):
        rs = next(r for r in s.robots if r.tasks())
        last = max(i for i, e in enumerate(rs.events) if e.kind == "task")
        del rs.events[last:]

    assert _broken(case, edit) == {"coverage"}


def test_verify_names_contiguity_when_an_event_is_shifted(case):
    def edit(ci, s):
        r, i = _events(s, "task")[0]
        ev = s.robots[r].events[i]
        ev.start += 1
        ev.end += 1

    assert "contiguity" in _broken(case, edit)


def test_verify_names_contiguity_when_a_robot_teleports(case):
    def edit(ci, s):
        r, i = _events(s, "travel")[0]
        s.robots[r].events[i].from_node = (
            int(ci.pick_node[0])
            if s.robots[r].events[i].from_node != ci.pick_node[0]
            else int(ci.pick_node[1])
        )

    assert "contiguity" in _broken(case, edit)


def test_verify_names_duration_when_a_task_is_too_short(case):
    def edit(ci, s):
        rs = next(r for r in s.robots if r.events and r.events[-1].kind == "task")
        rs.events[-1].end -= 1

    assert "duration" in _broken(case, edit)


def test_verify_names_duration_when_a_charge_is_too_short(case):
    def edit(ci, s):
        r, i = _events(s, "charge")[0]
        s.robots[r].events[i].start += 1  # shorter charge; the gap also breaks contiguity
        s.robots[r].events[i - 1].end += 1 if s.robots[r].events[i - 1].kind == "wait" else 0

    assert "duration" in _broken(case, edit)


def test_verify_names_energy_when_bookkeeping_is_wrong(case):
    def edit(ci, s):
        r, i = _events(s, "task")[0]
        s.robots[r].events[i].energy_after += 1

    assert "energy" in _broken(case, edit)


def test_verify_names_energy_when_a_task_ends_below_its_reserve(case):
    def edit(ci, s):
        r, i = _events(s, "task")[0]
        o = s.robots[r].events[i].task
        reserve = ci.reserve.copy()
        reserve[o] = s.robots[r].events[i].energy_after + 1
        return ci.replace(reserve=reserve)

    assert _broken(case, edit) == {"energy"}


def test_verify_names_energy_when_a_full_charge_stops_short(case):
    ci, schedule = case
    sched = copy.deepcopy(schedule)
    r, i = _events(sched, "charge")[0]
    events = sched.robots[r].events
    short = events[i].energy_after - 1
    delta = short - events[i].energy_after
    for ev in events[i:]:
        ev.energy_after += delta
        if ev is not events[i]:
            ev.energy_before += delta
    full = verify(sched, ci, Variant(charging="full"))
    assert any(e.startswith("[energy]") and "charging=full" in e for e in full.errors)
    partial = verify(sched, ci, Variant(charging="partial"))
    assert not any("charging=full" in e for e in partial.errors)


def test_verify_names_capacity_when_a_charger_serves_too_many(case):
    ci, schedule = case

    # Decode the same particle family on a capacity-2 charger: it overlaps charges, which the
    # capacity-1 instance forbids.
    ci2 = ci.replace(capacity=np.array([2]))
    rng = np.random.default_rng(1)
    for _ in range(300):
        d = decode(ci2, rng.integers(0, 3, ci.n_tasks))
        if not d.feasible:
            continue
        rep = verify(d.schedule, ci)
        if "capacity" in rep.rules():
            assert verify(d.schedule, ci2).ok
            return
    pytest.fail("no overlapping charges found")


def test_verify_names_deadline_when_an_order_is_late(case):
    def edit(ci, s):
        deadline = ci.deadline.copy()
        deadline[-1] = s.makespan() - 1
        return ci.replace(deadline=deadline)

    assert _broken(case, edit) == {"deadline"}


def test_verify_names_order_sequence_when_orders_finish_out_of_order():
    ci = synthetic(4, robots=3, tasks=9, orders=3, deadline_slack=50, ordered_orders=False)
    rng = np.random.default_rng(2)
    ordered = ci.replace(ordered_orders=True)
    for _ in range(300):
        d = decode(ci, rng.integers(0, 3, 9))
        if d.feasible and "order-sequence" in verify(d.schedule, ordered).rules():
            assert verify(d.schedule, ci).ok
            assert verify(d.schedule, ordered).rules() == {"order-sequence"}
            return
    pytest.fail("no out-of-sequence particle found")


def test_verify_names_sequence_when_fixed_order_is_broken():
    ci = synthetic(5, robots=2, tasks=6, orders=1, deadline_slack=50)
    d = decode(ci, np.zeros(6, dtype=int), priority=np.arange(6)[::-1].astype(float))
    assert d.feasible
    assert verify(d.schedule, ci, Variant(sequence="free")).ok
    assert verify(d.schedule, ci, Variant(sequence="fixed")).rules() == {"sequence"}


def test_verify_names_schedule_for_malformed_events(case):
    def edit(ci, s):
        s.robots[0].events.append(Event("teleport", 0, 0, 0, 0))

    assert "schedule" in _broken(case, edit)


def test_verify_rejects_unknown_robot(case):
    def edit(ci, s):
        s.robots.append(RobotSchedule(ci.n_robots + 3, []))

    assert "schedule" in _broken(case, edit)


def test_energy_unaware_skips_energy_rules_only(case):
    ci, schedule = case
    sched = copy.deepcopy(schedule)
    r, i = _events(sched, "task")[0]
    sched.robots[r].events[i].energy_after = -5
    assert verify(sched, ci, Variant(energy="unaware")).ok
    assert "energy" in verify(sched, ci).rules()


def test_every_rule_id_is_documented():
    import easdst.verify as mod

    for rule in RULES:
        assert f"``{rule}``" in (mod.__doc__ or "")


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 500), st.integers(0, 10_000), st.sampled_from(["start", "energy_after"]))
def test_any_single_edit_of_a_decoded_schedule_is_caught(seed, pick, field):
    ci = synthetic(seed, robots=3, tasks=7, orders=2, chargers=2, deadline_slack=50)
    d = decode(ci, np.random.default_rng(seed).integers(0, 3, 7))
    if not d.feasible:
        return
    sched = copy.deepcopy(d.schedule)
    events = [e for rs in sched.robots for e in rs.events]
    ev = events[pick % len(events)]
    setattr(ev, field, getattr(ev, field) + 1)
    expected = "contiguity" if field == "start" else "energy"
    assert expected in verify(sched, ci).rules()
