"""Running a benchmark: build the instances, compute the references, run the grid, store rows.

:func:`run_benchmark` is what ``easdst bench`` calls. Steps:

1. build every instance of the config (generate + compile, or load) in this process and record
   its digest in the store (a resumed store refuses an instance whose data changed);
2. compute the reference of each (instance, variant) not yet stored (:mod:`.reference`: greedy,
   the chain of solvers each warm-started by the best so far, the bound ladder), one task per
   (instance, variant) on the executor, unless ``[reference] known`` holds an optimum proven on
   the same compiled data; the ``refs`` row and its ``ref_sources`` rows are written in one
   transaction, so a resume recomputes a reference whole or not at all;
3. run every pending run (``--resume`` skips stored keys) as an independent task; each result
   is checked against a proven optimum (:func:`.reference.check_run_against_reference`) and
   written as one row, in one transaction, the moment it arrives.

Executors (:mod:`.executor`): in-process for ``--workers 1``; otherwise a Dask
``LocalCluster`` of single-threaded worker processes, or an existing cluster by
``--scheduler ADDRESS``. Seeds come from the run keys (:func:`.config.run_seed`), so the numbers
do not depend on the executor or the number of workers, unless a wall-clock time limit binds.
Every solver call goes through :func:`easdst.solvers.solve`, which verifies the schedule and,
the first time a worker process uses a solver, compiles its Numba kernels before its clock starts
(:func:`easdst.solvers.warm_up`), so a wall-clock budget is search time, not compilation. A stored per-iteration history longer than
``HISTORY_POINTS`` is thinned (:func:`thin_history`).
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import traceback
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from easdst.bench.config import BenchConfig, InstanceSpec, RunSpec, energy_label
from easdst.bench.executor import Executor, make_executor
from easdst.bench.reference import (
    check_run_against_reference,
    compute_reference,
    known_reference,
    load_known,
)
from easdst.bench.store import ReferenceRow, ResultStore, RunRow, SourceRow, finite_or_none
from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError
from easdst.result import Result, Variant


@dataclass
class BenchSummary:
    """What a benchmark call did: counts of runs planned, already stored, run now, failed."""

    store: Path
    planned: int = 0
    skipped: int = 0
    completed: int = 0
    errors: int = 0
    infeasible: int = 0
    references: int = 0
    wall_s: float = 0.0
    error_messages: list[str] = field(default_factory=list)


# ----------------------------------------------------------------------------- instances
def build_instance(spec: InstanceSpec) -> CompiledInstance:
    """The compiled instance of one grid entry (SPEC section 2)."""
    opts = dict(spec.options)
    if spec.kind == "synthetic":
        from easdst.compiled import synthetic

        return synthetic(**opts).replace(name=spec.id)
    if spec.kind == "file":
        return _load_instance_file(Path(opts["path"]))
    from easdst.compile import compile_instance
    from easdst.generate import generate

    preset = opts.pop("preset")
    kwargs = {k: v for k, v in opts.items() if v is not None}
    instance = generate(preset, **kwargs)
    return compile_instance(instance)


def _load_instance_file(path: Path) -> CompiledInstance:
    """A physical instance file, or a compiled one (``easdst compile --json``)."""
    from easdst.compile import load_compiled

    return load_compiled(path)


def instance_info(spec: InstanceSpec, compiled: CompiledInstance) -> dict[str, Any]:
    return {
        "name": compiled.name,
        "n_robots": compiled.n_robots,
        "n_tasks": compiled.n_tasks,
        "n_orders": compiled.n_orders,
        "digest": compiled.digest(),
        "kind": spec.kind,
        "options": spec.options,
    }


# ----------------------------------------------------------------------------- tasks
def _single_threaded() -> None:
    """Keep numba to one thread in this (worker) process (2-core machine, many workers).

    The variable is for processes started from here. In this process, numba's config must
    agree with its thread pool: numba re-reads ``NUMBA_*`` variables at every compilation and
    refuses a changed ``NUMBA_NUM_THREADS`` once the pool runs (``--workers 1`` without the
    variable set: every ``lbbd`` reference whose kernels compiled after this call failed with
    "Cannot set NUMBA_NUM_THREADS to a different value once the threads have been launched").
    So the config is re-read before the pool starts, or, if it already runs, the variable keeps
    the pool's size and the pool is limited to one thread instead.
    """
    os.environ["NUMBA_NUM_THREADS"] = "1"
    if "numba" not in sys.modules:
        return
    import numba
    from numba.np.ufunc import parallel

    if not parallel._is_initialized:
        numba.config.reload_config()  # the pool, when it starts, starts with one thread
    else:
        os.environ["NUMBA_NUM_THREADS"] = str(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    numba.set_num_threads(1)


def reference_task(
    compiled: CompiledInstance, instance: str, variant: Variant, policy: Any
) -> tuple[ReferenceRow, list[SourceRow]]:
    """One reference computation (runs on a worker); a solver failure is stored, not raised
    (a schedule below a valid bound is a bug and is raised)."""
    from easdst.bench.reference import BelowOptimumBug
    from easdst.solvers import ScheduleBug

    _single_threaded()
    try:
        return compute_reference(compiled, instance, variant, policy)
    except (ScheduleBug, BelowOptimumBug):
        raise
    except Exception as exc:  # noqa: BLE001 - the report shows it; best known is used instead
        message = exc.one_line() if isinstance(exc, EasdstError) else f"{type(exc).__name__}: {exc}"
        row = ReferenceRow(
            instance,
            variant.label(),
            energy_label(variant),
            policy.label,
            "error",
            params=dict(policy.params),
            message=message,
        )
        return row, []


def run_task(compiled: CompiledInstance, spec: RunSpec, config_hash: str) -> RunRow:
    """One heuristic (or exact) run (runs on a worker). A ScheduleBug propagates: it is a bug."""
    from easdst.solvers import ScheduleBug, solve

    _single_threaded()
    alg = spec.algorithm
    try:
        result = solve(
            compiled,
            alg.solver,
            spec.variant,
            time_limit=alg.time_limit,
            work=alg.work,
            seed=spec.seed,
            params=dict(alg.params),
        )
    except ScheduleBug:
        raise
    except EasdstError as exc:
        return _error_row(spec, config_hash, exc.one_line())
    except Exception as exc:  # noqa: BLE001 - stored as an error row, shown by the report
        tail = "".join(traceback.format_exception(exc)[-3:])
        return _error_row(spec, config_hash, f"{type(exc).__name__}: {exc}\n{tail}")
    return result_row(spec, config_hash, result)


def _base_row(spec: RunSpec, config_hash: str, status: str) -> RunRow:
    alg = spec.algorithm
    return RunRow(
        key=spec.key,
        config_hash=config_hash,
        instance=spec.instance,
        algorithm=alg.name,
        solver=alg.solver,
        setting=alg.setting,
        params=dict(alg.params),
        variant=spec.variant.label(),
        energy=energy_label(spec.variant),
        run=spec.run,
        seed=spec.seed,
        status=status,
        worker=platform.node() + f":{os.getpid()}",
    )


def _error_row(spec: RunSpec, config_hash: str, message: str) -> RunRow:
    row = _base_row(spec, config_hash, "error")
    row.message = message[-2000:]
    return row


def result_row(spec: RunSpec, config_hash: str, result: Result) -> RunRow:
    """The stored row of one solver result (objective only when a schedule was found)."""
    row = _base_row(spec, config_hash, result.status)
    feasible = result.feasible and result.objective is not None
    row.objective = finite_or_none(result.objective) if feasible else None
    row.bound = finite_or_none(result.bound)
    row.runtime_s = float(result.runtime_s)
    row.message = result.message
    execution = result.execution
    planned = execution.planned_makespan if execution is not None else None
    row.planned_makespan = finite_or_none(planned if planned is not None else row.objective)
    executed = execution.executed_makespan if execution is not None else None
    if executed is None and spec.variant.aware and feasible:
        executed = row.objective  # an EA plan is energy-feasible: it executes as planned
    row.executed_makespan = finite_or_none(executed)
    if execution is not None:
        row.failures = execution.failures
    else:
        row.failures = 0 if feasible else None
    row.evaluations = result.evaluations
    row.iterations = result.iterations
    history = result.history
    if history is not None:
        row.history = thin_history(history.best, history.mean)
    row.incumbents = incumbent_trace(result.trace)
    if result.schedule is not None:
        row.verified = 1 if result.verified else 0
    return row


HISTORY_POINTS = 100
"""Most points of a stored per-iteration history (keeps stores compact: a 1 s fair-protocol
run iterates thousands of times). A longer history is stored every ``stride``-th iteration
(0, stride, 2 stride, ..., and the last), with ``stride`` in the row; ``iterations`` keeps the
true count."""


def thin_history(
    best: list[Any] | None, mean: list[Any] | None, stride: int = 1
) -> dict[str, Any] | None:
    """The stored history: ``best`` and ``mean`` per iteration, thinned to ``HISTORY_POINTS``.

    ``stride`` is the stride the lists already have (a stored history thinned before).
    """
    lists = {k: list(v) for k, v in (("best", best), ("mean", mean)) if v}
    if not lists:
        return None
    n = max(len(v) for v in lists.values())
    step = -(-(n - 1) // HISTORY_POINTS)  # at most HISTORY_POINTS + 1 points: idempotent
    if step <= 1:
        return {**lists, "stride": stride} if stride > 1 else lists
    out: dict[str, Any] = {
        k: v[::step] + ([v[-1]] if (len(v) - 1) % step else []) for k, v in lists.items()
    }
    out["stride"] = stride * step
    return out


def incumbent_trace(trace: Any) -> list[list[float]] | None:
    """``[[seconds, objective], ...]`` of a result's incumbent trace: finite values only, and
    only where the value changes (plus the last point), so step curves and times to a target
    are exactly those of the full trace."""
    if not trace:
        return None
    finite = [(float(t), float(v)) for t, v in trace if v is not None and math.isfinite(float(v))]
    if not finite:
        return None
    # lossless: the first point of each new incumbent value, and the last point (the end time)
    out = [[t, v] for i, (t, v) in enumerate(finite) if i == 0 or v != finite[i - 1][1]]
    if out[-1] != list(finite[-1]):
        out.append(list(finite[-1]))
    return out


# ----------------------------------------------------------------------------- driver
def run_benchmark(
    config: BenchConfig,
    store_path: str | Path,
    *,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    command: str = "",
    progress: Any = None,
) -> BenchSummary:
    """Run (or resume) a benchmark config into the SQLite store at ``store_path``.

    Parameters
    ----------
    config
        The parsed config (:func:`easdst.bench.config.load_config`).
    store_path
        The results store (created; with ``resume`` an existing one is continued).
    resume
        Continue a store made by the same config, skipping the runs it holds.
    scheduler
        Address of an existing Dask scheduler (``tcp://host:8786``); None: a local cluster.
    workers
        1: run in this process; N > 1: a local cluster of N single-threaded processes; None:
        one worker per CPU core.
    command
        The command line, recorded in the store (the report's README quotes it).
    progress
        A :class:`easdst.bench.progress.BenchProgress` (or None for silence).
    """
    from time import perf_counter

    t0 = perf_counter()
    meta = _meta(config, command)
    opener = ResultStore.resume if resume else ResultStore.create
    store = opener(store_path, config.digest(), meta)
    summary = BenchSummary(Path(store_path))
    try:
        compiled = _build_instances(config, store, progress)
        runs = config.runs()
        summary.planned = len(runs)
        store.set_meta({"planned_runs": str(len(runs))})
        done = store.done_keys()
        pending = [r for r in runs if r.key not in done]
        summary.skipped = len(runs) - len(pending)
        refs_todo = _missing_references(config, store)
        if not pending and not refs_todo:
            return summary
        with make_executor(workers=workers, scheduler=scheduler) as ex:
            shared = {k: ex.share(v) for k, v in compiled.items()}
            _run_references(ex, config, store, compiled, shared, refs_todo, summary, progress)
            store.checkpoint()
            _run_runs(ex, config, store, shared, pending, summary, progress)
            store.checkpoint()
    finally:
        summary.wall_s = perf_counter() - t0
        store.set_meta({"last_wall_s": f"{summary.wall_s:.1f}"})
        store.close()
    return summary


def _meta(config: BenchConfig, command: str) -> dict[str, str]:
    import easdst

    return {
        "name": config.name,
        "description": config.description,
        "config_path": str(config.source or ""),
        "config_text": config.text,
        "config_normalised": json.dumps(config.normalised(), sort_keys=True, default=str),
        "command": command,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "easdst_version": getattr(easdst, "__version__", "?"),
        "python": platform.python_version(),
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus",
        "budgets": json.dumps(budget_labels(config)),
    }


def _own_rule(alg: Any) -> str:
    """A heuristic's own stopping rule, as configured (the study's protocol)."""
    if alg.solver == "greedy":
        return "one pass"
    if alg.solver in ("apso", "pso", "ga"):
        p = alg.params
        return f"iterations {p.get('iterations', 100)}, stall {p.get('stall', 15)}"
    return ""


def budget_labels(config: BenchConfig) -> dict[str, str]:
    """Each reference step's and algorithm's budget as reports print it (SPEC 13): a work
    budget (deterministic), a heuristic's own rule (iterations, stall: deterministic while no
    wall cap binds), and any wall limit (which makes a number depend on the machine)."""

    def label(time_limit: float | None, work: float | None, own: str = "") -> str:
        parts = [own] if own else []
        if work is not None:
            parts.append(f"work {work:g}")
        if time_limit is not None:
            parts.append(f"wall {time_limit:g} s")
        if not parts:
            return "no limit"
        kind = "deterministic" if time_limit is None else "wall-bound where the wall binds"
        return f"{', '.join(parts)} ({kind})"

    out = {f"reference {s.key}": label(s.time_limit, s.work) for s in config.reference.steps()}
    if config.reference.bounds:
        ref = config.reference
        out["reference bounds"] = label(ref.bounds_time_limit, ref.bounds_work)
    for alg in config.algorithms:
        out[alg.key.rstrip("|")] = label(alg.time_limit, alg.work, _own_rule(alg))
    return out


def _build_instances(
    config: BenchConfig, store: ResultStore, progress: Any
) -> dict[str, CompiledInstance]:
    out: dict[str, CompiledInstance] = {}
    if progress is not None:
        progress.start_phase("instances", len(config.instances))
    for spec in config.instances:
        compiled = build_instance(spec)
        store.put_instance(spec.id, instance_info(spec, compiled))
        out[spec.id] = compiled
        if progress is not None:
            progress.advance("instances")
    return out


def _missing_references(config: BenchConfig, store: ResultStore) -> list[tuple[str, Variant]]:
    have = {k for k, ref in store.references().items() if ref.status != "error"}
    return [
        (inst.id, v)
        for inst in config.instances
        for v in config.variants()
        if (inst.id, v.label()) not in have
    ]


def _run_references(
    ex: Executor,
    config: BenchConfig,
    store: ResultStore,
    compiled: dict[str, CompiledInstance],
    shared: dict[str, Any],
    todo: list[tuple[str, Variant]],
    summary: BenchSummary,
    progress: Any,
) -> None:
    if progress is not None:
        progress.start_phase("references", len(todo))
    known = load_known(config.reference.known)
    handles = []
    for inst, variant in todo:
        ref = known_reference(known, compiled[inst], inst, variant, config.reference.known or "")
        if ref is not None:
            store.put_reference(ref)
            summary.references += 1
            if progress is not None:
                progress.advance("references")
            continue
        handles.append(ex.submit(reference_task, shared[inst], inst, variant, config.reference))
    for ref, sources in ex.as_completed(handles):
        store.put_reference_with_sources(ref, sources)
        summary.references += 1
        if ref.status == "error":
            summary.error_messages.append(f"reference {ref.instance} {ref.variant}: {ref.message}")
        for src in sources:
            if src.status == "error" and ref.status != "error":
                summary.error_messages.append(
                    f"reference {ref.instance} {ref.variant} {src.source}: {src.message}"
                )
        if progress is not None:
            progress.advance("references")


def _run_runs(
    ex: Executor,
    config: BenchConfig,
    store: ResultStore,
    shared: dict[str, Any],
    pending: list[RunSpec],
    summary: BenchSummary,
    progress: Any,
) -> None:
    refs = store.references()
    digest = config.digest()
    if progress is not None:
        progress.start_phase("runs", summary.planned, done=summary.skipped)
    handles = [ex.submit(run_task, shared[r.instance], r, digest) for r in pending]
    for row in ex.as_completed(handles):
        check_run_against_reference(refs.get((row.instance, row.variant)), row.objective, row.key)
        if row.energy == "EA":  # EU is a relaxation of EA (SPEC section 4): its bound holds too
            eu = f"{row.variant.split('/')[0]}/EU"
            check_run_against_reference(refs.get((row.instance, eu)), row.objective, row.key)
        store.put_run(row)
        summary.completed += 1
        if row.status == "error":
            summary.errors += 1
            summary.error_messages.append(f"{row.key}: {(row.message or '').splitlines()[0]}")
        elif row.objective is None:
            summary.infeasible += 1
        if progress is not None:
            progress.advance("runs", failed=row.objective is None)
