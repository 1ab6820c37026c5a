"""How a device learns its coupled neighbours' activity (SPEC 9 observation methods; issue 17).

Each method updates the beliefs at the start of a round, before the local solves. Only
*active* devices (asynchrony) send or observe; every message goes through the network
(:mod:`.network`: radio energy, loss, latency, budget).

- ``full``: every device sends its plan to every coupled neighbour every round.
- ``periodic``: the same, only in rounds ``1, 1+P, 1+2P, ...`` of the run (stale in between).
- ``event``: a device sends to a neighbour only when more than ``event_threshold`` of its
  subtasks changed start since the last plan it sent there (a silent neighbour is believed
  idle, so an idle plan is never sent).
- ``sensing`` (online only): no messages. In the first round of each negotiation at slot
  ``t0``, a device observes each coupled neighbour within ``sensing_range`` (paying
  ``obs_energy`` per observation, within its slack). It sees that neighbour's **executed**
  activity in slots ``< t0 − sensing_delay`` (:meth:`~.simulator.Executor.activity`, which
  refuses a slot that has not run), each slot's bit flipped with probability
  ``sensing_noise``, and reconstructs the starts that explain it (:func:`reconstruct_start`).
  It never sees a plan: a neighbour's future is believed idle.
- ``none``: no messages, no observation; neighbours are believed idle.

A plan that is lost or not yet delivered leaves the old belief in place (``refreshed`` keeps
the round the belief dates from: the report's staleness).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from formulation.distributed.messages import PlanMessage

if TYPE_CHECKING:
    from formulation.distributed.algorithm import RunState

METHODS = ("full", "periodic", "event", "sensing", "none")


def exchange(state: RunState, r: int, active: Sequence[bool]) -> None:
    """Update ``state.beliefs`` in round ``r`` of a negotiation with the configured method."""
    method = state.config.observation
    if method in ("full", "periodic", "event"):
        _send_plans(state, method, active)
    elif method == "sensing" and r == 1:
        _sense(state, active)


def own_starts(state: RunState, i: int) -> tuple[tuple[int, int], ...]:
    return tuple((k, s) for k in state.inst.subtasks_of[i] if (s := state.plan[k]) is not None)


def _changed(old: tuple, new: tuple) -> int:
    """Subtasks whose start differs between two sent plans."""
    a, b = dict(old), dict(new)
    return sum(a.get(k) != b.get(k) for k in set(a) | set(b))


def _send_plans(state: RunState, method: str, active: Sequence[bool]) -> None:
    cfg, inst = state.config, state.inst
    if method == "periodic" and (state.round - 1) % cfg.period != 0:
        _deliver_plans(state)
        return
    for i in range(len(inst.devices)):
        if not active[i]:
            continue
        starts = own_starts(state, i)
        for j in sorted(inst.coupled_sets[i]):
            last = state.last_sent.get((i, j), ())
            if method == "event" and _changed(last, starts) <= cfg.event_threshold:
                continue
            if state.send(PlanMessage(i, j, state.round, starts)):
                state.last_sent[(i, j)] = starts
    _deliver_plans(state)


def _deliver_plans(state: RunState) -> None:
    for j in range(len(state.inst.devices)):
        for msg in state.receive(j, PlanMessage):
            if state.refreshed.get((j, msg.sender), -1) > msg.round - 1:
                continue  # an older plan overtaken by a newer one
            belief = state.beliefs[j]
            for k in state.inst.subtasks_of[msg.sender]:
                belief[k] = None
            for k, s in msg.starts:
                belief[k] = s
            state.refreshed[(j, msg.sender)] = msg.round - 1  # the plan after that round


def reconstruct_start(observed: Sequence[bool], duration: int, starts: range) -> int | None:
    """Start that best explains an observed activity series, or ``None`` if mostly idle.

    ``observed`` covers the slots seen so far; a run may be cut off at its end. Picks the
    start with the most active observed slots; more than half of the run's observed slots must
    be active to count.
    """
    best, best_hits, end = None, 0, len(observed)
    for s in starts:
        if s >= end:
            break
        seen = min(duration, end - s)
        hits = sum(observed[s : s + seen])
        if 2 * hits > seen and hits > best_hits:
            best, best_hits = s, hits
    return best


def _sense(state: RunState, active: Sequence[bool]) -> None:
    cfg, inst = state.config, state.inst
    upto = max(0, state.slot - cfg.sensing_delay)
    for i, dev in enumerate(inst.devices):
        if not active[i]:
            continue
        for j in sorted(inst.coupled_sets[i]):
            other = inst.devices[j].position
            if np.hypot(dev.position[0] - other[0], dev.position[1] - other[1]) > cfg.sensing_range:
                continue
            cost = dev.obs_energy
            if not state.ledger.can_spend(i, cost):
                continue
            state.ledger.charge_observation(i, cost, state.slot)
            state.obs_count += 1
            state.observed.append((state.slot, i, upto))
            _observe(state, i, j, upto)


def _observe(state: RunState, i: int, j: int, upto: int) -> None:
    """Device ``i``'s belief about ``j`` from ``j``'s executed activity before ``upto``."""
    inst, cfg = state.inst, state.config
    seen = state.world.activity(j, upto)  # only slots that have run
    rng = state.rng(2, state.round, i, j)
    flips = rng.random(upto) < cfg.sensing_noise
    for k in inst.subtasks_of[j]:
        sub = inst.subtasks[k]
        bits = [(a == k) ^ bool(f) for a, f in zip(seen, flips, strict=True)]
        state.beliefs[i][k] = reconstruct_start(bits, sub.duration, sub.starts())
    state.refreshed[(i, j)] = state.round - 1
