"""Execute the devices' true plans slot by slot (SPEC 9: scoring on what ran).

Slot by slot, for every device: a subtask due to start runs only if each input completed and
finished ``lag`` slots earlier (otherwise it is *dropped*), and only if the store, with the
*true* harvest, stays ≥ ``e_min`` after every slot's draw for its whole duration (otherwise it
is skipped and counted as a *brown-out*). The overhead energy a device spent on communication
or observation leaves its store at slot 0. Planning against the derated forecast with that
overhead reserved makes brown-outs impossible: the count is a check, and must be 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from formulation.distributed.instance import SwarmInstance
from formulation.distributed.plan import Plan, score


@dataclass(frozen=True)
class Execution:
    """What ran: the executed plan, Φ on it, drops, brown-outs, the lowest store margin."""

    executed: Plan
    objective: int
    dropped: int
    brownouts: int
    min_margin: int


def execute(
    inst: SwarmInstance, plan: Sequence[int | None], overhead: Sequence[int] | None = None
) -> Execution:
    """Run ``plan`` against the true harvest, ``overhead[i]`` charged at slot 0."""
    n = len(inst.devices)
    over = list(overhead) if overhead is not None else [0] * n
    store = [inst.devices[i].e0 - over[i] for i in range(n)]
    ran: list[int | None] = [None] * len(inst.subtasks)
    done = [False] * len(inst.subtasks)
    busy_until = [-1] * n
    running: list[int | None] = [None] * n
    dropped = brownouts = 0
    margin = min(store[i] - inst.devices[i].e_min for i in range(n))
    starting: dict[int, list[int]] = {}
    for k, s in enumerate(plan):
        if s is not None:
            starting.setdefault(s, []).append(k)
    for t in range(inst.slots):
        for k in sorted(starting.get(t, [])):
            sub = inst.subtasks[k]
            i = sub.device
            if busy_until[i] >= t:
                continue  # cannot happen for a locally feasible plan; the plan is checked
            if not _inputs_ready(inst, k, t, ran, done):
                dropped += 1
                continue
            if not _affordable(inst, i, k, t, store[i]):
                brownouts += 1
                continue
            ran[k], done[k] = t, True
            busy_until[i] = t + sub.duration - 1
            running[i] = k
        for i, dev in enumerate(inst.devices):
            current = running[i] if busy_until[i] >= t else None
            draw = dev.idle + (inst.subtasks[current].energy if current is not None else 0)
            store[i] -= draw
            margin = min(margin, store[i] - dev.e_min)
            store[i] = min(dev.e_max, store[i] + dev.harvest[t])
    executed = tuple(ran)
    if margin < 0:
        brownouts += 1  # a store below e_min: only an idle brown-out can get here
    return Execution(executed, score(inst, executed).objective, dropped, brownouts, margin)


def _inputs_ready(
    inst: SwarmInstance, k: int, t: int, ran: Sequence[int | None], done: Sequence[bool]
) -> bool:
    for e in inst.predecessors[k]:
        s = ran[e.before]
        if not done[e.before] or s is None:
            return False
        if s + inst.subtasks[e.before].duration + e.lag > t:
            return False
    return True


def _affordable(inst: SwarmInstance, i: int, k: int, t: int, store: int) -> bool:
    """Would the store stay ≥ e_min over ``k``'s slots with the true harvest?"""
    dev, sub = inst.devices[i], inst.subtasks[k]
    b = store
    for tau in range(t, t + sub.duration):
        b -= dev.idle + sub.energy
        if b < dev.e_min:
            return False
        b = min(dev.e_max, b + dev.harvest[tau])
    return True
