"""The one stop rule of every solve (SPEC section 13): :class:`Stop`, and its meter :class:`Clock`.

A solve stops on one rule built from any of four parts; the first part that binds ends it, and
the result says which (``Result.stop_reason``, SPEC section 6):

* ``time_limit``: wall seconds from the moment the solve starts (after the instance is loaded
  and after Numba's kernels are compiled: the registry compiles them before the clock starts,
  :func:`easdst.solvers.warm_up`). For timing studies; a result under it depends on the machine.
* ``work``: deterministic work, in the solver's own unit (:data:`WORK_UNITS`): decodes for the
  heuristics, CP-SAT's deterministic seconds for ``cpsat``, simplex iterations for the MILP, the
  same deterministic seconds for ``lbbd`` (its CP-SAT calls' deterministic time plus its other
  steps at fixed rates, :mod:`formulation.lbbd`). A run under a work budget with a seed is
  **bit-identical on every machine and load**; committed references use it.
* ``no_improvement``: iterations (the solver's own: a population iteration, an ig chunk, a
  Benders round) without a better incumbent.
* ``first_feasible``: stop at the first schedule.

Decisions:

* A rule may combine parts (``Stop(time_limit=60, work=5)`` or ``MaxWork(5) | MaxRuntime(60)``);
  the first to bind wins. A wall part beside a work part is a safety cap: when it binds, the
  result says ``stop_reason = "time"`` and is no longer reproducible.
* Limits a solve can never honour are refused, not capped: a wall limit above
  :data:`MAX_TIME_LIMIT` (one week) or a work budget above :data:`MAX_WORK` is one line, exit 2
  (``ig --time-limit 1e12`` on four tasks would otherwise never end).
* A sub-step of a solve (a warm start, a root bound, a subproblem, polishing) draws from the same
  :class:`Clock`: it gets :meth:`Clock.share` of what is left, and reports what it spent with
  :meth:`Clock.spend`; wall time is shared implicitly (one clock).
"""

from __future__ import annotations

import math
import time
from enum import StrEnum
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from easdst.errors import SolverError

__all__ = [
    "MAX_TIME_LIMIT",
    "MAX_WORK",
    "WORK_UNITS",
    "Clock",
    "Meter",
    "FirstFeasible",
    "MaxRuntime",
    "MaxWork",
    "NoImprovement",
    "Stop",
    "StopReason",
]

#: The largest wall limit accepted (s): one week. Anything longer is refused.
MAX_TIME_LIMIT = 7 * 24 * 3600.0
#: The largest work budget accepted, in any unit (1e12 decodes is days of search).
MAX_WORK = 1e12

#: What ``Stop.work`` counts for each solver (SPEC section 13).
WORK_UNITS: dict[str, str] = {
    "greedy": "decodes (greedy decodes once)",
    "brute": "decodes",
    "apso": "decodes",
    "pso": "decodes",
    "ga": "decodes",
    "ig": "decodes",
    "cpsat": "CP-SAT deterministic seconds",
    "milp": "branch-and-bound nodes (HiGHS mip_max_nodes)",
    "lbbd": "deterministic seconds (CP-SAT's, other steps at fixed rates)",
    "bound": "deterministic seconds (the ladder's LPs at fixed rates)",
}


class StopReason(StrEnum):
    """Which part of the rule ended a solve (``Result.stop_reason``)."""

    TIME = "time"
    WORK = "work"
    NO_IMPROVEMENT = "no_improvement"
    FIRST_FEASIBLE = "first_feasible"
    #: optimality or infeasibility was proved
    PROOF = "proof"
    #: the algorithm ran to its own end (greedy's one pass, brute force's full enumeration, a
    #: heuristic's own iteration count of the paper protocol)
    COMPLETE = "complete"


class Stop(BaseModel):
    """A stop rule: any of wall time, deterministic work, no improvement, first feasible.

    Parameters
    ----------
    time_limit
        Wall seconds from the start of the solve (None: no wall limit).
    work
        Deterministic work in the solver's unit (:data:`WORK_UNITS`; None: no work limit).
    no_improvement
        Iterations without a better incumbent (None: off).
    first_feasible
        Stop at the first schedule found.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    time_limit: float | None = Field(default=None, ge=0, le=MAX_TIME_LIMIT)
    work: float | None = Field(default=None, gt=0, le=MAX_WORK)
    no_improvement: int | None = Field(default=None, ge=1)
    first_feasible: bool = False

    @model_validator(mode="after")
    def _finite(self) -> Stop:
        for name in ("time_limit", "work"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{name} must be finite")
        return self

    @classmethod
    def make(cls, field: str = "--time-limit", **parts: Any) -> Stop:
        """A rule from keyword parts (None parts dropped), refused as one :class:`SolverError`
        line naming ``field`` and the part (``--time-limit 1e12``: above one week)."""
        given = {k: v for k, v in parts.items() if v is not None}
        try:
            return cls(**given)
        except ValidationError as exc:
            err = exc.errors()[0]
            part = str(err["loc"][0]) if err["loc"] else "stop"
            value = given.get(part)
            limits = {
                "time_limit": f"a number of seconds in [0, {MAX_TIME_LIMIT:.0f}] (one week)",
                "work": f"a work budget in (0, {MAX_WORK:.0e}]",
                "no_improvement": "an integer >= 1",
            }
            raise SolverError(
                f"stop rule: {part} must be {limits.get(part, 'valid')}, got {value!r}",
                field=field if part == "time_limit" else f"stop.{part}",
                fix="give a smaller, finite, positive limit",
            ) from None

    @property
    def deterministic(self) -> bool:
        """No wall part: the result does not depend on the machine or its load."""
        return self.time_limit is None

    def __or__(self, other: Stop) -> Stop:
        """Both rules at once: the tighter of each part."""

        def tighter(a: Any, b: Any) -> Any:
            return b if a is None else a if b is None else min(a, b)

        return Stop(
            time_limit=tighter(self.time_limit, other.time_limit),
            work=tighter(self.work, other.work),
            no_improvement=tighter(self.no_improvement, other.no_improvement),
            first_feasible=self.first_feasible or other.first_feasible,
        )

    def label(self) -> str:
        """A short text for reports: ``work 5`` or ``wall 10 s`` or ``work 5 | wall 60 s``."""
        parts = []
        if self.work is not None:
            parts.append(f"work {self.work:g}")
        if self.time_limit is not None:
            parts.append(f"wall {self.time_limit:g} s")
        if self.no_improvement is not None:
            parts.append(f"no improvement {self.no_improvement}")
        if self.first_feasible:
            parts.append("first feasible")
        return " | ".join(parts) or "none"


def MaxRuntime(seconds: float) -> Stop:  # noqa: N802 - reads like PyVRP's stopping criteria
    """Stop after ``seconds`` of wall time."""
    return Stop.make(time_limit=seconds)


def MaxWork(units: float) -> Stop:  # noqa: N802
    """Stop after ``units`` of deterministic work (:data:`WORK_UNITS`)."""
    return Stop.make(work=units)


def NoImprovement(iterations: int) -> Stop:  # noqa: N802
    """Stop after ``iterations`` iterations without a better incumbent."""
    return Stop.make(no_improvement=iterations)


def FirstFeasible() -> Stop:  # noqa: N802
    """Stop at the first schedule."""
    return Stop(first_feasible=True)


class Clock:
    """The meter of one solve under a :class:`Stop`: wall time since ``t0`` and work spent.

    Parameters
    ----------
    stop
        The rule.
    t0
        ``time.perf_counter()`` at the start of the solve (default: now).
    """

    def __init__(self, stop: Stop | None = None, t0: float | None = None) -> None:
        self.stop = stop or Stop()
        self.t0 = time.perf_counter() if t0 is None else t0
        self.work_done = 0.0

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def spend(self, work: float) -> None:
        """Count ``work`` units as done."""
        self.work_done += float(work)

    def time_left(self) -> float:
        """Wall seconds left (inf without a wall part)."""
        if self.stop.time_limit is None:
            return math.inf
        return max(0.0, self.stop.time_limit - self.elapsed())

    def work_left(self) -> float:
        """Work units left (inf without a work part)."""
        if self.stop.work is None:
            return math.inf
        return max(0.0, self.stop.work - self.work_done)

    def reason(self) -> StopReason | None:
        """The part of the rule that binds now (work before time), or None."""
        if self.stop.work is not None and self.work_done >= self.stop.work:
            return StopReason.WORK
        if self.stop.time_limit is not None and self.elapsed() >= self.stop.time_limit:
            return StopReason.TIME
        return None

    def share(self, fraction: float = 1.0, *, cap: Stop | None = None) -> Stop:
        """A rule for a sub-step: ``fraction`` of the time and of the work left (each part that
        exists), tightened by ``cap``. A sub-step under it spends from this clock's wall time
        by running; its work it reports back with :meth:`spend`."""
        time_limit = None
        if self.stop.time_limit is not None:
            time_limit = max(1e-3, fraction * self.time_left())
        work = None
        if self.stop.work is not None:
            work = max(1e-6, fraction * self.work_left())
        sub = Stop(time_limit=time_limit, work=work)
        return sub if cap is None else sub | cap


class Meter:
    """The ``now()`` of a solver's budgeting loops (decompositions, the bound ladder): wall
    seconds from ``time.perf_counter()``, or, under a work rule, **virtual seconds**: the work
    charged so far (CP-SAT's deterministic time of every call, other steps at fixed documented
    rates). Loops written as ``while meter.now() < deadline`` then stop at the same point on
    any machine under a work rule, and keep their wall behaviour otherwise.

    Parameters
    ----------
    clock
        The solve's clock. Virtual when its rule has a work part; its wall part, if any, stays
        a safety cap (:meth:`expired`).
    """

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.virtual = clock.stop.work is not None
        self.spent = 0.0

    def now(self) -> float:
        """Virtual seconds spent (work rule), else ``time.perf_counter()``."""
        return self.spent if self.virtual else time.perf_counter()

    def start(self) -> float:
        """``now()`` at the start of the solve (0 under a work rule, else the clock's ``t0``)."""
        return 0.0 if self.virtual else self.clock.t0

    def limit(self, default_seconds: float) -> float:
        """The budget in ``now()`` units: the work part, else the wall part, else the default."""
        if self.virtual:
            return float(self.clock.stop.work or 0.0)
        return float(self.clock.stop.time_limit or default_seconds)

    def charge(self, work: float) -> None:
        """Count ``work`` virtual seconds (a no-op on the wall clock); also on the clock."""
        if self.virtual:
            self.spent += float(work)
            self.clock.spend(float(work))

    def expired(self) -> bool:
        """The wall safety cap of a work rule has passed (never without a wall part)."""
        limit = self.clock.stop.time_limit
        return limit is not None and self.clock.elapsed() >= limit

    def cpsat(self, parameters: Any, seconds: float) -> None:
        """Limit one CP-SAT call to ``seconds`` of ``now()`` units: deterministic time under a
        work rule, wall time otherwise (then also capped by the wall part)."""
        if self.virtual:
            parameters.max_deterministic_time = max(1e-3, float(seconds))
            limit = self.clock.stop.time_limit
            if limit is not None:
                parameters.max_time_in_seconds = max(0.05, self.clock.time_left())
        else:
            parameters.max_time_in_seconds = max(0.05, float(seconds))

    def charge_cpsat(self, response: Any) -> None:
        """Charge a finished CP-SAT call's deterministic time (``solver.response_proto``)."""
        self.charge(float(response.deterministic_time))
