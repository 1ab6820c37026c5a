"""The main job on an embedded default (``easdst demo``, what ``make demo`` runs).

One paper-like instance small enough for a proven optimum: the paper warehouse, 3 robots with
1.5 Wh batteries (so they must charge), a 300 s full charge on the one charger of capacity 1,
8 tasks in 2 orders. It is solved

* exactly, with CP-SAT (``sequence=fixed``, ``charging=full``: the decoder's own search space,
  so ORE compares like with like), in EA and in EU;
* with APSO, PSO and GA at the study's settings (S = 100, 100 iterations, stop after 15 equal
  bests), EA and EU, over a few seeds.

It runs through the benchmark's own engine (:func:`easdst.bench.runner.run_benchmark` on the
embedded config :func:`demo_config`: references first, then every heuristic run, one row each
in ``results/demo/results.sqlite``; every schedule passes :func:`easdst.verify.verify`), then
prints one table from the store (objective, ORE against the proven optimum of the same energy
mode, runtime, executed makespan of the EU plan under the reactive 10 % rule and its depletion
failures) and writes, under ``results/demo/``: the map PNG, the Gantt charts of the optimum and
of the best heuristic (re-solved from the stored seed: the store keeps numbers, not schedules),
and ``report.md``. ``easdst report results/demo/results.sqlite`` gives the full report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from easdst.bench.config import BenchConfig, parse_config
from easdst.bench.runner import run_benchmark
from easdst.bench.store import ReferenceRow, ResultStore
from easdst.compile import compile_instance
from easdst.compiled import CompiledInstance
from easdst.decoder import execute_eu
from easdst.errors import ScheduleBug
from easdst.generate import generate
from easdst.instance import save_instance
from easdst.metrics import relative_error
from easdst.result import Result, Variant, write_atomic
from easdst.solvers import solve

DEMO_INSTANCE: dict[str, Any] = {
    "preset": "random",
    "robots": 3,
    "tasks": 8,
    "orders": 2,
    "seed": 3,
    "battery_wh": 1.5,
    "full_charge_s": 300.0,
    "capacity": 1,
    "deadline_slack": 4.0,
    "charge_min": 0.2,
    "charge_max": 0.6,
    "name": "demo",
}
HEURISTICS = ("apso", "pso", "ga")
PAPER_PARAMS = {"population": 100, "iterations": 100, "stall": 15}


@dataclass
class DemoRow:
    solver: str
    energy: str
    best: int | None
    mean: float | None
    ore: float | None
    runtime_s: float
    executed: int | None
    failures: int | None
    result: Result | None


def build_instance() -> tuple[Any, CompiledInstance]:
    knobs = dict(DEMO_INSTANCE)
    preset = knobs.pop("preset")
    inst = generate(preset, **knobs)
    return inst, compile_instance(inst)


VARIANTS = {
    "aware": Variant("fixed", "full", "aware"),
    "unaware": Variant("fixed", "full", "unaware"),
}


#: CP-SAT's deterministic budget per reference (SPEC 13: the same proof on any machine and
#: load; it proves both optima in about 1 deterministic second).
DEMO_WORK = 30.0


def demo_config(runs: int, work: float = DEMO_WORK) -> BenchConfig:
    """The embedded benchmark config of the demo: one instance, CP-SAT references under a
    deterministic ``work`` budget, the study's three heuristics at paper settings in EA and
    EU, ``runs`` runs each."""
    knobs = {k: v for k, v in DEMO_INSTANCE.items() if k not in ("preset", "robots", "tasks")}
    knobs.pop("orders")
    knobs.pop("seed")
    return parse_config(
        {
            "name": "demo",
            "description": "easdst demo: the main job on an embedded default",
            "seed": 0,
            "runs": runs,
            "reference": {"solver": "cpsat", "work": work, "warm_start": True},
            "instances": [
                {
                    "preset": DEMO_INSTANCE["preset"],
                    "robots": DEMO_INSTANCE["robots"],
                    "tasks": DEMO_INSTANCE["tasks"],
                    "orders": DEMO_INSTANCE["orders"],
                    "seeds": [DEMO_INSTANCE["seed"]],
                    "knobs": knobs,
                    "label": "demo",
                }
            ],
            "algorithms": [
                {"solver": name, "variants": ["fixed/full/EA", "fixed/EU"], "params": PAPER_PARAMS}
                for name in HEURISTICS
            ],
        }
    )


def _exact_row(ref: ReferenceRow, energy: str, compiled: CompiledInstance, work: float) -> DemoRow:
    """A reference row, with its schedule re-solved (deterministic) for the Gantt chart and
    the EU execution."""
    res = solve(compiled, "cpsat", VARIANTS[energy], work=work, seed=0)
    executed = failures = None
    if energy == "unaware" and res.schedule is not None:
        run = execute_eu(compiled, res.schedule.assignment(compiled.n_tasks))
        executed, failures = run.makespan, run.failures
    return DemoRow(
        "cpsat",
        energy,
        ref.objective,
        ref.objective,
        0.0 if ref.proven else None,
        ref.runtime_s,
        executed,
        failures,
        res,
    )


def _heuristic_row(
    runs: list[dict[str, Any]],
    compiled: CompiledInstance,
    name: str,
    energy: str,
    reference: int | None,
) -> DemoRow:
    feasible = [r for r in runs if r["objective"] is not None]
    best = min(feasible, key=lambda r: (r["objective"], r["key"])) if feasible else None
    values = [int(r["objective"]) for r in feasible]
    mean = sum(values) / len(values) if values else None
    runtime = sum(r["runtime_s"] for r in runs) / len(runs)
    executed = failures = None
    if energy == "unaware" and best is not None:
        executed, failures = best["executed_makespan"], best["failures"]
    ore = None
    if best is not None and reference:
        ore = relative_error(int(best["objective"]), reference)
    result = None
    if best is not None:  # the same seed and params give the same schedule
        result = solve(
            compiled, name, VARIANTS[energy], seed=int(best["seed"]), params=best["params"]
        )
        if result.objective != best["objective"]:
            raise ScheduleBug(f"{name} re-run of {best['key']} gave {result.objective}")
    return DemoRow(
        name,
        energy,
        int(best["objective"]) if best else None,
        mean,
        ore,
        runtime,
        executed,
        failures,
        result,
    )


def run_demo(
    out_dir: Path = Path("results/demo"),
    runs: int = 5,
    work: float = DEMO_WORK,
    console: Any = None,
) -> list[DemoRow]:
    """Run the demo; write its files to ``out_dir``; return the table rows."""
    from rich.console import Console

    from easdst.plots.gantt import plot_gantt
    from easdst.plots.map import plot_instance

    con = console or Console()
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    inst, compiled = build_instance()
    save_instance(inst, out_dir / "instance.json")
    plot_instance(inst, out_dir / "map.png")
    con.print(
        f"[bold]Instance[/]: {compiled.n_robots} robots, {compiled.n_tasks} tasks, {compiled.n_orders} orders, "
        f"{compiled.n_chargers} charger (capacity {int(compiled.capacity[0])}), batteries "
        f"{DEMO_INSTANCE['battery_wh']} Wh"
    )
    store_path = out_dir / "results.sqlite"
    for stale in out_dir.glob("results.sqlite*"):  # the demo always starts afresh
        stale.unlink()
    config = demo_config(runs, work)
    with con.status(f"CP-SAT references (EA, EU), then APSO, PSO, GA x EA, EU x {runs} runs..."):
        run_benchmark(config, store_path, workers=1, command="easdst demo")
    with ResultStore.open(store_path) as store:
        refs = store.references()
        stored = store.runs()
    instance_id = config.instances[0].id
    rows: list[DemoRow] = []
    exact: dict[str, Result] = {}
    for energy, variant in VARIANTS.items():
        row = _exact_row(refs[(instance_id, variant.label())], energy, compiled, work)
        assert row.result is not None
        exact[energy] = row.result
        rows.append(row)
    for name in HEURISTICS:
        for energy, variant in VARIANTS.items():
            ref = refs[(instance_id, variant.label())]
            mine = [r for r in stored if r["solver"] == name and r["variant"] == variant.label()]
            rows.append(
                _heuristic_row(mine, compiled, name, energy, ref.objective if ref.proven else None)
            )
    _print_table(con, rows, runs)
    _write_files(out_dir, compiled, rows, exact, runs, time.perf_counter() - t0, plot_gantt)
    con.print(
        f"\nWrote {out_dir}/: results.sqlite, map.png, gantt-optimum.png, "
        "gantt-best-heuristic.png, report.md"
    )
    con.print(
        "\n[bold]Bigger runs[/]:\n"
        "  easdst generate --preset paper-a --tasks 40 -o a40.json\n"
        "  easdst solve a40.json --solver cpsat --work 60 -o a40-cpsat.json   # deterministic\n"
        "  easdst solve a40.json --solver apso --population 1000 -o a40-apso.json\n"
        "  easdst bench bench/quick.toml -o quick.sqlite && easdst report quick.sqlite\n"
        "  easdst bench bench/paper-scenario-a.toml   # the full Scenario A (long)"
    )
    return rows


def _fmt(value: Any, digits: int = 1) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _table_lines(rows: list[DemoRow]) -> list[list[str]]:
    out = []
    for r in rows:
        out.append(
            [
                r.solver,
                "EA" if r.energy == "aware" else "EU",
                _fmt(None if r.best is None else r.best / 10),
                _fmt(None if r.mean is None else r.mean / 10),
                _fmt(r.ore, 2),
                _fmt(r.runtime_s, 3),
                _fmt(None if r.executed is None else r.executed / 10)
                + (" †" if r.failures else ""),
                _fmt(r.failures),
            ]
        )
    return out


HEADER = [
    "solver",
    "energy",
    "best (s)",
    "mean (s)",
    "ORE (%)",
    "runtime (s)",
    "EU executed (s)",
    "EU failures",
]


def _print_table(con: Any, rows: list[DemoRow], runs: int) -> None:
    from rich.table import Table

    table = Table(title=f"Demo: makespan against the proven optimum ({runs} runs per heuristic)")
    for h in HEADER:
        table.add_column(h, justify="right" if h not in ("solver", "energy") else "left")
    for line in _table_lines(rows):
        table.add_row(*line)
    con.print(table)
    con.print(
        "† the executed EU plan did not finish: a robot ran flat (the reactive 10 % rule "
        "charges too late on these small batteries); its makespan counts only what ran."
    )


def _write_files(
    out_dir: Path,
    compiled: CompiledInstance,
    rows: list[DemoRow],
    exact: dict[str, Result],
    runs: int,
    wall: float,
    plot_gantt: Any,
) -> None:
    import matplotlib.pyplot as plt

    opt = exact["aware"]
    if opt.schedule is not None:
        fig = plot_gantt(
            opt.schedule, compiled, out_dir / "gantt-optimum.png", title="CP-SAT optimum"
        )
        plt.close(fig)
    ea = [r for r in rows if r.energy == "aware" and r.solver != "cpsat" and r.result is not None]
    best = min(ea, key=lambda r: r.best or 0) if ea else None
    if best is not None and best.result is not None and best.result.schedule is not None:
        fig = plot_gantt(
            best.result.schedule,
            compiled,
            out_dir / "gantt-best-heuristic.png",
            title=f"{best.solver.upper()}, best of {runs} runs",
        )
        plt.close(fig)
    lines = [
        "# easdst demo",
        "",
        f"Instance `{compiled.name}` ({compiled.n_robots} robots, {compiled.n_tasks} tasks, {compiled.n_orders} orders); "
        f"made by `easdst demo` in {wall:.0f} s.",
        "",
        f"CP-SAT status EA: {opt.status} (bound {opt.bound}), EU: {exact['unaware'].status}. "
        "ORE = |best - optimum| / optimum of the same energy mode (Eq 32), sequence fixed, full "
        "charging. EU executed: the energy-blind plan run with the reactive 10 % charging rule "
        "(† = a robot ran flat, so the plan did not finish).",
        "",
        "| " + " | ".join(HEADER) + " |",
        "|" + "---|" * len(HEADER),
    ]
    lines += ["| " + " | ".join(line) + " |" for line in _table_lines(rows)]
    lines += [
        "",
        "![map](map.png)",
        "",
        "![optimum](gantt-optimum.png)",
        "",
        "![best heuristic](gantt-best-heuristic.png)",
        "",
    ]
    write_atomic(out_dir / "report.md", "\n".join(lines))
