"""Solver registry: one entry point, ``solve(compiled, solver=NAME, ...)``, for every solver.

Each solver module exposes ``solve(compiled, options) -> Result``. The registry loads it lazily
(so the CLI starts fast and optional back ends cost nothing until used), and passes **every**
returned schedule through :func:`easdst.verify.verify` (SPEC section 6): a schedule that fails
is a bug, raised as :class:`ScheduleBug`, never a data point.

Names: ``cpsat``, ``milp`` (``milp:highs`` by default; ``milp:gurobi``, ``milp:cplex``,
``milp:scip``, ``milp:cbc`` when installed), ``brute``, ``greedy``, ``apso``, ``pso``, ``ga``, ``ig`` (iterated greedy).
``lbbd`` takes ``warm_ig=SECONDS`` here, in the registry: ``ig`` first, then ``lbbd`` from its
schedule, both within the one time limit (:func:`_lbbd_after_ig`).
To add a solver, write a module with ``solve(compiled, options)`` and add a line to
``SOLVERS`` (README: "Adding a solver").
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from collections.abc import Callable
from typing import Any

from easdst.compiled import CompiledInstance
from easdst.errors import ScheduleBug, SolverError
from easdst.options import SolveOptions
from easdst.result import Result, Variant
from easdst.verify import check_result

__all__ = ["SOLVERS", "ScheduleBug", "SolveOptions", "get_solver", "solve", "split_name"]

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


#: Memory per (individual, task) of a population search: positions, velocities, personal
#: bests, decoded schedules and penalties, as float64 (an upper estimate).
_BYTES_PER_INDIVIDUAL_TASK = 8 * 8


def _heuristic_params(module: str, defaults: str) -> Callable[[dict[str, Any], str | None], None]:
    """The check of a population heuristic: its own :func:`heuristics.base.parse_params`."""

    def check(params: dict[str, Any], backend: str | None) -> None:
        from heuristics.base import parse_params

        parse_params(dict(params), getattr(importlib.import_module(module), defaults))

    return check


def _decoder_params(
    *flags: str, safety: bool = True
) -> Callable[[dict[str, Any], str | None], None]:
    """The check of a decoder-rule solver: ``safety_factor`` (a positive number, unless
    ``safety`` is False) and the named options (booleans)."""
    import math

    known = ("safety_factor", *flags) if safety else flags

    def check(params: dict[str, Any], backend: str | None) -> None:
        for key, value in params.items():
            if key not in known:
                raise SolverError(
                    f"unknown parameter {key!r}",
                    field=f"params.{key}",
                    fix="use " + ", ".join(known),
                )
            if key != "safety_factor":
                if not isinstance(value, bool):
                    raise SolverError(
                        f"{key} must be true or false, got {value!r}", field=f"params.{key}"
                    )
                continue
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not ok or not math.isfinite(value) or value <= 0:
                raise SolverError(
                    f"safety_factor must be a positive number, got {value!r}",
                    field="params.safety_factor",
                )

    return check


def _cpsat_params(params: dict[str, Any], backend: str | None) -> None:
    from ortools.sat.python import cp_model

    from formulation.cpsat import MODEL_PARAMS

    fields = cp_model.CpSolver().parameters
    for key in params:
        if key not in MODEL_PARAMS and not hasattr(fields, key):
            raise SolverError(
                f"unknown CP-SAT parameter {key!r}",
                field=f"params.{key}",
                fix="use a field of CP-SAT's SatParameters, or " + ", ".join(MODEL_PARAMS),
            )


def _milp_backend(params: dict[str, Any], backend: str | None) -> None:
    """The back end must exist and be installed (its options are the back end's own)."""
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


def _lbbd_params(params: dict[str, Any]) -> None:
    """``lbbd``: ``partition``, ``rush`` (booleans) and the registry's ``warm_ig`` (seconds);
    strings from ``--param`` are accepted (``true``/``false``, a number)."""
    import math

    for key, value in params.items():
        if key == "warm_ig":
            try:
                seconds = float(value) if not isinstance(value, bool) else math.nan
            except (TypeError, ValueError):
                seconds = math.nan
            if not math.isfinite(seconds) or seconds < 0:
                raise SolverError(
                    f"warm_ig must be a number of seconds >= 0, got {value!r}",
                    field="params.warm_ig",
                    fix="e.g. --param warm_ig=10",
                )
        elif key in ("partition", "rush"):
            text = str(value).lower()
            if not isinstance(value, bool) and text not in ("true", "false", "1", "0"):
                raise SolverError(
                    f"{key} must be true or false, got {value!r}", field=f"params.{key}"
                )
        else:
            raise SolverError(
                f"unknown parameter {key!r}",
                field=f"params.{key}",
                fix="use partition, rush, warm_ig",
            )


#: How each solver's ``params`` are checked before anything runs (issue 16): one place. A
#: solver without an entry takes any params (it must then refuse unknown ones itself).
PARAM_CHECKS: dict[str, Callable[[dict[str, Any], str | None], None]] = {
    "apso": _heuristic_params("heuristics.apso", "APSO_DEFAULTS"),
    "pso": _heuristic_params("heuristics.pso", "PSO_DEFAULTS"),
    "ga": _heuristic_params("heuristics.ga", "GA_DEFAULTS"),
    "lbbd": lambda params, backend: _lbbd_params(params),
    "ig": lambda params, backend: importlib.import_module("heuristics.ig").parse_params(params),
    "greedy": _decoder_params(),
    "brute": _decoder_params("wait_repair"),
    "cpsat": _cpsat_params,
    "milp": _milp_backend,
}


def check_solver(name: str, params: dict[str, Any] | None = None, n_tasks: int = 1) -> None:
    """Refuse an unknown solver, an unavailable back end, an unknown or bad parameter, or a
    population too large for this machine's memory, before anything runs."""
    from easdst.files import check_memory

    base, backend = split_name(name)
    get_solver(name)
    params = dict(params or {})
    if backend is not None and base != "milp":
        raise SolverError(f"{base} has no back ends ({name!r})", field="--solver", fix=base)
    check = PARAM_CHECKS.get(base)
    if check is not None:
        check(params, backend)
    population = params.get("population")
    if isinstance(population, int) and not isinstance(population, bool):
        check_memory(
            float(population) * max(n_tasks, 1) * _BYTES_PER_INDIVIDUAL_TASK,
            f"a population of {population:,} on {n_tasks} task(s)",
            SolverError,
            field="params.population (--population)",
            fix="use a smaller population",
        )


def _lbbd_after_ig(compiled: CompiledInstance, options: SolveOptions, t0: float) -> Result:
    """``lbbd`` warm-started with ``ig``'s schedule (``--param warm_ig=SECONDS``, issue 13).

    ``lbbd`` (middle layer) may not import ``heuristics/``; the registry (top) may, so the
    chain lives here: ``ig`` runs ``warm_ig`` seconds from the same seed, its verified schedule
    (or the caller's warm start, whichever is shorter) starts ``lbbd``, and ``lbbd`` gets what
    is left of ``time_limit`` (wall time from the call, so the limit still holds for the
    pair). ``stats["warm_ig"]`` records ig's objective and time.
    """
    import dataclasses

    params = dict(options.params)
    seconds = float(params.pop("warm_ig"))
    limit = options.time_limit
    if limit is not None:
        seconds = min(seconds, 0.5 * limit)
    warm = options.warm_start
    ig_info: dict[str, Any] = {"seconds": seconds}
    if seconds > 0 and compiled.n_tasks:
        ig_opts = dataclasses.replace(options, time_limit=seconds, params={}, warm_start=warm)
        got = get_solver("ig")(compiled, ig_opts)
        check_result(got, compiled, "ig")
        ig_info.update(objective=got.objective, runtime_s=round(time.perf_counter() - t0, 3))
        if got.objective is not None and (
            warm is None or warm.objective is None or got.objective < warm.objective
        ):
            warm = got
    left = None if limit is None else max(0.1, limit - (time.perf_counter() - t0))
    lbbd_opts = dataclasses.replace(options, time_limit=left, params=params, warm_start=warm)
    result = get_solver("lbbd")(compiled, lbbd_opts)
    result.stats = {**(result.stats or {}), "warm_ig": ig_info}
    result.runtime_s = time.perf_counter() - t0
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
    time_limit: float | None = None,
    seed: int = 0,
    workers: int = 1,
    params: dict[str, Any] | None = None,
    warm_start: Result | None = None,
    progress: bool = False,
    log: bool = False,
    check: bool = True,
) -> Result:
    """Solve ``compiled`` with the named solver and verify the schedule it returns."""
    base, backend = split_name(solver)
    fn = get_solver(solver)
    check_solver(solver, params, compiled.n_tasks)
    options = SolveOptions(
        variant=variant or Variant(),
        time_limit=time_limit,
        seed=seed,
        workers=workers,
        backend=backend,
        params=dict(params or {}),
        warm_start=warm_start,
        progress=progress,
        log=log,
    )
    t0 = time.perf_counter()
    if base == "lbbd" and "warm_ig" in options.params:
        result = _lbbd_after_ig(compiled, options, t0)
    else:
        result = fn(compiled, options)
    if not result.runtime_s:
        result.runtime_s = time.perf_counter() - t0
    result.instance = result.instance or compiled.name
    result.instance_digest = result.instance_digest or compiled.digest()
    if result.seed is None:
        result.seed = seed
    if check:
        check_result(result, compiled, solver)
    return result
