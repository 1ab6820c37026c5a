"""Schedule commands: ``easdst solve``, ``params``, ``check``, ``gantt``, ``simulate`` (SPEC
section 10).

``--param KEY=VALUE`` strings go through the solver's params model (issue 32) before the
instance is even loaded; ``easdst solve --help`` ends with every solver's keys, generated from
the models, and ``easdst params SOLVER`` prints one solver's table.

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
from rich.markup import escape
from rich.table import Table
from typer.core import TyperCommand

from easdst.cli._values import SEED_MAX, choice, time_limit_option, work_option
from easdst.errors import EasdstError

_err = Console(stderr=True)
_out = Console()


def _print(table: Table) -> None:
    """Print a table; when piped, wide enough for one row (rich would default to 80)."""
    console = _out if _out.is_terminal else Console(width=120)
    console.print(table)


#: More trials than this run for hours (a trial replays every event of the plan).
MAX_TRIALS = 100_000


def _variant(sequence: str, charging: str, energy: str) -> Any:
    from easdst.result import Variant

    return Variant(sequence=sequence, charging=charging, energy=energy)  # type: ignore[arg-type]


def _warm_start(name: str | None, compiled: Any) -> Any:
    """What to warm-start from: a heuristic's name (greedy, apso, ga, pso, ig; the registry
    runs it inside the same time limit) or a solution file's Result."""
    if name is None:
        return None
    from easdst.result import Result
    from easdst.solvers import WARM_SOLVERS

    if name.lower() in WARM_SOLVERS:
        return name.lower()
    path = Path(name)
    if not path.exists():
        raise EasdstError(
            f"no solver or file {name!r}",
            field="--warm-start",
            fix="use " + ", ".join(WARM_SOLVERS) + " or a solution file from `easdst solve -o`",
        )
    from easdst.verify import check_same_instance

    hint = Result.load(path)
    check_same_instance(hint, compiled, str(path))
    return hint


def parse_params(pairs: list[str]) -> dict[str, str]:
    """``--param KEY=VALUE`` pairs as a dict of strings; the solver's params model
    (:data:`easdst.solvers.PARAMS`) checks and converts them."""
    params: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise EasdstError(
                f"--param {pair!r} is not KEY=VALUE",
                field="--param",
                fix="write e.g. --param stall=0 --param seed_greedy=true",
            )
        params[key.strip()] = value.strip()
    return params


def _seconds(value: int | None) -> str:
    return "-" if value is None else f"{value / 10:.1f}"


def _summary_table(result: Any) -> Table:
    """One row: solver, variant, status, makespan, bound (gap), runtime, what stopped it
    (SPEC 13), verified."""
    table = Table(title=f"instance {result.instance}")
    cols = (
        "solver",
        "variant",
        "status",
        "makespan s",
        "bound s (gap)",
        "time s",
        "stop",
        "verified",
    )
    for col in cols:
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
        str(result.stop_reason or "-"),
        "yes" if result.verified else "-",
    )
    return table


def solve_cmd(
    file: Path = typer.Argument(..., help="instance file (or `easdst compile --json` output)"),
    solver: str = typer.Option(
        ..., "--solver", help="cpsat, milp[:backend], lbbd, brute, greedy, apso, pso, ga, ig"
    ),
    output: Path | None = typer.Option(None, "-o", "--output", help="Result JSON to write"),
    sequence: str = typer.Option(
        "fixed", "--sequence", help="fixed or free", callback=choice("fixed", "free")
    ),
    charging: str = typer.Option(
        "full", "--charging", help="full or partial", callback=choice("full", "partial")
    ),
    energy: str = typer.Option(
        "aware",
        "--energy",
        help="aware (EA) or unaware (EU)",
        callback=choice("aware", "unaware"),
    ),
    time_limit: float | None = time_limit_option(
        "wall seconds from the start of the solve, warm start included (at most a week)"
    ),
    work: float | None = work_option(
        "deterministic work budget, bit-identical on any machine: decodes (heuristics), "
        "CP-SAT deterministic seconds (cpsat, lbbd), B&B nodes (milp)"
    ),
    seed: int = typer.Option(0, "--seed", help="random seed", min=0, max=SEED_MAX),
    workers: int = typer.Option(1, "--workers", help="threads for exact solvers", min=1, max=256),
    population: int | None = typer.Option(
        None, "--population", help="heuristics: population size S", min=2
    ),
    iterations: int | None = typer.Option(
        None, "--iterations", help="heuristics: iterations", min=1
    ),
    warm_start: str | None = typer.Option(
        None, "--warm-start", help="greedy, apso, ga, pso, ig, or a solution FILE"
    ),
    param: list[str] | None = typer.Option(
        None,
        "--param",
        help="solver setting KEY=VALUE, repeatable (e.g. stall=0, mutation=0.02, "
        "seed_greedy=true, population=50, wait_repair=true, charge_rule=paper); each "
        "solver's keys are listed below and by `easdst params SOLVER`",
    ),
) -> None:
    """Solve an instance, verify the schedule, print a summary and write the Result JSON."""
    from easdst.compile import check_possible, load_compiled
    from easdst.files import check_output_file
    from easdst.solvers import check_solver, solve, warm_up

    if output is not None:
        check_output_file(output)
    params: dict[str, Any] = parse_params(param or [])
    if population is not None:
        params["population"] = population
    if iterations is not None:
        params["iterations"] = iterations
    check_solver(solver, params)  # a bad --param is refused before anything loads or runs
    variant = _variant(sequence, charging, energy)
    with _err.status(f"loading {file} ..."):
        compiled = load_compiled(file)
    check_possible(compiled, variant, file=str(file))  # SPEC 10: refuse before any solver runs
    hint = _warm_start(warm_start, compiled)
    with _err.status("compiling the solver's kernels (before the clock; once per cache) ..."):
        took = warm_up(solver)
    if took > 5:
        _err.print(f"compiled {solver}'s kernels in {took:.0f} s (not counted in its time)")
    with _err.status(f"solving {compiled.name} with {solver} ({variant.label()}) ..."):
        result = solve(
            compiled,
            solver,
            variant,
            time_limit=time_limit,
            work=work,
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


def _load_pair(file: Path, solution: Path, *, fresh: bool = False) -> tuple[Any, Any]:
    """The compiled instance and the solution, refused if made for another instance.

    ``fresh`` compiles without the disk cache, so a tampered cache file cannot vouch for a
    schedule (``easdst check``).
    """
    from easdst.compile import load_compiled
    from easdst.result import Result
    from easdst.verify import check_same_instance

    compiled = load_compiled(file, use_cache=not fresh)
    result = Result.load(solution)
    check_same_instance(result, compiled, str(solution))
    return compiled, result


def _forced_variant(result: Any, sequence: str | None, charging: str | None, energy: str | None):
    """The variant whose rules ``check`` applies: the file's, with each given flag forced."""
    v = result.variant
    return _variant(sequence or v.sequence, charging or v.charging, energy or v.energy)


def check_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    solution: Path = typer.Argument(..., help="Result JSON (from `easdst solve -o`)"),
    sequence: str | None = typer.Option(
        None,
        "--sequence",
        help="force the rules of fixed or free",
        callback=choice("fixed", "free"),
    ),
    charging: str | None = typer.Option(
        None, "--charging", help="force full or partial", callback=choice("full", "partial")
    ),
    energy: str | None = typer.Option(
        None,
        "--energy",
        help="force aware (EA) or unaware (EU) rules",
        callback=choice("aware", "unaware"),
    ),
) -> None:
    """Verify a solution against every rule of SPEC section 4: exit 0, or 1 listing each break.

    The rules are those of the variant the file names unless --sequence/--charging/--energy
    force them (a file relabelled "unaware" escapes no energy rule with --energy aware); the
    rules applied are printed first. The instance is compiled afresh (no disk cache).
    """
    from easdst.verify import claim_problems, rules_applied, verify

    compiled, result = _load_pair(file, solution, fresh=True)
    variant = _forced_variant(result, sequence, charging, energy)
    forced = [
        f for f, v in (("sequence", sequence), ("charging", charging), ("energy", energy)) if v
    ]
    source = f"forced: {', '.join(forced)}" if forced else "from the file"
    typer.echo(
        f"rules of {variant.label()} ({source}): {', '.join(rules_applied(variant, compiled))}"
    )
    if result.schedule is None:
        typer.echo(f"{solution}: no schedule (status {result.status}): nothing to check")
        raise SystemExit(1)  # not typer.Exit: easdst.cli.main runs click with standalone_mode=False
    report = verify(result.schedule, compiled, variant)
    errors = list(report.errors) + claim_problems(result, report.makespan)
    if errors:
        typer.echo(f"{solution}: {len(errors)} broken rule(s) ({variant.label()}):")
        for line in errors:
            typer.echo(f"  {line}")
        raise SystemExit(1)  # not typer.Exit: easdst.cli.main runs click with standalone_mode=False
    typer.echo(
        f"{solution}: ok ({variant.label()}, makespan {report.makespan} ds = "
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

    from easdst.files import check_output_file
    from easdst.plots.gantt import plot_gantt

    check_output_file(output, image=True)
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
    trials: int = typer.Option(100, "--trials", help="Monte Carlo trials K", min=1, max=MAX_TRIALS),
    noise: str = typer.Option(
        "paper",
        "--noise",
        help="paper (Normal static power, 5.7 % actuation, congestion) or none",
        callback=choice("paper", "none"),
    ),
    seed: int = typer.Option(0, "--seed", help="random seed", min=0, max=SEED_MAX),
) -> None:
    """Execute a plan K times; success rate, deadline misses, depletions, Table 1 errors.

    The schedule is verified first (for the variant the file names): a plan that breaks a rule
    of SPEC section 4 is refused, not simulated.
    """
    from easdst.simulate import Noise, simulate
    from easdst.verify import verify

    compiled, result = _load_pair(file, solution)
    if result.schedule is not None:
        check = verify(result.schedule, compiled, result.variant)
        if not check.ok:
            raise EasdstError(
                f"the schedule breaks {len(check.errors)} rule(s), first {check.errors[0]}",
                file=str(solution),
                field="schedule",
                fix=f"see `easdst check {file} {solution}`",
            )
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


def params_help() -> str:
    """The epilog of ``easdst solve --help``: one paragraph per solver, from its params model
    (:func:`easdst.params.summary`)."""
    from easdst.params import summary
    from easdst.solvers import SOLVERS, params_model

    head = (
        "Parameters (--param KEY=VALUE, shown as KEY=DEFAULT (type, range); "
        "`easdst params SOLVER` gives each one's meaning):"
    )
    return "\n\n".join([head, *(f"{name}: {summary(params_model(name))}" for name in SOLVERS)])


class _SolveCommand(TyperCommand):
    """``easdst solve``, whose help ends with every solver's parameters: generated when the
    help is shown, so the CLI does not import every solver to start."""

    def format_help(self, ctx: Any, formatter: Any) -> None:
        if self.epilog is None:
            text = params_help()
            self.epilog = escape(text) if self.rich_markup_mode == "rich" else text
        super().format_help(ctx, formatter)


def params_cmd(
    solver: str = typer.Argument(..., help="cpsat, milp[:backend], lbbd, brute, greedy, ..."),
) -> None:
    """List a solver's parameters (--param KEY=VALUE): type, default, range and meaning."""
    from easdst.params import param_rows
    from easdst.solvers import params_model

    model = params_model(solver)
    table = Table(title=f"{solver}: parameters")
    for col in ("parameter", "type", "default"):
        table.add_column(col, no_wrap=True)
    table.add_column("range", overflow="fold")
    table.add_column("meaning", overflow="fold")
    for row in param_rows(model):
        cells = (row.name, row.type, row.default, row.range, row.doc.replace("`", ""))
        table.add_row(*(escape(c) for c in cells))
    _print(table)
    if model.passthrough:
        _out.print(escape(model.passthrough))


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("solve", cls=_SolveCommand)(solve_cmd)
    app.command("params")(params_cmd)
    app.command("check")(check_cmd)
    app.command("gantt")(gantt_cmd)
    app.command("simulate")(simulate_cmd)
