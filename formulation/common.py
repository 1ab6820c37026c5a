"""Shared pieces of the exact models: the plan a model solves for, and its events.

Both :mod:`formulation.cpsat` and :mod:`formulation.milp` solve for the same thing, a
:class:`Plan`: per robot, the sequence of its tasks, and before each task an optional charging
detour (SPEC section 4: "before any task it may detour to a charger: drive there, wait for a
free slot, charge, drive to the task's pick point"). A :class:`Visit` fixes the times the model
chose (charge start and amount, task start); :func:`plan_to_schedule` turns it into the contiguous
event list of SPEC section 6 with exact, unclamped energy bookkeeping (``easdst/compiled.py``):

* a robot leaves as soon as its previous event ends and waits at the destination (pick point or
  charger) until the model's start time; waiting robots neither drain nor harvest;
* a charge event lasts exactly ``ceil(amount / charge_rate)`` ds from the model's charge start;
* a leg from a node to itself (zero time, zero energy) produces no travel event.

:func:`schedule_to_plan` reads a plan back from any schedule of that shape (a heuristic's or
decoder's result), for warm starts. :func:`identical_robot_classes` groups interchangeable robots
(same start node, e0 and e_max) for symmetry breaking.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from easdst.compiled import CompiledInstance
from easdst.decoder.greedy import greedy_assignment
from easdst.decoder.reference import decode
from easdst.errors import SolverError
from easdst.result import Event, Result, RobotSchedule, Schedule, Variant


@dataclass(frozen=True)
class Visit:
    """One task of a robot's sequence with its optional charging detour before it.

    Parameters
    ----------
    task
        Compiled task index.
    start
        Time (ds) the task starts at its pick point.
    charger
        Charger index of the detour before the task, or None for a direct drive.
    charge_start
        Time (ds) the robot starts charging (only with a charger).
    charge_amount
        Energy (mJ) charged (only with a charger); the charge lasts
        ``ceil(charge_amount / charge_rate[charger])`` ds.
    """

    task: int
    start: int
    charger: int | None = None
    charge_start: int = 0
    charge_amount: int = 0


@dataclass
class Plan:
    """The decision of an exact model: per robot, its visits in execution order."""

    robots: list[list[Visit]] = field(default_factory=list)

    def makespan(self, ci: CompiledInstance) -> int:
        ends = [v.start + int(ci.task_time[v.task]) for seq in self.robots for v in seq]
        return max(ends, default=0)

    def robot_of(self, n_tasks: int) -> list[int]:
        out = [-1] * n_tasks
        for r, seq in enumerate(self.robots):
            for v in seq:
                out[v.task] = r
        return out


def _travel(ci: CompiledInstance, t: int, e: int, a: int, b: int) -> Event:
    return Event(
        kind="travel",
        start=t,
        end=t + int(ci.leg_time[a, b]),
        energy_before=e,
        energy_after=e - int(ci.leg_energy[a, b]) + int(ci.leg_harvest[a, b]),
        from_node=a,
        to_node=b,
    )


def _wait(t: int, until: int, e: int, node: int) -> Event:
    return Event(
        kind="wait",
        start=t,
        end=until,
        energy_before=e,
        energy_after=e,
        from_node=node,
        to_node=node,
    )


def robot_events(ci: CompiledInstance, robot: int, visits: list[Visit]) -> list[Event]:
    """The contiguous events of one robot executing ``visits`` (see the module docstring)."""
    events: list[Event] = []
    t, e, pos = 0, int(ci.e0[robot]), int(ci.start_node[robot])

    def go(target: int, until: int) -> None:
        nonlocal t, e, pos
        if target != pos:
            ev = _travel(ci, t, e, pos, target)
            events.append(ev)
            t, e, pos = ev.end, ev.energy_after, target
        if until < t:
            raise SolverError(f"plan of robot {robot} arrives at node {target} after {until}")
        if until > t:
            events.append(_wait(t, until, e, pos))
            t = until

    for v in visits:
        if v.charger is not None:
            node = int(ci.charger_node[v.charger])
            go(node, v.charge_start)
            end = t + ci.charge_time(v.charger, v.charge_amount)
            events.append(
                Event(
                    kind="charge",
                    start=t,
                    end=end,
                    energy_before=e,
                    energy_after=e + v.charge_amount,
                    from_node=node,
                    to_node=node,
                    charger=v.charger,
                )
            )
            t, e = end, e + v.charge_amount
        pick, drop = int(ci.pick_node[v.task]), int(ci.drop_node[v.task])
        go(pick, v.start)
        end = t + int(ci.task_time[v.task])
        after = e - int(ci.task_energy[v.task]) + int(ci.task_harvest[v.task])
        events.append(
            Event(
                kind="task",
                start=t,
                end=end,
                energy_before=e,
                energy_after=after,
                from_node=pick,
                to_node=drop,
                task=v.task,
            )
        )
        t, e, pos = end, after, drop
    return events


def plan_to_schedule(ci: CompiledInstance, plan: Plan) -> Schedule:
    """The SPEC section 6 schedule of ``plan``: one robot entry per robot, events contiguous."""
    return Schedule(
        [RobotSchedule(r, robot_events(ci, r, plan.robots[r])) for r in range(ci.n_robots)]
    )


def schedule_to_plan(ci: CompiledInstance, schedule: Schedule) -> Plan | None:
    """Read a plan back from a schedule with at most one charge before each task.

    Returns None when the schedule has another shape (two charges between tasks, an unknown
    robot), so a caller can skip the warm start instead of hinting nonsense.
    """
    robots: list[list[Visit]] = [[] for _ in range(ci.n_robots)]
    for rs in schedule.robots:
        if not 0 <= rs.robot < ci.n_robots:
            return None
        pending: Event | None = None
        for ev in rs.events:
            if ev.kind == "charge":
                if pending is not None or ev.charger is None:
                    return None
                pending = ev
            elif ev.kind == "task":
                if ev.task is None:
                    return None
                if pending is None:
                    robots[rs.robot].append(Visit(int(ev.task), int(ev.start)))
                else:
                    robots[rs.robot].append(
                        Visit(
                            int(ev.task),
                            int(ev.start),
                            int(pending.charger),  # type: ignore[arg-type]
                            int(pending.start),
                            int(pending.energy_after - pending.energy_before),
                        )
                    )
                pending = None
    done = sorted(v.task for seq in robots for v in seq)
    if done != list(range(ci.n_tasks)):
        return None
    return Plan(robots)


def plan_fits_variant(ci: CompiledInstance, plan: Plan, variant: Variant) -> bool:
    """Whether ``plan`` lies in the search space of the exact models for ``variant``.

    Checks the sequence rule, that EU plans do not charge, that ``charging=full`` detours end
    at e_max, and that the plan's times can be executed (:func:`plan_to_schedule`). The other
    rules (energy, capacity, deadlines) are :func:`easdst.verify.verify`'s job.
    """
    for seq in plan.robots:
        tasks = [v.task for v in seq]
        if variant.sequence == "fixed" and tasks != sorted(tasks):
            return False
        if not variant.aware and any(v.charger is not None for v in seq):
            return False
    try:
        schedule = plan_to_schedule(ci, plan)
    except SolverError:
        return False
    if variant.aware and variant.charging == "full":
        for rs in schedule.robots:
            for ev in rs.events:
                if ev.kind == "charge" and ev.energy_after != int(ci.e_max[rs.robot]):
                    return False
    return True


def initial_plan(
    ci: CompiledInstance, variant: Variant, warm_start: Result | None
) -> tuple[Plan | None, str]:
    """The plan that sets an exact model's horizon and hints, and where it came from.

    The warm start when its schedule fits ``variant``; else the ``greedy`` heuristic's plan
    (tasks in global order, full charges, so it fits every EA variant; an EU plan fits EU) when
    it is available and feasible; else None (the caller uses ``compiled.horizon()``).
    """
    if (
        warm_start is not None
        and warm_start.schedule is not None
        and warm_start.variant.aware == variant.aware
    ):
        plan = schedule_to_plan(ci, warm_start.schedule)
        if plan is not None and plan_fits_variant(ci, plan, variant):
            return canonical_robot_order(ci, plan), "warm_start"
    # Greedy dispatch is a decoder rule on the ground floor: no registry round trip.
    assign = greedy_assignment(ci, energy_aware=variant.aware)
    decoded = decode(ci, assign, energy_aware=variant.aware)
    if decoded.feasible:
        plan = schedule_to_plan(ci, decoded.schedule)
        if plan is not None and plan_fits_variant(ci, plan, variant):
            return canonical_robot_order(ci, plan), "greedy"
    return None, "horizon"


def identical_robot_classes(ci: CompiledInstance) -> list[list[int]]:
    """Groups (size >= 2) of interchangeable robots: same start node, e0 and e_max."""
    groups: dict[tuple[int, int, int], list[int]] = {}
    for r in range(ci.n_robots):
        key = (int(ci.start_node[r]), int(ci.e0[r]), int(ci.e_max[r]))
        groups.setdefault(key, []).append(r)
    return [g for g in groups.values() if len(g) >= 2]


def canonical_robot_order(ci: CompiledInstance, plan: Plan) -> Plan:
    """Permute identical robots so their first tasks increase (unused robots last).

    The exact models break robot symmetry this way (:func:`identical_robot_classes`); a hint
    must be permuted the same way to stay feasible.
    """
    robots = [list(seq) for seq in plan.robots]
    for group in identical_robot_classes(ci):
        seqs = [robots[r] for r in group]
        seqs.sort(key=lambda s: min((v.task for v in s), default=ci.n_tasks))
        for r, s in zip(group, seqs, strict=True):
            robots[r] = s
    return Plan(robots)


def nonempty_orders(ci: CompiledInstance) -> list[int]:
    """Orders that have at least one task, in index order (Eq 15, Eq 17 apply to these)."""
    return [m for m in range(ci.n_orders) if len(ci.tasks_of_order(m))]


@dataclass
class Frame:
    """Horizon, root bound and start plan of an exact model (shared by CP-SAT and the MILP).

    ``horizon`` is the start plan's makespan when there is one, else the latest deadline (every
    task ends by its order's deadline, so every feasible makespan is at most that). ``bound`` is
    :func:`formulation.bounds.lower_bound`. ``infeasible`` says why the instance has no
    schedule at all when that is clear before solving (a deadline below a task's own time, or
    the lower bound above the horizon).
    """

    plan: Plan | None
    source: str
    horizon: int
    bound: int
    infeasible: str | None = None


def frame(ci: CompiledInstance, variant: Variant, warm_start: Result | None) -> Frame:
    """The :class:`Frame` of ``ci`` for ``variant``."""
    from formulation.bounds import lower_bound

    plan, source = initial_plan(ci, variant, warm_start)
    bound = lower_bound(ci, variant)
    if plan is not None:
        horizon = plan.makespan(ci)
        return Frame(plan, source, horizon, min(bound, horizon))
    horizon = int(ci.deadline.max(initial=0))
    late = [j for j in range(ci.n_tasks) if ci.deadline[ci.order_of[j]] < ci.task_time[j]]
    if late:
        why = f"task {late[0]} takes longer than its order's deadline"
        return Frame(None, source, horizon, bound, why)
    if bound > horizon:
        why = f"lower bound {bound} ds exceeds the latest deadline {horizon} ds"
        return Frame(None, source, horizon, bound, why)
    return Frame(None, source, horizon, bound)
