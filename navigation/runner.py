"""One navigation run: build, train (or load from the cache), evaluate (SPEC section 11).

A run is ``(scenario, method, use_eh, seed)`` with ``method`` one of ``qlearning``, ``ppo``,
``exact``. Its row (stored by :mod:`easdst.bench.studies`) records the build, train and test times of
Tables 12-13: *build* makes the environment, *train* learns the model (the exact method's
solve counts as its train time; 0 with ``cached=True`` when a model came from the cache, the
original training time then sits in ``extra["trained_s"]``), *test* runs the evaluation.

Models are cached under ``cache_dir`` (default ``~/.cache/easdst/navigation``, or the
``EASDST_NAV_CACHE`` environment variable), never in the repository, keyed by the scenario's
hash, method, EH flag, seed and budget: Q-tables as ``.npy``, PPO as SB3 ``.zip``.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from navigation.cases import family_of, get_scenario
from navigation.evaluate import rollout, summarise
from navigation.optimal import optimal_trials
from navigation.qlearning import QAgent, levels_of, q_policy, train_qlearning
from navigation.scenario import Scenario, ScenarioError
from navigation.world import GridWorld

METHODS = ("qlearning", "ppo", "exact")


def default_cache() -> Path:
    """``$EASDST_NAV_CACHE`` or ``~/.cache/easdst/navigation``."""
    return Path(
        os.environ.get("EASDST_NAV_CACHE", Path.home() / ".cache" / "easdst" / "navigation")
    )


def _stem(scenario: Scenario, method: str, use_eh: bool, seed: int, budget: int) -> str:
    return (
        f"{scenario.name}-{scenario.key()}-{method}-{'eh' if use_eh else 'noeh'}-s{seed}-b{budget}"
    )


def _qlearning(scenario, use_eh, seed, cache: Path, episodes: int | None):
    episodes = episodes or scenario.train.episodes
    base = cache / _stem(scenario, "qlearning", use_eh, seed, episodes)
    npy, meta = base.with_suffix(".npy"), base.with_suffix(".json")
    if npy.exists() and meta.exists():
        tables = np.load(npy)
        agents = [QAgent(scenario.size, table=t, levels=levels_of(scenario)) for t in tables]
        return agents, 0.0, True, json.loads(meta.read_text())["train_s"]
    t0 = time.perf_counter()
    agents = train_qlearning(scenario, use_eh, seed=seed, episodes=episodes)
    train_s = time.perf_counter() - t0
    cache.mkdir(parents=True, exist_ok=True)
    np.save(npy, np.stack([a.q for a in agents]))
    meta.write_text(json.dumps({"train_s": train_s, "episodes": episodes}))
    return agents, train_s, False, train_s


def _ppo(scenario, use_eh, seed, cache: Path, timesteps: int | None):
    from navigation.ppo import train_ppo

    timesteps = timesteps or scenario.train.ppo_timesteps
    base = cache / _stem(scenario, "ppo", use_eh, seed, timesteps)
    zip_path, meta = base.with_suffix(".zip"), base.with_suffix(".json")
    hit = zip_path.exists() and meta.exists()
    t0 = time.perf_counter()
    model = train_ppo(scenario, use_eh, timesteps=timesteps, seed=seed, path=zip_path)
    train_s = time.perf_counter() - t0
    if hit:
        return model, 0.0, True, json.loads(meta.read_text())["train_s"]
    meta.write_text(json.dumps({"train_s": train_s, "timesteps": timesteps}))
    return model, train_s, False, train_s


def _override(sc: Scenario, overrides: dict) -> Scenario:
    """``sc`` with the study config's ``[battery]`` / ``[energy]`` overrides applied."""
    if overrides.get("battery"):
        if sc.battery is None:
            raise ScenarioError(
                "a [battery] override needs a scenario with a battery",
                field="battery",
                fix='use objective = "energy" or energy-* scenarios',
            )
        sc = replace(sc, battery=replace(sc.battery, **overrides["battery"]))
    if overrides.get("energy"):
        sc = replace(sc, energy=replace(sc.energy, **overrides["energy"]))
    return sc


def run_one(
    scenario: Scenario | str,
    method: str,
    use_eh: bool,
    seed: int = 0,
    cache_dir: str | Path | None = None,
    episodes: int | None = None,
    ppo_timesteps: int | None = None,
    exact_method: str = "auto",
    cpsat_time_limit: float = 60.0,
    qtable_dir: str | Path | None = None,
    overrides: dict | None = None,
) -> dict:
    """Build, train and evaluate one run; returns its store row (see :mod:`easdst.bench.studies`)."""
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    sc = _override(sc, overrides or {})
    if method not in METHODS:
        raise ScenarioError(f"unknown method {method!r}", field="method", fix=", ".join(METHODS))
    cache = Path(cache_dir) if cache_dir else default_cache()
    extra: dict = {"scenario": sc.to_dict()}
    t0 = time.perf_counter()
    GridWorld(sc, use_eh)
    if method == "ppo":
        from navigation.gym_env import NavigationEnv

        NavigationEnv(sc, use_eh)
    build_s = time.perf_counter() - t0
    cached, train_s = False, 0.0
    if method == "exact":
        t0 = time.perf_counter()
        trials, info = optimal_trials(sc, use_eh, method=exact_method, time_limit=cpsat_time_limit)
        train_s, test_s = time.perf_counter() - t0, 0.0
        extra.update(info)
    else:
        if method == "qlearning":
            agents, train_s, cached, extra["trained_s"] = _qlearning(
                sc, use_eh, seed, cache, episodes
            )

            policy = q_policy(agents)
            if qtable_dir is not None:
                Path(qtable_dir).mkdir(parents=True, exist_ok=True)
                name = f"{sc.name}-{'eh' if use_eh else 'noeh'}.npy"
                np.save(Path(qtable_dir) / name, np.stack([a.q for a in agents]).astype(np.float32))
        else:
            from navigation.ppo import ppo_policy

            model, train_s, cached, extra["trained_s"] = _ppo(
                sc, use_eh, seed, cache, ppo_timesteps
            )
            policy = ppo_policy(model, sc)
            extra["timesteps"] = ppo_timesteps or sc.train.ppo_timesteps
        t0 = time.perf_counter()
        trials = [rollout(sc, use_eh, start, policy) for start in sc.starts]
        test_s = time.perf_counter() - t0
    return {
        "scenario": sc.name,
        "family": family_of(sc.name),
        "robots": sc.n_robots,
        "method": method,
        "eh": use_eh,
        "seed": seed,
        "build_s": build_s,
        "train_s": train_s,
        "test_s": test_s,
        "cached": cached,
        **{k: v for k, v in summarise(trials).items()},
        "trials": [t.to_dict() for t in trials],
        "extra": extra,
    }
