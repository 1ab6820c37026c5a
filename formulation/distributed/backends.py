"""Solve a :class:`~formulation.distributed.model.LinearModel` with CP-SAT or Pyomo + HiGHS.

Both translate the model row by row. CP-SAT uses the snake_case API with ``num_workers``
workers (1 by default: deterministic); HiGHS runs through Pyomo's APPSI interface with one
thread (HiGHS threads are process-global). A solve returns the proven optimum, or the best
solution and the bound with the status ``time_limit``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from easdst.errors import SolverError
from formulation.distributed.model import LinearModel

SOLVERS = ("cpsat", "milp")


@dataclass(frozen=True)
class SolveOutcome:
    """Result of one solve.

    Parameters
    ----------
    status
        ``"optimal"``, ``"feasible"`` (a solution, not proven), ``"no_solution"`` (none, no
        proof) or ``"infeasible"`` (SPEC section 6).
    objective
        Value of the model objective at the returned solution (``None`` without one).
    bound
        Proven upper bound on the objective (maximisation).
    values
        Value of every variable, in model order (empty without a solution).
    runtime_s
        Wall time of the solve.
    """

    status: str
    objective: int | None
    bound: float | None
    values: tuple[float, ...]
    runtime_s: float


def solve_model(
    m: LinearModel,
    solver: str = "cpsat",
    time_limit: float = 30.0,
    workers: int = 1,
    deterministic_time: float | None = None,
) -> SolveOutcome:
    """Maximise ``m``'s objective with ``solver`` (``"cpsat"`` or ``"milp"``)."""
    if solver == "cpsat":
        return _solve_cpsat(m, time_limit, workers, deterministic_time)
    if solver in ("milp", "milp:highs"):
        return _solve_highs(m, time_limit)
    raise SolverError(
        f"unknown solver {solver!r}", field="solver", fix=f"use one of {', '.join(SOLVERS)}"
    )


def _solve_cpsat(
    m: LinearModel, time_limit: float, workers: int, deterministic_time: float | None
) -> SolveOutcome:
    from ortools.sat.python import cp_model

    start = time.perf_counter()
    model = cp_model.CpModel()
    v = [
        model.new_int_var(int(lo), int(hi), name)
        for name, lo, hi in zip(m.names, m.lb, m.ub, strict=True)
    ]
    for coeffs, sense, rhs in m.rows:
        expr = cp_model.LinearExpr.weighted_sum([v[j] for j in coeffs], list(coeffs.values()))
        if sense == "<=":
            model.add(expr <= rhs)
        elif sense == ">=":
            model.add(expr >= rhs)
        else:
            model.add(expr == rhs)
    model.maximize(
        cp_model.LinearExpr.weighted_sum([v[j] for j in m.objective], list(m.objective.values()))
    )
    for j, val in m.hint.items():
        model.add_hint(v[j], val)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers
    solver.parameters.max_time_in_seconds = time_limit
    # Level 2 adds the LP relaxation of every row; on one worker it proves the 6x3x48 optima
    # in about a second, where the default level stalls at a weak bound.
    solver.parameters.linearization_level = 2
    if deterministic_time is not None:
        solver.parameters.max_deterministic_time = deterministic_time
    code = solver.solve(model)
    elapsed = time.perf_counter() - start
    if code == cp_model.OPTIMAL:
        status = "optimal"
    elif code == cp_model.FEASIBLE:
        status = "feasible"
    elif code == cp_model.INFEASIBLE:
        return SolveOutcome("infeasible", None, None, (), elapsed)
    else:  # no solution in time; CP-SAT's bound is still valid
        return SolveOutcome("no_solution", None, solver.best_objective_bound, (), elapsed)
    values = tuple(float(solver.value(x)) for x in v)
    return SolveOutcome(
        status, int(round(solver.objective_value)), solver.best_objective_bound, values, elapsed
    )


def _solve_highs(m: LinearModel, time_limit: float) -> SolveOutcome:
    import pyomo.environ as pyo
    from pyomo.contrib.appsi.base import TerminationCondition

    start = time.perf_counter()
    pm = pyo.ConcreteModel()
    idx = range(len(m.names))
    pm.v = pyo.Var(idx)
    for j in idx:
        pm.v[j].domain = pyo.Integers if m.integer[j] else pyo.Reals
        pm.v[j].setlb(m.lb[j])
        pm.v[j].setub(m.ub[j])
    pm.rows = pyo.ConstraintList()
    for coeffs, sense, rhs in m.rows:
        expr = sum(c * pm.v[j] for j, c in coeffs.items())
        if sense == "<=":
            pm.rows.add(expr <= rhs)
        elif sense == ">=":
            pm.rows.add(expr >= rhs)
        else:
            pm.rows.add(expr == rhs)
    pm.obj = pyo.Objective(
        expr=sum(c * pm.v[j] for j, c in m.objective.items()), sense=pyo.maximize
    )
    res = _highs_once(pm, time_limit, "on")
    if res.termination_condition == TerminationCondition.infeasible:
        # Observed with highspy 1.x on a few of these models: presolve reports "infeasible"
        # after "untransformed violations" while the model is feasible (CP-SAT solves it and
        # HiGHS without presolve agrees). The idle plan is always feasible, so re-check.
        res = _highs_once(pm, max(1.0, time_limit - (time.perf_counter() - start)), "off")
    elapsed = time.perf_counter() - start
    tc = res.termination_condition
    if tc == TerminationCondition.infeasible:
        return SolveOutcome("infeasible", None, None, (), elapsed)
    if res.best_feasible_objective is None:
        return SolveOutcome("no_solution", None, res.best_objective_bound, (), elapsed)
    res.solution_loader.load_vars()
    values = tuple(float(pyo.value(pm.v[j])) for j in idx)
    status = "optimal" if tc == TerminationCondition.optimal else "feasible"
    objective = int(round(sum(c * values[j] for j, c in m.objective.items())))
    return SolveOutcome(status, objective, float(res.best_objective_bound), values, elapsed)


def _highs_once(pm, time_limit: float, presolve: str):
    from pyomo.contrib.appsi.solvers import Highs

    opt = Highs()
    opt.config.time_limit = time_limit
    opt.config.load_solution = False
    opt.config.stream_solver = False
    opt.highs_options = {
        "threads": 1,
        "mip_rel_gap": 0.0,
        "mip_abs_gap": 0.0,
        "presolve": presolve,
    }
    return opt.solve(pm)
