"""Pyomo MILP: back ends, big-M values, warm starts."""

from __future__ import annotations

import pyomo.environ as pyo
import pytest
from pyomo.repn import generate_standard_repn

from easdst.compiled import synthetic
from easdst.errors import SolverError
from easdst.result import Variant
from easdst.solvers import solve
from formulation.common import frame
from formulation.milp import EasdstMilp
from tests.formulation.test_cpsat import feasible_particles


@pytest.mark.parametrize("backend", ["gurobi", "cplex", "scip", "cbc"])
def test_missing_mip_solver_is_a_one_line_solver_error(backend: str) -> None:
    if pyo.SolverFactory(backend).available(exception_flag=False):
        pytest.skip(f"{backend} is installed here")
    with pytest.raises(SolverError) as info:
        solve(synthetic(seed=0), f"milp:{backend}", Variant())
    assert "\n" not in str(info.value) and backend in str(info.value)


def test_unknown_milp_backend_is_a_solver_error() -> None:
    with pytest.raises(SolverError, match="milp:highs"):
        solve(synthetic(seed=0), "milp:nosuch", Variant())


@pytest.mark.parametrize("variant", [Variant("fixed", "full"), Variant("free", "partial")])
def test_big_m_values_come_from_the_horizon_not_a_generic_constant(variant: Variant) -> None:
    ci = synthetic(seed=1, robots=2, tasks=5, capacity=1, battery=0.12)
    fr = frame(ci, variant, None)
    milp = EasdstMilp(ci, variant, fr.horizon, fr.bound)
    top = int(ci.e_max.max())
    max_dur = max(ci.charge_time(c, top) for c in range(ci.n_chargers))
    limit = max(fr.horizon + max_dur + int(ci.leg_time.max()), milp.E, int(ci.e_max.sum()))
    limit = max(limit, int(ci.charge_rate.max()))
    largest = 0.0
    for con in milp.m.component_data_objects(pyo.Constraint, active=True):
        repn = generate_standard_repn(con.body)
        largest = max([largest] + [abs(c) for c in repn.linear_coefs])
    assert 0 < largest <= limit


def test_warm_started_milp_is_never_worse_than_its_hint() -> None:
    ci = synthetic(seed=5, robots=3, tasks=8, capacity=1, battery=0.2)
    for hint in feasible_particles(ci, 2, seed=2):
        res = solve(ci, "milp", Variant("free", "full"), warm_start=hint, time_limit=1)
        assert res.stats["start"] == "warm_start"
        assert res.objective is not None and hint.objective is not None
        assert res.objective <= hint.objective
        assert res.bound is not None and res.bound <= res.objective


def test_time_limited_milp_reports_status_and_bound_honestly() -> None:
    ci = synthetic(seed=11, robots=3, tasks=10, capacity=1, battery=0.2)
    res = solve(ci, "milp", Variant("free", "partial"), time_limit=1)
    assert res.status in ("time_limit", "optimal")
    if res.objective is not None:
        assert res.bound is not None and res.bound <= res.objective
        assert (res.status == "optimal") == (res.bound == res.objective)


@pytest.mark.parametrize("variant", [Variant("fixed", "full"), Variant("free", "partial")])
def test_milp_start_from_a_decoder_schedule_satisfies_every_constraint(variant: Variant) -> None:
    from pyomo.contrib.solver.common.factory import SolverFactory

    from formulation.common import schedule_to_plan

    ci = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    for hint in feasible_particles(ci, 2):
        plan = schedule_to_plan(ci, hint.schedule)  # type: ignore[arg-type]
        assert plan is not None
        fr = frame(ci, variant, hint)
        milp = EasdstMilp(ci, variant, fr.horizon, fr.bound)
        milp.warm_start(fr.plan)  # type: ignore[arg-type]
        for var in milp.m.component_data_objects(pyo.Var):
            if var.is_integer():
                var.fix()
        res = SolverFactory("highs").solve(
            milp.m, threads=1, load_solutions=False, raise_exception_on_nonoptimal_result=False
        )
        assert res.incumbent_objective == fr.plan.makespan(ci)  # type: ignore[union-attr]
