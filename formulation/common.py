"""Shared pieces of the exact models: the plan they solve for, its events, and their result.

Both :mod:`formulation.cpsat` and :mod:`formulation.milp` solve for the same thing, a
:class:`RoutePlan`: per robot, the sequence of its tasks, and before each task an optional
charging detour (SPEC section 4: "before any task it may detour to a charger: drive there, wait
for a free slot, charge, drive to the task's pick point"). (The name keeps it apart from the
decoder's task placement, :class:`easdst.decoder.plain.Plan`.) A :class:`Visit` fixes the
times the model chose (charge start and amount, task start); :func:`plan_to_schedule` turns it
into the contiguous event list of SPEC section 6 with exact, unclamped energy bookkeeping
(``easdst/compiled.py``):

* a robot leaves as soon as its previous event ends and waits at the destination (pick point or
  charger) until the model's start time; waiting robots neither drain nor harvest;
* a charge event lasts exactly ``ceil(amount / charge_rate)`` ds from the model's charge start;
* a leg from a node to itself (zero time, zero energy) produces no travel event.

:func:`schedule_to_plan` reads a plan back from any schedule of that shape (a heuristic's or
decoder's result), for warm starts. :func:`identical_robot_classes` groups interchangeable robots
(same start node, e0 and e_max) for symmetry breaking.

Both models run the same frame around their solver call:

1. :func:`frame`: the start plan (:func:`initial_plan`: the warm start, else the greedy dispatch
   rule of the decoder, ``easdst.decoder.greedy``), the horizon, and the root bound posted as
   ``makespan >= LB``: :func:`formulation.bounds.lower_bound` of the variant and, for EA, of its
   EU relaxation (EU drops constraints, so its bound holds for EA; it can be the larger one,
   since EA lets a leg into a task start at a charger).
2. :class:`Budget`: ``options.time_limit`` is wall time from the start of ``solve``: model
   building, the solver call and reading the solution all spend it (a limit is a promise).
3. :func:`exact_result`: one function turns what the solver established, in plain values
   (:class:`Outcome`: a plan or none, a dual bound, a proof), into the :class:`Result`
   (SPEC section 6): the objective is the better of the solver's plan and the start plan (so a
   warm-started run is never worse than its start), the bound the largest valid one, ``optimal``
   only when bound = objective, ``infeasible`` only with a proof, ``no_solution`` when the
   solver stopped without a schedule and without a proof.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from easdst.compiled import CompiledInstance
from easdst.decoder.greedy import greedy_assignment
from easdst.decoder.plain import decode
from easdst.errors import SolverError
from easdst.result import Event, IncumbentLog, Result, RobotSchedule, Schedule, Status, Variant
from easdst.stop import Clock, Stop, StopReason
from easdst.verify import verify

#: SPEC section 6: an exact solver stopped without a schedule and without a proof.
NO_SOLUTION = "no_solution"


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
class RoutePlan:
    """The decision of an exact model: per robot, its visits in execution order."""

    robots: list[list[Visit]] = field(default_factory=list)

    def makespan(self, compiled: CompiledInstance) -> int:
        ends = [v.start + int(compiled.task_time[v.task]) for seq in self.robots for v in seq]
        return max(ends, default=0)


def _travel(compiled: CompiledInstance, t: int, e: int, a: int, b: int) -> Event:
    return Event(
        kind="travel",
        start=t,
        end=t + int(compiled.leg_time[a, b]),
        energy_before=e,
        energy_after=e - int(compiled.leg_energy[a, b]) + int(compiled.leg_harvest[a, b]),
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


def robot_events(compiled: CompiledInstance, robot: int, visits: list[Visit]) -> list[Event]:
    """The contiguous events of one robot executing ``visits`` (see the module docstring)."""
    events: list[Event] = []
    t, e, pos = 0, int(compiled.e0[robot]), int(compiled.start_node[robot])

    def go(target: int, until: int) -> None:
        nonlocal t, e, pos
        if target != pos:
            ev = _travel(compiled, t, e, pos, target)
            events.append(ev)
            t, e, pos = ev.end, ev.energy_after, target
        if until < t:
            raise SolverError(f"plan of robot {robot} arrives at node {target} after {until}")
        if until > t:
            events.append(_wait(t, until, e, pos))
            t = until

    for v in visits:
        if v.charger is not None:
            node = int(compiled.charger_node[v.charger])
            go(node, v.charge_start)
            end = t + compiled.charge_time(v.charger, v.charge_amount)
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
        pick, drop = int(compiled.pick_node[v.task]), int(compiled.drop_node[v.task])
        go(pick, v.start)
        end = t + int(compiled.task_time[v.task])
        after = e - int(compiled.task_energy[v.task]) + int(compiled.task_harvest[v.task])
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


def plan_to_schedule(compiled: CompiledInstance, plan: RoutePlan) -> Schedule:
    """The SPEC section 6 schedule of ``plan``: one robot entry per robot, events contiguous."""
    return Schedule(
        [
            RobotSchedule(r, robot_events(compiled, r, plan.robots[r]))
            for r in range(compiled.n_robots)
        ]
    )


def schedule_to_plan(compiled: CompiledInstance, schedule: Schedule) -> RoutePlan | None:
    """Read a plan back from a schedule with at most one charge before each task.

    Returns None when the schedule has another shape (two charges between tasks, an unknown
    robot), so a caller can skip the warm start instead of hinting nonsense.
    """
    robots: list[list[Visit]] = [[] for _ in range(compiled.n_robots)]
    for rs in schedule.robots:
        if not 0 <= rs.robot < compiled.n_robots:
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
    if done != list(range(compiled.n_tasks)):
        return None
    return RoutePlan(robots)


def plan_fits_variant(compiled: CompiledInstance, plan: RoutePlan, variant: Variant) -> bool:
    """Whether ``plan`` lies in the search space of the exact models for ``variant``.

    Checks the sequence rule, that EU plans do not charge, that ``charging=full`` detours end
    at e_max, that the plan's times can be executed (:func:`plan_to_schedule`), and that the
    schedule passes :func:`easdst.verify.verify` (energy, capacity, deadlines): a start plan is
    a proven upper bound, so it must be feasible.
    """
    for seq in plan.robots:
        tasks = [v.task for v in seq]
        if variant.sequence == "fixed" and tasks != sorted(tasks):
            return False
        if not variant.aware and any(v.charger is not None for v in seq):
            return False
    try:
        schedule = plan_to_schedule(compiled, plan)
    except SolverError:
        return False
    if variant.aware and variant.charging == "full":
        for rs in schedule.robots:
            for ev in rs.events:
                if ev.kind == "charge" and ev.energy_after != int(compiled.e_max[rs.robot]):
                    return False
    return verify(schedule, compiled, variant).ok


def initial_plan(
    compiled: CompiledInstance, variant: Variant, warm_start: Result | None
) -> tuple[RoutePlan | None, str]:
    """The plan that sets an exact model's horizon and hints, and where it came from.

    The warm start when its schedule fits ``variant``; else the ``greedy`` heuristic's plan
    (tasks in global order, full charges, so it fits every EA variant; an EU plan fits EU) when
    it is feasible; else None (:func:`frame` then uses the latest deadline).
    """
    if (
        warm_start is not None
        and warm_start.schedule is not None
        and warm_start.variant.aware == variant.aware
    ):
        plan = schedule_to_plan(compiled, warm_start.schedule)
        if plan is not None and plan_fits_variant(compiled, plan, variant):
            return canonical_robot_order(compiled, plan), "warm_start"
    # Greedy dispatch is a decoder rule on the ground floor: no registry round trip.
    assign = greedy_assignment(compiled, energy_aware=variant.aware)
    decoded = decode(compiled, assign, energy_aware=variant.aware)
    if decoded.feasible:
        plan = schedule_to_plan(compiled, decoded.schedule)
        if plan is not None and plan_fits_variant(compiled, plan, variant):
            return canonical_robot_order(compiled, plan), "greedy"
    return None, "horizon"


def identical_robot_classes(compiled: CompiledInstance) -> list[list[int]]:
    """Groups (size >= 2) of interchangeable robots: same start node, e0 and e_max."""
    groups: dict[tuple[int, int, int], list[int]] = {}
    for r in range(compiled.n_robots):
        key = (int(compiled.start_node[r]), int(compiled.e0[r]), int(compiled.e_max[r]))
        groups.setdefault(key, []).append(r)
    return [g for g in groups.values() if len(g) >= 2]


def canonical_robot_order(compiled: CompiledInstance, plan: RoutePlan) -> RoutePlan:
    """Permute identical robots so their first tasks increase (unused robots last).

    The exact models break robot symmetry this way (:func:`identical_robot_classes`); a hint
    must be permuted the same way to stay feasible.
    """
    robots = [list(seq) for seq in plan.robots]
    for group in identical_robot_classes(compiled):
        seqs = [robots[r] for r in group]
        seqs.sort(key=lambda s: min((v.task for v in s), default=compiled.n_tasks))
        for r, s in zip(group, seqs, strict=True):
            robots[r] = s
    return RoutePlan(robots)


def nonempty_orders(compiled: CompiledInstance) -> list[int]:
    """Orders that have at least one task, in index order (Eq 15, Eq 17 apply to these)."""
    return [m for m in range(compiled.n_orders) if len(compiled.tasks_of_order(m))]


@dataclass
class Frame:
    """Horizon, root bound and start plan of an exact model (shared by CP-SAT and the MILP).

    Parameters
    ----------
    plan
        The start plan (:func:`initial_plan`), verified feasible, or None.
    source
        Where it came from: ``warm_start``, ``greedy`` or ``horizon`` (no plan).
    horizon
        Upper bound on every time: the start plan's makespan when there is one, else the
        latest deadline (every task ends by its order's deadline).
    bound
        The root lower bound posted as ``makespan >= bound`` (module docstring, step 1).
    ready_s
        Seconds from the start of ``solve`` until the start plan was known.
    infeasible
        Why the instance has no schedule at all when that is clear before solving (a deadline
        below a task's own time, or the root bound above the latest deadline), else None.
    """

    plan: RoutePlan | None
    source: str
    horizon: int
    bound: int
    ready_s: float = 0.0
    infeasible: str | None = None


#: Share of the remaining time limit each root flow LP may take (the solver needs the rest).
ROOT_LP_SHARE = 0.2


def root_bound(compiled: CompiledInstance, variant: Variant, budget: Budget | None = None) -> int:
    """``lower_bound`` of the variant, and for EA also of its EU relaxation (module docstring).

    With a ``budget``, each flow LP gets at most ``ROOT_LP_SHARE`` of the time left (a time limit
    is wall time of the whole solve: at M = 40, N = 6 with free sequences the two LPs took 1.1 s,
    all of a 1 s limit, measured 2026-12-17).
    """
    from formulation.bounds import lower_bound

    def share() -> float | None:
        return None if budget is None else budget.lp_seconds(ROOT_LP_SHARE)

    bound = lower_bound(compiled, variant, share())
    if variant.aware:
        relaxed = Variant(variant.sequence, variant.charging, "unaware")
        bound = max(bound, lower_bound(compiled, relaxed, share()))
    return bound


def frame(
    compiled: CompiledInstance,
    variant: Variant,
    warm_start: Result | None,
    budget: Budget | None = None,
) -> Frame:
    """The :class:`Frame` of ``compiled`` for ``variant``."""
    plan, source = initial_plan(compiled, variant, warm_start)
    bound = root_bound(compiled, variant, budget)
    ready = budget.elapsed() if budget is not None else 0.0
    if plan is not None:
        horizon = plan.makespan(compiled)
        if bound > horizon:
            raise RuntimeError(
                f"root bound {bound} ds exceeds the makespan {horizon} ds of a verified "
                f"{source} schedule: a bug in formulation.bounds; report it with the instance"
            )
        return Frame(plan, source, horizon, bound, ready)
    horizon = int(compiled.deadline.max(initial=0))
    late = [
        j
        for j in range(compiled.n_tasks)
        if compiled.deadline[compiled.order_of[j]] < compiled.task_time[j]
    ]
    if late:
        why = f"task {late[0]} takes longer than its order's deadline"
        return Frame(None, source, horizon, bound, ready, why)
    if bound > horizon:
        why = f"lower bound {bound} ds exceeds the latest deadline {horizon} ds"
        return Frame(None, source, horizon, bound, ready, why)
    return Frame(None, source, horizon, bound, ready)


class OutOfTime(Exception):
    """The wall-clock budget ran out at ``stage`` (raised by :meth:`Budget.check`)."""

    def __init__(self, stage: str) -> None:
        super().__init__(stage)
        self.stage = stage


class Budget:
    """The stop rule of one exact solve as its model build and solver calls see it.

    A thin view of the solve's :class:`easdst.stop.Clock` (SPEC section 13). With a wall part,
    every step spends the same wall time from the start of ``solve`` (model building, the root
    LPs, the solver call, reading the answer: a limit is a promise). With a work part only, no
    step looks at the clock: the root LPs run to their end, the model is always built whole,
    and the solver gets a deterministic limit, so the result is bit-identical on any machine.

    Parameters
    ----------
    clock
        The solve's clock (``options.clock(default)``).
    """

    def __init__(self, clock: Clock) -> None:
        self.clock = clock

    @classmethod
    def of(cls, options: Any, default_seconds: float) -> Budget:
        """The budget of ``options`` (a :class:`easdst.options.SolveOptions`); without a wall
        or work part, ``default_seconds`` of wall time."""
        return cls(options.clock(Stop(time_limit=default_seconds)))

    @property
    def limit(self) -> float | None:
        """The wall limit (s), or None under a work-only rule."""
        return self.clock.stop.time_limit

    @property
    def work(self) -> float | None:
        """Work units left for the solver, or None without a work part."""
        return None if self.clock.stop.work is None else self.clock.work_left()

    def elapsed(self) -> float:
        return self.clock.elapsed()

    def remaining(self) -> float:
        """Wall seconds left (inf without a wall part)."""
        return self.clock.time_left()

    def lp_seconds(self, share: float) -> float | None:
        """Wall seconds for an LP that may take ``share`` of what is left; None (no wall
        limit: the LP runs to its end, deterministically) without a wall part."""
        return None if self.limit is None else share * self.remaining()

    def for_solver(self) -> float | None:
        """Seconds to give the solver call: what is left, less a reserve for reading its answer
        (None without a wall part).

        The reserve (10 % of the limit, between 0.25 and 2 s) covers reading the plan and
        building the result, and a solver's overshoot of its own limit (HiGHS: about 0.4 s
        on Scenario B at load 6; both solvers about 0.1 s on a 1 s limit at load 7; CP-SAT
        with free sequences at M = 40 ended 0.27-0.28 s past a 1 s limit in a fresh clone
        with a 0.1 s reserve, hence the 0.25 s floor).
        """
        if self.limit is None:
            return None
        return max(0.01, self.remaining() - self.reserve())

    def reserve(self) -> float:
        """Seconds kept back for reading an answer: 10 % of the limit, between 0.25 and 2 s."""
        if self.limit is None:
            return 0.0
        return min(2.0, max(0.25, 0.1 * self.limit))

    def check(self, stage: str) -> None:
        """Raise :class:`OutOfTime` when only the :meth:`reserve` is left at ``stage`` (never
        under a work-only rule).

        Stopping then, not at zero, keeps the limit: unwinding a half-built model frees it
        (CP-SAT, 6 robots and 40 free tasks: 30-45 ms on a quiet machine, 0.3 s in a loaded
        CI run that ended at 1.30 s for a 1 s limit when this checked for zero).
        """
        if self.limit is not None and self.remaining() <= self.reserve():
            raise OutOfTime(stage)


@dataclass
class Outcome:
    """What one exact solver call established, in plain values (no solver objects).

    Parameters
    ----------
    plan
        The best plan the solver returned, or None.
    bound
        The solver's own valid lower bound on the makespan (an integer, rounded up), or None.
    optimal
        The solver proved ``plan`` optimal (its gap closed).
    infeasible
        The solver proved that no schedule exists.
    termination
        The solver's own name for why it stopped (kept in ``stats``).
    stopped_by
        Which part of the stop rule ended the solver without a proof (``time`` or ``work``).
    """

    plan: RoutePlan | None = None
    bound: int | None = None
    optimal: bool = False
    infeasible: bool = False
    termination: str = ""
    stopped_by: StopReason | None = None


def exact_result(
    compiled: CompiledInstance,
    solver: str,
    variant: Variant,
    fr: Frame,
    outcome: Outcome,
    budget: Budget,
    stats: dict[str, Any],
    log: IncumbentLog | None = None,
) -> Result:
    """The SPEC section 6 :class:`Result` of an exact solve (module docstring, step 3).

    ``log`` is the solve's incumbent log (the solver's improving solutions); the start plan
    is its first point when the solver's own plans are worse or absent, so the trace always
    ends at the returned objective.
    """
    stats = {
        **stats,
        "termination": outcome.termination,
        "horizon": fr.horizon,
        "start": fr.source,
        "root_bound": fr.bound,
    }
    reason = outcome.stopped_by or budget.clock.reason() or StopReason.WORK
    if outcome.infeasible:
        if fr.plan is not None:
            raise RuntimeError(
                f"{solver} proves infeasible a model whose start plan ({fr.source}) is "
                "feasible: a model bug; report it with the instance"
            )
        return Result(
            solver,
            variant,
            Status.INFEASIBLE,
            runtime_s=budget.elapsed(),
            stats=stats,
            trace=[],
            stop_reason=StopReason.PROOF,
        )
    bound = max(fr.bound, outcome.bound if outcome.bound is not None else fr.bound)
    best, own = outcome.plan, True
    if fr.plan is not None and (
        best is None or fr.plan.makespan(compiled) < best.makespan(compiled)
    ):
        best, own = fr.plan, False
    if best is None:
        return Result(
            solver,
            variant,
            Status.NO_SOLUTION,
            bound=bound,
            runtime_s=budget.elapsed(),
            stats=stats,
            trace=[],
            stop_reason=reason,
        )
    objective = best.makespan(compiled)
    if outcome.optimal and own:
        bound = max(bound, objective)  # the solver's proof closes the gap
    if bound > objective:
        raise RuntimeError(
            f"{solver}: bound {bound} ds above the makespan {objective} ds of its own schedule"
            ": a bug; report it with the instance"
        )
    trace = _trace_ending_at(log, fr, objective)
    return Result(
        solver,
        variant,
        Status.OPTIMAL if bound == objective else Status.FEASIBLE,
        objective=objective,
        bound=bound,
        runtime_s=budget.elapsed(),
        schedule=plan_to_schedule(compiled, best),
        stats=stats,
        trace=trace,
        stop_reason=StopReason.PROOF if bound == objective else reason,
    )


def _trace_ending_at(
    log: IncumbentLog | None, fr: Frame, objective: int
) -> list[tuple[float, float]]:
    """The incumbent trace: the start plan when it was known (if there is one), then the
    solver's improving plans, ending at ``objective`` (:func:`easdst.result.trace_ending_at`)."""
    merged = IncumbentLog()
    if fr.plan is not None:
        merged.record(fr.horizon, fr.ready_s)  # horizon = its makespan
    for t, v in log.points if log is not None else []:
        merged.record(v, t)
    return merged.trace(objective, default_at=fr.ready_s)
