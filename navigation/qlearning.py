"""Per-robot tabular Q-learning on :class:`navigation.world.GridWorld` (SPEC section 11, Table 4).

One :class:`QAgent` per robot, state = the robot's cell, ε-greedy with ε = 0.4, α = 0.1,
γ = 0.9 (Table 4). Training follows the source's loop: per episode, random distinct free
starts; up to ``max_steps`` steps; in each step every robot not yet done acts, steps the shared
world and learns from its own transition. Decisions:

- Q-values start at 0, not at the source's -inf (with -inf the update rule of its Eq 7 gives
  NaN on the first visit); ties break towards the lowest action index.
- Reaching the goal is terminal for that robot: its target is the reward alone (no bootstrap),
  because evaluation stops a robot at its goal.
- Randomness comes from one Mersenne Twister seeded with ``seed`` (numpy's legacy
  ``RandomState``; numba's ``np.random`` runs the same generator), drawing only uniform
  floats in a fixed order: per episode, for each robot, a row and a column
  (``int(u * size)``, redrawn while the cell is an obstacle, a goal or taken); per step, for
  each robot not stopped, ``u < ε`` for exploring and then ``int(u * 4)`` for its action. The
  same seed gives the same Q-tables.
- Two implementations of that loop: :func:`train_qlearning` compiles it with numba on the
  step rule of :mod:`navigation.kernel` (about 50 times faster: the study's budgets for 26
  scenarios x 2 EH settings x 10 seeds take minutes, not hours), and
  :func:`train_qlearning_reference` runs it on :class:`navigation.world.GridWorld` in plain
  Python; the tests check that both give the same Q-tables bit for bit.
- With a battery (issue 18) the state is (cell, battery level): ``levels`` times as many
  states; running flat is terminal like reaching the goal (the robot stops).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numba as nb
import numpy as np

from navigation.kernel import _DONE, robot_move, robot_reward, tables
from navigation.scenario import Scenario
from navigation.world import DONE, GridWorld


@dataclass(frozen=True)
class QConstants:
    """Table 4 of the source: exploration rate, discount factor, learning rate."""

    epsilon: float = 0.4
    gamma: float = 0.9
    alpha: float = 0.1


class QAgent:
    """A tabular Q-learning agent whose state is a cell (and battery level) of the grid.

    Parameters
    ----------
    size
        The grid is ``size x size``.
    constants
        Table 4's ε, γ, α.
    table
        A trained Q-table to load (``size * size * levels`` rows, 4 columns).
    levels
        Battery levels in the state (1: no battery, the study's cell-only state).
    """

    def __init__(
        self, size: int, constants: QConstants = QConstants(), table=None, levels: int = 1
    ) -> None:
        self.size = size
        self.levels = levels
        self.constants = constants
        rows = size * size * levels
        self.q = np.zeros((rows, 4)) if table is None else np.asarray(table, dtype=float)

    def state(self, cell, level: int = 0) -> int:
        """Row-major index of a cell, times the levels, plus the battery level."""
        return (cell[0] * self.size + cell[1]) * self.levels + (level if self.levels > 1 else 0)

    def act(self, cell, rng: random.Random, level: int = 0) -> int:
        """ε-greedy action at ``cell`` (with battery ``level``)."""
        if rng.random() < self.constants.epsilon:
            return rng.randrange(4)
        return int(np.argmax(self.q[self.state(cell, level)]))

    def ranked_actions(self, cell, level: int = 0) -> list[int]:
        """Actions at ``cell`` from best to worst Q-value (stable: ties by index)."""
        return [int(a) for a in np.argsort(-self.q[self.state(cell, level)], kind="stable")]

    def learn(
        self,
        state: int,
        action: int,
        reward: float,
        next_state: int,
        terminal: bool,
    ) -> None:
        """The update of Eq 7: Q(s,a) += α (r + γ max Q(s', .) - Q(s,a)) (states as indices)."""
        c = self.constants
        target = reward if terminal else reward + c.gamma * float(self.q[next_state].max())
        self.q[state, action] += c.alpha * (target - self.q[state, action])


def levels_of(scenario: Scenario) -> int:
    """Battery levels a Q-learning state distinguishes (1 without a battery)."""
    return scenario.battery.levels if scenario.battery is not None else 1


def q_policy(agents: list[QAgent]):
    """The ranking policy of trained agents for :func:`navigation.evaluate.rollout`."""

    def policy(world: GridWorld) -> list[list[int]]:
        return [
            a.ranked_actions(world.positions[i], world.battery[i]) for i, a in enumerate(agents)
        ]

    return policy


def _budgets(scenario: Scenario, episodes: int | None, max_steps: int | None) -> tuple[int, int]:
    return episodes or scenario.train.episodes, max_steps or scenario.train.max_steps


def train_qlearning_reference(
    scenario: Scenario,
    use_eh: bool,
    seed: int = 0,
    episodes: int | None = None,
    max_steps: int | None = None,
    constants: QConstants = QConstants(),
) -> list[QAgent]:
    """The training loop in plain Python on :class:`GridWorld` (the reference, module doc)."""
    episodes, max_steps = _budgets(scenario, episodes, max_steps)
    rng = np.random.RandomState(seed)
    world = GridWorld(scenario, use_eh)
    size = scenario.size
    blocked = set(scenario.obstacles) | set(scenario.goals)
    levels = levels_of(scenario)
    agents = [QAgent(size, constants, levels=levels) for _ in range(scenario.n_robots)]
    for _ in range(episodes):
        starts: list[tuple[int, int]] = []
        for _ in range(scenario.n_robots):
            while True:
                cell = (int(rng.random_sample() * size), int(rng.random_sample() * size))
                if cell not in blocked and cell not in starts:
                    break
            starts.append(cell)
        world.reset(starts)
        for _ in range(max_steps):
            for robot, agent in enumerate(agents):
                if world.is_stopped(robot):
                    continue
                cell, level = world.positions[robot], world.battery[robot]
                state = agent.state(cell, level)
                if rng.random_sample() < constants.epsilon:
                    action = int(rng.random_sample() * 4)
                else:
                    action = int(np.argmax(agent.q[state]))
                result = world.step_robot(robot, action)
                terminal = result.kind == DONE or result.flat
                next_state = agent.state(result.cell, result.battery)
                agent.learn(state, action, result.reward, next_state, terminal)
            if world.all_stopped():
                break
    return agents


@nb.njit(cache=True)
def _train(q, seed, episodes, max_steps, size, levels, initial, eps, alpha, gamma,
           cell_of, grid_of, blocked, tgt, goal, harvest, charge, mr, prm):  # fmt: skip
    """The loop of :func:`train_qlearning_reference` over free-cell indices (module doc)."""
    np.random.seed(seed)
    n = goal.shape[0]
    has_b = prm[3] > 0.5
    cells = np.empty(n, np.int64)
    lev = np.empty(n, np.int64)
    for _ in range(episodes):
        for i in range(n):
            while True:
                g = int(np.random.random() * size) * size + int(np.random.random() * size)
                if blocked[g]:
                    continue
                taken = False
                for k in range(i):
                    if cells[k] == cell_of[g]:
                        taken = True
                if not taken:
                    break
            cells[i] = cell_of[g]
            lev[i] = initial
        for _ in range(max_steps):
            for i in range(n):
                if cells[i] == goal[i] or (has_b and lev[i] == 0):
                    continue
                s = grid_of[cells[i]] * levels + (lev[i] if levels > 1 else 0)
                if np.random.random() < eps:
                    a = int(np.random.random() * 4)
                else:
                    a = 0
                    for b in range(1, 4):
                        if q[i, s, b] > q[i, s, a]:
                            a = b
                t, kd = robot_move(i, a, cells, goal[i], tgt)
                new, flat, r = robot_reward(kd, lev[i], t, harvest, charge, mr, prm)
                cells[i] = t
                lev[i] = new
                s2 = grid_of[t] * levels + (new if levels > 1 else 0)
                if kd == _DONE or flat:
                    target = r
                else:
                    best = q[i, s2, 0]
                    for b in range(1, 4):
                        best = max(best, q[i, s2, b])
                    target = r + gamma * best
                q[i, s, a] += alpha * (target - q[i, s, a])
            stopped = True
            for i in range(n):
                if not (cells[i] == goal[i] or (has_b and lev[i] == 0)):
                    stopped = False
            if stopped:
                break


def train_qlearning(
    scenario: Scenario,
    use_eh: bool,
    seed: int = 0,
    episodes: int | None = None,
    max_steps: int | None = None,
    constants: QConstants = QConstants(),
) -> list[QAgent]:
    """Train one agent per robot (numba); budgets default to the scenario's (Tables 8-9, 16)."""
    episodes, max_steps = _budgets(scenario, episodes, max_steps)
    tb = tables(scenario, use_eh)
    size, levels = scenario.size, levels_of(scenario)
    cell_of = np.full(size * size, -1, dtype=np.int64)
    grid_of = np.empty(len(tb.cells), dtype=np.int64)
    for i, (r, c) in enumerate(tb.cells):
        cell_of[r * size + c], grid_of[i] = i, r * size + c
    blocked = np.zeros(size * size, dtype=np.bool_)
    for r, c in (*scenario.obstacles, *scenario.goals):
        blocked[r * size + c] = True
    q = np.zeros((scenario.n_robots, size * size * levels, 4))
    _train(q, seed, episodes, max_steps, size, levels, tb.initial, constants.epsilon,
           constants.alpha, constants.gamma, cell_of, grid_of, blocked, tb.target, tb.goal,
           tb.harvest, tb.charge, tb.move_reward, tb.params)  # fmt: skip
    return [QAgent(size, constants, table=q[i], levels=levels) for i in range(scenario.n_robots)]
