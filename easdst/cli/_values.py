"""Checks of command-line values shared by the command modules (issue 16).

Typer's ``min=``/``max=`` let NaN through (every comparison with NaN is false), so float
options use :func:`finite` callbacks; each failure is a click ``BadParameter`` naming the flag,
which :func:`easdst.cli.main` prints as one line with exit status 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import typer

#: Seeds are 32-bit non-negative integers (numpy and every solver take them).
SEED_MAX = 2**32 - 1


def finite(
    *, low: float | None = None, high: float | None = None, open_low: bool = False
) -> Callable[[float | None], float | None]:
    """A callback: the value is finite and within ``[low, high]`` (``(low, high]`` with
    ``open_low``); None (option not given) passes."""

    def check(value: float | None) -> float | None:
        if value is None:
            return None
        if not math.isfinite(value):
            raise typer.BadParameter(f"{value} is not a finite number")
        if low is not None and (value <= low if open_low else value < low):
            raise typer.BadParameter(f"{value} must be {'>' if open_low else '>='} {low}")
        if high is not None and value > high:
            raise typer.BadParameter(f"{value} must be <= {high}")
        return value

    return check


def choice(*allowed: str) -> Callable[[str | None], str | None]:
    """A callback: the value is one of ``allowed``."""

    def check(value: str | None) -> str | None:
        if value is not None and value not in allowed:
            raise typer.BadParameter(f"{value!r} is not one of {', '.join(allowed)}")
        return value

    return check


def time_limit_option(help: str) -> Any:
    """``--time-limit``: wall seconds, finite, positive, at most a week (SPEC 13)."""
    from easdst.stop import MAX_TIME_LIMIT

    return typer.Option(
        None, "--time-limit", help=help, callback=finite(low=0, open_low=True, high=MAX_TIME_LIMIT)
    )


def work_option(help: str) -> Any:
    """``--work``: a deterministic work budget, finite, positive (SPEC 13)."""
    from easdst.stop import MAX_WORK

    return typer.Option(
        None, "--work", help=help, callback=finite(low=0, open_low=True, high=MAX_WORK)
    )
