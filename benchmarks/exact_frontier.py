"""How far the exact models reach: the largest instance each proves optimal within a limit.

Run as ``python -m benchmarks.exact_frontier [--robots 2 4 6] [--time-limit 60] ...``.

1. **Frontier.** For each N, solver and variant, M grows from N (step ``--step``) on warehouse
   instances of the ``random`` preset with a short battery and a fast charger
   (:data:`FRONTIER_KNOBS`, so that charging matters), until the solver no longer proves
   optimality within the limit (or ``--max-tasks``). Printed: the largest M proven, its runtime,
   and the status and gap at the next size.
2. **Scenario A.** The bound, objective and gap each solver reaches within the limit on
   ``instances/paper/scenario-a-m{20,40,80}.json`` (skip with ``--no-scenario-a``).

``--solvers lbbd`` (issue 13) runs on the ``sequence=fixed`` variants only; its frontier at
N = 4, fixed/full/EA is also in ``benchmarks/certified_gap.py --part frontier``.

Every schedule goes through :func:`easdst.solvers.solve`, which verifies it. The full run is
long (N = 2, 4, 6 x 2 solvers x 6 variants x several sizes x up to the limit each); run a slice
with ``--robots 2 --time-limit 5 --variants fixed/full/EA``. ``-o FILE`` writes the rows as
JSON.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from easdst.compile import compile_instance, load_compiled
from easdst.generate import generate
from easdst.result import ALL_VARIANTS, Result, Variant, write_atomic
from easdst.solvers import solve

FRONTIER_KNOBS: dict[str, Any] = {"battery_wh": 1.0, "full_charge_s": 300.0, "deadline_slack": 5.0}
VARIANTS = ALL_VARIANTS
SCENARIO_A = Path(__file__).resolve().parent.parent / "instances" / "paper"


def _row(res: Result, **extra: Any) -> dict[str, Any]:
    return {
        **extra,
        "status": res.status,
        "objective": res.objective,
        "bound": res.bound,
        "gap": None if res.gap is None else round(100 * res.gap, 2),
        "runtime_s": round(res.runtime_s, 2),
    }


def frontier(
    robots: int, solver: str, variant: Variant, limit: float, step: int, max_tasks: int, seed: int
) -> dict[str, Any]:
    """Grow M until ``solver`` stops proving optimality; the last proven size and the next."""
    proven: dict[str, Any] | None = None
    for m in range(max(robots, 2), max_tasks + 1, step):
        compiled = compile_instance(
            generate("random", robots=robots, tasks=m, seed=seed, **FRONTIER_KNOBS)
        )
        res = solve(compiled, solver, variant, time_limit=limit, seed=0, workers=1)
        row = _row(res, tasks=m)
        if res.status not in ("optimal", "infeasible"):
            return {"largest_proven": proven, "next": row}
        proven = row
    return {"largest_proven": proven, "next": None}


def _fmt(row: dict[str, Any] | None, key: str) -> str:
    return "-" if row is None or row.get(key) is None else str(row[key])


def run_frontier(args: argparse.Namespace) -> list[dict[str, Any]]:
    rows = []
    print(
        f"{'N':>2} {'solver':7} {'variant':16} {'M proven':>8} {'time s':>7}  next: M status gap%"
    )
    for n in args.robots:
        for solver in args.solvers:
            for label in args.variants:
                if solver == "lbbd" and VARIANTS[label].sequence != "fixed":
                    continue  # lbbd solves sequence=fixed only
                out = frontier(
                    n,
                    solver,
                    VARIANTS[label],
                    args.time_limit,
                    args.step,
                    args.max_tasks,
                    args.seed,
                )
                best, nxt = out["largest_proven"], out["next"]
                print(
                    f"{n:>2} {solver:7} {label:16} {_fmt(best, 'tasks'):>8} "
                    f"{_fmt(best, 'runtime_s'):>7}  {_fmt(nxt, 'tasks')} {_fmt(nxt, 'status')} "
                    f"{_fmt(nxt, 'gap')}",
                    flush=True,
                )
                rows.append({"robots": n, "solver": solver, "variant": label, **out})
    return rows


def run_scenario_a(args: argparse.Namespace) -> list[dict[str, Any]]:
    rows = []
    print(
        f"\n{'instance':20} {'solver':7} {'variant':16} {'status':10} {'bound':>7} {'obj':>7} gap%"
    )
    for m in (20, 40, 80):
        path = SCENARIO_A / f"scenario-a-m{m}.json"
        if not path.exists():
            print(f"{path.name}: missing, skipped")
            continue
        compiled = load_compiled(path)
        for solver in args.solvers:
            for label in args.variants:
                if solver == "lbbd" and VARIANTS[label].sequence != "fixed":
                    continue
                res = solve(
                    compiled, solver, VARIANTS[label], time_limit=args.time_limit, workers=1
                )
                row = _row(res, instance=path.stem, solver=solver, variant=label)
                print(
                    f"{path.stem:20} {solver:7} {label:16} {row['status']:10} "
                    f"{_fmt(row, 'bound'):>7} {_fmt(row, 'objective'):>7} {_fmt(row, 'gap')}",
                    flush=True,
                )
                rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.exact_frontier", description=__doc__
    )
    parser.add_argument("--robots", type=int, nargs="+", default=[2, 4, 6])
    parser.add_argument("--solvers", nargs="+", default=["cpsat", "milp"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per solve")
    parser.add_argument("--step", type=int, default=1, help="growth of M between sizes")
    parser.add_argument("--max-tasks", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0, help="instance generator seed")
    parser.add_argument("--no-scenario-a", action="store_true")
    parser.add_argument("-o", "--output", type=Path, help="write the rows as JSON")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    data: dict[str, Any] = {"args": {k: str(v) for k, v in vars(args).items()}}
    data["frontier"] = run_frontier(args)
    if not args.no_scenario_a:
        data["scenario_a"] = run_scenario_a(args)
    data["total_s"] = round(time.perf_counter() - t0, 1)
    print(f"\ntotal {data['total_s']} s")
    if args.output:
        write_atomic(args.output, json.dumps(data, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
