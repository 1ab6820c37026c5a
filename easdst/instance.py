"""Load, check and save instance files (SPEC section 3).

:func:`load_instance` reads a JSON file, validates it against the models of
:mod:`easdst.schema`, checks the relations between fields (:func:`check_instance`), and checks
that every task can be completed from a full battery (through the compiler, whose result is
cached, so loading and then compiling costs one compilation). Every problem raises
:class:`easdst.errors.InstanceError` naming the file, the field path (``tasks[3].pick``) and
the fix; the CLI prints it on one line and exits with status 2.

:func:`save_instance` writes deterministic bytes (sorted keys, one-space indent, shortest float
repr, trailing newline) atomically (a temporary file in the same folder, then ``os.replace``).

``python -m easdst.instance --write-schema`` regenerates ``easdst/data/instance.schema.json``.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path

from pydantic import ValidationError

from easdst.errors import InfeasibleInstanceError, InstanceError, from_validation_error
from easdst.result import write_atomic
from easdst.schema import Instance, Point, instance_json_schema

SCHEMA_PATH = Path(__file__).parent / "data" / "instance.schema.json"

__all__ = [
    "Instance",
    "InfeasibleTaskError",
    "check_instance",
    "dump_instance",
    "instance_from_dict",
    "load_instance",
    "save_instance",
]


class InfeasibleTaskError(InstanceError, InfeasibleInstanceError):
    """A task that no robot can complete even from a full battery."""


def _from_validation_error(exc: ValidationError, file: str | None) -> InstanceError:
    return from_validation_error(exc, file, InstanceError, default_fix=f"see {SCHEMA_PATH.name}")


# --------------------------------------------------------------------- relational checks
def _problems(inst: Instance) -> Iterator[tuple[str, str, str]]:
    """(field path, message, fix) for every relation between fields that does not hold."""
    from easdst.warehouse import Geometry

    geo = Geometry(inst.map)
    for i, shelf in enumerate(inst.map.shelves):
        if (
            shelf.x < 0
            or shelf.y < 0
            or shelf.x + shelf.width > inst.map.width
            or (shelf.y + shelf.height > inst.map.height)
        ):
            yield f"map.shelves[{i}]", "shelf lies outside the floor", "move or shrink the shelf"

    def where(p: Point, path: str, what: str) -> Iterator[tuple[str, str, str]]:
        if not (0 <= p.x <= inst.map.width and 0 <= p.y <= inst.map.height):
            yield path, f"{what} ({p.x}, {p.y}) lies outside the floor", "move it onto the floor"
        elif geo.inside_obstacle(p.x, p.y):
            yield (
                path,
                f"{what} ({p.x}, {p.y}) lies inside a shelf or station",
                ("move it into an aisle (e.g. 0.5 m in front of the shelf face)"),
            )
        elif not geo.is_free(p.x, p.y):
            yield (
                path,
                (
                    f"{what} ({p.x}, {p.y}) is closer than the clearance "
                    f"({inst.map.clearance} m) to a shelf or wall"
                ),
                "move it further from obstacles or lower map.clearance",
            )

    for i, st in enumerate(inst.map.stations):
        yield from where(st.drop, f"map.stations[{i}].drop", "drop point")
    for i, r in enumerate(inst.robots):
        yield from where(r.start, f"robots[{i}].start", "start")
    for i, c in enumerate(inst.chargers):
        yield from where(c.position, f"chargers[{i}].position", "charger")
    for i, t in enumerate(inst.tasks):
        yield from where(t.pick, f"tasks[{i}].pick", "pick point")
        yield from where(t.drop, f"tasks[{i}].drop", "drop point")

    id_lists = {
        "robots": [r.id for r in inst.robots],
        "tasks": [t.id for t in inst.tasks],
        "orders": [o.id for o in inst.orders],
        "chargers": [c.id for c in inst.chargers],
    }
    for key, ids in id_lists.items():
        seen: set[int] = set()
        for i, ident in enumerate(ids):
            if ident in seen:
                yield f"{key}[{i}].id", f"duplicate id {ident}", "give every entry its own id"
            seen.add(ident)

    order_ids = {o.id for o in inst.orders}
    used: set[int] = set()
    for i, t in enumerate(inst.tasks):
        if t.order not in order_ids:
            yield (
                f"tasks[{i}].order",
                f"order {t.order} does not exist",
                "add the order or fix the id",
            )
        used.add(t.order)
    for i, o in enumerate(inst.orders):
        if o.id not in used:
            yield f"orders[{i}]", f"order {o.id} has no tasks", "remove the order or give it tasks"

    if not inst.chargers:
        yield "chargers", "the instance has no charger", "add at least one charger"
    pf = inst.platform
    if pf.speed > pf.max_speed + 1e-12:
        yield "platform.speed", f"speed {pf.speed} exceeds max_speed {pf.max_speed}", "lower it"
    if pf.omega > pf.max_omega + 1e-12:
        yield "platform.omega", f"omega {pf.omega} exceeds max_omega {pf.max_omega}", "lower it"


def check_instance(inst: Instance, file: str | None = None) -> None:
    """Raise :class:`InstanceError` if a relation between fields does not hold.

    The error names the first bad field and fix; its message also lists the next few.
    """
    problems = list(_problems(inst))
    if not problems:
        return
    path, message, fix = problems[0]
    others = "; ".join(f"{p}: {m}" for p, m, _ in problems[1:5])
    if others:
        message += f"; also {others}"
    if len(problems) > 5:
        message += f" (+{len(problems) - 5} more)"
    raise InstanceError(message, file=file, field=path, fix=fix)


# --------------------------------------------------------------------- load / save
def instance_from_dict(data: object, file: str | None = None) -> Instance:
    """Validate a decoded JSON object into an :class:`Instance` (no feasibility check)."""
    if not isinstance(data, dict):
        raise InstanceError("an instance file holds one JSON object", file=file, field="(root)")
    try:
        inst = Instance.model_validate(data)
    except ValidationError as exc:
        raise _from_validation_error(exc, file) from None
    check_instance(inst, file)
    return inst


def load_instance(path: str | os.PathLike[str]) -> Instance:
    """Read and validate an instance file; raise :class:`InstanceError` naming what is wrong.

    Schema and consistency only; :func:`easdst.compile.load_feasible_instance` also compiles it
    (cached) to check that every task can be done from a full battery and that every point of
    interest is reachable.
    """
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InstanceError("file not found", file=file, fix="check the path") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InstanceError(f"cannot read the file ({exc})", file=file) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InstanceError(
            f"malformed JSON: {exc.msg}",
            file=file,
            field=f"line {exc.lineno} column {exc.colno}",
            fix="fix the JSON syntax",
        ) from None
    return instance_from_dict(data, file)


def dump_instance(inst: Instance) -> str:
    """Deterministic JSON text of an instance (sorted keys, trailing newline)."""
    data = inst.model_dump(mode="json")
    return json.dumps(data, sort_keys=True, indent=1, ensure_ascii=True) + "\n"


def save_instance(inst: Instance, path: str | os.PathLike[str]) -> None:
    """Write an instance atomically with deterministic bytes."""
    write_atomic(Path(path), dump_instance(inst))


def schema_text() -> str:
    """The JSON Schema file's exact text."""
    return json.dumps(instance_json_schema(), sort_keys=True, indent=1) + "\n"


def write_schema(path: Path = SCHEMA_PATH) -> None:
    """Regenerate the published JSON Schema file."""
    write_atomic(path, schema_text())


if __name__ == "__main__":  # pragma: no cover
    if "--write-schema" in sys.argv:
        write_schema()
        print(f"wrote {SCHEMA_PATH}")
