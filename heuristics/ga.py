"""Genetic algorithm (GA) on the robot-per-task genome (Fig 4; SPEC section 8).

Default GA (what the benchmark uses), one generation per iteration:

* **Selection**: binary tournament (``tournament = 2``): draw two individuals uniformly with
  replacement, keep the fitter (the first drawn on a tie).
* **Crossover**: one-point (``crossover = "one-point"``: a cut drawn uniformly in 1..M-1,
  head of one parent and tail of the other; tasks are in global order, so a cut keeps runs of
  consecutive tasks, i.e. orders, together; ``"uniform"`` takes each gene from either parent
  with probability 1/2), applied to a pair with probability ``crossover_rate = 0.9``, else the
  parents are copied. Two complementary children per pair. With ``sequence=free`` the random
  key of a task travels with its robot gene (same cut or mask).
* **Mutation**: each robot gene is reset to a uniformly drawn robot (possibly the same) with
  probability ``mutation = 0.1`` (paper); each key, independently, is redrawn from ``U[0, 1)``
  with the same probability.
* **Distinct children** (``distinct = True``): a child that repeats an elite or an earlier
  child of the same generation gets one gene moved to another robot (up to three rounds), so
  the evaluations of a converged population are not spent on clones.
* **Elitism**: the ``elite = 1`` best individual is copied unchanged into the next generation
  (not re-evaluated); the other S - 1 places are children.

Why these choices: at paper settings (S = 100, stall 15) on 16 synthetic 3-robot instances
with 7 or 8 tasks (25 runs each), the fraction of runs reaching the brute-force decoder-space
optimum averaged 0.62 for uniform crossover without the distinct rule, 0.63 uniform with it,
and 0.69 one-point with it.

``paper_ga = True`` reproduces the study's code instead (notes/seed-code.md section 1.4):
parents drawn uniformly at random (no tournament), one-point crossover always, the same 0.1
mutation, full generational replacement with **no elitism** (the best so far is still kept as
the result).
"""

from __future__ import annotations

from typing import Any, Literal, Self

import numpy as np
from pydantic import Field, model_validator

from easdst.compiled import CompiledInstance
from easdst.params import ParamError
from easdst.result import Result
from heuristics import base
from heuristics.encoding import random_genomes


class GaParams(base.HeuristicParams):
    """The GA's settings (module docstring), besides the common ones."""

    mutation: float = Field(0.1, ge=0, le=1)
    """Probability that a gene (and, independently, a key) is redrawn (paper: 0.1)."""
    crossover: Literal["one-point", "uniform"] = "one-point"
    """Crossover of a pair: one cut (``one-point``) or each gene from either parent."""
    crossover_rate: float = Field(0.9, ge=0, le=1)
    """Probability that a pair is crossed (else the parents are copied)."""
    tournament: int = Field(2, ge=1)
    """Tournament size of the selection."""
    elite: int = Field(1, ge=0)
    """Best individuals copied unchanged into the next generation (``< population``)."""
    paper_ga: bool = False
    """The study's code instead: uniform parents, one-point crossover always, no elitism."""
    distinct: bool = True
    """A child that repeats an elite or an earlier child gets one gene moved."""

    @model_validator(mode="after")
    def _elite_below_population(self) -> Self:
        if not self.paper_ga and self.elite >= self.population:
            raise ParamError("elite", f"must be below population ({self.population})")
        return self


class Genetic:
    """Generational GA over ``assign[S, M]`` (and ``keys[S, M]`` when the sequence is free)."""

    def __init__(self, ctx: base.Context) -> None:
        extra = ctx.params.extra
        self.paper = bool(extra["paper_ga"])
        self.mutation = float(extra["mutation"])
        self.crossover = "one-point" if self.paper else str(extra["crossover"])
        self.crossover_rate = 1.0 if self.paper else float(extra["crossover_rate"])
        self.tournament = int(extra["tournament"])
        self.elite = 0 if self.paper else int(extra["elite"])
        self.distinct = bool(extra["distinct"]) and not self.paper
        self.assign = np.empty((0, 0), dtype=np.int64)
        self.keys: np.ndarray | None = None
        self.value = np.empty(0)

    def start(self, ctx: base.Context) -> np.ndarray:
        s = ctx.params.population
        self.assign, self.keys = random_genomes(ctx.rng, s, ctx.n_tasks, ctx.n_robots, ctx.free)
        for i, (assign, priority) in enumerate(ctx.seeds):
            self.assign[i] = assign
            if self.keys is not None and priority is not None:
                self.keys[i] = priority
        self.value = ctx.evaluate(self.assign, self.keys)
        return self.value

    def step(self, ctx: base.Context) -> np.ndarray:
        s = ctx.params.population
        n_children = s - self.elite
        parents = self.select(ctx.rng, n_children + n_children % 2)
        child_assign, child_keys = self.mate(ctx.rng, parents)
        child_assign, child_keys = child_assign[:n_children], _head(child_keys, n_children)
        self.mutate(ctx, child_assign, child_keys)
        if self.distinct:
            elites = self.assign[np.argsort(self.value, kind="stable")[: self.elite]]
            self.make_distinct(ctx, child_assign, elites)
        child_value = ctx.evaluate(child_assign, child_keys)
        elites = np.argsort(self.value, kind="stable")[: self.elite]
        self.assign = np.concatenate([self.assign[elites], child_assign])
        if self.keys is not None and child_keys is not None:
            self.keys = np.concatenate([self.keys[elites], child_keys])
        self.value = np.concatenate([self.value[elites], child_value])
        return self.value

    def select(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """Indices of ``count`` parents: tournaments, or uniform draws in paper mode."""
        s = len(self.value)
        if self.paper:
            return rng.integers(0, s, size=count)
        entrants = rng.integers(0, s, size=(count, self.tournament))
        winner = np.argmin(self.value[entrants], axis=1)
        return entrants[np.arange(count), winner]

    def mate(
        self, rng: np.random.Generator, parents: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Two children per consecutive pair of parents (uniform or one-point crossover)."""
        a, b = parents[0::2], parents[1::2]
        pairs, m = len(a), self.assign.shape[1]
        if self.crossover == "uniform":
            take_a = rng.random((pairs, m)) < 0.5
        else:
            cut = rng.integers(1, max(m, 2), size=pairs)
            take_a = np.arange(m)[None, :] < cut[:, None]
        take_a |= (rng.random(pairs) >= self.crossover_rate)[:, None]
        children = _cross(self.assign, a, b, take_a)
        keys = _cross(self.keys, a, b, take_a) if self.keys is not None else None
        return children, keys

    def mutate(self, ctx: base.Context, assign: np.ndarray, keys: np.ndarray | None) -> None:
        """Random-reset mutation, in place: each gene with probability ``mutation``."""
        hit = ctx.rng.random(assign.shape) < self.mutation
        assign[hit] = ctx.rng.integers(0, ctx.n_robots, size=int(hit.sum()))
        if keys is not None:
            hit_key = ctx.rng.random(keys.shape) < self.mutation
            keys[hit_key] = ctx.rng.random(int(hit_key.sum()))

    def make_distinct(self, ctx: base.Context, children: np.ndarray, elites: np.ndarray) -> None:
        """Force one gene to change in every child that repeats an elite or an earlier child."""
        for _ in range(3):
            rows = np.concatenate([elites, children])
            _, first = np.unique(rows, axis=0, return_index=True)
            repeat = np.ones(len(rows), dtype=bool)
            repeat[first] = False
            repeat = repeat[len(elites) :]
            k = int(repeat.sum())
            if k == 0:
                return
            idx = np.flatnonzero(repeat)
            gene = ctx.rng.integers(0, children.shape[1], size=k)
            shift = ctx.rng.integers(1, max(ctx.n_robots, 2), size=k)
            children[idx, gene] = (children[idx, gene] + shift) % ctx.n_robots


def _cross(genes: np.ndarray, a: np.ndarray, b: np.ndarray, take_a: np.ndarray) -> np.ndarray:
    first = np.where(take_a, genes[a], genes[b])
    second = np.where(take_a, genes[b], genes[a])
    return np.concatenate([first, second])


def _head(keys: np.ndarray | None, n: int) -> np.ndarray | None:
    return None if keys is None else keys[:n]


def solve(compiled: CompiledInstance, options: Any) -> Result:
    """Registry entry ``ga`` (see :func:`heuristics.base.run`)."""
    return base.run(compiled, options, "ga", Genetic, GaParams)
