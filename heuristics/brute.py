"""Brute force over the decoder space: every one of the N^M particles (SPEC section 5).

Registry name ``brute``. All particles go through the batch decoder
(:func:`easdst.decoder.batch.evaluate`) in chunks of :data:`CHUNK`; the best penalty wins
(ties: the lexicographically smallest particle, robot of task 0 most significant). The result is
the **decoder-space optimum**: the best schedule the particle encoding with fixed sequence and
full charging can reach. It separates a heuristic's search error from the decoder's own
restrictions: an exact optimum of SPEC section 4 is <= it, a heuristic is >= it. It is
therefore reported with status ``feasible`` (not ``optimal``, which is reserved for the true
section-4 optimum) and ``stats["decoder_space_optimal"] = True`` when the enumeration finished;
with a time limit hit before the end, status ``time_limit`` and the best found so far.

Only ``sequence=fixed`` (the decoder space); ``sequence=free`` is refused with a
:class:`~easdst.errors.SolverError`, and so is any instance with N^M > :data:`MAX_PARTICLES`.
EA and EU both work (EU: the energy-blind decoder; stats carry the executed makespan).
"""

from __future__ import annotations

import time

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.decoder import plan_execution, to_result
from easdst.decoder.batch import evaluate
from easdst.decoder.reference import decode
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.result import Result

MAX_PARTICLES = 20_000_000
CHUNK = 65_536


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
    t0 = time.perf_counter()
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
    safety = float(options.params.get("safety_factor", 1.0))
    best_penalty, best_assign = np.inf, np.zeros(m, dtype=np.int64)
    done, finished = 0, True
    while done < total:
        if (
            done
            and options.time_limit is not None
            and time.perf_counter() - t0 > options.time_limit
        ):
            finished = False
            break
        count = min(CHUNK, total - done)
        chunk = particles(n, m, done, count)
        ev = evaluate(compiled, chunk, energy_aware=aware, safety_factor=safety)
        k = int(np.argmin(ev.penalty))
        if ev.penalty[k] < best_penalty:
            best_penalty, best_assign = float(ev.penalty[k]), chunk[k].copy()
        done += count
    decoded = decode(compiled, best_assign, energy_aware=aware, safety_factor=safety)
    stats: dict[str, object] = {
        "particles": total,
        "decoder_space_optimal": finished and decoded.feasible,
        "assignment": best_assign.tolist(),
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
        status="feasible" if finished else "time_limit",
        execution=execution,
        evaluations=done,
    )
    if not finished and not decoded.feasible:
        result.status = "time_limit"
        result.message = f"time limit after {done} of {total} particles; none feasible yet"
    elif finished and not decoded.feasible:
        result.message = f"no particle of the decoder space is feasible ({decoded.reason})"
    return result
