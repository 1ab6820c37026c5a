"""References: the value each heuristic run is measured against (SPEC section 7).

For each (instance, variant) the benchmark first runs the reference policy's exact solver
(``[reference]`` in the config) and stores its status, objective and bound. The reference used
for ORE/ARE/WRE is then:

* the **proven optimum** when the exact solver closed the gap within its budget;
* else the **best known** solution: the best of the exact solver's incumbent and every run of
  the benchmark on that (instance, variant); the exact solver's bound is kept for the gap.

Reproducibility: a wall-clock budget makes an unproven reference depend on the machine and its
load. CP-SAT also takes a *deterministic* time limit (``params = {max_deterministic_time = X}``
in the config, passed through to the solver), which makes its answer a function of the
instance and seed only; use it for references meant to be published. HiGHS has no equivalent.

A heuristic reporting a makespan below a proven optimum, or below any proven lower bound, is a
bug of one of the two (decoder, verifier or exact model): :func:`check_run_against_reference`
raises :class:`BelowOptimumBug` and the benchmark stops.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from easdst.bench.config import ReferencePolicy, energy_label
from easdst.bench.store import ReferenceRow, finite_or_none
from easdst.compiled import CompiledInstance
from easdst.result import Variant


class BelowOptimumBug(AssertionError):
    """A run reported an objective below a proven optimum or bound: a bug, never a data point."""


@dataclass(frozen=True)
class Reference:
    """The value a run is measured against.

    ``value`` is the proven optimum or best known makespan (ds; None if nothing is known),
    ``bound`` the best proven lower bound, ``proven`` whether ``value`` is optimal, ``source``
    a short text saying where ``value`` came from.
    """

    value: float | None
    bound: float | None
    proven: bool
    source: str


def compute_reference(
    compiled: CompiledInstance, instance: str, variant: Variant, policy: ReferencePolicy
) -> ReferenceRow:
    """Run the policy's exact solver on one (instance, variant) and return its answer."""
    from easdst.solvers import solve

    label = variant.label()
    if not policy.enabled:
        return ReferenceRow(instance, label, energy_label(variant), "none", "none")
    warm = None
    if policy.warm_start:
        try:
            warm = solve(compiled, "greedy", variant)
            if not warm.feasible:
                warm = None
        except Exception:  # noqa: BLE001 - a hint is optional; the exact solver decides
            warm = None
    result = solve(
        compiled,
        policy.solver,
        variant,
        time_limit=policy.time_limit,
        workers=policy.workers,
        params=dict(policy.params),
        warm_start=warm,
    )
    return ReferenceRow(
        instance=instance,
        variant=label,
        energy=energy_label(variant),
        solver=policy.solver,
        status=result.status,
        objective=finite_or_none(result.objective) if result.feasible else None,
        bound=finite_or_none(result.bound),
        runtime_s=float(result.runtime_s),
        params=dict(policy.params),
        message=result.message,
    )


def true_reference(row: ReferenceRow | None, objectives: Iterable[float | None]) -> Reference:
    """The reference of one (instance, variant): proven optimum, else best known (and bound)."""
    known = [float(v) for v in objectives if v is not None and not math.isnan(float(v))]
    bound = float(row.bound) if row is not None and row.bound is not None else None
    if row is not None and row.proven and row.objective is not None:
        return Reference(
            float(row.objective), float(row.objective), True, f"optimum ({row.solver})"
        )
    if row is not None and row.objective is not None:
        known.append(float(row.objective))
    if not known:
        return Reference(None, bound, False, "none")
    best = min(known)
    proven = bound is not None and bound >= best
    return Reference(best, bound, proven, "optimum (bound met)" if proven else "best known")


def check_run_against_reference(
    row: ReferenceRow | None, objective: float | None, key: str
) -> None:
    """Raise :class:`BelowOptimumBug` if ``objective`` beats a proven optimum or lower bound."""
    if row is None or objective is None:
        return
    if row.proven and row.objective is not None and objective < row.objective:
        raise BelowOptimumBug(
            f"run {key} reports makespan {objective} below the proven optimum {row.objective} "
            f"({row.solver}): a bug in the decoder, the verifier or the exact model"
        )
    if row.bound is not None and objective < row.bound:
        raise BelowOptimumBug(
            f"run {key} reports makespan {objective} below the proven bound {row.bound} "
            f"({row.solver}): a bug in the decoder, the verifier or the exact model"
        )


def load_known(path: str | None) -> dict[tuple[str, str], dict[str, Any]]:
    """Proven optima from a ``python -m formulation.optima`` file, by (instance stem, variant).

    Each value holds ``digest`` (of the compiled data they were proven on), ``optimum`` and
    ``bound``; only entries with a proven optimum are kept.
    """
    if path is None:
        return {}
    from easdst.errors import EasdstError

    try:
        data = json.loads(Path(path).read_text())
        out = {}
        for stem, rec in data["instances"].items():
            for label, entry in rec["variants"].items():
                if entry.get("optimum") is not None:
                    out[(stem, label)] = {
                        "digest": rec.get("digest"),
                        "optimum": int(entry["optimum"]),
                        "bound": entry.get("bound"),
                    }
        return out
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise EasdstError(
            f"not a file of proven optima ({exc})",
            file=str(path),
            field="reference.known",
            fix="pass a file written by `python -m formulation.optima`",
        ) from None


def known_reference(
    known: dict[tuple[str, str], dict[str, Any]],
    compiled: CompiledInstance,
    instance: str,
    variant: Variant,
    source: str,
) -> ReferenceRow | None:
    """The stored optimum of (instance, variant) if it was proven on the same compiled data."""
    entry = known.get((instance, variant.label()))
    if entry is None or entry["digest"] != compiled.digest():
        return None
    return ReferenceRow(
        instance=instance,
        variant=variant.label(),
        energy=energy_label(variant),
        solver="known",
        status="optimal",
        objective=entry["optimum"],
        bound=entry["optimum"],
        runtime_s=0.0,
        params={},
        message=f"proven optimum from {Path(source).name}",
    )
