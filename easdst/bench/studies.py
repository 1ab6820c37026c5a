"""Running the swarm and navigation studies on the benchmark's executor (application layer).

The studies keep their case generators and row functions in their own packages
(:mod:`formulation.distributed.study`, :mod:`navigation.study`); this module runs them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from easdst.bench.executor import make_executor
from formulation.distributed.store import RunStore
from formulation.distributed.study import _ref_key, cases, run_case, run_reference
from navigation.runner import run_one
from navigation.store import connect, write_run
from navigation.study import tasks_of


def _run_task(task: dict, common: dict) -> tuple[dict, dict]:
    """One run on a worker (the benchmark's executor: in-process or Dask)."""
    return task, run_one(**task, **common)


def run_navigation_study(
    config: dict, out: Path, cache_dir: Path | None = None, progress=None
) -> Path:
    """Run every task of ``config`` and write rows to ``out/runs.sqlite``; returns its path."""
    out.mkdir(parents=True, exist_ok=True)
    db = out / "runs.sqlite"
    con = connect(db)
    tasks = tasks_of(config)
    common: dict = {
        "cache_dir": str(cache_dir) if cache_dir else None,
        "qtable_dir": str(out / "qtables"),
    }
    done = 0
    t0 = time.perf_counter()
    with make_executor(workers=config["workers"], scheduler=config.get("scheduler")) as ex:
        handles = [ex.submit(_run_task, task, common) for task in tasks]
        for task, row in ex.as_completed(handles):
            write_run(con, row)
            done += 1
            if progress:
                progress(done, len(tasks), task)
    con.close()
    (out / "wall_time.txt").write_text(f"{time.perf_counter() - t0:.1f} s for {len(tasks)} runs\n")
    return db


def _map(fn: Callable, items: list, args: Iterable, workers: int, on_done: Callable) -> None:
    """Apply ``fn(item, *arg)``; report each result as it finishes.

    Runs on the main benchmark's executor (:func:`easdst.bench.executor.make_executor`):
    in-process for ``workers <= 1``, else a local Dask cluster of single-threaded workers.
    """
    args = list(args)
    with make_executor(workers=max(workers, 1)) as ex:
        handles = [ex.submit(fn, item, *arg) for item, arg in zip(items, args, strict=True)]
        for result in ex.as_completed(handles):
            on_done(result)


def run_swarm_study(
    cfg: dict[str, Any], out: str | Path, workers: int = 1, progress: Callable | None = None
) -> list[dict]:
    """Run every case of ``cfg``; write ``out/runs.sqlite``; return the rows."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    db = out / "runs.sqlite"
    if db.exists():
        db.unlink()
    store = RunStore(db)
    refs, runs = cases(cfg)
    found: dict[str, float] = {}
    rows: list[dict] = []

    def done(row: dict) -> None:
        store.add(row)
        rows.append(row)
        if progress:
            progress(row)

    _map(run_reference, refs, [()] * len(refs), workers, done)
    for r in rows:
        found[r["ref_key"]] = float(r["reference"])
    _map(run_case, runs, [(found[_ref_key(c)],) for c in runs], workers, done)
    store.close()
    return rows
