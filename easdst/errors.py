"""Errors a user can cause.

Every error that bad input can cause is an :class:`EasdstError`. Its message names the file,
the field (as a JSON path) and the fix; the CLI prints it on one line and exits with status 2.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from pydantic import ValidationError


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


# --------------------------------------------------------------------- pydantic errors
def field_path(loc: tuple) -> str:
    """A pydantic error location as a JSON path: ``algorithms[0].params``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(root)"


_FIXES = {
    "missing": "add the field",
    "extra_forbidden": "remove the field (or check its spelling)",
    "greater_than": "use a larger value",
    "greater_than_equal": "use a larger value",
    "less_than": "use a smaller value",
    "less_than_equal": "use a smaller value",
    "too_short": "add at least one entry",
    "literal_error": "use the value the schema allows",
}

E = TypeVar("E", bound=EasdstError)


def from_validation_error(
    exc: ValidationError, file: str | None, cls: type[E], *, default_fix: str | None = None
) -> E:
    """One :class:`EasdstError` (of class ``cls``) for a pydantic ValidationError: the first
    error's field path and message, up to four more in brief, and a fix."""
    errors = exc.errors(include_url=False)
    first = errors[0]
    parts = [f"{field_path(e['loc'])}: {e['msg']}" for e in errors[:5]]
    more = f" (+{len(errors) - 5} more)" if len(errors) > 5 else ""
    detail = "; ".join(parts[1:])
    message = first["msg"] + (f"; also {detail}" if detail else "") + more
    fix = _FIXES.get(first["type"], default_fix)
    return cls(message, file=file, field=field_path(first["loc"]), fix=fix)
