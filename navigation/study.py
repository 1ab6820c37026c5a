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

    [ppo]
    scenarios = ["base1"]             # PPO runs only on these (the reference run trims PPO)
    timesteps = 2048                  # optional: override every PPO budget

Outputs in the output directory: ``runs.sqlite`` (one row per run), ``qtables/*.npy``
(float32, shape robots x cells x 4), and the report of :mod:`navigation.report`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, field_validator

from navigation.cases import table10_scenarios
from navigation.runner import METHODS


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid")


class StudyBlock(_Block):
    """``[study]``: scenarios (names of Table 10, or ``"all"``), methods, EH settings, seed."""

    scenarios: list[str] | Literal["all"] = Field(default_factory=lambda: ["base1"])
    methods: list[str] = Field(default_factory=lambda: ["qlearning", "exact"])
    eh: list[bool] = Field(default_factory=lambda: [False, True])
    seed: StrictInt = Field(default=0, ge=0)
    workers: StrictInt = Field(default=1, ge=1)
    exact: Literal["dp", "cpsat"] = "dp"
    cpsat_time_limit: float = Field(default=60.0, gt=0)
    episodes: StrictInt | None = Field(default=None, ge=1)

    @field_validator("scenarios")
    @classmethod
    def _known_scenarios(cls, names: list[str] | str) -> list[str] | str:
        known = table10_scenarios()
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


class NavigationStudyConfig(_Block):
    """A navigation study TOML file (module docstring)."""

    study: StudyBlock = Field(default_factory=StudyBlock)
    ppo: PPOBlock = Field(default_factory=PPOBlock)

    def plan(self) -> dict:
        """The resolved study (the dict :func:`tasks_of` expands; written to config.json)."""
        known = table10_scenarios()
        st = self.study
        names = list(known) if st.scenarios == "all" else list(st.scenarios)
        ppo_names = self.ppo.scenarios if self.ppo.scenarios is not None else names
        ppo_names = names if ppo_names == "all" else list(ppo_names)
        return {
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


def task_key(task: dict) -> str:
    """A run's identity in the store: scenario, method, EH setting, seed."""
    return f"{task['scenario']}|{task['method']}|eh={int(bool(task['use_eh']))}|seed={task['seed']}"
