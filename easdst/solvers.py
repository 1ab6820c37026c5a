"""Solver registry: one entry point, ``solve(compiled, solver=NAME, ...)``, for every solver.

Each solver module exposes ``solve(compiled, options) -> Result``. The registry loads it lazily
(so the CLI starts fast and optional back ends cost nothing until used), and passes **every**
returned schedule through :func:`easdst.verify.verify` (SPEC section 6): a schedule that fails
is a bug, raised as :class:`ScheduleBug`, never a data point.

Names: ``cpsat``, ``milp`` (``milp:highs`` by default; ``milp:gurobi``, ``milp:cplex``,
``milp:scip``, ``milp:cbc`` when installed), ``brute``, ``greedy``, ``apso``, ``pso``, ``ga``, ``ig`` (iterated greedy).
``lbbd`` takes ``warm_ig=SECONDS`` here, in the registry: ``ig`` first, then ``lbbd`` from its
schedule, both within the one time limit (:func:`_lbbd_after_ig`).
To add a solver, write a module with ``solve(compiled, options)`` and its params model (a
subclass of :class:`easdst.params.SolverParams`), and add a line to ``SOLVERS`` and to
``PARAMS`` (README: "Adding a solver").

Parameters (issue 32): :data:`PARAMS` names each solver's model; :func:`check_solver` parses
through it (the CLI, the benchmark configs and :func:`solve` alike), and :func:`solve` hands the
solver the converted values of the keys given, never the strings of ``--param``.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from collections.abc import Callable, Mapping
from typing import Any

from easdst.compiled import CompiledInstance
from easdst.errors import ScheduleBug, SolverError
from easdst.options import SolveOptions
from easdst.params import SolverParams
from easdst.result import Result, Status, Variant, trace_ending_at
from easdst.stop import Stop, StopReason
from easdst.verify import check_result

__all__ = [
    "PARAMS",
    "SOLVERS",
    "ScheduleBug",
    "SolveOptions",
    "check_solver",
    "get_solver",
    "params_model",
    "solve",
    "split_name",
]

SOLVERS: dict[str, str] = {
    "cpsat": "formulation.cpsat:solve",
    "milp": "formulation.milp:solve",
    "brute": "heuristics.brute:solve",
    "greedy": "heuristics.greedy:solve",
    "apso": "heuristics.apso:solve",
    "pso": "heuristics.pso:solve",
    "ga": "heuristics.ga:solve",
    "ig": "heuristics.ig:solve",
    "lbbd": "formulation.lbbd:solve",
}

#: Each solver's params model (issue 32), loaded lazily like :data:`SOLVERS`: ``check_solver``
#: parses through it, the CLI's help and ``easdst params`` and the docs list it.
PARAMS: dict[str, str] = {
    "cpsat": "formulation.cpsat:CpsatParams",
    "milp": "formulation.milp:MilpParams",
    "brute": "heuristics.brute:BruteParams",
    "greedy": "heuristics.greedy:GreedyParams",
    "apso": "heuristics.apso:ApsoParams",
    "pso": "heuristics.pso:PsoParams",
    "ga": "heuristics.ga:GaParams",
    "ig": "heuristics.ig:IgParams",
    "lbbd": "formulation.lbbd:LbbdParams",
}


#: Memory per (individual, task) of a population search: positions, velocities, personal
#: bests, decoded schedules and penalties, as float64 (an upper estimate).
_BYTES_PER_INDIVIDUAL_TASK = 8 * 8


def _milp_backend(backend: str | None) -> None:
    """The back end must exist and be installed (its options are checked by ``MilpParams``)."""
    from formulation.milp import BACKENDS

    name = backend or "highs"
    if name not in BACKENDS:
        raise SolverError(
            f"unknown MILP back end {name!r}",
            field="--solver",
            fix="use one of " + ", ".join(f"milp:{b}" for b in BACKENDS),
        )
    if name == "highs":
        available = importlib.util.find_spec("highspy") is not None
    else:
        import pyomo.environ as pyo

        try:
            available = bool(pyo.SolverFactory(name).available(exception_flag=False))
        except Exception:  # noqa: BLE001 - Pyomo plugins raise many kinds when a solver is absent
            available = False
    if not available:
        raise SolverError(
            f"MIP solver milp:{name} is not installed or not licensed on this machine",
            field="--solver",
            fix="install it, or use milp:highs",
        )


def params_model(name: str) -> type[SolverParams]:
    """The params model of solver ``name`` (a back end, as in ``milp:gurobi``, chooses)."""
    base, _ = split_name(name)
    get_solver(name)
    module_name, class_name = PARAMS[base].split(":")
    model: type[SolverParams] = getattr(importlib.import_module(module_name), class_name)
    return model.resolve(name)


def check_solver(
    name: str, params: Mapping[str, Any] | None = None, n_tasks: int = 1
) -> SolverParams:
    """Refuse an unknown solver, an unavailable back end, an unknown or bad parameter, or a
    population too large for this machine's memory, before anything runs.

    Returns
    -------
    SolverParams
        The params, validated and converted by the solver's model (:data:`PARAMS`).
    """
    from easdst.files import check_memory

    base, backend = split_name(name)
    get_solver(name)
    if backend is not None and base != "milp":
        raise SolverError(f"{base} has no back ends ({name!r})", field="--solver", fix=base)
    if base == "milp":
        _milp_backend(backend)
    model = params_model(name).parse(name, params)
    population = model.given().get("population")
    if isinstance(population, int):
        check_memory(
            float(population) * max(n_tasks, 1) * _BYTES_PER_INDIVIDUAL_TASK,
            f"a population of {population:,} on {n_tasks} task(s)",
            SolverError,
            field="params.population (--population)",
            fix="use a smaller population",
        )
    return model


def _lbbd_after_ig(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """``lbbd`` warm-started with ``ig``'s schedule (``--param warm_ig=SECONDS``, issue 13).

    ``lbbd`` (middle layer) may not import ``heuristics/``; the registry (top) may, so the
    chain lives here: ``ig`` runs from the same seed, its verified schedule (or the caller's
    warm start, whichever is shorter) starts ``lbbd``, and ``lbbd`` gets what is left of the
    one stop rule (the same clock, ``options.t0``). Under a wall rule ``ig`` gets ``warm_ig``
    seconds (at most half the limit); under a work rule (lbbd's deterministic seconds) it gets
    ``warm_ig`` of those, converted at :data:`IG_DECODES_PER_WORK_S` decodes each (at most
    half the budget), so the pair stays bit-identical. ``stats["warm_ig"]`` records ig's
    objective and time.
    """
    import dataclasses

    params = dict(options.params)
    seconds = float(params.pop("warm_ig"))
    stop = options.stop or Stop(time_limit=60.0)
    if stop.work is not None:
        seconds = min(seconds, 0.5 * stop.work)
        ig_stop = Stop(work=max(1.0, seconds * IG_DECODES_PER_WORK_S))
    else:
        if stop.time_limit is not None:
            seconds = min(seconds, 0.5 * stop.time_limit)
        ig_stop = Stop(time_limit=max(seconds, 1e-3))
    warm = options.warm_start
    ig_info: dict[str, Any] = {"seconds": seconds}
    rest = stop
    if seconds > 0 and compiled.n_tasks:
        ig_opts = dataclasses.replace(options, stop=ig_stop, params={}, warm_start=warm)
        got = get_solver("ig")(compiled, ig_opts)
        check_result(got, compiled, "ig")
        ig_info.update(
            objective=got.objective, runtime_s=round(time.perf_counter() - options.t0, 3)
        )
        if got.objective is not None and (
            warm is None or warm.objective is None or got.objective < warm.objective
        ):
            warm = got
        if stop.work is not None:  # what ig used is lbbd's no more
            rest = Stop(work=max(1e-3, stop.work - seconds), time_limit=stop.time_limit)
    lbbd_opts = dataclasses.replace(options, stop=rest, params=params, warm_start=warm)
    result = get_solver("lbbd")(compiled, lbbd_opts)
    result.stats = {**(result.stats or {}), "warm_ig": ig_info}
    return result


#: ``warm_ig`` under a work rule: decodes of ig per deterministic second of lbbd (ig decodes
#: about 2e5 solutions a second at M = 40 on this machine, measured with ``evaluations``).
IG_DECODES_PER_WORK_S = 200_000

#: Solvers whose Numba kernels :func:`warm_up` compiles, by what they run.
_HEURISTIC_KERNELS = ("ig", "apso", "pso", "ga")
_WARMED: set[str] = set()


def warm_up(solver: str) -> float:
    """Compile (or load from Numba's disk cache) the kernels ``solver`` runs, once per process,
    before its clock starts (SPEC section 13: a limit is search time, not compilation).

    Returns the seconds it took (0 when already done in this process): about 1 s with a warm
    disk cache, 30-60 s on an empty one (``easdst warmup`` does it once, with a progress line).
    """
    base, _ = split_name(solver)
    if base in _WARMED or base not in SOLVERS:
        return 0.0
    from heuristics.warmup import tiny_instance
    from heuristics.warmup import warm_up as warm_heuristics

    t0 = time.perf_counter()
    tiny = tiny_instance()
    if base in _HEURISTIC_KERNELS:
        warm_heuristics([base])
    elif base in ("cpsat", "milp"):  # their Numba parts: the greedy start and the root bounds
        from formulation.common import frame

        for variant in (Variant(), Variant(sequence="free")):
            frame(tiny, variant, None)
    else:  # greedy, brute: a pass; lbbd: its DP, subset tables, rush and chains, and ig's
        get_solver(base)(tiny, SolveOptions(variant=Variant(), time_limit=10.0))
        if base == "lbbd":
            warm_heuristics(["ig"])
    _WARMED.add(base)
    return time.perf_counter() - t0


#: The parts of the stop rule each solver honours (SPEC 13); a rule with another part is
#: refused before anything runs. Exact solvers have no iterations to count.
STOP_PARTS: dict[str, frozenset[str]] = {
    **{
        h: frozenset({"time_limit", "work", "no_improvement", "first_feasible"})
        for h in ("greedy", "apso", "pso", "ga", "ig", "lbbd")
    },
    "brute": frozenset({"time_limit", "work", "first_feasible"}),
    "cpsat": frozenset({"time_limit", "work", "first_feasible"}),
    "milp": frozenset({"time_limit", "work", "first_feasible"}),
}


def _check_rule(solver: str, rule: Stop | None) -> None:
    """Refuse a part of the rule that ``solver`` cannot honour, in one line."""
    if rule is None:
        return
    base = split_name(solver)[0]
    given = {k for k, v in rule.model_dump().items() if v not in (None, False)}
    unknown = sorted(given - STOP_PARTS.get(base, given))
    if unknown:
        raise SolverError(
            f"{base} cannot stop on {', '.join(unknown)}",
            field=f"stop.{unknown[0]}",
            fix="use " + ", ".join(sorted(STOP_PARTS[base])),
        )


def _rule(stop: Stop | None, time_limit: float | None, work: float | None) -> Stop | None:
    """The one stop rule of a call: ``stop`` tightened by ``time_limit`` and ``work`` (a bad
    limit is refused with one line, :meth:`easdst.stop.Stop.make`)."""
    parts = None
    if time_limit is not None or work is not None:
        parts = Stop.make(time_limit=time_limit, work=work)
    if stop is None:
        return parts
    return stop if parts is None else stop | parts


#: The heuristics a warm start may name (``warm_start="ig"``, ``--warm-start ig``).
WARM_SOLVERS = ("greedy", "apso", "ga", "pso", "ig")

#: Share of a wall rule that a named warm start (``warm_start="ig"``) may use.
WARM_SHARE = 0.25


def _named_warm_start(
    compiled: CompiledInstance,
    name: str,
    variant: Variant,
    seed: int,
    rule: Stop | None,
    t0: float,
) -> Result:
    """Run the warm-start heuristic ``name`` inside the solve's rule (SPEC 13): under a wall
    part it gets :data:`WARM_SHARE` of it from the same clock; under a work-only rule its own
    deterministic default (its iteration count), so the pair stays bit-identical."""
    if split_name(name)[0] not in WARM_SOLVERS:
        raise SolverError(
            f"unknown warm start {name!r}",
            field="--warm-start",
            fix="use " + ", ".join(WARM_SOLVERS) + " or a Result",
        )
    warm_up(name)
    sub = None
    if rule is not None and rule.time_limit is not None:
        sub = Stop(time_limit=max(1e-3, WARM_SHARE * rule.time_limit))
    options = SolveOptions(variant=variant, stop=sub, seed=seed, t0=t0)
    got = get_solver(name)(compiled, options)
    check_result(got, compiled, name)
    return got


def _never_worse(result: Result, hint: Result | None, compiled: CompiledInstance) -> Result:
    """The result, or the warm start when its schedule is shorter (issue 32: a solve given a
    warm start returns a schedule at least as good as it, for every solver). The hint's
    schedule is verified under the solve's variant first; one that fails is not used."""
    if hint is None or hint.schedule is None or hint.objective is None:
        return result
    if result.objective is not None and result.objective <= hint.objective:
        return result
    from easdst.verify import verify

    report = verify(hint.schedule, compiled, result.variant)
    if not report.ok:
        return result
    objective = int(report.makespan)
    if result.objective is not None and result.objective <= objective:
        return result
    if result.status == Status.INFEASIBLE:
        raise ScheduleBug(
            f"{result.solver} proves infeasible an instance whose warm start verifies "
            f"({objective} ds): a bug; report it with the instance"
        )
    bound = result.bound if result.bound is None else min(int(result.bound), objective)
    result.schedule, result.objective, result.bound = hint.schedule, objective, bound
    result.status = Status.OPTIMAL if bound is not None and bound >= objective else Status.FEASIBLE
    result.execution = hint.execution
    result.stats = {**(result.stats or {}), "kept_warm_start": hint.solver}
    result.trace = trace_ending_at(result.trace or [], objective, default_at=result.runtime_s)
    result.message = None
    return result


def split_name(name: str) -> tuple[str, str | None]:
    base, _, backend = name.partition(":")
    return base.strip().lower(), (backend.strip().lower() or None)


def get_solver(name: str) -> Callable[[CompiledInstance, SolveOptions], Result]:
    base, _ = split_name(name)
    if base not in SOLVERS:
        raise SolverError(
            f"unknown solver {name!r}", field="--solver", fix="use one of " + ", ".join(SOLVERS)
        )
    module_name, func_name = SOLVERS[base].split(":")
    module = importlib.import_module(module_name)
    return getattr(module, func_name)


def solve(
    compiled: CompiledInstance,
    solver: str = "greedy",
    variant: Variant | None = None,
    *,
    stop: Stop | None = None,
    time_limit: float | None = None,
    work: float | None = None,
    seed: int = 0,
    workers: int = 1,
    params: Mapping[str, Any] | None = None,
    warm_start: Result | str | None = None,
    progress: bool = False,
    log: bool = False,
    check: bool = True,
) -> Result:
    """Solve ``compiled`` with the named solver and verify the schedule it returns.

    Parameters
    ----------
    compiled
        The compiled instance.
    solver
        A name of :data:`SOLVERS` (``milp:BACKEND`` for a MILP back end).
    variant
        The problem variant (default: fixed sequence, full charging, energy aware).
    stop
        The stop rule (:class:`easdst.stop.Stop`, SPEC section 13); ``time_limit`` (wall
        seconds) and ``work`` (deterministic work in the solver's unit,
        :data:`easdst.stop.WORK_UNITS`) tighten it. None of the three: the solver's default.
    seed, workers
        Random seed; threads an exact solver may use.
    params
        Solver settings, parsed through the solver's model (:data:`PARAMS`); the solver
        receives the keys given, with converted values.
    warm_start
        A Result whose schedule starts the search, or the name of a heuristic (``greedy``,
        ``apso``, ``pso``, ``ga``, ``ig``) to run first inside the same rule. The returned
        schedule is never worse than the warm start's (:func:`_never_worse`).
    check
        Verify the returned schedule (SPEC section 6; always on outside tests of the verifier).

    The solver's Numba kernels are compiled before its clock starts (:func:`warm_up`); the
    clock then starts, and a named warm start, the solver and reading its answer all run on it.
    """
    base, backend = split_name(solver)
    fn = get_solver(solver)
    typed = check_solver(solver, params, compiled.n_tasks).given()  # converted: no strings
    rule = _rule(stop, time_limit, work)
    _check_rule(solver, rule)
    variant = variant or Variant()
    warm_up(base)
    t0 = time.perf_counter()
    hint: Result | None = None
    if isinstance(warm_start, str):
        hint = _named_warm_start(compiled, warm_start, variant, seed, rule, t0)
    else:
        hint = warm_start
    options = SolveOptions(
        variant=variant,
        stop=rule,
        t0=t0,
        seed=seed,
        workers=workers,
        backend=backend,
        params=typed,
        warm_start=hint,
        progress=progress,
        log=log,
    )
    if base == "lbbd" and "warm_ig" in options.params:
        result = _lbbd_after_ig(compiled, options)
    else:
        result = fn(compiled, options)
    result.runtime_s = time.perf_counter() - t0
    result.instance = result.instance or compiled.name
    result.instance_digest = result.instance_digest or compiled.digest()
    if result.seed is None:
        result.seed = seed
    if check:
        check_result(result, compiled, solver)
        result = _never_worse(result, hint, compiled)
    if result.stop_reason is None:
        result.stop_reason = (
            StopReason.PROOF
            if result.status
            in (
                Status.OPTIMAL,
                Status.INFEASIBLE,
            )
            else StopReason.COMPLETE
        )
    return result
