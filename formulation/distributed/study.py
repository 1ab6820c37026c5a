"""The swarm study's config model, its cases and its row functions (``easdst swarm compare``).

The study runs on the one study engine (:mod:`easdst.bench.engine`, application layer): it
loads the TOML into :class:`SwarmStudyConfig`, runs the centralised references then the
distributed cases (keys from :func:`case_key`) and stores every row in ``DIR/runs.sqlite``
with ``--resume``. Config (``bench/swarm-*.toml``; every key optional except
``[instances].seeds``)::

    name = "swarm-quick"
    methods = [["full", "mgm"], ["full", "dsa"], ["event", "mgm"], ["sensing", "dsa"]]
    [instances]     # generator knobs (formulation.distributed.generator.generate), plus seeds
    devices = 4
    seeds = [1, 2]
    [centralised]   # solver = "cpsat" | "milp", time_limit (s)
    [algorithm]     # MethodConfig fields shared by every method (max_rounds, period, ...)
    [sweep]         # period = [...] (periodic/mgm), sensing_noise = [...] (sensing/dsa),
                    # forecast_error = [...] (every method, instances regenerated)

Phase 1 solves the centralised reference of every instance, phase 2 runs every distributed
case; each finished run is one row in ``DIR/runs.sqlite`` at once. Cases are
pure functions of their description (seeded DSA and noise, single-worker CP-SAT bounded by
deterministic time), so ``--workers 1`` (in process) and a ``distributed.LocalCluster`` give
the same numbers; only the wall times differ.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import fields
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictInt, model_validator

from formulation.distributed.algorithm import MethodConfig, run_distributed
from formulation.distributed.centralised import solve_centralised
from formulation.distributed.generator import generate
from formulation.distributed.messages import PlanMessage, encode
from formulation.distributed.simulator import execute

DEFAULT_METHODS = (
    ("full", "mgm"),
    ("full", "dsa"),
    ("periodic", "mgm"),
    ("event", "mgm"),
    ("event", "dsa"),
    ("sensing", "dsa"),
    ("none", "dsa"),
)


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid")


class InstanceKnobs(_Block):
    """``[instances]``: generator knobs (:func:`formulation.distributed.generator.generate`)
    shared by every instance, and the generator seeds (one instance each)."""

    seeds: list[StrictInt] = Field(min_length=1)
    devices: int | None = None
    slots: int | None = None
    subtasks_per_device: int | None = None
    coupling: float | None = None
    harvest: float | None = None
    forecast_error: float | None = None
    profile: str | None = None
    radius: float | None = None
    tx_energy_per_kib: int | None = None
    obs_energy: int | None = None

    def knobs(self) -> dict[str, Any]:
        return self.model_dump(exclude={"seeds"}, exclude_none=True)


class CentralisedBlock(_Block):
    """``[centralised]``: the reference solver and its time limit (s)."""

    solver: Literal["cpsat", "milp"] = "cpsat"
    time_limit: float = Field(default=60.0, gt=0)


class SweepBlock(_Block):
    """``[sweep]``: one-parameter sweeps beside the base methods."""

    period: list[StrictInt] = Field(default_factory=list)
    sensing_noise: list[float] = Field(default_factory=list)
    forecast_error: list[float] = Field(default_factory=list)


class SwarmStudyConfig(_Block):
    """A swarm study TOML file (module docstring). ``[algorithm]`` holds
    :class:`~formulation.distributed.algorithm.MethodConfig` fields shared by every method."""

    name: str = "swarm"
    methods: list[tuple[str, str]] = Field(default_factory=lambda: list(DEFAULT_METHODS))
    instances: InstanceKnobs
    centralised: CentralisedBlock = Field(default_factory=CentralisedBlock)
    algorithm: dict[str, Any] = Field(default_factory=dict)
    sweep: SweepBlock = Field(default_factory=SweepBlock)

    @model_validator(mode="after")
    def _known_algorithm_keys(self) -> SwarmStudyConfig:
        known = {f.name for f in fields(MethodConfig)}
        bad = sorted(set(self.algorithm) - known)
        if bad:
            raise ValueError(f"unknown algorithm key {bad[0]!r} (use {sorted(known)})")
        cases(self)  # every method setting is checked before anything runs
        return self


def cases(cfg: SwarmStudyConfig) -> tuple[list[dict], list[dict]]:
    """Expand a config into centralised cases and distributed cases (plain dicts)."""
    knobs, seeds = cfg.instances.knobs(), cfg.instances.seeds
    algo = dict(cfg.algorithm)
    central = cfg.centralised.model_dump()
    refs: list[dict] = []
    runs: list[dict] = []

    def add_instance(seed: int, sweep_name: str, value: float | None, extra: dict) -> dict:
        gen = {**knobs, **extra, "seed": seed}
        key = {"generator": gen, "sweep": sweep_name, "sweep_value": value}
        refs.append({**key, "centralised": central, "study": cfg.name})
        return key

    def add_run(key: dict, obs: str, rule: str, extra: dict) -> None:
        params = {**algo, **extra, "observation": obs, "rule": rule}
        MethodConfig(**params)  # validate now
        runs.append({**key, "method": params, "study": cfg.name})

    for seed in seeds:
        base = add_instance(seed, "base", None, {})
        for obs, rule in cfg.methods:
            add_run(base, obs, rule, {})
        for p in cfg.sweep.period:
            add_run(
                {**base, "sweep": "period", "sweep_value": float(p)},
                "periodic",
                "mgm",
                {"period": int(p)},
            )
        for eps in cfg.sweep.sensing_noise:
            add_run(
                {**base, "sweep": "sensing_noise", "sweep_value": float(eps)},
                "sensing",
                "dsa",
                {"sensing_noise": float(eps)},
            )
        for err in cfg.sweep.forecast_error:
            key = add_instance(seed, "forecast_error", float(err), {"forecast_error": float(err)})
            for obs, rule in cfg.methods:
                add_run(key, obs, rule, {})
    return refs, runs


def case_key(case: dict) -> str:
    """A case's identity in the run store: its instance, sweep point and method settings."""
    ident = {k: case.get(k) for k in ("generator", "sweep", "sweep_value", "method")}
    digest = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
    method = case.get("method")
    label = f"{method['observation']}/{method['rule']}" if method else "centralised"
    return f"seed{case['generator']['seed']}|{case['sweep']}|{label}|{digest}"


def _instance_row(case: dict, inst) -> dict:
    gen = case["generator"]
    return {
        "study": case["study"],
        "instance": inst.name,
        "seed": gen["seed"],
        "devices": len(inst.devices),
        "slots": inst.slots,
        "sweep": case["sweep"],
        "sweep_value": case["sweep_value"],
    }


def run_reference(case: dict) -> dict:
    """Phase 1: the centralised optimum (or bound) of one instance."""
    inst = generate(**case["generator"])
    c = case["centralised"]
    res = solve_centralised(inst, c.get("solver", "cpsat"), float(c.get("time_limit", 60.0)))
    ex = execute(inst, res.plan)
    # What a coordinator would need (reported, not charged): every device uploads its data,
    # the coordinator returns every plan.
    up = sum(
        len(encode(PlanMessage(i, -1, 0, _device_payload(inst, i))))
        for i in range(len(inst.devices))
    )
    down = sum(
        len(
            encode(
                PlanMessage(
                    -1,
                    i,
                    0,
                    tuple((k, s) for k in inst.subtasks_of[i] if (s := res.plan[k]) is not None),
                )
            )
        )
        for i in range(len(inst.devices))
    )
    return {
        **_instance_row(case, inst),
        "ref_key": _ref_key(case),
        "method": "centralised",
        "rule": res.solver,
        "label": f"centralised/{res.solver}",
        "status": res.status,
        "objective": ex.objective,
        "reference": res.bound,
        "gap": res.gap,
        "messages": 2 * len(inst.devices),
        "plan_messages": 2 * len(inst.devices),
        "gain_messages": 0,
        "bytes": up + down,
        "rounds": 1,
        "staleness": 0.0,
        "belief_error": 0.0,
        "overhead_energy": 0,
        "observations": 0,
        "brownouts": ex.brownouts,
        "dropped": ex.dropped,
        "solve_s": res.runtime_s,
        "local_solve_median_s": res.runtime_s,
        "local_solve_max_s": res.runtime_s,
        "trace": [],
    }


def _device_payload(inst, i: int) -> tuple[tuple[int, int], ...]:
    """A device's data as integer pairs (forecast per slot, subtask fields) for byte counting."""
    pairs = [(t, h) for t, h in enumerate(inst.planning_harvest(i))]
    for k in inst.subtasks_of[i]:
        s = inst.subtasks[k]
        pairs += [(k, s.duration), (k, s.energy), (k, s.release), (k, s.deadline), (k, s.utility)]
    return tuple(pairs)


def run_case(case: dict, reference: float) -> dict:
    """Phase 2: one distributed run, executed and scored against ``reference``."""
    inst = generate(**case["generator"])
    cfg = MethodConfig(**case["method"])
    res = run_distributed(inst, cfg)
    ex = execute(inst, res.plan, res.overhead)
    return {
        **_instance_row(case, inst),
        "method": cfg.observation,
        "rule": cfg.rule,
        "label": cfg.label,
        "status": "converged" if res.converged else "round_cap",
        "objective": ex.objective,
        "reference": reference,
        "gap": (reference - ex.objective) / reference if reference > 0 else 0.0,
        "messages": sum(res.messages.values()),
        "plan_messages": res.messages["plan"],
        "gain_messages": res.messages["gain"],
        "bytes": sum(res.bytes.values()),
        "rounds": res.rounds,
        "staleness": res.staleness,
        "belief_error": res.belief_error,
        "overhead_energy": int(sum(res.overhead)),
        "observations": res.obs_count,
        "brownouts": ex.brownouts,
        "dropped": ex.dropped,
        "solve_s": res.wall_s,
        "local_solve_median_s": float(np.median(res.solve_times)),
        "local_solve_max_s": float(np.max(res.solve_times)),
        "trace": res.trace,
    }


def _ref_key(case: dict) -> str:
    return repr(sorted(case["generator"].items()))
