"""``easdst demo``: the main job on an embedded default (see :mod:`easdst.bench.demo`)."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def demo(
        out: Path = typer.Option(Path("results/demo"), "-o", "--out", help="Output folder."),
        runs: int = typer.Option(5, help="Runs (seeds) per heuristic and energy mode."),
        work: float = typer.Option(
            30.0,
            min=0.01,
            max=1e6,
            help="CP-SAT deterministic seconds per reference (the same on any machine).",
        ),
    ) -> None:
        """Solve a small paper-like instance exactly (CP-SAT) and with APSO/PSO/GA, EA and EU."""
        from easdst.bench.demo import run_demo

        run_demo(out, runs=runs, work=work)

    @app.command()
    def warmup(
        solvers: list[str] = typer.Argument(
            None, help="solvers to prepare (default: every registry solver)"
        ),
    ) -> None:
        """Compile the solvers' Numba kernels into the disk cache, once, with a line per solver.

        Every solve does this itself before its clock starts (SPEC section 13); run it first so
        that the first solve on a fresh machine does not sit silent for a minute.
        """
        import time

        from rich.console import Console

        from easdst.solvers import SOLVERS, warm_up

        con = Console(stderr=True)
        t0 = time.perf_counter()
        for name in solvers or list(SOLVERS):
            with con.status(f"compiling {name}'s kernels (once per cache) ..."):
                took = warm_up(name)
            con.print(f"{name}: ready ({took:.1f} s)")
        con.print(f"all kernels ready in {time.perf_counter() - t0:.1f} s")
