"""A tiny synthetic study store with known answers (for the study tables, claims and figures).

Two sizes (M = 10, 20) with ``seeds`` instances each; per instance and variant a reference
(proven optimal on M = 10, a best bound 10 % below on M = 20) and runs of APSO, PSO, GA at
paper settings (stall 15), GA under the fair protocol (stall 0), IG and greedy, EA and EU. By
construction GA is the most accurate paper heuristic, APSO the fastest, EA plans execute about
15 % faster than EU plans, every run succeeds, and IG lands 1 % above the optimum.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from easdst.bench.store import ReferenceRow, ResultStore, RunRow

EA, EU = "fixed/full/EA", "fixed/EU"
# algorithm -> (solver, params, ARE-ish offset above the reference, runtime s)
METHODS = {
    "APSO": ("apso", {"population": 100, "iterations": 100, "stall": 15}, 0.08, 0.2),
    "PSO": ("pso", {"population": 100, "iterations": 100, "stall": 15}, 0.07, 0.5),
    "GA": ("ga", {"population": 100, "iterations": 100, "stall": 15}, 0.03, 0.6),
    "GA-fair": ("ga", {"population": 100, "stall": 0, "seed_greedy": True}, 0.02, 2.0),
    "IG": ("ig", {}, 0.01, 2.0),
    "GREEDY": ("greedy", {}, 0.12, 0.01),
}


def make_study_store(
    path: Path, *, seeds: int = 6, runs: int = 3, name: str = "study-t", kind: str = "preset"
) -> Path:
    """Write the store (see the module docstring) and return its path; ``kind`` is what the
    stored config says the instances are (``preset``: generator seeds, ``file``: files)."""
    rng = np.random.default_rng(5)
    ids = [f"paper-a-m{m}-s{s}" for m in (10, 20) for s in range(seeds)]
    config = {"instances": [{"id": i, "kind": kind, "options": {}} for i in ids]}
    meta = {"name": name, "planned_runs": "0", "config_normalised": json.dumps(config)}
    store = ResultStore.create(path, "h", meta)
    with store:
        for m in (10, 20):
            for s in range(seeds):
                inst = f"paper-a-m{m}-s{s}"
                store.put_instance(
                    inst, {"digest": inst, "n_robots": 6, "n_tasks": m, "n_orders": m // 10}
                )
                opt = 1000 * m + 37 * s
                for variant, energy in ((EA, "EA"), (EU, "EU")):
                    base = opt if energy == "EA" else int(opt * 0.95)
                    if m == 10:
                        ref = ReferenceRow(inst, variant, energy, "lbbd", "optimal", base, base)
                    else:
                        ref = ReferenceRow(
                            inst, variant, energy, "lbbd", "time_limit", base, int(base * 0.9)
                        )
                    store.put_reference(ref)
                    _runs(store, rng, inst, variant, energy, base, runs)
    return path


def _runs(store, rng, inst, variant, energy, base, runs) -> None:
    for alg, (solver, params, offset, seconds) in METHODS.items():
        count = 1 if solver == "greedy" else runs
        for k in range(count):
            noise = 0.0 if solver == "greedy" else float(rng.uniform(0.0, 0.01))
            obj = int(round(base * (1 + offset + noise)))
            executed = obj if energy == "EA" else int(obj / 0.95 / 0.85)  # EA 15 % shorter
            store.put_run(
                RunRow(
                    key=f"{inst}|{alg}||{variant}|{k}",
                    config_hash="h",
                    instance=inst,
                    algorithm=alg,
                    solver=solver,
                    setting="",
                    params=params,
                    variant=variant,
                    energy=energy,
                    run=k,
                    seed=k,
                    status="feasible",
                    objective=obj,
                    planned_makespan=obj,
                    executed_makespan=executed,
                    failures=0,
                    runtime_s=seconds * float(rng.uniform(0.9, 1.1)),
                    verified=1,
                    incumbents=[[0.0, obj * 1.2], [seconds / 2, obj * 1.05], [seconds, obj]],
                )
            )
