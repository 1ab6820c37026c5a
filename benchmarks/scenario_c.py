"""Scenario C (charging binds, issue 15): pick the ``paper-c`` knobs by measurement.

Run as ``nice -n 10 python -m benchmarks.scenario_c -o results/scenario-c/knobs.json --report
results/scenario-c/knobs.md`` (add ``--resume`` to continue a stopped run; ``--knobs
'{"capacity": 1}'`` to try other generator knobs than the preset's defaults).

Instances: preset ``paper-c`` (:mod:`easdst.generate`), N in ``--robots`` (4 6), M in
``--tasks`` (10 12 14 16 20 30 40), generator seeds ``--seeds`` (0..4). Variant fixed/full/EA
(the decoder's space, where ``lbbd`` works). Per instance:

1. ``ig`` for ``--ig-seconds`` (the primal start);
2. ``lbbd`` warm-started from it: ``--proof-seconds`` when M <= ``--proof-max-tasks`` (the
   references that must be proven), else ``--bound-seconds``;
3. if ``lbbd`` did not prove it and M <= ``--proof-max-tasks``: CP-SAT's full model with the
   best schedule as hint for ``--proof-seconds``;
4. the bound ladder (:func:`formulation.bounds.bound_ladder`, flow LP at most ``--lp-seconds``).

Best known = the smallest verified objective; best bound = the largest of the ladder and every
solver's bound; ``proven`` when they meet (and the time to the proof: the wall time of the
solver runs up to and including the one that proved it). Charging statistics of the best
schedule: the fraction of robots with at least one charge event, charges per robot (mean,
max), and the charger utilisation (charging time over sum of capacities x makespan). Every
schedule passes :func:`easdst.verify.verify` (the registry, and again here on the best one).
Rows are written to the JSON after each instance; :func:`report` writes the Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance
from easdst.errors import ScheduleBug
from easdst.generate import generate
from easdst.result import Result, Variant, write_atomic
from easdst.solvers import solve
from easdst.verify import verify
from formulation.bounds import best_bound, bound_ladder

VARIANT = Variant("fixed", "full", "aware")
#: The must-show targets of issue 15.
TARGET_CHARGED = 0.8


def charging_stats(best: Result, compiled: CompiledInstance) -> dict[str, Any]:
    """Charging statistics of a schedule: who charges, how often, how busy the chargers are."""
    assert best.schedule is not None and best.objective is not None
    charges = [sum(e.kind == "charge" for e in rs.events) for rs in best.schedule.robots]
    charge_time = sum(
        e.end - e.start for rs in best.schedule.robots for e in rs.events if e.kind == "charge"
    )
    slots = int(compiled.capacity.sum())
    return {
        "charged_fraction": sum(c > 0 for c in charges) / compiled.n_robots,
        "charges": charges,
        "charges_per_robot": sum(charges) / compiled.n_robots,
        "utilisation": charge_time / max(1, slots * best.objective),
    }


def _solve(
    compiled: CompiledInstance, solver: str, seconds: float, hint: Result | None
) -> tuple[Result, float]:
    t0 = time.perf_counter()
    res = solve(compiled, solver, VARIANT, time_limit=seconds, seed=0, workers=1, warm_start=hint)
    return res, time.perf_counter() - t0


def run_instance(
    n: int, m: int, seed: int, knobs: dict[str, Any], args: argparse.Namespace
) -> dict[str, Any]:
    """One instance: ig, lbbd, CP-SAT where needed, the ladder; the row of the JSON."""
    inst = generate("paper-c", robots=n, tasks=m, seed=seed, **knobs)
    compiled = compile_instance(inst)
    proof = m <= args.proof_max_tasks
    plan = [("ig", args.ig_seconds), ("lbbd", args.proof_seconds if proof else args.bound_seconds)]
    if proof:
        plan.append(("cpsat", args.proof_seconds))
    runs: list[dict[str, Any]] = []
    best: Result | None = None
    bound, elapsed, proof_s = 0, 0.0, None
    for solver, seconds in plan:
        if solver == "cpsat" and proof_s is not None:
            break  # lbbd proved it
        res, wall = _solve(compiled, solver, seconds, best)
        elapsed += wall
        if res.feasible and (best is None or res.objective < best.objective):  # type: ignore[operator]
            best = res
        bound = max(bound, res.bound or 0)
        runs.append(
            {
                "solver": solver,
                "status": res.status,
                "objective": res.objective,
                "bound": res.bound,
                "wall_s": round(wall, 1),
            }
        )
        if res.status == "infeasible":
            proof_s = round(elapsed, 1)
            break
        if best is not None and bound >= best.objective and proof_s is None:  # type: ignore[operator]
            proof_s = round(elapsed, 1)
    t0 = time.perf_counter()
    rungs = bound_ladder(compiled, VARIANT, lp_seconds=args.lp_seconds)
    ladder = best_bound(rungs)
    row: dict[str, Any] = {
        "robots": n,
        "tasks": m,
        "seed": seed,
        "orders": compiled.n_orders,
        "deadlines_s": [int(d) / 10 for d in compiled.deadline],
        "runs": runs,
        "ladder": {
            "best": ladder.value,
            "rung": ladder.name,
            "s": round(time.perf_counter() - t0, 1),
        },
        "load": round(os.getloadavg()[0], 1),
    }
    bound = max(bound, ladder.value or 0)
    row["best_bound"] = bound
    if best is None:
        row.update(best=None, status="infeasible" if proof_s else "no_solution", proof_s=proof_s)
        return row
    report = verify(best.schedule, compiled, VARIANT)  # type: ignore[arg-type]
    if not report.ok or report.makespan != best.objective:
        raise ScheduleBug(f"paper-c n{n} m{m} s{seed}: {best.solver}: {report.errors[:3]}")
    row.update(
        best=best.objective,
        best_by=best.solver,
        status="optimal" if bound >= best.objective else "feasible",
        gap=round(100 * max(0, best.objective - bound) / best.objective, 2),  # type: ignore[operator]
        proof_s=proof_s if bound >= best.objective else None,  # type: ignore[operator]
        last_deadline_ratio=round(compiled.deadline.max() / best.objective, 2),  # type: ignore[operator]
        **charging_stats(best, compiled),
    )
    return row


def bound_by(row: dict[str, Any]) -> str:
    """Which source gave the row's best bound: a solver run, else the ladder's rung."""
    for run in row["runs"]:
        if run["bound"] is not None and run["bound"] >= row["best_bound"]:
            return str(run["solver"])
    return f"ladder ({row['ladder']['rung']})"


def _mean(xs: list[float]) -> float:
    return statistics.fmean(xs) if xs else float("nan")


def report(data: dict[str, Any]) -> str:
    """Markdown: the per-size summary, the must-show checks, then one line per instance."""
    rows = data["rows"]
    sizes = sorted({(r["robots"], r["tasks"]) for r in rows})
    lines = [
        "# Scenario C knobs (`paper-c`): charging statistics and proofs",
        "",
        f"Command: `{data['command']}`  ",
        f"Knobs: `{json.dumps(data['knobs'], sort_keys=True)}` (on top of the preset's defaults)  ",
        f"Wall time: {data.get('wall_s', '?')} s (summed over processes); load average (1 min) "
        f"{min(r['load'] for r in rows)}-{max(r['load'] for r in rows)} during the run.",
        "",
        "Variant fixed/full/EA. Per size, over the generator seeds: robots that charge at least "
        "once in the best known schedule (mean and the smallest instance), charges per robot, "
        "charger utilisation, proven optima, time to the proof (max), certified gap (max), "
        "last deadline / best makespan (mean).",
        "",
        "| N | M | seeds | charged (mean / min) | charges per robot | utilisation | proven "
        "| proof s (max) | gap % (max) | deadline / best |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, m in sizes:
        mine = [r for r in rows if (r["robots"], r["tasks"]) == (n, m)]
        ok = [r for r in mine if r.get("best") is not None]
        proven = [r for r in mine if r["status"] in ("optimal", "infeasible")]
        proofs = [r["proof_s"] for r in proven if r.get("proof_s") is not None]
        frac = [r["charged_fraction"] for r in ok]
        lines.append(
            f"| {n} | {m} | {len(mine)} | "
            + (f"{100 * _mean(frac):.0f} % / {100 * min(frac):.0f} % | " if frac else "- | ")
            + f"{_mean([r['charges_per_robot'] for r in ok]):.2f} | "
            + f"{_mean([r['utilisation'] for r in ok]):.2f} | {len(proven)}/{len(mine)} | "
            + (f"{max(proofs):.1f}" if proofs else "-")
            + f" | {max((r['gap'] for r in ok), default=float('nan')):.2f} | "
            + f"{_mean([r['last_deadline_ratio'] for r in ok]):.2f} |"
        )
    ok = [r for r in rows if r.get("best") is not None]
    robots = sum(r["robots"] for r in ok)
    charged = sum(r["charged_fraction"] * r["robots"] for r in ok)
    small = [r for r in rows if r["tasks"] <= data["proof_max_tasks"]]
    small_proven = [r for r in small if r["status"] in ("optimal", "infeasible")]
    infeasible = [r for r in rows if r.get("best") is None]
    lines += [
        "",
        "## Must show (issue 15)",
        "",
        f"- Robots that charge at least once in the best known schedules: "
        f"{charged:.0f} of {robots} ({100 * charged / max(1, robots):.1f} %; target >= "
        f"{100 * TARGET_CHARGED:.0f} %): **{'met' if charged >= TARGET_CHARGED * robots else 'not met'}**.",
        f"- Instances with at least {100 * TARGET_CHARGED:.0f} % of their robots charging: "
        f"{sum(r['charged_fraction'] >= TARGET_CHARGED for r in ok)} of {len(ok)}.",
        f"- References proven optimal for M <= {data['proof_max_tasks']}: {len(small_proven)} of "
        f"{len(small)}: **{'met' if len(small_proven) == len(small) else 'not met'}**.",
        f"- Instances without a schedule: {len(infeasible)}"
        + (
            " ("
            + ", ".join(
                f"N{r['robots']} M{r['tasks']} s{r['seed']}: {r['status']}" for r in infeasible
            )
            + ")"
            if infeasible
            else ""
        )
        + ".",
        "",
        "## Per instance",
        "",
        "| N | M | seed | best (ds) | by | best bound | by | status | gap % | proof s | charges | "
        "utilisation | runs (solver status obj/bound s) | load |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["robots"], r["tasks"], r["seed"])):
        runs = "; ".join(
            f"{x['solver']} {x['status']} {x['objective']}/{x['bound']} {x['wall_s']}"
            for x in r["runs"]
        )
        found = r.get("best") is not None
        charges = " ".join(map(str, r["charges"])) if found else "-"
        util = f"{r['utilisation']:.2f}" if found else "-"
        lines.append(
            f"| {r['robots']} | {r['tasks']} | {r['seed']} | {r.get('best') or '-'} | "
            f"{r.get('best_by', '-')} | {r['best_bound']} | {bound_by(r)} | {r['status']} | "
            f"{r.get('gap', '-')} | {r.get('proof_s') or '-'} | {charges} | {util} | "
            f"{runs} | {r['load']} |"
        )
    return "\n".join(lines) + "\n"


def merge(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """One data set from runs split by process (same knobs): rows, commands, summed wall time."""
    knobs = {json.dumps(part["knobs"], sort_keys=True) for part in parts}
    if len(knobs) > 1:
        raise ValueError(f"cannot merge runs with different knobs: {sorted(knobs)}")
    return {
        "rows": [row for part in parts for row in part["rows"]],
        "command": "`; `".join(part["command"] for part in parts),
        "knobs": parts[0]["knobs"],
        "proof_max_tasks": parts[0]["proof_max_tasks"],
        "wall_s": round(sum(part["wall_s"] for part in parts), 1),
    }


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="python -m benchmarks.scenario_c", description=__doc__)
    p.add_argument("--robots", type=int, nargs="+", default=[4, 6])
    p.add_argument("--tasks", type=int, nargs="+", default=[10, 12, 14, 16, 20, 30, 40])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--knobs", type=json.loads, default={}, help="generator knobs (JSON)")
    p.add_argument("--ig-seconds", type=float, default=3.0)
    p.add_argument("--proof-seconds", type=float, default=60.0)
    p.add_argument("--bound-seconds", type=float, default=15.0)
    p.add_argument("--proof-max-tasks", type=int, default=16)
    p.add_argument("--lp-seconds", type=float, default=10.0)
    p.add_argument("--resume", action="store_true")
    p.add_argument("-o", "--output", type=Path)
    p.add_argument("--report", type=Path, help="write the Markdown here")
    p.add_argument("--merge", type=Path, nargs="+", help="run nothing: report these JSON files")
    args = p.parse_args(argv)
    if args.merge:
        data = merge([json.loads(path.read_text()) for path in args.merge])
        if args.output:
            write_atomic(args.output, json.dumps(data, indent=1) + "\n")
    else:
        old = json.loads(args.output.read_text()) if args.resume and args.output else None
        data = old or {"rows": [], "wall_s": 0.0}
        data.update(
            command="python -m benchmarks.scenario_c " + " ".join(argv),
            knobs=args.knobs,
            proof_max_tasks=args.proof_max_tasks,
        )
        done = {(r["robots"], r["tasks"], r["seed"]) for r in data["rows"]}
        for n in args.robots:
            for m in args.tasks:
                for seed in args.seeds:
                    if (n, m, seed) in done:
                        continue
                    t0 = time.perf_counter()
                    row = run_instance(n, m, seed, args.knobs, args)
                    data["rows"].append(row)
                    data["wall_s"] = round(data["wall_s"] + time.perf_counter() - t0, 1)
                    print(
                        f"N{n} M{m} s{seed}: {row['status']} best {row.get('best')} bound "
                        f"{row['best_bound']} proof {row.get('proof_s')} charged "
                        f"{row.get('charged_fraction')} load {row['load']}",
                        flush=True,
                    )
                    if args.output:
                        write_atomic(args.output, json.dumps(data, indent=1) + "\n")
    text = report(data) if data["rows"] else ""
    print(text)
    if args.report:
        write_atomic(args.report, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
