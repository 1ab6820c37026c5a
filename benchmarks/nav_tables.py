"""Run every task of :func:`navigation.table_plan.table_tasks` into a JSON-lines file.

Trains (or loads from the model cache, ``$EASDST_NAV_CACHE`` or ``~/.cache/easdst/navigation``)
and evaluates every run behind the navigation tables; rows already in the output file are
skipped, so an interrupted run continues where it stopped. ``navigation.tables`` turns the
rows into the Markdown of ``results/navigation/tables.md``.

    NUMBA_NUM_THREADS=1 nice -n 10 python -m benchmarks.nav_tables OUT.jsonl --workers 2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from easdst.bench.executor import make_executor
from navigation.runner import run_one
from navigation.table_plan import table_tasks


def task_key(task: dict) -> str:
    """A run's identity: scenario, method, EH setting, seed."""
    return f"{task['scenario']}|{task['method']}|eh={int(bool(task['use_eh']))}|seed={task['seed']}"


def _run(task: dict) -> tuple[dict, dict]:
    return task, run_one(**task)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out", type=Path)
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    done = set()
    if args.out.exists():
        for line in args.out.read_text().splitlines():
            done.add(json.loads(line)["key"])
    tasks = [t for t in table_tasks() if task_key(t) not in done]
    print(f"{len(tasks)} tasks to run ({len(done)} already stored)", flush=True)
    t0 = time.perf_counter()
    with make_executor(workers=args.workers) as ex, args.out.open("a") as fh:
        handles = [ex.submit(_run, t) for t in tasks]
        for k, (task, row) in enumerate(ex.as_completed(handles), 1):
            row["key"] = task_key(task)
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            if k % 25 == 0 or task["method"] == "ppo":
                print(f"{k}/{len(tasks)} {row['key']} {time.perf_counter() - t0:.0f} s", flush=True)
    print(f"wall {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
