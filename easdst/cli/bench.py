"""``easdst bench`` and ``easdst report`` (SPEC section 10; code in :mod:`easdst.bench`).

Shaped after PyVRP's benchmark CLI: one command solves a whole grid in parallel and prints one
table. ``bench`` writes a SQLite store (default ``results/<config name>/results.sqlite``);
``report`` writes Markdown, HTML, CSV, LaTeX and PNG beside it and prints the ORE/ARE/WRE table.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Any

import typer

from easdst.errors import EasdstError


def _command_line() -> str:
    args = [Path(sys.argv[0]).name if sys.argv else "easdst", *sys.argv[1:]]
    if args and args[0] not in ("easdst",):
        args[0] = "easdst"
    return " ".join(shlex.quote(a) for a in args)


def bench(
    config: Path = typer.Argument(..., help="Benchmark config (TOML), e.g. bench/quick.toml."),
    output: Path | None = typer.Option(
        None,
        "-o",
        "--output",
        help="Results store (SQLite); default results/<name>/results.sqlite.",
    ),
    resume: bool = typer.Option(False, "--resume", help="Continue a store, skipping stored runs."),
    scheduler: str | None = typer.Option(
        None, "--scheduler", help="Address of an existing Dask scheduler (tcp://host:8786)."
    ),
    workers: int | None = typer.Option(
        None,
        "--workers",
        help="1: in-process; N: local Dask cluster of N processes (default: cores).",
        min=1,
        max=256,
    ),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Run a benchmark grid: references first, then every run as an independent task."""
    from rich.console import Console

    from easdst.bench import load_config, run_benchmark
    from easdst.bench.progress import BenchProgress

    cfg = load_config(config)
    store = output or Path("results") / cfg.name / "results.sqlite"
    console = Console(stderr=True)
    progress = None if quiet else BenchProgress(console)
    if progress is not None:
        with progress:
            summary = run_benchmark(
                cfg,
                store,
                resume=resume,
                scheduler=scheduler,
                workers=workers,
                command=_command_line(),
                progress=progress,
            )
    else:
        summary = run_benchmark(
            cfg,
            store,
            resume=resume,
            scheduler=scheduler,
            workers=workers,
            command=_command_line(),
        )
    typer.echo(
        f"{summary.store}: {summary.planned} runs planned, {summary.skipped} already stored, "
        f"{summary.completed} run now ({summary.infeasible} without schedule, "
        f"{summary.errors} errors), {summary.references} references, {summary.wall_s:.1f} s"
    )
    for msg in summary.error_messages[:10]:
        typer.echo(f"  error: {msg}", err=True)
    if not quiet:
        from easdst.bench.report import build_report

        _print_table(build_report(summary.store))
    typer.echo(f"next: easdst report {shlex.quote(str(summary.store))}")
    if summary.errors or any(m.startswith("reference ") for m in summary.error_messages):
        raise EasdstError(
            f"{summary.errors} run(s) and "
            f"{sum(m.startswith('reference ') for m in summary.error_messages)} reference(s) "
            "failed (stored as error rows; the report counts them)",
            file=str(summary.store),
            fix="fix the cause and rerun with --resume (failed runs are retried)",
        )


def report(
    results: list[Path] = typer.Argument(
        ...,
        help="Results store written by `easdst bench`; or `claims STORE [STORE...]` for the "
        "claims table of several stores (one scenario each).",
    ),
    output: Path | None = typer.Option(
        None,
        "-o",
        "--output",
        help="Report folder (default: beside the store); with `claims`: the Markdown file "
        "(default claims.md).",
    ),
) -> None:
    """Markdown and HTML report: ORE/ARE/WRE tables, figures, solver comparison.

    `easdst report claims STORE [STORE...] -o FILE.md` instead re-checks the study's claims
    (interval, Wilcoxon test, verdict per scenario; rules in easdst/bench/claims.py).
    """
    from easdst.bench.report import write_report

    if results and str(results[0]) == "claims" and not results[0].is_file():
        _claims(results[1:], output or Path("claims.md"))
        return
    if len(results) != 1:
        raise EasdstError(
            f"report takes one store, got {len(results)}",
            field="RESULTS",
            fix="run `easdst report STORE` per store, or `easdst report claims STORE...`",
        )
    out, rep = write_report(results[0], output)
    _print_table(rep)
    typer.echo(f"report: {out / 'report.md'} and {out / 'report.html'}")


def _claims(stores: list[Path], output: Path) -> None:
    """``easdst report claims``: the claims table of the stores, as Markdown."""
    from easdst.bench.claims import write_claims

    if not stores:
        raise EasdstError(
            "claims needs at least one store",
            field="STORE",
            fix="easdst report claims results/study-a/results.sqlite -o claims.md",
        )
    for store in stores:
        if not store.is_file():
            raise EasdstError("no such store", file=str(store), field="STORE")
    table = write_claims(stores, output)
    counts = table["verdict"].value_counts().to_dict() if not table.empty else {}
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) or "no claims"
    typer.echo(f"claims: {output} ({len(table)} lines: {summary})")


def _print_table(rep: Any) -> None:
    """One table, PyVRP style: a row per point with ORE, ARE, WRE, gap and time."""
    from rich.console import Console
    from rich.table import Table

    from easdst.bench.report import _fmt, console_summary

    table = console_summary(rep)
    rt = Table(title=f"{rep.meta.get('name', '')}: relative errors (%) against the true reference")
    for col in table.columns:
        rt.add_column(str(col), justify="right")
    for row in table.itertuples(index=False):
        rt.add_row(*(_fmt(v) for v in row))
    Console(width=160).print(rt)


def register(app: typer.Typer) -> None:
    """Add ``bench`` and ``report`` to the app."""
    app.command("bench")(bench)
    app.command("report")(report)
