"""Schedule commands: ``easdst solve``, ``check``, ``gantt``, ``simulate`` (SPEC section 10).

Instances are loaded with :func:`easdst.compile.load_compiled` (an instance file, or the output
of ``easdst compile --json``); solutions are Result JSON files (:class:`easdst.result.Result`).
Anything that may take more than a second runs under a rich spinner on stderr. Output files
are written atomically, so an interrupted or failed command never leaves half a file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from easdst.errors import EasdstError

_err = Console(stderr=True)
_out = Console()


def _print(table: Table) -> None:
    """Print a table; when piped, wide enough for one row (rich would default to 80)."""
    console = _out if _out.is_terminal else Console(width=120)
    console.print(table)


_WARM_SOLVERS = ("greedy", "apso", "ga", "pso")


def _variant(sequence: str, charging: str, energy: str) -> Any:
    from easdst.result import Variant

    return Variant(sequence=sequence, charging=charging, energy=energy)  # type: ignore[arg-type]


def _warm_start(
    name: str | None, compiled: Any, variant: Any, seed: int, time_limit: float | None
) -> Any:
    """A Result to warm-start from: a solver's (greedy, apso, ga, pso) or a solution file."""
    if name is None:
        return None
    from easdst.result import Result
    from easdst.solvers import solve

    if name.lower() in _WARM_SOLVERS:
        limit = None if time_limit is None else max(time_limit / 4, 0.1)
        with _err.status(f"warm start: {name} ..."):
            return solve(compiled, name.lower(), variant, seed=seed, time_limit=limit)
    path = Path(name)
    if not path.exists():
        raise EasdstError(
            f"no solver or file {name!r}",
            field="--warm-start",
            fix="use greedy, apso, ga, pso or a solution file from `easdst solve -o`",
        )
    return Result.load(path)


def _seconds(value: int | None) -> str:
    return "-" if value is None else f"{value / 10:.1f}"


def _summary_table(result: Any) -> Table:
    """One row: solver, variant, status, makespan, bound (gap), runtime, verified."""
    table = Table(title=f"instance {result.instance}")
    for col in ("solver", "variant", "status", "makespan s", "bound s (gap)", "time s", "verified"):
        table.add_column(col, no_wrap=True)
    bound = _seconds(result.bound)
    if result.gap is not None:
        bound += f" ({100 * result.gap:.2f}%)"
    table.add_row(
        result.solver,
        result.variant.label(),
        result.status,
        _seconds(result.objective),
        bound,
        f"{result.runtime_s:.2f}",
        "yes" if result.verified else "-",
    )
    return table


def solve_cmd(
    file: Path = typer.Argument(..., help="instance file (or `easdst compile --json` output)"),
    solver: str = typer.Option(
        ..., "--solver", help="cpsat, milp[:backend], brute, greedy, apso, pso, ga"
    ),
    output: Path | None = typer.Option(None, "-o", "--output", help="Result JSON to write"),
    sequence: str = typer.Option("fixed", "--sequence", help="fixed or free"),
    charging: str = typer.Option("full", "--charging", help="full or partial"),
    energy: str = typer.Option("aware", "--energy", help="aware (EA) or unaware (EU)"),
    time_limit: float | None = typer.Option(None, "--time-limit", help="seconds"),
    seed: int = typer.Option(0, "--seed", help="random seed"),
    workers: int = typer.Option(1, "--workers", help="threads for exact solvers"),
    population: int | None = typer.Option(
        None, "--population", help="heuristics: population size S"
    ),
    iterations: int | None = typer.Option(None, "--iterations", help="heuristics: iterations"),
    warm_start: str | None = typer.Option(
        None, "--warm-start", help="greedy, apso, ga, pso, or a solution FILE"
    ),
) -> None:
    """Solve an instance, verify the schedule, print a summary and write the Result JSON."""
    from easdst.compile import load_compiled
    from easdst.solvers import solve

    variant = _variant(sequence, charging, energy)
    with _err.status(f"loading {file} ..."):
        compiled = load_compiled(file)
    hint = _warm_start(warm_start, compiled, variant, seed, time_limit)
    params: dict[str, Any] = {}
    if population is not None:
        params["population"] = population
    if iterations is not None:
        params["iterations"] = iterations
    with _err.status(f"solving {compiled.name} with {solver} ({variant.label()}) ..."):
        result = solve(
            compiled,
            solver,
            variant,
            time_limit=time_limit,
            seed=seed,
            workers=workers,
            params=params,
            warm_start=hint,
        )
    if output is not None:
        result.save(output)
    _print(_summary_table(result))
    if result.message:
        _out.print(result.message)
    if output is not None:
        _out.print(f"wrote {output}")


def _load_pair(file: Path, solution: Path) -> tuple[Any, Any]:
    from easdst.compile import load_compiled
    from easdst.result import Result

    return load_compiled(file), Result.load(solution)


def check_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    solution: Path = typer.Argument(..., help="Result JSON (from `easdst solve -o`)"),
) -> None:
    """Verify a solution against every rule of SPEC section 4: exit 0, or 1 listing each break."""
    from easdst.verify import verify

    compiled, result = _load_pair(file, solution)
    if result.schedule is None:
        typer.echo(f"{solution}: no schedule (status {result.status}): nothing to check")
        raise SystemExit(1)  # not typer.Exit: easdst.cli.main runs click with standalone_mode=False
    report = verify(result.schedule, compiled, result.variant)
    errors = list(report.errors)
    if result.objective is not None and result.objective != report.makespan:
        errors.append(
            f"[objective] the file says {result.objective} ds, the schedule's makespan is "
            f"{report.makespan} ds (Eq 14)"
        )
    if errors:
        typer.echo(f"{solution}: {len(errors)} broken rule(s) ({result.variant.label()}):")
        for line in errors:
            typer.echo(f"  {line}")
        raise SystemExit(1)  # not typer.Exit: easdst.cli.main runs click with standalone_mode=False
    typer.echo(
        f"{solution}: ok ({result.variant.label()}, makespan {report.makespan} ds = "
        f"{report.makespan / 10:.1f} s)"
    )


def gantt_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    solution: Path = typer.Argument(..., help="Result JSON"),
    output: Path = typer.Option(..., "-o", "--output", help="image to write (PNG, SVG, PDF)"),
) -> None:
    """Draw the Gantt chart and battery traces of a solution (like the source's Fig 13)."""
    import os
    import tempfile

    from easdst.plots.gantt import plot_gantt

    compiled, result = _load_pair(file, solution)
    if result.schedule is None:
        raise EasdstError("no schedule to draw", file=str(solution), field="schedule")
    output.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=output.parent, prefix=f".{output.stem}.", suffix=output.suffix)
    os.close(fd)
    try:
        with _err.status("drawing ..."):
            plot_gantt(
                result.schedule, compiled, tmp, title=f"{result.solver} {result.variant.label()}"
            )
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    typer.echo(f"wrote {output}")


def simulate_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    solution: Path = typer.Argument(..., help="Result JSON"),
    trials: int = typer.Option(100, "--trials", help="Monte Carlo trials K"),
    noise: str = typer.Option(
        "paper", "--noise", help="paper (Normal static power, 5.7 % actuation, congestion) or none"
    ),
    seed: int = typer.Option(0, "--seed", help="random seed"),
) -> None:
    """Execute a plan K times; success rate, deadline misses, depletions, Table 1 errors."""
    from easdst.simulate import Noise, simulate

    compiled, result = _load_pair(file, solution)
    model = Noise.named(noise)
    with _err.status(f"simulating {trials} trial(s) ..."):
        report = simulate(compiled, result, trials=trials, noise=model, seed=seed)
    head = Table(title=f"{solution.name}: {result.variant.label()}, noise {noise}")
    for col in ("trials", "success rate", "trials with a deadline miss", "depletions"):
        head.add_column(col)
    head.add_row(
        str(report.trials),
        f"{100 * report.success_rate:.1f} %",
        str(report.deadline_miss_trials),
        str(report.depletions),
    )
    _print(head)
    table = Table(title="prediction error, plan vs execution (form of the source's Table 1)")
    table.add_column("metric")
    for col in report.columns:
        table.add_column(col, justify="right")
    for label, cells in report.table():
        table.add_row(label, *cells)
    _print(table)


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("solve")(solve_cmd)
    app.command("check")(check_cmd)
    app.command("gantt")(gantt_cmd)
    app.command("simulate")(simulate_cmd)
