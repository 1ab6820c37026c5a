"""Export command: ``easdst export INSTANCE SOLUTION --format rosbag2|mcap|queues -o OUT``.

The logic lives on the ground (:mod:`easdst.export`); this module only parses options. A bad
solution file (not JSON, not a Result, no schedule, a schedule that does not verify against
the instance) ends with one line and exit status 2.
"""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

_err = Console(stderr=True)


def export_cmd(
    file: Path = typer.Argument(..., help="instance file (or `easdst compile --json` output)"),
    solution: Path = typer.Argument(..., help="Result JSON (from `easdst solve -o`)"),
    fmt: str = typer.Option(
        ..., "--format", help="rosbag2 (sqlite3 bag), mcap (MCAP bag) or queues (JSON)"
    ),
    output: Path = typer.Option(..., "-o", "--output", help="bag directory or queues JSON"),
    battery_period: float = typer.Option(
        10.0, "--battery-period", help="bags: seconds between BatteryState samples"
    ),
    t0: float = typer.Option(
        0.0, "--t0", help="bags: Unix time (s) of the plan's start, added to every stamp"
    ),
    voltage: float = typer.Option(
        11.1, "--battery-voltage", help="bags: nominal voltage (V) for the Ah figures"
    ),
    force: bool = typer.Option(False, "--force", help="replace OUT if it exists"),
) -> None:
    """Write a verified plan as a ROS 2 bag (Path, BatteryState, schedule JSON) or task queues."""
    from easdst.compile import load_compiled
    from easdst.errors import EasdstError
    from easdst.export import export
    from easdst.result import Result

    if battery_period < 0 or voltage <= 0:
        raise EasdstError(
            "must be positive", field="--battery-period/--battery-voltage", fix="e.g. 10 and 11.1"
        )
    with _err.status(f"loading {file} ..."):
        compiled = load_compiled(file)
    result = Result.load(solution)
    with _err.status(f"writing {output} ..."):
        export(
            compiled,
            result,
            output,
            fmt.lower(),
            file=str(solution),
            period_ds=int(round(battery_period * 10)),
            t0_ns=int(round(t0 * 1e9)),
            voltage=voltage,
            overwrite=force,
        )
    typer.echo(f"wrote {output} ({fmt.lower()}, {compiled.n_robots} robots)")


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("export")(export_cmd)
