"""What every solver receives (:class:`SolveOptions`): the one contract between the registry
(:mod:`easdst.solvers`, application layer) and the solvers (``formulation``, ``heuristics``).

It lives on the ground floor so that a solver never imports the registry.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from easdst.result import Result, Variant
from easdst.stop import Clock, Stop


@dataclass
class SolveOptions:
    """What every solver receives.

    ``backend`` is the part after ``:`` in a name such as ``milp:gurobi``. ``params`` holds
    solver-specific settings (population, iterations, ...). ``warm_start`` is a Result whose
    schedule a solver may use as a hint. ``stop`` is the stop rule (:mod:`easdst.stop`, SPEC
    section 13); ``time_limit`` (seconds) is a shorthand that adds a wall part to it, and after
    construction always equals ``stop.time_limit``. With neither, each solver applies its own
    default. ``t0`` is when the solve's clock started (the registry's start, after the kernels
    are compiled, so a warm start run before the solver counts against the same limit).
    ``workers`` is the number of threads an exact solver may use.
    """

    variant: Variant = field(default_factory=Variant)
    time_limit: float | None = None
    stop: Stop | None = None
    t0: float = field(default_factory=time.perf_counter)
    seed: int = 0
    workers: int = 1
    backend: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    warm_start: Result | None = None
    progress: bool = False
    log: bool = False

    def __post_init__(self) -> None:
        if self.time_limit is not None:
            wall = Stop.make(time_limit=self.time_limit)
            self.stop = wall if self.stop is None else self.stop | wall
        self.time_limit = None if self.stop is None else self.stop.time_limit

    @property
    def has_limit(self) -> bool:
        """A stop rule with a wall or work part was given."""
        return self.stop is not None and (
            self.stop.time_limit is not None or self.stop.work is not None
        )

    def clock(self, default: Stop | None = None) -> Clock:
        """The meter of this solve: ``stop`` (``default`` where it has neither a wall nor a
        work part) from ``t0``."""
        stop = self.stop if self.has_limit or default is None else (self.stop or Stop()) | default
        return Clock(stop, self.t0)
