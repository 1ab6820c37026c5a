"""How the wall time of a reduced Scenario A grid scales from ``--workers 1`` to a local cluster.

Runs the same grid twice, in-process and on a Dask ``LocalCluster`` (one single-threaded worker
process per core by default), and prints both wall times and their ratio (the speed-up). The
grid has no exact reference (only heuristic runs are timed) and the numbers of both runs are
checked to be identical (seeds come from run keys, not from scheduling).

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_scaling.py [--tasks 40 60 80] [--runs 2]
"""

from __future__ import annotations

import argparse
import sqlite3
import tempfile
import time
from pathlib import Path

from easdst.bench import parse_config, run_benchmark
from easdst.bench.executor import default_workers


def reduced_grid(tasks: list[int], runs: int, population: int) -> dict:
    algorithms = [
        {
            "solver": s,
            "variants": ["EA", "EU"],
            "params": {"population": population, "iterations": 100, "stall": 15},
        }
        for s in ("apso", "pso", "ga")
    ]
    return {
        "name": "scaling",
        "seed": 1,
        "runs": runs,
        "reference": {"solver": "none"},
        "instances": [{"preset": "paper-a", "tasks": tasks, "seeds": [0]}],
        "algorithms": algorithms,
    }


def timed(config, store: Path, workers: int | None = None, scheduler: str | None = None) -> float:
    t0 = time.perf_counter()
    run_benchmark(config, store, workers=workers, scheduler=scheduler)
    return time.perf_counter() - t0


def warm_cluster_time(config, warm, tmp: Path, workers: int) -> float:
    """Wall time of the grid on an already started and warmed-up local cluster."""
    import logging

    from distributed import LocalCluster

    env = {"NUMBA_NUM_THREADS": "1"}
    with LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
        env=env,
    ) as cluster:
        from distributed import Client

        with Client(cluster) as client:
            client.run(warm_up)  # every worker compiles every numba kernel once
        run_benchmark(warm, tmp / "warm-cluster.sqlite", scheduler=cluster.scheduler_address)
        return timed(config, tmp / "warm.sqlite", scheduler=cluster.scheduler_address)


def warm_up() -> None:
    """Run each heuristic once per variant on a tiny instance (numba compiles per process)."""
    from easdst.compiled import synthetic
    from easdst.result import Variant
    from easdst.solvers import solve

    compiled = synthetic(robots=2, tasks=6, seed=0)
    for solver in ("apso", "pso", "ga"):
        for variant in (Variant(), Variant(energy="unaware")):
            solve(compiled, solver, variant, params={"population": 10, "iterations": 3})


def numbers(store: Path) -> list[tuple]:
    with sqlite3.connect(store) as conn:
        return conn.execute(
            "SELECT key, objective, executed_makespan FROM runs ORDER BY key"
        ).fetchall()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, nargs="+", default=[40, 60, 80])
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--population", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=default_workers())
    args = parser.parse_args()
    config = parse_config(reduced_grid(args.tasks, args.runs, args.population))
    n = len(config.runs())
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        # warm-up: compile the instances and the numba kernels once, outside the timings
        warm = parse_config(reduced_grid(args.tasks[:1], 1, 10))
        run_benchmark(warm, tmp / "w.sqlite", workers=1)
        warm_up()
        serial = timed(config, tmp / "serial.sqlite", workers=1)
        cluster = timed(config, tmp / "cluster.sqlite", workers=args.workers)
        warm_s = warm_cluster_time(config, warm, tmp, args.workers)
        same = numbers(tmp / "serial.sqlite") == numbers(tmp / "cluster.sqlite")
        same = same and numbers(tmp / "serial.sqlite") == numbers(tmp / "warm.sqlite")
    print(f"reduced Scenario A: M = {args.tasks}, {n} runs, S = {args.population}")
    print(f"--workers 1                            : {serial:8.2f} s")
    print(f"new local cluster, {args.workers} workers (with start-up): {cluster:8.2f} s")
    print(f"warm local cluster, {args.workers} workers             : {warm_s:8.2f} s")
    print(f"speed-up serial / new cluster  : {serial / cluster:.2f}x")
    print(f"speed-up serial / warm cluster : {serial / warm_s:.2f}x; identical numbers: {same}")


if __name__ == "__main__":
    main()
