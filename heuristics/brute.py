"""Brute force over the decoder space: every one of the N^M particles (SPEC section 5).

Registry name ``brute``. All particles go through the batch decoder
(:func:`easdst.decoder.batch.evaluate`) in chunks of :data:`CHUNK`; the best penalty wins
(ties: the lexicographically smallest particle, robot of task 0 most significant). The result is
the **decoder-space optimum**: the best schedule the particle encoding with fixed sequence can
reach, under the decoder's charging rule (``charging=partial``: the decoder's partial charging,
which never gives a longer makespan than full charging for the same particle) and, with
``params["wait_repair"]``, the wait repair. It separates a heuristic's search error from the decoder's own
restrictions: an exact optimum of SPEC section 4 is <= it, a heuristic is >= it. It is
therefore reported with status ``feasible`` (not ``optimal``, which is reserved for the true
section-4 optimum) and ``stats["decoder_space_optimal"] = True`` when the enumeration finished;
with a time limit hit before the end, status ``time_limit`` and the best found so far. When no
particle decodes, the status is ``no_solution``: the decoder space is not the whole problem, so
that is no proof of infeasibility (SPEC section 6).

Only ``sequence=fixed`` (the decoder space); ``sequence=free`` is refused with a
:class:`~easdst.errors.SolverError`, and so is any instance with N^M > :data:`MAX_PARTICLES`.
EA and EU both work (EU: the energy-blind decoder; stats carry the executed makespan).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder import plan_execution, to_result
from easdst.decoder.batch import evaluate
from easdst.decoder.common import penalty_base
from easdst.decoder.plain import decode
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.result import Result
from easdst.stop import StopReason
from heuristics.greedy import GreedyParams

MAX_PARTICLES = 20_000_000
CHUNK = 65_536


class BruteParams(GreedyParams):
    """The decoder rule the enumeration applies: greedy's safety factor and the wait repair."""

    wait_repair: bool = False
    """Decode with the wait repair (SPEC section 5; off in paper mode)."""


def particles(n_robots: int, n_tasks: int, first: int, count: int) -> np.ndarray:
    """Particles ``first .. first+count-1`` in lexicographic order, as int64[count, M]."""
    index = np.arange(first, first + count, dtype=np.int64)
    out = np.empty((count, n_tasks), dtype=np.int64)
    for j in range(n_tasks - 1, -1, -1):
        out[:, j] = index % n_robots
        index //= n_robots
    return out


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Enumerate the decoder space (see the module docstring)."""
    clock = options.clock()
    t0 = clock.t0
    variant = options.variant
    n, m = compiled.n_robots, compiled.n_tasks
    if variant.sequence != "fixed":
        raise SolverError(
            "brute force enumerates the decoder space, which has sequence=fixed only",
            field="--sequence",
            fix="use --sequence fixed, or an exact solver (cpsat, milp) for sequence=free",
        )
    total = n**m
    if total > MAX_PARTICLES:
        raise SolverError(
            f"{n}^{m} = {total:.3g} particles exceed the brute-force limit of {MAX_PARTICLES:.0e}",
            field="--solver",
            fix="use fewer robots or tasks, or a heuristic / exact solver",
        )
    aware = variant.aware
    p = BruteParams.parse("brute", options.params)
    safety = p.safety_factor
    rules: dict[str, Any] = {"wait_repair": p.wait_repair, "partial": variant.charging == "partial"}
    best_penalty, best_assign = np.inf, np.zeros(m, dtype=np.int64)
    done, finished, reason = 0, True, StopReason.COMPLETE
    work, feasible_below = clock.stop.work, penalty_base(compiled)
    while done < total:
        clock.work_done = float(done)
        stopped = clock.reason() if done else None
        if stopped is None and clock.stop.first_feasible and best_penalty < feasible_below:
            stopped = StopReason.FIRST_FEASIBLE
        if stopped is not None:
            finished, reason = False, stopped
            break
        count = min(CHUNK, total - done)
        if work is not None:
            count = max(1, min(count, int(work) - done))
        chunk = particles(n, m, done, count)
        ev = evaluate(compiled, chunk, energy_aware=aware, safety_factor=safety, **rules)
        k = int(np.argmin(ev.penalty))
        if ev.penalty[k] < best_penalty:
            best_penalty, best_assign = float(ev.penalty[k]), chunk[k].copy()
        done += count
    decoded = decode(compiled, best_assign, energy_aware=aware, safety_factor=safety, **rules)
    stats: dict[str, object] = {
        "particles": total,
        "decoder_space_optimal": finished and decoded.feasible,
        "assignment": best_assign.tolist(),
        **rules,
    }
    execution = (
        plan_execution(compiled, best_assign, None, decoded.makespan, energy_aware=aware)
        if decoded.feasible
        else None
    )
    result = to_result(
        compiled,
        decoded,
        "brute",
        variant,
        runtime_s=time.perf_counter() - t0,
        seed=options.seed,
        stats=stats,
        execution=execution,
        evaluations=done,
    )
    result.stop_reason = reason
    if not finished and not decoded.feasible:
        result.message = f"stopped ({reason}) after {done} of {total} particles; none feasible yet"
    elif finished and not decoded.feasible:
        result.message = f"no particle of the decoder space is feasible ({decoded.reason})"
    return result
