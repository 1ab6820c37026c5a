"""The ``easdst`` command line (SPEC section 10).

Each group of commands lives in its own module under :mod:`easdst.cli` and adds itself to
the one typer app here. Errors a user can cause (:class:`easdst.errors.EasdstError`) end with
one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import os
import sys

import typer

from easdst.errors import EasdstError

# The command line only writes figure files: a non-interactive backend unless the user chose
# one. The library modules choose none, so a notebook keeps its inline figures.
os.environ.setdefault("MPLBACKEND", "Agg")

app = typer.Typer(
    name="easdst",
    help="Energy-aware scheduling of light-harvesting robot swarms: instances, exact solvers, "
    "heuristics, benchmarks.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
    """easdst: instances, exact solvers, heuristics, benchmarks (SPEC section 10)."""


COMMAND_MODULES = (
    "instance",
    "schedule",
    "bench",
    "swarm",
    "navigate",
    "demo",
    "export",
    "bound",
)


def _register_all() -> None:
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"easdst.cli.{name}").register(app)


_register_all()


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app, turning user errors into one line and exit status 2."""
    try:
        rc = app(args=argv, standalone_mode=False)
        if isinstance(rc, int) and rc:
            sys.exit(rc)
    except EasdstError as exc:
        typer.echo(f"error: {exc.one_line()}", err=True)
        sys.exit(2)
    except SystemExit:
        raise
    except Exception as exc:  # click usage errors (typer vendors click as typer._click)
        names = {cls.__name__ for cls in type(exc).__mro__}
        if "Abort" in names:
            typer.echo("aborted", err=True)
            sys.exit(130)
        if "ClickException" in names and hasattr(exc, "format_message"):
            typer.echo(f"error: {exc.format_message()} (see easdst --help)", err=True)
            sys.exit(2)
        raise


if __name__ == "__main__":
    main()
