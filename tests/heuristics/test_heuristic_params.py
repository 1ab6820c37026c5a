"""The heuristics' params models (issue 32): the names and defaults of before, ranges checked
once, and each heuristic's own keys in ``extra``."""

from __future__ import annotations

import pytest

from easdst.errors import SolverError
from heuristics.apso import ApsoParams
from heuristics.base import HeuristicParams
from heuristics.brute import BruteParams
from heuristics.ga import GaParams
from heuristics.greedy import GreedyParams
from heuristics.ig import IgParams
from heuristics.pso import PsoParams

COMMON = {
    "population": 100,
    "iterations": 100,
    "stall": 15,
    "safety_factor": 1.0,
    "seed_greedy": False,
    "wait_repair": False,
    "order_major": True,
}


def _defaults(model) -> dict:
    return {name: field.default for name, field in model.model_fields.items()}


@pytest.mark.parametrize(
    ("model", "own"),
    [
        (ApsoParams, {"form": "standard", "c1": 2.0, "c2": 2.0, "v_max": 0.2,
                      "sigma_max": 1.0, "sigma_min": 0.1}),
        (PsoParams, {"form": "standard", "w": 0.9, "c1": 2.0, "c2": 2.0, "v_max": 0.2}),
        (GaParams, {"mutation": 0.1, "crossover": "one-point", "crossover_rate": 0.9,
                    "tournament": 2, "elite": 1, "paper_ga": False, "distinct": True}),
    ],
)  # fmt: skip
def test_population_heuristics_keep_the_names_and_defaults_of_before(model, own) -> None:
    assert _defaults(model) == {**COMMON, **own}
    assert list(model.parse("x", {}).extra) == list(own)  # in the order stats record them


def test_ig_greedy_and_brute_keep_the_names_and_defaults_of_before() -> None:
    assert _defaults(IgParams) == {
        "iterations": 0,
        "evaluations": 0,
        "ruin_min": 2,
        "ruin_max": 6,
        "acceptance": "constant",
        "temperature": 0.5,
        "late_length": 50,
        "ls_rounds": 50,
        "wait_repair": True,
        "charge_rule": "dp",
        "safety_factor": 1.0,
    }
    assert _defaults(GreedyParams) == {"safety_factor": 1.0}
    assert _defaults(BruteParams) == {"safety_factor": 1.0, "wait_repair": False}


@pytest.mark.parametrize(
    ("model", "params", "key"),
    [
        (HeuristicParams, {"population": 1}, "population"),
        (HeuristicParams, {"iterations": 0}, "iterations"),
        (HeuristicParams, {"stall": -1}, "stall"),
        (HeuristicParams, {"safety_factor": 0}, "safety_factor"),
        (HeuristicParams, {"safety_factor": float("nan")}, "safety_factor"),
        (PsoParams, {"v_max": 0}, "v_max"),
        (PsoParams, {"form": "sideways"}, "form"),
        (GaParams, {"elite": 10, "population": 10}, "elite"),
        (GaParams, {"crossover": "two-point"}, "crossover"),
        (GaParams, {"crossover_rate": 1.5}, "crossover_rate"),
        (IgParams, {"ruin_min": 5, "ruin_max": 3}, "ruin_min"),
        (IgParams, {"temperature": float("nan")}, "temperature"),
        (IgParams, {"late_length": 0}, "late_length"),
        (IgParams, {"ls_rounds": -1}, "ls_rounds"),
        (IgParams, {"evaluations": "1e3"}, "evaluations"),
    ],
)
def test_values_out_of_range_are_refused_naming_the_key(model, params, key) -> None:
    with pytest.raises(SolverError) as info:
        model.parse("h", params)
    assert info.value.field == f"params.{key}"


def test_the_paper_ga_may_keep_elite_at_population_since_it_has_no_elitism() -> None:
    assert GaParams.parse("ga", {"paper_ga": True, "elite": 10, "population": 10}).elite == 10
