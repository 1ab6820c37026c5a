"""PSO velocity and position updates (Eq 20, Eq 24) on hand-checked values."""

from __future__ import annotations

import numpy as np
import pytest

from easdst.compiled import synthetic
from heuristics.base import Context
from heuristics.encoding import fold
from heuristics.pso import ParticleSwarm, PsoParams


def _swarm(form: str, v_max: float = 0.2, robots: int = 4) -> tuple[ParticleSwarm, Context]:
    ci = synthetic(seed=0, robots=robots, tasks=5)
    params = PsoParams.parse("pso", {"population": 3, "form": form, "v_max": v_max})
    ctx = Context(ci, params, np.random.default_rng(0), energy_aware=True, free=False)
    swarm = ParticleSwarm(ctx)
    swarm.x = np.array([[0.5, 1.5, 2.5, 3.5, 0.1]] * 3)
    swarm.v = np.zeros_like(swarm.x)
    swarm.pbest = np.array([[1.0, 1.0, 1.0, 1.0, 1.0]] * 3)
    swarm.gbest = np.array([3.0, 3.0, 3.0, 3.0, 3.0])
    return swarm, ctx


@pytest.mark.parametrize("form", ["standard", "printed"])
def test_velocity_follows_eq_20_in_either_form(form: str) -> None:
    swarm, ctx = _swarm(form, v_max=100.0)
    x0, v0 = swarm.x.copy(), np.full_like(swarm.x, 0.25)
    swarm.v = v0.copy()
    replay = np.random.default_rng(0)
    u1, u2 = replay.random(x0.shape), replay.random(x0.shape)
    swarm.move(ctx)
    first = (swarm.gbest - x0) if form == "printed" else (swarm.pbest - x0)
    expected_v = 0.9 * v0 + 2.0 * u1 * first + 2.0 * u2 * (swarm.gbest - x0)
    assert np.allclose(swarm.v, expected_v)
    assert np.allclose(swarm.x, fold(x0 + expected_v, 4.0))


def test_velocity_is_clamped_to_v_max_times_the_range() -> None:
    swarm, ctx = _swarm("standard", v_max=0.2)
    swarm.v = np.full_like(swarm.x, 50.0)
    swarm.move(ctx)
    assert np.abs(swarm.v).max() <= 0.2 * 4 + 1e-12


def test_positions_always_stay_in_the_box() -> None:
    swarm, ctx = _swarm("printed", v_max=5.0)
    for _ in range(50):
        swarm.move(ctx)
        assert swarm.x.min() >= 0.0 and swarm.x.max() <= 4.0


def test_personal_bests_never_get_worse_over_a_run() -> None:
    ci = synthetic(seed=2, robots=3, tasks=8, battery=0.4)
    params = PsoParams.parse("pso", {"population": 12})
    ctx = Context(ci, params, np.random.default_rng(1), energy_aware=True, free=True)
    swarm = ParticleSwarm(ctx)
    swarm.start(ctx)
    before = swarm.pbest_value.copy()
    for _ in range(10):
        swarm.step(ctx)
        assert (swarm.pbest_value <= before).all()
        assert swarm.gbest_value == swarm.pbest_value.min()
        before = swarm.pbest_value.copy()
