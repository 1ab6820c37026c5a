"""The base of every solver's params model (:mod:`easdst.params`) and the registry's map of
them (:data:`easdst.solvers.PARAMS`)."""

from __future__ import annotations

from typing import Literal, Self

import pytest
from pydantic import Field, model_validator

from easdst.errors import SolverError
from easdst.params import ParamError, SolverParams, markdown_table, param_rows, summary
from easdst.solvers import PARAMS, SOLVERS, check_solver, params_model


class Toy(SolverParams):
    """A model with one field of each kind."""

    count: int = Field(3, ge=1)
    """How many."""
    rate: float = Field(0.5, gt=0, le=1)
    """How fast."""
    flag: bool = False
    """Whether."""
    mode: Literal["a", "b"] = "a"
    """Which."""

    @model_validator(mode="after")
    def _count_with_b(self) -> Self:
        if self.mode == "b" and self.count < 2:
            raise ParamError("count", "must be >= 2 in mode b")
        return self


def test_strings_from_the_command_line_are_converted_to_the_fields_types() -> None:
    toy = Toy.parse("toy", {"count": "2", "rate": "0.25", "flag": "true", "mode": "b"})
    assert toy.given() == {"count": 2, "rate": 0.25, "flag": True, "mode": "b"}


def test_given_holds_only_the_keys_set_and_none_means_the_default() -> None:
    toy = Toy.parse("toy", {"flag": "yes", "count": None})
    assert toy.given() == {"flag": True}
    assert toy.count == 3


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"count": "many"}, "toy: parameter count must be an integer, got 'many'"),
        ({"count": 0}, "toy: parameter count must be >= 1, got 0"),
        ({"count": True}, "toy: parameter count must be an integer, got True"),
        ({"rate": "nan"}, "toy: parameter rate must be a finite number, got 'nan'"),
        ({"rate": float("inf")}, "toy: parameter rate must be a finite number, got inf"),
        ({"rate": 0}, "toy: parameter rate must be > 0, got 0"),
        ({"flag": "maybe"}, "toy: parameter flag must be true or false, got 'maybe'"),
        ({"mode": "c"}, "toy: parameter mode must be one of 'a' or 'b', got 'c'"),
        ({"mode": "b", "count": 1}, "toy: parameter count must be >= 2 in mode b, got 1"),
        ({"cuont": 2}, "unknown parameter 'cuont' for toy"),
    ],
)
def test_a_bad_value_is_one_solver_error_naming_the_solver_and_the_key(
    params: dict, message: str
) -> None:
    with pytest.raises(SolverError) as info:
        Toy.parse("toy", params)
    assert info.value.detail == message
    key = "count" if "count" in params else next(iter(params))
    assert info.value.field == f"params.{key}"
    assert info.value.fix
    assert "\n" not in str(info.value)


def test_an_unknown_key_lists_the_known_ones_and_the_closest() -> None:
    with pytest.raises(SolverError) as info:
        Toy.parse("toy", {"cuont": 2})
    assert info.value.fix == "did you mean count? use one of count, rate, flag, mode"


def test_models_are_frozen() -> None:
    toy = Toy.parse("toy", {})
    with pytest.raises(ValueError):
        toy.count = 5  # type: ignore[misc]


def test_the_table_gives_name_type_default_range_and_doc() -> None:
    rows = {r.name: r for r in param_rows(Toy)}
    assert (rows["count"].type, rows["count"].default, rows["count"].range) == ("int", "3", ">= 1")
    assert rows["rate"].range == "0 < x <= 1" and rows["rate"].doc == "How fast."
    assert (rows["flag"].default, rows["mode"].type, rows["mode"].range) == (
        "false",
        "choice",
        "a, b",
    )
    table = markdown_table(param_rows(Toy))
    assert table.splitlines()[0] == "| parameter | type | default | range | meaning |"
    assert "| `count` | int | `3` | `>= 1` | How many. |" in table
    assert summary(Toy).startswith("count=3 (int >= 1), rate=0.5 (float 0 < x <= 1)")


def test_every_registry_solver_has_a_params_model() -> None:
    assert set(PARAMS) == set(SOLVERS)
    for name in SOLVERS:
        assert issubclass(params_model(name), SolverParams)


@pytest.mark.parametrize(
    ("solver", "params", "given"),
    [
        ("greedy", {"safety_factor": "1.2"}, {"safety_factor": 1.2}),
        ("brute", {"wait_repair": "true"}, {"wait_repair": True}),
        ("lbbd", {"rush": "false", "warm_ig": "3"}, {"rush": False, "warm_ig": 3.0}),
        ("cpsat", {"symmetry": "false"}, {"symmetry": False}),
        ("milp", {"threads": "1"}, {"threads": 1}),
        ("milp:gurobi", {"MIPFocus": "1"}, {"MIPFocus": "1"}),  # the back end's own, as given
    ],
)
def test_the_registry_resolves_each_solvers_model(solver: str, params: dict, given: dict) -> None:
    model = params_model(solver)
    assert model.parse(solver, params).given() == given


def test_check_solver_returns_the_converted_params() -> None:
    assert check_solver("ig", {"ruin_max": "4"}).given() == {"ruin_max": 4}
    with pytest.raises(SolverError, match="population"):
        check_solver("apso", {"population": 10**9}, n_tasks=100)  # too large for memory
