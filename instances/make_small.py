"""Regenerate ``instances/small/`` byte for byte: ``.venv/bin/python instances/make_small.py``.

Small instances (N <= 3, M <= 8) that the exact models solve to proven optimality. Each entry
below is one call of :func:`easdst.generate.generate`; the script also checks the property each
file is meant to have (e.g. "every robot must charge before its first task") and fails loudly
if a change of physics breaks it. ``--check`` compares with the files on disk instead of
writing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance
from easdst.generate import generate
from easdst.instance import dump_instance, save_instance

HERE = Path(__file__).parent / "small"

# Short battery and fast charger: charging takes about as long as a task or two.
SMALL_BATTERY = {"battery_wh": 1.0, "full_charge_s": 300.0}

SMALL: dict[str, dict] = {
    "r2-t4-s1": {"robots": 2, "tasks": 4, "orders": 2, "seed": 1},
    "r2-t5-s2": {"robots": 2, "tasks": 5, "orders": 2, "seed": 2},
    "r3-t6-s3": {"robots": 3, "tasks": 6, "orders": 2, "seed": 3},
    "r3-t8-s4": {"robots": 3, "tasks": 8, "orders": 3, "seed": 4},
    # every robot must charge before its first task (e0 below any task's need)
    "charge-r2-t4-s5": {
        "robots": 2,
        "tasks": 4,
        "orders": 2,
        "seed": 5,
        **SMALL_BATTERY,
        "charge_min": 0.05,
        "charge_max": 0.15,
        "deadline_slack": 5.0,
    },
    # one charger slot, two robots that both must charge before any task
    "charger-cap1-r2-t6-s6": {
        "robots": 2,
        "tasks": 6,
        "orders": 2,
        "seed": 6,
        **SMALL_BATTERY,
        "capacity": 1,
        "charge_min": 0.12,
        "charge_max": 0.15,
        "deadline_slack": 6.0,
    },
    # deadlines barely above the lower bound of the generator's rule
    "tight-r3-t6-s7": {"robots": 3, "tasks": 6, "orders": 3, "seed": 7, "deadline_slack": 1.4},
    # two chargers, unordered orders, partial charging matters (battery 2 Wh)
    "unordered-r3-t7-s8": {
        "robots": 3,
        "tasks": 7,
        "orders": 2,
        "seed": 8,
        "chargers": 2,
        "capacity": 1,
        "battery_wh": 2.0,
        "full_charge_s": 600.0,
        "charge_min": 0.1,
        "charge_max": 0.3,
        "deadline_slack": 4.0,
        "ordered_orders": False,
    },
}

MUST_CHARGE = ("charge-r2-t4-s5", "charger-cap1-r2-t6-s6")


def first_task_need(c: CompiledInstance) -> np.ndarray:
    """Per robot: least energy it needs to do any one task from its start, without charging."""
    net = c.leg_energy - c.leg_harvest
    need = net[np.ix_(c.start_node, c.pick_node)] + (c.task_net() + c.reserve)[None, :]
    return need.min(axis=1)


def check(name: str, c: CompiledInstance) -> None:
    """The property each file is meant to have."""
    assert c.n_robots <= 3 and c.n_tasks <= 8, name
    if name in MUST_CHARGE:
        short = c.e0 < first_task_need(c)
        assert short.all(), f"{name}: some robot can start a task without charging"
    if name.startswith("charger-cap1"):
        assert int(c.capacity.max()) == 1 and c.n_robots == 2, name


def main(argv: list[str]) -> int:
    mismatched = []
    for name, kw in SMALL.items():
        kw = dict(kw)
        inst = generate("random", name=f"small-{name}", **kw)
        check(name, compile_instance(inst))
        path = HERE / f"{name}.json"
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
