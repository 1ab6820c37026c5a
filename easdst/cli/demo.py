"""``easdst demo``: the main job on an embedded default (see :mod:`easdst.bench.demo`)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def demo(
        out: Path = typer.Option(Path("results/demo"), "-o", "--out", help="Output folder."),
        runs: int = typer.Option(5, help="Runs (seeds) per heuristic and energy mode."),
        time_limit: float = typer.Option(60.0, help="CP-SAT time limit per solve (s)."),
    ) -> None:
        """Solve a small paper-like instance exactly (CP-SAT) and with APSO/PSO/GA, EA and EU."""
        from easdst.bench.demo import run_demo

        run_demo(out, runs=runs, time_limit=time_limit)
