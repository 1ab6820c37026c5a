"""Greedy dispatch: each task, in global order, to the robot that finishes it earliest.

A decoder rule, not a search (so it lives with the decoder, on the ground floor): the decoder of
SPEC section 5 is stepped task by task (:class:`easdst.decoder.plain.Decoder`); for each task
in global order every robot is tried (including any charging detour the decoder would insert)
and the task goes to the robot whose plan ends earliest (ties: the lowest robot index). Robots
for which the task is infeasible (no reachable charger, infeasible from a full battery) are
skipped. One exception keeps the order sequence (Eq 17): for the last task of an order that
would otherwise complete before the previous order, the earliest-finishing robot among those
that finish it no earlier than the previous order's completion is taken, when there is one.
The assignment found is the particle that the decoder turns into exactly the same schedule.

It is the registry's ``greedy`` solver (:mod:`heuristics.greedy`), the default warm start of the
heuristics and the start plan of the exact models (:func:`formulation.common.initial_plan`).
"""

from __future__ import annotations

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder.plain import Decoder, Plan


def greedy_assignment(
    compiled: CompiledInstance,
    energy_aware: bool = True,
    safety_factor: float = 1.0,
    *,
    wait_repair: bool = False,
) -> np.ndarray:
    """The greedy particle: int64[M], the robot of each task.

    A task that no robot can place gets robot 0 (the decoder then reports why). With
    ``wait_repair`` the plans tried are those of the decoder with the wait repair (decode the
    particle with the same option to get the same schedule).
    """
    decoder = Decoder(compiled, energy_aware, safety_factor, wait_repair=wait_repair)
    assign = np.zeros(compiled.n_tasks, dtype=np.int64)
    completion = [-1] * compiled.n_orders  # -1: no task of the order placed yet
    for o in range(compiled.n_tasks):
        plans = [(r, decoder.plan(r, o)) for r in range(compiled.n_robots)]
        options = [(plan.end, r, plan) for r, plan in plans if isinstance(plan, Plan)]
        if not options:
            break
        m = int(compiled.order_of[o])
        floor = _sequence_floor(compiled, completion, o, m)
        late_enough = [opt for opt in options if opt[0] >= floor]
        end, r, plan = min(late_enough or options, key=lambda opt: (opt[0], opt[1]))
        assign[o] = r
        decoder.commit(r, plan)
        completion[m] = max(completion[m], end)
    return assign


def _sequence_floor(compiled: CompiledInstance, completion: list[int], o: int, m: int) -> int:
    """Earliest end the last task of order m needs so that m completes in sequence (Eq 17)."""
    last_of_order = o + 1 == compiled.n_tasks or int(compiled.order_of[o + 1]) != m
    if not compiled.ordered_orders or not last_of_order:
        return 0
    previous = max((c for c in completion[:m] if c >= 0), default=-1)
    return previous if completion[m] < previous else 0
