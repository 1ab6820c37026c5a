"""PPO from Stable-Baselines3 on :class:`navigation.gym_env.NavigationEnv` (optional ``rl`` extra).

As in the study: ``PPO("MultiInputPolicy", env)`` with the library's default hyper-parameters (except a shorter rollout when the budget is below 2048 steps),
one environment (SB3 wraps it in a ``DummyVecEnv``), the model saved once trained and reloaded
when it exists and its SHA-256 matches the digest recorded beside it at save time
(``MODEL.zip.sha256``): an SB3 zip holds pickles, so a file easdst did not write is never
loaded (it is retrained over). Decisions: the seed is fixed (``seed=``) and torch runs on one thread; episodes
are truncated at the scenario's ``max_steps`` (the study never truncated). In evaluation the
policy's per-robot action probabilities (deterministic mode: the most likely action first)
give the ranking that the next-best-on-collision rule of :mod:`navigation.evaluate` needs.

Speed-up that changes nothing PPO computes: torch's distribution argument checks are off
while a model learns (:func:`_no_arg_validation`; they only raise on invalid parameters and
cost 5-8 % of the training time); ``test_ppo_training_is_unchanged_without_arg_validation``
checks that the trained weights are bit-identical.

This module is the only one that imports torch or stable_baselines3, and only inside its
functions, so the core package works without the extra.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from easdst.files import digest_matches, record_digest
from navigation.scenario import Scenario, ScenarioError
from navigation.world import GridWorld


def _require_sb3():
    try:
        import stable_baselines3
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise ScenarioError(
            "PPO needs the rl extra (torch, stable-baselines3)",
            field="method",
            fix='pip install -e ".[rl]"',
        ) from exc
    return stable_baselines3


@contextmanager
def _no_arg_validation() -> Iterator[None]:
    """Turn torch's distribution argument validation off, and back to what it was after."""
    from torch.distributions import Distribution

    before = Distribution._validate_args
    Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        Distribution.set_default_validate_args(before)


def train_ppo(
    scenario: Scenario,
    use_eh: bool,
    timesteps: int | None = None,
    seed: int = 0,
    path: Path | None = None,
):
    """Train (or load from ``path`` if it exists) a PPO model; returns the SB3 model."""
    sb3 = _require_sb3()
    import torch

    from navigation.gym_env import NavigationEnv

    torch.set_num_threads(1)
    env = NavigationEnv(scenario, use_eh)
    if path is not None and Path(path).exists() and digest_matches(path):
        # an SB3 zip holds pickles: load only a file whose digest we recorded when saving it;
        # any other file at that path is retrained over
        return sb3.PPO.load(str(path), env=env, device="cpu")
    timesteps = timesteps or scenario.train.ppo_timesteps
    # SB3's default rollout is 2048 steps; a smaller budget (tests) gets a rollout of its size
    n_steps = min(2048, max(64, timesteps))
    model = sb3.PPO("MultiInputPolicy", env, verbose=0, seed=seed, device="cpu", n_steps=n_steps)
    with _no_arg_validation():
        model.learn(total_timesteps=timesteps)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        model.save(str(path))
        record_digest(path)
    return model


def ppo_policy(model, scenario: Scenario):
    """A ranking policy for :func:`navigation.evaluate.rollout` from a trained PPO model."""
    import torch

    from navigation.gym_env import constant_observation, observation

    constant = constant_observation(scenario)

    def policy(world: GridWorld) -> list[list[int]]:
        obs = observation(world, constant)
        tensor, _ = model.policy.obs_to_tensor(obs)
        with torch.no_grad():
            dist = model.policy.get_distribution(tensor)
        return [
            [int(a) for a in np.argsort(-d.probs[0].numpy(), kind="stable")]
            for d in dist.distribution
        ]

    return policy
