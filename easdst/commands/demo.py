"""``easdst demo``: the main job on an embedded default."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    @app.command()
    def demo() -> None:
        """Run the main job on an embedded default (not built yet: prints what it will do)."""
        typer.echo(
            "easdst demo is not built yet: it will generate a small paper-like instance, "
            "solve it with CP-SAT and APSO/PSO/GA (EA and EU) and report ORE."
        )
