"""The step rule of :mod:`navigation.world` as numba functions, shared by the exact DP
(:mod:`navigation.optimal`) and the fast Q-learning trainer (:mod:`navigation.qlearning`).

:class:`navigation.world.GridWorld` is the rule's reference (the gymnasium face, the
evaluation and the pure-Python trainer step it); this module compiles the same rule over
integer cell indices so that whole DPs and training runs stay inside numba. The tests check
it against ``GridWorld`` (DP values equal replayed rewards; the fast trainer's Q-tables equal
the pure-Python trainer's, bit for bit).

Per robot: :func:`robot_move` (where an action takes it and the outcome kind, given the cells
the others hold), :func:`robot_reward` (its battery level after the step and the step's
reward, given the kind). :func:`cell_moves` and :func:`transition` compose them into joint
steps for the DP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from navigation.scenario import Cell, Scenario
from navigation.world import ACTIONS, charge_map, harvest_map

_MOVED, _OOB, _COLL, _DONE = 0, 1, 2, 3


@dataclass(frozen=True)
class Tables:
    """The per-cell arrays and constants the numba kernel reads (built once per scenario)."""

    cells: list[Cell]
    index: dict[Cell, int]
    target: np.ndarray  # (C, 4): next cell index, -1 out of bounds, -2 obstacle
    goal: np.ndarray  # (n,) cell index of each robot's goal
    harvest: np.ndarray  # (C,) the study's harvest at each cell
    charge: np.ndarray  # (C,) battery units charged at each cell
    move_reward: np.ndarray  # (4,) moved, out of bounds, collision, done
    params: np.ndarray  # see _params
    levels: int
    initial: int


def _params(scenario: Scenario, use_eh: bool) -> np.ndarray:
    b, e = scenario.battery, scenario.energy
    return np.array(
        [
            1.0 if scenario.objective == "energy" else 0.0,  # 0 objective
            1.0 if use_eh else 0.0,  # 1 EH in the study reward
            scenario.reward_weight,  # 2 w
            1.0 if b is not None else 0.0,  # 3 battery on
            b.capacity if b else 0.0,  # 4
            b.move_cost if b else 0.0,  # 5
            b.penalty_flat if b else 0.0,  # 6
            e.step_cost,  # 7
            e.energy_value,  # 8
            e.reward_done,  # 9
        ]
    )


def tables(scenario: Scenario, use_eh: bool) -> Tables:
    """The kernel's view of ``scenario`` (free cells indexed row-major)."""
    cells = scenario.free_cells()
    index = {c: i for i, c in enumerate(cells)}
    target = np.empty((len(cells), 4), dtype=np.int64)
    for i, (r, c) in enumerate(cells):
        for a, (dr, dc) in enumerate(ACTIONS):
            t = (r + dr, c + dc)
            target[i, a] = -1 if not scenario.inside(t) else index.get(t, -2)
    p = scenario.reward
    h, q = harvest_map(scenario), charge_map(scenario)
    b = scenario.battery
    return Tables(
        cells=cells,
        index=index,
        target=target,
        goal=np.array([index[g] for g in scenario.goals], dtype=np.int64),
        harvest=np.array([h[c] for c in cells], dtype=np.float64),
        charge=np.array([q[c] for c in cells], dtype=np.int64),
        move_reward=np.array(
            [p.penalty_move, p.penalty_invalid_move, p.penalty_collision, p.reward_done]
        ),
        params=_params(scenario, use_eh),
        levels=b.levels if b else 1,
        initial=b.initial if b else 0,
    )


@nb.njit(cache=True, inline="always")
def robot_move(i, a, nc, goal_i, tgt):
    """Robot ``i``'s next cell and outcome kind under action ``a`` (4: stay as if blocked),
    the other robots holding ``nc`` (``GridWorld.step_robot``'s move)."""
    c = nc[i]
    kd = _MOVED
    t = c
    if a == 4:
        kd = _COLL
    else:
        t = tgt[c, a]
        if t == -1:
            t, kd = c, _OOB
        elif t == -2:
            t, kd = c, _COLL
        else:
            for q in range(nc.shape[0]):
                if q != i and nc[q] == t:
                    t, kd = c, _COLL
                    break
    if t == goal_i:
        kd = _DONE
    return t, kd


@nb.njit(cache=True, inline="always")
def robot_reward(kd, lev, t, harvest, charge, mr, prm):
    """Battery level after a step that ended on cell ``t`` with kind ``kd``, whether the robot
    ran flat, and the step's reward (``GridWorld.step_robot``'s battery and reward)."""
    new = lev
    flat = False
    if prm[3] > 0.5:
        new = min(int(prm[4]), max(0, lev - int(prm[5]) + charge[t]))
        flat = new == 0 and kd != _DONE
    if prm[0] > 0.5:
        r = -prm[7] + prm[8] * (new - lev)
        if kd == _DONE:
            r += prm[9]
    else:
        r = mr[kd]
        if prm[1] > 0.5:
            r = prm[2] * r + (1.0 - prm[2]) * harvest[t]
    if flat:
        r += prm[6]
    return new, flat, r


@nb.njit(cache=True)
def cell_moves(n, n_cells, n_actions, tgt, goal, has_b):
    """The cell part of every joint step: per cell tuple ``k`` (base ``n_cells``, robot 0 the
    most significant digit), flat mask ``m`` (bit ``i``: robot ``i`` is flat) and joint action
    ``j`` (base ``n_actions``, robot 0 most significant; action 4 = stay as if blocked, only in
    the relaxation of :func:`bounds`): each robot's next cell and outcome kind (-1: stopped).
    Robots move in index order against the cells the others hold at that moment, as in
    ``GridWorld.step``."""
    n_k = n_cells**n
    n_m = 2**n if has_b else 1
    n_j = n_actions**n
    new_cell = np.zeros((n_k, n_m, n_j, n), np.int16)
    kind = np.full((n_k, n_m, n_j, n), -1, np.int8)
    cells = np.empty(n, np.int64)
    nc = np.empty(n, np.int64)
    for k in range(n_k):
        r = k
        for i in range(n - 1, -1, -1):
            cells[i] = r % n_cells
            r //= n_cells
        for m in range(n_m):
            for j in range(n_j):
                for i in range(n):
                    nc[i] = cells[i]
                div = n_actions ** (n - 1)
                for i in range(n):
                    a = (j // div) % n_actions
                    div = max(div // n_actions, 1)
                    c = nc[i]
                    if c == goal[i] or (m >> i) & 1:
                        new_cell[k, m, j, i] = c
                        continue
                    t, kd = robot_move(i, a, nc, goal[i], tgt)
                    nc[i] = t
                    new_cell[k, m, j, i] = t
                    kind[k, m, j, i] = kd
    return new_cell, kind


@nb.njit(cache=True, inline="always")
def transition(k, levels, m, j, n_cells, n_levels, new_cell, kind, harvest, charge, mr, prm):
    """Next state index and summed reward of joint action ``j`` from cells ``k``, ``levels``
    (flat mask ``m``): the battery and reward part of the step (mirrors ``GridWorld``)."""
    n = levels.shape[0]
    nk = 0
    nlc = 0
    total = 0.0
    for i in range(n):
        t = np.int64(new_cell[k, m, j, i])
        nk = nk * n_cells + t
        kd = kind[k, m, j, i]
        lev = levels[i]
        if kd < 0:
            nlc = nlc * n_levels + lev
            continue
        new, _, r = robot_reward(kd, lev, t, harvest, charge, mr, prm)
        total += r
        nlc = nlc * n_levels + new
    return nk * n_levels**n + nlc, total
