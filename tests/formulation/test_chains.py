"""The capacity-only chain value of a fixed assignment is exact: it equals the CP-SAT
subproblem's optimum without Eq 17 and never exceeds it with Eq 17 (issue 15)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from ortools.sat.python import cp_model

from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance, synthetic
from easdst.generate import generate
from easdst.result import Variant
from formulation.chains import chain_value
from formulation.lbbd import fixed_assignment_model

FULL = Variant("fixed", "full")
NONE = 10**9  # the value of an assignment without a schedule, as a stop no schedule reaches


def _subproblem(ci: CompiledInstance, assign: np.ndarray) -> int:
    """CP-SAT's optimum of the fixed assignment (NONE when infeasible)."""
    md, _ = fixed_assignment_model(ci, FULL, assign, 0, int(ci.horizon()))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = 30
    status = solver.solve(md)
    assert status in (cp_model.OPTIMAL, cp_model.INFEASIBLE), solver.status_name(status)
    return int(solver.objective_value) if status == cp_model.OPTIMAL else NONE


def _instances() -> list[tuple[str, CompiledInstance]]:
    out = [
        (f"paper-c-n4-m8-s{s}", compile_instance(generate("paper-c", robots=4, tasks=8, seed=s)))
        for s in range(3)
    ]
    out += [
        (
            f"synthetic-{s}",
            synthetic(seed=s, robots=3, tasks=7, chargers=1 + s % 2, capacity=1, battery=0.1),
        )
        for s in range(14000, 14003)
    ]
    return out


CASES = [
    (name, ci, np.random.default_rng(k).integers(0, ci.n_robots, ci.n_tasks))
    for name, ci in _instances()
    for k in range(6)
]


@pytest.mark.parametrize(
    ("name", "ci", "assign"), CASES, ids=[f"{c[0]}-{i % 6}" for i, c in enumerate(CASES)]
)
def test_chain_value_is_the_subproblem_optimum_without_the_order_sequence(
    name: str, ci: CompiledInstance, assign: np.ndarray
) -> None:
    relaxed = dataclasses.replace(ci, ordered_orders=False)
    optimum = _subproblem(relaxed, assign)
    assert chain_value(ci, assign, NONE) == optimum
    # and it is a lower bound of the subproblem with Eq 17
    assert chain_value(ci, assign, NONE) <= _subproblem(ci, assign)
    if optimum < NONE:  # capped at a stop: refutes exactly the stops at or below the optimum
        assert chain_value(ci, assign, optimum) >= optimum
        assert chain_value(ci, assign, optimum + 1) == optimum


def test_some_cases_charge_and_some_are_capacity_bound() -> None:
    """The cases above exercise charging and the chargers' capacity (else the test is void)."""
    charged = bound = 0
    for _, ci, assign in CASES:
        big = dataclasses.replace(ci, capacity=np.full_like(ci.capacity, ci.n_robots))
        v, v_big = chain_value(ci, assign, NONE), chain_value(big, assign, NONE)
        bound += v_big < v
        charged += v < NONE
    assert charged >= len(CASES) // 2
    assert bound >= 3


def test_a_pattern_limit_makes_the_value_unknown_not_wrong() -> None:
    limited = [(ci, a) for _, ci, a in CASES if chain_value(ci, a, NONE, max_patterns=1) == -1]
    assert limited  # robots with two or more patterns
    assert all(chain_value(ci, a, NONE) >= 0 for ci, a in limited)
    ci, a = limited[0]
    assert chain_value(ci, a, NONE, max_nodes=1) == -1
