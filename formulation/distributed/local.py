"""Exact local best responses by enumeration, vectorised with numpy (the fast local solve).

A device owns a handful of subtasks, so its plans can be listed: every start (or idle) of each
free subtask, pruned by the device's own precedence (a subtask whose own input cannot complete
in time earns nothing and only costs energy, so it never runs in a best response) and by
one-at-a-time, then filtered by the battery (SPEC 9 constraint 2 against the derated forecast,
with the reserve per slot). :func:`evaluate` scores every listed plan at once on the part of Φ
it can change (:mod:`.plan`: coverage and completed utility of the free subtasks and of the
believed subtasks downstream of them), so the best response is exact: the same value as the
CP-SAT local model of :mod:`.model` (tested), in a few milliseconds instead of ~0.1 s. When a
device has more plans than ``limit`` the caller falls back to the CP-SAT model.

Plans are ``int64`` arrays, one row per plan and one column per free subtask, ``-1`` = idle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formulation.distributed.instance import SwarmInstance
from formulation.distributed.plan import completed

IDLE = -1


@dataclass(frozen=True)
class DevicePlans:
    """Every feasible plan of one device from ``start_slot`` on.

    Parameters
    ----------
    device
        The device.
    free
        Its free subtasks (not started before ``start_slot``), in topological order.
    plans
        ``(n, len(free))`` start slots, ``-1`` idle; row 0 is the idle plan (always feasible
        when the idle plan is, which the budget guarantees).
    """

    device: int
    free: tuple[int, ...]
    plans: np.ndarray


def device_plans(
    inst: SwarmInstance,
    device: int,
    fixed: Sequence[int | None],
    start_slot: int,
    store: int,
    reserve: Sequence[int],
    limit: int = 200_000,
    listing: tuple[tuple[int, ...], np.ndarray, np.ndarray] | None = None,
) -> DevicePlans | None:
    """List the battery-feasible plans of ``device``; ``None`` when there are over ``limit``.

    ``fixed`` gives the starts of the device's committed subtasks (those before
    ``start_slot``; they ran, so they completed); ``reserve[t]`` is overhead energy set aside
    in slot ``t``; ``listing`` is a cached :func:`list_plans` of the same arguments.
    """
    listed = list_plans(inst, device, fixed, start_slot, limit) if listing is None else listing
    if listed is None:
        return None
    free, plans, draw = listed
    ok = _battery_ok(inst, device, draw, start_slot, store, reserve)
    return DevicePlans(device, free, plans[ok])


def list_plans(
    inst: SwarmInstance,
    device: int,
    fixed: Sequence[int | None],
    start_slot: int,
    limit: int = 200_000,
) -> tuple[tuple[int, ...], np.ndarray, np.ndarray] | None:
    """Every plan before the battery check: free subtasks, plans, draw per slot from ``t0``.

    The draw includes idle and committed subtasks but no reserve (the caller caches this;
    only the battery check depends on the energy).
    """
    own = set(inst.subtasks_of[device])
    committed = {k for k in own if (s := fixed[k]) is not None and s < start_slot}
    free = tuple(k for k in inst.topological_order if k in own and k not in committed)
    busy = _committed_busy(inst, device, fixed, committed)
    plans = np.full((1, 0), IDLE, dtype=np.int64)
    done = [d or k in committed for k, d in enumerate(completed(inst, fixed))]
    for col, k in enumerate(free):
        plans = _extend(inst, plans, free, col, k, fixed, done, committed, busy, start_slot)
        if len(plans) > limit:
            return None
    return free, plans, _draw(inst, device, free, plans, fixed, committed, start_slot)


def _committed_busy(
    inst: SwarmInstance, device: int, fixed: Sequence[int | None], committed: set[int]
) -> np.ndarray:
    busy = np.zeros(inst.slots, dtype=bool)
    for k in committed:
        s = fixed[k]
        assert s is not None
        busy[s : s + inst.subtasks[k].duration] = True
    return busy


def _extend(
    inst: SwarmInstance,
    plans: np.ndarray,
    free: tuple[int, ...],
    col: int,
    k: int,
    fixed: Sequence[int | None],
    done: list[bool],
    committed: set[int],
    busy: np.ndarray,
    start_slot: int,
) -> np.ndarray:
    """Add column ``k``: every start (or idle) consistent with the columns already placed."""
    sub = inst.subtasks[k]
    options = [IDLE] + [
        s
        for s in range(max(sub.release, start_slot), sub.deadline - sub.duration + 2)
        if not busy[s : s + sub.duration].any()
    ]
    n = len(plans)
    rows = np.repeat(plans, len(options), axis=0)
    starts = np.tile(np.asarray(options, dtype=np.int64), n)
    keep = np.ones(len(rows), dtype=bool)
    running = starts != IDLE
    for prev in range(col):  # one at a time with the subtasks already placed
        q = free[prev]
        other = rows[:, prev]
        d_q = inst.subtasks[q].duration
        overlap = (
            (other != IDLE) & running & (other < starts + sub.duration) & (starts < other + d_q)
        )
        keep &= ~overlap
    for e in inst.predecessors[k]:  # own inputs must complete in time, else stay idle
        p, d_p = e.before, inst.subtasks[e.before].duration
        if p in free[:col]:
            s_p = rows[:, free.index(p)]
            keep &= ~running | ((s_p != IDLE) & (s_p + d_p + e.lag <= starts))
        elif p in committed:
            s_c = fixed[p]
            assert s_c is not None
            keep &= ~running | (done[p] & (s_c + d_p + e.lag <= starts))
    return np.column_stack([rows[keep], starts[keep]]) if keep.any() else plans[:0]


def _activity(starts: np.ndarray, duration: int, t0: int, slots: int) -> np.ndarray:
    """``(n, slots − t0)`` booleans: the subtask is running in each slot."""
    t = np.arange(t0, slots)[None, :]
    s = starts[:, None]
    return (s != IDLE) & (s <= t) & (t < s + duration)


def _draw(
    inst: SwarmInstance,
    device: int,
    free: tuple[int, ...],
    plans: np.ndarray,
    fixed: Sequence[int | None],
    committed: set[int],
    t0: int,
) -> np.ndarray:
    """``(n, H − t0)`` draw of idle, committed and planned subtasks per slot."""
    dev, H = inst.devices[device], inst.slots
    base = np.full(H - t0, dev.idle, dtype=np.int64)
    for k in committed:
        s = fixed[k]
        assert s is not None
        d = inst.subtasks[k].duration
        for t in range(max(s, t0), min(s + d, H)):
            base[t - t0] += inst.subtasks[k].energy
    draw = np.broadcast_to(base, (len(plans), H - t0)).copy()
    for col, k in enumerate(free):
        draw += inst.subtasks[k].energy * _activity(plans[:, col], inst.subtasks[k].duration, t0, H)
    return draw


def _battery_ok(
    inst: SwarmInstance,
    device: int,
    draw: np.ndarray,
    t0: int,
    store: int,
    reserve: Sequence[int],
) -> np.ndarray:
    """SPEC 9 constraint 2 from ``store`` at ``t0``, derated forecast, reserve per slot."""
    dev, H = inst.devices[device], inst.slots
    h = inst.planning_harvest(device)
    b = np.full(len(draw), store, dtype=np.int64)
    ok = np.ones(len(draw), dtype=bool)
    for t in range(t0, H):
        b -= draw[:, t - t0] + reserve[t]
        ok &= b >= dev.e_min
        b = np.minimum(dev.e_max, b + h[t])
    return ok


def downstream(inst: SwarmInstance, free: Sequence[int]) -> list[int]:
    """Subtasks reachable from ``free`` along edges, not in ``free``, in topological order."""
    seen: set[int] = set()
    stack = list(free)
    fs = set(free)
    while stack:
        for e in inst.successors[stack.pop()]:
            if e.after not in fs and e.after not in seen:
                seen.add(e.after)
                stack.append(e.after)
    return [k for k in inst.topological_order if k in seen]


def evaluate(
    inst: SwarmInstance,
    free: Sequence[int],
    plans: np.ndarray,
    fixed: Sequence[int | None],
    known_done: frozenset[int] = frozenset(),
) -> np.ndarray:
    """Φ of each plan row minus a constant: the terms ``free`` can change (module docstring).

    Rows give the starts of ``free`` (``-1`` idle); every other subtask is at ``fixed``;
    ``known_done`` are subtasks known to have completed (a device's own past: they ran).
    """
    n, H = len(plans), inst.slots
    starts: dict[int, np.ndarray] = {k: plans[:, c] for c, k in enumerate(free)}
    for g in downstream(inst, free):
        starts[g] = np.full(n, IDLE if fixed[g] is None else fixed[g], dtype=np.int64)
    const_done = completed(inst, [None if k in starts else s for k, s in enumerate(fixed)])
    for k in known_done:
        const_done[k] = const_done[k] or (k not in starts and fixed[k] is not None)
    done: dict[int, np.ndarray] = {}
    for k in inst.topological_order:
        if k not in starts:
            continue
        ok = starts[k] != IDLE
        for e in inst.predecessors[k]:
            d_p = inst.subtasks[e.before].duration
            if e.before in starts:
                s_p, ok_p = starts[e.before], done[e.before]
                ok = ok & ok_p & (s_p + d_p + e.lag <= starts[k])
            else:
                s_c = fixed[e.before]
                ok = (
                    ok
                    & bool(const_done[e.before] and s_c is not None)
                    & ((s_c if s_c is not None else 0) + d_p + e.lag <= starts[k])
                )
        done[k] = ok
    value = np.zeros(n, dtype=np.int64)
    for k, ok in done.items():
        if inst.subtasks[k].utility:
            value += inst.subtasks[k].utility * ok
    for c in sorted({c for k in starts for c in inst.cells_of[k]}):
        cell = inst.cells[c]
        cover = np.zeros((n, H), dtype=bool)
        for k in cell.sensors:
            d = inst.subtasks[k].duration
            if k in starts:
                cover |= done[k][:, None] & _activity(starts[k], d, 0, H)
            elif const_done[k] and (s := fixed[k]) is not None:
                cover[:, s : s + d] = True
        value += cover.astype(np.int64) @ np.asarray(cell.weight, dtype=np.int64)
    return value


def best_row(values: np.ndarray, prefer: int | None = None) -> int:
    """Index of the best value; ``prefer`` wins ties (a device keeps its plan when indifferent)."""
    best = int(np.argmax(values))
    if prefer is not None and values[prefer] == values[best]:
        return prefer
    return best


def row_of(dp: DevicePlans, plan: Sequence[int | None]) -> int | None:
    """Row of ``dp.plans`` equal to ``plan``'s starts of the free subtasks, if listed."""
    want = np.array([IDLE if plan[k] is None else plan[k] for k in dp.free], dtype=np.int64)
    hits = np.flatnonzero((dp.plans == want).all(axis=1)) if dp.free else np.array([0])
    return int(hits[0]) if len(hits) else None


def apply_row(dp: DevicePlans, row: int, base: Sequence[int | None]) -> list[int | None]:
    """``base`` with the free subtasks set to row ``row`` of ``dp.plans``."""
    plan = list(base)
    for c, k in enumerate(dp.free):
        s = int(dp.plans[row, c])
        plan[k] = None if s == IDLE else s
    return plan
