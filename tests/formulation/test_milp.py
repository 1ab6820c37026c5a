"""Pyomo MILP: back ends, big-M values, warm starts."""

from __future__ import annotations

import pyomo.environ as pyo
import pytest

from easdst.compiled import synthetic
from easdst.errors import SolverError
from easdst.result import Variant
from easdst.solvers import solve
from formulation.common import frame
from formulation.milp import MilpModel, highs_model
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
    compiled = synthetic(seed=1, robots=2, tasks=5, capacity=1, battery=0.12)
    fr = frame(compiled, variant, None)
    milp = MilpModel(compiled, variant, fr.horizon, fr.bound)
    top = int(compiled.e_max.max())
    max_dur = max(compiled.charge_time(c, top) for c in range(compiled.n_chargers))
    limit = max(
        fr.horizon + max_dur + int(compiled.leg_time.max()), milp.E, int(compiled.e_max.sum())
    )
    limit = max(limit, int(compiled.charge_rate.max()))
    largest = max(abs(v) for v in milp.lp.value)
    assert 0 < largest <= limit


def test_warm_started_milp_is_never_worse_than_its_hint() -> None:
    compiled = synthetic(seed=5, robots=3, tasks=8, capacity=1, battery=0.2)
    for hint in feasible_particles(compiled, 2, seed=2):
        res = solve(compiled, "milp", Variant("free", "full"), warm_start=hint, time_limit=1)
        assert res.stats["start"] == "warm_start"
        assert res.objective is not None and hint.objective is not None
        assert res.objective <= hint.objective
        assert res.bound is not None and res.bound <= res.objective


def test_time_limited_milp_reports_status_and_bound_honestly() -> None:
    compiled = synthetic(seed=11, robots=3, tasks=10, capacity=1, battery=0.2)
    res = solve(compiled, "milp", Variant("free", "partial"), time_limit=1)
    assert res.status in ("feasible", "optimal")
    if res.objective is not None:
        assert res.bound is not None and res.bound <= res.objective
        assert (res.status == "optimal") == (res.bound == res.objective)


@pytest.mark.parametrize("variant", [Variant("fixed", "full"), Variant("free", "partial")])
def test_milp_start_from_a_decoder_schedule_satisfies_every_constraint(variant: Variant) -> None:
    import highspy
    import numpy as np

    from formulation.common import schedule_to_plan

    compiled = synthetic(seed=3, robots=3, tasks=7, capacity=1, battery=0.15)
    for hint in feasible_particles(compiled, 2):
        plan = schedule_to_plan(compiled, hint.schedule)  # type: ignore[arg-type]
        assert plan is not None
        fr = frame(compiled, variant, hint)
        milp = MilpModel(compiled, variant, fr.horizon, fr.bound)
        milp.warm_start(fr.plan)  # type: ignore[arg-type]
        h = highs_model(milp.lp)
        start = milp.start_values
        assert start is not None
        for k in np.flatnonzero(milp.lp.integer):  # fix every integer column to its start
            h.changeColBounds(int(k), float(start[k]), float(start[k]))
        h.run()
        assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal
        assert round(h.getInfo().objective_function_value) == fr.plan.makespan(compiled)  # type: ignore[union-attr]


def test_pyomo_export_for_other_back_ends_has_the_same_optimum() -> None:
    from pyomo.contrib.solver.common.factory import SolverFactory

    from formulation.milp import to_pyomo

    compiled = synthetic(seed=1, robots=2, tasks=5, capacity=1, battery=0.12)
    variant = Variant("fixed", "full")
    fr = frame(compiled, variant, None)
    milp = MilpModel(compiled, variant, fr.horizon, fr.bound)
    res = SolverFactory("highs").solve(to_pyomo(milp.lp), threads=1, rel_gap=0, abs_gap=0.5)
    assert round(res.incumbent_objective) == solve(compiled, "milp", variant).objective
