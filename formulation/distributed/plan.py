"""Plans and the swarm-wide objective Φ (SPEC section 9; ``notes/distributed.md`` 4.1).

A *plan* is a tuple with one entry per subtask: its start slot, or ``None`` when it does not
run. Φ is what every method is scored on:

    Φ(plan) = Σ_{c,t} w[c,t] · covered[c,t] + Σ_k u[k] · completed[k]

where ``completed[k]`` means ``k`` runs and each predecessor ``p`` is completed with
``start[p] + duration[p] + lag ≤ start[k]`` (evaluated in topological order), and
``covered[c,t]`` means some *completed* sensing subtask serving ``c`` is active in ``t``.
For a plan that satisfies precedence (the centralised model's constraint 4) every running
subtask is completed, so Φ equals the MILP objective; a subtask that runs without its input
earns nothing and is *dropped* by the simulator. Φ is also the potential of the distributed
game: a device's local objective is Φ with its neighbours' plans fixed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from formulation.distributed.instance import SwarmInstance

Plan = tuple[int | None, ...]


def empty_plan(inst: SwarmInstance) -> Plan:
    """Every subtask idle."""
    return (None,) * len(inst.subtasks)


def completed(inst: SwarmInstance, plan: Sequence[int | None]) -> list[bool]:
    """Which subtasks complete: run, and every input completed ``lag`` slots before the start."""
    done = [False] * len(inst.subtasks)
    for k in inst.topological_order:
        s = plan[k]
        if s is None:
            continue
        done[k] = all(
            done[e.before]
            and (sp := plan[e.before]) is not None
            and sp + inst.subtasks[e.before].duration + e.lag <= s
            for e in inst.predecessors[k]
        )
    return done


@dataclass(frozen=True)
class Score:
    """Φ of a plan split into its two terms, and the subtasks that would be dropped."""

    coverage: int
    utility: int
    dropped: int

    @property
    def objective(self) -> int:
        return self.coverage + self.utility


def score(inst: SwarmInstance, plan: Sequence[int | None]) -> Score:
    """Evaluate Φ on ``plan`` (see the module docstring)."""
    done = completed(inst, plan)
    coverage = 0
    for cell in inst.cells:
        active = [False] * inst.slots
        for k in cell.sensors:
            s = plan[k]
            if done[k] and s is not None:
                for t in range(s, s + inst.subtasks[k].duration):
                    active[t] = True
        coverage += sum(w for w, a in zip(cell.weight, active, strict=True) if a)
    utility = sum(inst.subtasks[k].utility for k in range(len(plan)) if done[k])
    dropped = sum(1 for k, s in enumerate(plan) if s is not None and not done[k])
    return Score(coverage=coverage, utility=utility, dropped=dropped)


def draw_per_slot(inst: SwarmInstance, device: int, plan: Sequence[int | None]) -> list[int]:
    """Energy a device draws in each slot under ``plan`` (idle plus running subtasks)."""
    draw = [inst.devices[device].idle] * inst.slots
    for k in inst.subtasks_of[device]:
        s = plan[k]
        if s is not None:
            sub = inst.subtasks[k]
            for t in range(s, s + sub.duration):
                draw[t] += sub.energy
    return draw


def battery_levels(
    inst: SwarmInstance, device: int, draw: Sequence[int], harvest: Sequence[int], start: int
) -> list[int]:
    """Store after each slot's draw (the binding point): ``level[t] = b[t] − draw[t]``.

    ``b[t+1] = min(e_max, b[t] − draw[t] + harvest[t])`` (module docstring of ``instance``).
    """
    dev = inst.devices[device]
    b = start
    after_draw = []
    for t in range(inst.slots):
        b -= draw[t]
        after_draw.append(b)
        b = min(dev.e_max, b + harvest[t])
    return after_draw


def local_violations(
    inst: SwarmInstance, device: int, plan: Sequence[int | None], reserve: int = 0
) -> list[str]:
    """Local constraints 1–3 of SPEC 9 broken by ``device``'s part of ``plan`` (planning view).

    ``reserve`` is energy set aside at slot 0 for communication or observation.
    """
    out = []
    busy = [0] * inst.slots
    for k in inst.subtasks_of[device]:
        s = plan[k]
        if s is None:
            continue
        sub = inst.subtasks[k]
        if s not in sub.starts():
            out.append(f"subtask {k} starts at {s} outside its window")
            continue
        for t in range(s, s + sub.duration):
            busy[t] += 1
    out += [f"slot {t}: {n} subtasks at once" for t, n in enumerate(busy) if n > 1]
    levels = battery_levels(
        inst,
        device,
        draw_per_slot(inst, device, plan),
        inst.planning_harvest(device),
        inst.devices[device].e0 - reserve,
    )
    e_min = inst.devices[device].e_min
    out += [f"slot {t}: store {v} < e_min {e_min}" for t, v in enumerate(levels) if v < e_min]
    return out


def levels_from(
    inst: SwarmInstance,
    device: int,
    plan: Sequence[int | None],
    start_slot: int,
    store: int,
    reserve: Sequence[int],
) -> list[int]:
    """Store after each slot's draw from ``start_slot`` on, planning view (derated forecast).

    ``reserve[t]`` is overhead energy charged in slot ``t`` on top of the plan's draw.
    """
    dev = inst.devices[device]
    draw = draw_per_slot(inst, device, plan)
    h = inst.planning_harvest(device)
    b, out = store, []
    for t in range(start_slot, inst.slots):
        b -= draw[t] + reserve[t]
        out.append(b)
        b = min(dev.e_max, b + h[t])
    return out
