"""Greedy dispatch: each task, in global order, to the robot that finishes it earliest.

Registry name ``greedy``. The decoder of SPEC section 5 is stepped task by task
(:class:`easdst.decoder.reference.Decoder`): for each task in global order every robot is tried
(including any charging detour the decoder would insert) and the task goes to the robot whose
plan ends earliest (ties: the lowest robot index). Robots for which the task is infeasible
(no reachable charger, infeasible from a full battery) are skipped. One exception keeps the
order sequence (Eq 17): for the last task of an order that would otherwise complete before the
previous order, the earliest-finishing robot among those that finish it no earlier than the
previous order's completion is taken, when there is one. (The earliest finish already minimises
the task's lateness against its deadline.) The assignment found is the
particle that the decoder turns into exactly the same schedule, so the result is decoded once
more by :func:`easdst.decoder.reference.decode` (which also checks deadlines and the order
sequence) and returned through :func:`easdst.decoder.to_result`.

EA or EU (``options.variant.energy``). For EU the plan is energy-blind; it is then executed
with the reactive rule (:func:`easdst.decoder.execute_eu`) and ``result.stats`` holds
``planned_makespan``, ``executed_makespan`` and ``failures``. The schedule is in global order,
with full charges, so it is valid for every variant (``sequence=free`` and ``charging=partial``
allow it). :func:`greedy_assignment` is the default warm start of the other heuristics.
"""

from __future__ import annotations

import time

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder import execute_eu, to_result
from easdst.decoder.reference import Decoder, Plan, decode
from easdst.result import Result
from easdst.solvers import SolveOptions


def greedy_assignment(
    compiled: CompiledInstance, energy_aware: bool = True, safety_factor: float = 1.0
) -> np.ndarray:
    """The greedy particle: int64[M], the robot of each task.

    A task that no robot can place gets robot 0 (the decoder then reports why).
    """
    decoder = Decoder(compiled, energy_aware, safety_factor)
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


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Greedy dispatch (see the module docstring); ``params["safety_factor"]`` optional."""
    t0 = time.perf_counter()
    aware = options.variant.aware
    safety = float(options.params.get("safety_factor", 1.0))
    assign = greedy_assignment(compiled, energy_aware=aware, safety_factor=safety)
    decoded = decode(compiled, assign, energy_aware=aware, safety_factor=safety)
    stats: dict[str, object] = {"assignment": assign.tolist(), "safety_factor": safety}
    if decoded.feasible:
        stats["planned_makespan"] = int(decoded.makespan)
        if aware:
            stats["executed_makespan"] = int(decoded.makespan)
            stats["failures"] = 0
        else:
            executed = execute_eu(compiled, assign)
            stats["executed_makespan"] = int(executed.makespan)
            stats["failures"] = int(executed.failures)
            stats["executed_completed"] = bool(executed.completed)
    return to_result(
        compiled,
        decoded,
        "greedy",
        options.variant,
        runtime_s=time.perf_counter() - t0,
        seed=options.seed,
        stats=stats,
    )
