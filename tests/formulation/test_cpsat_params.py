"""CP-SAT's params model (issue 32): the model switches plus every SatParameters field,
generated from the protobuf descriptor, each with its own type."""

from __future__ import annotations

import pytest
from ortools.sat import sat_parameters_pb2
from ortools.sat.python import cp_model

from easdst.errors import SolverError
from formulation.cpsat import CpsatModelParams, CpsatParams, _is_list, _pass_through

DESCRIPTOR = sat_parameters_pb2.SatParameters.DESCRIPTOR


def test_every_scalar_sat_parameters_field_is_a_field_with_the_protobuf_default() -> None:
    scalars = [f for f in DESCRIPTOR.fields if not _is_list(f)]
    assert len(scalars) > 250
    fields = CpsatParams.model_fields
    assert set(CpsatModelParams.model_fields) == {"symmetry", "workload"}
    for f in scalars:
        assert f.name in fields and f.name in CpsatParams.passthrough_fields
        if f.type == f.TYPE_ENUM:
            assert fields[f.name].default == f.enum_type.values_by_number[f.default_value].name
        else:
            assert fields[f.name].default == f.default_value
    assert CpsatParams.own_fields() == ["symmetry", "workload"]


@pytest.mark.parametrize("given", ["FIXED_SEARCH", "fixed_search", 1, "1"])
def test_an_enum_is_taken_by_name_in_any_case_or_by_number(given: object) -> None:
    params = CpsatParams.parse("cpsat", {"search_branching": given})
    assert params.given() == {"search_branching": "FIXED_SEARCH"}


def test_numbers_and_booleans_from_strings_get_the_fields_own_type() -> None:
    params = CpsatParams.parse(
        "cpsat",
        {"num_workers": "2", "max_deterministic_time": "5", "symmetry": "false", "use_lns": "0"},
    )
    assert params.given() == {
        "num_workers": 2,
        "max_deterministic_time": 5.0,
        "symmetry": False,
        "use_lns": False,
    }
    assert type(params.given()["max_deterministic_time"]) is float


@pytest.mark.parametrize(
    ("params", "phrase"),
    [
        ({"num_workers": "two"}, "num_workers must be an integer, got 'two'"),
        ({"num_workers": True}, "num_workers must be an integer"),
        ({"num_workers": 2**31}, "num_workers must be <= 2147483647"),
        ({"search_branching": "SIDEWAYS"}, "search_branching must be one of"),
        ({"search_branching": 99}, "search_branching must be one of"),
        ({"max_deterministic_time": float("nan")}, "must be a finite number"),
        ({"subsolvers": "core"}, "subsolvers cannot be set: a repeated"),
        ({"subsolvers": ["core"]}, "subsolvers cannot be set: a repeated"),
        ({"subsolver_params": {}}, "subsolver_params cannot be set"),
        ({"max_time": 1}, "unknown parameter 'max_time' for cpsat"),
    ],
)
def test_a_bad_cpsat_param_is_one_error_naming_the_key(params: dict, phrase: str) -> None:
    with pytest.raises(SolverError) as info:
        CpsatParams.parse("cpsat", params)
    key = next(iter(params))
    assert info.value.field == f"params.{key}"
    assert phrase in info.value.detail and "\n" not in str(info.value)


def test_given_sat_parameters_are_set_on_the_solver_and_the_switches_are_not() -> None:
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 8  # the registry's default, overridden by the user's word
    params = CpsatParams.parse(
        "cpsat",
        {"symmetry": False, "num_workers": 2, "search_branching": 1, "max_presolve_iterations": 3},
    )
    _pass_through(solver.parameters, params)
    prm = solver.parameters
    assert prm.num_workers == 2 and prm.max_presolve_iterations == 3
    assert prm.search_branching.name == "FIXED_SEARCH"
    assert not hasattr(prm, "symmetry")


def test_no_params_leave_the_solver_parameters_untouched() -> None:
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 3
    _pass_through(solver.parameters, CpsatParams.parse("cpsat", {}))
    assert solver.parameters.num_workers == 3
