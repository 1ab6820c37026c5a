"""References: the value each heuristic run is measured against (SPEC section 7).

For each (instance, variant) the benchmark first runs the reference policy (``[reference]`` in
the config, :class:`~easdst.bench.config.ReferencePolicy`) and stores every **source** of the
reference, one row each in ``ref_sources`` (:class:`~easdst.bench.store.SourceRow`), plus
their summary in ``refs``:

1. ``greedy`` (with ``warm_start = true``, the default): the greedy dispatch, the first hint;
2. each solver of the chain in order (``[[reference.chain]]``, e.g. ``ig`` then ``lbbd``; the
   old single ``solver = "cpsat"`` is a chain of one), each with its own time limit and params
   and **warm-started with the best schedule found so far**; a step is skipped once a solver
   has proven its schedule optimal, and on instances with more tasks than its ``max_tasks``;
3. with ``bounds = true``, every rung of the bound ladder
   (:func:`formulation.bounds.bound_ladder`: single-task, work, charger, per-robot DP, flow LP,
   EU work bound, partition DP), its optional rungs capped by ``bounds_time_limit``.

The reference used for ORE/ARE/WRE (:func:`true_reference`) is then:

* **best known** = the smallest makespan of every chain solver (greedy included), every run of
  the benchmark on that (instance, variant), and a proven optimum of ``[reference] known``;
  ``found_by`` names it (the solver, ``run <algorithm> <setting>`` or ``known``; ties go to
  the reference sources, in the order they ran, then to runs by name);
* **best bound** = the largest valid lower bound of every solver and every rung; for an
  energy-aware variant also of the EU variant with the same sequence rule (dropping energy is
  a relaxation, SPEC section 4; named ``EU <source>``); ``bound_from`` names it;
* ``proven`` when best bound >= best known, and the **certified gap** (best known - best
  bound) / best known, in %: the reference is at most that far above the optimum. Reports
  print it beside every ORE/ARE/WRE.

Stores made before the chain have no sources: their ``refs`` row alone is the exact source
(found by / bound from its ``solver``), so the numbers of old reports do not change.

A resumed benchmark skips every (instance, variant) whose ``refs`` row is stored (not
``error``): the reference and its sources are written in one transaction. A chain solver (or
the ladder) that raises is stored as a source with status ``error`` and the chain goes on;
the ``refs`` row is ``error`` (retried on resume) only when every chain solver raised.

Reproducibility: a wall-clock budget makes an unproven reference depend on the machine and its
load. CP-SAT also takes a *deterministic* time limit (``params = {max_deterministic_time = X}``
in the config, passed through to the solver), which makes its answer a function of the
instance and seed only; use it for references meant to be published. HiGHS has no equivalent.

A heuristic (or a chain solver) reporting a makespan below a proven optimum, or below any valid
lower bound, is a bug of one of the two (decoder, verifier, exact model or bound):
:func:`check_run_against_reference` and :func:`true_reference` raise :class:`BelowOptimumBug`
and the benchmark (or report) stops.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from easdst.bench.config import ReferencePolicy, energy_label
from easdst.bench.store import ReferenceRow, SourceRow, finite_or_none
from easdst.compiled import CompiledInstance
from easdst.result import Result, Variant


class BelowOptimumBug(AssertionError):
    """A run reported an objective below a proven optimum or bound: a bug, never a data point."""


@dataclass(frozen=True)
class Reference:
    """The value a run is measured against.

    ``value`` is the best known makespan (ds; None if nothing is known) and ``found_by`` who
    found it; ``bound`` the best valid lower bound and ``bound_from`` which source gave it;
    ``proven`` whether ``bound >= value`` (``value`` is optimal). ``source`` is a short text
    for tables: ``optimum`` or ``best known``.
    """

    value: float | None
    bound: float | None
    proven: bool
    source: str
    found_by: str = ""
    bound_from: str = ""

    @property
    def gap(self) -> float | None:
        """Certified gap in %: (value - bound) / value, 0 when proven, None without both."""
        if self.value is None or self.bound is None or self.value <= 0:
            return None
        return 0.0 if self.proven else (self.value - self.bound) / self.value * 100.0


# ----------------------------------------------------------------------------- computing
def compute_reference(
    compiled: CompiledInstance, instance: str, variant: Variant, policy: ReferencePolicy
) -> tuple[ReferenceRow, list[SourceRow]]:
    """Run the policy on one (instance, variant): greedy, the chain, the ladder (module doc).

    Returns the ``refs`` summary row and one :class:`SourceRow` per source. A solver whose
    schedule lies below a valid bound raises :class:`BelowOptimumBug`.
    """
    from easdst.solvers import ScheduleBug

    label = variant.label()
    if not policy.enabled:
        return ReferenceRow(instance, label, energy_label(variant), "none", "none"), []
    sources: list[SourceRow] = []
    best: Result | None = None
    if policy.warm_start:
        best = _greedy_source(compiled, instance, variant, sources)
    proven = False
    for step in policy.steps():
        if proven or not step.applies(compiled.n_tasks, variant.energy):
            continue  # nothing can beat a proven optimum; the step is sized for smaller M
        try:
            result = _chain_solve(compiled, variant, step, policy.workers, best)
        except (ScheduleBug, BelowOptimumBug):
            raise
        except Exception as exc:  # noqa: BLE001 - stored; the rest of the chain still runs
            sources.append(_error_source(instance, label, step.key, len(sources), exc))
            sources[-1].params = dict(step.params)
            continue
        sources.append(_solver_source(instance, label, step.key, len(sources), result, step.params))
        if _improves(result, best):
            best = result
        proven = proven or result.status == "optimal"
    if policy.bounds:
        try:
            sources += _ladder_sources(compiled, instance, variant, policy, len(sources))
        except Exception as exc:  # noqa: BLE001 - stored; the solvers' bounds still count
            sources.append(_error_source(instance, label, "bound ladder", len(sources), exc))
            sources[-1].kind = "bound"
    return _summary(instance, variant, policy, sources), sources


def _error_source(instance: str, variant: str, name: str, step: int, exc: Exception) -> SourceRow:
    """A source that raised: status ``error`` and the one-line message (the report shows it)."""
    from easdst.errors import EasdstError

    message = exc.one_line() if isinstance(exc, EasdstError) else f"{type(exc).__name__}: {exc}"
    return SourceRow(instance, variant, name, "solver", step, "error", message=message)


def _improves(result: Result, best: Result | None) -> bool:
    """A feasible schedule shorter than the best so far (the next solver's warm start)."""
    if not result.feasible or result.objective is None:
        return False
    return best is None or best.objective is None or result.objective < best.objective


def _greedy_source(
    compiled: CompiledInstance, instance: str, variant: Variant, sources: list[SourceRow]
) -> Result | None:
    """The greedy dispatch as the first source and hint (a failure only drops the hint)."""
    from easdst.solvers import ScheduleBug, solve

    try:
        warm = solve(compiled, "greedy", variant)
    except ScheduleBug:
        raise
    except Exception:  # noqa: BLE001 - a hint is optional; the chain decides
        return None
    sources.append(_solver_source(instance, variant.label(), "greedy", 0, warm))
    return warm if warm.feasible and warm.objective is not None else None


def _chain_solve(
    compiled: CompiledInstance,
    variant: Variant,
    step: Any,
    workers: int,
    warm: Result | None,
) -> Result:
    from easdst.solvers import solve

    return solve(
        compiled,
        step.solver,
        variant,
        time_limit=step.time_limit,
        work=getattr(step, "work", None),
        workers=workers,
        params=dict(step.params),
        warm_start=warm,
    )


def _solver_source(
    instance: str,
    variant: str,
    name: str,
    step: int,
    result: Result,
    params: dict[str, Any] | None = None,
) -> SourceRow:
    feasible = result.feasible and result.objective is not None
    return SourceRow(
        instance=instance,
        variant=variant,
        source=name,
        kind="solver",
        step=step,
        status=result.status,
        objective=finite_or_none(result.objective) if feasible else None,
        bound=finite_or_none(result.bound),
        runtime_s=float(result.runtime_s),
        params=dict(params or {}),
        message=result.message,
    )


def _ladder_sources(
    compiled: CompiledInstance,
    instance: str,
    variant: Variant,
    policy: ReferencePolicy,
    first_step: int,
) -> list[SourceRow]:
    """Every rung of the bound ladder as a source; the optional rungs sized as ``easdst bound``
    does (flow LP only if its arcs fit the time limit, the partition DP from 5 s on)."""
    from formulation.bounds import LP_MAX_ARCS, arc_count, bound_ladder

    work = getattr(policy, "bounds_work", None)
    limit = None if work is not None else policy.bounds_time_limit
    lp = limit is None or arc_count(compiled, variant) <= 4 * LP_MAX_ARCS * max(limit, 0.1)
    stop = None
    if work is not None:  # deterministic (SPEC 13): every rung runs, the LPs on a work budget
        from easdst.stop import Stop

        stop = Stop.make(work=work, time_limit=policy.bounds_time_limit)
    rungs = bound_ladder(
        compiled,
        variant,
        lp=lp,
        partition=limit is None or limit >= 5,
        lp_seconds=limit,
        stop=stop,
    )
    return [
        SourceRow(
            instance=instance,
            variant=variant.label(),
            source=f"bound {rung.name}",
            kind="bound",
            step=first_step + i,
            status="bound" if rung.value is not None else "no_bound",
            bound=None if rung.value is None else int(rung.value),
            runtime_s=float(rung.seconds),
            assumes=rung.assumes,
        )
        for i, rung in enumerate(rungs)
    ]


def _summary(
    instance: str, variant: Variant, policy: ReferencePolicy, sources: list[SourceRow]
) -> ReferenceRow:
    """The ``refs`` row: best objective and best bound over the sources (one place:
    :func:`true_reference` on the sources alone), its status ``optimal`` when they meet."""
    ref = true_reference(None, [], sources)
    solvers = [s for s in sources if s.kind == "solver" and s.source != "greedy"]
    answered = [s for s in solvers if s.status != "error"]
    if ref.proven:
        status = "optimal"
    elif solvers and not answered:
        status = "error"  # every chain solver raised: a resume retries this reference
    elif any(s.status == "infeasible" for s in answered):
        status = "infeasible"
    else:
        last = answered[-1] if answered else None
        finder = next((s for s in answered if s.source == ref.found_by), last)
        fallback = "feasible" if ref.value is not None else "no_solution"
        status = finder.status if finder is not None else fallback
    total = sum(s.runtime_s for s in sources)
    noted = solvers + [s for s in sources if s.kind == "bound" and s.status == "error"]
    return ReferenceRow(
        instance=instance,
        variant=variant.label(),
        energy=energy_label(variant),
        solver=policy.label,
        status=status,
        objective=None if ref.value is None else int(ref.value),
        bound=None if ref.bound is None else int(ref.bound),
        runtime_s=float(total),
        params=dict(policy.params) if not policy.chain else {},
        message="; ".join(f"{s.source}: {s.message}" for s in noted if s.message) or None,
    )


# ----------------------------------------------------------------------------- the reference
Candidate = tuple[float, str]


def _row_candidates(
    row: ReferenceRow | None, sources: Sequence[SourceRow], prefix: str = ""
) -> tuple[list[Candidate], list[Candidate]]:
    """(values, bounds) of one (instance, variant)'s reference sources, in the order they ran;
    a store without sources contributes its ``refs`` row alone."""
    values: list[Candidate] = []
    bounds: list[Candidate] = []
    if sources:
        for s in sources:
            if s.kind == "solver" and s.objective is not None:
                values.append((float(s.objective), prefix + s.source))
            if s.bound is not None:
                bounds.append((float(s.bound), prefix + s.source))
        return values, bounds
    if row is None:
        return values, bounds
    if row.objective is not None:
        values.append((float(row.objective), prefix + row.solver))
    if row.bound is not None:
        bounds.append((float(row.bound), prefix + row.solver))
    elif row.proven and row.objective is not None:
        bounds.append((float(row.objective), prefix + row.solver))
    return values, bounds


def true_reference(
    row: ReferenceRow | None,
    runs: Iterable[float | None | tuple[float | None, str]],
    sources: Sequence[SourceRow] = (),
    relaxation: tuple[ReferenceRow | None, Sequence[SourceRow]] | None = None,
) -> Reference:
    """The reference of one (instance, variant) (module docstring).

    Parameters
    ----------
    row
        The stored ``refs`` row (None: no reference was computed).
    runs
        The objectives of the benchmark's runs on it (None: no schedule), each optionally as
        ``(objective, "run <algorithm> <setting>")`` so that ``found_by`` can name it.
    sources
        The stored ``ref_sources`` rows (empty for an old store: ``row`` is the source).
    relaxation
        ``(refs row, sources)`` of the EU variant with the same sequence rule, for an EA
        variant: its bounds hold too (SPEC section 4). None for an EU variant.

    Raises
    ------
    BelowOptimumBug
        If a schedule (solver or run) lies below a valid bound.
    """
    values, bounds = _row_candidates(row, sources)
    if relaxation is not None:
        bounds += _row_candidates(relaxation[0], relaxation[1], "EU ")[1]
    ranked_runs = []
    for item in runs:
        value, who = item if isinstance(item, tuple) else (item, "run")
        if value is not None and not math.isnan(float(value)):
            ranked_runs.append((float(value), str(who)))
    values += sorted(ranked_runs)
    best_value = min(values, key=lambda c: c[0]) if values else None  # min keeps the first tie
    best_bound = max(bounds, key=lambda c: c[0]) if bounds else None
    if best_value is not None and best_bound is not None and best_value[0] < best_bound[0]:
        raise BelowOptimumBug(
            f"{best_value[1]} found makespan {best_value[0]:.0f} below the bound "
            f"{best_bound[0]:.0f} of {best_bound[1]}: a bug in the decoder, the verifier, the "
            "exact model or the bound"
        )
    if best_value is None:
        return Reference(
            None, best_bound[0] if best_bound else None, False, "none", "", _name(best_bound)
        )
    proven = best_bound is not None and best_bound[0] >= best_value[0]
    return Reference(
        best_value[0],
        best_bound[0] if best_bound else None,
        proven,
        "optimum" if proven else "best known",
        best_value[1],
        _name(best_bound),
    )


def _name(candidate: Candidate | None) -> str:
    return "" if candidate is None else candidate[1]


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
