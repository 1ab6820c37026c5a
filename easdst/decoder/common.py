"""What the plain and the batch decoder share: particle checks, task order, penalty rule.

SPEC section 5. Both decoders must agree exactly (a property test checks it), so every rule
that both apply is written once here:

* :func:`task_order`: tasks in global order, or, with random keys (``sequence=free``), in
  increasing priority with ties broken by task index (a stable sort).
* :func:`penalty_base`: a number larger than any feasible makespan (``compiled.horizon()``; a
  feasible makespan is at most the largest deadline, which the horizon exceeds).
* The graded penalty of an infeasible particle is
  ``base * (1 + undecoded) + lateness + sequence_violation``: ``undecoded`` counts the tasks
  the decoder could not place (it stops at the first energy failure), ``lateness`` sums
  ``max(0, completion - deadline)`` over orders, ``sequence_violation`` sums
  ``max(0, completion(prev) - completion(m))`` over consecutive orders with tasks (Eq 17).
  A feasible particle's penalty is its makespan.
"""

from __future__ import annotations

import math

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError

#: Reason codes of the batch decoder; the plain decoder gives the text.
REASONS: dict[int, str | None] = {
    0: None,
    1: "no reachable charger",
    2: "task infeasible even from a full battery",
    3: "missed deadline",
    4: "order completed out of sequence",
}
OK, NO_CHARGER, FULL_NOT_ENOUGH, DEADLINE, SEQUENCE = 0, 1, 2, 3, 4


def check_particle(compiled: CompiledInstance, assign: object) -> np.ndarray:
    """The particle as int64[M], every entry a robot index; raise EasdstError otherwise."""
    arr = np.asarray(assign)
    if arr.shape != (compiled.n_tasks,):
        raise EasdstError(
            f"a particle needs one robot per task ({compiled.n_tasks}), got shape {arr.shape}",
            field="assign",
        )
    out = arr.astype(np.int64)
    if len(out) and (out.min() < 0 or out.max() >= compiled.n_robots):
        raise EasdstError(f"robot ids must lie in 0..{compiled.n_robots - 1}", field="assign")
    return out


def check_population(compiled: CompiledInstance, assign: object) -> np.ndarray:
    """The population as C-contiguous int64[S, M] of robot indices."""
    arr = np.asarray(assign)
    if arr.ndim != 2 or arr.shape[1] != compiled.n_tasks:
        raise EasdstError(
            f"a population needs shape (S, {compiled.n_tasks}), got {arr.shape}", field="assign"
        )
    out = np.ascontiguousarray(arr, dtype=np.int64)
    if out.size and (out.min() < 0 or out.max() >= compiled.n_robots):
        raise EasdstError(f"robot ids must lie in 0..{compiled.n_robots - 1}", field="assign")
    return out


def task_order(n_tasks: int, priority: object | None = None) -> np.ndarray:
    """Order in which the decoder takes the tasks: global order, or by increasing priority."""
    if priority is None:
        return np.arange(n_tasks, dtype=np.int64)
    keys = np.asarray(priority, dtype=np.float64)
    if keys.shape != (n_tasks,):
        raise EasdstError(
            f"priority needs one key per task ({n_tasks}), got shape {keys.shape}",
            field="priority",
        )
    return np.argsort(keys, kind="stable").astype(np.int64)


def penalty_base(compiled: CompiledInstance) -> float:
    """A penalty floor above every feasible makespan."""
    return float(compiled.horizon())


def order_violations(
    completion: np.ndarray, has_task: np.ndarray, deadline: np.ndarray, ordered: bool
) -> tuple[int, int]:
    """Total lateness (Eq 15) and total out-of-sequence time (Eq 17) over orders with tasks."""
    lateness = 0
    sequence = 0
    previous = -1
    for m in range(len(deadline)):
        if not has_task[m]:
            continue
        lateness += max(0, int(completion[m]) - int(deadline[m]))
        if ordered and previous >= 0:
            sequence += max(0, int(completion[previous]) - int(completion[m]))
        previous = m
    return lateness, sequence


def reserve_need(reserve: int, safety_factor: float) -> float:
    """Eq 6 / Eq 16: the energy a task must leave, ``reserve[o] * safety_factor`` (a float)."""
    return float(reserve) * float(safety_factor)


def least_energy_covering(need: float) -> int:
    """The least integer energy ``y`` with ``float(y) >= need`` (``need >= 0``)."""
    return int(math.ceil(need))


def previous_order_with_tasks(order_of: np.ndarray, n_orders: int) -> np.ndarray:
    """int64[n_orders]: the nearest lower order that has tasks (-1: none), for Eq 17."""
    has = np.zeros(n_orders, dtype=bool)
    has[np.asarray(order_of, dtype=np.int64)] = True
    out = np.full(n_orders, -1, dtype=np.int64)
    last = -1
    for m in range(n_orders):
        out[m] = last
        if has[m]:
            last = m
    return out


def next_on_robot(assign: np.ndarray, order: np.ndarray, n_robots: int) -> np.ndarray:
    """int64[M]: for decode position k, the next position taken by the same robot (-1: none).

    The partial-charging lookahead of the decoder walks a robot's coming tasks with it.
    """
    n = len(order)
    out = np.full(n, -1, dtype=np.int64)
    following = np.full(max(n_robots, 1), -1, dtype=np.int64)
    for k in range(n - 1, -1, -1):
        r = int(assign[order[k]])
        out[k] = following[r]
        following[r] = k
    return out


def earliest_start(
    bookings: list[tuple[int, int]], capacity: int, arrive: int, duration: int
) -> int:
    """SPEC section 5: the earliest ``s >= arrive`` at which a charge of ``duration`` fits.

    It fits when at every instant of ``[s, s + duration)`` fewer than ``capacity`` of the
    ``bookings`` (``(start, end)`` half-open intervals) overlap, so an idle gap before a later
    booking is used when the whole charge fits in it. The earliest such ``s`` is ``arrive`` or the
    end of a booking, so those are the only candidates tried. A zero-length charge takes no slot.
    """
    if duration <= 0:
        return arrive
    s = arrive
    while not _fits(bookings, capacity, s, s + duration):
        s = min(end for _, end in bookings if end > s)
    return s


def _fits(bookings: list[tuple[int, int]], capacity: int, s: int, e: int) -> bool:
    # the overlap count on [s, e) is largest at s or at a booking start inside (s, e)
    points = [s] + [b for b, _ in bookings if s < b < e]
    return all(sum(1 for b, f in bookings if b <= t < f) < capacity for t in points)
