"""A Stable-Baselines3 zip (pickles) is loaded only with the digest recorded when saving it."""

from __future__ import annotations

import pytest

from easdst.files import digest_matches


@pytest.mark.rl
def test_a_ppo_model_is_loaded_only_when_its_recorded_digest_matches(tmp_path, monkeypatch):
    sb3 = pytest.importorskip("stable_baselines3", reason="PPO needs the rl extra")
    from navigation.cases import get_scenario
    from navigation.ppo import train_ppo

    scenario = get_scenario("grid5-r2")
    path = tmp_path / "model.zip"
    train_ppo(scenario, True, timesteps=64, path=path)
    assert digest_matches(path)
    loads = []
    real_load = sb3.PPO.load
    monkeypatch.setattr(sb3.PPO, "load", lambda *a, **k: loads.append(a) or real_load(*a, **k))
    train_ppo(scenario, True, timesteps=64, path=path)
    assert len(loads) == 1  # our own file: loaded

    path.write_bytes(path.read_bytes() + b"\0")  # not the file we wrote any more
    assert not digest_matches(path)
    train_ppo(scenario, True, timesteps=64, path=path)
    assert len(loads) == 1  # never unpickled: retrained over instead
    assert digest_matches(path)
