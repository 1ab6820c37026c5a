"""The batch decoder: a whole population's makespan, feasibility and penalty in one call.

The algorithm of :mod:`easdst.decoder.reference` (SPEC section 5, Algorithm 2, Eq 5-13),
compiled with Numba (``@njit``, serial: heuristics parallelise over runs, not inside a call).
It builds no events; a property test checks that it agrees exactly with the reference on
makespan, feasibility and penalty, EA and EU, fixed order and random keys. Keep the two in step:
any rule changed in one must change in the other.
"""

from __future__ import annotations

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
    _evaluate(  # type: ignore[call-arg]
        pop,
        order,
        *_instance_arrays(compiled),
        bool(energy_aware),
        float(safety_factor),
        makespan,
        penalty,
        reason,
    )
    return BatchEval(makespan, reason == 0, penalty, reason)


_ARRAYS: weakref.WeakKeyDictionary[CompiledInstance, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def _instance_arrays(ci: CompiledInstance) -> tuple[Any, ...]:
    """The instance's arrays in the order :func:`_evaluate` takes them (cached per instance)."""
    cached = _ARRAYS.get(ci)
    if cached is None:
        cached = (
            ci.start_node,
            ci.pick_node,
            ci.drop_node,
            ci.charger_node,
            ci.leg_time,
            np.ascontiguousarray(ci.leg_net()),
            ci.task_time,
            np.ascontiguousarray(ci.task_net()),
            ci.reserve,
            ci.charge_rate,
            ci.capacity,
            ci.e_max,
            ci.e0,
            ci.order_of,
            ci.deadline,
            bool(ci.ordered_orders),
            common.penalty_base(ci),
        )
        _ARRAYS[ci] = cached
    return cached


@njit(cache=True)
def _ceil_div(a: int, b: int) -> int:
    if a <= 0:
        return 0
    return -(-a // b)


@njit(cache=True)
def _evaluate(
    pop,
    order,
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
    energy_aware,
    safety_factor,
    out_makespan,
    out_penalty,
    out_reason,
):  # pragma: no cover - compiled
    n_particles, n_tasks = pop.shape
    n_robots = start_node.shape[0]
    n_chargers = charger_node.shape[0]
    n_orders = deadline.shape[0]
    max_cap = 1
    for c in range(n_chargers):
        max_cap = max(max_cap, capacity[c])
    free_at = np.zeros((max(n_chargers, 1), max_cap), dtype=np.int64)
    node = np.zeros(n_robots, dtype=np.int64)
    time = np.zeros(n_robots, dtype=np.int64)
    energy = np.zeros(n_robots, dtype=np.int64)
    completion = np.zeros(max(n_orders, 1), dtype=np.int64)
    has_task = np.zeros(max(n_orders, 1), dtype=np.bool_)
    for s in range(n_particles):
        for r in range(n_robots):
            node[r] = start_node[r]
            time[r] = 0
            energy[r] = e0[r]
        free_at[:, :] = 0
        completion[:] = 0
        has_task[:] = False
        reason = 0
        placed = 0
        makespan = 0
        for k in range(n_tasks):
            o = order[s, k]
            r = pop[s, o]
            pick = pick_node[o]
            p = node[r]
            t = time[r]
            e = energy[r]
            need = reserve[o] * safety_factor
            if energy_aware and float(e - net_leg[p, pick] - net_task[o]) < need:
                # Eq 7: cheapest reachable charger after which the task is feasible
                best_cost = -1
                best_c = -1
                best_slot = -1
                best_begin = 0
                best_arrive = 0
                reachable = False
                for c in range(n_chargers):
                    at = charger_node[c]
                    e_arrive = e - net_leg[p, at]
                    if e_arrive < 0:
                        continue
                    reachable = True
                    if float(e_max[r] - net_leg[at, pick] - net_task[o]) < need:
                        continue
                    slot = 0
                    for j in range(1, capacity[c]):
                        if free_at[c, j] < free_at[c, slot]:
                            slot = j
                    begin = max(t + leg_time[p, at], free_at[c, slot])
                    leave = begin + _ceil_div(e_max[r] - e_arrive, charge_rate[c])
                    cost = leave + leg_time[at, pick] - t
                    if best_c < 0 or cost < best_cost:
                        best_cost = cost
                        best_c = c
                        best_slot = slot
                        best_begin = begin
                        best_arrive = e_arrive
                if best_c < 0:
                    reason = 2 if reachable else 1
                    break
                leave = best_begin + _ceil_div(e_max[r] - best_arrive, charge_rate[best_c])
                free_at[best_c, best_slot] = leave
                p = charger_node[best_c]
                t = leave
                e = e_max[r]
            t = t + leg_time[p, pick] + task_time[o]
            e = e - net_leg[p, pick] - net_task[o]
            node[r] = drop_node[o]
            time[r] = t
            energy[r] = e
            m = order_of[o]
            if t > completion[m]:
                completion[m] = t
            has_task[m] = True
            if t > makespan:
                makespan = t
            placed += 1
        lateness = 0
        out_of_sequence = 0
        previous = -1
        for m in range(n_orders):
            if not has_task[m]:
                continue
            lateness += max(0, completion[m] - deadline[m])
            if ordered and previous >= 0:
                out_of_sequence += max(0, completion[previous] - completion[m])
            previous = m
        if reason == 0 and lateness > 0:
            reason = 3
        if reason == 0 and out_of_sequence > 0:
            reason = 4
        out_makespan[s] = makespan
        out_reason[s] = reason
        if reason == 0:
            out_penalty[s] = float(makespan)
        else:
            undecoded = n_tasks - placed
            out_penalty[s] = base * (1 + undecoded) + float(lateness) + float(out_of_sequence)
