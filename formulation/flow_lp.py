"""Flow LP lower bound on the EASDST makespan, built directly with highspy (numpy arrays).

The LP relaxes a schedule to one path per robot through the task graph (SPEC section 4):

* arcs ``a -> j`` from the robot's start or a task a into task j (``sequence=fixed``: only
  forward, a < j, since a robot does its tasks in compiled order; ``free``: every a != j; the LP
  may then also use cycles, which only relaxes it further), an arc ``j -> end`` per task;
* EA: per charger c a detour arc ``a -> c -> j``; the charging time (ds) at c before the
  tasks of order m, ``w[c, m] <= (e_max / rate_c) * (detours into order m)`` (aggregated per
  order, not per arc: the per-arc version has 3x the columns and took 12 s at M = 80);
* cover rows (each task entered once over all robots), flow conservation per robot and task,
  at most one path per robot;
* a makespan row per robot: ``T >= sum(arc time) + sum(w)`` (arc time = legs + task time;
  waiting only adds);
* EA: an energy balance per robot: ``e0 + sum(rate_c * w) >= sum(arc drain) + sum(reserve_j *
  (j -> end))`` (the battery after the last task covers its reserve, Eq 16);
* prefix-deadline rows per robot and order m: the arcs into tasks of orders <= m, with their
  charging, lie on disjoint intervals of the robot's timeline that end by ``deadline[m]``
  (Eq 15). This holds for free sequences too: each such interval ends when its task ends;
* charger load: ``sum(w at c) <= capacity_c * (T - tail_c)``, tail_c the shortest leg from c
  to a pick point plus that task (a charge is followed by at least that before the makespan).

Energy rows are divided by ``max(charge_rate)`` (mJ to ds-equivalents) for conditioning. The
LP optimum is a valid lower bound; we report ``ceil(value - 1e-6 * max(1, value))``. Decision:
Pyomo is not used (the issue measured 11.8 s to build this LP at M = 80 through Pyomo).

Budgets (SPEC section 13): ``seconds`` is in the units of the caller's
:class:`easdst.stop.Meter` (``meter``). Without a meter, or on a wall meter, it is HiGHS's
``time_limit``. On a work meter it is **virtual seconds**: the LP gets iteration limits
(``ipm_iteration_limit``, ``simplex_iteration_limit``) that this much work allows at the fixed
rates :data:`LP_IPM_S` and :data:`LP_SIMPLEX_S`, the work it did (its iterations and its
build, :func:`lp_work`) is charged to the meter, and the branch and bound stops when the
meter reaches its budget, so the bound is bit-identical on any machine and load; a wall part
of the meter's rule stays a safety cap (HiGHS ``time_limit``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.result import Variant
from easdst.stop import Meter

#: Work rates of an LP under a work rule (virtual seconds per unit). Measured on this
#: machine (2 cores, HiGHS 1.16 IPM with crossover, one thread, quiet): 26 flow LPs from
#: 194 to 135,019 nonzeros (synthetic N = 2..6, M = 6..50, paper-a M = 40, paper-c N = 6,
#: M = 16; fixed/free, EA/EU) took 1.2e-7 .. 3.7e-7 s per IPM iteration and nonzero (median
#: 2.0e-7), and the dual simplex of the branch and bound 1.4e-9 s per iteration and nonzero.
LP_IPM_S = 2.0e-7
#: ... per simplex (or crossover) iteration and nonzero.
LP_SIMPLEX_S = 1.5e-9
#: ... per nonzero to build the arrays and load them into HiGHS (measured 0.9-1.6 us).
LP_BUILD_S = 1.2e-6


class _Builder:
    """Columns with costs and bounds, and rows gathered as COO triplets; ``integer`` lists the
    0/1 columns (branched on by :func:`_branch_and_bound`)."""

    def __init__(self) -> None:
        self.col_lo: list[np.ndarray] = []
        self.col_hi: list[np.ndarray] = []
        self.cost: list[np.ndarray] = []
        self.n_cols = 0
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []
        self.row_lo: list[float] = []
        self.row_hi: list[float] = []
        self.integer: list[int] = []
        self.root: tuple[float | None, float] = (None, 0.0)

    def add_cols(self, n: int, lo: float, hi: np.ndarray | float, cost: float = 0.0) -> np.ndarray:
        idx = np.arange(self.n_cols, self.n_cols + n)
        self.col_lo.append(np.full(n, lo, dtype=float))
        self.col_hi.append(np.broadcast_to(np.asarray(hi, dtype=float), (n,)).copy())
        self.cost.append(np.full(n, cost, dtype=float))
        self.n_cols += n
        return idx

    def add_row(self, cols: np.ndarray, vals: np.ndarray, lo: float, hi: float) -> None:
        r = len(self.row_lo)
        cols = np.asarray(cols, dtype=np.int64)
        self.rows.append(np.full(len(cols), r, dtype=np.int64))
        self.cols.append(cols)
        self.vals.append(np.broadcast_to(np.asarray(vals, dtype=float), (len(cols),)).copy())
        self.row_lo.append(lo)
        self.row_hi.append(hi)

    def add_pair_rows(
        self, a: np.ndarray, va: float, c: np.ndarray, vc: float, lo: float, hi: float
    ) -> None:
        """One row ``va * x[a[k]] + vc * x[c[k]]`` in [lo, hi] for every k (vectorised)."""
        k = len(a)
        first = len(self.row_lo)
        r = np.arange(first, first + k, dtype=np.int64)
        self.rows.append(np.concatenate([r, r]))
        self.cols.append(np.concatenate([a, c]).astype(np.int64))
        self.vals.append(np.concatenate([np.full(k, va), np.full(k, vc)]))
        self.row_lo.extend([lo] * k)
        self.row_hi.extend([hi] * k)

    def model(self, seconds: float | None, meter: Meter | None = None):
        """The LP as a ``highspy.Highs`` object (IPM with crossover, one thread, quiet),
        limited to ``seconds`` in the meter's units (module docstring)."""
        import highspy

        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("threads", 1)
        h.setOptionValue("solver", "ipm")  # with crossover: 4.1 s against 6.4 s (dual simplex)
        inf = highspy.kHighsInf
        lo, hi = np.concatenate(self.col_lo), np.concatenate(self.col_hi)
        hi = np.where(np.isinf(hi), inf, hi)
        h.addCols(self.n_cols, np.concatenate(self.cost), lo, hi, 0, [], [], [])
        rows, cols, vals = (np.concatenate(x) for x in (self.rows, self.cols, self.vals))
        order = np.argsort(rows, kind="stable")
        rows, cols, vals = rows[order], cols[order], vals[order]
        n_rows = len(self.row_lo)
        starts = np.searchsorted(rows, np.arange(n_rows)).astype(np.int32)
        rlo = np.array([-inf if np.isinf(x) else x for x in self.row_lo])
        rhi = np.array([inf if np.isinf(x) else x for x in self.row_hi])
        h.addRows(n_rows, rlo, rhi, len(vals), starts, cols.astype(np.int32), vals)
        if meter is not None and meter.virtual:  # the build draws from the same budget
            build = LP_BUILD_S * len(vals)
            meter.charge(build)
            seconds = None if seconds is None else seconds - build
        limit_lp(h, seconds, meter)
        return h

    def solve(self, seconds: float | None = None, meter: Meter | None = None) -> float | None:
        """The LP optimum; with binaries (``self.integer``), :func:`_branch_and_bound`'s bound.
        ``seconds`` in ``meter``'s units (module docstring)."""
        now = meter.now if meter is not None else time.perf_counter
        t0, w0 = now(), time.perf_counter()
        h = self.model(seconds, meter)
        value = _optimum(h, meter)
        self.root = (value, time.perf_counter() - w0)  # the LP without the binaries
        if value is None or not self.integer:
            return value
        left = None if seconds is None else seconds - (now() - t0)
        bound = _branch_and_bound(h, np.array(self.integer, dtype=np.int32), value, left, meter)
        return None if not np.isfinite(bound) else bound  # every case infeasible: no claim


def limit_lp(h: Any, seconds: float | None, meter: Meter | None = None) -> None:
    """Limit the next run of ``h`` to ``seconds`` in ``meter``'s units: HiGHS's ``time_limit``
    on the wall clock; iteration limits at the fixed rates on a work meter (module
    docstring), with its wall part, if any, as ``time_limit`` (a safety cap)."""
    if meter is None or not meter.virtual:
        if seconds is not None:
            h.setOptionValue("time_limit", h.getRunTime() + max(0.1, float(seconds)))
        return
    wall = meter.clock.stop.time_limit
    if wall is not None:  # HiGHS's clock runs over all runs of the object
        h.setOptionValue("time_limit", h.getRunTime() + max(0.05, meter.clock.time_left()))
    if seconds is None:
        return
    nnz = max(1, int(h.getNumNz()))
    budget = max(0.0, float(seconds))
    h.setOptionValue("ipm_iteration_limit", _iterations(budget / (LP_IPM_S * nnz)))
    h.setOptionValue("simplex_iteration_limit", _iterations(budget / (LP_SIMPLEX_S * nnz)))


def _iterations(count: float) -> int:
    return int(min(2**31 - 1, max(0, math.floor(count))))


def lp_work(h: Any) -> float:
    """Virtual seconds of the last run of ``h``: its IPM iterations at :data:`LP_IPM_S`, its
    simplex and crossover iterations at :data:`LP_SIMPLEX_S`, per nonzero."""
    info, nnz = h.getInfo(), max(1, int(h.getNumNz()))
    simplex = max(0, info.simplex_iteration_count) + max(0, info.crossover_iteration_count)
    return nnz * (LP_IPM_S * max(0, info.ipm_iteration_count) + LP_SIMPLEX_S * simplex)


def _optimum(h: Any, meter: Meter | None = None) -> float | None:
    import highspy

    h.run()
    if meter is not None:
        meter.charge(lp_work(h))
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    return float(h.getInfo().objective_function_value)


def _branch_and_bound(
    h: Any, binaries: np.ndarray, root: float, seconds: float | None, meter: Meter | None = None
) -> float:
    """Best-first branch and bound over the 0/1 columns ``binaries`` of the solved LP ``h``.

    Nodes fix some binaries (column bounds) and re-solve by dual simplex from the last basis.
    Every schedule satisfies the fixings of some open node or of an integral leaf, so the
    returned value, the least of the best integral leaf and the open nodes' parent values, is
    a valid lower bound when the search stops early (time limit) too. Decision: not HiGHS's own
    MIP solver, which spent 40 of its 85 s in sub-MIP heuristics on B-n6 (the 6 binaries need
    5 nodes); this loop needs nothing but the LP re-solves.

    ``seconds`` is in ``meter``'s units: on a work meter every node's simplex iterations are
    charged (:func:`lp_work`) and the search stops when they reach ``seconds``, a budget in
    deterministic work instead of wall time (and at the meter's wall cap, if any).
    """
    import heapq
    import itertools

    import highspy

    now = meter.now if meter is not None else time.perf_counter
    t0 = now()
    h.setOptionValue("solver", "simplex")
    best_leaf = np.inf
    heap: list[tuple[float, int, dict[int, float]]] = []
    ties = itertools.count()

    def branch(value: float, fixed: dict[int, float]) -> None:
        nonlocal best_leaf
        y = np.asarray(h.getSolution().col_value)[binaries]
        frac = np.abs(y - np.round(y))
        if frac.max() < 1e-6:
            best_leaf = min(best_leaf, value)
            return
        k = int(binaries[int(np.argmax(frac))])
        for v in (0.0, 1.0):
            heapq.heappush(heap, (value, next(ties), {**fixed, k: v}))

    branch(root, {})
    while heap:
        parent, _, fixed = heap[0]
        if parent >= best_leaf:
            return best_leaf  # every open node is at least as high
        left = None if seconds is None else seconds - (now() - t0)
        if (left is not None and left <= 0) or (meter is not None and meter.expired()):
            return min(best_leaf, parent)
        heapq.heappop(heap)
        lo = np.array([fixed.get(int(c), 0.0) for c in binaries])
        hi = np.array([fixed.get(int(c), 1.0) for c in binaries])
        h.changeColsBounds(len(binaries), binaries, lo, hi)
        limit_lp(h, left, meter)
        value = _optimum(h, meter)
        if value is None:
            if h.getModelStatus() != highspy.HighsModelStatus.kInfeasible:
                return min(best_leaf, parent)  # time limit or failure: stop, still valid
            continue  # no schedule with these fixings
        branch(value, fixed)
    return best_leaf


def first_charge_floor(compiled: CompiledInstance) -> np.ndarray:
    """Per robot, a lower bound (ds) on the duration of its first charge under
    ``charging=full``: it charges to ``e_max`` from at most ``e0`` (a compiled instance never
    has a leg or task with a net energy gain, :class:`CompiledInstance` refuses one, and robots
    harvest only while driving, SPEC section 2, so the battery never rises above ``e0`` before
    a charge), at most at the fastest charger's rate."""
    if compiled.n_chargers == 0:
        return np.zeros(compiled.n_robots, dtype=np.int64)
    gap = np.maximum(compiled.e_max - compiled.e0, 0).astype(np.int64)
    return gap // int(compiled.charge_rate.max())


def flow_lp_value(
    compiled: CompiledInstance,
    variant: Variant,
    seconds: float | None = None,
    split: bool = False,
    builder: _Builder | None = None,
    *,
    meter: Meter | None = None,
) -> float | None:
    """The LP optimum (ds), or None when the LP is infeasible, fails or runs out of time
    (``seconds`` in ``meter``'s units, module docstring).

    ``split`` (EA, ``charging=full``): one binary per robot, "charges at least once"; a robot
    that does not charge gets no charging time, one that does at least
    :func:`first_charge_floor` of it. Every schedule lies in one of these cases, so the bound
    of :func:`_branch_and_bound` (valid at any stop) is a lower bound; without binaries
    (:func:`splits` false) it is the plain LP.
    """
    m, n_r = compiled.n_tasks, compiled.n_robots
    if m == 0 or n_r == 0:
        return 0.0
    b = builder if builder is not None else _Builder()
    T = b.add_cols(1, 0.0, np.inf, 1.0)[0]
    fixed = variant.sequence == "fixed"
    aware = variant.aware and compiled.n_chargers > 0
    lt, ln = compiled.leg_time.astype(float), compiled.leg_net().astype(float)
    tt, tn = compiled.task_time.astype(float), compiled.task_net().astype(float)
    pick, drop, cnode = compiled.pick_node, compiled.drop_node, compiled.charger_node
    rho = float(compiled.charge_rate.max()) if compiled.n_chargers else 1.0
    orders = sorted(set(int(o) for o in compiled.order_of))
    cover: list[list[np.ndarray]] = [[] for _ in range(m)]
    w_at: list[list[np.ndarray]] = [[] for _ in range(compiled.n_chargers)]
    # predecessor pairs (a, j), a = -1 the robot's start
    pa, pj = [], []
    for j in range(m):
        for a in [-1] + [i for i in range(m) if i != j and (not fixed or i < j)]:
            pa.append(a)
            pj.append(j)
    pa_arr, pj_arr = np.array(pa), np.array(pj)
    n_arc = len(pa_arr)
    split = split and splits(compiled, variant)
    if split:
        floor = first_charge_floor(compiled)
        order_size = np.bincount(compiled.order_of, minlength=max(orders, default=0) + 1)
    for r in range(n_r):
        robot_w: list[tuple[int, float]] = []  # (charging-time column, its largest value)
        src = np.where(pa_arr < 0, int(compiled.start_node[r]), drop[np.maximum(pa_arr, 0)])
        dst = pick[pj_arr]
        x = b.add_cols(n_arc, 0.0, 1.0)
        ends = b.add_cols(m, 0.0, 1.0)
        t_x = lt[src, dst] + tt[pj_arr]
        d_x = ln[src, dst] + tn[pj_arr]
        time_cols, time_vals = [x], [t_x]
        en_cols, en_vals = [x], [d_x / rho]
        in_cols = [[x, pj_arr]]
        out_cols = [[x, pa_arr]]
        det: list[tuple[np.ndarray, np.ndarray, dict[int, int]]] = []
        if aware:
            e_max = float(compiled.e_max[r])
            for c in range(compiled.n_chargers):
                cn, rate = int(cnode[c]), float(compiled.charge_rate[c])
                z = b.add_cols(n_arc, 0.0, 1.0)
                t_z = lt[src, cn] + lt[cn, dst] + tt[pj_arr]
                d_z = ln[src, cn] + ln[cn, dst] + tn[pj_arr]
                # charging time (ds) at c before the tasks of each order, w <= e_max/rate * z
                w = {o: int(b.add_cols(1, 0.0, np.inf)[0]) for o in orders}
                for o in orders:
                    into = z[compiled.order_of[pj_arr] == o]
                    b.add_row(
                        np.append(into, w[o]),
                        np.append(np.full(len(into), -e_max / rate), 1.0),
                        -np.inf,
                        0.0,
                    )
                ws = np.array([w[o] for o in orders])
                if split:
                    robot_w += [(w[o], e_max / rate * int(order_size[o])) for o in orders]
                time_cols += [z, ws]
                time_vals += [t_z, np.ones(len(ws))]
                en_cols += [z, ws]
                en_vals += [d_z / rho, np.full(len(ws), -rate / rho)]
                in_cols.append([z, pj_arr])
                out_cols.append([z, pa_arr])
                det.append((z, t_z, w))
                w_at[c].append(ws)
        for j in range(m):
            ins = [cols[arc == j] for cols, arc in in_cols]
            outs = [cols[arc == j] for cols, arc in out_cols]
            inc, outc = np.concatenate(ins), np.concatenate(outs + [ends[[j]]])
            cover[j].append(inc)
            b.add_row(
                np.concatenate([inc, outc]),
                np.concatenate([np.ones(len(inc)), -np.ones(len(outc))]),
                0.0,
                0.0,
            )
        if split and floor[r] > 0:
            _charge_split(b, robot_w, float(floor[r]))
        starts = np.concatenate([cols[arc < 0] for cols, arc in out_cols])
        b.add_row(starts, np.ones(len(starts)), -np.inf, 1.0)
        tc, tv = np.concatenate(time_cols), np.concatenate(time_vals)
        b.add_row(np.append(tc, T), np.append(tv, -1.0), -np.inf, 0.0)
        if aware:
            ec = np.concatenate(en_cols + [ends])
            ev = np.concatenate(en_vals + [compiled.reserve.astype(float) / rho])
            b.add_row(ec, ev, -np.inf, float(compiled.e0[r]) / rho)
        for o in orders[:-1] if orders else []:
            # arcs into tasks of orders <= o (the last order is covered by the makespan row)
            mask = compiled.order_of[pj_arr] <= o
            cols_d = [x[mask]]
            vals_d = [t_x[mask]]
            for z, t_z, w in det:
                early = np.array([w[p] for p in orders if p <= o])
                cols_d += [z[mask], early]
                vals_d += [t_z[mask], np.ones(len(early))]
            b.add_row(
                np.concatenate(cols_d), np.concatenate(vals_d), -np.inf, float(compiled.deadline[o])
            )
    for j in range(m):
        cj = np.concatenate(cover[j])
        b.add_row(cj, np.ones(len(cj)), 1.0, 1.0)
    if aware:
        for c in range(compiled.n_chargers):
            cn = int(cnode[c])
            tail = float((lt[cn, pick] + tt).min())
            cap = float(compiled.capacity[c])
            wc = np.concatenate(w_at[c])
            b.add_row(np.append(wc, T), np.append(np.ones(len(wc)), -cap), -np.inf, -cap * tail)
    return b.solve(seconds, meter)


def _charge_split(b: _Builder, robot_w: list[tuple[int, float]], floor: float) -> None:
    """The binary ``y`` of one robot: each charging time ``w <= W * y`` (W its largest value),
    and ``sum(w) >= floor * y``."""
    y = int(b.add_cols(1, 0.0, 1.0)[0])
    b.integer.append(y)
    for col, big in robot_w:
        b.add_row(np.array([col, y]), np.array([1.0, -big]), -np.inf, 0.0)
    cols = np.array([c for c, _ in robot_w] + [y])
    vals = np.append(np.ones(len(robot_w)), -floor)
    b.add_row(cols, vals, 0.0, np.inf)


def splits(compiled: CompiledInstance, variant: Variant) -> bool:
    """Whether the charge split adds binaries (EA, ``charging=full``, some robot's first
    charge has a positive floor)."""
    return (
        variant.aware
        and variant.charging == "full"
        and compiled.n_chargers > 0
        and bool(first_charge_floor(compiled).max() > 0)
    )


def split_bounds(
    compiled: CompiledInstance,
    variant: Variant,
    seconds: float | None = None,
    *,
    meter: Meter | None = None,
) -> tuple[int, float, int, float]:
    """One build and solve for both rungs: (flow LP bound, its seconds, charge-split bound,
    total seconds); each 0 when nothing was proven in time (``seconds`` in ``meter``'s units,
    module docstring; the returned seconds are wall time)."""
    t0 = time.perf_counter()
    b = _Builder()
    value = flow_lp_value(compiled, variant, seconds, split=True, builder=b, meter=meter)
    root, root_s = b.root
    return _rounded(root), root_s, _rounded(value), time.perf_counter() - t0


def _rounded(value: float | None) -> int:
    if value is None:
        return 0
    return int(np.ceil(value - 1e-6 * max(1.0, abs(value))))


def flow_lp_bound(
    compiled: CompiledInstance,
    variant: Variant,
    seconds: float | None = None,
    *,
    meter: Meter | None = None,
) -> int:
    """:func:`flow_lp_value` rounded up safely (0 when the LP gives nothing in ``seconds``,
    in ``meter``'s units)."""
    return _rounded(flow_lp_value(compiled, variant, seconds, meter=meter))
