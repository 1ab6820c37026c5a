"""The centralised reference (SPEC section 9): every device's plan from one model.

The returned plan is re-checked: every device's local constraints hold (no brown-out against
the derated forecast) and Φ recomputed by :func:`~formulation.distributed.plan.score` equals the
solver's objective. A mismatch is a bug, never a data point.
"""

from __future__ import annotations

from dataclasses import dataclass

from formulation.distributed.backends import solve_model
from formulation.distributed.instance import SwarmInstance
from formulation.distributed.model import build_model, plan_from_values
from formulation.distributed.plan import Plan, empty_plan, local_violations, score


@dataclass(frozen=True)
class CentralisedResult:
    """The reference: status, Φ of the plan, the proven bound, the plan and the solve time."""

    solver: str
    status: str
    objective: int
    bound: float
    plan: Plan
    runtime_s: float
    variables: int
    constraints: int

    @property
    def gap(self) -> float:
        """Relative gap ``(bound − objective) / bound`` (0 when proven optimal)."""
        if self.status == "optimal" or self.bound <= 0:
            return 0.0
        return max(0.0, (self.bound - self.objective) / self.bound)


def solve_centralised(
    inst: SwarmInstance, solver: str = "cpsat", time_limit: float = 60.0
) -> CentralisedResult:
    """Solve the centralised time-indexed model with ``"cpsat"`` or ``"milp"`` (HiGHS)."""
    m = build_model(inst)
    out = solve_model(m, solver, time_limit=time_limit)
    if out.objective is None:
        # The empty plan is always feasible (idle draw is part of the data, so only a
        # device that browns out while idle makes the model infeasible).
        plan = empty_plan(inst)
        objective = score(inst, plan).objective
        bound = out.bound if out.bound is not None else float("inf")
        return CentralisedResult(
            solver, out.status, objective, bound, plan, out.runtime_s, len(m.names), len(m.rows)
        )
    plan = tuple(plan_from_values(m, out.values, empty_plan(inst)))
    for i in range(len(inst.devices)):
        bad = local_violations(inst, i, plan)
        if bad:
            raise AssertionError(f"{solver} plan breaks device {i}: {bad[0]}")
    phi = score(inst, plan)
    if phi.objective != out.objective or phi.dropped:
        raise AssertionError(f"{solver} objective {out.objective} but Φ(plan) = {phi}")
    bound = float(out.objective) if out.status == "optimal" else float(out.bound or 0.0)
    return CentralisedResult(
        solver, out.status, out.objective, bound, plan, out.runtime_s, len(m.names), len(m.rows)
    )
