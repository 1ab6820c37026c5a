"""Battery dynamics, the energy-aware reward, the joint DP kernel and its bounds (issue 18)."""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from navigation.cases import energy_variant, get_scenario, three_robot_case
from navigation.detours import detour_rows
from navigation.evaluate import replay, rollout
from navigation.gym_env import NavigationEnv
from navigation.optimal import bounds, joint_dp, optimal_trials
from navigation.qlearning import q_policy, train_qlearning
from navigation.scenario import BatteryParams, Scenario
from navigation.world import GridWorld, charge_map
from tests.navigation import reference_dp

#: A 1 x 7 corridor, goal 6 cells away, no light at all, 3 units: nobody can make it.
DARK = Scenario(
    name="dark",
    size=7,
    goals=((0, 6),),
    obstacles=tuple((r, c) for r in range(1, 7) for c in range(7)),
    lights=(),
    starts=(((0, 0),),),
    battery=BatteryParams(capacity=5, initial=3, move_cost=1),
)


def _greedy_east(world):
    return [[3, 1, 0, 2] for _ in range(world.scenario.n_robots)]


@pytest.mark.parametrize("objective", ["study", "energy"])
def test_a_small_battery_with_no_light_in_reach_fails_in_env_dp_and_simulator(objective):
    sc = replace(DARK, objective=objective)
    # the gymnasium face: three steps east, the battery reads 0, the robot is flat, and the
    # episode ends without reaching the goal
    env = NavigationEnv(sc, use_eh=True)
    obs, _ = env.reset(options={"starts": [(0, 0)]})
    assert obs["battery"].tolist() == [3]
    for _ in range(3):
        obs, _, terminated, _, info = env.step([3])
    assert terminated and info["flat"].tolist() == [True] and obs["battery"].tolist() == [0]
    assert obs["robots"].tolist() == [[0, 3]]
    # the exact DP: even the best plan cannot reach the goal, and it replays as a flat robot
    trials, info = optimal_trials(sc, True, method="dp")
    assert trials[0].reached == [False] and trials[0].flat == [True]
    assert info["claimed"][0] == pytest.approx(trials[0].total_reward)
    # the evaluation simulator: the best possible policy (straight east) fails the same way
    trial = rollout(sc, True, [(0, 0)], _greedy_east)
    assert trial.reached == [False] and trial.flat == [True] and trial.steps == [3]


def test_the_same_corridor_with_a_light_on_the_way_is_feasible_everywhere():
    sc = replace(DARK, lights=((0, 2),), objective="energy")
    assert charge_map(sc)[0, 2] == 5  # reward_eh 5 at distance 0, rounded down
    trial = rollout(sc, True, [(0, 0)], _greedy_east)
    assert trial.reached == [True] and trial.flat == [False]
    trials, _ = optimal_trials(sc, True, method="dp")
    assert trials[0].reached == [True]


def test_battery_level_is_capped_and_a_step_costs_even_when_it_bumps():
    sc = replace(get_scenario("base1"), battery=BatteryParams(capacity=6, initial=6))
    world = GridWorld(sc, use_eh=True)
    world.reset([(5, 5)])  # on a light: charge 5
    r = world.step_robot(0, 0)  # up to (4, 5): distance 1 from (5, 5), 2 from (2, 5)
    assert r.battery == 6 - 1 + int(charge_map(sc)[4, 5])
    world.reset([(0, 0)])
    r = world.step_robot(0, 0)  # out of the grid: stays, still pays the step
    assert (r.cell, r.battery) == ((0, 0), 5)


@pytest.mark.parametrize("name", ["energy-base1", "energy-grid5-r2", "energy-r3-grid5"])
def test_gym_env_with_a_battery_passes_check_env(name):
    check_env(NavigationEnv(get_scenario(name), use_eh=True))


def _random_actions(rng, n, steps):
    return [[rng.randrange(4) for _ in range(n)] for _ in range(steps)]


@pytest.mark.parametrize(
    "name",
    [
        "grid5-r2",
        "energy-grid5-r1",
        "energy-grid5-r2",
        pytest.param("energy-r3-grid5", marks=pytest.mark.slow),
        "r3-grid5",
    ],
)
def test_dp_value_of_random_plans_equals_the_environment_replay(name):
    """The kernel's step rule is the environment's: a fixed plan's value, computed by the
    DP with one allowed action per step (the plan), equals its replay through GridWorld."""
    sc = replace(get_scenario(name), horizon=12)
    if sc.n_robots == 3 and sc.battery:  # keep the joint space small: (24 * 3) ** 3 states
        sc = replace(sc, battery=BatteryParams(capacity=2, initial=2), horizon=8)
    best = joint_dp(sc, True, sc.starts)
    rng = random.Random(5)
    for start, (value, actions) in zip(sc.starts, best, strict=True):
        assert replay(sc, True, start, actions).total_reward == pytest.approx(value, abs=1e-9)
        for _ in range(20):  # and no random plan beats it
            plan = _random_actions(rng, sc.n_robots, sc.horizon)
            assert replay(sc, True, start, plan).total_reward <= value + 1e-9


@pytest.mark.parametrize("name", ["base1", "base2", "grid5-r1", "grid5-r2"])
@pytest.mark.parametrize("use_eh", [False, True])
def test_joint_dp_kernel_agrees_with_the_separately_written_numpy_dp(name, use_eh):
    sc = get_scenario(name)
    new = joint_dp(sc, use_eh, sc.starts)
    if sc.n_robots == 1:
        old = [reference_dp.optimal_single(sc, use_eh, s[0]) for s in sc.starts]
    else:
        old = reference_dp.optimal_joint_dp(sc, use_eh, sc.starts)
    assert [v for v, _ in new] == pytest.approx([v for v, _ in old], abs=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["r3-grid5", "energy-grid5-r2"])
def test_bounds_bracket_the_exact_joint_optimum(name):
    sc = get_scenario(name)
    sc = replace(sc, starts=sc.starts[:4])
    exact = joint_dp(sc, True, sc.starts)
    found = bounds(sc, True, sc.starts)
    for start, (value, _), b in zip(sc.starts, exact, found, strict=True):
        assert b["lb"] <= value + 1e-9 <= b["ub"] + 2e-9
        assert replay(sc, True, start, b["actions"]).total_reward == pytest.approx(b["lb"])
    # prioritized planning keeps the lower bound within 2 % of the optimum here
    assert sum(b["lb"] for b in found) >= 0.98 * sum(v for v, _ in exact)


def test_prioritized_plans_reach_every_goal_with_three_robots_and_a_battery():
    sc = get_scenario("energy-r3-grid5")
    sc = replace(sc, starts=sc.starts[:4])
    for start, b in zip(sc.starts, bounds(sc, True, sc.starts), strict=True):
        assert replay(sc, True, start, b["actions"]).success
        assert b["ub"] - b["lb"] <= 5.0


@pytest.mark.parametrize("name", ["energy-base1", "energy-grid5-r1", "energy-lights7c-r1"])
def test_energy_optimum_reaches_the_goal_and_its_detour_pays_for_itself(name):
    """c (L - L_S) <= v (B - B_S) against the shortest path S that never runs flat, and the
    optimum ends well before the 50-step limit (the study's reward loiters ~50 steps)."""
    sc = get_scenario(name)
    trials, _ = optimal_trials(sc, True)
    rows = detour_rows(sc, trials)
    assert all(r["reached"] for r in rows)
    assert all(r["pays"] for r in rows)
    cap_bound = sc.energy.energy_value * sc.battery.capacity / sc.energy.step_cost
    assert all(r["L"] - r["LS"] <= cap_bound for r in rows)
    assert max(r["L"] for r in rows) < sc.horizon


def test_shortest_feasible_path_charges_only_when_the_battery_would_run_flat():
    sc = replace(DARK, lights=((0, 2),), objective="energy")
    (row,) = detour_rows(sc, optimal_trials(sc, True)[0])
    assert (row["L0"], row["LS"]) == (6, 6)  # the light is on the way: no detour at all


def test_qlearning_with_a_battery_learns_a_state_per_level_and_never_beats_the_optimum():
    sc = get_scenario("energy-grid5-r1")
    agents = train_qlearning(sc, True, seed=0, episodes=400)
    assert agents[0].q.shape == (25 * sc.battery.levels, 4)
    optimum, _ = optimal_trials(sc, True)
    for start, best in zip(sc.starts, optimum, strict=True):
        assert rollout(sc, True, start, q_policy(agents)).total_reward <= best.total_reward + 1e-9


def test_three_robot_case_has_distinct_free_starts_and_goals():
    sc = three_robot_case()
    assert sc.n_robots == 3 and len(sc.starts) == 10
    for start in sc.starts:
        assert not set(start) & set(sc.goals)


def test_energy_variant_keeps_the_layout_and_adds_a_battery():
    base = get_scenario("base2")
    sc = energy_variant(base)
    assert (sc.goals, sc.lights, sc.obstacles) == (base.goals, base.lights, base.obstacles)
    assert sc.battery is not None and sc.objective == "energy"
    assert np.array_equal(charge_map(sc) > 0, charge_map(sc) >= 1)
