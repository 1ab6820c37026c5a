"""The navigation study's config model and cases (SPEC section 11; ``easdst navigate study``).

It runs on the one study engine (:mod:`easdst.bench.engine`, application layer): the TOML is
loaded into :class:`NavigationStudyConfig`, every task of :func:`tasks_of` (key
:func:`task_key`) is one row of ``DIR/runs.sqlite``, with ``--resume``.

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

    seeds = 1                         # seeds per row: seed, seed + 1, ... (exact: one run)
    plan = "grid"                     # "grid": scenarios x methods x eh x seeds; "tables":
                                      # every table of the study (navigation.table_plan)
    objective = "study"               # "energy": run the energy-* variants (battery and
                                      # the energy-aware reward) of the scenarios listed

    [ppo]
    scenarios = ["base1"]             # PPO runs only on these (the reference run trims PPO)
    timesteps = 2048                  # optional: override every PPO budget
    fraction = 0.1                    # optional: this fraction of each scenario's budget
    seeds = 1                         # PPO seeds per row (default: the study's seeds)

    [battery]                         # optional, with objective = "energy": the battery
    capacity = 12                     # of every energy-* variant (default: cases.py's)
    initial = 8

    [energy]                          # optional: the energy-aware reward's constants
    step_cost = 1.0

    [tables]                          # plan = "tables" only (navigation.table_plan.TablePlan)
    t15_seeds = 10
    t15_seeds_big = 3
    energy_q_seeds = 5

Outputs in the output directory: ``runs.sqlite`` (one row per run), ``qtables/*.npy``
(float32, shape robots x cells x 4), and the report of :mod:`navigation.report`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt, field_validator

from navigation.cases import all_scenarios, table10_scenarios
from navigation.runner import METHODS
from navigation.table_plan import TablePlan, table_tasks


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid")


class StudyBlock(_Block):
    """``[study]``: scenarios (names of Table 10, or ``"all"``), methods, EH settings, seed."""

    scenarios: list[str] | Literal["all"] = Field(default_factory=lambda: ["base1"])
    methods: list[str] = Field(default_factory=lambda: ["qlearning", "exact"])
    eh: list[StrictBool] = Field(default_factory=lambda: [False, True])
    seed: StrictInt = Field(default=0, ge=0)
    workers: StrictInt = Field(default=1, ge=1)
    exact: Literal["auto", "dp", "bounds", "cpsat"] = "dp"
    cpsat_time_limit: float = Field(default=60.0, gt=0, allow_inf_nan=False)
    episodes: StrictInt | None = Field(default=None, ge=1)
    seeds: StrictInt = Field(default=1, ge=1)
    plan: Literal["grid", "tables"] = "grid"
    objective: Literal["study", "energy"] = "study"

    @field_validator("scenarios")
    @classmethod
    def _known_scenarios(cls, names: list[str] | str) -> list[str] | str:
        known = all_scenarios()
        for name in [] if names == "all" else names:
            if name not in known:
                raise ValueError(f"unknown scenario {name!r}")
        return names

    @field_validator("methods")
    @classmethod
    def _known_methods(cls, methods: list[str]) -> list[str]:
        for m in methods:
            if m not in METHODS:
                raise ValueError(f"unknown method {m!r} (use {', '.join(METHODS)})")
        return methods


class PPOBlock(_Block):
    """``[ppo]``: the scenarios PPO runs on (default: all of the study's) and its budget."""

    scenarios: list[str] | Literal["all"] | None = None
    timesteps: StrictInt | None = Field(default=None, ge=1)
    fraction: float | None = Field(default=None, gt=0, le=1)
    seeds: StrictInt | None = Field(default=None, ge=1)


class BatteryBlock(_Block):
    """``[battery]``: overrides of the energy variants' battery (navigation.scenario)."""

    capacity: StrictInt | None = Field(default=None, ge=1)
    initial: StrictInt | None = Field(default=None, ge=1)
    move_cost: StrictInt | None = Field(default=None, ge=0)
    harvest_gain: float | None = Field(default=None, ge=0)
    penalty_flat: float | None = None


class EnergyBlock(_Block):
    """``[energy]``: overrides of the energy-aware reward's constants."""

    reward_done: float | None = None
    step_cost: float | None = Field(default=None, gt=0)
    energy_value: float | None = Field(default=None, ge=0)


class TablesBlock(_Block):
    """``[tables]``: seeds of the parts of the tables plan that are not study rows."""

    t15_seeds: StrictInt = Field(default=10, ge=1)
    t15_seeds_big: StrictInt = Field(default=3, ge=1)
    energy_q_seeds: StrictInt = Field(default=5, ge=1)


class NavigationStudyConfig(_Block):
    """A navigation study TOML file (module docstring)."""

    study: StudyBlock = Field(default_factory=StudyBlock)
    ppo: PPOBlock = Field(default_factory=PPOBlock)
    battery: BatteryBlock = Field(default_factory=BatteryBlock)
    energy: EnergyBlock = Field(default_factory=EnergyBlock)
    tables: TablesBlock = Field(default_factory=TablesBlock)

    def plan(self) -> dict:
        """The resolved study (the dict :func:`tasks_of` expands; written to config.json)."""
        known = table10_scenarios()
        st = self.study
        names = list(known) if st.scenarios == "all" else list(st.scenarios)
        ppo_names = self.ppo.scenarios if self.ppo.scenarios is not None else names
        ppo_names = names if ppo_names == "all" else list(ppo_names)
        if st.objective == "energy":
            names = [n if n.startswith("energy-") else f"energy-{n}" for n in names]
            ppo_names = [n if n.startswith("energy-") else f"energy-{n}" for n in ppo_names]
        overrides = {
            "battery": {k: v for k, v in self.battery.model_dump().items() if v is not None},
            "energy": {k: v for k, v in self.energy.model_dump().items() if v is not None},
        }
        return {
            "plan": st.plan,
            "seeds": st.seeds,
            "ppo_seeds": self.ppo.seeds or st.seeds,
            "ppo_fraction": self.ppo.fraction,
            "tables": self.tables.model_dump(),
            "overrides": {k: v for k, v in overrides.items() if v},
            "scenarios": names,
            "methods": list(st.methods),
            "eh": [bool(e) for e in st.eh],
            "seed": st.seed,
            "workers": st.workers,
            "exact": st.exact,
            "cpsat_time_limit": float(st.cpsat_time_limit),
            "episodes": st.episodes,
            "ppo_scenarios": ppo_names,
            "ppo_timesteps": self.ppo.timesteps,
        }


def _tables_tasks(config: dict) -> list[dict]:
    t = config["tables"]
    plan = TablePlan(
        q_seeds=config["seeds"],
        ppo_seeds=config["ppo_seeds"],
        ppo_fraction=config["ppo_fraction"] or 1.0,
        t15_seeds=t["t15_seeds"],
        t15_seeds_big=t["t15_seeds_big"],
        energy_q_seeds=t["energy_q_seeds"],
    )
    return table_tasks(plan)


def _ppo_budget(config: dict, name: str) -> int | None:
    if config["ppo_timesteps"]:
        return config["ppo_timesteps"]
    if config.get("ppo_fraction"):
        steps = all_scenarios()[name].train.ppo_timesteps * config["ppo_fraction"]
        return max(2048, int(steps))
    return None


def tasks_of(config: dict) -> list[dict]:
    """The runs of a study, PPO first (the longest), as keyword dicts for :func:`run_one`.

    With several seeds every (scenario, method, EH) runs once per seed, except ``exact``
    (deterministic: seed ``seed`` only). ``plan = "tables"`` expands
    :func:`navigation.table_plan.table_tasks` instead of the grid.
    """
    if config.get("plan") == "tables":
        return _tables_tasks(config)
    tasks = []
    overrides = config.get("overrides") or {}
    for method in sorted(config["methods"], key=lambda m: m != "ppo"):
        if method == "exact":
            seeds = 1
        else:
            seeds = config["ppo_seeds"] if method == "ppo" else config.get("seeds", 1)
        for name in config["scenarios"]:
            if method == "ppo" and name not in config["ppo_scenarios"]:
                continue
            ehs = [True] if name.startswith("energy-") else config["eh"]
            for eh in ehs:
                for seed in range(config["seed"], config["seed"] + seeds):
                    task = {
                        "scenario": name,
                        "method": method,
                        "use_eh": eh,
                        "seed": seed,
                        "episodes": config["episodes"],
                        "ppo_timesteps": _ppo_budget(config, name),
                        "exact_method": config["exact"],
                        "cpsat_time_limit": config["cpsat_time_limit"],
                    }
                    if overrides:
                        task["overrides"] = overrides
                    tasks.append(task)
    return tasks


def task_key(task: dict) -> str:
    """A run's identity in the store: scenario, method, EH setting, seed."""
    return f"{task['scenario']}|{task['method']}|eh={int(bool(task['use_eh']))}|seed={task['seed']}"
