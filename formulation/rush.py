"""Partition enumeration with the early-rush relaxation (``sequence=fixed``, small M; issue 13).

Every assignment with makespan below the incumbent U is a partition (S_0..S_{N-1}) of the
tasks with ``max_r f_r(S_r) < U`` (f_r: the per-robot DP, charger capacity and Eq 17 relaxed,
:func:`formulation.bounds.subset_values`). :func:`candidates` lists all of them by a depth-first
search over robots, pruned by the min-max partition value of the tasks left over the robots
left (suffix tables of the DP partition bound), and gives each a lower bound

    max( max_r f_r(S_r), rush(S) ),

where ``rush`` is the **early-rush relaxation** of the chargers: a robot whose set cannot be
driven without charging makes its *first* charge before some position p of S_r; driving
S_r[0..p-1] directly it reaches a charger no earlier than ``rel_p`` with at most ``E_p`` mJ,
so (``charging=full``) that charge lasts at least ``d_p = ceil((e_max - E_p) / max rate)``, and
then it needs at least ``tail_p`` (the relaxed DP of S_r[p..] from a charger with a full
battery). The first charges of the robots share ``sum(capacity)`` slots (chargers pooled):
``rush(S)`` is the least ``max_i(start_i + d_i + tail_i)`` over the options of each robot and
the non-preemptive schedules of these intervals on that many identical slots with release
times. It is computed exactly by list scheduling every order of the intervals (each order
puts an interval on the slot that frees first): for identical slots and a regular objective,
sorting any schedule by start time and list-scheduling that order starts no interval later,
so the minimum over orders is the optimum. Any schedule of makespan T contains such
intervals (its real first charges are at least as long), so the value is a valid bound for the
partition.

:class:`RushEnumeration` is the plain-Python reference (tests compare against it);
:class:`CompiledRush` runs the same search in Numba under a node budget and is what
:mod:`formulation.lbbd` uses (measured at the N = 4 frontier, load 5: M = 12 in 0.2 s,
M = 14 in 0.8 s, M = 16 in 4-6 s and 75 M nodes, against 12-48 s in Python).

Decision (measured at the N = 4 frontier, M = 12, load 7-10): a CP-SAT master over the
enumerated routes with the same rush intervals on a cumulative did not decide ``T = 7629`` in
20 s, and even without the intervals CP-SAT did not refute ``T = 6926`` (the DP partition
bound minus one) in 20 s: the exact cover has no useful LP (the flow and column LPs stop at
5216-6927). Explicit enumeration with the DP tables is exact and fast at this size; it
is used up to :data:`RUSH_MAX_TASKS` tasks and ``RUSH_MAX_ROBOTS`` robots.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance
from easdst.decoder.charging_dp import _NO_LIMIT, MODE_FULL, RobotDP, _dp
from easdst.result import Variant

#: Enumeration up to this many tasks (2^M subset tables per robot, 3^M partial partitions).
#: Measured at the N = 4 frontier, load 5-6: M = 16 enumerates in 6 s; at M = 18 the tables
#: and first-charge options alone overran a 60 s limit by 19 s (not node-budgeted).
RUSH_MAX_TASKS = 16
#: And this many robots (the rush tries every order of the charging robots' intervals, so a
#: node costs up to N! list schedules and the node budget, measured at N = 4, does not hold
#: above: a paper-c instance with N = 6, M = 16 ran 87 s on a 20 s limit with the rush and
#: 18 s without it, measured 2026-12-17 at load 4).
RUSH_MAX_ROBOTS = 4
_INF = np.int64(2**62)


@njit(cache=True)
def _suffix_tables(f: np.ndarray) -> np.ndarray:
    """``g[k, mask]``: min over partitions of ``mask`` among robots k..N-1 of the max f."""
    n_r, n_sub = f.shape
    g = np.full((n_r + 1, n_sub), _INF, dtype=np.int64)
    g[n_r, 0] = 0
    for k in range(n_r - 1, -1, -1):
        for mask in range(n_sub):
            sub = mask
            best = _INF
            while True:
                a = f[k, sub]
                b = g[k + 1, mask ^ sub]
                v = a if a > b else b
                if v < best:
                    best = v
                if sub == 0:
                    break
                sub = (sub - 1) & mask
            g[k, mask] = best
    return g


@njit(cache=True)
def _rush_value(
    n_opt: np.ndarray, rel: np.ndarray, dur: np.ndarray, tail: np.ndarray, cap: int, stop: int
) -> int:
    """Least max(start + dur + tail) of one interval per row on ``cap`` slots (docstring).

    Row i has ``n_opt[i]`` options (columns of rel, dur, tail). Returns ``stop`` as soon as it
    is clear the value is >= ``stop``.
    """
    n = len(n_opt)
    if n == 0:
        return 0
    best = 2**62
    choice = np.zeros(n, dtype=np.int64)
    perm = np.arange(n)
    free = np.zeros(cap, dtype=np.int64)
    while True:
        # every order of the n intervals (Heap's algorithm, iterative)
        c = np.zeros(n, dtype=np.int64)
        order = perm.copy()
        i = 0
        first = True
        while True:
            if first:
                first = False
            else:
                while i < n and c[i] >= i:
                    c[i] = 0
                    i += 1
                if i >= n:
                    break
                if i % 2 == 0:
                    order[0], order[i] = order[i], order[0]
                else:
                    order[c[i]], order[i] = order[i], order[c[i]]
                c[i] += 1
                i = 0
            free[:] = 0
            worst = 0
            for q in range(n):
                row = order[q]
                o = choice[row]
                slot = 0
                for s in range(1, cap):
                    if free[s] < free[slot]:
                        slot = s
                start = free[slot] if free[slot] > rel[row, o] else rel[row, o]
                free[slot] = start + dur[row, o]
                v = free[slot] + tail[row, o]
                if v > worst:
                    worst = v
                if worst >= best:
                    break
            if worst < best:
                best = worst
                if best <= 0:
                    return best
        # next combination of options
        k = 0
        while k < n:
            choice[k] += 1
            if choice[k] < n_opt[k]:
                break
            choice[k] = 0
            k += 1
        if k == n:
            break
    return best if best < stop else stop


@dataclass
class Candidate:
    """A partition that may hold a schedule below the incumbent, with its lower bound."""

    value: int
    assign: np.ndarray


class RushEnumeration:
    """Subset tables, first-charge options, and the candidate partitions (module docstring)."""

    def __init__(self, compiled: CompiledInstance, variant: Variant) -> None:
        from formulation.bounds import subset_values

        self.compiled, self.variant = compiled, variant
        #: robots in order of initial charge (the ones that must charge first are searched
        #: first, so the partial rush bound prunes early); f and g rows follow this order
        self.order = [int(r) for r in np.argsort(compiled.e0, kind="stable")]
        self.f = np.ascontiguousarray(subset_values(compiled, variant)[self.order])
        self.g = _suffix_tables(self.f)
        self.mono = RobotDP(compiled, variant, monotone=True)
        self.rush = variant.aware and variant.charging == "full" and compiled.n_chargers > 0
        self._options: dict[tuple[int, int], tuple[list[tuple[int, int, int]], bool]] = {}
        self._free: dict[tuple[int, int], bool] = {}
        self.stats = {"partitions": 0, "rush_cut": 0}

    def partition_bound(self) -> int:
        return int(self.g[0, (1 << self.compiled.n_tasks) - 1])

    # ------------------------------------------------------------------ first charges
    def options(self, r: int, mask: int) -> tuple[list[tuple[int, int, int]], bool]:
        """(release, duration, tail) per first-charge position, and whether none is needed."""
        key = (r, mask)
        if key not in self._options:
            tasks = tuple(j for j in range(self.compiled.n_tasks) if mask >> j & 1)
            self._options[key] = self._first_charge(r, tasks) if tasks else ([], True)
        return self._options[key]

    def free(self, r: int, mask: int) -> bool:
        """True when robot r can drive the tasks of ``mask`` without charging (relaxed data)."""
        key = (r, mask)
        if key not in self._free:
            d, compiled = self.mono, self.compiled
            e, node, t = int(compiled.e0[r]), int(compiled.start_node[r]), 0
            ok = True
            for j in range(compiled.n_tasks):
                if mask >> j & 1:
                    pick = int(d.pick[j])
                    e -= int(d.leg_net[node, pick]) + int(d.tnet[j])
                    t += int(d.leg_time[node, pick]) + int(d.ttime[j])
                    if e < int(d.reserve[j]) or t > int(d.due[j]):
                        ok = False
                        break
                    node = int(d.drop[j])
            self._free[key] = ok
        return self._free[key]

    def _tail(self, tasks: tuple[int, ...], emax: int) -> int | None:
        d = self.mono
        seq = np.asarray(tasks, dtype=np.int64)
        out = np.zeros((len(seq), 4), dtype=np.int64)
        end = _dp(
            seq,
            int(d.ch_node[0]),
            emax,
            emax,
            d.leg_time,
            d.leg_net,
            d.pick,
            d.drop,
            d.ttime,
            d.tnet,
            d.reserve,
            d.due,
            np.zeros(len(seq), np.int64),
            d.ch_node,
            d.ch_rate,
            d.ch_cap,
            d._empty,
            d._empty,
            d._no_book_ptr,
            MODE_FULL,
            _NO_LIMIT,
            out,
        )
        return None if end < 0 else int(end)

    def _first_charge(
        self, r: int, tasks: tuple[int, ...]
    ) -> tuple[list[tuple[int, int, int]], bool]:
        d, compiled = self.mono, self.compiled
        cn, rate = int(d.ch_node[0]), int(d.ch_rate[0])
        emax = int(compiled.e_max[r])
        t, e, node = 0, int(compiled.e0[r]), int(compiled.start_node[r])
        options: list[tuple[int, int, int]] = []
        for p, j in enumerate(tasks):
            e_arr = e - int(d.leg_net[node, cn])
            if e_arr >= 0:
                tail = self._tail(tasks[p:], emax)
                if tail is not None:
                    dur = max(0, -(-(emax - e_arr) // rate))
                    options.append((t + int(d.leg_time[node, cn]), dur, tail))
            pick = int(d.pick[j])
            e -= int(d.leg_net[node, pick]) + int(d.tnet[j])
            t += int(d.leg_time[node, pick]) + int(d.ttime[j])
            if e < int(d.reserve[j]) or t > int(d.due[j]):
                return _pareto(options), False
            node = int(d.drop[j])
        return _pareto(options), True

    def rush_value(self, masks: list[int], stop: int) -> int:
        """The early-rush bound of the first ``len(masks)`` robots of :attr:`order` (a bound
        for every completion of the partition: more intervals only raise it), capped."""
        charging = [k for k, mask in enumerate(masks) if not self.free(self.order[k], mask)]
        cap = int(self.compiled.capacity.sum())
        if len(charging) <= cap:
            return 0  # each robot alone: already in its DP value f (it charges in its DP)
        rows = []
        for k in charging:
            opts, _ = self.options(self.order[k], masks[k])
            if not opts:
                return stop
            rows.append(opts)
        k = max(len(o) for o in rows)
        n_opt = np.array([len(o) for o in rows], dtype=np.int64)
        arr = np.zeros((3, len(rows), k), dtype=np.int64)
        for i, opts in enumerate(rows):
            arr[:, i, : len(opts)] = np.array(opts, dtype=np.int64).T
        return int(_rush_value(n_opt, arr[0], arr[1], arr[2], cap, stop))

    # ------------------------------------------------------------------ enumeration
    def candidates(self, upper: int, deadline: float) -> list[Candidate] | None:
        """Every partition with bound < ``upper``, sorted by bound (None: out of time)."""
        n_r, m = self.compiled.n_robots, self.compiled.n_tasks
        f, g = self.f, self.g
        out: list[Candidate] = []
        masks = [0] * n_r
        valid = [np.flatnonzero(f[k] < upper).astype(np.int64) for k in range(n_r)]

        def visit(k: int, rest: int, high: int) -> bool:
            if time.perf_counter() > deadline:
                return False
            if k == n_r - 1:
                value = max(high, int(f[k, rest]))
                if value >= upper:
                    return True
                masks[k] = rest
                self.stats["partitions"] += 1
                if self.rush:
                    value = max(value, self.rush_value(masks, upper))
                if value < upper:
                    assign = np.empty(m, dtype=np.int64)
                    for kk, mk in enumerate(masks):
                        for j in range(m):
                            if mk >> j & 1:
                                assign[j] = self.order[kk]
                    out.append(Candidate(value, assign))
                else:
                    self.stats["rush_cut"] += 1
                return True
            subs = valid[k][(valid[k] & ~rest) == 0]
            subs = subs[g[k + 1, rest ^ subs] < upper]
            for sub in subs.tolist():
                masks[k] = sub
                # a robot that need not charge adds no interval: the parent's value holds
                charges = self.rush and not self.free(self.order[k], sub)
                if charges and self.rush_value(masks[: k + 1], upper) >= upper:
                    self.stats["rush_cut"] += 1
                elif not visit(k + 1, rest ^ sub, max(high, int(f[k, sub]))):
                    return False
            return True

        if not visit(0, (1 << m) - 1, 0):
            return None
        out.sort(key=lambda c: c.value)
        return out


class CompiledRush(RushEnumeration):
    """The same enumeration as :meth:`RushEnumeration.candidates`, compiled (Numba)."""

    def search(self, upper: int, max_nodes: int, max_out: int = 200_000) -> list[Candidate] | None:
        """Every partition with bound < ``upper``, sorted (None: ``max_nodes`` exhausted)."""
        compiled, d = self.compiled, self.mono
        n_r, m = compiled.n_robots, compiled.n_tasks
        free = np.zeros((n_r, 1 << m), dtype=np.bool_)
        where = np.full((n_r, 1 << m), -1, dtype=np.int64)
        rows = []
        for k, r in enumerate(self.order):
            free[k] = _free_row(
                m,
                int(compiled.start_node[r]),
                int(compiled.e0[r]),
                d.leg_time,
                d.leg_net,
                d.pick,
                d.drop,
                d.ttime,
                d.tnet,
                d.reserve,
                d.due,
            )
            masks = np.flatnonzero((self.f[k] < upper) & ~free[k]).astype(np.int64)
            where[k, masks] = np.arange(len(masks))
            if self.rush and len(masks):
                rows.append(
                    _options_rows(
                        masks,
                        m,
                        int(compiled.start_node[r]),
                        int(compiled.e0[r]),
                        int(compiled.e_max[r]),
                        d.leg_time,
                        d.leg_net,
                        d.pick,
                        d.drop,
                        d.ttime,
                        d.tnet,
                        d.reserve,
                        d.due,
                        d.ch_node,
                        d.ch_rate,
                        d.ch_cap,
                    )
                )
            else:
                rows.append((np.zeros(0, np.int64), np.zeros((0, max(m, 1), 3), np.int64)))
        width = max(1, max(len(c) for c, _ in rows))
        counts = np.zeros((n_r, width), dtype=np.int64)
        opts = np.zeros((n_r, width, max(m, 1), 3), dtype=np.int64)
        for k, (c, o) in enumerate(rows):
            counts[k, : len(c)] = c
            opts[k, : len(c)] = o
        out_masks, out_val, n_out, nodes, complete = _search(
            self.f,
            self.g,
            free,
            where,
            counts,
            opts,
            int(compiled.capacity.sum()),
            int(upper),
            bool(self.rush),
            max_out,
            max_nodes,
        )
        self.stats["partitions"] = int(n_out)
        self.stats["nodes"] = int(nodes)
        if not complete:
            return None
        out = []
        for q in np.argsort(out_val[:n_out], kind="stable"):
            assign = np.empty(m, dtype=np.int64)
            for k, mk in enumerate(out_masks[q]):
                for j in range(m):
                    if int(mk) >> j & 1:
                        assign[j] = self.order[k]
            out.append(Candidate(int(out_val[q]), assign))
        return out


def _pareto(options: list[tuple[int, int, int]]) -> list[tuple[int, int, int]]:
    """Drop options no better than another in release, duration and tail."""
    keep: list[tuple[int, int, int]] = []
    for a in options:
        dominated = any(b != a and all(x <= y for x, y in zip(b, a, strict=True)) for b in options)
        if not dominated and a not in keep:
            keep.append(a)
    return keep


# ---------------------------------------------------------------------- compiled search
@njit(cache=True)
def _free_row(
    m: int,
    start: int,
    e0: int,
    lt: np.ndarray,
    ln: np.ndarray,
    pick: np.ndarray,
    drop: np.ndarray,
    ttime: np.ndarray,
    tnet: np.ndarray,
    reserve: np.ndarray,
    due: np.ndarray,
) -> np.ndarray:
    """Per subset: True when the robot drives it without charging (relaxed data)."""
    out = np.zeros(1 << m, dtype=np.bool_)
    for mask in range(1 << m):
        e, node, t, ok = e0, start, 0, True
        for j in range(m):
            if mask >> j & 1:
                pk = pick[j]
                e -= ln[node, pk] + tnet[j]
                t += lt[node, pk] + ttime[j]
                if e < reserve[j] or t > due[j]:
                    ok = False
                    break
                node = drop[j]
        out[mask] = ok
    return out


@njit(cache=True)
def _options_rows(
    masks: np.ndarray,
    m: int,
    start: int,
    e0: int,
    emax: int,
    lt: np.ndarray,
    ln: np.ndarray,
    pick: np.ndarray,
    drop: np.ndarray,
    ttime: np.ndarray,
    tnet: np.ndarray,
    reserve: np.ndarray,
    due: np.ndarray,
    ch_node: np.ndarray,
    ch_rate: np.ndarray,
    ch_cap: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """First-charge options of each mask: (count per mask, options[mask, position, 3])."""
    cn, rate = ch_node[0], ch_rate[0]
    counts = np.zeros(len(masks), dtype=np.int64)
    opts = np.zeros((len(masks), m, 3), dtype=np.int64)
    empty = np.zeros(0, dtype=np.int64)
    ptr = np.zeros(len(ch_node) + 1, dtype=np.int64)
    seq = np.empty(m, dtype=np.int64)
    out = np.zeros((m, 4), dtype=np.int64)
    for q in range(len(masks)):
        n_seq = 0
        for j in range(m):
            if masks[q] >> j & 1:
                seq[n_seq] = j
                n_seq += 1
        t, e, node, n = 0, e0, start, 0
        for p in range(n_seq):
            j = seq[p]
            e_arr = e - ln[node, cn]
            if e_arr >= 0:
                tail = _dp(
                    seq[p:n_seq].copy(),
                    cn,
                    emax,
                    emax,
                    lt,
                    ln,
                    pick,
                    drop,
                    ttime,
                    tnet,
                    reserve,
                    due,
                    np.zeros(n_seq - p, dtype=np.int64),
                    ch_node,
                    ch_rate,
                    ch_cap,
                    empty,
                    empty,
                    ptr,
                    MODE_FULL,
                    _NO_LIMIT,
                    out[: n_seq - p],
                )
                if tail >= 0:
                    dur = (emax - e_arr + rate - 1) // rate
                    opts[q, n, 0] = t + lt[node, cn]
                    opts[q, n, 1] = dur if dur > 0 else 0
                    opts[q, n, 2] = tail
                    n += 1
            pk = pick[j]
            e -= ln[node, pk] + tnet[j]
            t += lt[node, pk] + ttime[j]
            if e < reserve[j] or t > due[j]:
                break
            node = drop[j]
        counts[q] = n
    return counts, opts


@njit(cache=True)
def _partial_rush(
    level: int,
    masks: np.ndarray,
    free: np.ndarray,
    where: np.ndarray,
    counts: np.ndarray,
    opts: np.ndarray,
    cap: int,
    stop: int,
) -> int:
    """Early-rush bound of robots 0..level (search order), capped at ``stop``."""
    n_c = 0
    for k in range(level + 1):
        if not free[k, masks[k]]:
            n_c += 1
    if n_c <= cap:
        return 0
    kmax = opts.shape[2]
    n_opt = np.zeros(n_c, dtype=np.int64)
    rel = np.zeros((n_c, kmax), dtype=np.int64)
    dur = np.zeros((n_c, kmax), dtype=np.int64)
    tail = np.zeros((n_c, kmax), dtype=np.int64)
    i = 0
    for k in range(level + 1):
        if free[k, masks[k]]:
            continue
        w = where[k, masks[k]]
        if w < 0 or counts[k, w] == 0:
            return stop
        n_opt[i] = counts[k, w]
        for o in range(counts[k, w]):
            rel[i, o] = opts[k, w, o, 0]
            dur[i, o] = opts[k, w, o, 1]
            tail[i, o] = opts[k, w, o, 2]
        i += 1
    return _rush_value(n_opt, rel, dur, tail, cap, stop)


@njit(cache=True)
def _search(
    f: np.ndarray,
    g: np.ndarray,
    free: np.ndarray,
    where: np.ndarray,
    counts: np.ndarray,
    opts: np.ndarray,
    cap: int,
    upper: int,
    use_rush: bool,
    max_out: int,
    max_nodes: int,
) -> tuple[np.ndarray, np.ndarray, int, int, bool]:
    """Depth-first search of the partitions below ``upper`` (see :meth:`candidates`).

    Returns (masks per candidate, bound per candidate, count, nodes visited, complete).
    """
    n_r, n_sub = f.shape
    out_masks = np.zeros((max_out, n_r), dtype=np.int64)
    out_val = np.zeros(max_out, dtype=np.int64)
    n_out = 0
    rest = np.zeros(n_r + 1, dtype=np.int64)
    high = np.zeros(n_r + 1, dtype=np.int64)
    cur = np.zeros(n_r, dtype=np.int64)
    first = np.zeros(n_r, dtype=np.bool_)
    masks = np.zeros(n_r, dtype=np.int64)
    rest[0] = n_sub - 1
    first[0] = True
    level = 0
    nodes = 0
    while level >= 0:
        nodes += 1
        if nodes > max_nodes:
            return out_masks, out_val, n_out, nodes, False
        if level == n_r - 1:
            s = rest[level]
            v = max(high[level], f[level, s])
            if v < upper:
                masks[level] = s
                if use_rush:
                    rv = _partial_rush(level, masks, free, where, counts, opts, cap, upper)
                    v = max(v, rv)
                if v < upper:
                    if n_out >= max_out:
                        return out_masks, out_val, n_out, nodes, False
                    out_masks[n_out] = masks
                    out_val[n_out] = v
                    n_out += 1
            level -= 1
            continue
        if first[level]:
            s = rest[level]
            first[level] = False
        elif cur[level] == 0:
            level -= 1
            continue
        else:
            s = (cur[level] - 1) & rest[level]
        cur[level] = s
        a = f[level, s]
        if a >= upper or g[level + 1, rest[level] ^ s] >= upper:
            continue
        masks[level] = s
        charges = use_rush and not free[level, s]
        if charges and _partial_rush(level, masks, free, where, counts, opts, cap, upper) >= upper:
            continue
        rest[level + 1] = rest[level] ^ s
        high[level + 1] = max(high[level], a)
        first[level + 1] = True
        level += 1
    return out_masks, out_val, n_out, nodes, True
