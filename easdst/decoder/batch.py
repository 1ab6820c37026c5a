"""The batch decoder: a whole population's makespan, feasibility and penalty in one call.

The algorithm of :mod:`easdst.decoder.plain` (SPEC section 5, Algorithm 2, Eq 5-13, the
charger-slot rule, and the ``wait_repair`` and ``partial`` options), compiled with Numba
(``@njit``, serial: heuristics parallelise over runs, not inside a call). It builds no events; a
property test checks that it agrees exactly with the plain decoder on makespan, feasibility and
penalty, EA and EU, fixed order and random keys, with and without each option. Keep the two in
step: any rule changed in one must change in the other.

:func:`decode_one` is the kernel for one particle. Besides the makespan it writes, per decode
position, the record that lets a search re-decode from a later position (:class:`Records`): the
task's end time and end energy, and the charger booking made before it. Iterated greedy
(:mod:`heuristics.ig`) resumes from the first position a move changes.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance
from easdst.decoder import common


@dataclass
class BatchEval:
    """Fitness of a population.

    Parameters
    ----------
    makespan
        int64[S]: latest task end in ds (the objective; meaningful when feasible).
    feasible
        bool[S].
    penalty
        float64[S]: the makespan when feasible, otherwise above every feasible makespan and
        graded by the violation (:mod:`easdst.decoder.common`).
    reason
        int8[S]: a key of :data:`easdst.decoder.common.REASONS` (0 when feasible).
    """

    makespan: np.ndarray
    feasible: np.ndarray
    penalty: np.ndarray
    reason: np.ndarray


def evaluate(
    compiled: CompiledInstance,
    assign: np.ndarray,
    priority: np.ndarray | None = None,
    energy_aware: bool = True,
    safety_factor: float = 1.0,
    *,
    wait_repair: bool = False,
    partial: bool = False,
) -> BatchEval:
    """Decode every particle of a population (SPEC section 5).

    Parameters
    ----------
    compiled
        The instance.
    assign
        int64[S, M]: the robot of each task, one row per particle.
    priority
        float64[S, M] random keys (tasks by increasing key), or None for global order.
    energy_aware
        False: the EU decoder (no charging; energy ignored).
    safety_factor
        Multiplies the reserve in the direct-execution test (Eq 6).
    wait_repair
        Delay an order's last task instead of rejecting an out-of-sequence completion.
    partial
        Partial charging: charge what the coming tasks need (plain decoder docstring).
    """
    pop = common.check_population(compiled, assign)
    n_particles, n_tasks = pop.shape
    if priority is None:
        order = np.broadcast_to(np.arange(n_tasks, dtype=np.int64), pop.shape)
    else:
        keys = np.asarray(priority, dtype=np.float64)
        if keys.shape != pop.shape:
            raise ValueError(f"priority must have the shape of assign {pop.shape}")
        order = np.argsort(keys, axis=1, kind="stable")
    order = np.ascontiguousarray(order, dtype=np.int64)
    makespan = np.zeros(n_particles, dtype=np.int64)
    penalty = np.zeros(n_particles, dtype=np.float64)
    reason = np.zeros(n_particles, dtype=np.int8)
    inst = instance_arrays(compiled)
    work = Workspace(compiled)
    flags = Flags(energy_aware, safety_factor, wait_repair, partial)
    _evaluate(pop, order, inst, flags.pack(), *work.arrays(), makespan, penalty, reason)  # type: ignore[call-arg]
    return BatchEval(makespan, reason == 0, penalty, reason)


@dataclass(frozen=True)
class Flags:
    """The decoder's rule switches, packed for the kernel."""

    energy_aware: bool = True
    safety_factor: float = 1.0
    wait_repair: bool = False
    partial: bool = False

    def pack(self) -> tuple[bool, float, bool, bool]:
        return (
            bool(self.energy_aware),
            float(self.safety_factor),
            bool(self.wait_repair),
            bool(self.partial),
        )


class Workspace:
    """Scratch arrays of the kernel for one instance (robot states, bookings, orders).

    ``rec_end``, ``rec_energy`` (the task's end time and end energy), ``rec_charger``,
    ``rec_begin``, ``rec_leave`` (the charge before it: charger or -1, start, end) are the
    per-position records, written for every decoded position.
    """

    def __init__(self, compiled: CompiledInstance) -> None:
        n, m = compiled.n_robots, compiled.n_tasks
        c, k = max(compiled.n_chargers, 1), max(compiled.n_orders, 1)
        self.node = np.zeros(n, dtype=np.int64)
        self.time = np.zeros(n, dtype=np.int64)
        self.energy = np.zeros(n, dtype=np.int64)
        self.book_start = np.zeros((c, max(m, 1)), dtype=np.int64)
        self.book_end = np.zeros((c, max(m, 1)), dtype=np.int64)
        self.n_book = np.zeros(c, dtype=np.int64)
        self.completion = np.zeros(k, dtype=np.int64)
        self.has_task = np.zeros(k, dtype=np.bool_)
        self.remaining = np.zeros(k, dtype=np.int64)
        self.next_pos = np.zeros(max(m, 1), dtype=np.int64)
        self.rec_end = np.zeros(max(m, 1), dtype=np.int64)
        self.rec_energy = np.zeros(max(m, 1), dtype=np.int64)
        self.rec_charger = np.zeros(max(m, 1), dtype=np.int64)
        self.rec_begin = np.zeros(max(m, 1), dtype=np.int64)
        self.rec_leave = np.zeros(max(m, 1), dtype=np.int64)

    def arrays(self) -> tuple[np.ndarray, ...]:
        return (
            self.node,
            self.time,
            self.energy,
            self.book_start,
            self.book_end,
            self.n_book,
            self.completion,
            self.has_task,
            self.remaining,
            self.next_pos,
            self.rec_end,
            self.rec_energy,
            self.rec_charger,
            self.rec_begin,
            self.rec_leave,
        )


_ARRAYS: weakref.WeakKeyDictionary[CompiledInstance, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def instance_arrays(compiled: CompiledInstance) -> tuple[Any, ...]:
    """The instance's arrays as one tuple the kernel takes (cached per instance)."""
    cached = _ARRAYS.get(compiled)
    if cached is None:
        cached = (
            compiled.start_node,
            compiled.pick_node,
            compiled.drop_node,
            compiled.charger_node,
            compiled.leg_time,
            np.ascontiguousarray(compiled.leg_net()),
            compiled.task_time,
            np.ascontiguousarray(compiled.task_net()),
            compiled.reserve,
            compiled.charge_rate,
            compiled.capacity,
            compiled.e_max,
            compiled.e0,
            compiled.order_of,
            compiled.deadline,
            bool(compiled.ordered_orders),
            common.penalty_base(compiled),
            common.previous_order_with_tasks(compiled.order_of, compiled.n_orders),
            np.bincount(compiled.order_of, minlength=max(compiled.n_orders, 1)).astype(np.int64),
        )
        _ARRAYS[compiled] = cached
    return cached


@njit(cache=True)
def _ceil_div(a: int, b: int) -> int:
    if a <= 0:
        return 0
    return -(-a // b)


@njit(cache=True)
def _fits(book_start, book_end, nb, capacity, s, e):  # pragma: no cover - compiled
    # the overlap count on [s, e) is largest at s or at a booking start inside (s, e)
    for p in range(-1, nb):
        t = s
        if p >= 0:
            t = book_start[p]
            if not (s < t < e):
                continue
        count = 0
        for i in range(nb):
            if book_start[i] <= t < book_end[i]:
                count += 1
        if count >= capacity:
            return False
    return True


@njit(cache=True)
def earliest_start(book_start, book_end, nb, capacity, arrive, duration):  # pragma: no cover
    """SPEC section 5 (see :func:`easdst.decoder.common.earliest_start`)."""
    if duration <= 0:
        return arrive
    s = arrive
    while not _fits(book_start, book_end, nb, capacity, s, s + duration):
        nxt = -1
        for i in range(nb):
            if book_end[i] > s and (nxt < 0 or book_end[i] < nxt):
                nxt = book_end[i]
        s = nxt
    return s


@njit(cache=True)
def _charge_target(
    inst, need_scale, r, k, at, e_arrive, order, next_pos, partial
):  # pragma: no cover - compiled
    """E_max, or under ``partial`` the least level covering the coming tasks (lookahead)."""
    pick_node, drop_node = inst[1], inst[2]
    net_leg, net_task, reserve, e_max = inst[5], inst[7], inst[8], inst[11]
    if not partial:
        return e_max[r]
    level = 0
    used = 0
    node = at
    j = k
    while j >= 0:
        oj = order[j]
        used += net_leg[node, pick_node[oj]] + net_task[oj]
        need = reserve[oj] * need_scale
        if float(e_max[r] - used) < need:
            break
        cover = used + int(math.ceil(need))
        if cover > level:
            level = cover
        node = drop_node[oj]
        j = next_pos[j]
    return max(level, e_arrive)


@njit(cache=True)
def decode_one(
    assign,
    order,
    k0,
    inst,
    flags,
    node,
    time,
    energy,
    book_start,
    book_end,
    n_book,
    completion,
    has_task,
    remaining,
    next_pos,
    rec_end,
    rec_energy,
    rec_charger,
    rec_begin,
    rec_leave,
):  # pragma: no cover - compiled
    """Decode one particle from position ``k0`` on; returns (makespan, penalty, reason, placed).

    Positions before ``k0`` are rebuilt from the records (which must be those of a particle
    that agrees with this one on them); ``k0 = 0`` decodes from scratch. A task whose robot is
    -1 is left out (a search's partial solution: it is neither placed nor counted as undecoded,
    and its order is complete without it); ``placed`` counts positions decoded or left out
    before decoding stopped (``len(order)`` when it did not stop).
    """
    (
        start_node,
        pick_node,
        drop_node,
        charger_node,
        leg_time,
        net_leg,
        task_time,
        net_task,
        reserve,
        charge_rate,
        capacity,
        e_max,
        e0,
        order_of,
        deadline,
        ordered,
        base,
        previous,
        order_size,
    ) = inst
    energy_aware, safety_factor, wait_repair, partial = flags
    n_tasks = order.shape[0]
    n_robots = start_node.shape[0]
    n_chargers = charger_node.shape[0]
    n_orders = deadline.shape[0]
    repair = wait_repair and ordered
    # ---- state before position k0
    for r in range(n_robots):
        node[r] = start_node[r]
        time[r] = 0
        energy[r] = e0[r]
    n_book[:] = 0
    for m in range(n_orders):
        completion[m] = 0
        has_task[m] = False
        remaining[m] = order_size[m]
    for k in range(n_tasks):
        if assign[order[k]] < 0:
            remaining[order_of[order[k]]] -= 1
    makespan = 0
    for k in range(k0):
        o = order[k]
        r = assign[o]
        if r < 0:
            continue
        node[r] = drop_node[o]
        time[r] = rec_end[k]
        energy[r] = rec_energy[k]
        c = rec_charger[k]
        if c >= 0:
            book_start[c, n_book[c]] = rec_begin[k]
            book_end[c, n_book[c]] = rec_leave[k]
            n_book[c] += 1
        m = order_of[o]
        if rec_end[k] > completion[m]:
            completion[m] = rec_end[k]
        has_task[m] = True
        remaining[m] -= 1
        if rec_end[k] > makespan:
            makespan = rec_end[k]
    if partial and energy_aware:
        last = np.full(n_robots, -1, dtype=np.int64)
        for k in range(n_tasks - 1, -1, -1):
            r = assign[order[k]]
            if r >= 0:
                next_pos[k] = last[r]
                last[r] = k
    # ---- decode positions k0 ..
    reason = 0
    placed = k0
    for k in range(k0, n_tasks):
        o = order[k]
        r = assign[o]
        if r < 0:
            placed += 1
            continue
        pick = pick_node[o]
        p = node[r]
        t = time[r]
        e = energy[r]
        need = reserve[o] * safety_factor
        rec_charger[k] = -1
        if energy_aware and float(e - net_leg[p, pick] - net_task[o]) < need:
            # Eq 7: cheapest reachable charger after which the task is feasible
            best_cost = -1
            best_c = -1
            best_begin = 0
            best_arrive = 0
            best_target = 0
            reachable = False
            for c in range(n_chargers):
                at = charger_node[c]
                e_arrive = e - net_leg[p, at]
                if e_arrive < 0:
                    continue
                reachable = True
                if float(e_max[r] - net_leg[at, pick] - net_task[o]) < need:
                    continue
                target = _charge_target(
                    inst, safety_factor, r, k, at, e_arrive, order, next_pos, partial
                )
                duration = _ceil_div(target - e_arrive, charge_rate[c])
                begin = earliest_start(
                    book_start[c],
                    book_end[c],
                    n_book[c],
                    capacity[c],
                    t + leg_time[p, at],
                    duration,
                )
                cost = begin + duration + leg_time[at, pick] - t
                if best_c < 0 or cost < best_cost:
                    best_cost = cost
                    best_c = c
                    best_begin = begin
                    best_arrive = e_arrive
                    best_target = target
            if best_c < 0:
                reason = 2 if reachable else 1
                break
            leave = best_begin + _ceil_div(best_target - best_arrive, charge_rate[best_c])
            book_start[best_c, n_book[best_c]] = best_begin
            book_end[best_c, n_book[best_c]] = leave
            n_book[best_c] += 1
            rec_charger[k] = best_c
            rec_begin[k] = best_begin
            rec_leave[k] = leave
            p = charger_node[best_c]
            t = leave
            e = best_target
        t = t + leg_time[p, pick] + task_time[o]
        m = order_of[o]
        if repair and remaining[m] == 1 and previous[m] >= 0:
            # wait repair (Eq 17): the order's last task ends no earlier than the previous order
            done = True
            for q in range(m):
                if remaining[q] != 0:
                    done = False
                    break
            if done:
                floor = completion[previous[m]]
                if has_task[m] and completion[m] >= floor:
                    floor = 0
                if floor > t:
                    t = floor
        e = e - net_leg[p, pick] - net_task[o]
        node[r] = drop_node[o]
        time[r] = t
        energy[r] = e
        rec_end[k] = t
        rec_energy[k] = e
        if t > completion[m]:
            completion[m] = t
        has_task[m] = True
        remaining[m] -= 1
        if t > makespan:
            makespan = t
        placed += 1
    lateness = 0
    out_of_sequence = 0
    prev = -1
    for m in range(n_orders):
        if not has_task[m]:
            continue
        lateness += max(0, completion[m] - deadline[m])
        if ordered and prev >= 0:
            out_of_sequence += max(0, completion[prev] - completion[m])
        prev = m
    if reason == 0 and lateness > 0:
        reason = 3
    if reason == 0 and out_of_sequence > 0:
        reason = 4
    if reason == 0:
        penalty = float(makespan)
    else:
        penalty = base * (1 + n_tasks - placed) + float(lateness) + float(out_of_sequence)
    return makespan, penalty, reason, placed


@njit(cache=True)
def _evaluate(
    pop,
    order,
    inst,
    flags,
    node,
    time,
    energy,
    book_start,
    book_end,
    n_book,
    completion,
    has_task,
    remaining,
    next_pos,
    rec_end,
    rec_energy,
    rec_charger,
    rec_begin,
    rec_leave,
    out_makespan,
    out_penalty,
    out_reason,
):  # pragma: no cover - compiled
    energy_aware, safety_factor, wait_repair, partial = flags
    full = (energy_aware, safety_factor, wait_repair, False)
    for s in range(pop.shape[0]):
        makespan, penalty, reason, _ = decode_one(
            pop[s],
            order[s],
            0,
            inst,
            full,
            node,
            time,
            energy,
            book_start,
            book_end,
            n_book,
            completion,
            has_task,
            remaining,
            next_pos,
            rec_end,
            rec_energy,
            rec_charger,
            rec_begin,
            rec_leave,
        )
        if partial and energy_aware:
            # partial charging keeps the better of the lookahead rule and full charges
            # (plain decoder docstring: the lookahead alone is sometimes longer)
            m2, p2, r2, _ = decode_one(
                pop[s],
                order[s],
                0,
                inst,
                flags,
                node,
                time,
                energy,
                book_start,
                book_end,
                n_book,
                completion,
                has_task,
                remaining,
                next_pos,
                rec_end,
                rec_energy,
                rec_charger,
                rec_begin,
                rec_leave,
            )
            if p2 <= penalty:
                makespan, penalty, reason = m2, p2, r2
        out_makespan[s] = makespan
        out_penalty[s] = penalty
        out_reason[s] = reason
