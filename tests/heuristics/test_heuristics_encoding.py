"""Eq 24 discretisation: fold into [0, N] and equal-width robot bins (heuristics.encoding)."""

from __future__ import annotations

import numpy as np

from heuristics.encoding import (
    fold,
    particles_of,
    random_genomes,
    random_particles,
    robots_of,
    split_particles,
)


def test_fold_is_identity_inside_the_box_and_reflects_outside() -> None:
    n = 6.0
    inside = np.array([0.0, 0.5, 2.25, 5.999, 6.0])
    assert np.allclose(fold(inside, n), inside)
    # absolute value at 0 (the printed Eq 24), mirror at N, period 2N
    assert np.allclose(
        fold(np.array([-0.5, -2.25, 6.5, 11.0, 12.5, -13.0]), n), [0.5, 2.25, 5.5, 1.0, 0.5, 1.0]
    )


def test_robot_ids_stay_in_range_even_at_the_upper_end() -> None:
    n = 4
    ids = robots_of(fold(np.array([0.0, 3.9999, 4.0, -4.0, 8.0, 1e9 + 0.3]), n), n)
    assert ids.min() >= 0 and ids.max() <= n - 1
    assert ids[2] == n - 1 and ids[3] == n - 1


def test_every_robot_gets_an_equal_share_of_a_uniform_grid_over_whole_periods() -> None:
    # A fine uniform grid over [-3N, 3N) folded and binned: each robot gets exactly 1/N.
    n = 6
    grid = (np.arange(-3 * n * 1000, 3 * n * 1000) + 0.5) / 1000
    counts = np.bincount(robots_of(fold(grid, n), n), minlength=n)
    assert (counts == counts[0]).all()


def test_uniform_initial_positions_give_each_robot_probability_one_over_n() -> None:
    n, m = 6, 50
    x = random_particles(np.random.default_rng(1), 4000, m, n, free=False)
    share = np.bincount(robots_of(x, n).ravel(), minlength=n) / x.size
    assert np.allclose(share, 1 / n, atol=0.005)


def test_rounding_would_halve_the_end_bins_but_floor_does_not() -> None:
    # The reason for the floor rule (notes/metaheuristics.md 1.5): round(|x|) on [0, N) gives
    # robots 0 and N half-width bins; floor gives N equal bins.
    n = 4
    x = (np.arange(n * 10000) + 0.5) / 10000
    rounded = np.bincount(np.round(x).astype(int), minlength=n + 1)
    floored = np.bincount(robots_of(x, n), minlength=n)
    assert rounded[0] * 2 == rounded[1]
    assert (floored == floored[0]).all()


def test_split_particles_gives_assignment_and_keys_for_free_sequence() -> None:
    rng = np.random.default_rng(0)
    x = random_particles(rng, 5, 7, 3, free=True)
    assign, priority = split_particles(x, 7, 3, free=True)
    assert assign.shape == (5, 7) and priority is not None and priority.shape == (5, 7)
    assert split_particles(x[:, :7], 7, 3, free=False)[1] is None


def test_particles_of_decodes_back_to_the_same_assignment_and_task_order() -> None:
    rng = np.random.default_rng(3)
    assign, keys = random_genomes(rng, 4, 9, 5, free=True)
    assert keys is not None
    x = particles_of(assign, keys, 5, rng)
    back, pri = split_particles(x, 9, 5, free=True)
    assert (back == assign).all()
    assert pri is not None
    assert (np.argsort(pri, axis=1) == np.argsort(keys, axis=1)).all()
