"""Execute the devices' true plans slot by slot (SPEC 9: scoring on what ran).

In every slot, for every device: first the overhead energy it spent in that slot
(communication, observation) leaves its store; then a subtask due to start runs only if each
input completed and finished ``lag`` slots earlier (otherwise it is *dropped*), and only if the
store, with the *true* harvest, stays ≥ ``e_min`` after every slot's draw for its whole
duration (otherwise it is skipped and counted as a *brown-out*); then the slot's draw leaves
and the true harvest arrives (spilling above ``e_max``). Planning against the derated forecast
with the overhead reserved, and never spending beyond the slack (:mod:`.network`), makes
brown-outs impossible: the count is a check, and must be 0.

:class:`Executor` advances one slot at a time (the online mode re-plans between slots);
:func:`execute` runs a whole plan at once (offline).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from formulation.distributed.instance import SwarmInstance
from formulation.distributed.plan import Plan, score


@dataclass(frozen=True)
class Execution:
    """What ran.

    Parameters
    ----------
    executed
        Start of every subtask that ran (``None`` otherwise).
    objective
        Φ of what ran.
    dropped, brownouts
        Subtasks dropped for a missing input; subtasks skipped for energy (must be 0).
    min_margin
        Lowest ``store − e_min`` after any slot's draw, over all devices.
    store_after_draw, task_draw, overhead
        Per device and slot: the store after the draw, the draw of idle plus subtasks, and
        the overhead charged (the battery trace a reader can re-check).
    """

    executed: Plan
    objective: int
    dropped: int
    brownouts: int
    min_margin: int
    store_after_draw: tuple[tuple[int, ...], ...] = ()
    task_draw: tuple[tuple[int, ...], ...] = ()
    overhead: tuple[tuple[int, ...], ...] = ()


class Executor:
    """The true world: stores, what ran, drops and brown-outs, advanced slot by slot."""

    def __init__(self, inst: SwarmInstance) -> None:
        n, H = len(inst.devices), inst.slots
        self.inst = inst
        self.store = [d.e0 for d in inst.devices]
        self.ran: list[int | None] = [None] * len(inst.subtasks)
        self.done = [False] * len(inst.subtasks)
        self.busy_until = [-1] * n
        self.running: list[int | None] = [None] * n
        self.dropped = self.brownouts = 0
        self.margin = min(d.e0 - d.e_min for d in inst.devices)
        self.after = [[0] * H for _ in range(n)]
        self.draw = [[0] * H for _ in range(n)]
        self.over = [[0] * H for _ in range(n)]
        self.slot = 0

    def activity(self, device: int, until: int) -> list[int | None]:
        """Subtask device ``device`` ran in each slot ``< until`` (``None`` idle): the past only."""
        if until > self.slot:
            raise ValueError(f"slot {until} has not run yet (now {self.slot})")
        out: list[int | None] = [None] * until
        for k in self.inst.subtasks_of[device]:
            s = self.ran[k]
            if s is not None:
                for t in range(s, min(until, s + self.inst.subtasks[k].duration)):
                    out[t] = k
        return out

    def step(self, plan: Sequence[int | None], overhead: Sequence[int]) -> None:
        """Run the current slot: ``overhead[i]`` charged, due subtasks started, draw, harvest."""
        inst, t = self.inst, self.slot
        for i in range(len(inst.devices)):
            self.store[i] -= overhead[i]
            self.over[i][t] = overhead[i]
        for k, s in enumerate(plan):
            if s == t and self.ran[k] is None:
                self._start(k, t)
        for i, dev in enumerate(inst.devices):
            current = self.running[i] if self.busy_until[i] >= t else None
            draw = dev.idle + (inst.subtasks[current].energy if current is not None else 0)
            self.store[i] -= draw
            self.draw[i][t] = draw
            self.after[i][t] = self.store[i]
            self.margin = min(self.margin, self.store[i] - dev.e_min)
            self.store[i] = min(dev.e_max, self.store[i] + dev.harvest[t])
        self.slot += 1

    def _start(self, k: int, t: int) -> None:
        inst = self.inst
        sub = inst.subtasks[k]
        i = sub.device
        if self.busy_until[i] >= t:
            return  # cannot happen for a locally feasible plan; the plans are checked
        if not self._inputs_ready(k, t):
            self.dropped += 1
            return
        if not self._affordable(i, k, t):
            self.brownouts += 1
            return
        self.ran[k], self.done[k] = t, True
        self.busy_until[i] = t + sub.duration - 1
        self.running[i] = k

    def _inputs_ready(self, k: int, t: int) -> bool:
        for e in self.inst.predecessors[k]:
            s = self.ran[e.before]
            if not self.done[e.before] or s is None:
                return False
            if s + self.inst.subtasks[e.before].duration + e.lag > t:
                return False
        return True

    def _affordable(self, i: int, k: int, t: int) -> bool:
        """Would the store stay ≥ e_min over ``k``'s slots with the true harvest?"""
        dev, sub = self.inst.devices[i], self.inst.subtasks[k]
        b = self.store[i]
        for tau in range(t, min(t + sub.duration, self.inst.slots)):
            b -= dev.idle + sub.energy
            if b < dev.e_min:
                return False
            b = min(dev.e_max, b + dev.harvest[tau])
        return True

    def result(self) -> Execution:
        executed = tuple(self.ran)
        brownouts = self.brownouts + (1 if self.margin < 0 else 0)  # an idle brown-out
        return Execution(
            executed,
            score(self.inst, executed).objective,
            self.dropped,
            brownouts,
            self.margin,
            tuple(tuple(r) for r in self.after),
            tuple(tuple(r) for r in self.draw),
            tuple(tuple(r) for r in self.over),
        )


def execute(
    inst: SwarmInstance,
    plan: Sequence[int | None],
    overhead: Sequence[int | Sequence[int]] | None = None,
) -> Execution:
    """Run ``plan`` against the true harvest.

    ``overhead`` is per device either one integer (charged in slot 0) or one value per slot.
    """
    n, H = len(inst.devices), inst.slots
    per_slot = [[0] * H for _ in range(n)]
    for i, o in enumerate(overhead or [0] * n):
        if isinstance(o, int):
            per_slot[i][0] = o
        else:
            per_slot[i] = [int(v) for v in o]
    ex = Executor(inst)
    for t in range(H):
        ex.step(plan, [per_slot[i][t] for i in range(n)])
    return ex.result()
