"""Instances with proven optima for the bound and ``lbbd`` tests (issue 13).

* :func:`proven_optima`: every instance of ``instances/small/`` and variant with an optimum in
  ``instances/optima/small.json``.
* :func:`random_case`: 30 tiny random instances (seeds of this module's own, 13000..13029)
  whose optimum CP-SAT proves in well under a second, computed once per session.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass

from easdst.compile import load_compiled
from easdst.compiled import CompiledInstance, synthetic
from easdst.result import ALL_VARIANTS, Variant
from easdst.solvers import solve
from tests.paths import ROOT

SEEDS = range(13000, 13030)
RANDOM_VARIANTS = (
    Variant("fixed", "full"),
    Variant("fixed", "partial"),
    Variant("fixed", "full", "unaware"),
)


@dataclass(frozen=True)
class Case:
    id: str
    ci: CompiledInstance
    variant: Variant
    optimum: int


@functools.cache
def proven_optima() -> list[Case]:
    data = json.loads((ROOT / "instances" / "optima" / "small.json").read_text())
    cases = []
    for name, entry in data["instances"].items():
        ci = load_compiled(ROOT / entry["file"])
        for label, row in entry["variants"].items():
            if row.get("optimum") is not None:
                cases.append(Case(f"{name}:{label}", ci, ALL_VARIANTS[label], int(row["optimum"])))
    return cases


@functools.cache
def random_case(seed: int) -> Case | None:
    """The random instance of ``seed`` (one of :data:`SEEDS`) and its CP-SAT optimum."""
    k = seed - SEEDS[0]
    ci = synthetic(
        seed=seed,
        robots=1 + k % 3,
        tasks=4 + k % 3,
        chargers=1 + k % 2,
        capacity=1 + (k // 2) % 2,
        battery=0.08 + 0.02 * (k % 5),
    )
    variant = RANDOM_VARIANTS[k % len(RANDOM_VARIANTS)]
    res = solve(ci, "cpsat", variant, work=20.0)  # deterministic: the same cases anywhere
    if res.status == "infeasible":
        return None
    assert res.status == "optimal" and res.objective is not None, res.status
    return Case(f"s{seed}:{variant.label()}", ci, variant, int(res.objective))
