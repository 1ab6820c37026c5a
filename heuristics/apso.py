"""Adaptive PSO (APSO) of Zhan, Zhang, Li and Chung (IEEE TSMC-B 39(6), 2009), as the source
uses it (Eq 20-24, Fig 3 and 5; SPEC section 8; notes/metaheuristics.md section 1).

Each iteration, before the move of plain PSO (:mod:`heuristics.pso`, whose swarm this module
reuses):

1. **Evolutionary state estimation.** Mean distance of each particle to all others (Eq 22),
   on the continuous positions, ``d_i = 1/(S-1) sum_j ||x_i - x_j||``; evolutionary factor
   ``f = (d_g - d_min) / (d_max - d_min)`` (Eq 23; ``f = 0`` when all ``d_i`` are equal).
   ``d_g`` is the ``d_i`` of the particle whose personal best is the global best (the first
   such particle). Distances use the Gram form ``||a||^2 + ||b||^2 - 2 a.b`` over the pairs
   i < j in a serial Numba loop: ``O(S D)`` memory (no S x S matrix), about 20 ms at S = 1000,
   D = 80. (A blocked NumPy Gram product was as fast with one BLAS thread but up to 10x slower
   with a multi-threaded OpenBLAS on a shared 2-core machine, so BLAS is avoided.)
2. **Fuzzy classification** into S1 exploration, S2 exploitation, S3 convergence,
   S4 jumping-out with Zhan's membership functions (:func:`memberships`). **Tie rule** for the
   overlapping bands (S2|S3 on (0.2, 0.3), S1|S2 on (0.4, 0.6), S1|S4 on (0.7, 0.8)): keep the
   previous state if it is one of the two; otherwise take the one of the two that is next to the
   previous state on the cycle S1 -> S2 -> S3 -> S4 -> S1 (on a 4-cycle exactly one of two
   adjacent states is). The first previous state is S1. This is the rule table of the
   [KS] implementation in the notes, stated as one rule.
3. **Parameter control.** ``W = 1 / (1 + 1.5 exp(-2.6 f))`` (Eq 21); with one
   ``delta ~ U[0.05, 0.1]`` per iteration: S1 ``c1 += delta, c2 -= delta``; S2
   ``c1 += delta/2, c2 -= delta/2``; S3 ``c1 += delta/2, c2 += delta/2``; S4
   ``c1 -= delta, c2 += delta``. Then each is clamped to ``[1.5, 2.5]``, and if
   ``c1 + c2 > 4`` both are scaled by ``4 / (c1 + c2)``. Start: ``c1 = c2 = 2``.
4. **Elitist learning** (S3 only): copy gbest, move one random dimension d by
   ``N * Normal(0, sigma)`` (N = range of the box), fold back into ``[0, N]``, evaluate it
   (one evaluation). ``sigma`` falls linearly from 1.0 to 0.1 over the iteration budget. If it
   beats gbest it becomes gbest (and the personal best of gbest's particle); otherwise it
   replaces the worst particle of the current swarm.

Velocity form as in PSO: ``form="standard"`` (personal and global best, Zhan's APSO; the
default, used by the benchmark) or ``form="printed"`` (Eq 20 as printed, both terms toward
gbest).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from pydantic import Field

from easdst.compiled import CompiledInstance
from easdst.result import Result
from heuristics import base
from heuristics.encoding import fold
from heuristics.pso import Form, ParticleSwarm

EXPLORATION, EXPLOITATION, CONVERGENCE, JUMPING_OUT = 1, 2, 3, 4
STATE_NAMES = {1: "exploration", 2: "exploitation", 3: "convergence", 4: "jumping-out"}


class ApsoParams(base.HeuristicParams):
    """APSO's settings (module docstring), besides the common ones (W adapts: no ``w``)."""

    form: Form = "standard"
    """Velocity update, as in PSO: ``standard`` or ``printed`` (Eq 20)."""
    c1: float = Field(2.0, ge=0)
    """Start value of the acceleration toward the personal best (adapted each iteration)."""
    c2: float = Field(2.0, ge=0)
    """Start value of the acceleration toward the global best (adapted each iteration)."""
    v_max: float = Field(0.2, gt=0)
    """Velocity clamp as a share of the range: ``|V| <= v_max * N``."""
    sigma_max: float = Field(1.0, ge=0)
    """Elitist learning: the perturbation's sigma at the first iteration."""
    sigma_min: float = Field(0.1, ge=0)
    """Elitist learning: the perturbation's sigma at the end of the iteration budget."""


C_MIN, C_MAX, C_SUM_MAX = 1.5, 2.5, 4.0
_EPS = 1e-12


def mean_distances(x: np.ndarray) -> np.ndarray:
    """Eq 22: mean Euclidean distance of each row of ``x[S, D]`` to all other rows."""
    return _mean_distances(np.ascontiguousarray(x, dtype=np.float64))


@njit(cache=True, fastmath=True)
def _mean_distances(x: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    # Gram form ||a||^2 + ||b||^2 - 2 a.b over the pairs i < j; O(S D) memory, no S x S matrix.
    s, d = x.shape
    sq = np.zeros(s)
    for i in range(s):
        for k in range(d):
            sq[i] += x[i, k] * x[i, k]
    total = np.zeros(s)
    for i in range(s):
        for j in range(i + 1, s):
            dot = 0.0
            for k in range(d):
                dot += x[i, k] * x[j, k]
            d2 = sq[i] + sq[j] - 2.0 * dot
            dist = np.sqrt(d2) if d2 > 0.0 else 0.0
            total[i] += dist
            total[j] += dist
    return total / max(s - 1, 1)


def evolutionary_factor(distances: np.ndarray, best_index: int) -> float:
    """Eq 23: ``f = (d_g - d_min) / (d_max - d_min)`` in [0, 1] (0 if all equal)."""
    d_min, d_max = float(distances.min()), float(distances.max())
    if d_max - d_min <= _EPS * max(1.0, d_max):
        return 0.0
    return float(np.clip((distances[best_index] - d_min) / (d_max - d_min), 0.0, 1.0))


def memberships(f: float) -> dict[int, float]:
    """Zhan's fuzzy memberships mu_S1..mu_S4 of the evolutionary factor ``f``."""
    if f <= 0.4:
        s1 = 0.0
    elif f <= 0.6:
        s1 = 5 * f - 2
    elif f <= 0.7:
        s1 = 1.0
    elif f <= 0.8:
        s1 = -10 * f + 8
    else:
        s1 = 0.0
    if f <= 0.2:
        s2 = 0.0
    elif f <= 0.3:
        s2 = 10 * f - 2
    elif f <= 0.4:
        s2 = 1.0
    elif f <= 0.6:
        s2 = -5 * f + 3
    else:
        s2 = 0.0
    s3 = 1.0 if f <= 0.1 else (-5 * f + 1.5 if f <= 0.3 else 0.0)
    s4 = 0.0 if f <= 0.7 else (5 * f - 3.5 if f <= 0.9 else 1.0)
    return {EXPLORATION: s1, EXPLOITATION: s2, CONVERGENCE: s3, JUMPING_OUT: s4}


def classify(f: float, previous: int) -> int:
    """Evolutionary state for ``f`` given the previous state (tie rule: module docstring)."""
    mu = memberships(f)
    candidates = [s for s in (1, 2, 3, 4) if mu[s] > _EPS]
    if len(candidates) == 1:
        return candidates[0]
    if previous in candidates:
        return previous
    neighbours = {previous % 4 + 1, (previous - 2) % 4 + 1}
    adjacent = [s for s in candidates if s in neighbours]
    if len(adjacent) == 1:
        return adjacent[0]
    return max(candidates, key=lambda s: (mu[s], -s))


def inertia(f: float) -> float:
    """Eq 21: ``W(f) = 1 / (1 + 1.5 exp(-2.6 f))``, in [0.4, 0.9] for f in [0, 1]."""
    return 1.0 / (1.0 + 1.5 * float(np.exp(-2.6 * f)))


def adapt_coefficients(c1: float, c2: float, state: int, delta: float) -> tuple[float, float]:
    """Zhan's acceleration-coefficient strategy for ``state``, clamped and rescaled."""
    step = {
        EXPLORATION: (delta, -delta),
        EXPLOITATION: (0.5 * delta, -0.5 * delta),
        CONVERGENCE: (0.5 * delta, 0.5 * delta),
        JUMPING_OUT: (-delta, delta),
    }[state]
    c1 = min(C_MAX, max(C_MIN, c1 + step[0]))
    c2 = min(C_MAX, max(C_MIN, c2 + step[1]))
    total = c1 + c2
    if total > C_SUM_MAX:
        c1, c2 = C_SUM_MAX * c1 / total, C_SUM_MAX * c2 / total
    return c1, c2


class AdaptiveSwarm(ParticleSwarm):
    """PSO swarm with evolutionary state estimation and elitist learning (Zhan et al.)."""

    def __init__(self, ctx: base.Context) -> None:
        super().__init__(ctx)
        self.state = EXPLORATION
        self.sigma_max = float(ctx.params.extra["sigma_max"])
        self.sigma_min = float(ctx.params.extra["sigma_min"])
        self.states: list[int] = []

    def extra_stats(self) -> dict[str, Any]:
        """State counts and final coefficients, for ``result.stats``."""
        counts = {STATE_NAMES[s]: self.states.count(s) for s in (1, 2, 3, 4)}
        return {"apso_states": counts, "final_c1": self.c1, "final_c2": self.c2, "final_w": self.w}

    def adapt(self, ctx: base.Context) -> None:
        best_index = int(np.argmin(self.pbest_value))
        f = evolutionary_factor(mean_distances(self.x), best_index)
        self.state = classify(f, self.state)
        self.states.append(self.state)
        self.w = inertia(f)
        delta = float(ctx.rng.uniform(0.05, 0.1))
        self.c1, self.c2 = adapt_coefficients(self.c1, self.c2, self.state, delta)
        if self.state == CONVERGENCE:
            self.elitist_learning(ctx, best_index)

    def elitist_learning(self, ctx: base.Context, best_index: int) -> None:
        """Perturb one dimension of gbest; keep it as gbest or replace the worst particle."""
        sigma = self.sigma_max - (self.sigma_max - self.sigma_min) * ctx.progress()
        trial = self.gbest.copy()
        d = int(ctx.rng.integers(trial.size))
        trial[d] = fold(np.asarray(trial[d] + self.upper * ctx.rng.normal(0.0, sigma)), self.upper)
        value = float(self.evaluate(ctx, trial[None, :])[0])
        if value < self.gbest_value:
            self.gbest, self.gbest_value = trial, value
            self.pbest[best_index] = trial
            self.pbest_value[best_index] = value
            return
        worst = int(np.argmax(self.value))
        self.x[worst] = trial
        self.value[worst] = value
        if value < self.pbest_value[worst]:
            self.pbest[worst] = trial
            self.pbest_value[worst] = value


def solve(compiled: CompiledInstance, options: Any) -> Result:
    """Registry entry ``apso`` (see :func:`heuristics.base.run`)."""
    return base.run(compiled, options, "apso", AdaptiveSwarm, ApsoParams)
