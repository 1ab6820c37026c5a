"""The registry entry ``greedy``: greedy dispatch (:mod:`easdst.decoder.greedy`) as a solver.

The assignment of :func:`easdst.decoder.greedy.greedy_assignment` is decoded once more by
:func:`easdst.decoder.plain.decode` (which also checks deadlines and the order sequence) and
returned through :func:`easdst.decoder.to_result`. EA or EU (``options.variant.energy``): for
EU the plan is energy-blind; it is then executed with the reactive rule
(:func:`easdst.decoder.execute_eu`). The schedule is in global order, with full charges, so it
is valid for every variant (``sequence=free`` and ``charging=partial`` allow it). Its one
setting is :class:`GreedyParams` (``safety_factor``).
"""

from __future__ import annotations

import time

from easdst.compiled import CompiledInstance
from easdst.decoder import plan_execution, to_result
from easdst.decoder.greedy import greedy_assignment
from easdst.decoder.plain import decode
from easdst.options import SolveOptions
from easdst.params import SolverParams
from easdst.result import Result
from easdst.stop import StopReason
from heuristics.base import SafetyFactor


class GreedyParams(SolverParams):
    """Greedy dispatch's settings: the decoder rule's safety factor only."""

    safety_factor: SafetyFactor = 1.0
    """Multiplies ``reserve[o]`` in the decoder's charge test (source code: 1.15)."""


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Greedy dispatch (see the module docstring); ``params["safety_factor"]`` optional."""
    t0 = time.perf_counter()
    aware = options.variant.aware
    safety = GreedyParams.parse("greedy", options.params).safety_factor
    assign = greedy_assignment(compiled, energy_aware=aware, safety_factor=safety)
    decoded = decode(compiled, assign, energy_aware=aware, safety_factor=safety)
    stats: dict[str, object] = {"assignment": assign.tolist(), "safety_factor": safety}
    execution = (
        plan_execution(compiled, assign, None, decoded.makespan, energy_aware=aware)
        if decoded.feasible
        else None
    )
    result = to_result(
        compiled,
        decoded,
        "greedy",
        options.variant,
        runtime_s=time.perf_counter() - t0,
        seed=options.seed,
        stats=stats,
        execution=execution,
    )
    result.stop_reason = StopReason.COMPLETE
    if result.objective is not None:
        result.trace = [(round(time.perf_counter() - t0, 4), float(result.objective))]
    return result
