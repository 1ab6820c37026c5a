"""GA operators: binary tournament, one-point and uniform crossover, mutation rate, elitism."""

from __future__ import annotations

import numpy as np

from easdst.compiled import synthetic
from heuristics.base import Context
from heuristics.ga import GaParams, Genetic


def _ga(**params) -> tuple[Genetic, Context]:
    ci = synthetic(seed=3, robots=6, tasks=12, battery=0.4)
    p = GaParams.parse("ga", {"population": 40, **params})
    ctx = Context(ci, p, np.random.default_rng(5), energy_aware=True, free=False)
    return Genetic(ctx), ctx


def test_binary_tournament_returns_the_fitter_of_the_two_entrants() -> None:
    ga, ctx = _ga()
    ga.value = np.arange(40, dtype=float)[::-1]  # individual 39 is the best
    replay = np.random.default_rng(9)
    entrants = replay.integers(0, 40, size=(200, 2))
    chosen = ga.select(np.random.default_rng(9), 200)
    assert (chosen == entrants.max(axis=1)).all()


def test_one_point_children_are_a_head_and_a_tail_of_their_parents() -> None:
    ga, ctx = _ga(crossover="one-point", crossover_rate=1.0)
    ga.start(ctx)
    kids, _ = ga.mate(np.random.default_rng(0), np.array([0, 1, 2, 3]))
    cuts = np.random.default_rng(0).integers(1, 12, size=2)  # the draws mate() made
    for k, (a, b) in enumerate([(0, 1), (2, 3)]):
        cut = cuts[k]
        pa, pb = ga.assign[a], ga.assign[b]
        assert (kids[k] == np.concatenate([pa[:cut], pb[cut:]])).all()
        assert (kids[2 + k] == np.concatenate([pb[:cut], pa[cut:]])).all()


def test_uniform_children_take_each_gene_from_one_parent_and_complement() -> None:
    ga, ctx = _ga(crossover="uniform", crossover_rate=1.0)
    ga.start(ctx)
    kids, _ = ga.mate(np.random.default_rng(1), np.arange(40))
    a, b = ga.assign[0::2], ga.assign[1::2]
    first, second = kids[:20], kids[20:]
    from_a = first == a
    assert ((first == a) | (first == b)).all()
    assert (second[from_a & (a != b)] == b[from_a & (a != b)]).all()


def test_mutation_resets_about_one_gene_in_ten() -> None:
    ga, ctx = _ga()
    genes = np.zeros((2000, 12), dtype=np.int64)
    ga.mutate(ctx, genes, None)
    changed = (genes != 0).mean()
    assert abs(changed - 0.1 * 5 / 6) < 0.01  # reset to a uniform robot: 1/6 lands on 0 again


def test_elitism_never_loses_the_population_best() -> None:
    ga, ctx = _ga()
    best = ga.start(ctx).min()
    for _ in range(15):
        value = ga.step(ctx)
        assert value.min() <= best
        best = value.min()


def test_paper_ga_has_no_elitism_and_draws_parents_uniformly() -> None:
    ga, ctx = _ga(paper_ga=True)
    assert ga.elite == 0 and ga.crossover == "one-point" and not ga.distinct
    ga.value = np.arange(40, dtype=float)
    chosen = ga.select(np.random.default_rng(0), 4000)
    assert np.bincount(chosen, minlength=40).min() > 50  # worst individuals picked as often


def test_distinct_rule_removes_clones_of_the_elite_and_of_each_other() -> None:
    ga, ctx = _ga()
    elites = np.zeros((1, 12), dtype=np.int64)
    children = np.zeros((30, 12), dtype=np.int64)
    ga.make_distinct(ctx, children, elites)
    rows = np.concatenate([elites, children])
    assert len(np.unique(rows, axis=0)) == len(rows)
