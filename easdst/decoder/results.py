"""Turn a decoded particle into the common :class:`~easdst.result.Result` (SPEC section 6)."""

from __future__ import annotations

from typing import Any

from easdst.compiled import CompiledInstance
from easdst.decoder.plain import Decoded
from easdst.result import Execution, History, Result, Variant

#: SPEC section 6: a solver that found no schedule without a proof of infeasibility (every
#: heuristic, brute force over the decoder) says ``no_solution``.
NO_SOLUTION = "no_solution"


def to_result(
    compiled: CompiledInstance,
    decoded: Decoded,
    solver: str,
    variant: Variant,
    *,
    runtime_s: float = 0.0,
    seed: int | None = None,
    bound: int | None = None,
    stats: dict[str, Any] | None = None,
    status: str | None = None,
    execution: Execution | None = None,
    history: History | None = None,
    trace: list[tuple[float, float]] | None = None,
    iterations: int | None = None,
    evaluations: int | None = None,
) -> Result:
    """A Result for a decoded particle.

    Feasible: status ``feasible`` (or ``status`` when given, e.g. ``optimal`` for brute force),
    objective = makespan, the schedule attached. Infeasible: status :data:`NO_SOLUTION` (a
    particle that does not decode is no proof), no objective and no schedule (heuristics report
    only feasible results, SPEC section 5), the decoder's reason as the message.
    """
    if decoded.feasible:
        result = Result(
            solver=solver,
            variant=variant,
            status=status or "feasible",
            objective=int(decoded.makespan),
            bound=bound,
            runtime_s=runtime_s,
            seed=seed,
            schedule=decoded.schedule,
            stats=dict(stats or {}),
            instance=compiled.name,
            execution=execution,
        )
    else:
        result = Result(
            solver=solver,
            variant=variant,
            status=status if status == "error" else NO_SOLUTION,
            runtime_s=runtime_s,
            seed=seed,
            bound=bound,
            stats=dict(stats or {}),
            instance=compiled.name,
            message=f"no feasible particle found: {decoded.reason}",
        )
    result.history, result.trace = history, trace
    result.iterations, result.evaluations = iterations, evaluations
    return result
