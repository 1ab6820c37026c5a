"""The centralised reference (SPEC section 9): every device's plan from one model.

The returned plan is re-checked: every device's local constraints hold (no brown-out against
the derated forecast) and Φ recomputed by :func:`~formulation.distributed.plan.score` equals the
solver's objective. A mismatch is a bug, never a data point.
"""

from __future__ import annotations

from dataclasses import dataclass

from formulation.distributed.backends import solve_model
from formulation.distributed.instance import SwarmInstance
from formulation.distributed.local import apply_row, best_row, device_plans, evaluate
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
        """Relative gap ``(bound − objective) / bound`` (0 when proven optimal, 1 without bound)."""
        if self.status == "optimal" or self.bound <= 0:
            return 0.0
        if self.bound == float("inf"):
            return 1.0
        return max(0.0, (self.bound - self.objective) / self.bound)


def solve_centralised(
    inst: SwarmInstance, solver: str = "cpsat", time_limit: float = 60.0, warm_start: bool = True
) -> CentralisedResult:
    """Solve the centralised time-indexed model with ``"cpsat"`` or ``"milp"`` (HiGHS).

    With ``warm_start`` CP-SAT starts from :func:`independent_plan` (feasible for the
    centralised model), so at a time limit it returns at least that plan and a valid bound.
    """
    start = independent_plan(inst) if warm_start else empty_plan(inst)
    m = build_model(inst, hint=start if warm_start else None)
    out = solve_model(m, solver, time_limit=time_limit)
    if out.objective is None:
        # The start plan is feasible (the empty plan always is: idle draw is part of the
        # data, so only a device that browns out while idle makes the model infeasible).
        plan = start
        assert all(not local_violations(inst, i, plan) for i in range(len(inst.devices)))
        objective = score(inst, plan).objective
        bound = _valid_bound(out.bound, objective)
        # the start plan is a schedule without proof: feasible (SPEC 6), unless it was refuted
        status = "feasible" if out.status == "no_solution" else out.status
        return CentralisedResult(
            solver, status, objective, bound, plan, out.runtime_s, len(m.names), len(m.rows)
        )
    plan = tuple(plan_from_values(m, out.values, empty_plan(inst)))
    for i in range(len(inst.devices)):
        bad = local_violations(inst, i, plan)
        if bad:
            raise AssertionError(f"{solver} plan breaks device {i}: {bad[0]}")
    phi = score(inst, plan)
    # At a time limit a cover variable y may sit at 0 under a covered slot, so the model
    # objective can only under-count Φ; at the optimum they are equal.
    if (
        phi.dropped
        or phi.objective < out.objective
        or (out.status == "optimal" and phi.objective != out.objective)
    ):
        raise AssertionError(f"{solver} objective {out.objective} but Φ(plan) = {phi}")
    objective = phi.objective
    if out.status != "optimal" and score(inst, start).objective > objective:
        plan, objective = start, score(inst, start).objective
    bound = float(objective) if out.status == "optimal" else _valid_bound(out.bound, objective)
    return CentralisedResult(
        solver, out.status, objective, bound, plan, out.runtime_s, len(m.names), len(m.rows)
    )


def _valid_bound(bound: float | None, objective: int) -> float:
    """CP-SAT's bound, or ``inf`` when it has none yet (it can report 0 before its first LP)."""
    return float(bound) if bound is not None and bound >= objective else float("inf")


def independent_plan(inst: SwarmInstance) -> Plan:
    """Every device's best plan believing its neighbours idle (enumerated; idle if too many).

    A device never plans a subtask whose cross-device input it believes absent, so the plan
    meets every coupling constraint: a feasible start for the centralised model.
    """
    plan: list[int | None] = list(empty_plan(inst))
    for i in range(len(inst.devices)):
        dp = device_plans(inst, i, plan, 0, inst.devices[i].e0, [0] * inst.slots)
        if dp is not None and len(dp.plans):
            values = evaluate(inst, dp.free, dp.plans, plan)
            plan = apply_row(dp, best_row(values), plan)
    return tuple(plan)
