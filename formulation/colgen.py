"""Column-generation bound with bisection on the makespan (``sequence=fixed``; issue 13, C).

For a threshold T, a *route* of robot r is a subsequence of the tasks (global order) that r can
perform ending by T, deadlines met (Eq 15), charger capacity and Eq 17 relaxed. If a schedule
with makespan <= T exists, its robots' routes cover every task, one route per robot; so when
the LP

    min sum_j s_j   s.t.  sum_{r, S ∋ j} lambda_{rS} + s_j >= 1 (every task j),
                          sum_S lambda_{rS} <= 1 (every robot r),  lambda, s >= 0

has a positive optimum, no schedule ends by T and ``T + 1`` is a lower bound. Columns are
priced by a label DP over the acyclic task graph (labels: time, energy, collected dual; Pareto
on all three), on the *monotone* relaxed data of :mod:`easdst.decoder.charging_dp` (closed
legs, one virtual charger): every real route is a relaxed route, so the LP stays a relaxation,
and skipping a task never hurts a relaxed route, so only tasks with a positive dual are worth
visiting. ``charging=full`` and EU only (partial charging would need the piecewise-linear
labels the DP does not build).

The Lagrangian bound ``z_RMP - sum_r max(0, best reduced gain_r)`` proves infeasibility
before the column generation converges. Bisection keeps the largest T proven infeasible; a T
whose pricing does not finish in the time left counts as not proven (the bound stays valid).

Budgets (SPEC section 13): ``seconds`` is in the units of the caller's
:class:`easdst.stop.Meter`. On a work meter every step is charged at a fixed rate (the LP's
iterations at :mod:`formulation.flow_lp`'s rates, each pricing by its label extensions at
:data:`PRICE_STEP_S`) and the deadlines compare virtual seconds, so the bound is bit-identical
on any machine and load.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance
from easdst.decoder.charging_dp import MODE_FULL, MODE_UNAWARE, RobotDP
from easdst.result import Variant
from easdst.stop import Meter

#: Virtual seconds per label extension of one pricing (:func:`_price`'s ``steps``: a label
#: scanned for one task, times the direct arc and one detour per charger, Pareto filtering
#: included), plus a fixed cost per call. Measured on this machine (2 cores, one thread, load
#: 2): paper-a M = 40, 342 pricings of 13.7 million steps (two options each) in 3.45 s.
PRICE_STEP_S = 1.25e-7
PRICE_CALL_S = 2.0e-5
#: ... per column added to the restricted master LP (Python and ``addCol``: 31 us each).
COLUMN_S = 3.0e-5


@njit(cache=True)
def _price(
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
    ch_rate: np.ndarray,
    prize: np.ndarray,
    mode: int,
    limit: int,
    max_labels: int,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, bool, int]:
    """Best collected prize of a route ending by ``limit``; up to ``n_out`` good routes.

    Returns the best prize, then per returned route its prize, its end and its tasks (rows of
    a bool matrix), whether the pricing was exact (False when some node hit
    ``max_labels``: the value is then a heuristic), and its steps (labels scanned per task:
    its deterministic work). The routes are the best label of each end node, best first.
    """
    m = len(pick)
    cap = 1024
    lt = np.empty(cap, np.int64)
    le = np.empty(cap, np.int64)
    lw = np.empty(cap)
    lpar = np.empty(cap, np.int64)
    lnode = np.empty(cap, np.int64)
    n = 0
    exact = True
    best_w = 0.0
    best_lab = -1
    steps = 0
    # node -1 is the start: handled as a virtual label source
    for k in range(m):
        if prize[k] <= 1e-12:
            continue
        pk = pick[k]
        ct = []
        ce = []
        cw = []
        cp = []
        steps += n + 1
        for li in range(-1, n):
            if li < 0:
                t, e, w, x = 0, e0, 0.0, start
            else:
                t, e, w, x = lt[li], le[li], lw[li], drop[lnode[li]]
            # direct
            e1 = e - leg_net[x, pk] - tnet[k]
            if mode == MODE_UNAWARE or e1 >= reserve[k]:
                end = t + leg_time[x, pk] + ttime[k]
                if end <= due[k] and end <= limit:
                    ct.append(end)
                    ce.append(e1 if mode != MODE_UNAWARE else 0)
                    cw.append(w + prize[k])
                    cp.append(li)
            if mode == MODE_UNAWARE:
                continue
            for c in range(len(ch_node)):
                cn = ch_node[c]
                ea = e - leg_net[x, cn]
                if ea < 0:
                    continue
                dur = (emax - ea + ch_rate[c] - 1) // ch_rate[c]
                e2 = emax - leg_net[cn, pk] - tnet[k]
                if e2 < reserve[k]:
                    continue
                end = t + leg_time[x, cn] + dur + leg_time[cn, pk] + ttime[k]
                if end <= due[k] and end <= limit:
                    ct.append(end)
                    ce.append(e2)
                    cw.append(w + prize[k])
                    cp.append(li)
        if len(ct) == 0:
            continue
        # Pareto: time <=, energy >=, prize >=
        at = np.array(ct)
        order = np.argsort(at)
        kept = 0
        ke = np.empty(len(ct), np.int64)
        kw = np.empty(len(ct))
        for oi in order:
            dom = False
            for q in range(kept):
                if ke[q] >= ce[oi] and kw[q] >= cw[oi] - 1e-12:
                    dom = True
                    break
            if dom:
                continue
            if kept >= max_labels:
                exact = False
                break
            ke[kept] = ce[oi]
            kw[kept] = cw[oi]
            kept += 1
            if n >= len(lt):
                grow = 2 * len(lt)
                lt2 = np.empty(grow, np.int64)
                le2 = np.empty(grow, np.int64)
                lw2 = np.empty(grow)
                lp2 = np.empty(grow, np.int64)
                ln2 = np.empty(grow, np.int64)
                lt2[:n], le2[:n], lw2[:n], lp2[:n], ln2[:n] = (
                    lt[:n],
                    le[:n],
                    lw[:n],
                    lpar[:n],
                    lnode[:n],
                )
                lt, le, lw, lpar, lnode = lt2, le2, lw2, lp2, ln2
            lt[n], le[n], lw[n], lpar[n], lnode[n] = ct[oi], ce[oi], cw[oi], cp[oi], k
            if cw[oi] > best_w:
                best_w = cw[oi]
                best_lab = n
            n += 1
    node_best = np.full(m, -1, dtype=np.int64)
    for li in range(n):
        k = lnode[li]
        if node_best[k] < 0 or lw[li] > lw[node_best[k]]:
            node_best[k] = li
    cands = node_best[node_best >= 0]
    order = np.argsort(-lw[cands])
    n_out = min(8, len(cands))
    prizes = np.empty(n_out)
    ends = np.empty(n_out, dtype=np.int64)
    routes = np.zeros((n_out, m), dtype=np.bool_)
    for q in range(n_out):
        li = cands[order[q]]
        prizes[q], ends[q] = lw[li], lt[li]
        while li >= 0:
            routes[q, lnode[li]] = True
            li = lpar[li]
    _ = best_lab
    return best_w, prizes, ends, routes, exact, steps


class ColumnBound:
    """The bisection column-generation bound of one instance (module docstring)."""

    def __init__(
        self,
        compiled: CompiledInstance,
        variant: Variant,
        max_labels: int = 4000,
        meter: Meter | None = None,
    ) -> None:
        self.compiled, self.variant = compiled, variant
        self.dp = RobotDP(compiled, variant, monotone=True)
        if self.dp.mode not in (MODE_FULL, MODE_UNAWARE):
            raise ValueError("the column bound covers charging=full and EU only")
        self.max_labels = max_labels
        #: the clock of the deadlines (module docstring); wall time without one
        self.meter = meter
        self.now = meter.now if meter is not None else time.perf_counter
        self.columns: list[tuple[int, np.ndarray, int]] = []  # robot, tasks mask, relaxed end
        self.stats = {"tests": 0, "columns": 0, "pricings": 0}

    def add_route(self, robot: int, tasks: list[int]) -> None:
        end = self.dp.bound(robot, tasks)
        if end is None:
            return
        mask = np.zeros(self.compiled.n_tasks, dtype=bool)
        mask[tasks] = True
        self.columns.append((robot, mask, end))

    def _out_of_time(self, deadline: float) -> bool:
        return self.now() > deadline or (self.meter is not None and self.meter.expired())

    def _price(
        self, r: int, prize: np.ndarray, limit: int
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, bool]:
        d, compiled = self.dp, self.compiled
        *got, steps = _price(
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
            np.ascontiguousarray(prize, dtype=np.float64),
            d.mode,
            int(limit),
            self.max_labels,
        )
        if self.meter is not None:
            self.meter.charge(PRICE_CALL_S + PRICE_STEP_S * int(steps) * (1 + len(d.ch_node)))
        return tuple(got)  # type: ignore[return-value]

    def infeasible(self, limit: int, deadline: float) -> bool | None:
        """True: no schedule ends by ``limit`` (proven); False: the LP is feasible; None: time
        (``deadline`` on the meter's clock, :attr:`now`)."""
        import highspy

        from formulation.flow_lp import lp_work

        compiled = self.compiled
        m, n_r = compiled.n_tasks, compiled.n_robots
        self.stats["tests"] += 1
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("threads", 1)
        inf = highspy.kHighsInf
        # slacks first (cost 1), rows: cover (>= 1) then convexity (<= 1)
        h.addRows(
            m,
            np.ones(m),
            np.full(m, inf),
            0,
            np.zeros(0, np.int32),
            np.zeros(0, np.int32),
            np.zeros(0),
        )
        h.addRows(
            n_r,
            np.full(n_r, -inf),
            np.ones(n_r),
            0,
            np.zeros(0, np.int32),
            np.zeros(0, np.int32),
            np.zeros(0),
        )
        for j in range(m):
            h.addCol(1.0, 0.0, inf, 1, np.array([j], np.int32), np.array([1.0]))
        seen: set[tuple[int, bytes]] = set()

        def add(r: int, mask: np.ndarray, end: int | None = None) -> None:
            key = (r, mask.tobytes())
            if key in seen:
                return
            seen.add(key)
            if end is not None:  # keep for later thresholds (feasible for every T >= end)
                self.columns.append((r, mask.copy(), end))
            rows = np.append(np.flatnonzero(mask), m + r).astype(np.int32)
            h.addCol(0.0, 0.0, inf, len(rows), rows, np.ones(len(rows)))
            self.stats["columns"] += 1
            if self.meter is not None:
                self.meter.charge(COLUMN_S)

        for r, mask, end in self.columns:
            if end <= limit:
                add(r, mask)
        while True:
            if self._out_of_time(deadline):
                return None
            h.run()
            if self.meter is not None:
                self.meter.charge(lp_work(h))
            z = h.getInfo().objective_function_value
            if z <= 1e-9:
                return False
            sol = h.getSolution()
            duals = np.asarray(sol.row_dual)
            prize = np.clip(duals[:m], 0.0, None)
            nu = np.clip(-duals[m:], 0.0, None)
            gain_sum, added, exact_all = 0.0, 0, True
            for r in range(n_r):
                if self._out_of_time(deadline):
                    return None
                self.stats["pricings"] += 1
                w, prizes, ends, routes, exact = self._price(r, prize, limit)
                exact_all &= exact
                gain = w - nu[r]
                if exact:
                    gain_sum += max(0.0, gain)
                for q in range(len(prizes)):
                    if prizes[q] - nu[r] > 1e-9 and routes[q].any():
                        add(r, routes[q], int(ends[q]))
                        added += 1
            if exact_all and z - gain_sum > 1e-7:
                return True  # the Lagrangian bound is already positive
            if added == 0:
                return True if exact_all else None

    def bound(self, lower: int, upper: int, seconds: float) -> int:
        """The largest ``T + 1`` proven (bisection between ``lower`` and ``upper``), >= lower;
        ``seconds`` in the meter's units (module docstring)."""
        deadline = self.now() + seconds
        lo, hi = lower, upper  # invariant: every T < lo is proven infeasible
        while lo < hi and not self._out_of_time(deadline):
            mid = (lo + hi) // 2
            got = self.infeasible(mid, deadline)
            if got is None:
                break
            if got:
                lo = mid + 1
            else:
                hi = mid
        return lo
