"""``easdst bound FILE``: every valid lower bound of an instance, the best, and the gap to it.

Prints one table row per bound of :func:`formulation.bounds.bound_ladder` (name, value in ds
and s, time to compute, what it assumes), then the best bound and the best known schedule's
certified gap ``(makespan - bound) / makespan``: greedy's, or the one in ``--solution`` (it
is verified first). ``--eu-seconds S`` (EA) adds CP-SAT's proven bound on the EU variant after
S seconds (the EU relaxation); ``--time-limit`` caps the optional rungs (flow LP, partition,
EU CP-SAT): a rung that would not fit is skipped and listed as such.
"""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.table import Table

from easdst.cli._values import finite, time_limit_option, work_option
from easdst.cli.schedule import _print, _seconds, _variant


def bound_cmd(
    file: Path = typer.Argument(..., help="instance file (or `easdst compile --json` output)"),
    sequence: str = typer.Option("fixed", "--sequence", help="fixed or free"),
    charging: str = typer.Option("full", "--charging", help="full or partial"),
    energy: str = typer.Option("aware", "--energy", help="aware (EA) or unaware (EU)"),
    time_limit: float | None = time_limit_option(
        "wall seconds for the optional rungs (none: all of them)"
    ),
    work: float | None = work_option(
        "deterministic budget of the LP rungs (the same bounds on any machine; SPEC 13)"
    ),
    solution: Path | None = typer.Option(
        None, "--solution", help="Result JSON whose schedule's gap to report (default: greedy)"
    ),
    eu_seconds: float = typer.Option(
        0.0,
        "--eu-seconds",
        help="EA: CP-SAT on EU this long",
        callback=finite(low=0, high=7 * 24 * 3600.0),
    ),
) -> None:
    """Every valid lower bound (the ladder), the best one, and a schedule's gap to it."""
    from easdst.compile import load_compiled
    from easdst.errors import EasdstError
    from easdst.result import Result
    from easdst.solvers import solve
    from easdst.stop import Stop
    from easdst.verify import check_result
    from formulation.bounds import LP_MAX_ARCS, Bound, arc_count, best_bound, bound_ladder

    t0 = time.perf_counter()
    compiled = load_compiled(file)
    variant = _variant(sequence, charging, energy)
    wall = None if work is not None else time_limit
    lp = wall is None or arc_count(compiled, variant) <= 4 * LP_MAX_ARCS * max(wall, 0.1)
    rungs = bound_ladder(
        compiled,
        variant,
        lp=lp,
        partition=wall is None or wall >= 5,
        lp_seconds=wall,  # also caps the flow split's branch and bound
        stop=Stop.make(work=work, time_limit=time_limit) if work is not None else None,
    )
    skipped = [] if lp else ["flow-lp"]
    if variant.aware and eu_seconds > 0:
        eu = _variant(sequence, "full", "unaware")
        t1 = time.perf_counter()
        res = solve(compiled, "cpsat", eu, time_limit=eu_seconds)
        value = None if res.status == "infeasible" else res.bound
        rungs.append(
            Bound(
                "eu-cpsat",
                value,
                time.perf_counter() - t1,
                f"EU: CP-SAT's bound after {eu_seconds:g} s",
            )
        )
    if solution is not None:
        known = Result.load(solution)
        if known.variant != variant:
            raise EasdstError(
                f"the solution is for {known.variant.label()}, not {variant.label()}",
                file=str(solution),
                fix="pass the same --sequence/--charging/--energy as the solution",
            )
        check_result(known, compiled)
        where = str(solution)
    else:
        known = solve(compiled, "greedy", variant)
        where = "greedy"
    best = best_bound(rungs)
    table = Table(
        title=f"bounds of {compiled.name} ({variant.label()}, N = {compiled.n_robots}, M = {compiled.n_tasks})"
    )
    for col in ("bound", "ds", "s", "time s", "assumes"):
        table.add_column(col, no_wrap=col != "assumes")
    for b in rungs:
        mark = " *" if b is best else ""
        table.add_row(
            b.name + mark,
            "-" if b.value is None else str(b.value),
            _seconds(b.value),
            f"{b.seconds:.2f}",
            b.assumes,
        )
    for name in skipped:
        table.add_row(name, "skipped", "-", "-", "does not fit in --time-limit")
    _print(table)
    if known.objective is not None and best.value is not None:
        gap = max(0.0, (known.objective - best.value) / max(known.objective, 1))
        typer.echo(
            f"best bound {best.value} ds ({best.name}); schedule of {where}: {known.objective} ds; "
            f"certified gap {100 * gap:.2f} %"
        )
    else:
        typer.echo(f"best bound {best.value} ds ({best.name}); no schedule from {where}")
    typer.echo(f"total {time.perf_counter() - t0:.2f} s")


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("bound")(bound_cmd)
