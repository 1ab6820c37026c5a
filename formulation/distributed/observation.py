"""How a device learns its neighbours' plans (SPEC 9 observation methods; notes 4.2 table).

Each method updates the beliefs at the start of a round, before the local solves:

- ``full``: every device sends its plan to every neighbour every round (exact beliefs).
- ``periodic``: the same, only in rounds ``1, 1+P, 1+2P, ...`` (stale in between).
- ``event``: a device sends to a neighbour only when its plan differs from the last one it sent
  there (the receiver's prior of a silent neighbour is "idle", so an idle plan is never sent).
- ``sensing``: no messages; a device observes each neighbour within ``sensing_range`` as long
  as its observation budget lasts, paying ``obs_energy`` per observation. It sees the activity
  the neighbour's plan of ``sensing_delay`` rounds ago produces (rounds model repeated planning
  epochs: what a neighbour is seen executing is its earlier plan), each slot's activity bit
  flipped with probability ``sensing_noise``, and reconstructs starts from it
  (:func:`reconstruct_start`).
- ``none``: no messages, no observation; neighbours are believed idle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from formulation.distributed.messages import PlanMessage

if TYPE_CHECKING:
    from formulation.distributed.algorithm import RunState

METHODS = ("full", "periodic", "event", "sensing", "none")


def exchange(state: RunState, r: int) -> None:
    """Update ``state.beliefs`` for round ``r`` with the configured method."""
    method = state.config.observation
    if method in ("full", "periodic", "event"):
        _send_plans(state, r, method)
    elif method == "sensing":
        _sense(state, r)


def _own_starts(state: RunState, i: int) -> tuple[tuple[int, int], ...]:
    return tuple((k, s) for k in state.inst.subtasks_of[i] if (s := state.plan[k]) is not None)


def _send_plans(state: RunState, r: int, method: str) -> None:
    cfg = state.config
    if method == "periodic" and (r - 1) % cfg.period != 0:
        return
    for i in range(len(state.inst.devices)):
        starts = _own_starts(state, i)
        for j in sorted(state.inst.neighbour_sets[i]):
            if method == "event" and state.last_sent.get((i, j), ()) == starts:
                continue
            if state.try_send(PlanMessage(i, j, r, starts)):
                state.last_sent[(i, j)] = starts
    for j in range(len(state.inst.devices)):
        for msg in state.mailbox.receive(j):
            assert isinstance(msg, PlanMessage)
            belief = state.beliefs[j]
            for k in state.inst.subtasks_of[msg.sender]:
                belief[k] = None
            for k, s in msg.starts:
                belief[k] = s
            state.refreshed[(j, msg.sender)] = r - 1  # reflects the plan after round r-1


def reconstruct_start(observed: Sequence[bool], duration: int, starts: range) -> int | None:
    """Start that best explains an observed activity series, or ``None`` if mostly idle.

    Picks the window start with the most active observed slots; a window must be more than
    half active to count as a run.
    """
    best, best_hits = None, 0
    for s in starts:
        hits = sum(observed[s : s + duration])
        if hits > best_hits:
            best, best_hits = s, hits
    return best if 2 * best_hits > duration else None


def _sense(state: RunState, r: int) -> None:
    cfg, inst = state.config, state.inst
    seen_round = max(0, len(state.history) - 1 - cfg.sensing_delay)
    past = state.history[seen_round]
    for i, dev in enumerate(inst.devices):
        for j in sorted(inst.neighbour_sets[i]):
            other = inst.devices[j].position
            if np.hypot(dev.position[0] - other[0], dev.position[1] - other[1]) > cfg.sensing_range:
                continue
            if not state.try_observe(i):
                continue
            rng = np.random.default_rng([cfg.seed, r, i, j])
            for k in inst.subtasks_of[j]:
                sub = inst.subtasks[k]
                s = past[k]
                active = np.zeros(inst.slots, dtype=bool)
                if s is not None:
                    active[s : s + sub.duration] = True
                flips = rng.random(inst.slots) < cfg.sensing_noise
                state.beliefs[i][k] = reconstruct_start(
                    list(active ^ flips), sub.duration, sub.starts()
                )
            state.refreshed[(i, j)] = seen_round
