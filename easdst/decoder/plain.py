"""The plain decoder: a particle to a schedule, in plain Python, as Algorithm 2 reads.

SPEC section 5, Eq 5-13 of the source. A particle gives the robot of each task (Fig 4); with
random keys (``priority``) the tasks are taken by increasing key (``sequence=free``), else in
global order. For task o on robot r, standing at node p with energy e at time t:

1. **Direct** (Eq 5-6): if ``e - net_leg[p, pick] - net_task[o] >= reserve[o] * safety_factor``
   drive to the pick node and execute.
2. **Charge first** (Eq 7-9): otherwise, among the chargers reachable with energy >= 0 after
   which the task is feasible from a full battery, take the one minimising drive-there + wait +
   charge + drive-to-pick (ties: lowest charger index); charge to E_max (``charging=full``),
   taking ``ceil((e_max - e_arrival) / rate)`` ds.
3. **Charger slots** (SPEC section 5): bookings are made in the order the decoder meets them;
   a robot starts charging at the earliest ``s >=`` its arrival at which, at every instant of
   ``[s, s + charge time)``, fewer than ``capacity[c]`` robots are booked on the charger
   (:func:`easdst.decoder.common.earliest_start`). An idle gap before a later booking is used
   when the whole charge fits in it; otherwise the robot waits (a ``wait`` event; sleeping
   robots drain and harvest nothing).

Options beyond the paper's rule (both off by default, i.e. in paper mode):

* ``partial=True`` (``charging=partial``): a charge stops at the least level from which the
  robot can do, directly, every coming task of its sequence that a full battery would have
  covered before its next charge (the lookahead ends at the first task that even a full charge
  from this charger leaves below its reserve); never more than E_max. Without the robot's
  coming tasks (greedy dispatch, which does not know them) the lookahead is the one task being
  placed. Alone, this rule is not always shorter than full charging: arriving at a later charge
  point with less energy can make another charger the reachable or cheapest one, and shorter
  bookings move other robots' slots (measured: 655 of 35,907 full-feasible random particles of
  small synthetic instances came out longer, 40 infeasible). Since a full charge is also a
  partial charge, :func:`decode` with ``partial`` decodes the particle both ways and keeps the
  better (lower penalty; ties: the lookahead), so partial never gives a longer makespan than
  full for the same particle, and brute force under partial is never above full.
* ``wait_repair=True``: when the last task of an order (in decode order) would complete the
  order before the previous order (Eq 17) and every earlier order is fully decoded, the robot
  waits at the pick node so that the order completes exactly when the previous one did,
  instead of the particle being rejected.

The particle is infeasible when no charger is reachable, when the task is infeasible even from
a full battery (decoding stops there), when an order misses its deadline, or when orders
complete out of sequence (Eq 15, 17). :mod:`easdst.decoder.common` gives the graded penalty.

The energy-unaware decoder (``energy_aware=False``) never charges and ignores energy for
feasibility; its events still carry the (possibly negative) battery bookkeeping.

:class:`Decoder` exposes the step (:meth:`Decoder.plan`, :meth:`Decoder.commit`) so that greedy
dispatch can try a task on every robot; :func:`decode` is the whole particle.
:mod:`easdst.decoder.batch` is the same algorithm compiled with Numba for whole populations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder import common
from easdst.result import Event, RobotSchedule, Schedule


@dataclass
class Decoded:
    """A decoded particle.

    Parameters
    ----------
    feasible
        True when every task was placed and every deadline and the order sequence hold.
    makespan
        Latest task end in ds (Eq 14) of the (possibly partial) schedule.
    penalty
        ``makespan`` when feasible, otherwise the graded penalty of :mod:`.common`.
    reason
        Why the particle is infeasible (None when feasible).
    schedule
        The events of every robot (partial when decoding stopped).
    lateness
        Total time by which orders miss their deadlines (ds, Eq 15).
    undecoded
        Tasks not placed because decoding stopped at an energy failure.
    """

    feasible: bool
    makespan: int
    penalty: float
    reason: str | None
    schedule: Schedule
    lateness: int = 0
    undecoded: int = 0


@dataclass
class RobotState:
    """Where a robot stands, when, with how much energy, and what it did so far."""

    node: int
    time: int
    energy: int
    events: list[Event] = field(default_factory=list)


@dataclass
class Plan:
    """The events that would place one task on one robot, and the charger booking they need."""

    events: list[Event]
    booking: tuple[int, int, int] | None = None  # (charger, start, end)

    @property
    def end(self) -> int:
        return self.events[-1].end

    @property
    def energy(self) -> int:
        return self.events[-1].energy_after

    @property
    def node(self) -> int:
        return int(self.events[-1].to_node)  # type: ignore[arg-type]


class Decoder:
    """Step-wise decoder state: robots, charger bookings, order completions (SPEC section 5).

    Parameters
    ----------
    compiled
        The instance.
    energy_aware
        False: the EU decoder (never charges).
    safety_factor
        Multiplies ``reserve[o]`` in the direct-execution test (the source's code uses 1.15).
    wait_repair
        Delay an order's last task so that the order does not complete before the previous one.
    partial
        Charge only what the coming tasks need (module docstring) instead of to E_max.
    future
        For each robot, its tasks in decode order (the partial-charging lookahead); None: each
        lookahead is the task being placed.
    """

    def __init__(
        self,
        compiled: CompiledInstance,
        energy_aware: bool = True,
        safety_factor: float = 1.0,
        *,
        wait_repair: bool = False,
        partial: bool = False,
        future: list[list[int]] | None = None,
    ) -> None:
        self.compiled = compiled
        self.energy_aware = energy_aware
        self.safety_factor = float(safety_factor)
        self.wait_repair = wait_repair and compiled.ordered_orders
        self.partial = partial
        self.future = future
        self.robots = [
            RobotState(int(compiled.start_node[r]), 0, int(compiled.e0[r]))
            for r in range(compiled.n_robots)
        ]
        self.bookings: list[list[tuple[int, int]]] = [[] for _ in range(compiled.n_chargers)]
        self.net_leg = compiled.leg_net()
        self.net_task = compiled.task_net()
        self.remaining = np.bincount(compiled.order_of, minlength=compiled.n_orders).tolist()
        self.completion = [-1] * compiled.n_orders  # -1: no task of the order placed yet
        self.previous = common.previous_order_with_tasks(compiled.order_of, compiled.n_orders)

    # ------------------------------------------------------------------ rules
    def _need(self, o: int) -> float:
        return common.reserve_need(int(self.compiled.reserve[o]), self.safety_factor)

    def _covers_reserve(self, energy_after_task: int, o: int) -> bool:
        """Eq 6 / Eq 16: the battery after task o covers its (scaled) reserve."""
        return float(energy_after_task) >= self._need(o)

    def _energy_after(self, energy: int, node: int, o: int) -> int:
        pick = int(self.compiled.pick_node[o])
        return energy - int(self.net_leg[node, pick]) - int(self.net_task[o])

    def plan(self, r: int, o: int) -> Plan | str:
        """The events that place task o on robot r now, or the reason it cannot be placed."""
        state = self.robots[r]
        if not self.energy_aware or self._covers_reserve(
            self._energy_after(state.energy, state.node, o), o
        ):
            return Plan(self._drive_and_execute(state.node, state.time, state.energy, o))
        return self._plan_with_charge(state, r, o)

    def _charge_target(self, r: int, o: int, at: int, e_arrive: int) -> int:
        """Level to charge to at charger node ``at`` before task o: E_max, or under ``partial``
        the least level that covers the coming tasks a full charge would cover."""
        e_max = int(self.compiled.e_max[r])
        if not self.partial:
            return e_max
        coming = [o]
        if self.future is not None:
            seq = self.future[r]
            coming = seq[seq.index(o) :]
        compiled = self.compiled
        level, used, node = 0, 0, at
        for j in coming:
            used += int(self.net_leg[node, int(compiled.pick_node[j])]) + int(self.net_task[j])
            if float(e_max - used) < self._need(j):
                break
            level = max(level, used + common.least_energy_covering(self._need(j)))
            node = int(compiled.drop_node[j])
        return max(level, e_arrive)

    def _plan_with_charge(self, state: RobotState, r: int, o: int) -> Plan | str:
        """Eq 7: the charger minimising drive-there + wait + charge + drive-to-pick."""
        compiled = self.compiled
        e_max = int(compiled.e_max[r])
        pick = int(compiled.pick_node[o])
        best: tuple[int, int, int, int, int] | None = None  # cost, c, begin, e_arrive, target
        reachable = False
        for c in range(compiled.n_chargers):
            at = int(compiled.charger_node[c])
            e_arrive = state.energy - int(self.net_leg[state.node, at])
            if e_arrive < 0:
                continue
            reachable = True
            if not self._covers_reserve(self._energy_after(e_max, at, o), o):
                continue
            target = self._charge_target(r, o, at, e_arrive)
            duration = compiled.charge_time(c, target - e_arrive)
            arrive = state.time + int(compiled.leg_time[state.node, at])
            begin = common.earliest_start(
                self.bookings[c], int(compiled.capacity[c]), arrive, duration
            )
            cost = begin + duration + int(compiled.leg_time[at, pick]) - state.time
            if best is None or cost < best[0]:
                best = (cost, c, begin, e_arrive, target)
        if best is None:
            return common.REASONS[common.FULL_NOT_ENOUGH if reachable else common.NO_CHARGER]  # type: ignore[return-value]
        _, c, begin, e_arrive, target = best
        events = self._charge_detour(state, c, begin, e_arrive, target)
        last = events[-1]
        events += self._drive_and_execute(int(last.to_node), last.end, target, o)  # type: ignore[arg-type]
        return Plan(events, booking=(c, last.start, last.end))

    def _charge_detour(
        self, state: RobotState, c: int, begin: int, e_arrive: int, target: int
    ) -> list[Event]:
        """Drive to charger c, wait for the slot, charge to ``target`` (Eq 8-9)."""
        at = int(self.compiled.charger_node[c])
        events = self._drive(state.node, at, state.time, state.energy)
        arrive = events[-1].end if events else state.time
        if begin > arrive:
            events.append(Event("wait", arrive, begin, e_arrive, e_arrive, at, at, None, c))
        end = begin + self.compiled.charge_time(c, target - e_arrive)
        events.append(Event("charge", begin, end, e_arrive, target, at, at, None, c))
        return events

    def _drive(self, a: int, b: int, time: int, energy: int) -> list[Event]:
        """One travel event a -> b (none when already there)."""
        compiled = self.compiled
        if (
            a == b
            and compiled.leg_time[a, b] == 0
            and compiled.leg_energy[a, b] == compiled.leg_harvest[a, b]
        ):
            return []
        after = energy - int(compiled.leg_energy[a, b]) + int(compiled.leg_harvest[a, b])
        return [Event("travel", time, time + int(compiled.leg_time[a, b]), energy, after, a, b)]

    def _drive_and_execute(self, node: int, time: int, energy: int, o: int) -> list[Event]:
        """Drive to task o's pick node, wait if the repair asks, execute it (Eq 10-13)."""
        compiled = self.compiled
        pick, drop = int(compiled.pick_node[o]), int(compiled.drop_node[o])
        events = self._drive(node, pick, time, energy)
        if events:
            time, energy = events[-1].end, events[-1].energy_after
        delay = self._sequence_delay(o, time + int(compiled.task_time[o]))
        if delay > 0:
            events.append(Event("wait", time, time + delay, energy, energy, pick, pick))
            time += delay
        after = energy - int(compiled.task_energy[o]) + int(compiled.task_harvest[o])
        events.append(
            Event("task", time, time + int(compiled.task_time[o]), energy, after, pick, drop, o)
        )
        return events

    def _sequence_delay(self, o: int, end: int) -> int:
        """Wait repair (Eq 17): how long the last task of o's order must wait, else 0."""
        if not self.wait_repair:
            return 0
        m = int(self.compiled.order_of[o])
        prev = int(self.previous[m])
        if self.remaining[m] != 1 or prev < 0 or any(self.remaining[:m]):
            return 0
        floor = self.completion[prev]
        return 0 if max(self.completion[m], end) >= floor else floor - end

    def commit(self, r: int, plan: Plan) -> None:
        """Apply a plan: the robot moves on, the charger is booked, the order progresses."""
        state = self.robots[r]
        if plan.booking is not None:
            c, start, end = plan.booking
            self.bookings[c].append((start, end))
        task = plan.events[-1]
        m = int(self.compiled.order_of[task.task])  # type: ignore[index]
        self.remaining[m] -= 1
        self.completion[m] = max(self.completion[m], task.end)
        state.events.extend(plan.events)
        state.node, state.time, state.energy = plan.node, plan.end, plan.energy

    def schedule(self) -> Schedule:
        return Schedule([RobotSchedule(r, list(s.events)) for r, s in enumerate(self.robots)])


def decode(
    compiled: CompiledInstance,
    assign: object,
    priority: object | None = None,
    energy_aware: bool = True,
    safety_factor: float = 1.0,
    *,
    wait_repair: bool = False,
    partial: bool = False,
) -> Decoded:
    """Decode one particle into a schedule (SPEC section 5).

    Parameters
    ----------
    compiled
        The instance.
    assign
        int[M]: the robot of each task.
    priority
        float[M] random keys; tasks are taken by increasing key (None: global order).
    energy_aware
        False: the EU decoder (no charging; energy ignored for feasibility).
    safety_factor
        Multiplies the reserve in the direct-execution test (Eq 6).
    wait_repair
        Delay an order's last task instead of rejecting an out-of-sequence completion.
    partial
        Partial charging (``charging=partial``): charge what the coming tasks need.
    """
    assign = common.check_particle(compiled, assign)
    order = common.task_order(compiled.n_tasks, priority)
    full = _decode_in_order(compiled, assign, order, energy_aware, safety_factor, wait_repair)
    if not (partial and energy_aware):
        return full
    lookahead = _decode_in_order(
        compiled, assign, order, energy_aware, safety_factor, wait_repair, partial=True
    )
    return lookahead if lookahead.penalty <= full.penalty else full


def _decode_in_order(
    compiled: CompiledInstance,
    assign: np.ndarray,
    order: np.ndarray,
    energy_aware: bool,
    safety_factor: float,
    wait_repair: bool,
    partial: bool = False,
) -> Decoded:
    """Decode ``assign`` taking the tasks in ``order`` with one charging rule."""
    future: list[list[int]] = [[] for _ in range(compiled.n_robots)]
    for o in order:
        future[int(assign[o])].append(int(o))
    decoder = Decoder(
        compiled,
        energy_aware,
        safety_factor,
        wait_repair=wait_repair,
        partial=partial,
        future=future,
    )
    reason: str | None = None
    placed = 0
    for o in order:
        r = int(assign[o])
        plan = decoder.plan(r, int(o))
        if isinstance(plan, str):
            reason = f"{plan} (task {int(o)}, robot {r})"
            break
        decoder.commit(r, plan)
        placed += 1
    return _finish(compiled, decoder.schedule(), reason, compiled.n_tasks - placed)


def _finish(
    compiled: CompiledInstance, schedule: Schedule, reason: str | None, undecoded: int
) -> Decoded:
    """Deadlines, order sequence and the graded penalty of a decoded schedule."""
    completion = np.zeros(compiled.n_orders, dtype=np.int64)
    has_task = np.zeros(compiled.n_orders, dtype=bool)
    for rs in schedule.robots:
        for ev in rs.events:
            if ev.kind == "task":
                m = int(compiled.order_of[ev.task])
                completion[m] = max(int(completion[m]), ev.end)
                has_task[m] = True
    lateness, out_of_sequence = common.order_violations(
        completion, has_task, compiled.deadline, compiled.ordered_orders
    )
    if reason is None and lateness > 0:
        reason = common.REASONS[common.DEADLINE]
    if reason is None and out_of_sequence > 0:
        reason = common.REASONS[common.SEQUENCE]
    makespan = schedule.makespan()
    if reason is None:
        penalty = float(makespan)
    else:
        base = common.penalty_base(compiled)
        penalty = base * (1 + undecoded) + float(lateness) + float(out_of_sequence)
    return Decoded(reason is None, makespan, penalty, reason, schedule, lateness, undecoded)
