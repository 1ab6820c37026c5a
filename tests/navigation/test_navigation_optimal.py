"""The exact reference (navigation.optimal, navigation.optimal_cpsat)."""

from __future__ import annotations

import random

import pytest

from navigation.cases import get_scenario
from navigation.evaluate import replay, rollout
from navigation.optimal import optimal_joint_dp, optimal_single, optimal_trials
from navigation.optimal_cpsat import optimal_cpsat
from navigation.qlearning import train_qlearning
from navigation.scenario import Scenario


@pytest.mark.parametrize("use_eh", [False, True])
def test_optimum_on_an_empty_grid_without_lights_is_the_manhattan_shortest_path(use_eh):
    goal = (4, 1)
    sc = Scenario(name="empty", size=6, goals=(goal,), obstacles=(), lights=())
    w = sc.reward_weight if use_eh else 1.0
    for start in sc.free_cells():
        if start == goal:
            continue
        value, actions = optimal_single(sc, use_eh, start)
        d = abs(start[0] - goal[0]) + abs(start[1] - goal[1])
        assert len(actions) == d
        assert value == pytest.approx(
            w * (sc.reward.reward_done + (d - 1) * sc.reward.penalty_move)
        )
        assert replay(sc, use_eh, [start], actions).reached == [True]


def test_two_robot_optimum_on_an_empty_grid_is_the_sum_of_manhattan_paths_when_they_never_meet():
    goals = ((0, 4), (4, 0))
    sc = Scenario(name="empty2", size=5, goals=goals, obstacles=(), lights=())
    starts = [((0, 0), (4, 4)), ((1, 2), (3, 2)), ((0, 1), (4, 3))]
    p = sc.reward
    for start, (value, actions) in zip(starts, optimal_joint_dp(sc, False, starts), strict=True):
        dists = [abs(s[0] - g[0]) + abs(s[1] - g[1]) for s, g in zip(start, goals, strict=True)]
        assert value == pytest.approx(sum(p.reward_done + (d - 1) * p.penalty_move for d in dists))
        assert replay(sc, False, start, actions).steps == dists


@pytest.mark.parametrize("name", ["base1", "base2", "grid5-r1", "grid5-r2"])
@pytest.mark.parametrize("use_eh", [False, True])
def test_claimed_optimum_equals_the_replayed_reward(name, use_eh):
    sc = get_scenario(name)
    trials, info = optimal_trials(sc, use_eh, method="dp")
    for trial, claimed in zip(trials, info["claimed"], strict=True):
        assert trial.total_reward == pytest.approx(claimed, abs=1e-9)


def _random_policy(seed):
    rng = random.Random(seed)

    def policy(world):
        out = []
        for _ in range(world.scenario.n_robots):
            ranking = [0, 1, 2, 3]
            rng.shuffle(ranking)
            out.append(ranking)
        return out

    return policy


@pytest.mark.parametrize("name", ["base1", "base2", "grid5-r1", "grid5-r2"])
@pytest.mark.parametrize("use_eh", [False, True])
def test_no_learned_or_random_path_beats_the_exact_optimum(name, use_eh):
    sc = get_scenario(name)
    optimum, _ = optimal_trials(sc, use_eh, method="dp")
    agents = train_qlearning(sc, use_eh, seed=1, episodes=300)

    def q_policy(world):
        return [a.ranked_actions(world.positions[i]) for i, a in enumerate(agents)]

    for k, (start, best) in enumerate(zip(sc.starts, optimum, strict=True)):
        for policy in (q_policy, _random_policy(k)):
            assert rollout(sc, use_eh, start, policy).total_reward <= best.total_reward + 1e-9


def test_single_robot_optimum_is_an_upper_bound_from_every_start_cell():
    sc = get_scenario("base1")
    agents = train_qlearning(sc, True, seed=0)
    for start in sc.free_cells():
        if start == sc.goals[0]:
            continue
        value, _ = optimal_single(sc, True, start)
        trial = rollout(sc, True, [start], lambda w: [agents[0].ranked_actions(w.positions[0])])
        assert trial.total_reward <= value + 1e-9


@pytest.mark.parametrize("use_eh", [False, True])
def test_cpsat_two_robot_optimum_matches_the_joint_dp(use_eh):
    from dataclasses import replace

    sc = replace(get_scenario("grid5-r2"), horizon=6)
    starts = sc.starts[:2]
    dp = optimal_joint_dp(sc, use_eh, starts)
    for start, (value, actions) in zip(starts, dp, strict=True):
        result = optimal_cpsat(sc, use_eh, start, time_limit=60)
        assert result.status == "optimal"
        assert result.objective == pytest.approx(value, abs=1e-4)
        assert replay(sc, use_eh, start, result.actions).total_reward == pytest.approx(
            value, abs=1e-4
        )
        assert replay(sc, use_eh, start, actions).total_reward == pytest.approx(value, abs=1e-9)
