"""``easdst swarm compare``: a TOML-configured study, run through Dask, stored in SQLite.

Config (``bench/swarm-*.toml``; every key optional except ``[instances].seeds``)::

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
case; each finished run is one row in ``DIR/runs.sqlite`` at once (:mod:`.store`). Cases are
pure functions of their description (seeded DSA and noise, single-worker CP-SAT bounded by
deterministic time), so ``--workers 1`` (in process) and a ``distributed.LocalCluster`` give
the same numbers; only the wall times differ.
"""

from __future__ import annotations

import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from formulation.distributed.algorithm import ConfigError, MethodConfig, run_distributed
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
_GENERATOR_KEYS = (
    "devices",
    "slots",
    "subtasks_per_device",
    "coupling",
    "harvest",
    "forecast_error",
    "profile",
    "radius",
    "tx_energy_per_kib",
    "obs_energy",
)


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a study config; errors name the file and the key."""
    p = Path(path)
    try:
        cfg = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError("file not found", file=str(p), fix="check the path") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML ({exc})", file=str(p), fix="fix the TOML") from None
    try:
        cases(cfg)  # validate everything before running anything
    except ConfigError as exc:
        raise ConfigError(exc.detail, file=str(p), field=exc.field, fix=exc.fix) from None
    return cfg


def _algorithm_defaults(cfg: dict[str, Any]) -> dict[str, Any]:
    known = {f.name for f in fields(MethodConfig)}
    algo = dict(cfg.get("algorithm", {}))
    bad = sorted(set(algo) - known)
    if bad:
        raise ConfigError(f"unknown key {bad[0]!r}", field="algorithm", fix=f"use {sorted(known)}")
    return algo


def _instance_knobs(cfg: dict[str, Any]) -> tuple[dict[str, Any], list[int]]:
    inst = dict(cfg.get("instances", {}))
    seeds = inst.pop("seeds", None)
    if not seeds or not all(isinstance(s, int) for s in seeds):
        raise ConfigError(
            "needs a list of integer seeds", field="instances.seeds", fix="seeds = [1]"
        )
    bad = sorted(set(inst) - set(_GENERATOR_KEYS))
    if bad:
        raise ConfigError(
            f"unknown key {bad[0]!r}", field="instances", fix=f"use {list(_GENERATOR_KEYS)}"
        )
    return inst, seeds


def cases(cfg: dict[str, Any]) -> tuple[list[dict], list[dict]]:
    """Expand a config into centralised cases and distributed cases (plain dicts)."""
    knobs, seeds = _instance_knobs(cfg)
    algo = _algorithm_defaults(cfg)
    methods = [tuple(m) for m in cfg.get("methods", DEFAULT_METHODS)]
    sweep = cfg.get("sweep", {})
    central = dict(cfg.get("centralised", {}))
    bad = sorted(set(sweep) - {"period", "sensing_noise", "forecast_error"})
    if bad:
        raise ConfigError(
            f"unknown sweep {bad[0]!r}", field="sweep", fix="period, sensing_noise, forecast_error"
        )
    refs: list[dict] = []
    runs: list[dict] = []

    def add_instance(seed: int, sweep_name: str, value: float | None, extra: dict) -> dict:
        gen = {**knobs, **extra, "seed": seed}
        key = {"generator": gen, "sweep": sweep_name, "sweep_value": value}
        refs.append({**key, "centralised": central, "study": cfg.get("name", "swarm")})
        return key

    def add_run(key: dict, obs: str, rule: str, extra: dict) -> None:
        params = {**algo, **extra, "observation": obs, "rule": rule}
        MethodConfig(**params)  # validate now
        runs.append({**key, "method": params, "study": cfg.get("name", "swarm")})

    for seed in seeds:
        base = add_instance(seed, "base", None, {})
        for obs, rule in methods:
            add_run(base, obs, rule, {})
        for p in sweep.get("period", []):
            add_run(
                {**base, "sweep": "period", "sweep_value": float(p)},
                "periodic",
                "mgm",
                {"period": int(p)},
            )
        for eps in sweep.get("sensing_noise", []):
            add_run(
                {**base, "sweep": "sensing_noise", "sweep_value": float(eps)},
                "sensing",
                "dsa",
                {"sensing_noise": float(eps)},
            )
        for err in sweep.get("forecast_error", []):
            key = add_instance(seed, "forecast_error", float(err), {"forecast_error": float(err)})
            for obs, rule in methods:
                add_run(key, obs, rule, {})
    return refs, runs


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
