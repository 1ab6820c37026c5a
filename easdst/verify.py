"""Verify a schedule against every rule of SPEC section 4 and recompute its makespan.

One function, :func:`verify`, re-checks the events of a :class:`~easdst.result.Schedule`
against a :class:`~easdst.compiled.CompiledInstance` (SPEC section 6). Every schedule a solver
returns passes through it; a failure is a bug in the solver, never a data point.

Each broken rule is reported as one string that starts with a stable rule id in brackets, then
the robot and event it concerns (events are numbered from 0 within a robot's list)::

    [energy] robot 1 event 4: task 7 leaves 120 mJ, below its reserve 300 mJ (Eq 16)

Rule ids (:data:`RULES`):

``schedule``
    Structure: unknown or repeated robot, unknown event kind, a field the kind needs missing or
    out of range.
``coverage``
    Each task exactly once (Eq 4).
``contiguity``
    Per robot, the first event starts at time 0 at the robot's start node; every later event
    starts when and where the previous one ended (travel from the current node, a task from its
    pick node ending at its drop node, a charge or a wait where the robot stands, a charge at a
    charger node).
``duration``
    ``end - start`` at least the compiled leg time (travel), task time (task),
    ``ceil((after - before) / charge_rate)`` (charge); never negative.
``energy`` (EA only)
    The first event starts with ``e0``; each event starts with the energy the previous one
    ended with; bookkeeping exactly as compiled (travel and task: ``after = before - energy +
    harvest``; wait: unchanged; charge: ``before <= after <= e_max``, and ``after == e_max``
    with ``charging=full``); energy never below 0, and at least ``reserve[o]`` after task o
    (Eq 16).
``capacity`` (EA only)
    At every instant, at most ``capacity[c]`` charge events overlap at charger c (waiting does
    not take a slot; a zero-length charge takes none).
``deadline``
    Completion of order m (latest end of its tasks) at most ``deadline[m]`` (Eq 15).
``order-sequence``
    With ``compiled.ordered_orders``: completion(m_i) >= completion(m_{i-1}) (Eq 17), over the
    orders that have tasks.
``sequence``
    ``sequence=fixed``: each robot performs its tasks in increasing compiled index (the compiled
    tasks are numbered in global order).

``energy=unaware`` (EU) skips the ``energy`` and ``capacity`` rules (SPEC section 4: EU drops
constraints 2-3) and forbids nothing else: an EU plan has no charging, an executed EU schedule
(reactive charging, :func:`easdst.decoder.execute_eu`) may have some, and both verify.

The makespan is recomputed as the latest task end (Eq 14).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from easdst.compiled import CompiledInstance
from easdst.errors import ScheduleBug
from easdst.result import EVENT_KINDS, Event, Result, RobotSchedule, Schedule, Variant

RULES: tuple[str, ...] = (
    "schedule",
    "coverage",
    "contiguity",
    "duration",
    "energy",
    "capacity",
    "deadline",
    "order-sequence",
    "sequence",
)


@dataclass
class VerifyReport:
    """What :func:`verify` found.

    Parameters
    ----------
    ok
        True when no rule is broken.
    errors
        One message per broken rule instance, each starting with ``[rule-id]``.
    makespan
        Latest task end in ds (Eq 14), recomputed from the events.
    """

    ok: bool
    errors: list[str] = field(default_factory=list)
    makespan: int = 0

    def rules(self) -> set[str]:
        """The ids of the broken rules."""
        return {e[1 : e.index("]")] for e in self.errors if e.startswith("[")}


def verify(
    schedule: Schedule, compiled: CompiledInstance, variant: Variant | None = None
) -> VerifyReport:
    """Check ``schedule`` against every rule of SPEC section 4 for ``variant``.

    Parameters
    ----------
    schedule
        The events of each robot.
    compiled
        The instance the schedule claims to solve.
    variant
        The problem variant the schedule is meant for (default: fixed / full / aware).

    Returns
    -------
    VerifyReport
        ``ok``, every broken rule (see :data:`RULES`), and the recomputed makespan.
    """
    variant = variant or Variant()
    errors: list[str] = []
    well_formed = _check_structure(schedule, compiled, errors)
    _check_coverage(schedule, compiled, errors)
    for rs in well_formed:
        _check_contiguity(rs, compiled, errors)
        _check_durations(rs, compiled, errors)
        if variant.aware:
            _check_energy(rs, compiled, variant, errors)
        if variant.sequence == "fixed":
            _check_fixed_sequence(rs, errors)
    if variant.aware:
        _check_capacity(well_formed, compiled, errors)
    completion = _order_completion(schedule, compiled)
    _check_deadlines(completion, compiled, errors)
    if compiled.ordered_orders:
        _check_order_sequence(completion, errors)
    return VerifyReport(ok=not errors, errors=errors, makespan=schedule.makespan())


# --------------------------------------------------------------------------- structure
def _where(robot: int, index: int) -> str:
    return f"robot {robot} event {index}"


def _check_structure(
    schedule: Schedule, compiled: CompiledInstance, errors: list[str]
) -> list[RobotSchedule]:
    """Robot ids valid and unique, event kinds known, the fields each kind needs in range.

    Returns the robot schedules whose events are well formed (the only ones checked further).
    """
    seen: set[int] = set()
    good: list[RobotSchedule] = []
    for rs in schedule.robots:
        if not 0 <= rs.robot < compiled.n_robots:
            errors.append(
                f"[schedule] robot {rs.robot}: no such robot (0..{compiled.n_robots - 1})"
            )
            continue
        if rs.robot in seen:
            errors.append(f"[schedule] robot {rs.robot}: listed more than once")
            continue
        seen.add(rs.robot)
        problems = [_event_problem(ev, compiled) for ev in rs.events]
        for i, problem in enumerate(problems):
            if problem:
                errors.append(f"[schedule] {_where(rs.robot, i)}: {problem}")
        if not any(problems):
            good.append(rs)
    return good


def _event_problem(ev: Event, compiled: CompiledInstance) -> str | None:
    if ev.kind not in EVENT_KINDS:
        return f"unknown kind {ev.kind!r} (use one of {', '.join(EVENT_KINDS)})"
    if ev.kind == "travel":
        for name in ("from_node", "to_node"):
            value = getattr(ev, name)
            if value is None or not 0 <= value < compiled.n_nodes:
                return f"travel needs {name} in 0..{compiled.n_nodes - 1}, got {value}"
    if ev.kind == "task" and (ev.task is None or not 0 <= ev.task < compiled.n_tasks):
        return f"task event needs task in 0..{compiled.n_tasks - 1}, got {ev.task}"
    if ev.kind == "charge" and (ev.charger is None or not 0 <= ev.charger < compiled.n_chargers):
        return f"charge event needs charger in 0..{compiled.n_chargers - 1}, got {ev.charger}"
    if ev.kind == "wait" and ev.charger is not None and not 0 <= ev.charger < compiled.n_chargers:
        return f"wait event names charger {ev.charger}, which does not exist"
    return None


# --------------------------------------------------------------------------- rules
def _check_coverage(schedule: Schedule, compiled: CompiledInstance, errors: list[str]) -> None:
    """Each task exactly once (Eq 4)."""
    done: dict[int, list[int]] = defaultdict(list)
    for rs in schedule.robots:
        for ev in rs.events:
            if ev.kind == "task" and ev.task is not None:
                done[ev.task].append(rs.robot)
    for o in range(compiled.n_tasks):
        if o not in done:
            errors.append(f"[coverage] task {o}: not performed by any robot")
        elif len(done[o]) > 1:
            errors.append(f"[coverage] task {o}: performed {len(done[o])} times (robots {done[o]})")


def _check_contiguity(rs: RobotSchedule, compiled: CompiledInstance, errors: list[str]) -> None:
    """Events start at 0 at the start node and follow each other in time and place."""
    node = int(compiled.start_node[rs.robot])
    time = 0
    for i, ev in enumerate(rs.events):
        where = _where(rs.robot, i)
        if ev.start != time:
            errors.append(f"[contiguity] {where}: starts at {ev.start} ds, previous end is {time}")
        begin, finish = _event_nodes(ev, compiled, node)
        if begin != node:
            errors.append(
                f"[contiguity] {where}: {ev.kind} starts at node {begin}, robot is at node {node}"
            )
        node, time = finish, ev.end


def _event_nodes(ev: Event, compiled: CompiledInstance, node: int) -> tuple[int, int]:
    """Node where an event starts and where it ends (``node``: where the robot stands)."""
    if ev.kind == "travel":
        return int(ev.from_node), int(ev.to_node)  # type: ignore[arg-type]
    if ev.kind == "task":
        return int(compiled.pick_node[ev.task]), int(compiled.drop_node[ev.task])
    if ev.kind == "charge":
        at = int(compiled.charger_node[ev.charger])
        return at, at
    at = node if ev.from_node is None else int(ev.from_node)  # wait
    return at, at


def _check_durations(rs: RobotSchedule, compiled: CompiledInstance, errors: list[str]) -> None:
    """Durations at least the compiled times; charges at least ceil(amount / rate)."""
    for i, ev in enumerate(rs.events):
        where = _where(rs.robot, i)
        length = ev.end - ev.start
        if length < 0:
            errors.append(f"[duration] {where}: ends at {ev.end} before it starts at {ev.start}")
            continue
        if ev.kind == "travel":
            need = int(compiled.leg_time[ev.from_node, ev.to_node])
            what = f"leg {ev.from_node}->{ev.to_node}"
        elif ev.kind == "task":
            need = int(compiled.task_time[ev.task])
            what = f"task {ev.task}"
        elif ev.kind == "charge":
            need = compiled.charge_time(int(ev.charger), ev.energy_after - ev.energy_before)  # type: ignore[arg-type]
            what = f"charging {ev.energy_after - ev.energy_before} mJ at charger {ev.charger}"
        else:
            continue
        if length < need:
            errors.append(f"[duration] {where}: {what} takes {length} ds, needs at least {need}")


def _check_energy(
    rs: RobotSchedule, compiled: CompiledInstance, variant: Variant, errors: list[str]
) -> None:
    """Exact bookkeeping, energy >= 0, reserve after each task (Eq 16), charge bounds (Eq 9)."""
    r = rs.robot
    energy = int(compiled.e0[r])
    e_max = int(compiled.e_max[r])
    for i, ev in enumerate(rs.events):
        where = _where(r, i)
        if ev.energy_before != energy:
            errors.append(
                f"[energy] {where}: starts with {ev.energy_before} mJ, previous state is {energy}"
            )
        before, after = ev.energy_before, ev.energy_after
        expected = _expected_after(ev, compiled)
        if expected is not None and after != expected:
            errors.append(
                f"[energy] {where}: {ev.kind} ends with {after} mJ, bookkeeping gives {expected}"
            )
        if ev.kind == "charge":
            if after < before or after > e_max:
                errors.append(
                    f"[energy] {where}: charge from {before} to {after} mJ leaves [before, "
                    f"e_max={e_max}]"
                )
            elif variant.charging == "full" and after != e_max:
                errors.append(
                    f"[energy] {where}: charging=full but charge ends at {after} mJ, "
                    f"not e_max={e_max} (Eq 9)"
                )
        if min(before, after) < 0:
            errors.append(f"[energy] {where}: battery below 0 ({min(before, after)} mJ)")
        if ev.kind == "task" and after < int(compiled.reserve[ev.task]):
            errors.append(
                f"[energy] {where}: task {ev.task} leaves {after} mJ, below its reserve "
                f"{int(compiled.reserve[ev.task])} mJ (Eq 16)"
            )
        energy = after


def _expected_after(ev: Event, compiled: CompiledInstance) -> int | None:
    before = ev.energy_before
    if ev.kind == "travel":
        a, b = ev.from_node, ev.to_node
        return before - int(compiled.leg_energy[a, b]) + int(compiled.leg_harvest[a, b])
    if ev.kind == "task":
        return before - int(compiled.task_energy[ev.task]) + int(compiled.task_harvest[ev.task])
    if ev.kind == "wait":
        return before
    return None


def _check_capacity(
    robots: list[RobotSchedule], compiled: CompiledInstance, errors: list[str]
) -> None:
    """At most capacity[c] robots charge at charger c at any instant (SPEC section 4, rule 3)."""
    sweep: dict[int, list[tuple[int, int, int]]] = defaultdict(list)
    for rs in robots:
        for ev in rs.events:
            if ev.kind == "charge" and ev.end > ev.start:
                sweep[int(ev.charger)].append((ev.start, 1, rs.robot))  # type: ignore[arg-type]
                sweep[int(ev.charger)].append((ev.end, -1, rs.robot))  # type: ignore[arg-type]
    for c, points in sorted(sweep.items()):
        points.sort(key=lambda p: (p[0], p[1]))  # ends before starts at the same instant
        busy: set[int] = set()
        reported = False
        for t, delta, robot in points:
            if delta < 0:
                busy.discard(robot)
                continue
            busy.add(robot)
            if len(busy) > int(compiled.capacity[c]) and not reported:
                errors.append(
                    f"[capacity] charger {c} at {t} ds: {len(busy)} robots charging "
                    f"({sorted(busy)}), capacity {int(compiled.capacity[c])}"
                )
                reported = True


def _order_completion(schedule: Schedule, compiled: CompiledInstance) -> dict[int, int]:
    """Completion of each order that has a performed task: latest end of its tasks."""
    completion: dict[int, int] = {}
    for rs in schedule.robots:
        for ev in rs.events:
            if ev.kind == "task" and ev.task is not None and 0 <= ev.task < compiled.n_tasks:
                m = int(compiled.order_of[ev.task])
                completion[m] = max(completion.get(m, ev.end), ev.end)
    return completion


def _check_deadlines(
    completion: dict[int, int], compiled: CompiledInstance, errors: list[str]
) -> None:
    """Every order complete by its deadline (Eq 15)."""
    for m, done in sorted(completion.items()):
        if done > int(compiled.deadline[m]):
            errors.append(
                f"[deadline] order {m}: completes at {done} ds, deadline {int(compiled.deadline[m])}"
            )


def _check_order_sequence(completion: dict[int, int], errors: list[str]) -> None:
    """completion(m_i) >= completion(m_{i-1}) over orders that have tasks (Eq 17)."""
    previous: tuple[int, int] | None = None
    for m, done in sorted(completion.items()):
        if previous is not None and done < previous[1]:
            errors.append(
                f"[order-sequence] order {m}: completes at {done} ds, before order "
                f"{previous[0]} at {previous[1]} (Eq 17)"
            )
        previous = (m, done)


def _check_fixed_sequence(rs: RobotSchedule, errors: list[str]) -> None:
    """sequence=fixed: a robot's tasks appear in increasing compiled index."""
    last = -1
    for i, ev in enumerate(rs.events):
        if ev.kind == "task" and ev.task is not None:
            if ev.task < last:
                errors.append(
                    f"[sequence] {_where(rs.robot, i)}: task {ev.task} after task {last} "
                    "(sequence=fixed needs increasing global order)"
                )
            last = max(last, ev.task)


def check_result(result: Result, compiled: CompiledInstance, solver: str | None = None) -> None:
    """Pass a solver's schedule through :func:`verify` (SPEC section 6) or raise ScheduleBug.

    Applies when the result carries a schedule and claims one (``optimal``, ``feasible``,
    ``time_limit``); the reported objective must equal the verified makespan. Sets
    ``result.verified`` when it passes.
    """
    if result.schedule is None or result.status not in ("optimal", "feasible", "time_limit"):
        return
    name = solver or result.solver
    report = verify(result.schedule, compiled, result.variant)
    if not report.ok:
        raise ScheduleBug(
            f"{name} returned a schedule that fails verify: " + "; ".join(report.errors[:5])
        )
    if result.objective is not None and report.makespan != result.objective:
        raise ScheduleBug(
            f"{name} reports objective {result.objective} but its schedule "
            f"has makespan {report.makespan}"
        )
    result.verified = True
