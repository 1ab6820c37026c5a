"""Per-robot task queues, as a task-allocation node hands them out (``--format queues``).

The study runs its plans on a ROS/Gazebo fleet in which a task-allocation node sends each
robot its queue. This file is that hand-out: one JSON document, ``"format":
"easdst-queues/1"``, with per robot its start pose and its tasks in the order it performs
them. Each queue entry holds:

``seq``
    Position in the robot's queue (0 first).
``task``, ``compiled_task``, ``order``
    The task's id in the instance file, its compiled index (global order, SPEC 2), and the
    compiled index of its order (orders complete in this sequence when the instance says so).
``pick``, ``drop``
    ``{"node", "x", "y"}``: the compiled node and its position in the warehouse frame (m).
``planned_start_s``, ``planned_end_s``
    When the task starts (at the pick point) and ends (drop done), seconds from the plan start.
``charge_before``
    Whether the robot charges between its previous task (or its start) and this task.
``charge``
    With ``charge_before``: ``{"charger", "node", "x", "y", "start_s", "end_s",
    "energy_after_mj"}`` (the last charge before the task); otherwise null.

Times are the plan's ds divided by 10, so they are exact to one decimal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from easdst.compiled import CompiledInstance
from easdst.export.plan import robot_schedules
from easdst.result import Result, RobotSchedule, write_atomic

FORMAT = "easdst-queues/1"


def _point(compiled: CompiledInstance, node: int) -> dict[str, Any]:
    data = compiled.nodes[node]
    return {"node": int(node), "x": float(data["x"]), "y": float(data["y"])}


def _seconds(ds: int) -> float:
    return ds / 10


def robot_queue(compiled: CompiledInstance, rs: RobotSchedule) -> list[dict[str, Any]]:
    """The queue of one robot: its tasks in the order it performs them (module docstring)."""
    queue: list[dict[str, Any]] = []
    charge: dict[str, Any] | None = None
    for ev in rs.events:
        if ev.kind == "charge" and ev.charger is not None:
            node = int(compiled.charger_node[ev.charger])
            charge = {
                "charger": int(ev.charger),
                **_point(compiled, node),
                "start_s": _seconds(ev.start),
                "end_s": _seconds(ev.end),
                "energy_after_mj": int(ev.energy_after),
            }
        if ev.kind != "task" or ev.task is None:
            continue
        o = int(ev.task)
        queue.append(
            {
                "seq": len(queue),
                "task": int(compiled.task_id[o]),
                "compiled_task": o,
                "order": int(compiled.order_of[o]),
                "pick": _point(compiled, int(compiled.pick_node[o])),
                "drop": _point(compiled, int(compiled.drop_node[o])),
                "planned_start_s": _seconds(ev.start),
                "planned_end_s": _seconds(ev.end),
                "charge_before": charge is not None,
                "charge": charge,
            }
        )
        charge = None
    return queue


def queues_document(compiled: CompiledInstance, result: Result) -> dict[str, Any]:
    """The whole hand-out: header (instance, solver, variant, makespan) and one queue per robot."""
    assert result.schedule is not None
    robots = [
        {
            "robot": rs.robot,
            "start": _point(compiled, int(compiled.start_node[rs.robot])),
            "queue": robot_queue(compiled, rs),
        }
        for rs in robot_schedules(compiled, result.schedule)
    ]
    return {
        "format": FORMAT,
        "instance": compiled.name,
        "solver": result.solver,
        "variant": result.variant.to_dict(),
        "status": result.status,
        "makespan_s": _seconds(result.schedule.makespan()),
        "frame_id": "warehouse",
        "units": {"time": "s", "position": "m", "energy": "mJ"},
        "robots": robots,
    }


def write_queues(compiled: CompiledInstance, result: Result, path: Path) -> None:
    """Write :func:`queues_document` as JSON, atomically."""
    import json

    write_atomic(path, json.dumps(queues_document(compiled, result), indent=1) + "\n")
