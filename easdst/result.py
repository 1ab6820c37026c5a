"""Schedules and results: the one object every solver returns (SPEC section 6).

A :class:`Result` carries the solver name, the problem variant, a status, the objective and best
bound in ds, the runtime, the seed, and a :class:`Schedule`: one list of events per robot. Events
are ``travel`` (one compiled leg), ``wait``, ``charge`` and ``task`` (pick, loaded drive, drop).
Every schedule a solver returns must pass :func:`easdst.verify.verify`.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from easdst.errors import EasdstError


class Status(StrEnum):
    """What a solve established, with one meaning for every solver (SPEC section 6).

    ``optimal``: a valid bound equals the objective. ``feasible``: a schedule without a proof
    of optimality, whatever stopped the search. ``infeasible``: a proof that no schedule
    exists. ``no_solution``: no schedule and no proof (every heuristic that found nothing, an
    exact solver stopped by its limit). ``error``: the solver failed.
    """

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    NO_SOLUTION = "no_solution"
    ERROR = "error"


STATUSES: tuple[str, ...] = tuple(s.value for s in Status)
#: Written by easdst before issue 32 for "a schedule, stopped by the time limit": read as
#: ``feasible`` (with a schedule) or ``no_solution`` (without one).
LEGACY_TIME_LIMIT = "time_limit"
EVENT_KINDS: tuple[str, ...] = ("travel", "wait", "charge", "task")


@dataclass(frozen=True)
class Variant:
    """The problem variant (SPEC section 4): each a named option of every exact model.

    ``sequence``: ``fixed`` (tasks in global order per robot) or ``free``.
    ``charging``: ``full`` (a detour charges to E_max, Eq 9) or ``partial``.
    ``energy``: ``aware`` (EA) or ``unaware`` (EU: no energy constraints, no charging).
    """

    sequence: Literal["fixed", "free"] = "fixed"
    charging: Literal["full", "partial"] = "full"
    energy: Literal["aware", "unaware"] = "aware"

    def __post_init__(self) -> None:
        if self.sequence not in ("fixed", "free"):
            raise EasdstError(
                f"unknown sequence {self.sequence!r}",
                field="variant.sequence",
                fix="use fixed or free",
            )
        if self.charging not in ("full", "partial"):
            raise EasdstError(
                f"unknown charging {self.charging!r}",
                field="variant.charging",
                fix="use full or partial",
            )
        if self.energy not in ("aware", "unaware"):
            raise EasdstError(
                f"unknown energy {self.energy!r}",
                field="variant.energy",
                fix="use aware or unaware",
            )

    @property
    def aware(self) -> bool:
        return self.energy == "aware"

    def label(self) -> str:
        if self.energy == "unaware":
            return f"{self.sequence}/EU"
        return f"{self.sequence}/{self.charging}/EA"

    def to_dict(self) -> dict[str, str]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Variant:
        return cls(**{k: data[k] for k in ("sequence", "charging", "energy") if k in data})


#: The six variants every exact model offers (SPEC section 4), keyed by their label.
ALL_VARIANTS: dict[str, Variant] = {
    v.label(): v
    for v in (
        Variant("fixed", "full"),
        Variant("fixed", "partial"),
        Variant("free", "full"),
        Variant("free", "partial"),
        Variant("fixed", "full", "unaware"),
        Variant("free", "full", "unaware"),
    )
}


@dataclass
class Event:
    """One event of a robot's timeline; times in ds, energies in mJ (SPEC section 6)."""

    kind: str
    start: int
    end: int
    energy_before: int
    energy_after: int
    from_node: int | None = None
    to_node: int | None = None
    task: int | None = None
    charger: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items() if v is not None}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Event:
        def opt(key: str) -> int | None:
            value = data.get(key)
            return None if value is None else int(value)

        return cls(
            kind=str(data["kind"]),
            start=int(data["start"]),
            end=int(data["end"]),
            energy_before=int(data["energy_before"]),
            energy_after=int(data["energy_after"]),
            from_node=opt("from_node"),
            to_node=opt("to_node"),
            task=opt("task"),
            charger=opt("charger"),
        )


@dataclass
class RobotSchedule:
    robot: int
    events: list[Event] = field(default_factory=list)

    def tasks(self) -> list[int]:
        return [int(e.task) for e in self.events if e.kind == "task" and e.task is not None]

    def end(self) -> int:
        return max((e.end for e in self.events), default=0)


@dataclass
class Schedule:
    robots: list[RobotSchedule]

    def makespan(self) -> int:
        """Latest task end (Eq 14); 0 with no task."""
        ends = [e.end for r in self.robots for e in r.events if e.kind == "task"]
        return max(ends, default=0)

    def assignment(self, n_tasks: int) -> list[int]:
        """Robot of each task (-1 if unassigned): the particle of Fig 4."""
        out = [-1] * n_tasks
        for rs in self.robots:
            for t in rs.tasks():
                if 0 <= t < n_tasks:
                    out[t] = rs.robot
        return out

    def to_list(self) -> list[dict[str, Any]]:
        return [{"robot": r.robot, "events": [e.to_dict() for e in r.events]} for r in self.robots]

    @classmethod
    def from_list(cls, data: list[dict[str, Any]]) -> Schedule:
        return cls(
            [
                RobotSchedule(int(r["robot"]), [Event.from_dict(e) for e in r["events"]])
                for r in data
            ]
        )


@dataclass
class History:
    """A population search's progress: per iteration, the best and mean penalty of the
    population so far and the seconds since the solve started (equal lengths)."""

    best: list[float] = field(default_factory=list)
    mean: list[float] = field(default_factory=list)
    time_s: list[float] = field(default_factory=list)

    def to_dict(self) -> dict[str, list[float]]:
        return {"best": self.best, "mean": self.mean, "time_s": self.time_s}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> History:
        return cls(
            best=list(data.get("best") or []),
            mean=list(data.get("mean") or []),
            time_s=list(data.get("time_s") or []),
        )


class IncumbentLog:
    """The one incumbent log of a solve: ``(seconds since the solve began, objective)`` of
    every improving schedule, in order. Every solver records through it; it becomes
    ``Result.trace``. ``record`` ignores a point that does not improve on the last one.

    Parameters
    ----------
    t0
        ``time.perf_counter()`` at the start of the solve (default: now).
    """

    def __init__(self, t0: float | None = None) -> None:
        import time

        self.t0 = time.perf_counter() if t0 is None else t0
        self.points: list[tuple[float, float]] = []

    def record(self, objective: float | None, seconds: float | None = None) -> None:
        """Log ``objective`` (ds) found at ``seconds`` (default: now, from ``t0``)."""
        import time

        if objective is None or not math.isfinite(float(objective)):
            return
        if self.points and float(objective) >= self.points[-1][1]:
            return
        at = time.perf_counter() - self.t0 if seconds is None else float(seconds)
        self.points.append((round(at, 4), float(objective)))

    def trace(
        self, objective: float | None = None, default_at: float = 0.0
    ) -> list[tuple[float, float]]:
        """The logged points; with ``objective``, ending at it (:func:`trace_ending_at`)."""
        if objective is None:
            return list(self.points)
        return trace_ending_at(self.points, objective, default_at)


def trace_ending_at(
    points: list[tuple[float, float]], objective: float, default_at: float = 0.0
) -> list[tuple[float, float]]:
    """An incumbent trace that ends at the returned ``objective`` (SPEC 6): the points at or
    above it, then ``(t, objective)`` unless the last one is it, at the last kept point's time
    ``t`` (``default_at`` when none is kept). A schedule returned that no solver logged (a warm
    start kept, a plan read back shorter than reported) is thus its last point."""
    kept = [p for p in points if p[1] >= objective]
    if not kept or kept[-1][1] != objective:
        at = kept[-1][0] if kept else round(default_at, 4)
        kept.append((at, float(objective)))
    return kept


@dataclass
class Execution:
    """The plan as executed (SPEC section 5): an EA plan runs as planned; an EU plan runs with
    the reactive 10 % rule, may charge (``charges``) and may run flat (``failures`` robots;
    then ``completed`` is False and ``executed_makespan`` counts only what ran)."""

    planned_makespan: int
    executed_makespan: int
    failures: int = 0
    completed: bool = True
    charges: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Execution:
        return cls(
            planned_makespan=int(data["planned_makespan"]),
            executed_makespan=int(data["executed_makespan"]),
            failures=int(data.get("failures") or 0),
            completed=bool(data.get("completed", True)),
            charges=None if data.get("charges") is None else int(data["charges"]),
        )


@dataclass
class Result:
    """What every solver returns (SPEC section 6).

    ``objective`` and ``bound`` are in ds (None when unknown). ``gap`` is
    ``(objective - bound) / objective``. What the benchmark reads is typed: ``history`` (a
    population search's progress), ``trace`` (improving incumbents as ``(seconds, objective)``
    pairs), ``execution`` (planned and executed makespan, depletion failures), ``iterations``,
    ``evaluations`` and ``verified`` (set by :func:`easdst.verify.check_result`). ``stats``
    keeps only solver-specific extras (CP-SAT's status name, APSO's state counts, ...).
    """

    solver: str
    variant: Variant
    status: str
    objective: int | None = None
    bound: int | None = None
    runtime_s: float = 0.0
    seed: int | None = None
    schedule: Schedule | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    instance: str | None = None
    message: str | None = None
    history: History | None = None
    trace: list[tuple[float, float]] | None = None
    execution: Execution | None = None
    iterations: int | None = None
    evaluations: int | None = None
    verified: bool = False
    instance_digest: str | None = None
    stop_reason: str | None = None

    def __post_init__(self) -> None:
        if self.status == LEGACY_TIME_LIMIT:
            self.status = Status.FEASIBLE if self.schedule is not None else Status.NO_SOLUTION
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}")
        self.status = Status(self.status)
        if self.stop_reason is not None:
            from easdst.stop import StopReason

            self.stop_reason = StopReason(self.stop_reason)

    @property
    def gap(self) -> float | None:
        if self.objective is None or self.bound is None:
            return None
        if self.objective == 0:
            return 0.0 if self.bound >= 0 else math.inf
        return max(0.0, (self.objective - self.bound) / abs(self.objective))

    @property
    def feasible(self) -> bool:
        return self.status in (Status.OPTIMAL, Status.FEASIBLE)

    def to_dict(self) -> dict[str, Any]:
        return {
            "solver": self.solver,
            "instance": self.instance,
            "instance_digest": self.instance_digest,
            "variant": self.variant.to_dict(),
            "status": str(self.status),
            "stop_reason": None if self.stop_reason is None else str(self.stop_reason),
            "objective": self.objective,
            "bound": self.bound,
            "gap": self.gap,
            "runtime_s": round(float(self.runtime_s), 6),
            "seed": self.seed,
            "message": self.message,
            "verified": self.verified,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "execution": self.execution.to_dict() if self.execution is not None else None,
            "trace": [list(p) for p in self.trace] if self.trace is not None else None,
            "history": self.history.to_dict() if self.history is not None else None,
            "stats": self.stats,
            "schedule": self.schedule.to_list() if self.schedule is not None else None,
        }

    def to_json(self, indent: int | None = 1) -> str:
        return json.dumps(self.to_dict(), indent=indent, default=_json_default)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Result:
        sched = data.get("schedule")
        history, execution, trace = data.get("history"), data.get("execution"), data.get("trace")
        return cls(
            solver=data["solver"],
            variant=Variant.from_dict(data.get("variant", {})),
            status=data["status"],
            objective=data.get("objective"),
            bound=data.get("bound"),
            runtime_s=float(data.get("runtime_s", 0.0)),
            seed=data.get("seed"),
            schedule=Schedule.from_list(sched) if sched is not None else None,
            stats=data.get("stats") or {},
            instance=data.get("instance"),
            message=data.get("message"),
            history=History.from_dict(history) if history else None,
            trace=[(float(t), float(v)) for t, v in trace] if trace else None,
            execution=Execution.from_dict(execution) if execution else None,
            iterations=data.get("iterations"),
            evaluations=data.get("evaluations"),
            verified=bool(data.get("verified", False)),
            instance_digest=data.get("instance_digest"),
            stop_reason=data.get("stop_reason"),
        )

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write atomically (a temporary file renamed into place): never half-written."""
        write_atomic(Path(path), self.to_json())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Result:
        """Read a solution file: its shape is validated (:class:`_SolutionFile`) before use, so a
        damaged file is one :class:`EasdstError` naming the file and the field."""
        from pydantic import ValidationError

        from easdst.errors import from_validation_error
        from easdst.files import read_json_object

        file = str(path)
        data = read_json_object(path, EasdstError, what="solution file")
        try:
            _SolutionFile.model_validate(data)
        except ValidationError as exc:
            raise from_validation_error(
                exc, file, EasdstError, default_fix="pass a file written by `easdst solve -o`"
            ) from None
        try:
            return cls.from_dict(data)
        except EasdstError as exc:
            raise EasdstError(exc.detail, file=file, field=exc.field, fix=exc.fix) from None
        except (KeyError, TypeError, ValueError) as exc:
            raise EasdstError(
                f"not a solution file ({exc})",
                file=file,
                fix="pass a file written by `easdst solve -o`",
            ) from None


class _FileModel(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False, strict=True)


class _EventFile(_FileModel):
    kind: Literal["travel", "wait", "charge", "task"]
    start: int = Field(ge=0)
    end: int = Field(ge=0)
    energy_before: int
    energy_after: int
    from_node: int | None = Field(default=None, ge=0)
    to_node: int | None = Field(default=None, ge=0)
    task: int | None = Field(default=None, ge=0)
    charger: int | None = Field(default=None, ge=0)


class _RobotFile(_FileModel):
    robot: int = Field(ge=0)
    events: list[_EventFile]


class _VariantFile(_FileModel):
    sequence: Literal["fixed", "free"] = "fixed"
    charging: Literal["full", "partial"] = "full"
    energy: Literal["aware", "unaware"] = "aware"


class _SolutionFile(_FileModel):
    """The shape of a solution file (SPEC section 6), checked before :meth:`Result.from_dict`."""

    solver: str
    status: Literal["optimal", "feasible", "infeasible", "time_limit", "no_solution", "error"]
    stop_reason: (
        Literal["time", "work", "no_improvement", "first_feasible", "proof", "complete"] | None
    ) = None
    variant: _VariantFile = Field(default_factory=_VariantFile)
    objective: int | None = Field(default=None, ge=0)
    bound: int | None = None
    runtime_s: float = Field(default=0.0, ge=0)
    instance: str | None = None
    instance_digest: str | None = None
    schedule: list[_RobotFile] | None = None


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a result file is an ordinary file
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
