"""Execute an energy-unaware plan with the source's reactive charging rule (SPEC section 5).

The EU decoder plans as if batteries were infinite. Its plan is then *executed*: each robot
performs its planned tasks in its planned order, and before each task a robot whose battery is
below ``threshold`` (10 %) of E_max drives to the nearest charger (least leg time; ties: lowest
index), waits for the slot that frees first (``capacity[c]`` slots, booked in the order robots
ask for them) and charges to full. A robot whose battery falls below 0 on a leg or a task
*fails*: it stops where it is, the event that drained it is not recorded, and its remaining
tasks are not done. EA and EU are compared on executed schedules (Fig 14, 17).

Execution is a small discrete-event loop: the robot whose clock is earliest (ties: lowest index)
takes its next step, so charger slots go to robots in the order they decide to charge. The same
loop runs the stochastic simulator (:mod:`easdst.simulate`): :class:`Actuals` gives the real
duration, energy and harvest of each leg and task (here: exactly the compiled values).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder import common
from easdst.decoder.reference import decode
from easdst.result import Event, Execution, RobotSchedule, Schedule

REACTIVE_THRESHOLD = 0.10


class Actuals:
    """Duration (ds), energy and harvest (mJ) of legs and tasks as they really happen.

    This base class returns the compiled values (deterministic execution); the simulator
    subclasses it with noise.
    """

    def __init__(self, compiled: CompiledInstance) -> None:
        self.ci = compiled

    def travel(self, robot: int, a: int, b: int) -> tuple[int, int, int]:
        ci = self.ci
        return int(ci.leg_time[a, b]), int(ci.leg_energy[a, b]), int(ci.leg_harvest[a, b])

    def task(self, robot: int, o: int) -> tuple[int, int, int]:
        ci = self.ci
        return int(ci.task_time[o]), int(ci.task_energy[o]), int(ci.task_harvest[o])


@dataclass
class Executed:
    """An executed plan.

    Parameters
    ----------
    makespan
        Latest end of a completed task, ds.
    failures
        Robots whose battery was depleted.
    schedule
        The events that happened (up to each failure).
    completed
        True when every task was done.
    failed_robots
        Which robots failed.
    deadline_misses
        Orders not complete by their deadline (an unfinished order counts as missed).
    charges
        Reactive charging stops taken.
    """

    makespan: int
    failures: int
    schedule: Schedule
    completed: bool
    failed_robots: list[int] = field(default_factory=list)
    deadline_misses: int = 0
    charges: int = 0


def execute_eu(
    compiled: CompiledInstance,
    assign: object,
    priority: object | None = None,
    threshold: float = REACTIVE_THRESHOLD,
) -> Executed:
    """Run the EU plan of particle ``assign`` with reactive charging (SPEC section 5).

    Parameters
    ----------
    compiled
        The instance.
    assign
        int[M]: the robot of each task (the EU plan is its energy-blind decoding).
    priority
        float[M] random keys of the plan (None: global order).
    threshold
        Fraction of E_max below which a robot charges before its next task.
    """
    plan = decode(compiled, common.check_particle(compiled, assign), priority, energy_aware=False)
    sequences = [rs.tasks() for rs in plan.schedule.robots]
    return run_reactive(compiled, sequences, Actuals(compiled), threshold)


def plan_execution(
    compiled: CompiledInstance,
    assign: object,
    priority: object | None,
    planned_makespan: int,
    *,
    energy_aware: bool,
) -> Execution:
    """How a decoded plan executes: as planned (EA), or with the reactive rule (EU)."""
    planned = int(planned_makespan)
    if energy_aware:
        return Execution(planned_makespan=planned, executed_makespan=planned)
    executed = execute_eu(compiled, assign, priority)
    return Execution(
        planned_makespan=planned,
        executed_makespan=int(executed.makespan),
        failures=int(executed.failures),
        completed=bool(executed.completed),
        charges=int(executed.charges),
    )


def run_reactive(
    compiled: CompiledInstance,
    sequences: list[list[int]],
    actuals: Actuals,
    threshold: float = REACTIVE_THRESHOLD,
) -> Executed:
    """Execute each robot's task sequence with the reactive charging rule."""
    ci = compiled
    n = ci.n_robots
    node = [int(ci.start_node[r]) for r in range(n)]
    clock = [0] * n
    energy = [int(ci.e0[r]) for r in range(n)]
    events: list[list[Event]] = [[] for _ in range(n)]
    position = [0] * n
    free_at = [[0] * int(k) for k in ci.capacity]
    failed: list[int] = []
    charges = 0
    while True:
        ready = [r for r in range(n) if r not in failed and position[r] < len(sequences[r])]
        if not ready:
            break
        r = min(ready, key=lambda k: (clock[k], k))
        o = sequences[r][position[r]]
        position[r] += 1
        step: list[Event] = []
        if energy[r] < threshold * float(ci.e_max[r]) and ci.n_chargers:
            step += _reactive_charge(ci, actuals, r, node[r], clock[r], energy[r], free_at)
            charges += 1
        here, time, level = node[r], clock[r], energy[r]
        if step:
            here, time, level = int(step[-1].to_node), step[-1].end, step[-1].energy_after  # type: ignore[arg-type]
        step += _drive_and_execute(ci, actuals, r, here, time, level, o)
        survived = _until_depleted(step)
        events[r].extend(survived)
        if survived:
            node[r] = int(survived[-1].to_node)  # type: ignore[arg-type]
            clock[r], energy[r] = survived[-1].end, survived[-1].energy_after
        if len(survived) < len(step):
            failed.append(r)
    schedule = Schedule([RobotSchedule(r, events[r]) for r in range(n)])
    return summarise(ci, schedule, failed, charges)


def travel_event(actuals: Actuals, r: int, a: int, b: int, time: int, energy: int) -> list[Event]:
    """The travel a -> b as it happens (none when already there)."""
    duration, spent, gained = actuals.travel(r, a, b)
    if a == b and duration == 0 and spent == gained:
        return []
    return [Event("travel", time, time + duration, energy, energy - spent + gained, a, b)]


def _drive_and_execute(
    ci: CompiledInstance, actuals: Actuals, r: int, node: int, time: int, energy: int, o: int
) -> list[Event]:
    pick, drop = int(ci.pick_node[o]), int(ci.drop_node[o])
    step = travel_event(actuals, r, node, pick, time, energy)
    if step:
        time, energy = step[-1].end, step[-1].energy_after
    duration, spent, gained = actuals.task(r, o)
    step.append(
        Event("task", time, time + duration, energy, energy - spent + gained, pick, drop, o)
    )
    return step


def _reactive_charge(
    ci: CompiledInstance,
    actuals: Actuals,
    r: int,
    node: int,
    time: int,
    energy: int,
    free_at: list[list[int]],
) -> list[Event]:
    """Drive to the nearest charger, wait for the first free slot, charge to full; book it."""
    c = int(np.argmin(ci.leg_time[node, ci.charger_node]))
    at = int(ci.charger_node[c])
    step = travel_event(actuals, r, node, at, time, energy)
    if step:
        time, energy = step[-1].end, step[-1].energy_after
        if energy < 0:
            return step
    slot = int(np.argmin(free_at[c]))
    begin = max(time, free_at[c][slot])
    if begin > time:
        step.append(Event("wait", time, begin, energy, energy, at, at, None, c))
    full = max(int(ci.e_max[r]), energy)
    end = begin + ci.charge_time(c, full - energy)
    step.append(Event("charge", begin, end, energy, full, at, at, None, c))
    free_at[c][slot] = end
    return step


def _until_depleted(events: list[Event]) -> list[Event]:
    """The events before the first one that drains the battery below 0."""
    for i, ev in enumerate(events):
        if ev.energy_after < 0 or ev.energy_before < 0:
            return events[:i]
    return events


def summarise(
    compiled: CompiledInstance, schedule: Schedule, failed: list[int], charges: int
) -> Executed:
    """Makespan, completion and deadline misses of an executed schedule."""
    done: dict[int, int] = {}
    for rs in schedule.robots:
        for ev in rs.events:
            if ev.kind == "task":
                done[int(ev.task)] = ev.end  # type: ignore[arg-type]
    misses = 0
    for m in range(compiled.n_orders):
        tasks = [int(o) for o in compiled.tasks_of_order(m)]
        if not tasks:
            continue
        if any(o not in done for o in tasks) or max(done[o] for o in tasks) > int(
            compiled.deadline[m]
        ):
            misses += 1
    return Executed(
        makespan=schedule.makespan(),
        failures=len(failed),
        schedule=schedule,
        completed=len(done) == compiled.n_tasks,
        failed_robots=sorted(failed),
        deadline_misses=misses,
        charges=charges,
    )
