"""Export a verified plan to robotics tools: ROS 2 bags (sqlite3 or MCAP) and task queues.

``easdst export INSTANCE SOLUTION --format rosbag2|mcap|queues -o OUT`` calls
:func:`export`. It reads a compiled instance and a :class:`~easdst.result.Result` (no solver is
imported), refuses a solution whose schedule does not pass :func:`easdst.verify.verify` (a
plan a fleet would execute must be one that keeps every rule), and writes:

``rosbag2`` / ``mcap``
    A ROS 2 bag (:mod:`easdst.export.rosbag`): per robot a ``nav_msgs/msg/Path`` and
    ``sensor_msgs/msg/BatteryState`` samples, and the schedule as a JSON ``std_msgs/msg/String``.
``queues``
    Per-robot task queues as JSON (:mod:`easdst.export.queues`).

What the plan says where (waypoints, battery samples) is computed once in
:mod:`easdst.export.plan`, so every format agrees.
"""

from __future__ import annotations

from pathlib import Path

from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError
from easdst.export.plan import BatterySample, Waypoint, battery_samples, waypoints
from easdst.export.queues import queues_document, write_queues
from easdst.export.rosbag import NOMINAL_VOLTAGE_V, write_bag
from easdst.result import Result
from easdst.verify import verify

FORMATS = ("rosbag2", "mcap", "queues")

__all__ = [
    "FORMATS",
    "BatterySample",
    "Waypoint",
    "battery_samples",
    "check_exportable",
    "export",
    "queues_document",
    "waypoints",
    "write_bag",
    "write_queues",
]


def check_exportable(compiled: CompiledInstance, result: Result, file: str | None = None) -> None:
    """Raise :class:`~easdst.errors.EasdstError` unless ``result`` holds a schedule that verifies.

    Parameters
    ----------
    compiled
        The instance the solution claims to solve.
    result
        The loaded solution.
    file
        The solution's file name, for the message.
    """
    if result.schedule is None:
        raise EasdstError(
            f"no schedule to export (status {result.status})",
            file=file,
            field="schedule",
            fix="export a solution that has one (easdst solve -o)",
        )
    report = verify(result.schedule, compiled, result.variant)
    if not report.ok:
        raise EasdstError(
            f"the schedule breaks {len(report.errors)} rule(s) of {compiled.name}, "
            f"first {report.errors[0]}",
            file=file,
            field="schedule",
            fix="check it with `easdst check INSTANCE SOLUTION`, or pass the instance it solves",
        )


def export(
    compiled: CompiledInstance,
    result: Result,
    output: Path,
    fmt: str,
    *,
    file: str | None = None,
    period_ds: int = 100,
    t0_ns: int = 0,
    voltage: float = NOMINAL_VOLTAGE_V,
    overwrite: bool = False,
) -> None:
    """Check ``result`` and write it to ``output`` in format ``fmt`` (one of :data:`FORMATS`).

    Parameters
    ----------
    compiled
        The instance the solution solves.
    result
        The solution (its schedule must pass :func:`easdst.verify.verify`).
    output
        The bag directory (``rosbag2``, ``mcap``) or JSON file (``queues``) to write.
    fmt
        ``rosbag2`` (sqlite3 storage), ``mcap`` (MCAP storage) or ``queues``.
    file
        The solution's file name, for error messages.
    period_ds
        Battery sampling period of the bag, ds.
    t0_ns
        Unix time of the plan's start in ns (bag stamps are ``t0_ns`` + planned time).
    voltage
        Nominal battery voltage for the Ah figures of ``BatteryState``, V.
    overwrite
        Replace an existing ``output``.
    """
    if fmt not in FORMATS:
        raise EasdstError(
            f"unknown format {fmt!r}", field="--format", fix="use one of " + ", ".join(FORMATS)
        )
    check_exportable(compiled, result, file)
    if fmt == "queues":
        if output.exists() and not overwrite:
            raise EasdstError(
                "exists already", file=str(output), fix="remove it, pick another -o, or --force"
            )
        write_queues(compiled, result, output)
        return
    write_bag(
        compiled,
        result,
        output,
        storage="mcap" if fmt == "mcap" else "sqlite3",
        period_ds=period_ds,
        t0_ns=t0_ns,
        voltage=voltage,
        overwrite=overwrite,
    )
