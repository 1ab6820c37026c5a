"""APSO evolutionary state estimation and parameter control (Zhan et al. 2009) on hand values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heuristics.apso import (
    CONVERGENCE,
    EXPLOITATION,
    EXPLORATION,
    JUMPING_OUT,
    adapt_coefficients,
    classify,
    evolutionary_factor,
    inertia,
    mean_distances,
    memberships,
)

S1, S2, S3, S4 = EXPLORATION, EXPLOITATION, CONVERGENCE, JUMPING_OUT


@pytest.mark.parametrize(
    ("f", "expected"),
    [
        (0.0, {S1: 0, S2: 0, S3: 1, S4: 0}),
        (0.05, {S1: 0, S2: 0, S3: 1, S4: 0}),
        (0.25, {S1: 0, S2: 0.5, S3: 0.25, S4: 0}),
        (0.35, {S1: 0, S2: 1, S3: 0, S4: 0}),
        (0.5, {S1: 0.5, S2: 0.5, S3: 0, S4: 0}),
        (0.65, {S1: 1, S2: 0, S3: 0, S4: 0}),
        (0.75, {S1: 0.5, S2: 0, S3: 0, S4: 0.25}),
        (0.85, {S1: 0, S2: 0, S3: 0, S4: 0.75}),
        (1.0, {S1: 0, S2: 0, S3: 0, S4: 1}),
    ],
)
def test_memberships_match_zhans_functions(f: float, expected: dict[int, float]) -> None:
    mu = memberships(f)
    for state, value in expected.items():
        assert mu[state] == pytest.approx(value, abs=1e-12)


@pytest.mark.parametrize(
    ("f", "state"),
    [
        (0.0, S3),
        (0.05, S3),
        (0.15, S3),
        (0.2, S3),
        (0.3, S2),
        (0.35, S2),
        (0.4, S2),
        (0.6, S1),
        (0.65, S1),
        (0.7, S1),
        (0.8, S4),
        (0.85, S4),
        (0.95, S4),
    ],
)
def test_states_outside_overlaps_do_not_depend_on_the_previous_state(f: float, state: int) -> None:
    assert all(classify(f, prev) == state for prev in (S1, S2, S3, S4))


@pytest.mark.parametrize(
    ("f", "by_previous"),
    [
        # S2|S3 overlap: stay, else the one next to the previous state on S1>S2>S3>S4>S1
        (0.25, {S1: S2, S2: S2, S3: S3, S4: S3}),
        # S1|S2 overlap
        (0.5, {S1: S1, S2: S2, S3: S2, S4: S1}),
        (0.45, {S1: S1, S2: S2, S3: S2, S4: S1}),
        # S1|S4 overlap
        (0.75, {S1: S1, S2: S1, S3: S4, S4: S4}),
    ],
)
def test_overlaps_keep_the_previous_state_or_its_neighbour_on_the_cycle(
    f: float, by_previous: dict[int, int]
) -> None:
    for prev, state in by_previous.items():
        assert classify(f, prev) == state


def test_inertia_weight_values_of_eq_21() -> None:
    assert inertia(0.0) == pytest.approx(0.4)
    assert inertia(0.5) == pytest.approx(1 / (1 + 1.5 * math.exp(-1.3)))
    assert inertia(0.5) == pytest.approx(0.709825, abs=1e-6)
    assert inertia(1.0) == pytest.approx(0.89976, abs=1e-5)
    values = [inertia(f) for f in np.linspace(0, 1, 101)]
    assert all(0.4 - 1e-12 <= w <= 0.9 for w in values)
    assert all(a < b for a, b in zip(values, values[1:], strict=False))


@pytest.mark.parametrize(
    ("c", "state", "delta", "expected"),
    [
        ((2.0, 2.0), S1, 0.1, (2.1, 1.9)),
        ((2.0, 2.0), S2, 0.1, (2.05, 1.95)),
        ((2.0, 2.0), S4, 0.06, (1.94, 2.06)),
        # convergence raises both: 2.05 + 2.05 > 4 is rescaled to sum 4
        ((2.0, 2.0), S3, 0.1, (2.0, 2.0)),
        ((1.5, 1.5), S3, 0.1, (1.55, 1.55)),
        # clamping to [1.5, 2.5]
        ((2.45, 1.55), S1, 0.1, (2.5, 1.5)),
        ((1.52, 2.48), S4, 0.08, (1.5, 2.5)),
        # clamp first, then rescale: (2.5, 2.5) -> sum 5 -> (2, 2)
        ((2.5, 2.5), S3, 0.1, (2.0, 2.0)),
        ((2.4, 2.2), S3, 0.1, (4 * 2.45 / 4.7, 4 * 2.25 / 4.7)),
    ],
)
def test_acceleration_coefficients_are_adapted_clamped_and_rescaled(
    c: tuple[float, float], state: int, delta: float, expected: tuple[float, float]
) -> None:
    c1, c2 = adapt_coefficients(c[0], c[1], state, delta)
    assert (c1, c2) == pytest.approx(expected)
    assert 1.5 - 1e-12 <= c1 <= 2.5 and 1.5 - 1e-12 <= c2 <= 2.5
    assert c1 + c2 <= 4.0 + 1e-12


def test_coefficients_never_leave_their_box_under_any_sequence_of_states() -> None:
    rng = np.random.default_rng(7)
    c1, c2 = 2.0, 2.0
    for _ in range(2000):
        c1, c2 = adapt_coefficients(c1, c2, int(rng.integers(1, 5)), rng.uniform(0.05, 0.1))
        assert 1.5 - 1e-9 <= c1 <= 2.5 and 1.5 - 1e-9 <= c2 <= 2.5 and c1 + c2 <= 4 + 1e-9


def test_mean_distances_gram_form_equals_the_direct_formula_of_eq_22() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 6, size=(300, 11))  # > one block of rows
    direct = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(axis=2)).sum(axis=1) / 299
    assert np.allclose(mean_distances(x), direct, atol=1e-9)


def test_evolutionary_factor_on_a_hand_computed_swarm() -> None:
    # 1-D particles at 0, 1, 3: d = (4/2, 3/2, 5/2); best is particle 0 -> f = 0.5
    d = mean_distances(np.array([[0.0], [1.0], [3.0]]))
    assert d == pytest.approx([2.0, 1.5, 2.5])
    assert evolutionary_factor(d, 0) == pytest.approx(0.5)
    assert evolutionary_factor(d, 1) == 0.0 and evolutionary_factor(d, 2) == 1.0
    assert evolutionary_factor(np.full(4, 2.0), 1) == 0.0


def test_a_run_keeps_parameters_in_their_ranges_and_learns_only_when_converging() -> None:
    from easdst.compiled import synthetic
    from heuristics.apso import AdaptiveSwarm, ApsoParams
    from heuristics.base import Context

    ci = synthetic(seed=1, robots=3, tasks=8, battery=0.4)
    params = ApsoParams.parse("apso", {"population": 15})
    ctx = Context(ci, params, np.random.default_rng(4), energy_aware=True, free=False)
    swarm = AdaptiveSwarm(ctx)
    swarm.start(ctx)
    for _ in range(40):
        before = ctx.evaluations
        swarm.step(ctx)
        extra = ctx.evaluations - before - 15
        assert extra == (1 if swarm.states[-1] == CONVERGENCE else 0)
        assert 0.4 - 1e-12 <= swarm.w <= 0.9
        assert 1.5 - 1e-12 <= swarm.c1 <= 2.5 and 1.5 - 1e-12 <= swarm.c2 <= 2.5
        assert swarm.c1 + swarm.c2 <= 4 + 1e-12
    assert CONVERGENCE in swarm.states  # a 3^8 space converges within 40 iterations
