"""Solver registry: one entry point, ``solve(compiled, solver=NAME, ...)``, for every solver.

Each solver module exposes ``solve(compiled, options) -> Result``. The registry loads it lazily
(so the CLI starts fast and optional back ends cost nothing until used), and passes **every**
returned schedule through :func:`easdst.verify.verify` (SPEC section 6): a schedule that fails
is a bug, raised as :class:`ScheduleBug`, never a data point.

Names: ``cpsat``, ``milp`` (``milp:highs`` by default; ``milp:gurobi``, ``milp:cplex``,
``milp:scip``, ``milp:cbc`` when installed), ``brute``, ``greedy``, ``apso``, ``pso``, ``ga``, ``ig`` (iterated greedy).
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


#: How each solver's ``params`` are checked before anything runs (issue 16): one place. A
#: solver without an entry takes any params (it must then refuse unknown ones itself).
PARAM_CHECKS: dict[str, Callable[[dict[str, Any], str | None], None]] = {
    "apso": _heuristic_params("heuristics.apso", "APSO_DEFAULTS"),
    "pso": _heuristic_params("heuristics.pso", "PSO_DEFAULTS"),
    "ga": _heuristic_params("heuristics.ga", "GA_DEFAULTS"),
    "lbbd": _decoder_params("partition", safety=False),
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
