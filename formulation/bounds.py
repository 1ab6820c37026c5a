"""Valid lower bounds on the EASDST makespan (SPEC section 4), added to both exact models.

Each bound holds for every feasible schedule of the variant it is computed for, so adding
``makespan >= bound`` never cuts off an optimum:

* :func:`single_task_bound`: some robot must drive to task j's pick point and perform it. Any
  route from a start node to ``pick[j]`` takes at least the shortest-path time in the graph of
  all compiled legs (closed under Floyd-Warshall, so it holds even where ``leg_time`` breaks the
  triangle inequality, e.g. through turning times). Bound: ``max_j min_r dist[start_r, pick_j]
  + task_time[j]``.
* :func:`work_bound`: each task j costs its ``task_time`` plus one leg into ``pick[j]`` from a
  node the robot can be at just before it (a start node, the drop node of another task (an
  earlier one when ``sequence=fixed``), or a charger in EA). A robot's last task end is at least
  the sum of its tasks' costs and its charging time, and ``N * makespan`` is at least the sum of
  the robots' last task ends. For EA, the fleet must charge at least the net energy it
  consumes (task drains plus cheapest incoming leg drains) minus the energy it starts with,
  and charging q mJ takes at least ``q / max(charge_rate)`` ds. Bound: ``ceil((work +
  charge) / N)``.

* :func:`charger_bound` (EA): the same forced charge (at least ``deficit / max(charge_rate)``
  ds in total) must fit on the chargers, at most ``sum(capacity)`` at a time, and every charge
  is followed by at least a leg from a charger to some pick point and that task. Bound:
  ``ceil(charge / sum(capacity)) + min_{c, j} (leg_time[c, pick_j] + task_time[j])``.

Waiting costs time but no energy, so neither bound depends on waiting.

Stronger bounds (issue 13), each valid for the variant it is computed for:

* :func:`dp_single_bound`: the per-robot DP (:mod:`easdst.decoder.charging_dp`, monotone data)
  of each task alone is a lower bound on the end of any robot route containing that task, in
  any order; bound ``max_j min_r f'_r({j})`` (the single-task bound with energy and charging).
* :func:`formulation.flow_lp.flow_lp_bound`: the flow LP on the task graph (its docstring).
* ``flow-split`` (ladder only; EA, ``charging=full``): the same LP branched on one binary per
  robot, "charges at least once", a charging robot's first charge lasting at least
  ``(e_max - e0) / max(charge_rate)`` (:func:`formulation.flow_lp.split_bounds`; best-first
  branch and bound, valid when stopped early). The plain LP lets a robot buy a little energy
  for a little charging time; a full charge from 17 % of 20 Wh takes 1,125 s. Measured: B-n6
  EA 18587 -> 19471, the validation case 13831 -> 14739, a shipped small case 2853 -> 7420.
* :func:`partition_bound` (``sequence=fixed``): ``min`` over partitions of the tasks of
  ``max_r f_r(S_r)``, f_r the per-robot DP with charger capacity and Eq 17 relaxed (exact for
  ``charging=full`` and EU, the lazy-charging relaxation for ``partial``). It needs f_r on all
  2^M subsets and N * 3^M steps: affordable up to ``PARTITION_MAX_TASKS`` tasks.
* the EU relaxation: every bound of the EU variant holds for EA (EA only adds constraints);
  ``easdst bound --eu-seconds S`` also runs CP-SAT on the EU variant and keeps its proven
  bound (in the application layer: this module may not import the models that import it).

:func:`lower_bound` (what the exact models post as ``makespan >= LB``) takes the maximum of the
cheap bounds, the DP single-task bound and, when the LP is small enough to solve in about a
second (``LP_MAX_ARCS`` robot-arcs), the flow LP. :func:`bound_ladder` returns every bound with
its name, value, time and assumptions (``easdst bound`` prints it).

Budgets (SPEC section 13): only the flow LP and its charge split can be cut short; every other
rung runs to its end. :func:`bound_ladder` takes a :class:`easdst.stop.Stop`: under a work part
(deterministic seconds: the LPs' iterations and builds at the fixed rates of
:mod:`formulation.flow_lp`) the two LP rungs share that budget and the ladder is bit-identical
on any machine and load; a wall part (or ``lp_seconds``, the older spelling) caps them in wall
seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from easdst.compiled import CompiledInstance
from easdst.decoder.charging_dp import _NO_LIMIT, MODE_PARTIAL, RobotDP, _dp
from easdst.result import Variant
from easdst.stop import Clock, Meter, Stop

#: Flow LP included in :func:`lower_bound` up to this many robot-arcs (N * arcs per robot):
#: measured 0.5 s at M = 40, N = 6 (9,840); 4-7 s at M = 80 (19,440) on a loaded 2-core box.
LP_MAX_ARCS = 12_000
#: :func:`partition_bound` up to this many tasks (N * 3^M subset steps, 2^M DP runs per robot).
PARTITION_MAX_TASKS = 14


def shortest_times(compiled: CompiledInstance) -> np.ndarray:
    """All-pairs shortest travel time (ds) over empty legs and tasks (pick -> drop)."""
    dist = compiled.leg_time.astype(np.int64).copy()
    for j in range(compiled.n_tasks):
        p, d = int(compiled.pick_node[j]), int(compiled.drop_node[j])
        dist[p, d] = min(dist[p, d], int(compiled.task_time[j]))
    np.fill_diagonal(dist, 0)
    for k in range(compiled.n_nodes):
        dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
    return dist


def single_task_bound(compiled: CompiledInstance) -> int:
    """Latest over tasks of the earliest possible end of that task (see module docstring)."""
    if compiled.n_tasks == 0:
        return 0
    dist = shortest_times(compiled)
    reach = dist[np.ix_(compiled.start_node, compiled.pick_node)].min(axis=0)
    return int((reach + compiled.task_time).max())


def _predecessor_nodes(
    compiled: CompiledInstance, task: int, variant: Variant, robot: int | None = None
) -> list[int]:
    """Nodes from which a robot (any, or ``robot``) can drive its last leg into ``pick[task]``."""
    starts = compiled.start_node if robot is None else compiled.start_node[[robot]]
    nodes = [int(s) for s in starts]
    others = range(task) if variant.sequence == "fixed" else range(compiled.n_tasks)
    nodes += [int(compiled.drop_node[i]) for i in others if i != task]
    if variant.aware:
        nodes += [int(c) for c in compiled.charger_node]
    return nodes


def min_setup(compiled: CompiledInstance, variant: Variant, robot: int | None = None) -> np.ndarray:
    """Per task, the shortest leg into its pick point from a node that can precede it."""
    pick = compiled.pick_node
    return np.array(
        [
            min(
                int(compiled.leg_time[p, int(pick[j])])
                for p in _predecessor_nodes(compiled, j, variant, robot)
            )
            for j in range(compiled.n_tasks)
        ],
        dtype=np.int64,
    )


def min_setup_drain(
    compiled: CompiledInstance, variant: Variant, robot: int | None = None
) -> np.ndarray:
    """Per task, the smallest net drain of a leg into its pick point (any robot, or ``robot``)."""
    net = compiled.leg_net()
    return np.array(
        [
            min(
                int(net[p, int(compiled.pick_node[j])])
                for p in _predecessor_nodes(compiled, j, variant, robot)
            )
            for j in range(compiled.n_tasks)
        ],
        dtype=np.int64,
    )


def forced_charge_time(compiled: CompiledInstance, variant: Variant) -> int:
    """Least total charging time (ds) of the fleet: its net drain minus its initial energy."""
    if not variant.aware or not compiled.n_chargers or not compiled.n_tasks:
        return 0
    drain = int((compiled.task_net() + min_setup_drain(compiled, variant)).sum())
    deficit = drain - int(compiled.e0.sum())
    return max(0, -(-deficit // int(compiled.charge_rate.max())))


def charger_bound(compiled: CompiledInstance, variant: Variant) -> int:
    """Forced charging spread over the chargers' slots, then one leg and task (docstring)."""
    charge = forced_charge_time(compiled, variant)
    if charge == 0:
        return 0
    tail = min(
        int(compiled.leg_time[int(c), int(compiled.pick_node[j])]) + int(compiled.task_time[j])
        for c in compiled.charger_node
        for j in range(compiled.n_tasks)
    )
    return -(-charge // int(compiled.capacity.sum())) + tail


def work_bound(compiled: CompiledInstance, variant: Variant) -> int:
    """Total work (tasks, cheapest incoming legs, forced charging) spread over all robots."""
    if compiled.n_tasks == 0 or compiled.n_robots == 0:
        return 0
    work = int((compiled.task_time + min_setup(compiled, variant)).sum())
    total = work + forced_charge_time(compiled, variant)
    return -(-total // compiled.n_robots)


def cheap_bound(compiled: CompiledInstance, variant: Variant) -> int:
    """The best of the closed-form bounds (single task, work, charger)."""
    return max(
        single_task_bound(compiled), work_bound(compiled, variant), charger_bound(compiled, variant)
    )


def dp_single_bound(compiled: CompiledInstance, variant: Variant) -> int:
    """``max_j min_r f'_r({j})``: the DP of each task alone on its best robot (docstring)."""
    if compiled.n_tasks == 0:
        return 0
    dp = RobotDP(compiled, variant, monotone=True)
    best = 0
    for j in range(compiled.n_tasks):
        ends = [dp.bound(r, [j]) for r in range(compiled.n_robots)]
        finite = [e for e in ends if e is not None]
        if not finite:
            return compiled.horizon() + 1  # no robot can do task j at all: infeasible instance
        best = max(best, min(finite))
    return best


def arc_count(compiled: CompiledInstance, variant: Variant) -> int:
    """Robot-arcs of the flow LP (its size driver)."""
    m = compiled.n_tasks
    per_robot = m * (m + 1) // 2 if variant.sequence == "fixed" else m * m
    return compiled.n_robots * per_robot


def lower_bound(
    compiled: CompiledInstance,
    variant: Variant,
    lp_seconds: float | None = None,
    *,
    meter: Meter | None = None,
) -> int:
    """The best valid lower bound that is cheap enough to compute at every solve (docstring).

    ``lp_seconds`` caps the flow LP (an LP stopped by it contributes nothing, so the bound
    stays valid); None: no cap. Below 0.05 s it is skipped. It is in ``meter``'s units: wall
    seconds (HiGHS ``time_limit``) without a meter or on a wall meter, virtual seconds on a
    work meter (iteration limits, its work charged to the meter: :mod:`formulation.flow_lp`).
    """
    best = max(cheap_bound(compiled, variant), dp_single_bound(compiled, variant))
    if variant.aware:  # the EU relaxation: EA only adds constraints
        best = max(best, work_bound(compiled, Variant(variant.sequence, "full", "unaware")))
    if arc_count(compiled, variant) <= LP_MAX_ARCS and (lp_seconds is None or lp_seconds >= 0.05):
        from formulation.flow_lp import flow_lp_bound

        best = max(best, flow_lp_bound(compiled, variant, lp_seconds, meter=meter))
    return best


# ------------------------------------------------------------------ partition bound
@njit(cache=True)
def _min_max_partition(f: np.ndarray) -> int:
    """``min`` over ordered partitions (S_0..S_{N-1}) of ``max_r f[r, S_r]`` (f: int64[N, 2^M])."""
    n_r, n_sub = f.shape
    inf = np.int64(2**62)
    g = f[0].copy()
    for r in range(1, n_r):
        h = np.full(n_sub, inf, dtype=np.int64)
        for mask in range(n_sub):
            sub = mask
            best = inf
            while True:
                a = f[r, sub]
                b = g[mask ^ sub]
                v = a if a > b else b
                if v < best:
                    best = v
                if sub == 0:
                    break
                sub = (sub - 1) & mask
            h[mask] = best
        g = h
    return g[n_sub - 1]


@njit(cache=True)
def _subset_row(
    m: int,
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
    ch_cap: np.ndarray,
    mode: int,
) -> np.ndarray:
    """The DP value of one robot on every subset of the M tasks (2^62: infeasible)."""
    n_sub = 1 << m
    row = np.full(n_sub, np.int64(2**62), dtype=np.int64)
    empty = np.zeros(0, dtype=np.int64)
    ptr = np.zeros(len(ch_node) + 1, dtype=np.int64)
    seq = np.empty(m, dtype=np.int64)
    out = np.zeros((m, 4), dtype=np.int64)
    for mask in range(n_sub):
        k = 0
        for j in range(m):
            if mask >> j & 1:
                seq[k] = j
                k += 1
        end = _dp(
            seq[:k].copy(),
            start,
            e0,
            emax,
            leg_time,
            leg_net,
            pick,
            drop,
            ttime,
            tnet,
            reserve,
            due,
            np.zeros(k, dtype=np.int64),
            ch_node,
            ch_rate,
            ch_cap,
            empty,
            empty,
            ptr,
            mode,
            _NO_LIMIT,
            out[:k],
        )
        if end >= 0:
            row[mask] = end
    return row


def subset_values(compiled: CompiledInstance, variant: Variant) -> np.ndarray:
    """``f[r, mask]``: the per-robot DP bound of robot r on the task subset ``mask``."""
    m = compiled.n_tasks
    dp = RobotDP(compiled, variant)
    inf = np.int64(2**62)
    f = np.full((compiled.n_robots, 1 << m), inf, dtype=np.int64)
    if dp.mode != MODE_PARTIAL:  # the exact DP, in one compiled loop per robot
        for r in range(compiled.n_robots):
            f[r] = _subset_row(
                m,
                int(compiled.start_node[r]),
                int(compiled.e0[r]),
                int(compiled.e_max[r]),
                dp.leg_time,
                dp.leg_net,
                dp.pick,
                dp.drop,
                dp.ttime,
                dp.tnet,
                dp.reserve,
                dp.due,
                dp.ch_node,
                dp.ch_rate,
                dp.ch_cap,
                dp.mode,
            )
        return f
    for r in range(compiled.n_robots):
        for mask in range(1 << m):
            tasks = [j for j in range(m) if mask >> j & 1]
            value = dp.bound(r, tasks)
            if value is not None:
                f[r, mask] = value
    return f


def partition_bound(compiled: CompiledInstance, variant: Variant) -> int | None:
    """The DP min-max partition bound (``sequence=fixed``; None when not affordable)."""
    if variant.sequence != "fixed" or compiled.n_tasks > PARTITION_MAX_TASKS:
        return None
    if compiled.n_tasks == 0:
        return 0
    value = int(_min_max_partition(subset_values(compiled, variant)))
    return value if value < 2**62 else compiled.horizon() + 1


# ------------------------------------------------------------------ the ladder
@dataclass(frozen=True)
class Bound:
    """One rung of :func:`bound_ladder`: a valid lower bound, its cost and what it assumes.

    ``seconds`` is wall time (information); ``work`` the deterministic seconds the rung was
    charged under a work rule (None otherwise, and for rungs that always run to their end).
    """

    name: str
    value: int | None
    seconds: float
    assumes: str
    work: float | None = None


def _timed(name: str, assumes: str, fn: object) -> Bound:
    t0 = time.perf_counter()
    value = fn()  # type: ignore[operator]
    return Bound(name, None if value is None else int(value), time.perf_counter() - t0, assumes)


def _lp_meter(stop: Stop | None, lp_seconds: float | None) -> tuple[Meter | None, float | None]:
    """The meter of the LP rungs and their budget in its units: the work part of ``stop``
    (virtual seconds), else the tighter of its wall part and ``lp_seconds``."""
    if stop is None:
        return None, lp_seconds
    if lp_seconds is not None and stop.work is None:
        stop = stop | Stop(time_limit=lp_seconds)
    meter = Meter(Clock(stop))
    if meter.virtual:
        return meter, meter.limit(0.0)
    return meter, stop.time_limit


def bound_ladder(
    compiled: CompiledInstance,
    variant: Variant,
    lp: bool = True,
    partition: bool = True,
    lp_seconds: float | None = None,
    *,
    stop: Stop | None = None,
) -> list[Bound]:
    """Every valid lower bound of ``compiled`` for ``variant``, each with its time and assumptions.

    Parameters
    ----------
    compiled
        The instance.
    variant
        The variant the bounds hold for.
    lp
        Include the flow LP (its size grows with N * M^2).
    partition
        Include the partition bound when affordable (``PARTITION_MAX_TASKS``).
    lp_seconds
        Wall time limit of the flow LP (None: none); a limit hit gives no value.
    stop
        The ladder's stop rule (SPEC section 13), shared by the flow LP and the flow split
        (the only rungs that can be cut short). A work part is deterministic seconds (the LPs'
        iterations and builds at the rates of :mod:`formulation.flow_lp`): the ladder is then
        bit-identical on any machine and load, ``lp_seconds`` is ignored and a wall part is a
        safety cap only. Without a work part the wall part and ``lp_seconds`` cap the LPs, the
        tighter winning. Each LP rung's ``work`` is what it was charged (the flow LP and the
        flow split share one build and solve: both show its total).
    """
    meter, lp_budget = _lp_meter(stop, lp_seconds)
    eu = Variant(variant.sequence, "full", "unaware")
    rungs = [
        _timed(
            "single-task",
            "some robot drives to each task and performs it",
            lambda: single_task_bound(compiled),
        ),
        _timed(
            "work",
            "total task, setup and forced charging time over N robots",
            lambda: work_bound(compiled, variant),
        ),
        _timed(
            "charger",
            "forced charging over the chargers' slots, then a leg and a task",
            lambda: charger_bound(compiled, variant),
        ),
        _timed(
            "dp-single",
            "per-robot DP of each task alone (capacity relaxed)",
            lambda: dp_single_bound(compiled, variant),
        ),
    ]
    if lp:
        from formulation.flow_lp import flow_lp_bound, split_bounds, splits

        seq = (
            "forward arcs (fixed order)"
            if variant.sequence == "fixed"
            else "all arcs, cycles allowed"
        )
        what = f"LP: a path per robot, {seq}, prefix deadlines, energy balance, charger load"
        virtual = meter is not None and meter.virtual
        spent = 0.0 if meter is None else meter.spent
        if splits(compiled, variant):
            lp_value, lp_s, split_value, split_s = split_bounds(
                compiled, variant, lp_budget, meter=meter
            )
            work = meter.spent - spent if virtual and meter is not None else None
            rungs.append(Bound("flow-lp", lp_value or None, lp_s, what, work))
            rungs.append(
                Bound(
                    "flow-split",
                    split_value or None,
                    split_s,
                    "the flow LP branched on each robot charging or not (full charging: a "
                    "first charge lasts at least (e_max - e0) / rate)",
                    work,
                )
            )
        else:
            rung = _timed(
                "flow-lp",
                what,
                lambda: flow_lp_bound(compiled, variant, lp_budget, meter=meter) or None,
            )
            if virtual and meter is not None:
                rung = Bound(rung.name, rung.value, rung.seconds, rung.assumes, meter.spent)
            rungs.append(rung)
    if variant.aware:
        rungs.append(
            _timed(
                "eu-work",
                "EU relaxation: work bound without energy",
                lambda: work_bound(compiled, eu),
            )
        )
    if partition and variant.sequence == "fixed" and compiled.n_tasks <= PARTITION_MAX_TASKS:
        what = "exact" if variant.charging == "full" or not variant.aware else "lazy-charging"
        rungs.append(
            _timed(
                "dp-partition",
                f"min over partitions of max per-robot DP ({what}; capacity and Eq 17 relaxed)",
                lambda: partition_bound(compiled, variant),
            )
        )
    return rungs


def best_bound(rungs: list[Bound]) -> Bound:
    """The rung with the largest value."""
    return max((b for b in rungs if b.value is not None), key=lambda b: b.value or 0)
