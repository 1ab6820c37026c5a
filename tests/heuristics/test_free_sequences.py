"""Free sequences (random keys): repaired order-major and seeded, APSO, PSO and GA find a
feasible schedule on the warehouse instances where greedy dispatch does."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compile import compile_instance
from easdst.decoder.common import task_order
from easdst.generate import generate
from easdst.result import Variant
from easdst.solvers import solve
from easdst.verify import verify
from heuristics.base import order_major

FREE = Variant(sequence="free")


def test_order_major_keys_take_orders_in_sequence_and_keep_the_order_within_one():
    order_of = np.array([0, 0, 0, 1, 1, 2])
    keys = np.array([[0.9, 0.1, 0.5, 3.0, 0.0, 0.2]])
    repaired = order_major(keys, order_of)[0]
    decoded = task_order(6, repaired)
    assert decoded.tolist() == [1, 2, 0, 4, 3, 5]
    assert (np.diff(order_of[decoded]) >= 0).all()


@pytest.mark.parametrize(
    ("preset", "knobs"),
    [("paper-a", {"tasks": 60, "seed": 0}), ("paper-b", {"robots": 9, "seed": 0})],
    ids=["paper-a-m60", "paper-b-n9"],
)
@pytest.mark.parametrize("solver", ["apso", "pso", "ga"])
def test_free_sequence_heuristics_find_a_feasible_schedule_where_greedy_does(preset, knobs, solver):
    ci = compile_instance(generate(preset, **knobs))
    assert solve(ci, "greedy").status == "feasible"
    result = solve(ci, solver, FREE, seed=0, params={"population": 30, "iterations": 20})
    assert result.status == "feasible"
    assert verify(result.schedule, ci, FREE).ok


def test_the_key_repair_alone_finds_feasible_schedules_on_a_mid_size_instance():
    ci = compile_instance(generate("paper-a", tasks=40, seed=0))
    params = {"seed_greedy": False, "population": 100}
    assert solve(ci, "ga", FREE, seed=0, params=params).status == "feasible"
    unrepaired = solve(ci, "ga", FREE, seed=0, params={**params, "order_major": False})
    assert unrepaired.status != "feasible"  # interleaved orders: measured, see heuristics.base
