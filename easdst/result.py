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
from pathlib import Path
from typing import Any, Literal

from easdst.errors import EasdstError

Status = Literal["optimal", "feasible", "infeasible", "time_limit", "error"]
STATUSES: tuple[str, ...] = ("optimal", "feasible", "infeasible", "time_limit", "error")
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

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}")

    @property
    def gap(self) -> float | None:
        if self.objective is None or self.bound is None:
            return None
        if self.objective == 0:
            return 0.0 if self.bound >= 0 else math.inf
        return max(0.0, (self.objective - self.bound) / abs(self.objective))

    @property
    def feasible(self) -> bool:
        return self.status in ("optimal", "feasible") or (
            self.status == "time_limit" and self.schedule is not None
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "solver": self.solver,
            "instance": self.instance,
            "variant": self.variant.to_dict(),
            "status": self.status,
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
        )

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write atomically (a temporary file renamed into place): never half-written."""
        write_atomic(Path(path), self.to_json())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Result:
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except FileNotFoundError:
            raise EasdstError("no such file", file=str(p)) from None
        except json.JSONDecodeError as exc:
            raise EasdstError(
                f"not valid JSON ({exc.msg} at line {exc.lineno})", file=str(p)
            ) from None
        try:
            return cls.from_dict(data)
        except (KeyError, TypeError, ValueError) as exc:
            raise EasdstError(
                f"not a solution file ({exc})",
                file=str(p),
                fix="pass a file written by `easdst solve -o`",
            ) from None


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
