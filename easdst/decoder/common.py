"""What the reference and the batch decoder share: particle checks, task order, penalty rule.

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

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError

#: Reason codes of the batch decoder; the reference decoder gives the text.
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
