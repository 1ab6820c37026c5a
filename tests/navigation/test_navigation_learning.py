"""Q-learning, PPO, the model cache and the torch-free core (navigation.qlearning, .ppo, .runner)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from navigation.cases import get_scenario
from navigation.evaluate import rollout, summarise
from navigation.qlearning import train_qlearning
from navigation.runner import run_one


@pytest.mark.parametrize("use_eh", [False, True])
def test_qlearning_on_base_case_1_succeeds_from_all_10_starts(use_eh):
    sc = get_scenario("base1")  # Table 6 / Table 8 budgets: 1000 episodes x 100 steps
    agents = train_qlearning(sc, use_eh, seed=0)
    trials = [
        rollout(sc, use_eh, s, lambda w: [agents[0].ranked_actions(w.positions[0])])
        for s in sc.starts
    ]
    assert summarise(trials)["successes"] == 10


def test_qlearning_with_the_same_seed_gives_the_same_q_tables():
    sc = get_scenario("grid5-r2")
    a = train_qlearning(sc, True, seed=3, episodes=50)
    b = train_qlearning(sc, True, seed=3, episodes=50)
    assert all((x.q == y.q).all() for x, y in zip(a, b, strict=True))


def test_trained_models_are_cached_and_reloaded_without_retraining(tmp_path):
    first = run_one("grid5-r1", "qlearning", True, cache_dir=tmp_path, episodes=200)
    second = run_one("grid5-r1", "qlearning", True, cache_dir=tmp_path, episodes=200)
    assert (first["cached"], second["cached"]) == (False, True)
    assert second["train_s"] == 0.0
    assert second["trials"] == first["trials"]


def test_the_core_package_and_cli_do_not_import_torch():
    code = (
        "import sys, navigation, navigation.world, navigation.gym_env, navigation.runner, "
        "navigation.study, navigation.report, easdst.cli\n"
        "from navigation.runner import run_one\n"
        "run_one('grid5-r1', 'qlearning', True, cache_dir=sys.argv[1], episodes=20)\n"
        "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules"
    )
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-c", code, tmp], check=True)


@pytest.mark.rl
def test_ppo_trains_with_a_tiny_budget_and_is_evaluated_against_the_optimum(tmp_path):
    pytest.importorskip(
        "stable_baselines3", reason="PPO needs the rl extra: pip install -e '.[rl]'"
    )
    row = run_one("grid5-r2", "ppo", True, cache_dir=tmp_path, ppo_timesteps=256)
    exact = run_one("grid5-r2", "exact", True)
    assert row["successes"] + row["failures"] == 10
    for mine, best in zip(row["trials"], exact["trials"], strict=True):
        assert mine["total_reward"] <= best["total_reward"] + 1e-9
    again = run_one("grid5-r2", "ppo", True, cache_dir=tmp_path, ppo_timesteps=256)
    assert again["cached"] and again["trials"] == row["trials"]


@pytest.mark.parametrize(
    ("name", "use_eh"),
    [("grid5-r2", True), ("base1", False), ("energy-grid5-r2", True), ("r3-grid5", True)],
)
def test_numba_trainer_gives_the_pure_python_trainers_q_tables_bit_for_bit(name, use_eh):
    import numpy as np

    from navigation.qlearning import train_qlearning_reference

    sc = get_scenario(name)
    fast = train_qlearning(sc, use_eh, seed=3, episodes=150)
    slow = train_qlearning_reference(sc, use_eh, seed=3, episodes=150)
    assert all(np.array_equal(a.q, b.q) for a, b in zip(fast, slow, strict=True))
    assert any(a.q.any() for a in fast)


@pytest.mark.rl
def test_ppo_training_is_unchanged_without_arg_validation(monkeypatch):
    pytest.importorskip("stable_baselines3", reason="PPO needs the rl extra")
    import contextlib

    import torch
    from torch.distributions import Distribution

    import navigation.ppo as ppo

    sc = get_scenario("grid5-r2")
    before = Distribution._validate_args
    fast = ppo.train_ppo(sc, True, timesteps=192, seed=5)  # 3 rollouts of 64 steps
    assert Distribution._validate_args == before  # the switch is put back after learning
    monkeypatch.setattr(ppo, "_no_arg_validation", contextlib.nullcontext)
    checked = ppo.train_ppo(sc, True, timesteps=192, seed=5)
    a, b = fast.policy.state_dict(), checked.policy.state_dict()
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
