"""Iterated greedy (``ig``): ruin and recreate with local search on per-robot task sequences.

Registry name ``ig``. The method of Ruiz & Stutzle (EJOR 2007, 2008) and Fanjul-Peyro & Ruiz
(EJOR 2010) for scheduling on unrelated parallel machines, here on the decoder of SPEC section 5
(:func:`easdst.decoder.batch.decode_one`, compiled with Numba). A solution is the robot of each
task plus, under ``sequence=free``, a decode order (a robot's sequence is its tasks in that
order); under ``sequence=fixed`` the order is the global task order and only robots change.

One iteration (compiled, except the DP-scored moves below; the Python face checks the budget
between chunks, and the DP-scored moves between moves):

1. **Ruin** ``d ~ U{ruin_min .. ruin_max}`` tasks (2-6), with one operator drawn uniformly:
   *random* tasks; tasks of the *critical robot* (the one that ends last; the rest at random
   if it has fewer); *related* tasks (a random seed task and the tasks whose pick points are
   nearest to its pick point by leg time).
2. **Recreate**, with one of two rules drawn uniformly: *best insertion* (removed tasks in
   random order, each on the robot and, under ``free``, the position that scores best) or
   *regret-2* (repeatedly insert the removed task whose best and second-best robot differ most).
3. **Local search** off the critical robot: relocate one of its tasks to another robot (best
   position), then swap one of its tasks with another robot's; first improvement, repeated
   until no move improves (at most ``ls_rounds`` improvements per iteration).
4. **Accept** (``acceptance``) the new solution or go back to the current one; keep the best.

**Score.** Lexicographic: the decoder's penalty (the makespan when feasible, SPEC section 5),
then the sum of squared robot end times, which rewards moves that shorten a non-critical robot
and so opens the way for the next move off the critical one.

**Incremental evaluation.** A move changes the decode from its first changed position on; the
decoder resumes there from per-position records of the current solution (robot state after
each task, charger bookings), so a move on task k re-decodes M - k positions, not M. Under
``charging=partial`` the decoder's lookahead makes a charge depend on the robot's later tasks,
so every move re-decodes from position 0. The robots are coupled through charger bookings and
the wait repair (Eq 17), so the untouched robots are re-decoded too; per-robot re-scoring
without coupling is not done.

**Charging.** ``charge_rule=dp`` (default): moves are scored by the decoder, and every proposed
solution (after ruin, recreate and local search) whose decoded schedule charges (or fails) is
scored again with charging decisions from the exact per-robot DP
(:mod:`easdst.decoder.charging_dp`, :class:`DpScorer`: each robot's sequence with the chargers'
slots booked by the other robots); acceptance and the incumbent use the better of the two, and
the result's schedule is the DP's when it is the better. While the current solution charges
(or fails), half of the iterations instead ruin and recreate with every insertion, relocate and
(sampled) swap scored by the DP (``Search._dp_propose``, in Python): the decoder charges only when its
reserve test fails, so an assignment whose robots should charge early decodes poorly and the
decoder-guided moves never go there. Measured on ``instances/small`` and the tests' 30 random
small instances (3 seeds, 5,000 evaluations): the proven fixed-sequence optimum in 102 of 108
runs without this operator, 106 of 108 with it; both misses of the old search were on instances
where the optimum's assignment decodes to 6320 ds (DP: the optimum, 5851) and to an infeasible
penalty (DP: 6294). Each DP scoring counts as one evaluation. ``charge_rule=decoder``: the decoder's
rule alone (reserve test of Eq 6, charge to E_max, or under ``partial`` the decoder's lookahead
charge) with the charger-slot rule of SPEC section 5. ``charge_rule=paper``: the paper's
reserve rule with full charges even under ``partial``.

**Wait repair** (``wait_repair``, on by default here, off in paper mode elsewhere): an order's
last task waits for the previous order's completion instead of the particle being rejected.

**Acceptance** (``acceptance``): ``constant`` (default; Ruiz & Stutzle's constant temperature,
``T = temperature * mean task time / 10``, worse solutions accepted with probability
``exp(-(new - current) / T)``), ``better`` (accept only if not worse), ``late`` (late acceptance
hill climbing over ``late_length`` iterations). The default was chosen by measurement
(``benchmarks/equal_time.py --tune``, ``results/equal-time/tune-acceptance.md``: 3e5 decodes,
3 runs, Scenario A M = 40, 80, Scenario B N = 6, 16 and the validation case): the mean ratio to
the best rule per instance was 1.0010 for constant T = 0.5, 1.0011 for better, 1.0031 for
constant T = 2 and for late acceptance (L = 50). The rules are within 0.3 % of each other.

**Budget**: ``options.time_limit`` seconds of wall time, ``params["evaluations"]`` decoder calls
(each resumed decode counts as one, and so does each DP scoring), or ``params["iterations"]``; whichever ends first. Without
any, 1,000 iterations. **Start**: greedy dispatch (:func:`easdst.decoder.greedy.greedy_assignment`,
with the same wait repair), or ``options.warm_start``'s assignment (and, under ``free``, its
per-robot task order) when it is complete.

The alns package (Ropke & Pisinger's outer loop in Python) is not used and its overhead was not
measured: the whole loop is compiled, so there is no per-iteration Python cost to compare with
(with ``charge_rule=dp`` the DP scoring runs in Python once per proposal that charges).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Literal, Self

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from easdst.compiled import CompiledInstance
from easdst.decoder import plain, plan_execution, to_result
from easdst.decoder.batch import Workspace, decode_one, instance_arrays
from easdst.decoder.charging_dp import RobotDP, RobotPlan, robot_events
from easdst.decoder.common import penalty_base
from easdst.decoder.greedy import greedy_assignment
from easdst.decoder.results import NO_SOLUTION
from easdst.errors import ScheduleBug
from easdst.options import SolveOptions
from easdst.params import ParamError, SolverParams
from easdst.result import (
    Execution,
    History,
    IncumbentLog,
    Result,
    RobotSchedule,
    Schedule,
    Variant,
)
from easdst.stop import Clock
from heuristics.base import STOP_REASONS, SafetyFactor, spawn_seeds

ACCEPTANCE = {"constant": 0, "better": 1, "late": 2}
DEFAULT_ITERATIONS = 1000


class IgParams(SolverParams):
    """Settings of one ``ig`` run (module docstring; ``options.params``)."""

    iterations: int = Field(0, ge=0)
    """Iteration budget; 0: no limit (1,000 when no other budget is given)."""
    evaluations: int = Field(0, ge=0)
    """Budget of decoder calls (a resumed decode and a DP scoring count one each); 0: none."""
    ruin_min: int = Field(2, ge=1)
    """Fewest tasks removed by one ruin."""
    ruin_max: int = Field(6, ge=1)
    """Most tasks removed by one ruin (``>= ruin_min``)."""
    acceptance: Literal["constant", "better", "late"] = "constant"
    """Acceptance rule: constant temperature, only if not worse, or late acceptance."""
    temperature: float = Field(0.5, ge=0)
    """``constant``: T = temperature * mean task time / 10."""
    late_length: int = Field(50, ge=1)
    """``late``: the length of the late-acceptance list (iterations)."""
    ls_rounds: int = Field(50, ge=0)
    """Most local-search improvements per iteration."""
    wait_repair: bool = True
    """An order's last task waits for the previous order instead of a rejection."""
    charge_rule: Literal["dp", "decoder", "paper"] = "dp"
    """Charging: the exact per-robot DP, the decoder's rule, or the paper's reserve rule."""
    safety_factor: SafetyFactor = 1.0
    """Multiplies ``reserve[o]`` in the decoder's charge test (source code: 1.15)."""

    @model_validator(mode="after")
    def _ruin_range(self) -> Self:
        if self.ruin_min > self.ruin_max:
            raise ParamError("ruin_min", f"must be <= ruin_max ({self.ruin_max})")
        return self


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Registry entry ``ig`` (see the module docstring)."""
    clock = options.clock()
    t0 = clock.t0
    p = IgParams.parse("ig", options.params)
    variant = options.variant
    free = variant.sequence == "free"
    partial = variant.charging == "partial" and p.charge_rule != "paper" and variant.aware
    flags = (bool(variant.aware), float(p.safety_factor), bool(p.wait_repair), bool(partial))
    iterations, stop = p.iterations, clock.stop
    evaluations = p.evaluations  # SPEC 13: the rule's work part counts decodes too
    if stop.work is not None:
        evaluations = min(evaluations or int(stop.work), max(1, int(stop.work)))
    if not iterations and not evaluations and stop.time_limit is None:
        iterations = DEFAULT_ITERATIONS
    scorer = None
    if p.charge_rule == "dp" and variant.aware:
        scorer = DpScorer(compiled, variant, p.wait_repair)
    state = Search(compiled, flags, free, scorer)
    assign, order = _start(compiled, options, p, free)
    stats: dict[str, Any] = {
        "positions_decoded": 0,
        "history_evaluations": [],
        **{k: getattr(p, k) for k in IgParams.model_fields},
    }
    history = History()
    trace: list[tuple[float, float]] = []
    if compiled.n_tasks:
        state.begin(assign, order, _temperature(compiled, p), p, _seed(options.seed))
        budget = _Budget(iterations, evaluations, clock, penalty_base(compiled))
        stats["stop_reason"], trace = _run(state, p, budget, stats, history)
        assign, order = state.best_assign.copy(), state.best_order.copy()
    else:
        stats["stop_reason"] = "no tasks"
    counts = (int(state.count[0]), int(state.count[1]))
    if scorer is not None:
        stats["dp_calls"] = scorer.calls
    if state.best_plans is not None:
        result = _dp_result(compiled, options, state.best_plans, assign, stats, history, counts, t0)
    else:
        result = _result(compiled, options, flags, assign, order, stats, history, counts, t0)
    result.stop_reason = STOP_REASONS[stats["stop_reason"]]
    result.trace = trace
    return result


def _seed(seed: int) -> int:
    """A 31-bit seed for Numba's generator derived from ``options.seed``."""
    return spawn_seeds(seed, 1)[0] % (2**31 - 1)


def _temperature(compiled: CompiledInstance, p: IgParams) -> float:
    """Ruiz & Stutzle's constant temperature: ``temperature * mean task time / 10``."""
    if compiled.n_tasks == 0:
        return 1.0
    return max(1e-9, p.temperature * float(np.mean(compiled.task_time)) / 10.0)


def _start(
    compiled: CompiledInstance, options: SolveOptions, p: IgParams, free: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The start solution: a complete warm start, else greedy dispatch (with the wait repair)."""
    m = compiled.n_tasks
    order = np.arange(m, dtype=np.int64)
    warm = options.warm_start
    if warm is not None and warm.schedule is not None and m:
        assign = np.asarray(warm.schedule.assignment(m), dtype=np.int64)
        if (assign >= 0).all() and (assign < compiled.n_robots).all():
            if free:
                order = _order_of_schedule(warm, m)
            return assign, order
    assign = greedy_assignment(
        compiled, energy_aware=options.variant.aware, wait_repair=p.wait_repair
    )
    return np.asarray(assign, dtype=np.int64), order


def _order_of_schedule(warm: Result, m: int) -> np.ndarray:
    """A decode order that keeps every robot's task order of a schedule (by task start)."""
    start = np.zeros(m, dtype=np.int64)
    assert warm.schedule is not None
    for rs in warm.schedule.robots:
        for e in rs.events:
            if e.kind == "task" and e.task is not None:
                start[e.task] = e.start
    return np.lexsort((np.arange(m), start)).astype(np.int64)


class Search:
    """The arrays of one run: current, backup and best solutions and the decoder's records."""

    def __init__(
        self,
        compiled: CompiledInstance,
        flags: tuple[bool, float, bool, bool],
        free: bool,
        scorer: DpScorer | None = None,
    ):
        self.compiled = compiled
        self.scorer = scorer
        self.best_plans: list[RobotPlan] | None = None
        self.inst = instance_arrays(compiled)
        self.flags = flags
        self.free = free
        m, n = compiled.n_tasks, compiled.n_robots
        self.work = Workspace(compiled).arrays()[:10]
        # the decoder's per-position records (rows: end, energy, charger, begin, leave): the
        # scratch ones the decoder writes, and the current solution's
        self.rec = np.zeros((5, max(m, 1)), dtype=np.int64)
        self.cur = self.rec.copy()
        self.assign = np.zeros(m, dtype=np.int64)
        self.order = np.arange(m, dtype=np.int64)
        self.best_assign = self.assign.copy()
        self.best_order = self.order.copy()
        # related-task ruin: tasks sorted by leg time between pick points
        pick = compiled.pick_node
        self.near = np.ascontiguousarray(
            np.argsort(compiled.leg_time[pick][:, pick], axis=1, kind="stable"), dtype=np.int64
        )
        # scalars: [cur_pen, cur_sec, best_pen, best_sec, temperature]
        self.score = np.zeros(5, dtype=np.float64)
        # counters: [iterations, evaluations, positions decoded, valid records, seed state]
        self.count = np.zeros(5, dtype=np.int64)
        self.end = np.zeros(n, dtype=np.int64)  # robot end times of the current solution
        self.late = np.zeros(1, dtype=np.float64)
        self.best_makespan = -1
        # the Python-side DP moves stop here: perf_counter() deadline, evaluation budget
        self.deadline = np.inf
        self.max_evals = 0

    def begin(
        self, assign: np.ndarray, order: np.ndarray, temperature: float, p: IgParams, seed: int
    ) -> None:
        m = len(assign)
        self.assign[:] = assign
        self.order[:] = order
        self.pos = np.empty(m, dtype=np.int64)
        self.pos[self.order] = np.arange(m)
        self.cand = np.empty(m + 1, dtype=np.int64)
        self.removed = np.empty(max(m, 1), dtype=np.int64)
        self.keep = (self.assign.copy(), self.order.copy(), self.cur.copy(), self.end.copy())
        self.late = np.zeros(p.late_length, dtype=np.float64)
        self.score[4] = temperature
        _begin(seed, self.assign, self.order, self.inst, self.flags, self.work, self.rec, self.cur,
               self.score, self.count, self.end, self.late)  # fmt: skip
        self.best_assign[:] = self.assign
        self.best_order[:] = self.order
        self.rng = np.random.default_rng(seed)
        if self.scorer is not None:
            value, plans = self.scorer.score(self.assign, self.order, float(self.score[0]))
            self.count[1] += 1
            self.score[0] = self.score[2] = value
            self.late[:] = value
            self.best_plans = plans

    def chunk(self, p: IgParams, iterations: int, evaluations: int) -> None:
        """Run up to ``iterations`` iterations (and stop at ``evaluations`` decoder calls)."""
        settings = np.array(
            [p.ruin_min, p.ruin_max, ACCEPTANCE[p.acceptance], p.ls_rounds, int(self.free)],
            dtype=np.int64,
        )
        if self.scorer is None:
            _iterate(iterations, evaluations, settings, self.assign, self.order, self.pos,
                     self.inst, self.flags, self.work, self.rec, self.cur, self.score,
                     self.count, self.end, self.late, self.near, self.best_assign,
                     self.best_order, self.cand, self.removed, *self.keep)  # fmt: skip
            return
        self.max_evals = evaluations
        for _ in range(iterations):  # charging by the DP: accept on the DP's makespan
            if self._out_of_budget():
                break
            plans: list[RobotPlan] | None = None
            if self._charging_matters(float(self.score[0])) and self.rng.random() < 0.5:
                value, sec, plans = self._dp_propose(p)
            else:
                pen, sec = _propose(settings, self.assign, self.order, self.pos, self.inst,
                                    self.flags, self.work, self.rec, self.cur, self.count,
                                    self.end, self.near, self.cand, self.removed,
                                    *self.keep)  # fmt: skip
                value = pen
                if self._charging_matters(pen):
                    value, plans = self._dp_score(pen)
            code = _settle(settings[2], value, sec, self.assign, self.order, self.pos, self.rec,
                           self.cur, self.score, self.count, self.end, self.late,
                           self.best_assign, self.best_order, *self.keep)  # fmt: skip
            if code == 2:
                self.best_plans = plans

    def _out_of_budget(self) -> bool:
        """The wall-time deadline or the evaluation budget is reached (the DP-scored moves
        cost ~0.2 ms each, so they check it between moves, not only between iterations)."""
        if self.max_evals and self.count[1] >= self.max_evals:
            return True
        return time.perf_counter() >= self.deadline

    def _dp_score(self, decoder_value: float) -> tuple[float, list[RobotPlan] | None]:
        """The scorer's value of the current arrays (one DP scoring counts as one evaluation)."""
        assert self.scorer is not None
        self.count[1] += 1
        return self.scorer.score(self.assign, self.order, decoder_value)

    def _dp_value(self) -> tuple[float, float, list[RobotPlan] | None]:
        """``(value, secondary, plans)`` of the arrays as they are, the DP's when better.

        A full decode into the scratch records (the current solution's records stay in
        ``cur`` and are copied back), then the DP; the secondary score is the sum of squared
        robot end times of whichever schedule gives the value."""
        pen, sec, k0, _ = _decode(0, self.assign, self.order, self.inst, self.flags, self.work,
                                  self.rec, self.count)  # fmt: skip
        _undo(k0, self.rec, self.cur)
        value, plans = self._dp_score(pen)
        if plans is not None:
            sec = float(sum(float(pl.end) ** 2 for pl in plans))
        return value, sec, plans

    def _dp_propose(self, p: IgParams) -> tuple[float, float, list[RobotPlan] | None]:
        """Ruin and recreate, then relocate / swap off the critical robot, all scored by the DP.

        The decoder-guided proposal (:func:`_propose`) cannot see assignments whose decoded
        schedule is poor only because the decoder charges late (at the reserve test) where the
        DP charges early: measured on two short-battery instances of the tests, the proven
        optimum's assignment decodes to 6320 ds and to an infeasible penalty, while the DP gives
        the optimum, 5851 and 6294 ds, and three to four tasks lie on other robots than in the
        decoder-guided best. This operator (drawn with probability 1/2 while the current
        solution charges) inserts each removed task on the robot with the best DP value, so the
        search can walk there. Robots change, the decode order does not (under ``free`` a task
        keeps its position)."""
        m, n = len(self.assign), self.compiled.n_robots
        _snapshot(self.assign, self.order, self.cur, self.end, self.count, *self.keep)
        d = min(m, p.ruin_min + int(self.rng.integers(p.ruin_max - p.ruin_min + 1)))
        k = _ruin(d, int(self.rng.integers(3)), self.assign, self.near, self.end, self.removed)
        removed = self.removed[:k].copy()
        self.rng.shuffle(removed)
        self.assign[removed] = -1
        best: tuple[float, float, list[RobotPlan] | None] = (np.inf, np.inf, None)
        for o in removed:  # best insertion by the DP
            best, best_r = (np.inf, np.inf, None), 0
            for r in range(n):
                self.assign[o] = r
                got = self._dp_value()
                if got[:2] < best[:2]:
                    best, best_r = got, r
            self.assign[o] = best_r
        for _ in range(p.ls_rounds):  # first-improvement relocate, then swap
            if self._out_of_budget():
                break
            crit = self._dp_critical(best)
            move = self._dp_move(crit, best)
            if move is None:
                break
            best = move
        _refresh(self.assign, self.order, self.inst, self.flags, self.work, self.rec, self.cur,
                 self.end, self.count)  # fmt: skip
        return best

    def _dp_critical(self, scored: tuple[float, float, list[RobotPlan] | None]) -> int:
        """The robot that ends last in the scored schedule (DP plans, else the decoder's)."""
        if scored[2] is not None:
            return int(max(scored[2], key=lambda pl: pl.end).robot)
        _, _, k0, _ = _decode(0, self.assign, self.order, self.inst, self.flags, self.work,
                              self.rec, self.count)  # fmt: skip
        _undo(k0, self.rec, self.cur)
        return int(np.argmax(self.work[1]))

    def _dp_move(
        self, crit: int, scored: tuple[float, float, list[RobotPlan] | None]
    ) -> tuple[float, float, list[RobotPlan] | None] | None:
        """The first relocate of a task of ``crit`` to another robot, or swap with another
        robot's task, that improves ``scored`` (applied), or None (nothing changed).

        Each task of ``crit`` is swapped with at most ``2 N`` tasks of the other robots, drawn
        at random: scored by the DP (~0.2 ms each) all ``|own| * M`` swaps left 4 iterations
        per second at N = 4, M = 30 (34 with the sample); without swaps the small-instance
        target fell from 106 to 104 of 108 runs."""
        own = np.flatnonzero(self.assign == crit)
        for o in own:
            for r in range(self.compiled.n_robots):
                if r == crit:
                    continue
                if self._out_of_budget():
                    self.assign[o] = crit
                    return None
                self.assign[o] = r
                got = self._dp_value()
                if got[:2] < scored[:2]:
                    return got
            self.assign[o] = crit
        n = self.compiled.n_robots
        for o in own:  # swaps with at most 2 N tasks of other robots, drawn at random
            others = np.flatnonzero(self.assign != crit)
            if len(others) > 2 * n:
                others = self.rng.choice(others, size=2 * n, replace=False)
            for o2 in others:
                if self._out_of_budget():
                    return None
                r2 = self.assign[o2]
                self.assign[o], self.assign[o2] = r2, crit
                got = self._dp_value()
                if got[:2] < scored[:2]:
                    return got
                self.assign[o], self.assign[o2] = crit, r2
        return None

    def _charging_matters(self, penalty: float) -> bool:
        """The DP can only do better when the decoder charges or fails: with no charge the
        decoder's timing (earliest starts, waits only for Eq 17) is the DP's."""
        m = len(self.assign)
        return bool((self.rec[2][:m] >= 0).any()) or penalty >= self.inst[16]

    @property
    def best_penalty(self) -> float:
        return float(self.score[2])


class DpScorer:
    """Charging by the per-robot exact DP (:mod:`easdst.decoder.charging_dp`) for one solution.

    Each robot's charging decisions (before which tasks, how much under ``partial``) come from
    :meth:`RobotDP.solve` on its task sequence, with the chargers' slots booked by the other
    robots (SPEC section 5's earliest fit): robots are planned one after another, the longest
    sequence first, each against the bookings made so far, then re-planned in turn against all
    the others' bookings while that shortens one (a robot's new plan respects the others', so
    no one gets worse). Deadlines are the DP's; the order sequence (Eq 17) couples robots:
    with the wait repair, the last task of an order that completes too early gets a release
    time (the previous order's completion minus its duration) and its robot is re-planned, at
    most twice per order. The score is the better of this schedule and the decoder's.
    """

    def __init__(self, compiled: CompiledInstance, variant: Variant, wait_repair: bool) -> None:
        self.compiled = compiled
        self.dp = RobotDP(compiled, variant)
        self.wait_repair = wait_repair
        self.calls = 0

    def score(
        self, assign: np.ndarray, order: np.ndarray, decoder_value: float
    ) -> tuple[float, list[RobotPlan] | None]:
        """``(min(decoder value, DP makespan), the DP plans when they are the better)``."""
        plans = self.plans(assign, order)
        if plans is None:
            return decoder_value, None
        makespan = max((p.end for p in plans), default=0)
        return (float(makespan), plans) if makespan < decoder_value else (decoder_value, None)

    def plans(self, assign: np.ndarray, order: np.ndarray) -> list[RobotPlan] | None:
        """A feasible schedule as one DP plan per robot, or None."""
        compiled = self.compiled
        seqs: list[list[int]] = [[] for _ in range(compiled.n_robots)]
        for o in order:
            if assign[o] >= 0:
                seqs[int(assign[o])].append(int(o))
        release: list[list[int]] = [[0] * len(q) for q in seqs]
        plans: list[RobotPlan | None] = [None] * compiled.n_robots
        for r in sorted(range(compiled.n_robots), key=lambda r: -len(seqs[r])):
            plans[r] = self._solve(r, seqs[r], plans, release[r])
            if plans[r] is None:
                return None
        for _ in range(3):
            if not self._improve(seqs, plans, release):
                break
        if compiled.ordered_orders and not self._sequence(seqs, plans, release):
            return None
        return plans  # type: ignore[return-value]

    def _bookings(self, plans: list[RobotPlan | None], skip: int) -> dict[int, list]:
        out: dict[int, list[tuple[int, int]]] = {}
        for r, plan in enumerate(plans):
            if plan is None or r == skip:
                continue
            for c, start, end in plan.bookings(self.compiled):
                out.setdefault(c, []).append((start, end))
        return out

    def _solve(self, r: int, seq: list[int], plans: list, release: list[int]) -> RobotPlan | None:
        self.calls += 1
        return self.dp.solve(r, seq, bookings=self._bookings(plans, r), release=release)

    def _improve(self, seqs: list[list[int]], plans: list, release: list[list[int]]) -> bool:
        changed = False
        for r in sorted(range(len(plans)), key=lambda r: -plans[r].end):
            plan = self._solve(r, seqs[r], plans, release[r])
            if plan is not None and plan.end < plans[r].end:
                plans[r] = plan
                changed = True
        return changed

    def _sequence(self, seqs: list[list[int]], plans: list, release: list[list[int]]) -> bool:
        """Eq 17 by release times (wait repair); False when it cannot be met."""
        compiled = self.compiled
        for _ in range(2 * max(compiled.n_orders, 1)):
            end_of: dict[int, tuple[int, int, int]] = {}  # order -> (completion, robot, pos)
            for r, plan in enumerate(plans):
                for k, (task, start) in enumerate(zip(plan.tasks, plan.starts, strict=True)):
                    m, end = int(compiled.order_of[task]), start + int(compiled.task_time[task])
                    if m not in end_of or end > end_of[m][0]:
                        end_of[m] = (end, r, k)
            late = None
            previous = None
            for m in sorted(end_of):
                if previous is not None and end_of[m][0] < end_of[previous][0]:
                    late = (m, end_of[previous][0])
                    break
                previous = m
            if late is None:
                return True
            if not self.wait_repair:
                return False
            m, floor = late
            _, r, k = end_of[m]
            task = plans[r].tasks[k]
            release[r][k] = floor - int(compiled.task_time[task])
            plan = self._solve(r, seqs[r], plans, release[r])
            if plan is None:
                return False
            plans[r] = plan
        return False


@dataclass
class _Budget:
    """ig's share of the stop rule: its own ``iterations`` and ``evaluations`` (0: none), and
    the solve's clock (wall time, no improvement, first feasible); ``feasible_below`` is the
    penalty floor of infeasible solutions."""

    iterations: int
    evaluations: int
    clock: Clock
    feasible_below: float


def _run(
    state: Search, p: IgParams, budget: _Budget, stats: dict[str, Any], history: History
) -> tuple[str, list[tuple[float, float]]]:
    """Chunks of iterations until the budget ends; returns why it ended and the incumbent trace
    (feasible improving bests). The history has one
    point per chunk (best and current penalty, seconds; ``stats["history_evaluations"]``:
    decoder calls). Chunks grow while they are fast; with a ``no_improvement`` rule they have
    a fixed size (so where the rule binds does not depend on the machine)."""
    clock, stop = budget.clock, budget.clock.stop
    iterations, evaluations = budget.iterations, budget.evaluations
    chunk, fixed = 1, stop.no_improvement is not None
    if fixed:
        chunk = max(1, min(16, int(stop.no_improvement or 1)))
    last_gain, best_seen = 0, state.best_penalty
    log = IncumbentLog(clock.t0)
    if best_seen < budget.feasible_below:
        log.record(best_seen)
    while True:
        done = int(state.count[0])
        clock.work_done = float(state.count[1])
        if iterations and done >= iterations:
            reason = "iterations"
            break
        if evaluations and state.count[1] >= evaluations:
            reason = "evaluations"
            break
        if stop.first_feasible and state.best_penalty < budget.feasible_below:
            reason = "first_feasible"
            break
        if stop.no_improvement is not None and done - last_gain >= stop.no_improvement:
            reason = "no_improvement"
            break
        if stop.time_limit is not None and clock.elapsed() >= stop.time_limit:
            reason = "time_limit"
            break
        if stop.time_limit is not None:
            state.deadline = clock.t0 + stop.time_limit
        todo = chunk if not iterations else min(chunk, iterations - done)
        c0 = time.perf_counter()
        state.chunk(p, todo, evaluations)
        took = time.perf_counter() - c0
        if not fixed and took < 0.02:
            chunk *= 2
        elif not fixed and took > 0.1 and chunk > 1:
            chunk //= 2
        if state.best_penalty < best_seen:
            best_seen, last_gain = state.best_penalty, int(state.count[0])
            if best_seen < budget.feasible_below:
                log.record(best_seen)
        history.best.append(state.best_penalty)
        history.mean.append(float(state.score[0]))  # the current solution (a population of 1)
        history.time_s.append(round(time.perf_counter() - clock.t0, 4))
        stats["history_evaluations"].append(int(state.count[1]))
    stats["positions_decoded"] = int(state.count[2])
    return reason, log.trace()


def _result(
    compiled: CompiledInstance,
    options: SolveOptions,
    flags: tuple[bool, float, bool, bool],
    assign: np.ndarray,
    order: np.ndarray,
    stats: dict[str, Any],
    history: History,
    counts: tuple[int, int],
    t0: float,
) -> Result:
    """Decode the best solution with the plain decoder and wrap it (SPEC section 6)."""
    aware, safety, wait_repair, partial = flags
    priority = np.empty(len(order), dtype=np.float64)
    priority[order] = np.arange(len(order), dtype=np.float64)
    decoded = plain.decode(
        compiled,
        assign,
        priority if options.variant.sequence == "free" else None,
        energy_aware=aware,
        safety_factor=safety,
        wait_repair=wait_repair,
        partial=partial,
    )
    best = history.best[-1] if history.best else None
    # the plain decoder must agree; under partial it may only do better (it also tries
    # full charges, plain decoder docstring)
    if best is not None and (decoded.penalty > best or (not partial and decoded.penalty != best)):
        raise ScheduleBug(f"ig: search scored {best}, plain decoder gives {decoded.penalty}")
    free = options.variant.sequence == "free"
    stats["assignment"] = assign.tolist()
    if free:
        stats["decode_order"] = order.tolist()
    execution = None
    if decoded.feasible:
        keys = priority if free else None
        execution = plan_execution(compiled, assign, keys, decoded.makespan, energy_aware=aware)
    result = to_result(
        compiled,
        decoded,
        "ig",
        options.variant,
        runtime_s=time.perf_counter() - t0,
        seed=options.seed,
        stats=stats,
        execution=execution,
        history=history,
        iterations=counts[0],
        evaluations=counts[1],
    )
    if not decoded.feasible:
        result.status = NO_SOLUTION
        result.message = (
            f"no feasible solution found in {counts[1]} evaluations "
            f"({decoded.reason}; this is not a proof that the instance is infeasible)"
        )
    return result


def _dp_result(
    compiled: CompiledInstance,
    options: SolveOptions,
    plans: list[RobotPlan],
    assign: np.ndarray,
    stats: dict[str, Any],
    history: History,
    counts: tuple[int, int],
    t0: float,
) -> Result:
    """The best solution's schedule as the DP planned it (the registry verifies it)."""
    schedule = Schedule([RobotSchedule(p.robot, robot_events(compiled, p)) for p in plans])
    makespan = schedule.makespan()
    stats["assignment"] = assign.tolist()
    stats["charging"] = "dp"
    return Result(
        solver="ig",
        variant=options.variant,
        status="feasible",
        objective=int(makespan),
        runtime_s=time.perf_counter() - t0,
        seed=options.seed,
        schedule=schedule,
        stats=stats,
        instance=compiled.name,
        history=history,
        execution=Execution(planned_makespan=int(makespan), executed_makespan=int(makespan)),
        iterations=counts[0],
        evaluations=counts[1],
    )


# ---------------------------------------------------------------------------- compiled core
# Invariant: the decoder's record arrays (rec) equal the current solution's (cur) everywhere
# before and after every evaluation; an evaluation from k0 overwrites them from k0 on, and
# _keep / _undo copy that tail one way or the other. ``work`` is the decoder's other scratch.


@njit(cache=True)
def _decode(k0, assign, order, inst, flags, work, rec, count):  # pragma: no cover - compiled
    valid = count[3]
    if k0 > valid:
        k0 = valid
    if flags[3]:
        k0 = 0  # partial charging: a charge's lookahead depends on the robot's later tasks
    ms, pen, reason, placed = decode_one(
        assign, order, k0, inst, flags, work[0], work[1], work[2], work[3], work[4], work[5],
        work[6], work[7], work[8], work[9], rec[0], rec[1], rec[2], rec[3], rec[4],
    )  # fmt: skip
    time = work[1]
    sec = 0.0
    for r in range(time.shape[0]):
        sec += float(time[r]) * float(time[r])
    count[1] += 1
    count[2] += order.shape[0] - k0
    return pen, sec, k0, placed


@njit(cache=True)
def _keep(k0, placed, work, rec, cur, end, count):  # pragma: no cover - compiled
    cur[:, k0:] = rec[:, k0:]
    end[:] = work[1]
    count[3] = placed


@njit(cache=True)
def _undo(k0, rec, cur):  # pragma: no cover - compiled
    rec[:, k0:] = cur[:, k0:]


@njit(cache=True)
def _restart(k0, o, order, inst, flags):  # pragma: no cover - compiled
    """Where to decode from when task ``o`` joins or leaves the solution at position ``k0``.

    With the wait repair (Eq 17) a task waits when it is the last of its order and every
    earlier order is complete, which depends on the tasks still to come: when ``o`` joins or
    leaves order m, the records of the earlier positions of order m and of every later order
    no longer hold, so the decode starts at the first of them. (A relocation or swap keeps the
    set of tasks: its records before the first changed position hold.)"""
    if not (flags[2] and inst[15]):
        return k0
    order_of = inst[13]
    m = order_of[o]
    for k in range(k0):
        if order_of[order[k]] >= m:
            return k
    return k0


@njit(cache=True)
def _begin(
    seed, assign, order, inst, flags, work, rec, cur, score, count, end, late
):  # pragma: no cover
    np.random.seed(seed)
    count[3] = 0
    pen, sec, k0, placed = _decode(0, assign, order, inst, flags, work, rec, count)
    _keep(0, placed, work, rec, cur, end, count)
    score[0] = pen
    score[1] = sec
    score[2] = pen
    score[3] = sec
    late[:] = pen


@njit(cache=True)
def _better(pen, sec, ref_pen, ref_sec):  # pragma: no cover - compiled
    return pen < ref_pen or (pen == ref_pen and sec < ref_sec)


@njit(cache=True)
def _move(order, pos, a, b):  # pragma: no cover - compiled
    """Move the entry at index a of the decode order to index b (shifting those between)."""
    x = order[a]
    if a < b:
        for i in range(a, b):
            order[i] = order[i + 1]
            pos[order[i]] = i
    else:
        for i in range(a, b, -1):
            order[i] = order[i - 1]
            pos[order[i]] = i
    order[b] = x
    pos[x] = b


@njit(cache=True)
def _targets(order, assign, r, a, out):  # pragma: no cover - compiled
    """Indices b to which moving the entry at index a puts it before each of robot r's tasks,
    or after its last; returns how many (the current index a when r has no task)."""
    n = 0
    last = -1
    for i in range(order.shape[0]):
        if i != a and assign[order[i]] == r:
            out[n] = i - 1 if a < i else i
            n += 1
            last = i
    if last < 0:
        out[0] = a
        return 1
    out[n] = last if a < last else last + 1
    return n + 1


@njit(cache=True)
def _insert_best(o, assign, order, pos, free, inst, flags, work, rec, cur, count, skip_robot, cand,
                 joins):  # pragma: no cover - compiled  # fmt: skip
    """Best and second-best robot (and position) for task o, which is out (assign[o] = -1);
    ``joins``: o is out in the records too (recreate), not only for this call (relocate).

    Returns (best_pen, best_sec, best_r, best_b, second_pen); the solution is left unchanged.
    """
    n_robots = inst[0].shape[0]
    best_pen = np.inf
    best_sec = np.inf
    best_r = -1
    best_b = pos[o]
    first = np.inf  # the two lowest per-robot penalties (regret-2)
    second = np.inf
    a = pos[o]
    # the entries before min(a, b) are the same for every trial move: scan them once
    start = _restart(a, o, order, inst, flags) if joins else a
    for r in range(n_robots):
        if r == skip_robot:
            continue
        n_b = _targets(order, assign, r, a, cand) if free else 1
        if not free:
            cand[0] = a
        r_best = np.inf
        for t in range(n_b):
            b = cand[t]
            if b != a:
                _move(order, pos, a, b)
            assign[o] = r
            pen, sec, k0, placed = _decode(min(start, b), assign, order, inst, flags, work, rec,
                                           count)  # fmt: skip
            _undo(k0, rec, cur)
            assign[o] = -1
            if b != a:
                _move(order, pos, b, a)
            if pen < r_best:
                r_best = pen
            if _better(pen, sec, best_pen, best_sec):
                best_pen, best_sec, best_r, best_b = pen, sec, r, b
        if r_best < first:
            first, second = r_best, first
        elif r_best < second:
            second = r_best
    return best_pen, best_sec, best_r, best_b, second


@njit(cache=True)
def _apply(
    o, r, b, assign, order, pos, inst, flags, work, rec, cur, end, count, joins
):  # pragma: no cover
    a = pos[o]
    if b != a:
        _move(order, pos, a, b)
    assign[o] = r
    k0 = _restart(min(a, b), o, order, inst, flags) if joins else min(a, b)
    pen, sec, k0, placed = _decode(k0, assign, order, inst, flags, work, rec, count)
    _keep(k0, placed, work, rec, cur, end, count)
    return pen, sec


@njit(cache=True)
def _remove(o, assign, order, pos, inst, flags, work, rec, cur, end, count):  # pragma: no cover
    assign[o] = -1
    k0 = _restart(pos[o], o, order, inst, flags)
    pen, sec, k0, placed = _decode(k0, assign, order, inst, flags, work, rec, count)
    _keep(k0, placed, work, rec, cur, end, count)
    return pen, sec


@njit(cache=True)
def _critical(end):  # pragma: no cover - compiled
    best = 0
    for r in range(end.shape[0]):
        if end[r] > end[best]:
            best = r
    return best


@njit(cache=True)
def _ruin(d, operator, assign, near, end, removed):  # pragma: no cover - compiled
    """Choose d distinct tasks to remove (random, critical robot, related); returns how many."""
    m = assign.shape[0]
    taken = np.zeros(m, dtype=np.bool_)
    n = 0
    if operator == 1:
        crit = _critical(end)
        own = np.flatnonzero(assign == crit)
        np.random.shuffle(own)
        for i in range(min(d, own.shape[0])):
            removed[n] = own[i]
            taken[own[i]] = True
            n += 1
    elif operator == 2:
        s = np.random.randint(m)
        for i in range(m):
            if n >= d:
                break
            j = near[s, i]
            if not taken[j]:
                removed[n] = j
                taken[j] = True
                n += 1
    while n < d:
        j = np.random.randint(m)
        if not taken[j]:
            removed[n] = j
            taken[j] = True
            n += 1
    return n


@njit(cache=True)
def _recreate(removed, n, regret, assign, order, pos, free, inst, flags, work, rec, cur, end, count,
              cand):  # pragma: no cover - compiled  # fmt: skip
    pen = np.inf
    sec = np.inf
    left = removed[:n].copy()
    np.random.shuffle(left)
    k = n
    while k > 0:
        pick = 0
        if regret:
            best_regret = -1.0
            for i in range(k):
                bp, bs, br, bb, second = _insert_best(left[i], assign, order, pos, free, inst,
                                                      flags, work, rec, cur, count, -1, cand,
                                                      True)  # fmt: skip
                gap = second - bp if second < np.inf else 1e300
                if gap > best_regret:
                    best_regret = gap
                    pick = i
        o = left[pick]
        bp, bs, br, bb, second = _insert_best(
            o, assign, order, pos, free, inst, flags, work, rec, cur, count, -1, cand, True
        )
        pen, sec = _apply(
            o, br, bb, assign, order, pos, inst, flags, work, rec, cur, end, count, True
        )
        left[pick] = left[k - 1]
        k -= 1
    return pen, sec


@njit(cache=True)
def _local_search(rounds, assign, order, pos, free, inst, flags, work, rec, cur, end, count, cand,
                  pen, sec):  # pragma: no cover - compiled  # fmt: skip
    """Relocate, then swap, tasks off the critical robot; first improvement, ``rounds`` times."""
    m = assign.shape[0]
    for _ in range(rounds):
        crit = _critical(end)
        improved = False
        own = np.flatnonzero(assign == crit)
        for i in range(own.shape[0]):  # relocate
            o = own[i]
            assign[o] = -1
            bp, bs, br, bb, second = _insert_best(
                o, assign, order, pos, free, inst, flags, work, rec, cur, count, crit, cand, False
            )
            assign[o] = crit
            if br >= 0 and _better(bp, bs, pen, sec):
                pen, sec = _apply(o, br, bb, assign, order, pos, inst, flags, work, rec, cur,
                                  end, count, False)  # fmt: skip
                improved = True
                break
        if improved:
            continue
        for i in range(own.shape[0]):  # swap
            o = own[i]
            for o2 in range(m):
                r2 = assign[o2]
                if r2 == crit or r2 < 0:
                    continue
                assign[o] = r2
                assign[o2] = crit
                p2, s2, k0, placed = _decode(min(pos[o], pos[o2]), assign, order, inst, flags,
                                             work, rec, count)  # fmt: skip
                if _better(p2, s2, pen, sec):
                    _keep(k0, placed, work, rec, cur, end, count)
                    pen, sec = p2, s2
                    improved = True
                    break
                _undo(k0, rec, cur)
                assign[o] = crit
                assign[o2] = r2
            if improved:
                break
        if not improved:
            break
    return pen, sec


@njit(cache=True)
def _snapshot(assign, order, cur, end, count, keep_assign, keep_order, keep_cur, keep_end):
    # pragma: no cover - compiled
    """Keep the current solution (``_settle`` goes back to it on rejection)."""
    keep_assign[:] = assign
    keep_order[:] = order
    keep_cur[:, :] = cur
    keep_end[:] = end
    count[4] = count[3]


@njit(cache=True)
def _refresh(assign, order, inst, flags, work, rec, cur, end, count):  # pragma: no cover
    """Decode the arrays from position 0 and make them the current solution's records."""
    pen, sec, k0, placed = _decode(0, assign, order, inst, flags, work, rec, count)
    _keep(0, placed, work, rec, cur, end, count)
    return pen, sec


@njit(cache=True)
def _propose(settings, assign, order, pos, inst, flags, work, rec, cur, count, end, near, cand,
             removed, keep_assign, keep_order, keep_cur, keep_end):  # pragma: no cover  # fmt: skip
    """Ruin, recreate and local search from the current solution (kept in ``keep_*``)."""
    ruin_min, ruin_max, ls_rounds, free = settings[0], settings[1], settings[3], settings[4] == 1
    m = assign.shape[0]
    _snapshot(assign, order, cur, end, count, keep_assign, keep_order, keep_cur, keep_end)
    d = min(m, ruin_min + np.random.randint(ruin_max - ruin_min + 1))
    n = _ruin(d, np.random.randint(3), assign, near, end, removed)
    for i in range(n):
        _remove(removed[i], assign, order, pos, inst, flags, work, rec, cur, end, count)
    pen, sec = _recreate(removed, n, np.random.randint(2) == 1, assign, order, pos, free,
                         inst, flags, work, rec, cur, end, count, cand)  # fmt: skip
    return _local_search(ls_rounds, assign, order, pos, free, inst, flags, work, rec,
                         cur, end, count, cand, pen, sec)  # fmt: skip


@njit(cache=True)
def _settle(acceptance, pen, sec, assign, order, pos, rec, cur, score, count, end, late,
            best_assign, best_order, keep_assign, keep_order, keep_cur, keep_end):  # pragma: no cover  # fmt: skip
    """Accept the proposed solution (score ``pen, sec``) or go back to the kept one."""
    cur_pen, cur_sec = score[0], score[1]
    accept = not _better(cur_pen, cur_sec, pen, sec)  # not worse
    if not accept:
        if acceptance == 0:
            accept = np.random.random() < np.exp(-(pen - cur_pen) / score[4])
        elif acceptance == 2:
            accept = pen <= late[count[0] % late.shape[0]]
    code = 0
    if accept:
        code = 1
        score[0], score[1] = pen, sec
        if _better(pen, sec, score[2], score[3]):
            code = 2
            score[2], score[3] = pen, sec
            best_assign[:] = assign
            best_order[:] = order
    else:
        assign[:] = keep_assign
        order[:] = keep_order
        for k in range(order.shape[0]):
            pos[order[k]] = k
        cur[:, :] = keep_cur
        rec[:, :] = keep_cur
        end[:] = keep_end
        count[3] = count[4]
    if acceptance == 2:
        late[count[0] % late.shape[0]] = score[0]
    count[0] += 1
    return code  # 0: rejected, 1: accepted, 2: accepted as the new best


@njit(cache=True)
def _iterate(iterations, max_evals, settings, assign, order, pos, inst, flags, work, rec, cur,
             score, count, end, late, near, best_assign, best_order, cand, removed, keep_assign,
             keep_order, keep_cur, keep_end):  # pragma: no cover  # fmt: skip
    for _ in range(iterations):
        if max_evals > 0 and count[1] >= max_evals:
            break
        pen, sec = _propose(settings, assign, order, pos, inst, flags, work, rec, cur, count, end,
                            near, cand, removed, keep_assign, keep_order, keep_cur, keep_end)  # fmt: skip
        _settle(settings[2], pen, sec, assign, order, pos, rec, cur, score, count, end, late,
                best_assign, best_order, keep_assign, keep_order, keep_cur, keep_end)  # fmt: skip
