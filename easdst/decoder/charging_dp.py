"""Per-robot exact charging DP: the earliest end of one robot's tasks in a given order.

For a robot r and its tasks in a given order (``sequence=fixed``: ascending compiled index),
the search space is the one of the exact models (:mod:`formulation.cpsat`, SPEC section 4):
before each task either drive straight to its pick point, or detour to one charger (drive there,
wait for a slot, charge, drive to the pick point). A label DP over the positions of the
sequence keeps, after each task, the Pareto front of (end time, energy) labels: an earlier end
with at least as much energy dominates, because waiting is free (idle drain 0, SPEC 2), every
rule is monotone in time (deadlines, release times, earliest-fit charger booking) and more
energy never hurts (a full charge is shorter, a partial one can charge less).

Rules, exactly as :func:`easdst.verify.verify` checks them: energy on arrival at a charger
>= 0, energy after task o >= ``reserve[o]`` (Eq 16; it also keeps every level >= 0 since legs
and tasks drain >= 0), a charge of q mJ lasts ``ceil(q / charge_rate)`` ds and ends <= e_max
(``charging=full``: exactly e_max, Eq 9), task ends <= their order's deadline (Eq 15). The
order sequence (Eq 17) couples robots and is not a per-robot rule: callers check it.

Modes (:class:`RobotDP`):

* ``charging=full``: **exact**. After a charge the energy is e_max, so labels stay few.
* ``charging=partial``: the amount is a continuous choice and the exact front is piecewise
  linear in (time, energy); we do not build it. Instead two things, both stated as what they
  are: :meth:`RobotDP.solve` is a **restriction** (amounts from a finite candidate set: just
  enough to end the next h tasks at their reserve, h = 1, 2, ..., rounded up to whole ds, or a
  full charge), so its schedules are feasible but maybe not optimal; :meth:`RobotDP.bound` is a
  **relaxation** (lazy charging: energy may be bought retroactively at the last charger
  visited, at ``1 / max(charge_rate)`` ds per mJ, without rounding, and the delay is ignored
  for the deadlines of tasks in between), so its value is a valid lower bound.
* ``energy=unaware``: no energy, no charging; the end is the chain of legs and tasks.

Options for local search (heuristics) and repairs:

* ``bookings``: per charger, intervals ``(start, end)`` already booked by other robots. A
  charge then starts at the earliest time s >= arrival such that fewer than ``capacity[c]``
  bookings cover every instant of [s, s + duration) (SPEC section 5's rule). Starting a full
  charge earlier never hurts, so the DP stays exact for full charging given the bookings.
* ``release``: per position of the sequence, the earliest start of that task (a wait repair).

``monotone=True`` builds the DP on a relaxed copy of the data (legs closed under shortest paths
including task edges, one virtual charger at the nearest charger's distance with the fastest
rate): its value ``f'(S)`` is a lower bound of the exact ``f(S')`` of every superset S' of S
in global order (removing a task never lengthens a closed route, and with a single charger a
detour before a removed task moves to the next one), so Benders cuts ``makespan >= f'(S)``
hold for every assignment that gives r at least S. The exact data break the triangle
inequality by rounding (1 ds, a few hundred mJ measured on paper-a), hence the closure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance
from easdst.result import Event, Variant

MODE_FULL, MODE_PARTIAL, MODE_UNAWARE = 0, 1, 2
_NO_LIMIT = 2**60


# ----------------------------------------------------------------------------- numba core
@njit(cache=True)
def _fits(bs: np.ndarray, be: np.ndarray, cap: int, s: int, d: int) -> bool:
    """Fewer than ``cap`` bookings cover every instant of [s, s + d)."""
    for probe_i in range(-1, len(bs)):
        x = s if probe_i < 0 else bs[probe_i]
        if x < s or x >= s + d:
            continue
        cover = 0
        for i in range(len(bs)):
            if bs[i] <= x < be[i]:
                cover += 1
        if cover >= cap:
            return False
    return True


@njit(cache=True)
def _earliest_fit(bs: np.ndarray, be: np.ndarray, cap: int, arrive: int, d: int) -> int:
    """Earliest start >= ``arrive`` where a charge of ``d`` ds fits beside the bookings."""
    if d <= 0 or len(bs) == 0 or _fits(bs, be, cap, arrive, d):
        return arrive
    ends = np.sort(be[be > arrive])
    for s in ends:
        if _fits(bs, be, cap, s, d):
            return s
    return ends[-1] if len(ends) else arrive  # unreachable: after every booking all is free


@njit(cache=True)
def _grow(a: np.ndarray, n: int) -> np.ndarray:
    if n < len(a):
        return a
    out = np.empty(2 * len(a) + n, dtype=a.dtype)
    out[: len(a)] = a
    return out


@njit(cache=True)
def _needs(
    seq: np.ndarray,
    k: int,
    cn: int,
    leg_net: np.ndarray,
    pick: np.ndarray,
    drop: np.ndarray,
    tnet: np.ndarray,
    reserve: np.ndarray,
    emax: int,
) -> np.ndarray:
    """Levels at which to leave charger node ``cn`` to do tasks k..k+h-1 directly, h = 1, 2, ...

    Only levels <= e_max are returned (non-decreasing in h).
    """
    out = np.empty(len(seq) - k, dtype=np.int64)
    n = 0
    drain = 0
    need = 0
    node = cn
    for i in range(k, len(seq)):
        j = seq[i]
        drain += leg_net[node, pick[j]] + tnet[j]
        need = max(need, drain + reserve[j])
        if need > emax:
            break
        out[n] = need
        n += 1
        node = drop[j]
    return out[:n]


@njit(cache=True)
def _dp(
    seq: np.ndarray,
    start: int,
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
    release: np.ndarray,
    ch_node: np.ndarray,
    ch_rate: np.ndarray,
    ch_cap: np.ndarray,
    bk_start: np.ndarray,
    bk_end: np.ndarray,
    bk_ptr: np.ndarray,
    mode: int,
    limit: int,
    out: np.ndarray,
) -> int:
    """Earliest end of the last task of ``seq`` (-1: infeasible, or not below ``limit``).

    ``out[k]`` = (charger or -1, charge start, amount, task start) of position k.
    Labels: time, energy, parent, charger, charge start, amount, task start.
    """
    k_len = len(seq)
    if k_len == 0:
        return 0
    cap = 256
    lt = np.empty(cap, np.int64)
    le = np.empty(cap, np.int64)
    lp = np.empty(cap, np.int64)
    lc = np.empty(cap, np.int64)
    lcs = np.empty(cap, np.int64)
    la = np.empty(cap, np.int64)
    lts = np.empty(cap, np.int64)
    lt[0], le[0], lp[0], lc[0], lcs[0], la[0], lts[0] = 0, e0, -1, -1, 0, 0, 0
    n_lab = 1
    s0, s1 = 0, 1
    ccap = 64
    ct = np.empty(ccap, np.int64)
    ce = np.empty(ccap, np.int64)
    cp = np.empty(ccap, np.int64)
    cc = np.empty(ccap, np.int64)
    ccs = np.empty(ccap, np.int64)
    ca = np.empty(ccap, np.int64)
    cts = np.empty(ccap, np.int64)
    n_ch = len(ch_node)
    for k in range(k_len):
        j = seq[k]
        pj = pick[j]
        nc = 0
        needs = np.zeros((n_ch, k_len - k + 1), dtype=np.int64)
        n_needs = np.zeros(n_ch, dtype=np.int64)
        for c in range(n_ch):
            if mode == MODE_PARTIAL:
                got = _needs(seq, k, ch_node[c], leg_net, pick, drop, tnet, reserve, emax)
                needs[c, : len(got)] = got
                n_needs[c] = len(got)
            needs[c, n_needs[c]] = emax  # full charge: the last candidate, in every mode
            n_needs[c] += 1
        for li in range(s0, s1):
            t, e = lt[li], le[li]
            x = start if k == 0 else drop[seq[k - 1]]
            # direct
            e1 = e - leg_net[x, pj] - tnet[j]
            if mode == MODE_UNAWARE or e1 >= reserve[j]:
                ts = max(t + leg_time[x, pj], release[k])
                end = ts + ttime[j]
                if end <= due[j] and end < limit:
                    ct, ce, cp, cc = _grow(ct, nc), _grow(ce, nc), _grow(cp, nc), _grow(cc, nc)
                    ccs, ca, cts = _grow(ccs, nc), _grow(ca, nc), _grow(cts, nc)
                    ct[nc], ce[nc], cp[nc], cc[nc], ccs[nc], ca[nc], cts[nc] = (
                        end,
                        e1 if mode != MODE_UNAWARE else 0,
                        li,
                        -1,
                        0,
                        0,
                        ts,
                    )
                    nc += 1
            if mode == MODE_UNAWARE:
                continue
            for c in range(n_ch):
                cn = ch_node[c]
                ea = e - leg_net[x, cn]
                if ea < 0:
                    continue
                arrive = t + leg_time[x, cn]
                last_amount = -1
                for ti in range(n_needs[c]):
                    q = max(0, needs[c, ti] - ea)
                    dur = (q + ch_rate[c] - 1) // ch_rate[c]
                    if mode == MODE_PARTIAL:
                        q = min(emax - ea, dur * ch_rate[c])  # a started ds charges in full
                    if q == last_amount:
                        continue
                    last_amount = q
                    e2 = ea + q - leg_net[cn, pj] - tnet[j]
                    if e2 < reserve[j]:
                        continue
                    lo, hi = bk_ptr[c], bk_ptr[c + 1]
                    cs = _earliest_fit(bk_start[lo:hi], bk_end[lo:hi], ch_cap[c], arrive, dur)
                    ts = max(cs + dur + leg_time[cn, pj], release[k])
                    end = ts + ttime[j]
                    if end > due[j] or end >= limit:
                        continue
                    ct, ce, cp, cc = _grow(ct, nc), _grow(ce, nc), _grow(cp, nc), _grow(cc, nc)
                    ccs, ca, cts = _grow(ccs, nc), _grow(ca, nc), _grow(cts, nc)
                    ct[nc], ce[nc], cp[nc], cc[nc], ccs[nc], ca[nc], cts[nc] = (
                        end,
                        e2,
                        li,
                        c,
                        cs,
                        q,
                        ts,
                    )
                    nc += 1
        if nc == 0:
            return -1
        # Pareto front: by time ascending, energy descending; keep strictly rising energy
        key = ct[:nc] * (emax + 1) + (emax - ce[:nc])
        order = np.argsort(key)
        s0 = n_lab
        best_e = -1
        for oi in order:
            if ce[oi] <= best_e:
                continue
            best_e = ce[oi]
            lt, le, lp, lc = _grow(lt, n_lab), _grow(le, n_lab), _grow(lp, n_lab), _grow(lc, n_lab)
            lcs, la, lts = _grow(lcs, n_lab), _grow(la, n_lab), _grow(lts, n_lab)
            lt[n_lab], le[n_lab], lp[n_lab], lc[n_lab] = ct[oi], ce[oi], cp[oi], cc[oi]
            lcs[n_lab], la[n_lab], lts[n_lab] = ccs[oi], ca[oi], cts[oi]
            n_lab += 1
        s1 = n_lab
    # the earliest end (first label of the last front); walk back for the choices
    li = s0
    best = lt[li]
    for k in range(k_len - 1, -1, -1):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = lc[li], lcs[li], la[li], lts[li]
        li = lp[li]
    return best


@njit(cache=True)
def _relaxed(
    seq: np.ndarray,
    start: int,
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
    rate: float,
    limit: float,
) -> float:
    """Lazy-charging relaxation of partial charging (module docstring); -1.0 if infeasible.

    Labels (t, e, p): time including the energy bought so far, energy, and potential p = e +
    what may still be bought at the last charger visited (e_max minus the drain since).
    (t, e, p) dominates when t <=, e >= and p >=.
    """
    k_len = len(seq)
    if k_len == 0:
        return 0.0
    ft = np.zeros(1)
    fe = np.array([e0], dtype=np.int64)
    fp = np.array([e0], dtype=np.int64)
    n_ch = len(ch_node)
    for k in range(k_len):
        j = seq[k]
        pj = pick[j]
        x = start if k == 0 else drop[seq[k - 1]]
        m = len(ft) * (1 + n_ch)
        nt = np.empty(m)
        ne = np.empty(m, dtype=np.int64)
        np_ = np.empty(m, dtype=np.int64)
        nc = 0
        for li in range(len(ft)):
            t, e, p = ft[li], fe[li], fp[li]
            # direct
            drain = leg_net[x, pj] + tnet[j]
            e1, p1, t1 = e - drain, p - drain, t
            if e1 < reserve[j] and p1 >= reserve[j]:
                t1 += (reserve[j] - e1) / rate
                e1 = reserve[j]
            if e1 >= reserve[j]:
                end = t1 + leg_time[x, pj] + ttime[j]
                if end <= due[j] + 1e-9 and end < limit:
                    nt[nc], ne[nc], np_[nc] = end, e1, p1
                    nc += 1
            for c in range(n_ch):
                cn = ch_node[c]
                ea, pa, ta = e - leg_net[x, cn], p - leg_net[x, cn], t
                if ea < 0 and pa >= 0:
                    ta += -ea / rate
                    ea = 0
                if ea < 0:
                    continue
                drain = leg_net[cn, pj] + tnet[j]
                e2, p2 = ea - drain, emax - drain
                t2 = ta + leg_time[x, cn]
                if e2 < reserve[j] and p2 >= reserve[j]:
                    t2 += (reserve[j] - e2) / rate
                    e2 = reserve[j]
                if e2 < reserve[j]:
                    continue
                end = t2 + leg_time[cn, pj] + ttime[j]
                if end <= due[j] + 1e-9 and end < limit:
                    nt[nc], ne[nc], np_[nc] = end, e2, p2
                    nc += 1
        if nc == 0:
            return -1.0
        order = np.argsort(nt[:nc])
        kt = np.empty(nc)
        ke = np.empty(nc, dtype=np.int64)
        kp = np.empty(nc, dtype=np.int64)
        nk = 0
        for oi in order:
            dominated = False
            for q in range(nk):
                if ke[q] >= ne[oi] and kp[q] >= np_[oi]:
                    dominated = True
                    break
            if not dominated:
                kt[nk], ke[nk], kp[nk] = nt[oi], ne[oi], np_[oi]
                nk += 1
        ft, fe, fp = kt[:nk].copy(), ke[:nk].copy(), kp[:nk].copy()
    return ft.min()


# ----------------------------------------------------------------------------- Python face
@dataclass(frozen=True)
class Charge:
    """One charge of a robot plan: before ``task``, at ``charger``, from ``start``, ``amount`` mJ."""

    task: int
    charger: int
    start: int
    amount: int


@dataclass(frozen=True)
class RobotPlan:
    """What :meth:`RobotDP.solve` chose for one robot.

    Parameters
    ----------
    robot
        Robot index.
    tasks
        Its tasks in execution order.
    end
        End of its last task (ds; 0 with no task).
    starts
        Start time of each task (same order as ``tasks``).
    charges
        The charges, each before the task it names.
    """

    robot: int
    tasks: tuple[int, ...]
    end: int
    starts: tuple[int, ...]
    charges: tuple[Charge, ...] = field(default_factory=tuple)

    def bookings(self, compiled: CompiledInstance) -> list[tuple[int, int, int]]:
        """``(charger, start, end)`` of each charge that takes a slot (non-zero duration)."""
        out = []
        for ch in self.charges:
            d = compiled.charge_time(ch.charger, ch.amount)
            if d > 0:
                out.append((ch.charger, ch.start, ch.start + d))
        return out

    def events(self, compiled: CompiledInstance) -> list[Event]:
        """The contiguous SPEC section 6 events of this plan (see :func:`robot_events`)."""
        return robot_events(compiled, self)


def robot_events(compiled: CompiledInstance, plan: RobotPlan) -> list[Event]:
    """The robot's events: it leaves as soon as its previous event ends and waits on arrival.

    A leg from a node to itself is skipped; a charge lasts exactly ``ceil(amount / rate)``.
    """
    charge_of = {ch.task: ch for ch in plan.charges}
    events: list[Event] = []
    t, e, pos = 0, int(compiled.e0[plan.robot]), int(compiled.start_node[plan.robot])

    def go(target: int, until: int) -> None:
        nonlocal t, e, pos
        if target != pos:
            after = (
                e - int(compiled.leg_energy[pos, target]) + int(compiled.leg_harvest[pos, target])
            )
            end = t + int(compiled.leg_time[pos, target])
            events.append(Event("travel", t, end, e, after, pos, target))
            t, e, pos = end, after, target
        if until > t:
            events.append(Event("wait", t, until, e, e, pos, pos))
            t = until

    for task, begin in zip(plan.tasks, plan.starts, strict=True):
        ch = charge_of.get(task)
        if ch is not None:
            node = int(compiled.charger_node[ch.charger])
            go(node, ch.start)
            end = t + compiled.charge_time(ch.charger, ch.amount)
            events.append(Event("charge", t, end, e, e + ch.amount, node, node, None, ch.charger))
            t, e = end, e + ch.amount
        pick, drop = int(compiled.pick_node[task]), int(compiled.drop_node[task])
        go(pick, begin)
        end = t + int(compiled.task_time[task])
        after = e - int(compiled.task_energy[task]) + int(compiled.task_harvest[task])
        events.append(Event("task", t, end, e, after, pick, drop, task))
        t, e, pos = end, after, drop
    return events


def _closure(dist: np.ndarray) -> np.ndarray:
    out = dist.astype(np.int64).copy()
    np.fill_diagonal(out, 0)
    for k in range(out.shape[0]):
        out = np.minimum(out, out[:, k : k + 1] + out[k : k + 1, :])
    return out


class RobotDP:
    """The per-robot DP of one instance and variant (module docstring).

    Parameters
    ----------
    compiled
        The compiled instance.
    variant
        Its ``charging`` and ``energy`` pick the mode; the order of tasks is the caller's.
    monotone
        Build on the relaxed data whose values hold for every superset (module docstring).
    """

    def __init__(
        self, compiled: CompiledInstance, variant: Variant | None = None, monotone: bool = False
    ) -> None:
        variant = variant or Variant()
        self.compiled, self.variant, self.monotone = compiled, variant, monotone
        if not variant.aware:
            self.mode = MODE_UNAWARE
        else:
            self.mode = MODE_FULL if variant.charging == "full" else MODE_PARTIAL
        self.pick = np.ascontiguousarray(compiled.pick_node, dtype=np.int64)
        self.drop = np.ascontiguousarray(compiled.drop_node, dtype=np.int64)
        self.ttime = np.ascontiguousarray(compiled.task_time, dtype=np.int64)
        self.tnet = np.ascontiguousarray(compiled.task_net(), dtype=np.int64)
        self.reserve = np.ascontiguousarray(compiled.reserve, dtype=np.int64)
        self.due = np.ascontiguousarray(compiled.deadline[compiled.order_of], dtype=np.int64)
        leg_time, leg_net = compiled.leg_time.astype(np.int64), compiled.leg_net().astype(np.int64)
        ch_node = compiled.charger_node.astype(np.int64)
        ch_rate = compiled.charge_rate.astype(np.int64)
        if monotone:
            leg_time, leg_net, ch_node, ch_rate = self._relaxed_data(compiled, leg_time, leg_net)
        self.leg_time = np.ascontiguousarray(leg_time)
        self.leg_net = np.ascontiguousarray(leg_net)
        self.ch_node = np.ascontiguousarray(ch_node)
        self.ch_rate = np.ascontiguousarray(ch_rate)
        self.ch_cap = np.ascontiguousarray(
            compiled.capacity.astype(np.int64) if not monotone else np.full(len(ch_node), 1 << 30),
            dtype=np.int64,
        )
        self.rate_max = float(compiled.charge_rate.max()) if compiled.n_chargers else 1.0
        self._empty = np.zeros(0, dtype=np.int64)
        self._no_book_ptr = np.zeros(len(self.ch_node) + 1, dtype=np.int64)

    @staticmethod
    def _relaxed_data(
        compiled: CompiledInstance, leg_time: np.ndarray, leg_net: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closed legs (task edges included) plus one virtual charger node at the end."""
        lt, ln = leg_time.copy(), leg_net.copy()
        tn = compiled.task_net()
        for j in range(compiled.n_tasks):
            p, d = int(compiled.pick_node[j]), int(compiled.drop_node[j])
            lt[p, d] = min(lt[p, d], int(compiled.task_time[j]))
            ln[p, d] = min(ln[p, d], int(tn[j]))
        lt, ln = _closure(lt), _closure(ln)
        if compiled.n_chargers == 0:
            return lt, ln, np.zeros(0, np.int64), np.zeros(0, np.int64)
        n = lt.shape[0]
        cn = compiled.charger_node
        big_t = np.zeros((n + 1, n + 1), dtype=np.int64)
        big_n = np.zeros((n + 1, n + 1), dtype=np.int64)
        big_t[:n, :n], big_n[:n, :n] = lt, ln
        big_t[:n, n], big_t[n, :n] = lt[:, cn].min(axis=1), lt[cn, :].min(axis=0)
        big_n[:n, n], big_n[n, :n] = ln[:, cn].min(axis=1), ln[cn, :].min(axis=0)
        rate = np.array([int(compiled.charge_rate.max())], dtype=np.int64)
        return big_t, big_n, np.array([n], dtype=np.int64), rate

    # ------------------------------------------------------------------ helpers
    def _bookings(
        self, bookings: Mapping[int, Sequence[tuple[int, int]]] | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not bookings:
            return self._empty, self._empty, self._no_book_ptr
        starts: list[int] = []
        ends: list[int] = []
        ptr = [0]
        for c in range(len(self.ch_node)):
            for s, e in sorted(bookings.get(c, ())):
                if e > s:
                    starts.append(int(s))
                    ends.append(int(e))
            ptr.append(len(starts))
        return (
            np.asarray(starts, dtype=np.int64),
            np.asarray(ends, dtype=np.int64),
            np.asarray(ptr, dtype=np.int64),
        )

    def _seq(self, tasks: Sequence[int]) -> np.ndarray:
        return np.ascontiguousarray(np.asarray(list(tasks), dtype=np.int64))

    # ------------------------------------------------------------------ faces
    def solve(
        self,
        robot: int,
        tasks: Sequence[int],
        bookings: Mapping[int, Sequence[tuple[int, int]]] | None = None,
        release: Sequence[int] | None = None,
        limit: int | None = None,
    ) -> RobotPlan | None:
        """The earliest-ending plan of ``robot`` doing ``tasks`` in this order, or None.

        Parameters
        ----------
        robot
            Robot index.
        tasks
            Its tasks in execution order (``sequence=fixed``: ascending).
        bookings
            Per charger, ``(start, end)`` intervals other robots hold (SPEC 5 earliest fit).
        release
            Per position of ``tasks``, the earliest start of that task.
        limit
            Only ends below this count (None: no limit); None is returned otherwise.

        Returns
        -------
        RobotPlan or None
            None when no plan meets every rule (or ends below ``limit``). ``charging=full``:
            the optimum; ``partial``: the best over the candidate amounts (a restriction).
        """
        if self.monotone:
            raise ValueError("a monotone RobotDP gives bounds only; build one without it")
        seq = self._seq(tasks)
        rel = (
            np.zeros(len(seq), np.int64)
            if release is None
            else np.ascontiguousarray(np.asarray(release, dtype=np.int64))
        )
        if len(rel) != len(seq):
            raise ValueError("release needs one entry per task of the sequence")
        bs, be, bp = self._bookings(bookings)
        out = np.zeros((len(seq), 4), dtype=np.int64)
        compiled = self.compiled
        end = _dp(
            seq,
            int(compiled.start_node[robot]),
            int(compiled.e0[robot]),
            int(compiled.e_max[robot]),
            self.leg_time,
            self.leg_net,
            self.pick,
            self.drop,
            self.ttime,
            self.tnet,
            self.reserve,
            self.due,
            rel,
            self.ch_node,
            self.ch_rate,
            self.ch_cap,
            bs,
            be,
            bp,
            self.mode,
            _NO_LIMIT if limit is None else int(limit),
            out,
        )
        if end < 0:
            return None
        charges = tuple(
            Charge(int(seq[k]), int(out[k, 0]), int(out[k, 1]), int(out[k, 2]))
            for k in range(len(seq))
            if out[k, 0] >= 0
        )
        return RobotPlan(
            robot, tuple(int(j) for j in seq), int(end), tuple(int(s) for s in out[:, 3]), charges
        )

    def end(self, robot: int, tasks: Sequence[int], limit: int | None = None) -> int | None:
        """Earliest end of :meth:`solve` without bookings or releases (None: infeasible)."""
        if self.monotone:
            value = self.bound(robot, tasks)
            return value
        plan = self.solve(robot, tasks, limit=limit)
        return None if plan is None else plan.end

    def bound(self, robot: int, tasks: Sequence[int]) -> int | None:
        """A valid lower bound on the robot's end (capacity relaxed); None: provably infeasible.

        ``charging=full`` and EU: the exact DP value (a bound for the capacity-relaxed problem);
        ``partial``: the lazy-charging relaxation (module docstring). With ``monotone`` the
        value holds for every superset of ``tasks`` as well.
        """
        seq = self._seq(tasks)
        compiled = self.compiled
        start, e0, emax = (
            int(compiled.start_node[robot]),
            int(compiled.e0[robot]),
            int(compiled.e_max[robot]),
        )
        if self.mode != MODE_PARTIAL:
            out = np.zeros((len(seq), 4), dtype=np.int64)
            end = _dp(
                seq,
                start,
                e0,
                emax,
                self.leg_time,
                self.leg_net,
                self.pick,
                self.drop,
                self.ttime,
                self.tnet,
                self.reserve,
                self.due,
                np.zeros(len(seq), np.int64),
                self.ch_node,
                self.ch_rate,
                self.ch_cap,
                self._empty,
                self._empty,
                self._no_book_ptr,
                self.mode,
                _NO_LIMIT,
                out,
            )
            return None if end < 0 else int(end)
        value = _relaxed(
            seq,
            start,
            e0,
            emax,
            self.leg_time,
            self.leg_net,
            self.pick,
            self.drop,
            self.ttime,
            self.tnet,
            self.reserve,
            self.due,
            self.ch_node,
            self.rate_max,
            1e18,
        )
        if value < 0:
            return None
        return int(np.ceil(value - 1e-7))


def robot_dp(
    compiled: CompiledInstance,
    robot: int,
    tasks: Sequence[int],
    variant: Variant | None = None,
    bookings: Mapping[int, Sequence[tuple[int, int]]] | None = None,
    release: Sequence[int] | None = None,
) -> RobotPlan | None:
    """One-shot :meth:`RobotDP.solve` (build a :class:`RobotDP` to call it many times)."""
    return RobotDP(compiled, variant).solve(robot, tasks, bookings=bookings, release=release)
