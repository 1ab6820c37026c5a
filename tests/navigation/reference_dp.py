"""The first, numpy-only exact DPs (cell x step; (cell, cell) x step), kept as an independent
cross-check of the numba kernel of :mod:`navigation.optimal` (no battery, study reward)."""

from __future__ import annotations

import itertools

import numpy as np

from navigation.scenario import Cell, Scenario, ScenarioError
from navigation.world import DONE, harvest_map, move_outcome, step_reward


def _cells(scenario: Scenario) -> tuple[list[Cell], dict[Cell, int]]:
    cells = scenario.free_cells()
    return cells, {c: i for i, c in enumerate(cells)}


def _robot_step(scenario, harvest, goal, cell, action, others, use_eh) -> tuple[Cell, float]:
    nxt, kind = move_outcome(scenario, cell, action, others)
    if nxt == goal:
        kind = DONE
    return nxt, step_reward(scenario, kind, float(harvest[nxt]), use_eh)


# ----------------------------------------------------------------------------- one robot (DP)
def optimal_single(scenario: Scenario, use_eh: bool, start: Cell) -> tuple[float, list[list[int]]]:
    """Best reward and its action sequence for one robot from ``start`` (DP over cell x step)."""
    if scenario.n_robots != 1:
        raise ScenarioError("optimal_single needs a one-robot scenario", field=scenario.name)
    cells, index = _cells(scenario)
    goal, harvest, n, horizon = (
        scenario.goals[0],
        harvest_map(scenario),
        len(cells),
        scenario.horizon,
    )
    nxt = np.zeros((n, 4), dtype=np.int64)
    rew = np.zeros((n, 4))
    for i, cell in enumerate(cells):
        for a in range(4):
            target, r = _robot_step(scenario, harvest, goal, cell, a, set(), use_eh)
            nxt[i, a], rew[i, a] = index[target], r
    at_goal = np.zeros(n, dtype=bool)
    at_goal[index[goal]] = True
    value = np.zeros(n)  # value-to-go with 0 steps left
    policy = np.zeros((horizon, n), dtype=np.int64)
    for t in range(horizon - 1, -1, -1):
        q = rew + np.where(at_goal[nxt], 0.0, value[nxt])
        policy[t] = np.argmax(q, axis=1)
        value = q.max(axis=1)
    s, actions = index[(int(start[0]), int(start[1]))], []
    for t in range(horizon):
        if at_goal[s]:
            break
        a = int(policy[t, s])
        actions.append([a])
        s = int(nxt[s, a])
    return float(value[index[(int(start[0]), int(start[1]))]]), actions


# ---------------------------------------------------------------------------- two robots (DP)
def _joint_tables(scenario: Scenario, use_eh: bool):
    cells, index = _cells(scenario)
    g0, g1 = scenario.goals
    harvest = harvest_map(scenario)
    states = [(a, b) for a in cells for b in cells if a != b]
    sid = {s: k for k, s in enumerate(states)}
    nxt = np.zeros((len(states), 16), dtype=np.int64)
    rew = np.zeros((len(states), 16))
    for k, (c0, c1) in enumerate(states):
        for j, (a0, a1) in enumerate(itertools.product(range(4), repeat=2)):
            r = 0.0
            n0 = c0
            if c0 != g0:
                n0, r0 = _robot_step(scenario, harvest, g0, c0, a0, {c1}, use_eh)
                r += r0
            n1 = c1
            if c1 != g1:
                n1, r1 = _robot_step(scenario, harvest, g1, c1, a1, {n0}, use_eh)
                r += r1
            nxt[k, j], rew[k, j] = sid[(n0, n1)], r
    terminal = np.array([s == (g0, g1) for s in states])
    return states, sid, nxt, rew, terminal


def optimal_joint_dp(
    scenario: Scenario, use_eh: bool, starts
) -> list[tuple[float, list[list[int]]]]:
    """Best total reward and joint actions for two robots, per start (DP over joint states)."""
    if scenario.n_robots != 2:
        raise ScenarioError("optimal_joint_dp needs a two-robot scenario", field=scenario.name)
    _, sid, nxt, rew, terminal = _joint_tables(scenario, use_eh)
    value = np.zeros(len(sid))
    policy = np.zeros((scenario.horizon, len(sid)), dtype=np.int64)
    for t in range(scenario.horizon - 1, -1, -1):
        q = rew + np.where(terminal[nxt], 0.0, value[nxt])
        policy[t] = np.argmax(q, axis=1)
        value = q.max(axis=1)
    out = []
    for start in starts:
        s0 = s = sid[(tuple(start[0]), tuple(start[1]))]  # type: ignore[index]
        actions: list[list[int]] = []
        for t in range(scenario.horizon):
            if terminal[s]:
                break
            j = int(policy[t, s])
            actions.append([j // 4, j % 4])
            s = int(nxt[s, j])
        out.append((float(value[s0]), actions))
    return out
