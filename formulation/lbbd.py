"""Logic-based Benders decomposition for ``sequence=fixed`` (registry name ``lbbd``, issue 13).

The shape is that of Tran & Beck (ECAI 2012) and Tran, Araujo & Beck (IJOC 2016) for unrelated
parallel machines with sequence-dependent setups and makespan, with the charging stations
checked by CP as in Lam, Desaulniers & Stuckey (C&OR 2022):

* **Master** (CP-SAT): the assignment ``x[r, j]`` and the makespan T, with valid relaxations
  (per robot: work of its tasks with their cheapest incoming legs plus the charging its net drain
  forces, ``T >= ...``; the same per order prefix ``<= deadline``; robot-task pairs the DP rules
  out), ``T <= incumbent - 1`` (we only look for better schedules: an infeasible master proves
  the incumbent optimal), and the cuts below. Its best bound is a valid lower bound.
* **DP cuts**: for a master assignment, each robot's exact cost with charger capacity and Eq 17
  relaxed is the per-robot DP (:mod:`easdst.decoder.charging_dp`). On the *monotone* data its
  value f'(S) holds for every superset of S, so ``T >= f'(S)`` is enforced by the conjunction
  of ``x[r, j], j in S``; S is first shrunk greedily while f' stays above the master's T
  (Tran & Beck's cut strengthening). On the exact data, ``T >= f(S)`` is enforced only when r
  gets exactly S.
* **Subproblem** (CP-SAT, :func:`fixed_assignment_model`): when no DP cut applies, the
  assignment is solved exactly: per robot its chain of tasks in global order with one optional
  detour before each, the chargers' cumulatives, deadlines and the order sequence (Eq 17). Its
  optimum z gives the no-good ``T >= z`` enforced by the whole assignment (``x = x*``).
* **Incumbent**: the best of the warm start (``options.warm_start``), the greedy dispatch (its
  assignment re-timed by the DP, and its decoded schedule as it is), and
  large-neighbourhood moves over the assignment (move a task off the latest robot, swap two
  tasks) evaluated by the DP; a schedule is built robot by robot, each DP respecting the
  bookings of the robots before it (SPEC 5 earliest fit), and Eq 17 is repaired by release
  times (the wait repair); then the best assignment is solved exactly by the subproblem.
* **Root bound**: the ladder of :mod:`formulation.bounds` (flow LP, and the DP partition bound
  when M <= 12) and, for ``charging=full`` and EU, the bisection column-generation bound of
  :mod:`formulation.colgen` (routes priced by the DP over the acyclic task graph).
* **Early rush** (small instances whose fleet must charge, ``charging=full``, M <=
  ``RUSH_MAX_TASKS``, N <= ``RUSH_MAX_ROBOTS``): instead of the master, :mod:`formulation.rush`
  lists every partition below a target with a bound that adds the chargers' capacity for the
  robots' first charges, and each candidate, in bound order, is refuted by its capacity-only
  chain value (:mod:`formulation.chains`: exact without Eq 17, under 1 ms) or else solved
  exactly by the subproblem; the incumbent falls as they are solved, and when the next
  candidate's bound reaches it, it is optimal (measured: the N = 4 frontier proven at M = 10,
  12, 14, 16, results/exact/). The target is the incumbent when that listing finishes in a
  share of the time, else it climbs in stages from the bound, as far per stage as the last two
  predict (:func:`_rush_phase`), and every stage that decides its candidates raises the bound
  to its target.
* **Warm start**: the warm start's own schedule is kept as an incumbent (when it reads back
  into robot plans that verify), besides its assignment re-timed by the DP; the registry
  chains ``ig -> lbbd`` with ``--param warm_ig=SECONDS`` (:mod:`easdst.solvers`: this layer may
  not import ``heuristics/``).

Decision (master): the CP-SAT master over assignments, not column generation with bisection:
the DP prices a given subset in microseconds, but pricing new columns is a resource-constrained
shortest path with energy labels over subsets (an RCSPP per robot and dual vector), which we did
not build in the time given; the master with strengthened DP cuts is the smaller step. Measured
results and the gaps it leaves are in ``results/exact/certified_gap.md``.

``options.params`` (:class:`LbbdParams`): ``partition`` (default True) adds the DP min-max
partition bound at the root when M <= 12, ``rush`` (default True) the early-rush enumeration
(tests switch both off to exercise the master and the subproblems); ``warm_ig`` is read by the
registry, which runs ``ig`` first. ``stats["params"]`` records the keys given.

Budget (SPEC section 13): one stop rule, ``options.stop`` (default 60 s of wall time), read
through an :class:`easdst.stop.Meter`: every phase's deadline, share and CP-SAT limit is in its
``now()`` units. With a wall part only, that is wall seconds from ``options.t0`` and every
CP-SAT call gets at most what is left. With a work part (``stop.work``, deterministic seconds)
``now()`` is **virtual seconds**: each CP-SAT call is limited by and charged its deterministic
time, and every other step is charged at a fixed rate (the ``*_S`` constants below: DP calls,
LNS moves, chain-value refutations, model builds, the rush's nodes and tables, the LPs' and
pricings' work of :mod:`formulation.flow_lp` and :mod:`formulation.colgen`), so a run with a
seed is bit-identical on every machine and load; a wall part beside it is a safety cap that
ends the solve wherever it is checked (``stop_reason = "time"``). ``no_improvement`` counts
master rounds (or LNS restarts above :data:`MASTER_MAX_TASKS`) without a better schedule;
``first_feasible`` returns the start schedule.

Status (:class:`easdst.result.Status`): ``optimal`` only when the bound reaches the
objective; ``feasible`` otherwise (with the best schedule and the best valid bound: the root
ladder, the master's bound); ``infeasible`` only with a proof (the master's, or a valid bound
above the latest deadline, as in the exact models' frame: :func:`_no_schedule`);
``no_solution`` without a schedule and without a proof. The incumbent trace is ``Result.trace`` (an
:class:`easdst.result.IncumbentLog`), ending at the objective.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from ortools.sat.python import cp_model
from pydantic import Field

from easdst.compiled import CompiledInstance
from easdst.decoder.charging_dp import Charge, RobotDP, RobotPlan
from easdst.decoder.greedy import greedy_assignment
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.params import SolverParams
from easdst.result import IncumbentLog, Result, RobotSchedule, Schedule, Status, Variant
from easdst.stop import Clock, Meter, Stop, StopReason
from easdst.verify import verify
from formulation.bounds import (
    LP_MAX_ARCS,
    arc_count,
    lower_bound,
    min_setup,
    min_setup_drain,
    partition_bound,
)


class LbbdParams(SolverParams):
    """The settings of ``lbbd`` (module docstring)."""

    partition: bool = True
    """Add the DP min-max partition bound at the root (M <= 12)."""
    rush: bool = True
    """Run the early-rush enumeration on small instances whose fleet must charge."""
    warm_ig: float = Field(0.0, ge=0)
    """Seconds of ``ig`` first, whose schedule warm-starts ``lbbd`` (read by the registry)."""


DEFAULT_TIME_LIMIT = 60.0
#: Shares of the time limit: LNS on the incumbent, exact polish of its assignment (CP-SAT),
#: the column-generation bound (:mod:`formulation.colgen`); the master gets the rest.
LNS_SHARE = 0.4
LP_SHARE = 0.25
POLISH_SHARE = 0.05
COLGEN_SHARE = 0.3
#: The same two shares after a warm start (``ig``'s schedule, issue 13): the LNS then gains
#: little (measured, Scenario B N = 6: 19973 -> 19942 in 50 s) and the column bound needs the
#: time (validation case, load 5-6: one bisection step took 10.6 s; 16.5 s proved nothing).
WARM_LNS_SHARE = 0.2
WARM_COLGEN_SHARE = 0.45
#: Seconds kept free at the end for model building, reading and verifying (measured: a
#: master loop at M = 15 overran a 60 s limit by 2.2 s without it, at load 10).
SAFETY_S = 1.0
#: For M <= MASTER_MAX_TASKS the master loop runs until this share of the limit, then the full
#: CP-SAT model hinted with the incumbent gets the rest (measured: at the N = 4 frontier the
#: master's bound stalls near the DP partition bound, 6178 against 6963 at M = 10, where CP-SAT
#: alone proves optimality in 10 s).
MASTER_UNTIL = 0.55
#: Above this many tasks the master is skipped and the rest of the time goes to LNS: measured
#: on Scenario A, M = 15..40 in 60 s, the master's bound never rose above the root bound.
MASTER_MAX_TASKS = 24
#: The column-generation bound only up to this many tasks (measured, 60 s at load 4-16: it
#: raised the bound over the flow LP at Scenario A M = 15..40 and the validation case (M = 50,
#: N = 4: 13831 -> 14524), never at Scenario A M = 45..80 or at M = 100, where one pricing round
#: took 95 s; above it, its time goes to the LNS).
COLGEN_MAX_TASKS = 50
#: With the early-rush enumeration (:mod:`formulation.rush`): the LNS share before it.
RUSH_LNS_SHARE = 0.1
#: Search nodes per second of time left that the compiled enumeration may visit: a safety
#: net above any measured speed (1.7e7/s on one thread at load 5); the time limit itself is
#: kept by the search's own clock checks (:func:`formulation.rush._search`).
RUSH_NODES_PER_S = 50_000_000
#: The early rush's targets rise by this fraction of the root gap per stage
#: (:func:`_rush_phase`; the search grows steeply with the target, so the last stage costs
#: most: measured at paper-c N = 6, M = 16, load 8: 0.3 s at 4574, 2.4 s at 4840, 58 s at 5000).
RUSH_STAGES = 16
#: Before the stages, one search at the incumbent gets this share of the time left, with at
#: most this many robots: it completes in 4-6 s at the N = 4 frontier, M = 16 (load 5),
#: where the stages would repeat work; at paper-c N = 6, M = 16 it was cut at 15-16 s on all
#: five seeds (load 7-9), time the stages need.
RUSH_DIRECT_SHARE = 0.15
RUSH_DIRECT_MAX_ROBOTS = 4
#: A stage may jump past one step when the search below its target is predicted to take at
#: most this share of the time left (:func:`_next_target`; the prediction extrapolates the
#: last two stages, so the share leaves room for it to be off by 2x).
RUSH_JUMP_SHARE = 0.5
#: ... and only from stages of at least this many seconds each (tiny ones mispredicted: at
#: seed 0, two stages of 0.07 and 0.02 s led to a jump that listed more than 200,000
#: candidates and ended the phase, measured 2026-12-17 at load 2).
RUSH_JUMP_MIN_S = 1.0
#: ... and by at most this many steps (about 8x the work of one step: at seed 3 a jump of 8
#: steps to a far incumbent, 5107 -> 5474, was predicted at 220 s and not done in 331 s).
RUSH_JUMP_MAX_STEPS = 3
#: The listing keeps at most this many candidates (the chain value refutes them at about
#: 0.5 ms each; 200,000 overflowed at seed 0 with a target 30 ds above the incumbent found),
#: and no more than turning them into assignments (:data:`RUSH_CANDIDATE_S` each, not
#: interruptible) would take of this share of the time left (a 10 s limit: 227,000).
RUSH_MAX_CANDIDATES = 1_000_000
RUSH_CANDIDATE_SHARE = 0.25
#: The early rush only when its tables (:data:`RUSH_TABLE_S` per robot and subset, not
#: interruptible) are predicted to take at most this share of the time left (N = 6, M = 16:
#: about 3 s, which alone broke a 1 s limit).
RUSH_TABLE_SHARE = 0.5
#: The flow LP in the solve only up to this many robot-arcs (measured: 19,440 at Scenario A
#: M = 80 solved in its 15 s share, 30,300 at Scenario B N = 6 did not, nor any larger).
LP_SOLVE_MAX_ARCS = 25_000

# Work rates (module docstring, "Budget"): virtual seconds charged per step under a work rule,
# measured once on this machine (2 cores, one thread, at load 2-2.5 from other work: the
# least of 3 repeats) so that one virtual second is roughly one second there; CP-SAT calls
# are charged their own deterministic time. Checked end to end: LNS for 1 virtual second took
# 0.69-1.38 wall seconds on synthetic N = 3, M = 14, paper-c N = 4/6, M = 12/16 and paper-a
# M = 40, full and partial charging.
#: A per-robot DP call (``RobotDP.solve`` or ``bound``): a fixed part (measured 8-20 us, most
#: of it Python), and a part per task of the sequence and option (direct or a charger; 1.5-6
#: us, partial charging the dearest).
DP_CALL_S = 1.2e-5
DP_TASK_S = 2.0e-6
#: ... and per charger booking it must fit around (``Evaluator.evaluate``'s later robots).
DP_BOOKING_S = 1.0e-7
#: One LNS move's own work besides its two DP calls (copies, draws).
LNS_MOVE_S = 1.5e-5
#: One ``Evaluator.evaluate`` besides its DP calls (ordering, bookings; 200 random
#: assignments took 0.44-1.46x their charge).
EVALUATE_S = 3.0e-5
#: One chain-value refutation (:mod:`formulation.chains`; measured 0.07-0.10 ms per call on
#: 300 early-rush candidates, paper-c N = 4, M = 10-14).
CHAIN_S = 8.0e-5
#: Building one CP-SAT model: the subproblem per task and option (direct or a charger;
#: measured 49-79 us, paper-c N = 4/6, M = 10-14) and the master per assignment variable
#: (26-49 us).
SUBPROBLEM_BUILD_S = 6.0e-5
MASTER_BUILD_S = 3.0e-5
#: The greedy start (assignment and decode) besides its DP calls, per task (76-141 us).
GREEDY_S = 8.0e-5
#: The DP partition bound, per robot and 3^M min-max step (29-127 ns, M = 10-14).
PARTITION_S = 5.0e-8
#: The early rush (:func:`_rush_phase`): search nodes per virtual second (measured 2.6e7-3.1e7
#: per second of the compiled search alone; the wall safety net :data:`RUSH_NODES_PER_S` is
#: far above it), each listed candidate turned into an assignment (11-12 us), the tables
#: (subset values, first-charge options: 7.4-10.7 us per robot and subset), and a search's
#: own rows of them (0.05-0.33 us per robot and subset).
RUSH_WORK_NODES_PER_S = 2.5e7
RUSH_CANDIDATE_S = 1.1e-5
RUSH_TABLE_S = 8.0e-6
RUSH_SETUP_S = 3.0e-7
#: Each CP-SAT call besides its deterministic time (copying the model, setting up the search:
#: 196 master and subproblem calls at paper-c N = 4, M = 12 each took 1.4-4 ms more wall time
#: than their deterministic time, median 2.2 ms). CP-SAT's deterministic second itself ran at
#: 2.3-4 wall seconds on this machine for the full model, which is its unit, not ours to scale.
CPSAT_CALL_S = 2.0e-3


# ============================================================================ the budget
@dataclass
class _Run:
    """What every phase of one solve shares (module docstring, "Budget"): the meter of its stop
    rule, the incumbent log, the stats, and which part of the rule ended it early."""

    meter: Meter
    log: IncumbentLog
    stats: dict[str, Any]
    no_improvement: int | None = None
    ended: StopReason | None = None

    @property
    def safety(self) -> float:
        """Seconds kept free at the end: :data:`SAFETY_S` on the wall clock, none in virtual
        seconds (no wall limit is at stake there)."""
        return 0.0 if self.meter.virtual else SAFETY_S

    def out(self, deadline: float) -> bool:
        """True when ``deadline`` (``meter.now()`` units) or the wall safety cap has passed."""
        if self.meter.virtual and self.meter.expired():
            self.ended = StopReason.TIME
            return True
        return self.meter.now() >= deadline

    def record(self, best: Evaluated | None) -> None:
        """Log ``best`` in the incumbent trace (ignored unless it improves)."""
        if best is not None:
            self.log.record(best.makespan)


def _charge_cpsat(meter: Meter, solver: cp_model.CpSolver) -> None:
    """Charge a finished CP-SAT call: its deterministic time and :data:`CPSAT_CALL_S`."""
    meter.charge_cpsat(solver.response_proto)
    meter.charge(CPSAT_CALL_S)


class _MeteredDP(RobotDP):
    """The per-robot DP, each call charged to ``meter`` (:data:`DP_CALL_S`, :data:`DP_TASK_S`,
    :data:`DP_BOOKING_S`; a no-op on the wall clock)."""

    def __init__(
        self,
        compiled: CompiledInstance,
        variant: Variant | None = None,
        monotone: bool = False,
        meter: Meter | None = None,
    ) -> None:
        super().__init__(compiled, variant, monotone)
        self.meter = meter
        self.options = 1 + len(self.ch_node)

    def _charge(self, tasks: Any, bookings: Any = None) -> None:
        if self.meter is not None and self.meter.virtual:
            books = sum(len(v) for v in bookings.values()) if bookings else 0
            cost = DP_CALL_S + DP_TASK_S * len(tasks) * self.options + DP_BOOKING_S * books
            self.meter.charge(cost)

    def solve(  # type: ignore[override]
        self,
        robot: int,
        tasks: Any,
        bookings: Any = None,
        release: Any = None,
        limit: int | None = None,
    ) -> RobotPlan | None:
        self._charge(tasks, bookings)
        return super().solve(robot, tasks, bookings=bookings, release=release, limit=limit)

    def bound(self, robot: int, tasks: Any) -> int | None:
        self._charge(tasks)
        return super().bound(robot, tasks)


# ============================================================================ evaluation
@dataclass
class Evaluated:
    """A feasible schedule of an assignment: makespan, the robots' plans, the schedule."""

    makespan: int
    assign: tuple[int, ...]
    plans: list[RobotPlan]

    def schedule(self, compiled: CompiledInstance) -> Schedule:
        return Schedule([RobotSchedule(p.robot, p.events(compiled)) for p in self.plans])


class Evaluator:
    """Turns an assignment into a capacity- and Eq 17-feasible schedule with the DP; its DP
    calls and evaluations are charged to ``meter`` (module docstring, "Budget")."""

    def __init__(
        self, compiled: CompiledInstance, variant: Variant, meter: Meter | None = None
    ) -> None:
        self.compiled, self.variant = compiled, variant
        #: the solve's meter (a wall clock without a limit when none is given)
        self.meter = meter if meter is not None else Meter(Clock())
        self.dp = _MeteredDP(compiled, variant, meter=self.meter)

    def tasks_of(self, assign: np.ndarray) -> list[list[int]]:
        return [
            [int(j) for j in np.flatnonzero(assign == r)] for r in range(self.compiled.n_robots)
        ]

    def relaxed_ends(self, assign: np.ndarray) -> list[int | None]:
        """Each robot's DP end with capacity and Eq 17 relaxed (None: infeasible)."""
        return [self.dp.end(r, ts) for r, ts in enumerate(self.tasks_of(assign))]

    def evaluate(self, assign: np.ndarray, limit: int | None = None) -> Evaluated | None:
        """A feasible schedule of ``assign`` (robots booked in order of first charge), or None."""
        compiled = self.compiled
        self.meter.charge(EVALUATE_S)
        tasks = self.tasks_of(assign)
        free = [self.dp.solve(r, ts, limit=limit) for r, ts in enumerate(tasks)]
        if any(p is None for p in free):
            return None
        order = sorted(
            range(compiled.n_robots),
            key=lambda r: min((c.start for c in free[r].charges), default=1 << 60),  # type: ignore[union-attr]
        )
        plans: list[RobotPlan | None] = [None] * compiled.n_robots
        release: list[list[int]] = [[0] * len(ts) for ts in tasks]
        books: dict[int, list[tuple[int, int]]] = {}
        for r in order:
            plan = self.dp.solve(r, tasks[r], bookings=books, limit=limit)
            if plan is None:
                return None
            plans[r] = plan
            for c, s, e in plan.bookings(compiled):
                books.setdefault(c, []).append((s, e))
        done = [p for p in plans if p is not None]
        if compiled.ordered_orders and not self._repair_sequence(done, tasks, release, limit):
            return None
        makespan = max((p.end for p in done), default=0)
        if limit is not None and makespan >= limit:
            return None
        return Evaluated(makespan, tuple(int(a) for a in assign), done)

    def _completions(self, plans: list[RobotPlan]) -> dict[int, tuple[int, int, int]]:
        """Per order: (completion, robot, position) of its latest task."""
        out: dict[int, tuple[int, int, int]] = {}
        for p in plans:
            for k, (j, s) in enumerate(zip(p.tasks, p.starts, strict=True)):
                m, end = int(self.compiled.order_of[j]), s + int(self.compiled.task_time[j])
                if m not in out or end > out[m][0]:
                    out[m] = (end, p.robot, k)
        return out

    def _repair_sequence(
        self,
        plans: list[RobotPlan],
        tasks: list[list[int]],
        release: list[list[int]],
        limit: int | None,
    ) -> bool:
        """Eq 17 by delays: the latest task of an early order is released later (wait repair)."""
        compiled = self.compiled
        by_robot = {p.robot: i for i, p in enumerate(plans)}
        for _ in range(4 * compiled.n_orders + 4):
            comp = self._completions(plans)
            orders = sorted(comp)
            bad = next(
                (m for a, m in zip(orders, orders[1:], strict=False) if comp[m][0] < comp[a][0]),
                None,
            )
            if bad is None:
                return True
            prev = comp[orders[orders.index(bad) - 1]][0]
            best: tuple[int, int, RobotPlan, list[int]] | None = None
            for p in plans:
                ks = [k for k, j in enumerate(p.tasks) if int(compiled.order_of[j]) == bad]
                if not ks:
                    continue
                k = ks[-1]
                rel = list(release[p.robot])
                rel[k] = max(rel[k], prev - int(compiled.task_time[p.tasks[k]]))
                books: dict[int, list[tuple[int, int]]] = {}
                for q in plans:
                    if q.robot != p.robot:
                        for c, s, e in q.bookings(compiled):
                            books.setdefault(c, []).append((s, e))
                new = self.dp.solve(
                    p.robot, tasks[p.robot], bookings=books, release=rel, limit=limit
                )
                if new is not None and (best is None or new.end < best[0]):
                    best = (new.end, p.robot, new, rel)
            if best is None:
                return False
            _, r, new, rel = best
            release[r] = rel
            plans[by_robot[r]] = new
        return False


# ============================================================================ subproblem
def fixed_assignment_model(
    compiled: CompiledInstance,
    variant: Variant,
    assign: np.ndarray,
    lower: int,
    upper: int,
) -> tuple[cp_model.CpModel, dict[str, Any]]:
    """CP-SAT model of one fixed assignment (``sequence=fixed``), makespan in [lower, upper].

    Per robot a chain of its tasks in global order; before each task exactly one of direct or a
    detour to charger c (charge ``q`` mJ in ``ceil(q / rate)`` ds, ``charging=full``: to
    e_max); energies exact as compiled; the chargers' cumulatives; deadlines (Eq 15); the
    order sequence (Eq 17); makespan = latest task end (Eq 14).
    """
    md = cp_model.CpModel()
    h = upper
    net, tnet = compiled.leg_net(), compiled.task_net()
    aware = variant.aware
    v: dict[str, Any] = {"start": {}, "choice": {}, "cs": {}, "q": {}}
    ivs: dict[int, list[Any]] = {c: [] for c in range(compiled.n_chargers)}
    ends = []
    for r in range(compiled.n_robots):
        seq = [int(j) for j in np.flatnonzero(assign == r)]
        emax = int(compiled.e_max[r])
        prev_t: Any = 0
        prev_e: Any = int(compiled.e0[r])
        node = int(compiled.start_node[r])
        for j in seq:
            pick = int(compiled.pick_node[j])
            due = min(h, int(compiled.deadline[compiled.order_of[j]]))
            start = md.new_int_var(0, max(due - int(compiled.task_time[j]), -1), f"s{j}")
            v["start"][j] = start
            direct = md.new_bool_var(f"d{j}")
            choices = [direct]
            md.add(start >= prev_t + int(compiled.leg_time[node, pick])).only_enforce_if(direct)
            e_in: Any = md.new_int_var(0, emax, f"ein{j}") if aware else None
            if aware:
                md.add(e_in == prev_e - int(net[node, pick])).only_enforce_if(direct)
                for c in range(compiled.n_chargers):
                    on = md.new_bool_var(f"c{j},{c}")
                    choices.append(on)
                    cn, rate = int(compiled.charger_node[c]), int(compiled.charge_rate[c])
                    q = md.new_int_var(0, emax, f"q{j},{c}")
                    dmax = compiled.charge_time(c, emax)
                    dur = md.new_int_var(0, dmax, f"dur{j},{c}")
                    cs = md.new_int_var(0, h, f"cs{j},{c}")
                    ce = md.new_int_var(0, h + dmax, f"ce{j},{c}")
                    arr = prev_e - int(net[node, cn])
                    md.add(arr >= 0).only_enforce_if(on)
                    if variant.charging == "full":
                        md.add(arr + q == emax).only_enforce_if(on)
                    else:
                        md.add(arr + q <= emax).only_enforce_if(on)
                    md.add(rate * dur >= q).only_enforce_if(on)
                    md.add(rate * dur <= q + rate - 1).only_enforce_if(on)
                    md.add(cs >= prev_t + int(compiled.leg_time[node, cn])).only_enforce_if(on)
                    md.add(start >= ce + int(compiled.leg_time[cn, pick])).only_enforce_if(on)
                    md.add(e_in == arr + q - int(net[cn, pick])).only_enforce_if(on)
                    ivs[c].append(md.new_optional_interval_var(cs, dur, ce, on, f"i{j},{c}"))
                    v["choice"][j, c], v["cs"][j, c], v["q"][j, c] = on, cs, q
                md.add(e_in - int(tnet[j]) >= int(compiled.reserve[j]))
            md.add_exactly_one(choices)
            v["choice"][j, -1] = direct
            end = start + int(compiled.task_time[j])
            ends.append(end)
            prev_t = end
            prev_e = (e_in - int(tnet[j])) if aware else 0
            node = int(compiled.drop_node[j])
    for c, lst in ivs.items():
        if len(lst) > int(compiled.capacity[c]):
            md.add_cumulative(lst, [1] * len(lst), int(compiled.capacity[c]))
    if compiled.ordered_orders:
        orders = [m for m in range(compiled.n_orders) if len(compiled.tasks_of_order(m))]
        comp = {}
        for m in orders:
            comp[m] = md.new_int_var(0, h, f"comp{m}")
            md.add_max_equality(
                comp[m],
                [v["start"][j] + int(compiled.task_time[j]) for j in compiled.tasks_of_order(m)],
            )
        for a, b in zip(orders, orders[1:], strict=False):
            md.add(comp[b] >= comp[a])
    mk = md.new_int_var(lower, h, "makespan")
    md.add_max_equality(mk, ends)
    md.minimize(mk)
    v["makespan"] = mk
    return md, v


def _read_plans(
    compiled: CompiledInstance, assign: np.ndarray, solver: cp_model.CpSolver, v: dict[str, Any]
) -> list[RobotPlan]:
    plans = []
    for r in range(compiled.n_robots):
        seq = [int(j) for j in np.flatnonzero(assign == r)]
        starts, charges = [], []
        for j in seq:
            starts.append(int(solver.value(v["start"][j])))
            for c in range(compiled.n_chargers):
                on = v["choice"].get((j, c))
                if on is not None and solver.value(on):
                    charges.append(
                        Charge(
                            j, c, int(solver.value(v["cs"][j, c])), int(solver.value(v["q"][j, c]))
                        )
                    )
        end = max(
            (s + int(compiled.task_time[j]) for s, j in zip(starts, seq, strict=True)), default=0
        )
        plans.append(RobotPlan(r, tuple(seq), end, tuple(starts), tuple(charges)))
    return plans


def solve_fixed_assignment(
    compiled: CompiledInstance,
    variant: Variant,
    assign: np.ndarray,
    lower: int,
    upper: int,
    seconds: float,
    hint: Evaluated | None = None,
    meter: Meter | None = None,
) -> tuple[str, int | None, int, Evaluated | None]:
    """Solve one assignment exactly below ``upper``: (status, value, bound, schedule).

    ``status``: ``optimal`` (value = its optimum), ``infeasible`` (no schedule below
    ``upper``), ``unknown`` (stopped; ``bound`` is what it proved). ``seconds`` is in
    ``meter``'s units (wall seconds without one); on a work meter the call is limited by and
    charged its deterministic time, and the model's build :data:`SUBPROBLEM_BUILD_S`.
    """
    if meter is not None:
        meter.charge(SUBPROBLEM_BUILD_S * compiled.n_tasks * (1 + compiled.n_chargers))
    md, v = fixed_assignment_model(compiled, variant, assign, lower, upper)
    if hint is not None:
        for p in hint.plans:
            charged = {ch.task: ch for ch in p.charges}
            for j, s in zip(p.tasks, p.starts, strict=True):
                md.add_hint(v["start"][j], s)
                for c in range(compiled.n_chargers):
                    if (j, c) in v["choice"]:
                        md.add_hint(v["choice"][j, c], j in charged and charged[j].charger == c)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    if meter is None:
        solver.parameters.max_time_in_seconds = max(0.05, seconds)
    else:
        meter.cpsat(solver.parameters, seconds)
    status = solver.solve(md)
    if meter is not None:
        _charge_cpsat(meter, solver)
    if status == cp_model.INFEASIBLE:
        return "infeasible", None, upper, None
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        plans = _read_plans(compiled, assign, solver, v)
        ev = Evaluated(int(solver.objective_value), tuple(int(a) for a in assign), plans)
        bound = int(round(solver.best_objective_bound))
        return ("optimal" if status == cp_model.OPTIMAL else "unknown"), ev.makespan, bound, ev
    return "unknown", None, max(lower, int(solver.best_objective_bound)), None


# ============================================================================ LNS
def lns(
    ev: Evaluator, start: Evaluated, deadline: float, rng: np.random.Generator, floor: int = 0
) -> Evaluated:
    """Local search over the assignment until ``deadline`` (module docstring).

    Moves: relocate a task, or swap two tasks, between two robots (the first robot is the
    latest one with probability 0.7, the second the earliest one with probability 0.5). A move is kept when (latest end, sum of ends) of the
    capacity-relaxed DP ends does not grow; every improvement of the latest end is checked by
    :meth:`Evaluator.evaluate` (capacity and Eq 17) before it becomes the incumbent. After
    ``20 * M`` moves without a strict gain, three random relocations perturb the current point.
    Stops at ``deadline`` (on ``ev.meter``'s clock; each move is charged :data:`LNS_MOVE_S`
    besides its DP calls, and the wall safety cap of a work rule stops it too), at ``floor`` (a
    lower bound), or after ``max(2000, 300 M)`` moves without a new incumbent.
    """
    compiled, meter = ev.compiled, ev.meter
    best = start
    n_r, m = compiled.n_robots, compiled.n_tasks
    if n_r < 2 or m == 0:
        return best
    cur = np.array(start.assign, dtype=np.int64)
    by_robot = {p.robot: p.end for p in start.plans}
    ends = [ev.dp.end(r, [int(t) for t in np.flatnonzero(cur == r)]) for r in range(n_r)]
    if any(e is None for e in ends):
        ends = [by_robot.get(r, 0) for r in range(n_r)]
    cur_ends = [int(e) for e in ends]  # type: ignore[arg-type]
    key = (max(cur_ends), sum(cur_ends))
    stall = 0
    since_best = 0
    while meter.now() < deadline and best.makespan > floor:
        if meter.virtual and meter.expired():
            break
        meter.charge(LNS_MOVE_S)
        since_best += 1
        if since_best > max(2000, 300 * m):
            break
        if stall > 20 * m:
            cand, new_ends = _perturb(ev, cur, cur_ends, rng)
            if new_ends is not None:
                cur, cur_ends = cand, new_ends
                key = (max(cur_ends), sum(cur_ends))
            stall = 0
            continue
        cand = cur.copy()
        a = int(np.argmax(cur_ends)) if rng.random() < 0.7 else int(rng.integers(n_r))
        mine = np.flatnonzero(cand == a)
        if len(mine) == 0:
            stall += 1
            continue
        if rng.random() < 0.5:  # towards the robot that ends first
            b = int(np.argmin([e if r != a else 1 << 60 for r, e in enumerate(cur_ends)]))
        else:
            b = int(rng.integers(n_r - 1))
            b += b >= a
        cand[int(rng.choice(mine))] = b
        theirs = np.flatnonzero(cur == b)
        if rng.random() < 0.5 and len(theirs):
            cand[int(rng.choice(theirs))] = a
        new_ends = list(cur_ends)
        ok = True
        for r in (a, b):
            e = ev.dp.end(r, [int(t) for t in np.flatnonzero(cand == r)])
            if e is None:
                ok = False
                break
            new_ends[r] = e
        new_key = (max(new_ends), sum(new_ends)) if ok else None
        if new_key is None or new_key > key:
            stall += 1
            continue
        stall = 0 if new_key < key else stall + 1
        cur, cur_ends, key = cand, new_ends, new_key
        if key[0] < best.makespan:
            got = ev.evaluate(cur, limit=best.makespan)
            if got is not None:
                best = got
                since_best = 0
    return best


def _perturb(
    ev: Evaluator, cur: np.ndarray, ends: list[int], rng: np.random.Generator
) -> tuple[np.ndarray, list[int] | None]:
    """Three random relocations (kept whatever they cost, if every robot stays feasible)."""
    cand = cur.copy()
    n_r = ev.compiled.n_robots
    for _ in range(3):
        j = int(rng.integers(ev.compiled.n_tasks))
        cand[j] = int(rng.integers(n_r))
    new_ends = []
    for r in range(n_r):
        e = ev.dp.end(r, [int(t) for t in np.flatnonzero(cand == r)])
        if e is None:
            return cur, None
        new_ends.append(e)
    return cand, new_ends


# ============================================================================ master
@dataclass
class _Master:
    compiled: CompiledInstance
    variant: Variant
    model: cp_model.CpModel = field(default_factory=cp_model.CpModel)
    x: dict[tuple[int, int], Any] = field(default_factory=dict)
    t_var: Any = None
    cuts: int = 0

    def build(self, lower: int, upper: int, eligible: np.ndarray) -> None:
        compiled, md = self.compiled, self.model
        self.t_var = md.new_int_var(lower, max(lower, upper), "T")
        for r in range(compiled.n_robots):
            for j in range(compiled.n_tasks):
                self.x[r, j] = md.new_bool_var(f"x{r},{j}")
                if not eligible[r, j]:
                    md.add(self.x[r, j] == 0)
        for j in range(compiled.n_tasks):
            md.add_exactly_one(self.x[r, j] for r in range(compiled.n_robots))
        self._work_rows()
        self._symmetry()
        md.minimize(self.t_var)

    def _work_rows(self) -> None:
        """Per robot and order prefix: tasks + cheapest incoming legs (+ forced charging)."""
        compiled, md, v = self.compiled, self.model, self.variant
        orders = sorted(set(int(o) for o in compiled.order_of))
        rho = int(compiled.charge_rate.max()) if compiled.n_chargers else 1
        for r in range(compiled.n_robots):
            cost = compiled.task_time + min_setup(compiled, v, r)
            busy = sum(int(cost[j]) * self.x[r, j] for j in range(compiled.n_tasks))
            if v.aware and compiled.n_chargers:
                drain = compiled.task_net() + min_setup_drain(compiled, v, r)
                need = sum(int(drain[j]) * self.x[r, j] for j in range(compiled.n_tasks))
                # charging time >= (drain - e0) / rho: T * rho >= busy * rho + need - e0
                md.add(rho * self.t_var >= rho * busy + need - int(compiled.e0[r]))
            else:
                md.add(self.t_var >= busy)
            for o in orders[:-1]:
                prefix = [j for j in range(compiled.n_tasks) if compiled.order_of[j] <= o]
                md.add(
                    sum(int(cost[j]) * self.x[r, j] for j in prefix) <= int(compiled.deadline[o])
                )

    def _symmetry(self) -> None:
        compiled = self.compiled
        groups: dict[tuple[int, int, int], list[int]] = {}
        for r in range(compiled.n_robots):
            groups.setdefault(
                (int(compiled.start_node[r]), int(compiled.e0[r]), int(compiled.e_max[r])), []
            ).append(r)
        for g in groups.values():
            for r, nxt in zip(g, g[1:], strict=False):
                for j in range(compiled.n_tasks):
                    self.model.add(self.x[nxt, j] <= sum(self.x[r, i] for i in range(j)))

    def cut(self, r: int, tasks: list[int], value: int, exact_set: bool = False) -> None:
        """``T >= value`` when r gets ``tasks`` (exactly ``tasks`` with ``exact_set``)."""
        lits = [self.x[r, j] for j in tasks]
        if exact_set:
            lits += [~self.x[r, j] for j in range(self.compiled.n_tasks) if j not in set(tasks)]
        self.model.add(self.t_var >= value).only_enforce_if(lits)
        self.cuts += 1

    def nogood(self, assign: np.ndarray, value: int) -> None:
        lits = [self.x[int(assign[j]), j] for j in range(self.compiled.n_tasks)]
        self.model.add(self.t_var >= value).only_enforce_if(lits)
        self.cuts += 1


def _strengthen(dp: RobotDP, r: int, tasks: list[int], above: int) -> tuple[list[int], int]:
    """Drop tasks while the monotone DP value stays > ``above`` (smallest first)."""
    keep = list(tasks)
    value = dp.bound(r, keep)
    if value is None:
        value = 1 << 40
    for j in sorted(tasks, key=lambda t: int(dp.compiled.task_time[t])):
        trial = [t for t in keep if t != j]
        got = dp.bound(r, trial)
        got = (1 << 40) if got is None else got
        if got > above:
            keep, value = trial, got
    return keep, value


# ============================================================================ solve
def _start(
    compiled: CompiledInstance, variant: Variant, ev: Evaluator, options: SolveOptions
) -> Evaluated | None:
    """The best of the warm start (its schedule as it is, and its assignment evaluated by the
    DP) and the greedy assignment evaluated by the DP."""
    cands = []
    ev.meter.charge(GREEDY_S * compiled.n_tasks)  # greedy assignment and its decode
    best = _warm_schedule(compiled, variant, options.warm_start)
    if options.warm_start is not None and options.warm_start.schedule is not None:
        a = np.array(options.warm_start.schedule.assignment(compiled.n_tasks), dtype=np.int64)
        if (a >= 0).all():
            cands.append(a)
    greedy = greedy_assignment(compiled, energy_aware=variant.aware)
    cands.append(greedy)
    for a in cands:
        got = ev.evaluate(a)
        if got is not None and (best is None or got.makespan < best.makespan):
            best = got
    dispatch = _greedy_schedule(compiled, variant, greedy)
    if dispatch is not None and (best is None or dispatch.makespan < best.makespan):
        best = dispatch
    return best


def _greedy_schedule(
    compiled: CompiledInstance, variant: Variant, assign: np.ndarray
) -> Evaluated | None:
    """The greedy dispatch's own decoded schedule as an incumbent: re-timing its assignment by
    the DP can fail where the decoder succeeds (measured: paper-c N = 6, M = 16 EA, where the
    DP's bookings and the wait repair miss a deadline and lbbd had no schedule at all)."""
    from easdst.decoder import to_result
    from easdst.decoder.plain import decode

    decoded = decode(compiled, assign, energy_aware=variant.aware)
    if not decoded.feasible:
        return None
    return _warm_schedule(compiled, variant, to_result(compiled, decoded, "greedy", variant))


def _warm_schedule(
    compiled: CompiledInstance, variant: Variant, warm: Result | None
) -> Evaluated | None:
    """The warm start's own schedule as an incumbent, when it reads back into robot plans
    that rebuild a schedule passing :func:`verify` (measured: re-timing ``ig``'s assignment
    by the DP lost 7626 -> 8350 at the N = 4, M = 12 frontier)."""
    if warm is None or warm.schedule is None or warm.objective is None:
        return None
    assign = warm.schedule.assignment(compiled.n_tasks)
    if min(assign, default=0) < 0:
        return None
    plans = _plans_of(compiled, warm.schedule)
    if plans is None:
        return None
    got = Evaluated(max((p.end for p in plans), default=0), tuple(assign), plans)
    if not verify(got.schedule(compiled), compiled, variant).ok:
        return None
    return got


def _polish(
    compiled: CompiledInstance,
    variant: Variant,
    best: Evaluated,
    bound: int,
    seconds: float,
    meter: Meter | None = None,
) -> Evaluated:
    """The incumbent's assignment solved exactly (charging times and slots) by CP-SAT
    (``seconds`` in ``meter``'s units)."""
    if seconds <= 0.05 or (meter is not None and meter.virtual and meter.expired()):
        return best
    assign = np.array(best.assign, dtype=np.int64)
    _, _, _, got = solve_fixed_assignment(
        compiled, variant, assign, bound, best.makespan, seconds, best, meter
    )
    return got if got is not None and got.makespan < best.makespan else best


def _column_bound(
    compiled: CompiledInstance,
    variant: Variant,
    best: Evaluated,
    bound: int,
    seconds: float,
    stats: dict[str, Any],
    meter: Meter | None = None,
) -> int:
    """The bisection column-generation bound, seeded with the incumbent's routes
    (``seconds`` in ``meter``'s units)."""
    from formulation.colgen import ColumnBound

    cb = ColumnBound(compiled, variant, meter=meter)
    for p in best.plans:
        cb.add_route(p.robot, list(p.tasks))
    value = cb.bound(bound, best.makespan, seconds)
    stats["colgen"] = {"bound": value, **cb.stats}
    return value


def _monolithic(
    compiled: CompiledInstance,
    variant: Variant,
    best: Evaluated,
    bound: int,
    deadline: float,
    run: _Run,
    root_work: float = 0.0,
) -> tuple[int, Evaluated]:
    """The rest of the time: the full CP-SAT model, hinted with the incumbent.

    Its proven bound is valid, so the larger of the two bounds is kept; a better schedule
    replaces the incumbent (read back into plans for the result). Under a work rule it gets
    the work left as CP-SAT deterministic seconds (the wall cap, if any, as its wall limit)
    and is charged its deterministic time plus ``root_work`` (its frame re-solves the root
    flow LP lbbd was charged that much for).
    """
    from formulation import cpsat

    meter, stats = run.meter, run.stats
    seconds = deadline - meter.now()
    if seconds < 1.0 or run.out(deadline):
        return bound, best
    warm = Result(
        "lbbd", variant, "feasible", objective=best.makespan, schedule=best.schedule(compiled)
    )
    t1 = time.perf_counter()
    if meter.virtual:
        wall = meter.clock.stop.time_limit
        cap = None if wall is None else max(1e-3, meter.clock.time_left())
        opts = SolveOptions(
            variant=variant, stop=Stop(work=seconds, time_limit=cap), warm_start=warm, t0=t1
        )
    else:
        opts = SolveOptions(variant=variant, time_limit=seconds, warm_start=warm)
    res = cpsat.solve(compiled, opts)
    dtime = float((res.stats or {}).get("deterministic_time", 0.0))
    meter.charge(dtime + root_work)
    stats["cpsat_phase"] = {
        "status": str(res.status),
        "objective": res.objective,
        "bound": res.bound,
        "limit_s": round(seconds, 2),
        "wall_s": round(time.perf_counter() - t1, 2),
        "deterministic_time": dtime,
    }
    if res.bound is not None:
        bound = max(bound, int(res.bound))
    if res.objective is not None and res.schedule is not None and res.objective < best.makespan:
        plans = _plans_of(compiled, res.schedule)
        if plans is not None:
            best = Evaluated(
                int(res.objective), tuple(res.schedule.assignment(compiled.n_tasks)), plans
            )
            run.record(best)
    return bound, best


def _plans_of(compiled: CompiledInstance, schedule: Schedule) -> list[RobotPlan] | None:
    """Robot plans (tasks, starts, charges) read from a schedule with <= 1 charge per task."""
    plans = []
    for rs in sorted(schedule.robots, key=lambda r: r.robot):
        tasks, starts, charges, pending = [], [], [], None
        for e in rs.events:
            if e.kind == "charge":
                if pending is not None:
                    return None
                pending = e
            elif e.kind == "task" and e.task is not None:
                tasks.append(int(e.task))
                starts.append(int(e.start))
                if pending is not None:
                    amount = pending.energy_after - pending.energy_before
                    charges.append(
                        Charge(int(e.task), int(pending.charger or 0), pending.start, amount)
                    )
                pending = None
        end = max((e.end for e in rs.events if e.kind == "task"), default=0)
        plans.append(RobotPlan(rs.robot, tuple(tasks), end, tuple(starts), tuple(charges)))
    return plans


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Solve ``compiled`` for ``options.variant`` (``sequence=fixed``) by LBBD (module docstring)."""
    variant = options.variant
    if variant.sequence != "fixed":
        raise SolverError(
            "lbbd solves sequence=fixed only (its DP cuts need the global order)",
            field="--sequence",
            fix="use --sequence fixed, or --solver cpsat for free sequences",
        )
    clock = options.clock(Stop(time_limit=DEFAULT_TIME_LIMIT))
    meter = Meter(clock)
    stats: dict[str, Any] = {"iterations": 0, "subproblems": 0}
    run = _Run(meter, IncumbentLog(options.t0), stats, clock.stop.no_improvement)
    t0 = meter.start()
    limit = meter.limit(DEFAULT_TIME_LIMIT)
    deadline = t0 + limit
    rng = np.random.default_rng(options.seed)
    ev = Evaluator(compiled, variant, meter)
    best = _start(compiled, variant, ev, options)
    run.record(best)
    if best is not None and clock.stop.first_feasible:
        run.ended = StopReason.FIRST_FEASIBLE
        return _result(compiled, variant, best, lower_bound(compiled, variant, 0.0), run)
    # the flow LP gets a share of the time left (uncapped, it took 1.3-1.6 s of a 1 s limit
    # on the validation case at load 6)
    spent = meter.now()
    root = lower_bound(compiled, variant, LP_SHARE * max(0.0, deadline - meter.now()), meter=meter)
    if LP_MAX_ARCS < arc_count(compiled, variant) <= LP_SOLVE_MAX_ARCS:
        # not in lower_bound: give it a share of the time
        from formulation.flow_lp import flow_lp_bound

        left = max(0.0, deadline - meter.now())
        root = max(root, flow_lp_bound(compiled, variant, LP_SHARE * left, meter=meter))
    root_work = meter.now() - spent if meter.virtual else 0.0
    if best is None and _no_schedule(compiled, root, stats):
        return _result(compiled, variant, None, root, run)
    params = LbbdParams.parse("lbbd", options.params)
    if params.given():
        stats["params"] = params.given()
    use_partition = params.partition
    part = None
    if use_partition and compiled.n_tasks <= 12:
        meter.charge(PARTITION_S * compiled.n_robots * 3**compiled.n_tasks)
        part = partition_bound(compiled, variant)
    root = max(root, part or 0)
    stats["root_bound"] = root
    bound = root
    if best is None and _no_schedule(compiled, root, stats):
        return _result(compiled, variant, None, root, run)
    rush = (
        best is not None
        and _rush_applies(compiled, variant, options)
        and RUSH_TABLE_S * compiled.n_robots * (1 << compiled.n_tasks)
        <= RUSH_TABLE_SHARE * (deadline - meter.now())
    )
    if best is not None and best.makespan > bound and not run.out(deadline):
        warm = options.warm_start is not None
        share = RUSH_LNS_SHARE if rush else (WARM_LNS_SHARE if warm else LNS_SHARE)
        best = lns(ev, best, min(deadline, meter.now() + share * limit), rng, bound)
        run.record(best)
        best = _polish(
            compiled,
            variant,
            best,
            bound,
            min(POLISH_SHARE * limit, deadline - meter.now()),
            meter,
        )
        run.record(best)
    if rush and best is not None and best.makespan > bound and not run.out(deadline):
        bound, best = _rush_phase(compiled, variant, best, bound, deadline, run)
        if bound < best.makespan:
            bound, best = _monolithic(
                compiled, variant, best, bound, deadline - run.safety, run, root_work
            )
        return _result(compiled, variant, best, bound, run)
    if (
        best is not None
        and best.makespan > bound
        and (variant.charging == "full" or not variant.aware)
        and compiled.n_tasks <= COLGEN_MAX_TASKS
        and not run.out(deadline)
    ):
        share = WARM_COLGEN_SHARE if options.warm_start is not None else COLGEN_SHARE
        columns = _column_bound(compiled, variant, best, bound, share * limit, stats, meter)
        bound = max(bound, columns)
    mono = _MeteredDP(compiled, variant, monotone=True, meter=meter)
    horizon = best.makespan if best is not None else int(compiled.deadline.max(initial=0)) + 1
    eligible = np.ones((compiled.n_robots, compiled.n_tasks), dtype=bool)
    for r in range(compiled.n_robots):
        for j in range(compiled.n_tasks):
            value = mono.bound(r, [j])
            eligible[r, j] = value is not None and (best is None or value < best.makespan)
    master = _Master(compiled, variant)
    if best is not None and compiled.n_tasks > MASTER_MAX_TASKS:
        # the master does not move the bound at this size in a minute: search instead
        end = deadline - min(0.5, run.safety)
        stall = 0
        while compiled.n_robots > 1 and best.makespan > bound and not run.out(end):
            got = lns(ev, best, end, rng, bound)
            improved = got.makespan < best.makespan
            best = got
            stall = 0 if improved else stall + 1
            if run.no_improvement is not None and stall >= run.no_improvement:
                run.ended = StopReason.NO_IMPROVEMENT
                break
            if not improved and not run.out(end):
                rng = np.random.default_rng(int(rng.integers(1 << 31)))
        run.record(best)
    elif best is None or bound < best.makespan:
        meter.charge(MASTER_BUILD_S * compiled.n_robots * compiled.n_tasks)
        master.build(bound, horizon - 1 if best is not None else horizon, eligible)
        loop_end = t0 + MASTER_UNTIL * limit
        bound, best = _loop(compiled, variant, master, ev, mono, best, bound, loop_end, run)
        if (
            best is not None
            and bound < best.makespan
            and not stats.get("master_infeasible")
            and run.ended is None
        ):
            bound, best = _monolithic(
                compiled, variant, best, bound, deadline - run.safety, run, root_work
            )
    stats["cuts"] = master.cuts
    return _result(compiled, variant, best, bound, run)


def _no_schedule(compiled: CompiledInstance, bound: int, stats: dict[str, Any]) -> bool:
    """True (and why, in ``stats["infeasible"]``) when the instance provably has no schedule:
    a task longer than its order's deadline, or a valid lower bound above the latest deadline
    (every task ends by its order's deadline, so every makespan is at most the latest one).
    The same proofs as the exact models' frame (:func:`formulation.common.frame`); without
    them, an instance the bounds already refute went to the master (issue 32)."""
    latest = int(compiled.deadline.max(initial=0))
    late = [
        j
        for j in range(compiled.n_tasks)
        if compiled.deadline[compiled.order_of[j]] < compiled.task_time[j]
    ]
    if late:
        stats["infeasible"] = f"task {late[0]} takes longer than its order's deadline"
    elif bound > latest:
        stats["infeasible"] = f"lower bound {bound} ds exceeds the latest deadline {latest} ds"
    return "infeasible" in stats


def _rush_applies(compiled: CompiledInstance, variant: Variant, options: SolveOptions) -> bool:
    """The early-rush enumeration: small instances whose fleet must charge (full charging)."""
    from formulation.bounds import forced_charge_time
    from formulation.rush import RUSH_MAX_ROBOTS, RUSH_MAX_TASKS

    return (
        LbbdParams.parse("lbbd", options.params).rush
        and variant.aware
        and variant.charging == "full"
        and compiled.n_tasks <= RUSH_MAX_TASKS
        and compiled.n_robots <= RUSH_MAX_ROBOTS
        and forced_charge_time(compiled, variant) > 0
    )


def _rush_phase(
    compiled: CompiledInstance,
    variant: Variant,
    best: Evaluated,
    bound: int,
    deadline: float,
    run: _Run,
) -> tuple[int, Evaluated]:
    """Every partition below a target with its early-rush bound, then each one solved exactly
    in bound order (:mod:`formulation.rush`); the target rises in stages to the incumbent.

    A stage with target T lists every partition whose bound is below T (the search grows
    steeply with T, so the targets climb from the bound: measured at paper-c N = 6, M = 16,
    seed 0, the listing below the incumbent 5146 took 194 s and 1.8e9 nodes, below 5000 58 s,
    and no partition had a bound below 4965 against a root bound of 4441). The bound is valid at every step: an assignment below T is a
    candidate, and a candidate is either refuted (its exact subproblem has nothing below the
    incumbent), or left with the larger of its rush bound and its subproblem's bound; the
    least of those, of T and of the incumbent bounds the optimum. A stage that leaves a
    candidate undecided ends the phase (the bound cannot pass it). Refutation (measured at
    that seed, 1,441 candidates below 5052): the chain value refuted every one, 0.6 ms each,
    where the CP-SAT subproblem took 21 ms (12 to build, 9 to solve). Targets climb by one
    step or as far as :func:`_next_target` predicts is affordable. The first stage tries the
    incumbent itself with :data:`RUSH_DIRECT_SHARE` of the time (enough at N = 4; skipped
    above :data:`RUSH_DIRECT_MAX_ROBOTS`).

    Under a work rule a stage's search is limited by its node budget alone
    (:data:`RUSH_WORK_NODES_PER_S` per virtual second, no clock but the wall cap) and charged
    its nodes, and the tables are charged :data:`RUSH_TABLE_S` per robot and subset, so the
    stages and the predictions of :func:`_next_target` are the same on any machine.
    """
    from formulation.rush import CompiledRush

    meter, stats = run.meter, run.stats
    subsets = compiled.n_robots * (1 << compiled.n_tasks)
    t1 = time.perf_counter()
    meter.charge(RUSH_TABLE_S * subsets)
    en = CompiledRush(compiled, variant)
    bound = max(bound, en.partition_bound())
    info: dict[str, Any] = {"tables_s": round(time.perf_counter() - t1, 2), "stages": []}
    stats["rush"] = info
    step = max(1, (best.makespan - bound) // RUSH_STAGES)
    direct = compiled.n_robots <= RUSH_DIRECT_MAX_ROBOTS  # first: the incumbent itself
    done: list[tuple[int, int, float]] = []  # completed stages: target, nodes, seconds
    jump = True  # until a jump fails: then one step at a time
    while bound < best.makespan:
        left = deadline - run.safety - meter.now()
        if left <= 0.05 or run.out(deadline - run.safety):
            break
        target = (
            best.makespan
            if direct
            else _next_target(bound, step, best.makespan, done if jump else [], left)
        )
        max_out = int(min(RUSH_MAX_CANDIDATES, RUSH_CANDIDATE_SHARE * left / RUSH_CANDIDATE_S))
        max_out = max(1000, max_out)
        if direct:
            left *= RUSH_DIRECT_SHARE
        t2, v2 = time.perf_counter(), meter.now()
        if meter.virtual:  # a node budget, and the wall cap (if any) as the only clock
            cands = en.search(
                target,
                max_nodes=int(RUSH_WORK_NODES_PER_S * left),
                max_out=max_out,
                deadline=t2 + meter.clock.time_left(),
            )
            meter.charge(
                RUSH_SETUP_S * subsets
                + en.stats.get("nodes", 0) / RUSH_WORK_NODES_PER_S
                + RUSH_CANDIDATE_S * (0 if cands is None else len(cands))
            )
        else:
            cands = en.search(
                target,
                max_nodes=int(RUSH_NODES_PER_S * left),
                max_out=max_out,
                deadline=t2 + left,
            )
        took = meter.now() - v2
        stage: dict[str, Any] = {
            "target": target,
            "search_s": round(time.perf_counter() - t2, 2),
            "nodes": en.stats.get("nodes", 0),
        }
        info["stages"].append(stage)
        was_direct, direct = direct, False
        if cands is None:
            if was_direct:
                continue  # the incumbent was too far: climb in stages instead
            if jump and target > min(best.makespan, bound + step):
                jump = False  # the jump was too far: go on one step at a time
                continue
            break
        done.append((target, int(stage["nodes"]), took))
        stage["candidates"] = len(cands)
        low, best, decided = _refute(compiled, variant, cands, best, deadline, run)
        stage["decided"] = decided
        bound = max(bound, min(low, target, best.makespan))
        stage["bound"] = bound
        if low < target:
            break  # an undecided candidate (or the clock) holds the bound here
    info["bound"] = bound
    return min(bound, best.makespan), best


def _next_target(
    bound: int, step: int, upper: int, done: list[tuple[int, int, float]], left: float
) -> int:
    """The next stage's target: one ``step`` above the bound, or up to
    :data:`RUSH_JUMP_MAX_STEPS` steps when the last two completed stages predict that the
    search below it fits in :data:`RUSH_JUMP_SHARE` of the time left (nodes grow about
    geometrically with the target: measured at paper-c N = 6, M = 16, seed 0, x1.9-2.2 per
    47 ds from 4911 to 5099); never above the incumbent. A jump that does not finish is
    followed by single steps (:func:`_rush_phase`)."""
    low = min(upper, bound + step)
    if len(done) < 2 or done[-1][0] <= done[-2][0]:
        return low
    (t1, n1, s1), (t2, n2, s2) = done[-2], done[-1]
    if min(s1, s2) < RUSH_JUMP_MIN_S:
        return low  # small searches grow erratically (x14.6, then x0.3 per step at seed 0)
    growth = max(n2, 1) / max(n1, 1)
    if growth <= 1.0:
        return low
    rate = max(n2, 1) / s2  # nodes per second
    affordable = RUSH_JUMP_SHARE * left * rate / max(n2, 1)
    if affordable <= 1.0:
        return low
    reach = t2 + int(math.log(affordable) / math.log(growth) * (t2 - t1))
    return max(low, min(upper, reach, bound + RUSH_JUMP_MAX_STEPS * step))


def _refute(
    compiled: CompiledInstance,
    variant: Variant,
    cands: list[Any],
    best: Evaluated,
    deadline: float,
    run: _Run,
) -> tuple[int, Evaluated, int]:
    """Solve the candidates in bound order; (least bound left open, incumbent, decided).
    Each chain value is charged :data:`CHAIN_S`, each subproblem its CP-SAT work."""
    from formulation.chains import ChainValue

    meter, stats = run.meter, run.stats
    chain_value = ChainValue(compiled) if variant.aware and variant.charging == "full" else None
    open_low: list[int] = []  # bounds of candidates left undecided
    k = 0
    while k < len(cands):
        cand = cands[k]
        if cand.value >= best.makespan:
            k = len(cands)
            break
        left = deadline - run.safety - meter.now()
        if left <= 0.05 or run.out(deadline - run.safety):
            break
        # only a schedule below the incumbent matters: upper = incumbent - 1 (a refutation
        # is then an infeasibility proof, not an optimality proof at the incumbent); the
        # capacity-only chain value (:mod:`formulation.chains`) refutes most in under 1 ms
        lower = cand.value
        if chain_value is not None:
            meter.charge(CHAIN_S)
            value = chain_value(cand.assign, best.makespan)
            if value >= best.makespan:
                stats["chain_refuted"] = stats.get("chain_refuted", 0) + 1
                k += 1
                continue
            lower = max(lower, value)
        status, _, sub_bound, sched = solve_fixed_assignment(
            compiled, variant, cand.assign, lower, best.makespan - 1, min(left, 5.0), meter=meter
        )
        stats["subproblems"] += 1
        if sched is not None and sched.makespan < best.makespan:
            best = sched
            run.record(best)
        if status == "unknown":
            open_low.append(max(lower, sub_bound))
        k += 1
    low = min([*open_low, best.makespan] + ([cands[k].value] if k < len(cands) else []))
    return low, best, k - len(open_low)


def _loop(
    compiled: CompiledInstance,
    variant: Variant,
    master: _Master,
    ev: Evaluator,
    mono: RobotDP,
    best: Evaluated | None,
    bound: int,
    deadline: float,
    run: _Run,
) -> tuple[int, Evaluated | None]:
    """Master, cuts, subproblems until the bound meets the incumbent, time (or work) runs out,
    or ``run.no_improvement`` rounds pass without a better schedule."""
    meter, stats = run.meter, run.stats
    end = deadline - run.safety
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    stall = 0
    while not run.out(end):
        upper = best.makespan if best is not None else None
        if upper is not None and bound >= upper:
            return upper, best
        if run.no_improvement is not None and stall >= run.no_improvement:
            run.ended = StopReason.NO_IMPROVEMENT
            break
        stall += 1
        meter.cpsat(solver.parameters, end - meter.now())
        status = solver.solve(master.model)
        _charge_cpsat(meter, solver)
        stats["iterations"] += 1
        if status == cp_model.INFEASIBLE:
            # no assignment below the incumbent: it is optimal (with none: no schedule exists)
            stats["master_infeasible"] = True
            return (upper if upper is not None else compiled.horizon() + 1), best
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return bound, best
        if status == cp_model.OPTIMAL:
            bound = max(bound, int(round(solver.objective_value)))
        else:
            bound = max(bound, int(round(solver.best_objective_bound)))
        t_m = int(round(solver.objective_value))
        assign = np.array(
            [
                next(r for r in range(compiled.n_robots) if solver.value(master.x[r, j]))
                for j in range(compiled.n_tasks)
            ],
            dtype=np.int64,
        )
        if _dp_cuts(compiled, master, ev, mono, assign, t_m):
            continue
        got = ev.evaluate(assign, limit=upper)
        if got is not None and (best is None or got.makespan < best.makespan):
            best, stall = got, 0
            run.record(best)
            master.model.add(master.t_var <= got.makespan - 1)
            if bound >= got.makespan:
                return got.makespan, best
        upper = best.makespan if best is not None else int(compiled.horizon()) + 1
        left = end - meter.now()
        if left <= 0.05 or run.out(end):
            break
        status_s, value, sub_bound, sched = solve_fixed_assignment(
            compiled, variant, assign, t_m, upper, left, hint=got, meter=meter
        )
        stats["subproblems"] += 1
        if sched is not None and (best is None or sched.makespan < best.makespan):
            best, stall = sched, 0
            run.record(best)
            master.model.add(master.t_var <= sched.makespan - 1)
        if status_s == "optimal" and value is not None:
            master.nogood(assign, value)  # x* costs exactly value: excluded below incumbent
        elif status_s == "infeasible":
            master.nogood(assign, upper)  # nothing below the incumbent with x*
        else:
            master.nogood(assign, sub_bound)
            if sub_bound <= t_m:
                break  # the subproblem ran out of time: the master would return x* again
    return bound, best


def _dp_cuts(
    compiled: CompiledInstance,
    master: _Master,
    ev: Evaluator,
    mono: RobotDP,
    assign: np.ndarray,
    t_m: int,
) -> bool:
    """Add DP cuts for every robot whose DP value exceeds the master's T; True if any."""
    added = False
    for r, tasks in enumerate(ev.tasks_of(assign)):
        if not tasks:
            continue
        low = mono.bound(r, tasks)
        if low is None or low > t_m:
            keep, value = _strengthen(mono, r, tasks, t_m)
            master.cut(r, keep, value)
            added = True
            continue
        exact = ev.dp.bound(r, tasks)
        if exact is None or exact > t_m:
            master.cut(r, tasks, (1 << 40) if exact is None else exact, exact_set=True)
            added = True
    return added


def _result(
    compiled: CompiledInstance,
    variant: Variant,
    best: Evaluated | None,
    bound: int,
    run: _Run,
) -> Result:
    """The SPEC section 6 result: status, stop reason, the schedule (verified) and the trace."""
    meter, stats = run.meter, run.stats
    runtime = meter.clock.elapsed()
    if best is None:
        proof = bool(stats.get("master_infeasible") or stats.get("infeasible"))
        return Result(
            "lbbd",
            variant,
            Status.INFEASIBLE if proof else Status.NO_SOLUTION,
            bound=bound,
            runtime_s=runtime,
            stats=stats,
            trace=[],
            stop_reason=StopReason.PROOF if proof else _stop_reason(run),
        )
    schedule = best.schedule(compiled)
    report = verify(schedule, compiled, variant)
    if not report.ok:  # never expected: the DP and the subproblem follow the verifier's rules
        raise SolverError(
            "lbbd built a schedule that fails verify: " + "; ".join(report.errors[:3])
        )
    bound = min(bound, best.makespan)
    optimal = bound >= best.makespan
    run.record(best)
    trace = run.log.trace(best.makespan, default_at=runtime)  # every incumbent is logged
    return Result(
        "lbbd",
        variant,
        Status.OPTIMAL if optimal else Status.FEASIBLE,
        objective=best.makespan,
        bound=bound,
        runtime_s=runtime,
        schedule=schedule,
        stats=stats,
        trace=trace,
        stop_reason=StopReason.PROOF if optimal else _stop_reason(run),
    )


def _stop_reason(run: _Run) -> StopReason:
    """What ended a solve without a proof: a part of the rule that bound early (no
    improvement, first feasible, the wall cap), else its budget (work or wall time)."""
    if run.ended is not None:
        return run.ended
    meter = run.meter
    if meter.virtual:
        return StopReason.TIME if meter.expired() else StopReason.WORK
    return StopReason.TIME
