"""Brute force over the decoder space: finishes on small instances, verifies, is a lower bound
for every particle, and refuses what it cannot do."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.decoder.batch import evaluate
from easdst.decoder.results import NO_SOLUTION
from easdst.errors import SolverError
from easdst.result import Variant
from easdst.solvers import solve
from easdst.verify import verify
from heuristics.brute import particles


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("energy", ["aware", "unaware"])
def test_brute_force_finishes_and_passes_verify(seed, energy):
    ci = synthetic(seed, robots=3, tasks=7, orders=2, chargers=1, capacity=1, deadline_slack=20)
    variant = Variant(energy=energy)
    result = solve(ci, "brute", variant)
    assert result.status == "feasible" and result.stats["decoder_space_optimal"]
    assert verify(result.schedule, ci, variant).ok
    every = evaluate(ci, particles(3, 7, 0, 3**7), energy_aware=energy == "aware")
    assert result.objective == every.makespan[every.feasible].min()


def test_brute_force_is_no_worse_than_greedy():
    ci = synthetic(11, robots=2, tasks=9, orders=3, chargers=1, deadline_slack=20)
    assert solve(ci, "brute").objective <= solve(ci, "greedy").objective


def test_particles_enumerates_every_assignment_once():
    all_ = particles(3, 4, 0, 81)
    assert len({tuple(p) for p in all_}) == 81
    assert np.array_equal(particles(3, 4, 40, 5), all_[40:45])


def test_brute_force_refuses_large_instances_and_free_sequence():
    big = synthetic(0, robots=6, tasks=12)
    with pytest.raises(SolverError, match="limit"):
        solve(big, "brute")
    with pytest.raises(SolverError, match="sequence"):
        solve(synthetic(0), "brute", Variant(sequence="free"))


def test_brute_force_stops_at_its_time_limit():
    ci = synthetic(0, robots=4, tasks=11, deadline_slack=20)
    result = solve(ci, "brute", time_limit=0.0)
    assert result.status == "feasible" and result.stop_reason == "time"
    assert result.evaluations < 4**11


def test_brute_force_on_a_small_warehouse_instance_passes_verify():
    from easdst.compile import compile_instance
    from easdst.generate import generate

    ci = compile_instance(generate("random", robots=2, tasks=7, seed=1))
    result = solve(ci, "brute")
    if result.status == "feasible":
        assert verify(result.schedule, ci).ok
        assert result.objective <= solve(ci, "greedy").objective or not solve(ci, "greedy").feasible
    else:
        assert result.status == NO_SOLUTION and result.evaluations == 2**7
