"""Certified gaps at paper scale (issue 13): ``lbbd`` against its bound, beside CP-SAT and MILP.

Run as ``python -m benchmarks.certified_gap [--part a b validation frontier] [--solvers lbbd
cpsat milp] [--time-limit 60] [-o results/exact/certified_gap.json]``.

Instances (``easdst.generate``, seed 0): Scenario A (preset ``paper-a``, N = 6, M = 10..80
step 5), Scenario B (``paper-b``, M = 100, N from ``--robots-b``, default 6 10 16 20), the
validation case (``paper-validation``), and the frontier (``random`` preset with short
batteries, N = 4, M from ``--frontier-tasks``, :data:`benchmarks.exact_frontier.FRONTIER_KNOBS`).
Variant fixed/full/EA throughout. Each solver runs once per instance with ``--time-limit``
seconds (wall time), one thread, from its default start (greedy for all three). Per row: status,
objective, the solver's own bound, the best bound over the ladder and every solver of the
instance, and two gaps: the solver's own (objective vs its bound) and the certified one
(objective vs the best valid bound known).

``--param SOLVER:KEY=VALUE`` passes a parameter to one solver, e.g. ``--param lbbd:warm_ig=5``
(the registry's ``ig -> lbbd`` chain: ``ig`` for 5 s of the same 60 s, then ``lbbd`` from its
schedule). ``ig``'s Numba kernels compile on the first call of a process (measured 45-110 s
at load 4-8); with ``warm_ig`` the benchmark compiles them once on a tiny instance before the
first timed solve, so no row pays for compilation (``lbbd``'s own kernels are warmed the same
way by the first row's ladder).

Every schedule passes :func:`easdst.verify.verify` (through :func:`easdst.solvers.solve`).
Rows are appended to the JSON file as they finish; ``--resume`` skips (instance, solver) pairs
already there, so a long run can be split. :func:`report` writes the Markdown table.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import time
from pathlib import Path
from typing import Any

from benchmarks.exact_frontier import FRONTIER_KNOBS
from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance
from easdst.generate import generate
from easdst.result import Variant, write_atomic
from easdst.solvers import solve
from formulation.bounds import best_bound, bound_ladder

VARIANT = Variant("fixed", "full", "aware")
TARGETS = {"a": 2.0, "b": 5.0, "validation": 5.0}


def instances(args: argparse.Namespace) -> list[tuple[str, str, CompiledInstance]]:
    """(part, name, compiled) for every instance the arguments ask for."""
    out = []
    if "a" in args.part:
        for m in args.tasks_a:
            out.append(("a", f"A-m{m}", compile_instance(generate("paper-a", tasks=m, seed=0))))
    if "b" in args.part:
        for n in args.robots_b:
            out.append(("b", f"B-n{n}", compile_instance(generate("paper-b", robots=n, seed=0))))
    if "validation" in args.part:
        out.append(
            ("validation", "validation", compile_instance(generate("paper-validation", seed=0)))
        )
    if "frontier" in args.part:
        for m in args.frontier_tasks:
            inst = generate("random", robots=4, tasks=m, seed=0, **FRONTIER_KNOBS)
            out.append(("frontier", f"F-n4-m{m}", compile_instance(inst)))
    return out


def _load(path: Path | None) -> dict[str, Any]:
    if path is not None and path.exists():
        return json.loads(path.read_text())
    return {"rows": [], "ladder": {}}


def _save(path: Path | None, data: dict[str, Any]) -> None:
    if path is not None:
        write_atomic(path, json.dumps(data, indent=1) + "\n")


def solver_params(pairs: list[str]) -> dict[str, dict[str, Any]]:
    """``["lbbd:warm_ig=5"]`` -> ``{"lbbd": {"warm_ig": 5.0}}`` (numbers and booleans parsed)."""
    out: dict[str, dict[str, Any]] = {}
    for pair in pairs:
        solver, _, kv = pair.partition(":")
        key, _, text = kv.partition("=")
        if not solver or not key or not text:
            raise SystemExit(f"--param wants SOLVER:KEY=VALUE, got {pair!r}")
        value: Any = text
        if text.lower() in ("true", "false"):
            value = text.lower() == "true"
        else:
            with contextlib.suppress(ValueError):
                value = float(text)
        out.setdefault(solver, {})[key] = value
    return out


def _warm_up_ig() -> None:
    """Compile ``ig``'s Numba kernels once (not timed: see the module docstring)."""
    from easdst.compiled import synthetic

    solve(synthetic(seed=1, robots=2, tasks=4), "ig", VARIANT, time_limit=0.2, seed=0)


def run(args: argparse.Namespace) -> dict[str, Any]:
    data = _load(args.output if args.resume else None)
    data["command"] = "python -m benchmarks.certified_gap " + " ".join(args.argv)
    done = {(r["instance"], r["solver"]) for r in data["rows"]}
    params = solver_params(args.param)
    if any("warm_ig" in p for p in params.values()):
        _warm_up_ig()
    for part, name, compiled in instances(args):
        if name not in data["ladder"]:
            rungs = bound_ladder(compiled, VARIANT, lp_seconds=120)
            data["ladder"][name] = {
                "part": part,
                "rungs": {b.name: b.value for b in rungs},
                "seconds": round(sum(b.seconds for b in rungs), 2),
                "best": best_bound(rungs).value,
            }
            _save(args.output, data)
        for solver in args.solvers:
            if (name, solver) in done:
                continue
            t0 = time.perf_counter()
            res = solve(
                compiled,
                solver,
                VARIANT,
                time_limit=args.time_limit,
                seed=0,
                workers=1,
                params=params.get(solver),
            )
            wall = time.perf_counter() - t0
            row = {
                "part": part,
                "instance": name,
                "robots": compiled.n_robots,
                "tasks": compiled.n_tasks,
                "solver": solver,
                "status": res.status,
                "objective": res.objective,
                "bound": res.bound,
                "wall_s": round(wall, 1),
                "load": round(os.getloadavg()[0], 1),
            }
            if params.get(solver):
                row["params"] = params[solver]
            if (res.stats or {}).get("warm_ig"):
                row["warm_ig"] = res.stats["warm_ig"]
            data["rows"].append(row)
            _save(args.output, data)
            print(
                f"{name:12} {solver:6} {res.status:10} obj {res.objective} bound {res.bound} "
                f"{wall:.1f} s load {row['load']}",
                flush=True,
            )
    return data


def _gap(obj: int | None, bound: int | None) -> float | None:
    if obj is None or bound is None:
        return None
    return 100.0 * max(0, obj - bound) / max(obj, 1)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def report(data: dict[str, Any]) -> str:
    """The Markdown table: per instance, each solver's objective, own gap and certified gap."""
    rows = data["rows"]
    solvers = sorted({r["solver"] for r in rows}, key=["lbbd", "cpsat", "milp"].index)
    names = list(dict.fromkeys(r["instance"] for r in rows))
    lines = [
        "| instance | N | M | best bound | "
        + " | ".join(f"{s} obj / own gap / cert. gap" for s in solvers)
        + " | target |",
        "|---|---|---|---|" + "---|" * len(solvers) + "---|",
    ]
    for name in names:
        mine = {r["solver"]: r for r in rows if r["instance"] == name}
        any_row = next(iter(mine.values()))
        bounds = [r["bound"] for r in mine.values() if r["bound"] is not None]
        ladder = data["ladder"].get(name, {}).get("best")
        best = max(bounds + ([ladder] if ladder is not None else []))
        cells = []
        for s in solvers:
            r = mine.get(s)
            if r is None:
                cells.append("-")
                continue
            tag = " (opt)" if r["status"] == "optimal" else ""
            cells.append(
                f"{r['objective']}{tag} / {_fmt(_gap(r['objective'], r['bound']))} / "
                f"{_fmt(_gap(r['objective'], best))}"
            )
        target = TARGETS.get(any_row["part"])
        lines.append(
            f"| {name} | {any_row['robots']} | {any_row['tasks']} | {best} | "
            + " | ".join(cells)
            + f" | {'-' if target is None else f'<= {target:g} %'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    import sys

    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="python -m benchmarks.certified_gap", description=__doc__)
    p.add_argument(
        "--part",
        nargs="+",
        default=["a", "b", "validation"],
        choices=["a", "b", "validation", "frontier"],
    )
    p.add_argument("--solvers", nargs="+", default=["lbbd", "cpsat", "milp"])
    p.add_argument("--tasks-a", type=int, nargs="+", default=list(range(10, 81, 5)))
    p.add_argument("--robots-b", type=int, nargs="+", default=[6, 10, 16, 20])
    p.add_argument("--frontier-tasks", type=int, nargs="+", default=[10, 12, 14, 16])
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="SOLVER:KEY=VALUE",
        help="a solver parameter, e.g. lbbd:warm_ig=5 (repeatable)",
    )
    p.add_argument("--resume", action="store_true")
    p.add_argument("-o", "--output", type=Path)
    p.add_argument("--report", type=Path, help="write the Markdown table here")
    p.add_argument("--merge", type=Path, nargs="+", help="only report: merge these JSON files")
    args = p.parse_args(argv)
    args.argv = argv
    if args.merge:
        data: dict[str, Any] = {"rows": [], "ladder": {}}
        for path in args.merge:
            part = json.loads(path.read_text())
            data["rows"] += part["rows"]
            for name, entry in part["ladder"].items():  # every ladder is valid: keep the best
                have = data["ladder"].get(name)
                if have is None or (entry["best"] or 0) > (have["best"] or 0):
                    data["ladder"][name] = entry
    else:
        data = run(args)
    table = report(data) if data["rows"] else ""
    print(table)
    if args.report:
        write_atomic(args.report, table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
