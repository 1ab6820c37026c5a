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

import tomllib
from pathlib import Path

from navigation.cases import table10_scenarios
from navigation.runner import METHODS
from navigation.scenario import ScenarioError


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
