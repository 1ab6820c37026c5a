"""Errors a user can cause.

Every error that bad input can cause is an :class:`EasdstError`. Its message names the file,
the field (as a JSON path) and the fix; the CLI prints it on one line and exits with status 2.
"""

from __future__ import annotations


class EasdstError(Exception):
    """An error caused by the user's input, reported without a traceback (exit status 2)."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        field: str | None = None,
        fix: str | None = None,
    ) -> None:
        self.file = file
        self.field = field
        self.fix = fix
        self.detail = message
        super().__init__(self.one_line())

    def one_line(self) -> str:
        parts = []
        if self.file:
            parts.append(str(self.file))
        if self.field:
            parts.append(self.field)
        head = ": ".join(parts)
        text = f"{head}: {self.detail}" if head else self.detail
        if self.fix:
            text += f" (fix: {self.fix})"
        return text


class InstanceError(EasdstError):
    """A malformed or inconsistent instance file."""


class SolverError(EasdstError):
    """An unknown or unavailable solver, or a request a solver refuses (e.g. too large)."""


class InfeasibleInstanceError(EasdstError):
    """An instance in which some task cannot be completed even from a full battery."""


class ScheduleBug(AssertionError):
    """A solver returned a schedule that breaks a rule of SPEC section 4 (a bug to fix)."""
