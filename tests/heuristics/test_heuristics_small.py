"""On tiny instances the brute-force decoder-space optimum bounds every heuristic from below,
and GA at paper settings reaches it in most runs (SPEC section 5; the benchmark's ``--small``
mode measures the fractions over 25 runs)."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import CompiledInstance, synthetic
from easdst.result import Variant
from easdst.solvers import solve
from heuristics.base import spawn_seeds
from tests import paths

SMALL_DIR = paths.ROOT / "instances" / "small"
RUNS = 6


def _instances() -> list[CompiledInstance]:
    """The shipped small instances (H1), or synthetic 3-robot, 7-task ones if none exist."""
    files = sorted(SMALL_DIR.glob("*.json"))
    if files:
        from easdst.compile import load_compiled

        return [load_compiled(f) for f in files]
    return [synthetic(seed=s, robots=3, tasks=7, orders=2, battery=0.4) for s in range(4)]


INSTANCES = _instances()


@pytest.fixture(scope="module")
def optima() -> list[int]:
    values = [solve(ci, "brute").objective for ci in INSTANCES]
    assert all(v is not None for v in values), "every small instance has a feasible particle"
    return [int(v) for v in values if v is not None]


@pytest.mark.parametrize("solver", ["apso", "pso", "ga"])
def test_no_heuristic_reports_a_value_below_the_decoder_space_optimum(optima, solver) -> None:
    for ci, opt in zip(INSTANCES, optima, strict=True):
        for seed in spawn_seeds(1, RUNS):
            r = solve(ci, solver, seed=seed)
            assert r.objective is None or r.objective >= opt


def test_eu_heuristics_never_beat_the_eu_decoder_space_optimum() -> None:
    ci = INSTANCES[0]
    opt = solve(ci, "brute", Variant(energy="unaware")).objective
    assert opt is not None
    for solver in ("apso", "pso", "ga"):
        r = solve(ci, solver, Variant(energy="unaware"), seed=0)
        assert r.objective is not None and r.objective >= opt


def test_ga_at_paper_settings_reaches_the_decoder_space_optimum_in_most_runs(optima) -> None:
    hits = [
        solve(ci, "ga", seed=seed).objective == opt
        for ci, opt in zip(INSTANCES, optima, strict=True)
        for seed in spawn_seeds(2, RUNS)
    ]
    assert np.mean(hits) > 0.5
