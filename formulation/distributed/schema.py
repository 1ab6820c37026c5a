"""JSON file format of a :class:`SwarmInstance` (pydantic schema, SPEC sections 3 and 9).

Loading validates the shape with pydantic and the consistency with
:func:`~formulation.distributed.instance.validate_instance`; every problem is an
:class:`easdst.errors.InstanceError` naming the file, the field path and the fix (CLI exit 2).
``swarm_json_schema()`` is the published JSON Schema.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from easdst.errors import InstanceError
from formulation.distributed.instance import Cell, Device, Edge, Radio, Subtask, SwarmInstance

FORMAT = "easdst-swarm/2"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class DeviceModel(_Strict):
    id: int = Field(ge=0)
    e_min: int = Field(ge=0, description="lower storage bound (energy units)")
    e_max: int = Field(ge=0, description="upper storage bound (energy units)")
    e0: int = Field(ge=0, description="store at the start of slot 0")
    idle: int = Field(ge=0, description="draw per slot, always")
    harvest: list[int] = Field(description="true harvest per slot")
    forecast: list[int] = Field(description="harvest forecast per slot (what planners see)")
    position: tuple[float, float] = (0.0, 0.0)
    obs_energy: int = Field(1, ge=0, description="energy units per observation of a neighbour")


class RadioModel(_Strict):
    e_elec_nj: float = Field(50.0, ge=0, description="electronics energy per bit (nJ)")
    e_amp_pj: float = Field(100.0, ge=0, description="amplifier energy per bit and m² (pJ)")
    header_bytes: int = Field(17, ge=0, description="PHY + MAC header and FCS per frame")
    ack_bytes: int = Field(11, ge=0, description="acknowledgement frame size")
    area_m: float = Field(100.0, gt=0, description="side of the unit square in metres")
    unit_mj: float = Field(1.0, gt=0, description="millijoules per energy unit")


class SubtaskModel(_Strict):
    id: int = Field(ge=0)
    device: int = Field(ge=0)
    kind: str = Field(pattern="^(sense|infer|transmit)$")
    duration: int = Field(ge=1)
    energy: int = Field(ge=0, description="units per active slot")
    release: int = Field(ge=0)
    deadline: int = Field(ge=0, description="last slot the subtask may occupy")
    utility: int = Field(0, ge=0)


class EdgeModel(_Strict):
    before: int = Field(ge=0)
    after: int = Field(ge=0)
    lag: int = Field(0, ge=0)


class CellModel(_Strict):
    id: int = Field(ge=0)
    sensors: list[int]
    weight: list[int]


class SwarmInstanceModel(_Strict):
    format: str = Field(FORMAT, pattern="^easdst-swarm/2$")
    name: str = "swarm"
    slots: int = Field(ge=1)
    forecast_error: float = Field(0.0, ge=0)
    radio: RadioModel | None = None
    devices: list[DeviceModel] = Field(min_length=1)
    subtasks: list[SubtaskModel]
    edges: list[EdgeModel] = []
    cells: list[CellModel] = []
    neighbours: list[tuple[int, int]] = []
    meta: dict[str, Any] = {}


def swarm_json_schema() -> dict[str, Any]:
    """The JSON Schema of the instance file."""
    return SwarmInstanceModel.model_json_schema()


def instance_from_dict(data: Any, *, file: str | None = None) -> SwarmInstance:
    """Validate ``data`` and build the instance; errors name ``file`` and the field path."""
    if isinstance(data, dict) and data.get("format") == "easdst-swarm/1":
        raise InstanceError(
            "format easdst-swarm/1 charged a flat cost per KiB; /2 uses a radio model",
            file=file,
            field="format",
            fix="regenerate with `easdst swarm generate` (or drop tx_energy_per_kib, add radio)",
        )
    try:
        m = SwarmInstanceModel.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        path = ".".join(str(p) if isinstance(p, str) else f"[{p}]" for p in err["loc"])
        path = path.replace(".[", "[")
        more = f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
        raise InstanceError(
            err["msg"] + more, file=file, field=path or None, fix="see `easdst swarm schema`"
        ) from None
    try:
        return SwarmInstance(
            slots=m.slots,
            forecast_error=m.forecast_error,
            radio=Radio(**m.radio.model_dump()) if m.radio is not None else Radio(),
            name=m.name,
            devices=tuple(
                Device(
                    **{**d.model_dump(), "harvest": tuple(d.harvest), "forecast": tuple(d.forecast)}
                )
                for d in m.devices
            ),
            subtasks=tuple(Subtask(**s.model_dump()) for s in m.subtasks),
            edges=tuple(Edge(**e.model_dump()) for e in m.edges),
            cells=tuple(
                Cell(id=c.id, sensors=tuple(c.sensors), weight=tuple(c.weight)) for c in m.cells
            ),
            neighbours=tuple(sorted((min(i, j), max(i, j)) for i, j in m.neighbours)),
            meta=dict(m.meta),
        )
    except InstanceError as exc:
        raise InstanceError(exc.detail, file=file, field=exc.field, fix=exc.fix) from None


def instance_to_dict(inst: SwarmInstance) -> dict[str, Any]:
    """Plain JSON-ready dict of ``inst`` (round-trips through :func:`instance_from_dict`)."""
    return {
        "format": FORMAT,
        "name": inst.name,
        "slots": inst.slots,
        "forecast_error": inst.forecast_error,
        "radio": vars(inst.radio).copy(),
        "devices": [
            {
                "id": d.id,
                "e_min": d.e_min,
                "e_max": d.e_max,
                "e0": d.e0,
                "idle": d.idle,
                "harvest": list(d.harvest),
                "forecast": list(d.forecast),
                "position": list(d.position),
                "obs_energy": d.obs_energy,
            }
            for d in inst.devices
        ],
        "subtasks": [vars(s).copy() for s in inst.subtasks],
        "edges": [vars(e).copy() for e in inst.edges],
        "cells": [
            {"id": c.id, "sensors": list(c.sensors), "weight": list(c.weight)} for c in inst.cells
        ],
        "neighbours": [list(p) for p in inst.neighbours],
        "meta": inst.meta,
    }


def load_instance(path: str | Path) -> SwarmInstance:
    """Read and validate an instance file."""
    from easdst.files import read_json_object  # directories, non-UTF-8, loops, wrong shapes

    data = read_json_object(path, InstanceError, what="swarm instance file")
    return instance_from_dict(data, file=str(path))


def save_instance(inst: SwarmInstance, path: str | Path) -> None:
    """Write ``inst`` atomically (a temporary file renamed into place)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(json.dumps(instance_to_dict(inst), indent=1))
    tmp.replace(p)
