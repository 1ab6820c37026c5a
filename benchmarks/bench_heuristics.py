"""Benchmark of APSO, PSO and GA (run as ``python -m benchmarks.bench_heuristics``).

Default mode: wall time of one run at paper settings (SPEC section 8: c1 = c2 = 2, W = 0.9,
100 iterations, stall 15; PSO and APSO in the standard personal/global-best form of Eq 20,
GA as stated in :mod:`heuristics.ga`) on Scenario A instances (``easdst.generate.generate("paper-a")``,
N = 6) for M in {10, 40, 80} and S in {100, 1000}. Each time is printed next to a baseline
measured in the same run: the cost of the run's evaluations alone (evaluations times the
per-candidate time of one batch-decoder call on S random particles). ``ratio`` is the run's
time over that baseline, i.e. how much the heuristic's own work costs on top of decoding.
``--full-budget`` switches the stall rule off (all 100 iterations: the worst case).

``--small``: on ``instances/small/*.json`` (synthetic 3-robot, 7-task instances when the folder
is empty), ``--runs`` (25) runs of each heuristic at paper settings from seeds spawned from one
root (:func:`heuristics.base.spawn_seeds`); per heuristic the fraction of runs reaching the
brute-force decoder-space optimum (``easdst.solvers.solve(compiled, "brute")``), and the mean and
worst relative error to it over the runs that found a feasible schedule (``feas`` is that
fraction: a heuristic may end with no feasible particle on tight instances). Every result goes through ``easdst.solvers.solve`` and is verified.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from easdst.compiled import CompiledInstance, synthetic  # noqa: E402
from easdst.result import Variant  # noqa: E402
from easdst.solvers import solve  # noqa: E402
from heuristics.base import spawn_seeds  # noqa: E402

SOLVERS = ("apso", "pso", "ga")


def scenario_a(tasks: int) -> CompiledInstance:
    """Scenario A instance with ``tasks`` tasks (N = 6), or a synthetic stand-in."""
    try:
        from easdst.compile import compile_instance
        from easdst.generate import generate
    except ImportError:
        return synthetic(seed=0, robots=6, tasks=tasks, orders=max(1, tasks // 10), battery=0.5)
    return compile_instance(generate("paper-a", tasks=tasks, seed=0))


def eval_time_per_candidate(compiled: CompiledInstance, population: int, aware: bool) -> float:
    """Seconds per candidate of one batch-decoder call on ``population`` random particles."""
    from easdst.decoder.batch import evaluate

    rng = np.random.default_rng(0)
    assign = rng.integers(0, compiled.n_robots, size=(population, compiled.n_tasks), dtype=np.int64)
    evaluate(compiled, assign, energy_aware=aware)  # compile / warm up
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        evaluate(compiled, assign, energy_aware=aware)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) / population


def timing(tasks: list[int], populations: list[int], variant: Variant, full: bool) -> None:
    print(f"# wall time per run, paper settings{' (stall off)' if full else ''}, {variant.label()}")
    head = f"{'M':>3} {'S':>5} {'solver':>6} {'status':>10} {'makespan':>9} {'iter':>4} "
    head += f"{'evals':>7} {'time_s':>8} {'evals_s':>8} {'ratio':>6}"
    print(head)
    warm = synthetic(seed=0, robots=2, tasks=4)
    for solver in SOLVERS:  # compile every Numba kernel before timing
        solve(warm, solver, variant, params={"population": 4, "iterations": 2})
    for m in tasks:
        compiled = scenario_a(m)
        for s in populations:
            per = eval_time_per_candidate(compiled, s, variant.aware)
            for solver in SOLVERS:
                params = {"population": s, **({"stall": 0} if full else {})}
                t0 = time.perf_counter()
                r = solve(compiled, solver, variant, seed=0, params=params)
                wall = time.perf_counter() - t0
                base = per * (r.evaluations or 0)
                print(
                    f"{m:>3} {s:>5} {solver:>6} {r.status:>10} {str(r.objective):>9} "
                    f"{r.iterations:>4} {r.evaluations:>7} {wall:>8.3f} "
                    f"{base:>8.3f} {wall / base if base else float('nan'):>6.1f}",
                    flush=True,
                )


def small_instances() -> list[tuple[str, CompiledInstance]]:
    files = sorted(Path("instances/small").glob("*.json"))
    if files:
        from easdst.compile import load_compiled

        return [(f.stem, load_compiled(f)) for f in files]
    return [
        (f"synthetic-{k}", synthetic(seed=k, robots=3, tasks=7, orders=2, battery=0.4))
        for k in range(4)
    ]


def small(runs: int, variant: Variant, root: int) -> None:
    print(f"# {runs} runs per heuristic at paper settings, {variant.label()}, root seed {root}")
    print(
        f"{'instance':>24} {'N':>2} {'M':>2} {'opt':>6} {'solver':>6} {'hit':>5} "
        f"{'feas':>5} {'ARE%':>6} {'WRE%':>6} {'iter':>5} {'time_s':>7}"
    )
    seeds = spawn_seeds(root, runs)
    totals: dict[str, list[float]] = {s: [] for s in SOLVERS}
    for name, compiled in small_instances():
        opt = solve(compiled, "brute", variant)
        if opt.objective is None:
            print(f"{name:>24} no feasible particle: skipped")
            continue
        ref = int(opt.objective)
        for solver in SOLVERS:
            t0 = time.perf_counter()
            rs = [solve(compiled, solver, variant, seed=k) for k in seeds]
            wall = (time.perf_counter() - t0) / runs
            vals = np.array([r.objective if r.objective is not None else np.inf for r in rs])
            if (vals < ref).any():
                raise AssertionError(f"{solver} beat the decoder-space optimum on {name}")
            hit = float(np.mean(vals == ref))
            totals[solver].append(hit)
            found = vals[np.isfinite(vals)]
            rel = (found - ref) / ref * 100 if len(found) else np.array([np.nan])
            its = np.mean([r.iterations for r in rs])
            print(
                f"{name:>24} {compiled.n_robots:>2} {compiled.n_tasks:>2} {ref:>6} {solver:>6} {hit:>5.2f} "
                f"{len(found) / runs:>5.2f} {rel.mean():>6.2f} {rel.max():>6.2f} {its:>5.1f} "
                f"{wall:>7.3f}",
                flush=True,
            )
    for solver, hits in totals.items():
        if hits:
            print(
                f"# {solver}: mean fraction reaching the optimum {np.mean(hits):.2f} "
                f"over {len(hits)} instances"
            )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_heuristics")
    ap.add_argument("--small", action="store_true", help="optimum-hit fractions on small files")
    ap.add_argument("--runs", type=int, default=25)
    ap.add_argument("--seed", type=int, default=2026, help="root seed of the --small runs")
    ap.add_argument("--tasks", type=int, nargs="+", default=[10, 40, 80])
    ap.add_argument("--population", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--energy", choices=["aware", "unaware"], default="aware")
    ap.add_argument("--full-budget", action="store_true", help="stall rule off")
    args = ap.parse_args(argv)
    variant = Variant(energy=args.energy)
    if args.small:
        small(args.runs, variant, args.seed)
    else:
        timing(args.tasks, args.population, variant, args.full_budget)


if __name__ == "__main__":
    main()
