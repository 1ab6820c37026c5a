"""The grid logic and its two faces (navigation.world, navigation.gym_env)."""

from __future__ import annotations

import random

import pytest
from gymnasium.utils.env_checker import check_env

from navigation.cases import get_scenario
from navigation.gym_env import NavigationEnv
from navigation.scenario import Scenario, ScenarioError
from navigation.world import COLLISION, DONE, OUT_OF_BOUNDS, GridWorld, harvest_map


@pytest.mark.parametrize("name", ["base1", "base2", "grid5-r2"])
def test_gym_env_passes_check_env(name):
    check_env(NavigationEnv(get_scenario(name), use_eh=True), skip_render_check=False)


def test_gym_env_without_obstacles_or_lights_passes_check_env():
    sc = Scenario(name="empty", size=4, goals=((3, 3),), obstacles=(), lights=())
    check_env(NavigationEnv(sc, use_eh=False))


@pytest.mark.parametrize("name", ["base1", "base2"])
@pytest.mark.parametrize("use_eh", [False, True])
def test_plain_and_gym_faces_give_the_same_reward_sequence(name, use_eh):
    sc = get_scenario(name)
    rng = random.Random(7)
    for start in sc.starts[:5]:
        plain = GridWorld(sc, use_eh)
        plain.reset(start)
        env = NavigationEnv(sc, use_eh, max_episode_steps=60)
        env.reset(seed=0, options={"starts": start})
        for _ in range(60):
            actions = [rng.randrange(4) for _ in range(sc.n_robots)]
            plain_reward = 0.0
            for robot, a in enumerate(actions):  # the Q-learning loop: one robot at a time
                if not plain.is_done(robot):
                    plain_reward += plain.step_robot(robot, a).reward
            _, gym_reward, terminated, truncated, info = env.step(actions)
            assert gym_reward == pytest.approx(plain_reward, abs=1e-12)
            assert terminated == plain.all_done()
            assert list(info["EH"]) == pytest.approx(plain.harvested)
            if terminated or truncated:
                break


def test_blocked_moves_leave_the_robot_in_place_with_their_penalty():
    sc = get_scenario("base2")
    world = GridWorld(sc, use_eh=False)
    world.reset([(0, 0), (0, 1)])
    r = world.step_robot(0, 0)  # up: out of the grid
    assert (r.cell, r.kind, r.reward) == ((0, 0), OUT_OF_BOUNDS, sc.reward.penalty_invalid_move)
    r = world.step_robot(0, 3)  # right: into robot 1
    assert (r.cell, r.kind, r.reward) == ((0, 0), COLLISION, sc.reward.penalty_collision)
    world.reset([(2, 3), (5, 5)])
    r = world.step_robot(0, 1)  # down into obstacle (3, 3)
    assert (r.cell, r.kind) == ((2, 3), COLLISION)
    world.reset([(7, 3), (1, 2)])
    r = world.step_robot(0, 2)  # left onto the goal (7, 2)
    assert (r.cell, r.kind, r.reward) == ((7, 2), DONE, sc.reward.reward_done)


def test_harvest_sums_lights_within_range_with_the_power_rule():
    sc = get_scenario("base1")  # lights (2,5), (5,5), (8,5); EH 5, power 2, range 3
    h = harvest_map(sc)
    assert h[5, 5] == pytest.approx(5 + 1 / 3**2 + 1 / 3**2)  # on a light, two more at d=3
    assert h[4, 5] == pytest.approx(1 + 1 / 2**2 + 0)  # d=1, d=2, d=4 (out of range)
    assert h[0, 0] == 0.0


def test_harvest_enters_the_reward_only_with_eh():
    sc = get_scenario("base1")
    for use_eh in (False, True):
        world = GridWorld(sc, use_eh)
        world.reset([(4, 5)])
        r = world.step_robot(0, 1)  # onto the light (5, 5)
        w = sc.reward_weight
        expected = (
            w * sc.reward.penalty_move + (1 - w) * r.harvest if use_eh else sc.reward.penalty_move
        )
        assert r.reward == pytest.approx(expected)
        assert world.harvested[0] == pytest.approx(r.harvest)


def test_a_scenario_with_a_goal_outside_the_grid_is_refused():
    with pytest.raises(ScenarioError, match="outside"):
        Scenario(name="bad", size=3, goals=((3, 0),), obstacles=(), lights=())
