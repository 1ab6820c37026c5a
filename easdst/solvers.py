"""Solver registry: one entry point, ``solve(compiled, solver=NAME, ...)``, for every solver.

Each solver module exposes ``solve(compiled, options) -> Result``. The registry loads it lazily
(so the CLI starts fast and optional back ends cost nothing until used), and passes **every**
returned schedule through :func:`easdst.verify.verify` (SPEC section 6): a schedule that fails
is a bug, raised as :class:`ScheduleBug`, never a data point.

Names: ``cpsat``, ``milp`` (``milp:highs`` by default; ``milp:gurobi``, ``milp:cplex``,
``milp:scip``, ``milp:cbc`` when installed), ``brute``, ``greedy``, ``apso``, ``pso``, ``ga``.
To add a solver, write a module with ``solve(compiled, options)`` and add a line to
``SOLVERS`` (README: "Adding a solver").
"""

from __future__ import annotations

import importlib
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
    "lbbd": "formulation.lbbd:solve",
}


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
    if result.seed is None:
        result.seed = seed
    if check:
        check_result(result, compiled, solver)
    return result
