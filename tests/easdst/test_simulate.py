"""Execution simulator: deterministic replay equals the decoder; noise behaves as documented."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import synthetic
from easdst.decoder import execute_eu
from easdst.decoder.plain import decode
from easdst.errors import EasdstError
from easdst.result import Variant
from easdst.simulate import Noise, execute, replay_plan, simulate
from easdst.solvers import solve
from easdst.verify import verify


def _events(schedule):
    return [[e.to_dict() for e in rs.events] for rs in schedule.robots]


@pytest.mark.parametrize("seed", range(8))
def test_deterministic_replay_of_an_ea_plan_equals_the_decoder(seed):
    ci = synthetic(seed, robots=3, tasks=10, orders=3, chargers=2, capacity=1, deadline_slack=30)
    rng = np.random.default_rng(seed)
    for _ in range(10):
        d = decode(ci, rng.integers(0, 3, 10))
        if not d.feasible:
            continue
        run = replay_plan(ci, d.schedule)
        assert run.completed and run.failures == 0
        assert _events(run.schedule) == _events(d.schedule)
        assert run.makespan == d.makespan


@pytest.mark.parametrize("seed", range(4))
def test_deterministic_replay_of_an_eu_plan_equals_execute_eu(seed):
    ci = synthetic(seed, robots=3, tasks=10, orders=3, deadline_slack=30, battery=0.3)
    particle = np.random.default_rng(seed).integers(0, 3, 10)
    plan = decode(ci, particle, energy_aware=False)
    run = execute(ci, plan.schedule, Variant(energy="unaware"))
    ref = execute_eu(ci, particle)
    assert _events(run.schedule) == _events(ref.schedule)
    assert (run.makespan, run.failures) == (ref.makespan, ref.failures)


def test_eu_execution_with_ample_battery_equals_the_eu_decoder():
    ci = synthetic(3, robots=2, tasks=8, deadline_slack=30)
    big = ci.replace(e_max=ci.e_max * 100, e0=ci.e_max * 100)
    particle = np.array([0, 1] * 4)
    plan = decode(big, particle, energy_aware=False)
    run = execute(big, plan.schedule, Variant(energy="unaware"))
    assert _events(run.schedule) == _events(plan.schedule)


def test_noisy_replay_still_follows_the_plan_and_keeps_the_charger_capacity():
    ci = synthetic(2, robots=3, tasks=12, orders=3, chargers=1, capacity=1, deadline_slack=30)
    result = solve(ci, "greedy")
    rng = np.random.default_rng(5)
    planned = [rs.tasks() for rs in result.schedule.robots]
    for _ in range(20):
        run = execute(ci, result.schedule, result.variant, Noise(), rng)
        done = [rs.tasks() for rs in run.schedule.robots]
        assert all(p[: len(d)] == d for p, d in zip(planned, done, strict=True))
        broken = verify(run.schedule, ci).rules()
        assert not {"capacity", "contiguity", "duration", "sequence"} & broken


def test_monte_carlo_reports_success_and_prediction_errors():
    ci = synthetic(2, robots=3, tasks=12, orders=3, chargers=1, capacity=1, deadline_slack=30)
    result = solve(ci, "greedy")
    quiet = simulate(ci, result, trials=3, noise=None)
    assert quiet.success_rate == 1.0 and quiet.depletions == 0
    assert all(v == (0.0, 0.0) for v in quiet.time_error.values())
    noisy = simulate(ci, result, trials=30, noise=Noise(), seed=1)
    assert noisy.trials == 30
    assert "3 robots" in noisy.columns and noisy.columns[0] == "robot 0"
    mean_time, _ = noisy.time_error["3 robots"]
    mean_energy, _ = noisy.energy_error["3 robots"]
    assert 0.0 < mean_time < 30.0 and 0.0 < mean_energy < 30.0
    assert len(noisy.table()) == 4
    again = simulate(ci, result, trials=30, noise=Noise(), seed=1)
    assert again == noisy


def test_simulate_refuses_a_solution_without_schedule():
    ci = synthetic(0)
    heavy = ci.replace(task_energy=ci.task_energy * 1000)
    with pytest.raises(EasdstError):
        simulate(heavy, solve(heavy, "greedy"), trials=2)
