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
    """A tabular Q-learning agent whose state is a cell of a ``size x size`` grid."""

    def __init__(self, size: int, constants: QConstants = QConstants(), table=None) -> None:
        self.size = size
        self.constants = constants
        self.q = np.zeros((size * size, 4)) if table is None else np.asarray(table, dtype=float)

    def state(self, cell) -> int:
        """Row-major index of a cell."""
        return cell[0] * self.size + cell[1]

    def act(self, cell, rng: random.Random) -> int:
        """ε-greedy action at ``cell``."""
        if rng.random() < self.constants.epsilon:
            return rng.randrange(4)
        return int(np.argmax(self.q[self.state(cell)]))

    def ranked_actions(self, cell) -> list[int]:
        """Actions at ``cell`` from best to worst Q-value (stable: ties by index)."""
        return [int(a) for a in np.argsort(-self.q[self.state(cell)], kind="stable")]

    def learn(self, cell, action: int, reward: float, next_cell, terminal: bool) -> None:
        """The update of Eq 7: Q(s,a) += α (r + γ max Q(s', .) - Q(s,a))."""
        s, c = self.state(cell), self.constants
        target = (
            reward if terminal else reward + c.gamma * float(self.q[self.state(next_cell)].max())
        )
        self.q[s, action] += c.alpha * (target - self.q[s, action])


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
    agents = [QAgent(scenario.size, constants) for _ in range(scenario.n_robots)]
    for _ in range(episodes):
        world.reset(world.random_starts(rng))
        for _ in range(max_steps):
            for robot, agent in enumerate(agents):
                if world.is_done(robot):
                    continue
                cell = world.positions[robot]
                action = agent.act(cell, rng)
                result = world.step_robot(robot, action)
                agent.learn(cell, action, result.reward, result.cell, result.kind == DONE)
            if world.all_done():
                break
    return agents
