"""The swarm study's config model, its cases and its row functions (``easdst swarm compare``).

The study runs on the one study engine (:mod:`easdst.bench.engine`, application layer): it
loads the TOML into :class:`SwarmStudyConfig`, runs the centralised references then the
distributed cases (keys from :func:`case_key`) and stores every row in ``DIR/runs.sqlite``
with ``--resume``. Config (``bench/swarm-*.toml``; every key optional except
``[instances].seeds``)::

    name = "swarm-quick"
    methods = [["full", "mgm"], ["full", "dsa"], ["event", "mgm2"], ["sensing", "maxsum"],
               ["full", "mgm", "offline"]]   # [observation, rule] or [.., .., mode]
    [instances]     # generator knobs (formulation.distributed.generator.generate), plus seeds
    devices = [10, 20]   # one integer or a grid of device counts
    degree = 4           # mean neighbours: radius = sqrt(degree / (π N)) (else `radius`)
    seeds = [1, 2]
    [centralised]   # solver = "cpsat" | "milp", time_limit (s), reference =
                    # "clairvoyant" (true harvest: a bound for every method) | "forecast"
    [algorithm]     # MethodConfig fields shared by every method (mode, max_rounds, loss, ...)
    [sweep]         # period = [...] (periodic/mgm), sensing_noise = [...] (sensing/dsa),
                    # forecast_error = [...] (every method, instances regenerated),
                    # loss = [...] (every method, same instances)

Phase 1 solves the centralised reference of every instance, phase 2 runs every distributed
case; each finished run is one row in ``DIR/runs.sqlite`` at once. Distributed cases are
pure functions of their description (seeded DSA, offers, asynchrony, loss and noise; exact
enumerated local solves), so ``--workers 1`` (in process) and a ``distributed.LocalCluster``
give the same numbers. The centralised reference runs CP-SAT under a *wall-clock*
``time_limit``: where it proves optimality the reference is exact, elsewhere its bound (and so
every gap) can depend on the machine's load.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import fields, replace
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictInt, field_validator, model_validator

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

    seeds: list[Annotated[StrictInt, Field(ge=0)]] = Field(min_length=1)
    devices: int | list[int] | None = None
    degree: float | None = Field(default=None, gt=0)
    slots: int | None = None
    subtasks_per_device: int | None = None
    coupling: float | None = None
    harvest: float | None = None
    forecast_error: float | None = None
    profile: str | None = None
    radius: float | None = None
    obs_energy: int | None = None
    area_m: float | None = None
    unit_mj: float | None = None

    def knobs(self) -> dict[str, Any]:
        return self.model_dump(exclude={"seeds", "devices", "degree"}, exclude_none=True)

    def device_grid(self) -> list[int | None]:
        if self.devices is None:
            return [None]
        return [self.devices] if isinstance(self.devices, int) else list(self.devices)

    def generator(self, devices: int | None, seed: int) -> dict[str, Any]:
        """Generator arguments of one instance (the radius follows ``degree`` if given)."""
        gen = {**self.knobs(), "seed": seed}
        if devices is not None:
            gen["devices"] = devices
        if self.degree is not None:
            n = devices if devices is not None else 6
            gen["radius"] = round(math.sqrt(self.degree / (math.pi * n)), 6)
        return gen


class CentralisedBlock(_Block):
    """``[centralised]``: the reference solver and its time limit (s)."""

    solver: Literal["cpsat", "milp"] = "cpsat"
    time_limit: float = Field(default=60.0, gt=0, allow_inf_nan=False)
    reference: Literal["clairvoyant", "forecast"] = "clairvoyant"


class SweepBlock(_Block):
    """``[sweep]``: one-parameter sweeps beside the base methods."""

    period: list[StrictInt] = Field(default_factory=list)
    sensing_noise: list[float] = Field(default_factory=list)
    forecast_error: list[float] = Field(default_factory=list)
    loss: list[float] = Field(default_factory=list)


class SwarmStudyConfig(_Block):
    """A swarm study TOML file (module docstring). ``[algorithm]`` holds
    :class:`~formulation.distributed.algorithm.MethodConfig` fields shared by every method."""

    name: str = "swarm"
    methods: list[tuple[str, ...]] = Field(
        default_factory=lambda: [tuple(m) for m in DEFAULT_METHODS]
    )
    instances: InstanceKnobs
    centralised: CentralisedBlock = Field(default_factory=CentralisedBlock)
    algorithm: dict[str, Any] = Field(default_factory=dict)
    sweep: SweepBlock = Field(default_factory=SweepBlock)

    @field_validator("name")
    @classmethod
    def _plain_name(cls, name: str) -> str:
        if not name or name in (".", "..") or any(c in name for c in "/\\\0"):
            raise ValueError(f"{name!r} is not a plain name (no path separators)")
        return name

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
    seeds = cfg.instances.seeds
    algo = dict(cfg.algorithm)
    central = cfg.centralised.model_dump()
    refs: list[dict] = []
    runs: list[dict] = []

    def add_instance(
        n: int | None, seed: int, sweep_name: str, value: float | None, extra: dict
    ) -> dict:
        gen = {**cfg.instances.generator(n, seed), **extra}
        key = {"generator": gen, "sweep": sweep_name, "sweep_value": value}
        refs.append({**key, "centralised": central, "study": cfg.name})
        return key

    def add_run(key: dict, method: tuple, extra: dict) -> None:
        if len(method) not in (2, 3):
            raise ValueError(f"method {list(method)} is not [observation, rule(, mode)]")
        obs, rule, *mode = method
        params = {**algo, **extra, "observation": obs, "rule": rule}
        if mode:
            params["mode"] = mode[0]
        params.setdefault("seed", key["generator"]["seed"])
        MethodConfig(**params)  # validate now
        runs.append({**key, "method": params, "study": cfg.name})

    for n, seed in itertools.product(cfg.instances.device_grid(), seeds):
        base = add_instance(n, seed, "base", None, {})
        for method in cfg.methods:
            add_run(base, method, {})
        for loss in cfg.sweep.loss:
            for method in cfg.methods:
                add_run(
                    {**base, "sweep": "loss", "sweep_value": float(loss)}, method, {"loss": loss}
                )
        for p in cfg.sweep.period:
            add_run(
                {**base, "sweep": "period", "sweep_value": float(p)},
                ("periodic", "mgm"),
                {"period": int(p)},
            )
        for eps in cfg.sweep.sensing_noise:
            add_run(
                {**base, "sweep": "sensing_noise", "sweep_value": float(eps)},
                ("sensing", "dsa"),
                {"sensing_noise": float(eps)},
            )
        for err in cfg.sweep.forecast_error:
            key = add_instance(
                n, seed, "forecast_error", float(err), {"forecast_error": float(err)}
            )
            for method in cfg.methods:
                add_run(key, method, {})
    return refs, runs


def case_key(case: dict) -> str:
    """A case's identity in the run store: its instance, sweep point and method settings."""
    ident = {k: case.get(k) for k in ("generator", "sweep", "sweep_value", "method")}
    digest = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
    method = case.get("method")
    label = f"{method['observation']}/{method['rule']}" if method else "centralised"
    n = case["generator"].get("devices", "")
    return f"n{n}|seed{case['generator']['seed']}|{case['sweep']}|{label}|{digest}"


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
    planned = clairvoyant(inst) if c.get("reference", "clairvoyant") == "clairvoyant" else inst
    res = solve_centralised(planned, c.get("solver", "cpsat"), float(c.get("time_limit", 60.0)))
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
        "mode": c.get("reference", "clairvoyant"),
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


def clairvoyant(inst):
    """The instance with the true harvest as its forecast: its optimum bounds every method."""
    devices = tuple(replace(d, forecast=d.harvest) for d in inst.devices)
    return replace(inst, devices=devices, forecast_error=0.0)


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
    ex = res.execution
    per_device_round = [t for t in res.solve_times]
    return {
        **_instance_row(case, inst),
        "method": cfg.observation,
        "rule": cfg.rule,
        "label": cfg.label if cfg.mode == "online" else f"{cfg.label}/offline",
        "mode": cfg.mode,
        "loss": cfg.loss,
        "status": "converged" if res.converged else "round_cap",
        "objective": ex.objective,
        "reference": reference,
        "gap": _gap(reference, ex.objective),
        "messages": sum(res.messages.values()),
        "plan_messages": res.messages["plan"],
        "gain_messages": res.messages["gain"],
        "messages_by_kind": res.messages,
        "bytes": sum(res.bytes.values()),
        "frame_bytes": res.frame_bytes,
        "suppressed": res.suppressed + res.suppressed_rx,
        "suppressed_by_kind": res.suppressed_by_kind,
        "lost": res.lost,
        "rounds": res.rounds,
        "negotiations": res.epochs,
        "staleness": res.staleness,
        "belief_error": res.belief_error,
        "overhead_energy": int(sum(res.overhead)),
        "overhead_per_device": res.overhead,
        "observations": res.obs_count,
        "brownouts": ex.brownouts,
        "dropped": ex.dropped,
        "solve_s": res.wall_s,
        "round_s": float(np.mean(res.round_times)) if res.round_times else 0.0,
        "bytes_per_round": sum(res.bytes.values()) / max(res.rounds, 1),
        "local_solve_median_s": float(np.median(per_device_round)),
        "local_solve_max_s": float(np.max(per_device_round)),
        "trace": res.trace,
    }


def _gap(reference: float, objective: int) -> float | None:
    """``(reference − objective) / reference``; ``None`` without a finite reference."""
    if not math.isfinite(reference):
        return None
    return (reference - objective) / reference if reference > 0 else 0.0


def _ref_key(case: dict) -> str:
    return repr(sorted(case["generator"].items()))
