"""The study's KPI: success rate of collaborative execution under noise (SPEC section 8).

For each instance, plans are made by greedy dispatch, GA (S = 100, paper settings) and CP-SAT
(a deterministic budget), energy-aware (EA) and energy-unaware (EU), then executed ``--trials``
times by the stochastic simulator (:mod:`easdst.simulate`, ``noise=paper``). A trial succeeds
when every task is done and no robot runs flat. The source claims > 99 % over 1,000 trials
(KPI > 95 %). Prediction errors are the "N robots" column of the source's Table 1.

    python -m benchmarks.kpi --trials 1000 -o results/simulation/README.md
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from easdst.compile import load_compiled
from easdst.result import Variant, write_atomic
from easdst.simulate import Noise, all_column, simulate
from easdst.solvers import solve

INSTANCES = (
    "instances/paper/validation.json",
    "instances/paper/scenario-a-m20.json",
    "instances/paper/scenario-a-m40.json",
    "instances/small/charger-cap1-r2-t6-s6.json",
)
PLANS: tuple[tuple[str, dict[str, Any], dict[str, Any]], ...] = (
    ("greedy", {}, {}),
    ("ga", {"population": 100, "iterations": 100, "stall": 15}, {}),
    ("cpsat", {"max_deterministic_time": 20.0}, {}),
)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    lines = [
        "# KPI: success of collaborative execution under the source's noise",
        "",
        f"Made by `python -m benchmarks.kpi --trials {args.trials}"
        + (f" -o {args.output}`" if args.output else "`")
        + ". Noise `paper`: static power Normal(6.357, 0.343) W per leg and task, 5.7 % "
        "actuation error, congestion delays (mean 5 % of each leg). Success: all tasks done, no "
        "robot at 0. EU plans run with the reactive 10 % rule.",
        "",
        "| instance | plan | energy | planned (s) | success (%) | depletions | deadline-miss trials "
        "| time error (%) | energy error (%) | MC time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    t_all = time.perf_counter()
    for path in INSTANCES:
        compiled = load_compiled(path)
        for solver, params, _ in PLANS:
            for energy in ("aware", "unaware"):
                res = solve(
                    compiled,
                    solver,
                    Variant("fixed", "full", energy),
                    params=params,
                    time_limit=300,
                )
                if res.schedule is None:
                    lines.append(f"| {compiled.name} | {solver} | {energy} | no plan | | | | | | |")
                    continue
                t0 = time.perf_counter()
                rep = simulate(
                    compiled, res, trials=args.trials, noise=Noise.named("paper"), seed=0
                )
                mc = time.perf_counter() - t0
                col = all_column(compiled.n_robots)
                te, ee = (
                    rep.time_error.get(col, (float("nan"), 0)),
                    rep.energy_error.get(col, (float("nan"), 0)),
                )
                lines.append(
                    f"| {compiled.name} | {solver} | {'EA' if energy == 'aware' else 'EU'} | "
                    f"{(res.objective or 0) / 10:.1f} | {100 * rep.success_rate:.1f} | "
                    f"{rep.depletions} | {rep.deadline_miss_trials} | {te[0]:.2f} | {ee[0]:.2f} | "
                    f"{mc:.1f} |"
                )
                print(lines[-1], flush=True)
    lines += ["", f"Total wall time: {time.perf_counter() - t_all:.0f} s.", ""]
    if args.output:
        write_atomic(args.output, "\n".join(lines))


if __name__ == "__main__":
    main()
