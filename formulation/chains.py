"""The exact value of a fixed assignment with the chargers' capacity and Eq 17 relaxed to capacity
only (``sequence=fixed``, ``charging=full``, energy-aware): a fast refutation test for
:mod:`formulation.lbbd`'s early rush (issue 15).

With ``charging=full`` a robot's energy is fixed by *where* it charges: before each of its tasks
(in global order) it drives direct or via charger c, and then charges to full, which takes
``ceil((e_max - arrival) / rate_c)`` ds. So each robot has a finite list of **charge patterns**
(:func:`robot_patterns`), and a pattern is a chain of charging intervals with fixed durations,
fixed gaps between them (the tasks and legs in between) and a fixed tail after the last one;
waiting only ever delays the rest of the chain. Its tasks' deadlines give each interval a latest
end. What couples the robots is only the chargers' slots.

:func:`chain_value` is a branch and bound over which pattern each robot takes and over the
list-scheduling orders of all the chosen intervals on their chargers' identical slots (the same
dominance as :func:`formulation.rush._rush_bb`: list-scheduling a schedule's start-sorted order
starts no interval later, chains included, so some optimal order has nondecreasing starts). It
is exact for the relaxation without Eq 17 (the order sequence): the CP-SAT subproblem of
:func:`formulation.lbbd.fixed_assignment_model` with ``ordered_orders`` off has the same optimum
(a test checks it on enumerated candidates and random assignments). So a value ``>= stop``
refutes the assignment below ``stop`` without CP-SAT.

Why (measured, paper-c N = 6, M = 16, seed 0, 300 early-rush candidates below 5052): the CP-SAT
subproblem took 12 ms to build and 9 ms to solve per candidate, all 300 were infeasible below
5146, and all 300 stayed infeasible with Eq 17 dropped, none with the capacity dropped: the
chargers' capacity is what refutes them.

Limits: a robot with more than ``max_patterns`` patterns below ``stop`` makes the value
unknown (-1; the caller falls back to CP-SAT), as does a search over ``max_nodes`` nodes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance

_INF = np.int64(2**62)
#: A robot's patterns below the cut-off are listed up to this many (else: unknown).
MAX_PATTERNS = 2048
#: Branch-and-bound nodes per call before it gives up (unknown).
MAX_NODES = 2_000_000


@njit(cache=True)
def robot_patterns(
    tasks: np.ndarray,
    start_node: int,
    e0: int,
    emax: int,
    leg_time: np.ndarray,
    leg_net: np.ndarray,
    pick: np.ndarray,
    drop: np.ndarray,
    ttime: np.ndarray,
    tnet: np.ndarray,
    reserve: np.ndarray,
    due: np.ndarray,
    ch_node: np.ndarray,
    rate: np.ndarray,
    stop: int,
    max_patterns: int,
) -> tuple[Any, ...]:
    """Every charge pattern of one robot over ``tasks`` (global order) ending below ``stop``.

    Returns (count, no-charge end or _INF, n_int, rel, tail, dur, ch, gap_late): pattern p has
    ``n_int[p] >= 1`` intervals; its first is released at ``rel[p]``; interval k lasts
    ``dur[p, k]`` at charger ``ch[p, k]``; ``gap_late[p, k, 0]`` is the drive and work from its
    end to the release of interval k + 1, ``gap_late[p, k, 1]`` its latest end (the deadlines
    of the tasks after it); ``tail[p]`` runs from the last interval's end to the robot's end.
    A zero-length charge (arriving full) is a detour, not an interval. count = -1: more than
    ``max_patterns``.
    """
    n = len(tasks)
    n_c = len(ch_node)
    cap = 1  # room for min(max_patterns, (1 + n_c)^n) patterns (a small set needs little)
    for _ in range(n):
        cap *= 1 + n_c
        if cap >= max_patterns:
            break
    cap = max(1, min(cap, max_patterns))
    kmax = max(n, 1)
    n_int = np.zeros(cap, dtype=np.int64)
    rel = np.zeros(cap, dtype=np.int64)
    tail = np.zeros(cap, dtype=np.int64)
    dur = np.zeros((cap, kmax), dtype=np.int64)
    ch = np.zeros((cap, kmax), dtype=np.int64)
    gap_late = np.zeros((cap, kmax, 2), dtype=np.int64)
    # least time the tasks from position i on still need (their own durations)
    rest = np.zeros(n + 1, dtype=np.int64)
    for i in range(n - 1, -1, -1):
        rest[i] = rest[i + 1] + ttime[tasks[i]]
    # DFS state per depth: choice cursor, time, energy, node; and per depth the intervals so
    # far (their ends and the task ends, to derive gaps and latest ends at a leaf)
    choice = np.full(n + 1, -1, dtype=np.int64)
    t_at = np.zeros(n + 1, dtype=np.int64)
    e_at = np.zeros(n + 1, dtype=np.int64)
    node_at = np.zeros(n + 1, dtype=np.int64)
    iv_cs = np.zeros(n, dtype=np.int64)  # interval before task position i: start, length, charger
    iv_d = np.zeros(n, dtype=np.int64)
    iv_c = np.full(n, -1, dtype=np.int64)
    end_at = np.zeros(n, dtype=np.int64)
    t_at[0], e_at[0], node_at[0] = 0, e0, start_node
    free_end = _INF
    count = 0
    d = 0
    while d >= 0:
        if d == n:
            # a complete pattern: record it
            k = 0
            for i in range(n):
                if iv_c[i] >= 0:
                    k += 1
            if k == 0:
                if t_at[n] < free_end:
                    free_end = t_at[n]
                d -= 1
                continue
            if count >= cap:
                return -1, free_end, n_int, rel, tail, dur, ch, gap_late
            q = 0
            prev_end = 0
            for i in range(n):
                if iv_c[i] < 0:
                    continue
                ce = iv_cs[i] + iv_d[i]
                if q == 0:
                    rel[count] = iv_cs[i]
                else:
                    gap_late[count, q - 1, 0] = iv_cs[i] - prev_end
                dur[count, q] = iv_d[i]
                ch[count, q] = iv_c[i]
                late = _INF
                for i2 in range(i, n):  # deadlines of the tasks after this interval
                    slack = due[tasks[i2]] - end_at[i2]
                    if ce + slack < late:
                        late = ce + slack
                gap_late[count, q, 1] = late
                prev_end = ce
                q += 1
            n_int[count] = q
            tail[count] = t_at[n] - prev_end
            count += 1
            d -= 1
            continue
        choice[d] += 1
        c = choice[d] - 1  # -1: direct, else charger c
        if c >= n_c:
            choice[d] = -1
            d -= 1
            continue
        j = tasks[d]
        t, e, node = t_at[d], e_at[d], node_at[d]
        p = pick[j]
        if c < 0:
            e_in = e - leg_net[node, p]
            start = t + leg_time[node, p]
            iv_c[d] = -1
        else:
            cn = ch_node[c]
            arr = e - leg_net[node, cn]
            if arr < 0 or arr > emax:
                continue
            length = (emax - arr + rate[c] - 1) // rate[c]
            cs = t + leg_time[node, cn]
            iv_cs[d], iv_d[d] = cs, length
            iv_c[d] = c if length > 0 else -1
            e_in = emax - leg_net[cn, p]
            start = cs + length + leg_time[cn, p]
        if e_in < 0 or e_in > emax or e_in - tnet[j] < reserve[j]:
            continue
        end = start + ttime[j]
        if end > due[j] or end + rest[d + 1] >= stop:
            continue  # waiting only delays: the deadline and the cut-off hold at the earliest
        end_at[d] = end
        t_at[d + 1], e_at[d + 1], node_at[d + 1] = end, e_in - tnet[j], drop[j]
        choice[d + 1] = -1
        d += 1
    return count, free_end, n_int, rel, tail, dur, ch, gap_late


@njit(cache=True)
def _bb(
    counts: np.ndarray,
    free_end: np.ndarray,
    n_int: np.ndarray,
    rel: np.ndarray,
    tail: np.ndarray,
    dur: np.ndarray,
    ch: np.ndarray,
    gap_late: np.ndarray,
    chain: np.ndarray,
    caps: np.ndarray,
    stop: int,
    max_nodes: int,
) -> int:
    """Least makespan over pattern choices and interval orders (module docstring), capped at
    ``stop``; -1 after ``max_nodes`` nodes. ``chain[r, p]``: the pattern's length from the
    release of its first interval to its end when nothing waits."""
    n_r = len(counts)
    n_ch = len(caps)
    lo = np.zeros(n_ch + 1, dtype=np.int64)
    for c in range(n_ch):
        lo[c + 1] = lo[c] + caps[c]
    n_slot = max(lo[n_ch], 1)
    depth = 1
    for r in range(n_r):
        most = 0
        for p in range(counts[r]):
            if n_int[r, p] > most:
                most = n_int[r, p]
        depth += most
    best = stop
    slots = np.zeros((depth + 1, n_slot), dtype=np.int64)
    pat = np.full((depth + 1, n_r), -1, dtype=np.int64)
    nxt = np.zeros((depth + 1, n_r), dtype=np.int64)
    ready = np.zeros((depth + 1, n_r), dtype=np.int64)
    worst = np.zeros(depth + 1, dtype=np.int64)
    last = np.zeros(depth + 1, dtype=np.int64)
    cur_r = np.zeros(depth + 1, dtype=np.int64)  # branch cursor: robot, pattern
    cur_p = np.full(depth + 1, -1, dtype=np.int64)
    first = np.zeros(n_ch, dtype=np.int64)
    nodes = 0
    d = 0
    entered = True
    while d >= 0:
        nodes += 1
        if nodes > max_nodes:
            return -1
        if entered:
            entered = False
            # the node's bound, and its value when every undecided robot drives without charging
            for cc in range(n_ch):
                low = _INF
                for s in range(lo[cc], lo[cc + 1]):
                    if slots[d, s] < low:
                        low = slots[d, s]
                first[cc] = low if low > last[d] else last[d]
            bound = worst[d]
            close = worst[d]
            open_chain = False
            for r in range(n_r):
                p = pat[d, r]
                if p >= 0:
                    if nxt[d, r] >= n_int[r, p]:
                        continue
                    open_chain = True
                    k = nxt[d, r]
                    c = ch[r, p, k]
                    s0 = ready[d, r] if ready[d, r] > first[c] else first[c]
                    v = s0 + tail[r, p]
                    for kk in range(k, n_int[r, p]):
                        v += dur[r, p, kk]
                        if kk + 1 < n_int[r, p]:
                            v += gap_late[r, p, kk, 0]
                    if v > bound:
                        bound = v
                    continue
                reach = free_end[r]
                if free_end[r] > close:
                    close = free_end[r]
                for q in range(counts[r]):
                    c = ch[r, q, 0]
                    s0 = rel[r, q] if rel[r, q] > first[c] else first[c]
                    v = s0 - rel[r, q] + chain[r, q]
                    if v < reach:
                        reach = v
                if reach > bound:
                    bound = reach
            if not open_chain and close < best:
                best = close
            if bound >= best:
                d -= 1
                continue
            cur_r[d], cur_p[d] = 0, -1
        # advance the cursor to the next (robot, pattern) whose next interval is placed here
        r, p = cur_r[d], cur_p[d] + 1
        found = False
        while r < n_r:
            chosen = pat[d, r]
            if chosen >= 0:
                if p == 0 and nxt[d, r] < n_int[r, chosen]:
                    found = True
                    break
            elif p < counts[r]:
                found = True
                break
            r, p = r + 1, 0
        if not found:
            d -= 1
            continue
        cur_r[d], cur_p[d] = r, p
        q = pat[d, r] if pat[d, r] >= 0 else p
        if pat[d, r] < 0 and rel[r, q] + chain[r, q] >= free_end[r]:
            continue  # driving without charging is no slower and frees the chargers
        k = nxt[d, r] if pat[d, r] >= 0 else 0
        release = ready[d, r] if pat[d, r] >= 0 else rel[r, q]
        c = ch[r, q, k]
        slot = lo[c]
        for s in range(lo[c] + 1, lo[c + 1]):
            if slots[d, s] < slots[d, slot]:
                slot = s
        start = slots[d, slot] if slots[d, slot] > release else release
        if start < last[d]:
            continue  # nondecreasing starts
        end = start + dur[r, q, k]
        if end > gap_late[r, q, k, 1]:
            continue
        # the child
        slots[d + 1] = slots[d]
        slots[d + 1, slot] = end
        pat[d + 1] = pat[d]
        nxt[d + 1] = nxt[d]
        ready[d + 1] = ready[d]
        pat[d + 1, r] = q
        nxt[d + 1, r] = k + 1
        worst[d + 1] = worst[d]
        if k + 1 < n_int[r, q]:
            ready[d + 1, r] = end + gap_late[r, q, k, 0]
        else:
            fin = end + tail[r, q]
            if fin >= best:
                continue
            if fin > worst[d + 1]:
                worst[d + 1] = fin
        last[d + 1] = start
        d += 1
        entered = True
    return best


class ChainValue:
    """:func:`chain_value` for one compiled instance: its integer arrays read once, so that
    the early rush's hundreds of thousands of candidates pay only for their own patterns."""

    def __init__(self, compiled: CompiledInstance) -> None:
        self.compiled = compiled
        self.due = compiled.deadline[compiled.order_of].astype(np.int64)
        self.leg_time = compiled.leg_time.astype(np.int64)
        self.leg_net = compiled.leg_net().astype(np.int64)
        self.tnet = compiled.task_net().astype(np.int64)
        self.pick = compiled.pick_node.astype(np.int64)
        self.drop = compiled.drop_node.astype(np.int64)
        self.ttime = compiled.task_time.astype(np.int64)
        self.reserve = compiled.reserve.astype(np.int64)
        self.ch_node = compiled.charger_node.astype(np.int64)
        self.rate = compiled.charge_rate.astype(np.int64)
        self.caps = compiled.capacity.astype(np.int64)

    def __call__(
        self,
        assign: np.ndarray,
        stop: int,
        max_patterns: int = MAX_PATTERNS,
        max_nodes: int = MAX_NODES,
    ) -> int:
        """The value of ``assign`` capped at ``stop`` (:func:`chain_value`)."""
        compiled = self.compiled
        n_r = compiled.n_robots
        assign = np.asarray(assign)
        rows = []
        for r in range(n_r):
            got = robot_patterns(
                np.flatnonzero(assign == r).astype(np.int64),
                int(compiled.start_node[r]),
                int(compiled.e0[r]),
                int(compiled.e_max[r]),
                self.leg_time,
                self.leg_net,
                self.pick,
                self.drop,
                self.ttime,
                self.tnet,
                self.reserve,
                self.due,
                self.ch_node,
                self.rate,
                int(stop),
                int(max_patterns),
            )
            if got[0] < 0:
                return -1
            if got[0] == 0 and got[1] >= _INF:
                return int(stop)  # this robot has no schedule below stop
            rows.append(got)
        width = max(1, max(g[0] for g in rows))
        kmax = max(1, max(g[5].shape[1] for g in rows))
        counts = np.array([g[0] for g in rows], dtype=np.int64)
        free_end = np.array([g[1] for g in rows], dtype=np.int64)
        n_int = np.zeros((n_r, width), dtype=np.int64)
        rel = np.zeros((n_r, width), dtype=np.int64)
        tail = np.zeros((n_r, width), dtype=np.int64)
        dur = np.zeros((n_r, width, kmax), dtype=np.int64)
        ch = np.zeros((n_r, width, kmax), dtype=np.int64)
        gap_late = np.zeros((n_r, width, kmax, 2), dtype=np.int64)
        for r, (k, _, ni, re, ta, du, c, gl) in enumerate(rows):
            n_int[r, :k], rel[r, :k], tail[r, :k] = ni[:k], re[:k], ta[:k]
            w = du.shape[1]
            dur[r, :k, :w], ch[r, :k, :w], gap_late[r, :k, :w] = du[:k], c[:k], gl[:k]
        chain = tail.copy()
        for kk in range(kmax):
            chain += np.where(kk < n_int, dur[:, :, kk], 0)
            chain += np.where(kk + 1 < n_int, gap_late[:, :, kk, 0], 0)
        value = _bb(
            counts,
            free_end,
            n_int,
            rel,
            tail,
            dur,
            ch,
            gap_late,
            chain,
            self.caps,
            int(stop),
            int(max_nodes),
        )
        return int(value)


def chain_value(
    compiled: CompiledInstance,
    assign: np.ndarray,
    stop: int,
    max_patterns: int = MAX_PATTERNS,
    max_nodes: int = MAX_NODES,
) -> int:
    """Least makespan of ``assign`` with every constraint but Eq 17 (module docstring), capped
    at ``stop`` (a value ``>= stop`` means none below it); -1 when unknown (a limit hit).
    Many assignments of one instance: :class:`ChainValue`."""
    return ChainValue(compiled)(assign, stop, max_patterns, max_nodes)
