"""Particle swarm optimisation (PSO) of the source (Eq 20 and Eq 24; SPEC section 8).

Velocity update (Eq 20), per dimension with fresh ``U1, U2 ~ U[0, 1]``:

* ``form="standard"`` (default, and what the benchmark uses): the usual personal-best /
  global-best PSO, ``V <- W V + c1 U1 (pbest_i - x_i) + c2 U2 (gbest - x_i)``.
* ``form="printed"``: Eq 20 exactly as printed, where both terms pull toward the global best,
  ``V <- W V + c1 U1 (gbest - x_i) + c2 U2 (gbest - x_i)`` (no personal memory).

Settings: ``W = 0.9``, ``c1 = c2 = 2`` (paper), velocities clamped to
``|V| <= v_max * N`` with ``v_max = 0.2`` (Zhan et al.'s 20 % of the range; without a clamp
``W = 0.9, c1 + c2 = 4`` is outside the stable region of PSO and velocities grow without
bound). Measured trade-off (5-25 runs per point): on Scenario A instances with M = 40 and 80
(deadline slack 3) 0.2 gave the best makespans for PSO and APSO, 1.0 (one whole range per
step) was 2-5 % worse; on tiny 3-robot, 8-task instances 1.0 reached the decoder-space
optimum about three times as often (35 % against 12 % of runs). The default follows the
scenario the study is about; pass ``v_max`` to change it.
Initial positions are uniform in ``[0, N)^D``, initial velocities uniform in
``[-v_max N, v_max N]``.

Position update (Eq 24): ``x <- fold(x + V)``, the absolute value of the source read as a
reflection at 0 and closed by a reflection at N, then robot ``= min(floor(x), N - 1)``; every
robot id gets an equal-width bin (see :mod:`heuristics.encoding`). With ``sequence=free`` the
particle carries M more coordinates, the random keys of the task priority.

:class:`ParticleSwarm` is the swarm machinery; APSO (:mod:`heuristics.apso`) subclasses it and
only overrides :meth:`ParticleSwarm.adapt` (parameter control) and
:meth:`ParticleSwarm.after_move` (elitist learning).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from easdst.compiled import CompiledInstance
from easdst.result import Result
from heuristics import base
from heuristics.encoding import fold, particles_of, random_particles, split_particles

#: The velocity update (module docstring).
Form = Literal["standard", "printed"]


class PsoParams(base.HeuristicParams):
    """PSO's settings (module docstring), besides the common ones."""

    form: Form = "standard"
    """Velocity update: ``standard`` (personal and global best) or ``printed`` (Eq 20)."""
    w: float = Field(0.9, ge=0)
    """Inertia weight W (paper: 0.9)."""
    c1: float = Field(2.0, ge=0)
    """Acceleration toward the personal best (paper: 2)."""
    c2: float = Field(2.0, ge=0)
    """Acceleration toward the global best (paper: 2)."""
    v_max: float = Field(0.2, gt=0)
    """Velocity clamp as a share of the range: ``|V| <= v_max * N``."""


class ParticleSwarm:
    """A swarm in ``[0, N]^D`` with personal and global bests (one iteration per :meth:`step`).

    Parameters
    ----------
    ctx
        The run's :class:`heuristics.base.Context` (sizes, settings, rng, evaluator).
    """

    def __init__(self, ctx: base.Context) -> None:
        extra = ctx.params.extra  # checked by PsoParams / ApsoParams
        self.form = str(extra["form"])
        self.w = float(extra.get("w", 0.9))  # APSO adapts W (no parameter)
        self.c1 = float(extra["c1"])
        self.c2 = float(extra["c2"])
        self.upper = float(ctx.n_robots)
        self.v_limit = float(extra["v_max"]) * self.upper
        self.x = np.empty((0, 0))
        self.v = np.empty((0, 0))
        self.value = np.empty(0)
        self.pbest = np.empty((0, 0))
        self.pbest_value = np.empty(0)
        self.gbest = np.empty(0)
        self.gbest_value = np.inf

    # ------------------------------------------------------------------ life cycle
    def start(self, ctx: base.Context) -> np.ndarray:
        s = ctx.params.population
        self.x = random_particles(ctx.rng, s, ctx.n_tasks, ctx.n_robots, ctx.free)
        for i, (assign, priority) in enumerate(ctx.seeds):
            pri = priority[None, :] if priority is not None else None
            self.x[i] = particles_of(assign[None, :], pri, ctx.n_robots, ctx.rng)[0]
        self.v = ctx.rng.uniform(-self.v_limit, self.v_limit, size=self.x.shape)
        self.value = self.evaluate(ctx, self.x)
        self.pbest = self.x.copy()
        self.pbest_value = self.value.copy()
        self._update_gbest()
        return self.value

    def step(self, ctx: base.Context) -> np.ndarray:
        self.adapt(ctx)
        self.move(ctx)
        self.value = self.evaluate(ctx, self.x)
        improved = self.value < self.pbest_value
        self.pbest[improved] = self.x[improved]
        self.pbest_value[improved] = self.value[improved]
        self._update_gbest()
        self.after_move(ctx)
        return self.value

    # ------------------------------------------------------------------ pieces
    def evaluate(self, ctx: base.Context, x: np.ndarray) -> np.ndarray:
        assign, priority = split_particles(x, ctx.n_tasks, ctx.n_robots, ctx.free)
        return ctx.evaluate(assign, priority)

    def move(self, ctx: base.Context) -> None:
        """Eq 20 (velocity, clamped) then Eq 24 (fold into ``[0, N]``)."""
        u1 = ctx.rng.random(self.x.shape)
        u2 = ctx.rng.random(self.x.shape)
        toward_gbest = self.gbest[None, :] - self.x
        first = toward_gbest if self.form == "printed" else self.pbest - self.x
        v = self.w * self.v + self.c1 * u1 * first + self.c2 * u2 * toward_gbest
        np.clip(v, -self.v_limit, self.v_limit, out=v)
        self.v = v
        self.x = fold(self.x + v, self.upper)

    def adapt(self, ctx: base.Context) -> None:
        """Parameter control before a move (constant W, c1, c2 in plain PSO)."""

    def after_move(self, ctx: base.Context) -> None:
        """Hook after the bests are updated (nothing in plain PSO)."""

    def _update_gbest(self) -> None:
        k = int(np.argmin(self.pbest_value))
        if self.pbest_value[k] < self.gbest_value:
            self.gbest_value = float(self.pbest_value[k])
            self.gbest = self.pbest[k].copy()


def solve(compiled: CompiledInstance, options: Any) -> Result:
    """Registry entry ``pso`` (see :func:`heuristics.base.run`)."""
    return base.run(compiled, options, "pso", ParticleSwarm, PsoParams)
