"""Regenerate ``instances/paper/`` and ``instances/examples/`` byte for byte.

``.venv/bin/python instances/make_paper.py`` writes the source's experiments (SPEC section 8) at
seed 0: the validation case (Fig 13), Scenario A at M = 20, 40, 80 (N = 6) and Scenario B at
N = 6, 12, 20 (M = 100). Other sizes: ``easdst generate --preset paper-a --tasks M --seed S -o
FILE`` (or ``paper-b --robots N``). It also writes ``examples/custom-warehouse.json``, a
hand-built warehouse that is not the paper's (how to describe your own floor, shelves, stations,
chargers and lights). ``--check`` compares with the files on disk instead of writing.
"""

from __future__ import annotations

import sys
from pathlib import Path

from easdst.generate import deadlines_by_rule, generate
from easdst.instance import dump_instance, save_instance
from easdst.schema import (
    Bulb,
    Charger,
    Instance,
    Lighting,
    MapSpec,
    Order,
    Point,
    Rect,
    Robot,
    Station,
    Task,
)

HERE = Path(__file__).parent / "paper"

PAPER: dict[str, tuple[str, dict]] = {
    "validation": ("paper-validation", {}),
    **{f"scenario-a-m{m}": ("paper-a", {"tasks": m}) for m in (20, 40, 80)},
    **{f"scenario-b-n{n}": ("paper-b", {"robots": n}) for n in (6, 12, 20)},
}


def custom_warehouse() -> Instance:
    """A 12 m x 8 m floor: two shelf rows, two stations on the right wall, two chargers."""
    spec = MapSpec(
        width=12.0,
        height=8.0,
        shelves=[Rect(x=1.5, y=y, width=7.0, height=0.8) for y in (2.0, 5.0)],
        stations=[
            Station(
                id=k,
                footprint=Rect(x=11.4, y=y - 0.6, width=0.6, height=1.2),
                drop=Point(x=10.9, y=y),
            )
            for k, y in enumerate((2.5, 5.5))
        ],
    )
    picks = [Point(x=x, y=y) for y in (1.5, 3.3, 4.5, 6.3) for x in (3.0, 7.0)]
    tasks = [
        Task(
            id=i,
            order=i // 3,
            pick=picks[(3 * i) % len(picks)],
            drop=spec.stations[i % 2].drop,
            payload_kg=1.0 + 0.5 * (i % 3),
        )
        for i in range(6)
    ]
    inst = Instance(
        name="custom-warehouse",
        description="A hand-built 12 m x 8 m warehouse (not the paper's): an example of the schema.",
        map=spec,
        lighting=Lighting(
            bulbs=[Bulb(x=x, y=4.0, lumens=8000.0) for x in (3.0, 9.0)], ceiling_height_m=3.5
        ),
        robots=[
            Robot(id=0, start=Point(x=0.6, y=0.6), battery_wh=2.0, initial_charge=0.3),
            Robot(id=1, start=Point(x=0.6, y=7.4), battery_wh=2.0, initial_charge=0.6),
        ],
        tasks=tasks,
        orders=[Order(id=k, deadline_s=1e9) for k in range(2)],
        chargers=[
            Charger(id=0, position=Point(x=0.6, y=4.0), capacity=1, power_w=20.0),
            Charger(id=1, position=Point(x=10.0, y=7.4), capacity=1, power_w=10.0),
        ],
    )
    orders = [Order(id=k, deadline_s=d) for k, d in enumerate(deadlines_by_rule(inst, 2.0))]
    return inst.model_copy(update={"orders": orders})


def main(argv: list[str]) -> int:
    mismatched = []
    files = {
        HERE / f"{name}.json": generate(preset, seed=0, **kw)
        for name, (preset, kw) in PAPER.items()
    }
    files[HERE.parent / "examples" / "custom-warehouse.json"] = custom_warehouse()
    for path, inst in files.items():
        name = path.stem
        if "--check" in argv:
            if not path.exists() or path.read_text() != dump_instance(inst):
                mismatched.append(name)
        else:
            save_instance(inst, path)
            print(f"wrote {path}")
    if mismatched:
        print(f"differ from the generator: {mismatched}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
