"""Shared core of the population heuristics (APSO, PSO, GA): parameters, evaluation, stopping,
results. Each heuristic module holds only what makes it that heuristic (a :class:`Search`).

Decisions (SPEC sections 5 and 8):

* **Evaluation** goes through the batch decoder only (:func:`easdst.decoder.batch.evaluate`),
  one call per population. Infeasible candidates get its graded penalty (larger than any
  feasible makespan), so the search can rank them; only feasible results are ever reported.
  The best candidate is decoded once more by the plain decoder to build the schedule, and
  the two decoders must agree on its makespan.
* **Iterations**: one iteration is one evaluation of the whole population; the initial
  population is iteration 1. ``evaluations`` counts decoded candidates (APSO's elitist learning
  adds one per convergence-state iteration; GA's elites are carried, not re-evaluated).
* **Stopping** (SPEC section 8): after ``iterations``; or when the best value recorded in the
  last ``stall`` iterations is the same (the study's "15 consecutive identical best values";
  ``stall = 0`` switches the rule off); or when ``options.time_limit`` seconds have passed
  (checked after each iteration). ``stats["stop_reason"]`` says which.
* **History** (``result.history``): per iteration, the best value found so far (``best``) and
  the mean of the population's values (``mean``), both on the penalty scale (= makespan in ds
  when feasible), and the wall time in seconds at which each iteration closed (``time_s``:
  the only load-dependent part of a result, read by the benchmark's solver comparison through
  ``result.trace``).
* **EA / EU** (``options.variant.energy``): EA searches with the energy-aware decoder. EU
  searches with the energy-blind decoder; its plan is then executed with the reactive rule
  (:func:`easdst.decoder.execute_eu`). The returned Result has ``energy=unaware`` and the
  planned schedule; ``result.execution`` carries the planned and executed makespans and the
  failures (for EA the plan is what is executed: both makespans equal, 0 failures).
* **Reproducibility**: ``rng = default_rng(SeedSequence(options.seed))``; nothing else is
  random and nothing depends on the clock except the time limit. Independent benchmark runs
  take their seeds from :func:`spawn_seeds`.
* **Warm start**: with ``params["seed_greedy"]`` the greedy assignment
  (:func:`easdst.decoder.greedy.greedy_assignment`) replaces one random member of the initial
  population; a complete ``options.warm_start`` schedule is injected the same way. Off by
  default under ``sequence=fixed``, as in the study.
* **Free sequences** (``sequence=free``, beyond the study): the random keys are repaired
  order-major (:func:`order_major`, ``params["order_major"]``, on by default) and the greedy
  particle, with keys in global order, is seeded by default (``seed_greedy`` unless given), so
  APSO, PSO and GA find a feasible schedule wherever greedy dispatch does. Measured on
  Scenario A (M = 20..80) and B (N = 6, 9, 10, 16), 3 seeds each, paper settings, 72 runs:
  without either, no feasible schedule at M >= 60 or on any Scenario B instance (49 runs
  without one); with the key repair alone, 5 runs without one (all at N = 16); with both, none.
* **Fair protocol**: every key above can be set from the command line
  (``easdst solve --param stall=0 --param seed_greedy=true ...``); the paper protocol stays the
  default. ``wait_repair`` (SPEC section 5) is off by default, as in paper mode.
* **Parameters** (issue 32): :class:`HeuristicParams` and one subclass per heuristic, beside
  it (``ApsoParams``, ``PsoParams``, ``GaParams``), are pydantic models
  (:class:`easdst.params.SolverParams`): ranges and types are checked once, strings from
  ``--param`` converted, and a heuristic reads typed attributes (its own through ``extra``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Annotated, Any, Protocol

import numpy as np
from pydantic import Field

from easdst.compiled import CompiledInstance
from easdst.params import SolverParams
from easdst.result import History, IncumbentLog, Result, Variant
from easdst.stop import Clock, StopReason

#: The decoder's safety factor (SPEC section 5): positive and finite.
SafetyFactor = Annotated[float, Field(gt=0)]


class HeuristicParams(SolverParams):
    """Settings every population heuristic reads (``options.params``; SPEC section 8).

    A heuristic's own settings are the fields its subclass adds (:class:`heuristics.apso.
    ApsoParams`, ...); :attr:`extra` holds them by name.
    """

    population: int = Field(100, ge=2)
    """S, the number of particles or individuals (paper: 100 and 1000)."""
    iterations: int = Field(100, ge=1)
    """Iteration budget: population evaluations, the first being the initial population."""
    stall: int = Field(15, ge=0)
    """Stop when the best value of the last ``stall`` iterations is identical (paper: 15); 0
    disables the rule."""
    safety_factor: SafetyFactor = 1.0
    """Multiplies ``reserve[o]`` in the decoder's charge test (source code: 1.15)."""
    seed_greedy: bool = False
    """Put the greedy assignment into the initial population (default on under
    ``sequence=free``)."""
    wait_repair: bool = False
    """Decode with the wait repair (SPEC section 5; off in paper mode)."""
    order_major: bool = True
    """``sequence=free`` only: repair the random keys so that the decoder takes the tasks
    order by order (:func:`order_major`)."""

    @property
    def extra(self) -> dict[str, Any]:
        """The heuristic's own settings (the fields its subclass adds), by name."""
        common = HeuristicParams.model_fields
        return {k: getattr(self, k) for k in type(self).model_fields if k not in common}


def order_major(priority: np.ndarray, order_of: np.ndarray) -> np.ndarray:
    """Random keys repaired so that the decoder takes the tasks order by order (Eq 15, 17).

    ``2 * order_of[o] + k / (1 + k)`` for a key ``k >= 0``: the map ``k / (1 + k)`` is
    increasing into ``[0, 1)``, so the keys keep their order within an order and every task of
    order m comes before every task of order m + 1. Unrepaired, random keys interleave the
    orders, and almost no particle of a warehouse instance meets the deadlines and the order
    sequence: with ``--sequence free`` APSO, PSO and GA found no feasible schedule on any
    Scenario A instance with M >= 60 or Scenario B instance (3 seeds each, paper settings),
    where greedy dispatch finds one at once. The repaired space still holds every schedule of
    ``sequence=fixed`` (keys increasing with the task index) and every reordering of a robot's
    tasks within an order.
    """
    keys = np.abs(np.asarray(priority, dtype=np.float64))
    return 2.0 * np.asarray(order_of, dtype=np.float64)[None, :] + keys / (1.0 + keys)


def spawn_seeds(root_seed: int, n: int) -> list[int]:
    """Seeds of ``n`` independent runs, drawn from one root (NumPy ``SeedSequence.spawn``).

    Child ``k`` is ``SeedSequence(root_seed).spawn(n)[k]``; its first 63 bits are returned as a
    plain int, so a run is reproduced by ``options.seed = spawn_seeds(root, n)[k]`` alone.
    """
    children = np.random.SeedSequence(root_seed).spawn(n)
    return [int(c.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)) for c in children]


@dataclass
class Incumbent:
    """Best candidate found so far (on the penalty scale)."""

    penalty: float = np.inf
    makespan: int = -1
    feasible: bool = False
    assign: np.ndarray | None = None
    priority: np.ndarray | None = None


class Context:
    """What a :class:`Search` sees: sizes, settings, the random stream, and the one evaluator.

    :meth:`evaluate` is the only way a heuristic scores candidates; it counts evaluations and
    keeps the incumbent.
    """

    def __init__(
        self,
        compiled: CompiledInstance,
        params: HeuristicParams,
        rng: np.random.Generator,
        *,
        energy_aware: bool,
        free: bool,
        partial: bool = False,
        t0: float | None = None,
    ) -> None:
        self.compiled = compiled
        self.partial = partial
        self.params = params
        self.rng = rng
        self.energy_aware = energy_aware
        self.free = free
        self.n_tasks = compiled.n_tasks
        self.n_robots = compiled.n_robots
        self.iteration = 0
        self.evaluations = 0
        self.t0 = time.perf_counter() if t0 is None else t0  # the solve's clock
        self.history_time: list[float] = []
        self.log = IncumbentLog(self.t0)  # the incumbent trace: feasible improving bests
        self.best = Incumbent()
        self.history_best: list[float] = []
        self.history_mean: list[float] = []
        self.seeds: list[tuple[np.ndarray, np.ndarray | None]] = []

    def evaluate(self, assign: np.ndarray, priority: np.ndarray | None = None) -> np.ndarray:
        """Penalty of each row of ``assign[S, M]`` (with ``priority[S, M]`` when free)."""
        from easdst.decoder.batch import evaluate

        assign = np.ascontiguousarray(assign, dtype=np.int64)
        if priority is not None:
            priority = np.ascontiguousarray(priority, dtype=np.float64)
            if self.free and self.params.order_major:
                priority = order_major(priority, self.compiled.order_of)
        ev = evaluate(
            self.compiled,
            assign,
            priority if self.free else None,
            energy_aware=self.energy_aware,
            safety_factor=self.params.safety_factor,
            **self.rules(),
        )
        penalty = np.asarray(ev.penalty, dtype=np.float64)
        self.evaluations += len(penalty)
        k = int(np.argmin(penalty))
        if penalty[k] < self.best.penalty:
            self.best = Incumbent(
                penalty=float(penalty[k]),
                makespan=int(ev.makespan[k]),
                feasible=bool(ev.feasible[k]),
                assign=assign[k].copy(),
                priority=None if priority is None or not self.free else priority[k].copy(),
            )
        return penalty

    def rules(self) -> dict[str, bool]:
        """The decoder options of this run (SPEC section 5): wait repair, partial charging."""
        return {"wait_repair": self.params.wait_repair, "partial": self.partial}

    def record(self, population_penalty: np.ndarray) -> None:
        """Close an iteration: log the best so far and the population mean."""
        self.iteration += 1
        self.history_best.append(float(self.best.penalty))
        self.history_mean.append(float(np.mean(population_penalty)))
        self.history_time.append(round(time.perf_counter() - self.t0, 4))
        if self.best.feasible:
            self.log.record(self.best.makespan, self.history_time[-1])

    def progress(self) -> float:
        """Fraction of the iteration budget used, in [0, 1] (for schedules like APSO's sigma)."""
        return min(1.0, self.iteration / self.params.iterations)


class Search(Protocol):
    """One population heuristic: ``start`` evaluates an initial population, ``step`` one more.

    Both return the penalties of the current population (for the history); both score
    candidates only through ``ctx.evaluate``.
    """

    def start(self, ctx: Context) -> np.ndarray: ...

    def step(self, ctx: Context) -> np.ndarray: ...


#: The heuristic's own word for why it stopped (``stats["stop_reason"]``) and the part of the
#: stop rule it is (``Result.stop_reason``, SPEC section 13).
STOP_REASONS: dict[str, StopReason] = {
    "iterations": StopReason.WORK,
    "evaluations": StopReason.WORK,
    "stall": StopReason.NO_IMPROVEMENT,
    "no_improvement": StopReason.NO_IMPROVEMENT,
    "first_feasible": StopReason.FIRST_FEASIBLE,
    "time_limit": StopReason.TIME,
    "no tasks": StopReason.COMPLETE,
}


def stop_reason(ctx: Context, clock: Clock) -> str | None:
    """Why to stop after the iteration just recorded, or None to go on (SPEC sections 8, 13).

    The paper's own rule (``iterations``, ``stall``) first, then the solve's stop rule:
    its work part counts decodes (``ctx.evaluations``), ``no_improvement`` iterations without
    a better best, ``first_feasible`` a feasible best, and wall time last.
    """
    p, stop = ctx.params, clock.stop
    clock.work_done = float(ctx.evaluations)
    if ctx.iteration >= p.iterations:
        return "iterations"
    if p.stall and len(ctx.history_best) >= p.stall:
        last = ctx.history_best[-p.stall :]
        if all(v == last[0] for v in last):
            return "stall"
    if stop.work is not None and ctx.evaluations >= stop.work:
        return "evaluations"
    n = stop.no_improvement
    if (
        n is not None
        and len(ctx.history_best) > n
        and ctx.history_best[-1] >= ctx.history_best[-1 - n]
    ):
        return "no_improvement"
    if stop.first_feasible and ctx.best.feasible:
        return "first_feasible"
    if stop.time_limit is not None and clock.elapsed() >= stop.time_limit:
        return "time_limit"
    return None


def run(
    compiled: CompiledInstance,
    options: Any,
    solver: str,
    make_search: Any,
    params_model: type[HeuristicParams],
) -> Result:
    """Run one heuristic end to end and return its verified-ready :class:`Result`.

    Parameters
    ----------
    compiled
        The instance.
    options
        :class:`easdst.solvers.SolveOptions` (variant, seed, time_limit, params, warm_start).
    solver
        Registry name written into the result (``apso``, ``pso``, ``ga``).
    make_search
        ``make_search(ctx) -> Search``, called once the context exists.
    params_model
        The heuristic's params model (:class:`HeuristicParams` and its own fields).
    """
    clock = options.clock()
    t0 = clock.t0
    variant: Variant = options.variant
    given = dict(options.params or {})
    if variant.sequence == "free" and given.get("seed_greedy") is None:
        given["seed_greedy"] = True  # free sequences: seeded by default (module docstring)
    params = params_model.parse(solver, given)
    rng = np.random.default_rng(np.random.SeedSequence(options.seed))
    ctx = Context(
        compiled,
        params,
        rng,
        energy_aware=variant.aware,
        free=variant.sequence == "free",
        partial=variant.charging == "partial",
        t0=t0,
    )
    ctx.seeds = _warm_seeds(compiled, options, params, ctx)
    search = make_search(ctx)
    reason: str | None = None
    if compiled.n_tasks == 0:
        reason = "no tasks"
    else:
        pen = search.start(ctx)
        ctx.record(pen)
        while (reason := stop_reason(ctx, clock)) is None:
            pen = search.step(ctx)
            ctx.record(pen)
    result = build_result(compiled, options, solver, ctx, reason or "iterations", t0)
    result.stop_reason = STOP_REASONS.get(reason or "iterations", StopReason.COMPLETE)
    extra_stats = getattr(search, "extra_stats", None)
    if extra_stats is not None:
        result.stats.update(extra_stats())
    return result


def _warm_seeds(
    compiled: CompiledInstance, options: Any, params: HeuristicParams, ctx: Context
) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Assignments to inject into the initial population (greedy, a given warm start)."""
    m = compiled.n_tasks
    order_keys = np.arange(m, dtype=np.float64) / max(m, 1) if ctx.free else None
    seeds: list[tuple[np.ndarray, np.ndarray | None]] = []
    if params.seed_greedy and m:
        from easdst.decoder.greedy import greedy_assignment

        greedy = np.asarray(
            greedy_assignment(
                compiled, energy_aware=ctx.energy_aware, wait_repair=params.wait_repair
            )
        )
        seeds.append((greedy.astype(np.int64), order_keys))
    warm = getattr(options, "warm_start", None)
    if warm is not None and warm.schedule is not None and m:
        assign = np.asarray(warm.schedule.assignment(m), dtype=np.int64)
        if (assign >= 0).all() and (assign < compiled.n_robots).all():
            seeds.append((assign, order_keys))
    return seeds[: params.population]


def build_result(
    compiled: CompiledInstance,
    options: Any,
    solver: str,
    ctx: Context,
    reason: str,
    t0: float,
) -> Result:
    """Decode the incumbent with the plain decoder and wrap it (SPEC section 6)."""
    from easdst.decoder import plain, plan_execution, to_result
    from easdst.decoder.results import NO_SOLUTION

    variant: Variant = options.variant
    history = History(
        best=list(ctx.history_best), mean=list(ctx.history_mean), time_s=list(ctx.history_time)
    )
    trace = ctx.log.trace()  # feasible improving bests, seconds from the solve's start
    stats: dict[str, Any] = {
        "stop_reason": reason,
        "population": ctx.params.population,
        "safety_factor": ctx.params.safety_factor,
        "wait_repair": ctx.params.wait_repair,
        "seed_greedy": ctx.params.seed_greedy,
        "stall": ctx.params.stall,
        **{k: v for k, v in ctx.params.extra.items()},
    }
    best = ctx.best
    if compiled.n_tasks == 0:
        best = Incumbent(penalty=0.0, makespan=0, feasible=True, assign=np.zeros(0, np.int64))
    if not best.feasible or best.assign is None:
        return Result(
            solver=solver,
            variant=variant,
            status=NO_SOLUTION,
            runtime_s=time.perf_counter() - t0,
            seed=options.seed,
            stats=stats,
            instance=compiled.name,
            message=f"no feasible candidate found in {ctx.evaluations} evaluations "
            "(this is not a proof that the instance is infeasible)",
            history=history,
            trace=trace,
            iterations=ctx.iteration,
            evaluations=ctx.evaluations,
        )
    decoded = plain.decode(
        compiled,
        best.assign,
        best.priority,
        energy_aware=ctx.energy_aware,
        safety_factor=ctx.params.safety_factor,
        **ctx.rules(),
    )
    if not decoded.feasible or int(decoded.makespan) != best.makespan:
        from easdst.errors import ScheduleBug

        raise ScheduleBug(
            f"{solver}: batch decoder says makespan {best.makespan}, plain decoder "
            f"{decoded.makespan} ({decoded.reason})"
        )
    execution = plan_execution(
        compiled, best.assign, best.priority, decoded.makespan, energy_aware=ctx.energy_aware
    )
    return to_result(
        compiled,
        decoded,
        solver,
        variant,
        seed=options.seed,
        stats=stats,
        runtime_s=time.perf_counter() - t0,
        execution=execution,
        history=history,
        trace=trace,
        iterations=ctx.iteration,
        evaluations=ctx.evaluations,
    )
