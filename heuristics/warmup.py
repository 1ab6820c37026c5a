"""Compile the heuristics' Numba kernels before anything is timed.

A time limit is a promise about search time, and Numba compiles a kernel on its first call in a
process (or loads it from the on-disk cache, ``cache=True``: about 1 s for ig's kernels on this
machine, and 30-140 s of compilation under load when the cache is empty or stale). That first
call happens inside whichever run comes first, and a run whose budget the compilation eats
stops early, so its next call compiles the rest: this is why ``results/equal-time`` (a fresh
``NUMBA_CACHE_DIR``) showed ig runs of 118 and 141 s and APSO runs of 36 and 45 s at a 1 s
limit. :func:`warm_up` runs every heuristic once, briefly, on a tiny generated instance whose
arrays have the same types as any compiled instance (so the same specialisations are built),
with a short battery so that ig's DP-scored moves run too. Benchmarks call it before timing and
report its duration; a user's one-off ``easdst solve --time-limit T`` still includes it.

Decision: the solvers do not warm themselves up before starting their clock. That would hide
the compilation from ``runtime_s``; the benchmark states it instead.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from functools import cache
from typing import Any

from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance
from easdst.generate import generate
from easdst.options import SolveOptions
from easdst.result import Variant

NAMES = ("ig", "apso", "pso", "ga")

# a 2-robot, 6-task instance whose battery forces charging (ig's DP paths run)
KNOBS: dict[str, Any] = {
    "robots": 2,
    "tasks": 6,
    "orders": 2,
    "battery_wh": 0.8,
    "full_charge_s": 300.0,
    "charge_min": 0.1,
    "charge_max": 0.5,
    "deadline_slack": 5.0,
    "seed": 1001,
}


@cache
def tiny_instance() -> CompiledInstance:
    """The compiled warm-up instance (:data:`KNOBS`), built once per process."""
    return compile_instance(generate("random", **KNOBS))


# per heuristic: the parameter sets whose code paths differ (compiled kernels)
RUNS: dict[str, list[dict[str, Any]]] = {
    "ig": [{"iterations": 30}, {"iterations": 10, "charge_rule": "decoder"}],
    "apso": [{"iterations": 3, "population": 10}, {"iterations": 3, "seed_greedy": True}],
    "pso": [{"iterations": 3, "population": 10}, {"iterations": 3, "seed_greedy": True}],
    "ga": [{"iterations": 3, "population": 10}, {"iterations": 3, "seed_greedy": True}],
}


def warm_up(names: Sequence[str] = NAMES) -> dict[str, float]:
    """Run each named heuristic briefly so that its Numba kernels are compiled (or loaded).

    Parameters
    ----------
    names
        Heuristics to warm up (``ig``, ``apso``, ``pso``, ``ga``).

    Returns
    -------
    dict
        Seconds of wall time each took (the compilation or cache load the first timed run
        would otherwise have paid).
    """
    from heuristics import apso, ga, ig, pso

    solvers = {"ig": ig.solve, "apso": apso.solve, "pso": pso.solve, "ga": ga.solve}
    compiled = tiny_instance()
    took: dict[str, float] = {}
    for name in names:
        t0 = time.perf_counter()
        for params in RUNS[name]:
            for variant in (Variant(), Variant(sequence="free")):
                solvers[name](compiled, SolveOptions(variant=variant, seed=0, params=params))
        took[name] = time.perf_counter() - t0
    return took
