"""Shared core of the population heuristics (APSO, PSO, GA): parameters, evaluation, stopping,
results. Each heuristic module holds only what makes it that heuristic (a :class:`Search`).

Decisions (SPEC sections 5 and 8):

* **Evaluation** goes through the batch decoder only (:func:`easdst.decoder.batch.evaluate`),
  one call per population. Infeasible candidates get its graded penalty (larger than any
  feasible makespan), so the search can rank them; only feasible results are ever reported.
  The best candidate is decoded once more by the reference decoder to build the schedule, and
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
  default, as in the study.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.errors import SolverError
from easdst.result import History, Result, Variant

COMMON_DEFAULTS: dict[str, Any] = {
    "population": 100,
    "iterations": 100,
    "stall": 15,
    "safety_factor": 1.0,
    "seed_greedy": False,
}


@dataclass(frozen=True)
class HeuristicParams:
    """Settings every population heuristic reads (``options.params``; SPEC section 8).

    Parameters
    ----------
    population
        S, the number of particles or individuals (paper: 100 and 1000).
    iterations
        Iteration budget: population evaluations, the first being the initial population.
    stall
        Stop when the best value of the last ``stall`` iterations is identical (paper: 15);
        0 disables the rule.
    safety_factor
        Multiplies ``reserve[o]`` in the decoder's charge test (source code: 1.15).
    seed_greedy
        Put the greedy assignment into the initial population.
    extra
        The heuristic's own settings (e.g. PSO's ``form``), defaults filled in.
    """

    population: int = 100
    iterations: int = 100
    stall: int = 15
    safety_factor: float = 1.0
    seed_greedy: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.population < 2:
            raise SolverError(
                f"population must be at least 2, got {self.population}",
                field="params.population",
                fix="use --population 2 or more",
            )
        if self.iterations < 1:
            raise SolverError(
                f"iterations must be at least 1, got {self.iterations}",
                field="params.iterations",
                fix="use --iterations 1 or more",
            )
        if self.stall < 0:
            raise SolverError("stall must be >= 0", field="params.stall", fix="use 0 to disable")
        if not self.safety_factor > 0:
            raise SolverError(
                "safety_factor must be positive", field="params.safety_factor", fix="e.g. 1.0"
            )


def parse_params(params: dict[str, Any], extra_defaults: dict[str, Any]) -> HeuristicParams:
    """Validate ``options.params`` against the common keys and the heuristic's own keys.

    Unknown keys are refused (a typo would otherwise be silently ignored); a value of None
    means "the default".
    """
    known = {**COMMON_DEFAULTS, **extra_defaults}
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise SolverError(
            f"unknown parameter(s) {', '.join(unknown)}",
            field=f"params.{unknown[0]}",
            fix="use one of " + ", ".join(sorted(known)),
        )
    merged = {**known, **{k: v for k, v in params.items() if v is not None}}
    for key, default in known.items():
        merged[key] = _coerce(key, merged[key], default)
    return HeuristicParams(
        population=merged["population"],
        iterations=merged["iterations"],
        stall=merged["stall"],
        safety_factor=merged["safety_factor"],
        seed_greedy=merged["seed_greedy"],
        extra={k: merged[k] for k in extra_defaults},
    )


def _coerce(key: str, value: Any, default: Any) -> Any:
    try:
        if isinstance(default, bool):
            if isinstance(value, str):
                if value.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(value)
                return value.lower() in ("true", "1", "yes")
            return bool(value)
        if isinstance(default, int):
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value)
        if isinstance(default, float):
            return float(value)
    except (TypeError, ValueError):
        raise SolverError(
            f"parameter {key} must be a {type(default).__name__}, got {value!r}",
            field=f"params.{key}",
            fix=f"e.g. {default!r}",
        ) from None
    return value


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
    ) -> None:
        self.compiled = compiled
        self.params = params
        self.rng = rng
        self.energy_aware = energy_aware
        self.free = free
        self.n_tasks = compiled.n_tasks
        self.n_robots = compiled.n_robots
        self.iteration = 0
        self.evaluations = 0
        self.t0 = time.perf_counter()
        self.history_time: list[float] = []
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
        ev = evaluate(
            self.compiled,
            assign,
            priority if self.free else None,
            energy_aware=self.energy_aware,
            safety_factor=self.params.safety_factor,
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

    def record(self, population_penalty: np.ndarray) -> None:
        """Close an iteration: log the best so far and the population mean."""
        self.iteration += 1
        self.history_best.append(float(self.best.penalty))
        self.history_mean.append(float(np.mean(population_penalty)))
        self.history_time.append(round(time.perf_counter() - self.t0, 4))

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


def stop_reason(ctx: Context, elapsed: float, time_limit: float | None) -> str | None:
    """Why to stop after the iteration just recorded, or None to go on (SPEC section 8)."""
    p = ctx.params
    if ctx.iteration >= p.iterations:
        return "iterations"
    if p.stall and len(ctx.history_best) >= p.stall:
        last = ctx.history_best[-p.stall :]
        if all(v == last[0] for v in last):
            return "stall"
    if time_limit is not None and elapsed >= time_limit:
        return "time_limit"
    return None


def run(
    compiled: CompiledInstance,
    options: Any,
    solver: str,
    make_search: Any,
    extra_defaults: dict[str, Any],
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
    extra_defaults
        The heuristic's own parameters and their defaults.
    """
    t0 = time.perf_counter()
    params = parse_params(dict(options.params or {}), extra_defaults)
    variant: Variant = options.variant
    rng = np.random.default_rng(np.random.SeedSequence(options.seed))
    ctx = Context(
        compiled, params, rng, energy_aware=variant.aware, free=variant.sequence == "free"
    )
    ctx.seeds = _warm_seeds(compiled, options, params, ctx)
    search = make_search(ctx)
    reason: str | None = None
    if compiled.n_tasks == 0:
        reason = "no tasks"
    else:
        pen = search.start(ctx)
        ctx.record(pen)
        while (reason := stop_reason(ctx, time.perf_counter() - t0, options.time_limit)) is None:
            pen = search.step(ctx)
            ctx.record(pen)
    result = build_result(compiled, options, solver, ctx, reason or "iterations", t0)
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

        greedy = np.asarray(greedy_assignment(compiled, energy_aware=ctx.energy_aware))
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
    """Decode the incumbent with the reference decoder and wrap it (SPEC section 6)."""
    from easdst.decoder import plan_execution, reference, to_result

    variant: Variant = options.variant
    history = History(
        best=list(ctx.history_best), mean=list(ctx.history_mean), time_s=list(ctx.history_time)
    )
    # the incumbent trace of a population search: the best so far at each iteration's time
    trace = list(zip(history.time_s, history.best, strict=False))
    stats: dict[str, Any] = {
        "stop_reason": reason,
        "population": ctx.params.population,
        "safety_factor": ctx.params.safety_factor,
        **{k: v for k, v in ctx.params.extra.items()},
    }
    best = ctx.best
    if compiled.n_tasks == 0:
        best = Incumbent(penalty=0.0, makespan=0, feasible=True, assign=np.zeros(0, np.int64))
    if not best.feasible or best.assign is None:
        return Result(
            solver=solver,
            variant=variant,
            status="infeasible",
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
    decoded = reference.decode(
        compiled,
        best.assign,
        best.priority,
        energy_aware=ctx.energy_aware,
        safety_factor=ctx.params.safety_factor,
    )
    if not decoded.feasible or int(decoded.makespan) != best.makespan:
        from easdst.errors import ScheduleBug

        raise ScheduleBug(
            f"{solver}: batch decoder says makespan {best.makespan}, reference decoder "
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
