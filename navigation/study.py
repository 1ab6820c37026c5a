"""A navigation study: many runs from a TOML config, through Dask, into SQLite (SPEC section 11).

Config (``bench/navigation-*.toml``)::

    [study]
    scenarios = ["base1", "base2"]   # or "all" (every Table 10 scenario)
    methods = ["qlearning", "exact", "ppo"]
    eh = [false, true]
    seed = 0
    workers = 2                       # 1 runs in-process, >1 a distributed.LocalCluster
    exact = "dp"                      # two-robot optimum: "dp" (joint DP) or "cpsat"
    cpsat_time_limit = 60
    episodes = 200                    # optional: override every Q-learning budget

    [ppo]
    scenarios = ["base1"]             # PPO runs only on these (the reference run trims PPO)
    timesteps = 2048                  # optional: override every PPO budget

Outputs in the output directory: ``runs.sqlite`` (one row per run), ``qtables/*.npy``
(float32, shape robots x cells x 4), and the report of :mod:`navigation.report`.
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

from navigation.cases import table10_scenarios
from navigation.runner import METHODS, run_one
from navigation.scenario import ScenarioError
from navigation.store import connect, write_run


def load_config(path: Path) -> dict:
    """Read and check a study config; errors name the file and field."""
    try:
        raw = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"cannot read config: {exc}", file=str(path)) from exc
    study = raw.get("study", {})
    known = table10_scenarios()
    names = study.get("scenarios", ["base1"])
    names = list(known) if names == "all" else list(names)
    for name in names:
        if name not in known:
            raise ScenarioError(
                f"unknown scenario {name!r}", file=str(path), field="study.scenarios"
            )
    methods = list(study.get("methods", ["qlearning", "exact"]))
    for m in methods:
        if m not in METHODS:
            raise ScenarioError(
                f"unknown method {m!r}",
                file=str(path),
                field="study.methods",
                fix=", ".join(METHODS),
            )
    ppo = raw.get("ppo", {})
    ppo_names = ppo.get("scenarios", names)
    ppo_names = names if ppo_names == "all" else list(ppo_names)
    return {
        "scenarios": names,
        "methods": methods,
        "eh": [bool(e) for e in study.get("eh", [False, True])],
        "seed": int(study.get("seed", 0)),
        "workers": int(study.get("workers", 1)),
        "exact": study.get("exact", "dp"),
        "cpsat_time_limit": float(study.get("cpsat_time_limit", 60)),
        "episodes": study.get("episodes"),
        "ppo_scenarios": ppo_names,
        "ppo_timesteps": ppo.get("timesteps"),
    }


def tasks_of(config: dict) -> list[dict]:
    """The runs of a study, PPO first (the longest), as keyword dicts for :func:`run_one`."""
    tasks = []
    for method in sorted(config["methods"], key=lambda m: m != "ppo"):
        for name in config["scenarios"]:
            if method == "ppo" and name not in config["ppo_scenarios"]:
                continue
            for eh in config["eh"]:
                tasks.append(
                    {
                        "scenario": name,
                        "method": method,
                        "use_eh": eh,
                        "seed": config["seed"],
                        "episodes": config["episodes"],
                        "ppo_timesteps": config["ppo_timesteps"],
                        "exact_method": config["exact"],
                        "cpsat_time_limit": config["cpsat_time_limit"],
                    }
                )
    return tasks


def _run_task(task: dict, common: dict) -> tuple[dict, dict]:
    """One run on a worker (the benchmark's executor: in-process or Dask)."""
    return task, run_one(**task, **common)


def run_study(config: dict, out: Path, cache_dir: Path | None = None, progress=None) -> Path:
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
    from easdst.bench.executor import make_executor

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
