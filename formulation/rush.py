"""Partition enumeration with the early-rush relaxation (``sequence=fixed``, small M; issue 13).

Every assignment with makespan below the incumbent U is a partition (S_0..S_{N-1}) of the
tasks with ``max_r f_r(S_r) < U`` (f_r: the per-robot DP, charger capacity and Eq 17 relaxed,
:func:`formulation.bounds.subset_values`). :func:`candidates` lists all of them by a depth-first
search over robots, pruned by the min-max partition value of the tasks left over the robots
left (suffix tables of the DP partition bound), and gives each a lower bound

    max( max_r f_r(S_r), rush(S) ),

where ``rush`` is the **early-rush relaxation** of the chargers: a robot whose set cannot be
driven without charging makes its *first* charge at some charger c before some position p of
S_r; driving S_r[0..p-1] directly (closed legs) it reaches c no earlier than ``rel`` with at
most ``E`` mJ, so (``charging=full``) that charge lasts at least
``dur = ceil((e_max - E) / rate_c)``, and then it needs at least ``tail`` (the relaxed DP of
S_r[p..] from c with a full battery) and must end the charge by ``late`` (each later task's
deadline minus the direct drive from c to its end). The first charges occupy the
``capacity[c]`` slots of their charger: ``rush(S)`` is the least ``max_i(start_i + dur_i +
tail_i)`` over the options (p, c) of each robot and the non-preemptive schedules of these
intervals on the chargers' identical slots with release times and latest ends. For identical
slots and a regular objective, sorting any schedule by start time and list-scheduling that
order (each interval on the slot of its charger that frees first) starts no interval later;
repeating this from an optimal schedule ends at an order whose list schedule starts in
nondecreasing order. :func:`_rush_bb` is a branch and bound over such orders (a child never
starts before its parent; a node is cut by its value or by the least value an unplaced robot
can still reach), exact, and tested against every order of every option on small rows. Any
schedule of makespan T contains such intervals (its real first charges are at least as
long), so the value is a valid bound for the partition.

History: until 2026-12-17 the rush pooled the chargers (``sum(capacity)`` slots at the
nearest charger), had no latest ends, and tried every order of every option combination
(N! products per node), which limited it to N <= 4. Measured on paper-c N = 6, M = 16,
seed 0 (the study's best assignment): pooled 5100, per charger with latest ends 5203, its
lbbd schedule 5312.

:class:`RushEnumeration` is the plain-Python reference (tests compare against it);
:class:`CompiledRush` runs the same search in Numba under a node budget and a clock read in
object mode, and is what :mod:`formulation.lbbd` uses (measured at the N = 4 frontier, load
5: M = 12 in 0.2 s, M = 14 in 0.8 s, M = 16 in 4-6 s and 75 M nodes, against 12-48 s in
Python; paper-c N = 6, M = 16, seed 0, load 5-8: 58 s below 5000, 194 s and 1.8e9 nodes
below 5146).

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
from numba import njit, objmode

from easdst.compiled import CompiledInstance
from easdst.decoder.charging_dp import _NO_LIMIT, MODE_FULL, RobotDP, _dp
from easdst.result import Variant

#: Enumeration up to this many tasks (2^M subset tables per robot, 3^M partial partitions).
#: Measured at the N = 4 frontier, load 5-6: M = 16 enumerates in 6 s; at M = 18 the tables
#: and first-charge options alone overran a 60 s limit by 19 s (not node-budgeted).
RUSH_MAX_TASKS = 16
#: And this many robots (the issue's Scenario C sizes; the 2^M tables grow with N, and the
#: old every-order rush ran 87 s on a 20 s limit at N = 6, M = 16 before the branch and bound
#: and the clock checks, measured 2026-12-17 at load 4).
RUSH_MAX_ROBOTS = 6
_INF = np.int64(2**62)
#: The compiled search reads the clock every this many nodes (about 10-100 ms).
_CLOCK_EVERY = 1 << 20
#: A first-charge option: (release, duration, tail, latest end, charger).
Option = tuple[int, int, int, int, int]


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
    """Least max(start + dur + tail) of one interval per row on ``cap`` pooled slots.

    Row i has ``n_opt[i]`` options (columns of rel, dur, tail); no deadlines, one charger
    (:func:`_rush_bb` with those). Returns ``stop`` as soon as the value is >= ``stop``.
    """
    late = np.full(rel.shape, _INF, dtype=np.int64)
    chg = np.zeros(rel.shape, dtype=np.int64)
    caps = np.full(1, cap, dtype=np.int64)
    work = np.zeros(1, dtype=np.int64)
    return _rush_bb(n_opt, rel, dur, tail, late, chg, caps, stop, -1, work)


@njit(cache=True)
def _rush_bb(
    n_opt: np.ndarray,
    rel: np.ndarray,
    dur: np.ndarray,
    tail: np.ndarray,
    late: np.ndarray,
    chg: np.ndarray,
    caps: np.ndarray,
    stop: int,
    floor: int,
    work: np.ndarray,
) -> int:
    """Least max(start + dur + tail) of one interval per row (module docstring, the rush).

    Option o of row i is an interval released at ``rel[i, o]`` of length ``dur[i, o]`` that
    must end by ``late[i, o]``, on one of the ``caps[chg[i, o]]`` slots of its charger, followed
    by ``tail[i, o]``. Returns ``stop`` as soon as the value is clearly >= ``stop`` (and when
    no schedule meets the deadlines), and some value <= ``floor`` as soon as one is found
    (the caller's bound is at least ``floor`` anyway). Adds its steps to ``work[0]``.

    Branch and bound over list-scheduling orders: a node is a prefix of (row, option) pairs,
    each put on the slot of its charger that frees first; a child must not start before its
    parent (some optimal order has nondecreasing starts: list-scheduling a schedule's
    start-sorted order starts no interval later, so repeating it from an optimal schedule
    reaches an order whose list schedule is sorted), and a node is cut when its value, or the
    least value an unplaced row can still reach, is >= the best found.
    """
    n = len(n_opt)
    if n == 0:
        return 0
    for i in range(n):
        if n_opt[i] == 0:
            return stop
    n_ch = len(caps)
    lo = np.zeros(n_ch + 1, dtype=np.int64)  # slots lo[c]..lo[c+1]-1 belong to charger c
    for c in range(n_ch):
        lo[c + 1] = lo[c] + caps[c]
    n_slot = lo[n_ch]
    best = stop
    free = np.zeros((n + 1, max(n_slot, 1)), dtype=np.int64)  # slot free times per depth
    worst = np.zeros(n + 1, dtype=np.int64)  # max(end + tail) of the prefix per depth
    last = np.zeros(n + 1, dtype=np.int64)  # start of the prefix's last interval
    row_at = np.full(n + 1, -1, dtype=np.int64)  # branch cursor per depth: row, option
    opt_at = np.zeros(n + 1, dtype=np.int64)
    placed = np.zeros(n, dtype=np.bool_)
    first = np.zeros(n_ch, dtype=np.int64)
    d = 0
    while d >= 0:
        work[0] += 1
        # advance the cursor of depth d to its next (row, option)
        i, o = row_at[d], opt_at[d] + 1
        if i < 0:
            i, o = 0, 0
        else:
            placed[i] = False
            if o >= n_opt[i]:
                i, o = i + 1, 0
        while i < n and placed[i]:
            i += 1
        if i >= n:
            row_at[d] = -1
            d -= 1
            continue
        row_at[d], opt_at[d] = i, o
        c = chg[i, o]
        if caps[c] == 0:
            continue
        slot = lo[c]
        for s in range(lo[c] + 1, lo[c + 1]):
            if free[d, s] < free[d, slot]:
                slot = s
        start = free[d, slot] if free[d, slot] > rel[i, o] else rel[i, o]
        if start < last[d]:
            continue  # nondecreasing starts (docstring)
        end = start + dur[i, o]
        if end > late[i, o]:
            continue
        value = end + tail[i, o]
        if value < worst[d]:
            value = worst[d]
        if value >= best:
            continue
        if d + 1 == n:
            best = value
            if best <= floor:
                return best
            continue
        # child state, and the least value every unplaced row can still reach
        for s in range(n_slot):
            free[d + 1, s] = free[d, s]
        free[d + 1, slot] = end
        for cc in range(n_ch):
            low = _INF
            for s in range(lo[cc], lo[cc + 1]):
                if free[d + 1, s] < low:
                    low = free[d + 1, s]
            first[cc] = low if low > start else start
        placed[i] = True
        cut = False
        for j in range(n):
            if placed[j]:
                continue
            reach = best
            for oo in range(n_opt[j]):
                cc = chg[j, oo]
                s0 = first[cc] if first[cc] > rel[j, oo] else rel[j, oo]
                if s0 + dur[j, oo] > late[j, oo]:
                    continue
                v = s0 + dur[j, oo] + tail[j, oo]
                if v < reach:
                    reach = v
            if reach >= best:
                cut = True
                break
        if cut:
            continue  # placed[i] is reset when the cursor moves on
        worst[d + 1] = value
        last[d + 1] = start
        row_at[d + 1] = -1
        d += 1
    return best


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
        self._options: dict[tuple[int, int], tuple[list[Option], bool]] = {}
        self._free: dict[tuple[int, int], bool] = {}
        self.stats = {"partitions": 0, "rush_cut": 0}

    def partition_bound(self) -> int:
        return int(self.g[0, (1 << self.compiled.n_tasks) - 1])

    # ------------------------------------------------------------------ first charges
    def options(self, r: int, mask: int) -> tuple[list[Option], bool]:
        """(release, duration, tail, latest end, charger) per first-charge position and
        charger, and whether none is needed."""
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

    def _tail(self, tasks: tuple[int, ...], node: int, emax: int) -> int | None:
        d = self.mono
        seq = np.asarray(tasks, dtype=np.int64)
        out = np.zeros((len(seq), 4), dtype=np.int64)
        end = _dp(
            seq,
            node,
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

    def _late(self, tasks: tuple[int, ...], node: int) -> int:
        """Latest end of a charge at ``node`` that lets every task after it meet its deadline
        (closed legs, no further charge: each completion is at least that far from the end)."""
        d, t, late = self.mono, 0, int(_INF)
        for j in tasks:
            t += int(d.leg_time[node, int(d.pick[j])]) + int(d.ttime[j])
            late = min(late, int(d.due[j]) - t)
            node = int(d.drop[j])
        return late

    def _first_charge(self, r: int, tasks: tuple[int, ...]) -> tuple[list[Option], bool]:
        d, compiled = self.mono, self.compiled
        emax = int(compiled.e_max[r])
        t, e, node = 0, int(compiled.e0[r]), int(compiled.start_node[r])
        options: list[Option] = []
        for p, j in enumerate(tasks):
            for c in range(compiled.n_chargers):
                cn, rate = int(compiled.charger_node[c]), int(compiled.charge_rate[c])
                e_arr = e - int(d.leg_net[node, cn])
                if e_arr < 0:
                    continue
                tail = self._tail(tasks[p:], cn, emax)
                if tail is not None:
                    dur = max(0, -(-(emax - e_arr) // rate))
                    rel = t + int(d.leg_time[node, cn])
                    options.append((rel, dur, tail, self._late(tasks[p:], cn), c))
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
        caps = self.compiled.capacity.astype(np.int64)
        if len(charging) <= int(caps.min()):
            return 0  # each robot has a free slot at every charger: its DP value f covers it
        rows = []
        for k in charging:
            opts, _ = self.options(self.order[k], masks[k])
            if not opts:
                return stop
            rows.append(opts)
        k = max(len(o) for o in rows)
        n_opt = np.array([len(o) for o in rows], dtype=np.int64)
        arr = np.zeros((5, len(rows), k), dtype=np.int64)
        for i, opts in enumerate(rows):
            arr[:, i, : len(opts)] = np.array(opts, dtype=np.int64).T
        work = np.zeros(1, dtype=np.int64)
        return int(_rush_bb(n_opt, arr[0], arr[1], arr[2], arr[3], arr[4], caps, stop, -1, work))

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

    def search(
        self, upper: int, max_nodes: int, max_out: int = 200_000, deadline: float = float("inf")
    ) -> list[Candidate] | None:
        """Every partition with bound < ``upper``, sorted (None: ``max_nodes`` exhausted, or
        ``time.perf_counter()`` passed ``deadline``)."""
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
                        compiled.charger_node.astype(np.int64),
                        compiled.charge_rate.astype(np.int64),
                    )
                )
            else:
                rows.append((np.zeros(0, np.int64), np.zeros((0, 1, 5), np.int64)))
        width = max(1, max(len(c) for c, _ in rows))
        counts = np.zeros((n_r, width), dtype=np.int64)
        depth = max(1, max(o.shape[1] for _, o in rows))
        opts = np.zeros((n_r, width, depth, 5), dtype=np.int64)
        for k, (c, o) in enumerate(rows):
            counts[k, : len(c)] = c
            opts[k, : len(c), : o.shape[1]] = o
        out_masks, out_val, n_out, nodes, complete = _search(
            self.f,
            self.g,
            free,
            where,
            counts,
            opts,
            compiled.capacity.astype(np.int64),
            int(upper),
            bool(self.rush),
            max_out,
            max_nodes,
            float(deadline),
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


def _dominates(b: Option, a: Option) -> bool:
    """Option b is no worse than a: the same charger, no later release, no longer charge, no
    longer tail, no earlier latest end."""
    return b[4] == a[4] and b[0] <= a[0] and b[1] <= a[1] and b[2] <= a[2] and b[3] >= a[3]


def _pareto(options: list[Option]) -> list[Option]:
    """Drop options another one dominates (the rush value is unchanged)."""
    keep: list[Option] = []
    for a in options:
        dominated = any(b != a and _dominates(b, a) for b in options)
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
    real_node: np.ndarray,
    real_rate: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """First-charge options of each mask, as :meth:`RushEnumeration._first_charge`: (count
    per mask, options[mask, k, 5] = release, duration, tail, latest end, charger).

    ``ch_*`` are the relaxed DP's (virtual) charger for the charges after the first one,
    ``real_*`` the chargers where the first one is made."""
    n_ch = len(real_node)
    counts = np.zeros(len(masks), dtype=np.int64)
    opts = np.zeros((len(masks), max(m * n_ch, 1), 5), dtype=np.int64)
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
            for c in range(n_ch):
                cn, rate = real_node[c], real_rate[c]
                e_arr = e - ln[node, cn]
                if e_arr < 0:
                    continue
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
                if tail < 0:
                    continue
                dur = (emax - e_arr + rate - 1) // rate
                late, tt, at = _INF, 0, cn
                for pp in range(p, n_seq):
                    jj = seq[pp]
                    tt += lt[at, pick[jj]] + ttime[jj]
                    if due[jj] - tt < late:
                        late = due[jj] - tt
                    at = drop[jj]
                opts[q, n, 0] = t + lt[node, cn]
                opts[q, n, 1] = dur if dur > 0 else 0
                opts[q, n, 2] = tail
                opts[q, n, 3] = late
                opts[q, n, 4] = c
                n += 1
            pk = pick[j]
            e -= ln[node, pk] + tnet[j]
            t += lt[node, pk] + ttime[j]
            if e < reserve[j] or t > due[j]:
                break
            node = drop[j]
        counts[q] = _pareto_rows(opts[q], n)
    return counts, opts


@njit(cache=True)
def _pareto_rows(rows: np.ndarray, n: int) -> int:
    """Keep the first ``n`` rows (an :data:`Option` each) that no other row dominates, in
    place (ties: the first copy); returns how many (as :func:`_pareto`: the same rush value)."""
    keep = np.ones(n, dtype=np.bool_)
    for a in range(n):
        for b in range(n):
            if b == a or not keep[b] or rows[b, 4] != rows[a, 4]:
                continue
            le = rows[b, 0] <= rows[a, 0] and rows[b, 1] <= rows[a, 1] and rows[b, 2] <= rows[a, 2]
            le = le and rows[b, 3] >= rows[a, 3]
            eq = rows[b, 0] == rows[a, 0] and rows[b, 1] == rows[a, 1] and rows[b, 2] == rows[a, 2]
            eq = eq and rows[b, 3] == rows[a, 3]
            if le and (not eq or b < a):
                keep[a] = False
                break
    k = 0
    for a in range(n):
        if keep[a]:
            for f in range(5):
                rows[k, f] = rows[a, f]
            k += 1
    return k


@njit(cache=True)
def _partial_rush(
    level: int,
    masks: np.ndarray,
    free: np.ndarray,
    where: np.ndarray,
    counts: np.ndarray,
    opts: np.ndarray,
    caps: np.ndarray,
    stop: int,
    floor: int,
    work: np.ndarray,
) -> int:
    """Early-rush bound of robots 0..level (search order), capped at ``stop``, exact above
    ``floor`` (:func:`_rush_bb`); adds the branch-and-bound steps to ``work[0]``."""
    n_c = 0
    for k in range(level + 1):
        if not free[k, masks[k]]:
            n_c += 1
    if n_c <= caps.min():
        return 0
    kmax = opts.shape[2]
    n_opt = np.zeros(n_c, dtype=np.int64)
    arr = np.zeros((5, n_c, kmax), dtype=np.int64)
    i = 0
    for k in range(level + 1):
        if free[k, masks[k]]:
            continue
        w = where[k, masks[k]]
        if w < 0 or counts[k, w] == 0:
            return stop
        n_opt[i] = counts[k, w]
        for o in range(counts[k, w]):
            for f in range(5):
                arr[f, i, o] = opts[k, w, o, f]
        i += 1
    return _rush_bb(n_opt, arr[0], arr[1], arr[2], arr[3], arr[4], caps, stop, floor, work)


@njit(cache=True)
def _search(
    f: np.ndarray,
    g: np.ndarray,
    free: np.ndarray,
    where: np.ndarray,
    counts: np.ndarray,
    opts: np.ndarray,
    caps: np.ndarray,
    upper: int,
    use_rush: bool,
    max_out: int,
    max_nodes: int,
    deadline: float,
) -> tuple[np.ndarray, np.ndarray, int, int, bool]:
    """Depth-first search of the partitions below ``upper`` (see :meth:`candidates`).

    A level's sets are the submasks of the tasks left, or, when that is the longer list, the
    robot's sets with ``f < upper`` that fit in them. ``nodes`` counts sets tried plus the
    steps of the rush branch and bound, so ``max_nodes`` bounds the work; the clock
    (``time.perf_counter``, read in object mode every :data:`_CLOCK_EVERY` nodes) is checked
    against ``deadline`` as well: a node budget alone did not hold under load (measured: a
    stage ran at 1.7 M nodes/s after its predecessor's 6.1 M/s, load 9).
    Returns (masks per candidate, bound per candidate, count, nodes visited, complete).
    """
    n_r, n_sub = f.shape
    out_masks = np.zeros((max_out, n_r), dtype=np.int64)
    out_val = np.zeros(max_out, dtype=np.int64)
    n_out = 0
    # per robot, its sets below upper (CSR)
    ptr = np.zeros(n_r + 1, dtype=np.int64)
    for k in range(n_r):
        ptr[k + 1] = ptr[k] + np.sum(f[k] < upper)
    sets = np.zeros(ptr[n_r] + 1, dtype=np.int64)
    for k in range(n_r):
        q = ptr[k]
        for mask in range(n_sub):
            if f[k, mask] < upper:
                sets[q] = mask
                q += 1
    work = np.zeros(1, dtype=np.int64)
    rest = np.zeros(n_r + 1, dtype=np.int64)
    high = np.zeros(n_r + 1, dtype=np.int64)
    rushv = np.zeros(n_r + 1, dtype=np.int64)  # rush value of the robots above (a floor)
    cur = np.zeros(n_r, dtype=np.int64)
    pos = np.zeros(n_r, dtype=np.int64)
    listed = np.zeros(n_r, dtype=np.bool_)
    first = np.zeros(n_r, dtype=np.bool_)
    masks = np.zeros(n_r, dtype=np.int64)
    rest[0] = n_sub - 1
    first[0] = True
    level = 0
    nodes = 0
    next_clock = _CLOCK_EVERY
    while level >= 0:
        nodes += 1
        if nodes + work[0] > max_nodes:
            return out_masks, out_val, n_out, nodes + work[0], False
        if nodes + work[0] > next_clock:
            next_clock = nodes + work[0] + _CLOCK_EVERY
            with objmode(now="float64"):
                now = time.perf_counter()
            if now > deadline:
                return out_masks, out_val, n_out, nodes + work[0], False
        if level == n_r - 1:
            s = rest[level]
            v = max(high[level], f[level, s])
            if v < upper:
                masks[level] = s
                if use_rush and not free[level, s]:
                    floor = max(v, rushv[level])
                    rv = _partial_rush(
                        level, masks, free, where, counts, opts, caps, upper, floor, work
                    )
                    v = max(v, rv)
                else:
                    v = max(v, rushv[level])
                if v < upper:
                    if n_out >= max_out:
                        return out_masks, out_val, n_out, nodes + work[0], False
                    out_masks[n_out] = masks
                    out_val[n_out] = v
                    n_out += 1
            level -= 1
            continue
        if first[level]:
            first[level] = False
            n_bits = 0
            r = rest[level]
            while r:
                r &= r - 1
                n_bits += 1
            listed[level] = (1 << n_bits) > ptr[level + 1] - ptr[level]
            pos[level] = ptr[level]
            s = -1 if listed[level] else rest[level]
        elif not listed[level] and cur[level] == 0:
            level -= 1
            continue
        elif not listed[level]:
            s = (cur[level] - 1) & rest[level]
        else:
            s = -1
        if listed[level]:
            while pos[level] < ptr[level + 1]:
                t = sets[pos[level]]
                pos[level] += 1
                nodes += 1
                if t & ~rest[level] == 0:
                    s = t
                    break
            if s < 0:
                level -= 1
                continue
        else:
            cur[level] = s
        a = f[level, s]
        if a >= upper or g[level + 1, rest[level] ^ s] >= upper:
            continue
        masks[level] = s
        charges = use_rush and not free[level, s]
        rv = rushv[level]
        if charges:
            floor = max(high[level], a, rv)
            rv = max(
                rv, _partial_rush(level, masks, free, where, counts, opts, caps, upper, floor, work)
            )
            if rv >= upper:
                continue
        rushv[level + 1] = rv
        rest[level + 1] = rest[level] ^ s
        high[level + 1] = max(high[level], a)
        first[level + 1] = True
        level += 1
    return out_masks, out_val, n_out, nodes + work[0], True
