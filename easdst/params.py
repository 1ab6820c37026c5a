"""Typed solver parameters (issue 32): the base class of every solver's ``params`` model.

A solver's settings (``easdst solve --param KEY=VALUE``, ``params = {...}`` in a benchmark
config, ``easdst.solvers.solve(..., params={...})``) are one pydantic model, in the manner of
PyVRP's ``SolveParams``. Decisions:

* **One model per solver, next to the solver.** This module is the ground floor: the base
  class, its one-line errors and its table. ``heuristics/`` and ``formulation/`` subclass it
  beside the code that reads the values; the registry (:data:`easdst.solvers.PARAMS`) maps
  each solver name to its model, so the CLI, the benchmark configs and the Python API check
  the same way.
* **Lax mode.** Strings coerce (``"false"``, ``"2"``, ``"1.5"``), so ``--param`` needs no
  converter of its own; a solver reads the converted values, never the strings. Two things
  lax pydantic would let through are refused: ``true``/``false`` as a number (``True`` is not
  a population of 1), and NaN or an infinity (``allow_inf_nan=False``).
* **Unknown keys are refused** (``extra="forbid"``): a misspelled key would otherwise be
  silently ignored. ``None`` means "the default" (the key is dropped before validation).
* **One error, one line.** :meth:`SolverParams.parse` turns a ``ValidationError`` into one
  :class:`~easdst.errors.SolverError` naming the solver and the key, with ``field =
  "params.KEY"`` and a fix; the CLI prints it and exits with status 2.
* **Pass-through fields.** A model may hold generated fields (CP-SAT's ``SatParameters``,
  HiGHS's options): ``passthrough_fields`` names them and ``passthrough`` says in one sentence
  what they are, so help and the docs list a solver's own fields and that sentence, while
  ``easdst params SOLVER`` lists everything.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Self, get_args, get_origin

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from easdst.errors import SolverError

__all__ = [
    "ParamError",
    "ParamRow",
    "SolverParams",
    "markdown_table",
    "param_rows",
    "summary",
]

INT32 = (-(2**31), 2**31 - 1)
INT64 = (-(2**63), 2**63 - 1)


class ParamError(ValueError):
    """A rule a model checks itself (in a validator), with the key it is about.

    Parameters
    ----------
    key
        The parameter at fault (named in the error).
    detail
        What is wrong, as the end of "parameter KEY ...", e.g. ``"must be <= ruin_max (6)"``.
    """

    def __init__(self, key: str, detail: str) -> None:
        super().__init__(detail)
        self.key = key
        self.detail = detail


class SolverParams(BaseModel):
    """The settings of one solver: typed, ranged, frozen (module docstring).

    Subclasses declare fields with defaults; an attribute docstring under a field is its
    one-line description (``use_attribute_docstrings``) in help and the docs.
    """

    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, use_attribute_docstrings=True
    )

    #: One sentence on the generated fields a model passes through (empty: none).
    passthrough: ClassVar[str] = ""
    #: The names of the generated fields (listed by ``easdst params``, not in help).
    passthrough_fields: ClassVar[frozenset[str]] = frozenset()

    @model_validator(mode="before")
    @classmethod
    def _no_booleans_as_numbers(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            for key, value in data.items():
                field = cls.model_fields.get(key)
                if (
                    isinstance(value, bool)
                    and field is not None
                    and field.annotation in (int, float)
                ):
                    kind = "an integer" if field.annotation is int else "a number"
                    raise ParamError(key, f"must be {kind}")
        return data

    @classmethod
    def resolve(cls, solver: str) -> type[SolverParams]:
        """The model that checks ``solver``'s params (``solver`` may carry a back end, as in
        ``milp:gurobi``); this class unless a subclass chooses by back end."""
        return cls

    @classmethod
    def parse(cls, solver: str, params: Mapping[str, Any] | None) -> Self:
        """``params`` validated and converted, or one :class:`SolverError` line.

        Parameters
        ----------
        solver
            The solver's registry name, named in the error (``cpsat``, ``milp:highs``).
        params
            Key to value; strings are converted (lax mode), ``None`` means the default.
            A model instance of this class is returned as it is.

        Returns
        -------
        SolverParams
            The model; ``given()`` holds only the keys that were set.
        """
        model = cls.resolve(solver)
        if model is not cls:
            return model.parse(solver, params)  # type: ignore[return-value]
        if isinstance(params, cls):
            return params
        given = {k: v for k, v in dict(params or {}).items() if v is not None}
        try:
            return cls.model_validate(given)
        except ValidationError as exc:
            raise _one_error(cls, solver, exc) from None

    def given(self) -> dict[str, Any]:
        """The keys that were set, with their converted values (what a solver is passed)."""
        return self.model_dump(exclude_unset=True)

    @classmethod
    def own_fields(cls) -> list[str]:
        """The fields listed in help and the docs (all but the pass-through ones)."""
        return [name for name in cls.model_fields if name not in cls.passthrough_fields]


# --------------------------------------------------------------------- one-line errors
_PHRASES = {
    "int_parsing": "must be an integer",
    "int_type": "must be an integer",
    "int_from_float": "must be an integer",
    "float_parsing": "must be a number",
    "float_type": "must be a number",
    "finite_number": "must be a finite number",
    "bool_parsing": "must be true or false",
    "bool_type": "must be true or false",
    "string_type": "must be a string",
}
_BOUNDS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}


def _bound(value: Any) -> str:
    """A range's end as written: ``0`` for ``0.0``, ``1e-09`` as it is."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return _shown(value)


def _phrase(error: Mapping[str, Any]) -> str:
    kind, ctx = error["type"], error.get("ctx") or {}
    if kind in _PHRASES:
        return _PHRASES[kind]
    if kind in _BOUNDS:
        key, sign = _BOUNDS[kind]
        return f"must be {sign} {_bound(ctx[key])}"
    if kind == "literal_error":
        return f"must be one of {ctx['expected']}"
    msg = str(error["msg"]).removeprefix("Value error, ")
    return msg[:1].lower() + msg[1:]


def _one_error(cls: type[SolverParams], solver: str, exc: ValidationError) -> SolverError:
    errors = exc.errors(include_url=False)
    first = errors[0]
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    listing = f"`easdst params {solver}`"
    if first["type"] == "extra_forbidden":
        key = str(first["loc"][0])
        return SolverError(
            f"unknown parameter {key!r} for {solver}{more}",
            field=f"params.{key}",
            fix=_known_keys(cls, key, listing),
        )
    cause = (first.get("ctx") or {}).get("error")
    value = first["input"]
    if isinstance(cause, ParamError):  # a model-level rule: the input is the whole mapping
        key, phrase = cause.key, cause.detail
        value = value.get(key) if isinstance(value, Mapping) else None
    else:
        key, phrase = str(first["loc"][0]), _phrase(first)
    got = "" if value is None else f", got {value!r}"
    field = cls.model_fields.get(key)
    default = None if field is None else field.default
    finite = not isinstance(default, float) or math.isfinite(default)
    example = f"e.g. {key}={_shown(default)}; " if field is not None and finite else ""
    return SolverError(
        f"{solver}: parameter {key} {phrase}{got}{more}",
        field=f"params.{key}",
        fix=f"{example}see {listing}",
    )


def _known_keys(cls: type[SolverParams], key: str, listing: str) -> str:
    names = list(cls.model_fields)
    close = difflib.get_close_matches(key, names, n=1)
    hint = f"did you mean {close[0]}? " if close else ""
    own = cls.own_fields()
    if len(own) == len(names):
        return hint + "use one of " + ", ".join(names)
    head = f"use {', '.join(own)} or another key that {listing} lists" if own else f"see {listing}"
    return hint + head


# --------------------------------------------------------------------- the table
@dataclass(frozen=True)
class ParamRow:
    """One parameter as help and the docs show it (all fields are display text)."""

    name: str
    type: str
    default: str
    range: str
    doc: str


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return str(value)


def _bounds(metadata: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in metadata:
        for name in ("gt", "ge", "lt", "le"):
            value = getattr(item, name, None)
            if value is not None:
                out[name] = value
    return out


def _type_and_range(annotation: Any, metadata: list[Any]) -> tuple[str, str]:
    if get_origin(annotation) is Literal:
        return "choice", ", ".join(str(a) for a in get_args(annotation))
    name = getattr(annotation, "__name__", str(annotation))
    b = _bounds(metadata)
    for width, (low, high) in (("int32", INT32), ("int64", INT64)):
        if annotation is int and b.get("ge") == low and b.get("le") == high:
            return width, ""
    b = {k: _bound(v) for k, v in b.items()}
    low_text = f"{b['gt']} < " if "gt" in b else f"{b['ge']} <= " if "ge" in b else ""
    high_text = f" < {b['lt']}" if "lt" in b else f" <= {b['le']}" if "le" in b else ""
    if not low_text and not high_text:
        return name, ""
    if not high_text:
        return name, ("> " if "gt" in b else ">= ") + b.get("gt", b.get("ge", ""))
    if not low_text:
        return name, ("< " if "lt" in b else "<= ") + b.get("lt", b.get("le", ""))
    return name, f"{low_text}x{high_text}"


def param_rows(model: type[SolverParams], *, passthrough: bool = True) -> list[ParamRow]:
    """The parameters of ``model`` as rows of (name, type, default, range, one-line doc).

    Parameters
    ----------
    model
        A solver's params model.
    passthrough
        Include the generated pass-through fields (``easdst params``); help and the docs
        leave them out and print ``model.passthrough`` instead.
    """
    rows = []
    for name, field in model.model_fields.items():
        if not passthrough and name in model.passthrough_fields:
            continue
        kind, span = _type_and_range(field.annotation, list(field.metadata))
        doc = (field.description or "").strip().split("\n\n")[0].replace("``", "`")
        doc = re.sub(r":\w+:`", "`", doc)  # Sphinx roles read as code
        rows.append(ParamRow(name, kind, _shown(field.default), span, " ".join(doc.split())))
    return rows


def markdown_table(rows: list[ParamRow]) -> str:
    """``rows`` as a Markdown table (for the docs' solver pages)."""

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| parameter | type | default | range | meaning |", "|---|---|---|---|---|"]
    for r in rows:
        span = f"`{r.range}`" if r.range and r.type != "choice" else cell(r.range)
        lines.append(f"| `{r.name}` | {r.type} | `{r.default}` | {span} | {cell(r.doc)} |")
    return "\n".join(lines)


def summary(model: type[SolverParams]) -> str:
    """One line per solver for ``easdst solve --help``: each own field as ``name=default``
    (type, range), then the pass-through sentence."""
    parts = []
    for r in param_rows(model, passthrough=False):
        detail = r.type if not r.range else f"{r.type} {r.range}"
        if r.type == "choice":
            detail = r.range.replace(", ", "|")
        parts.append(f"{r.name}={r.default} ({detail})")
    if not parts:
        return model.passthrough or "no parameters"
    return ", ".join(parts) + (f". {model.passthrough}" if model.passthrough else "")
