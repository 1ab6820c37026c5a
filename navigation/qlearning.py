"""Per-robot tabular Q-learning on :class:`navigation.world.GridWorld` (SPEC section 11, Table 4).

One :class:`QAgent` per robot, state = the robot's cell, ε-greedy with ε = 0.4, α = 0.1,
γ = 0.9 (Table 4). Training follows the source's loop: per episode, random distinct free
starts; up to ``max_steps`` steps; in each step every robot not yet done acts, steps the shared
world and learns from its own transition. Decisions:

- Q-values start at 0, not at the source's -inf (with -inf the update rule of its Eq 7 gives
  NaN on the first visit); ties break towards the lowest action index.
- Reaching the goal is terminal for that robot: its target is the reward alone (no bootstrap),
  because evaluation stops a robot at its goal.
- Randomness comes from one ``random.Random(seed)``; the same seed gives the same Q-tables.
- With a battery (issue 18) the state is (cell, battery level): ``levels`` times as many
  states; running flat is terminal like reaching the goal (the robot stops).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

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


def train_qlearning(
    scenario: Scenario,
    use_eh: bool,
    seed: int = 0,
    episodes: int | None = None,
    max_steps: int | None = None,
    constants: QConstants = QConstants(),
) -> list[QAgent]:
    """Train one agent per robot; budgets default to the scenario's (Tables 8-9, 16)."""
    episodes = episodes or scenario.train.episodes
    max_steps = max_steps or scenario.train.max_steps
    rng = random.Random(seed)
    world = GridWorld(scenario, use_eh)
    levels = levels_of(scenario)
    agents = [QAgent(scenario.size, constants, levels=levels) for _ in range(scenario.n_robots)]
    for _ in range(episodes):
        world.reset(world.random_starts(rng))
        for _ in range(max_steps):
            for robot, agent in enumerate(agents):
                if world.is_stopped(robot):
                    continue
                state = agent.state(world.positions[robot], world.battery[robot])
                action = agent.act(world.positions[robot], rng, world.battery[robot])
                result = world.step_robot(robot, action)
                terminal = result.kind == DONE or result.flat
                next_state = agent.state(result.cell, result.battery)
                agent.learn(state, action, result.reward, next_state, terminal)
            if world.all_stopped():
                break
    return agents
