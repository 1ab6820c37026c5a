"""What every solver receives (:class:`SolveOptions`): the one contract between the registry
(:mod:`easdst.solvers`, application layer) and the solvers (``formulation``, ``heuristics``).

It lives on the ground floor so that a solver never imports the registry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from easdst.result import Result, Variant


@dataclass
class SolveOptions:
    """What every solver receives.

    ``backend`` is the part after ``:`` in a name such as ``milp:gurobi``. ``params`` holds
    solver-specific settings (population, iterations, ...). ``warm_start`` is a Result whose
    schedule a solver may use as a hint. ``time_limit`` is in seconds (None: the solver's own
    default). ``workers`` is the number of threads an exact solver may use.
    """

    variant: Variant = field(default_factory=Variant)
    time_limit: float | None = None
    seed: int = 0
    workers: int = 1
    backend: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    warm_start: Result | None = None
    progress: bool = False
    log: bool = False
