"""The gymnasium face of :class:`navigation.world.GridWorld` (SPEC section 11).

Actions are ``MultiDiscrete([4] * n_robots)``; observations a ``Dict`` of integer boxes:
``robots`` (changes), ``goals``, ``obstacles`` and ``lights`` (constant; left out when a
scenario has none, since a zero-size box is no use to a policy), and ``battery`` (each robot's
level, ``0..capacity``) when the scenario has a battery. The step reward is the sum of
:meth:`GridWorld.step` rewards over the robots not yet done, exactly the study's
``MultiRobotEnv``. ``terminated`` when every robot is stopped (at its goal, or flat); ``truncated`` after
``max_episode_steps`` steps (default: the scenario's Q-learning ``max_steps``), which the study
never set, so its PPO episodes could run forever. ``info["EH"]`` holds each robot's harvest so
far, ``info["battery"]`` and ``info["flat"]`` the levels and who ran flat. ``reset(options={"starts": [...]})`` places the robots; otherwise starts are random
free non-goal cells drawn from ``self.np_random``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from navigation.render import render_text
from navigation.scenario import Scenario
from navigation.world import GridWorld


def constant_observation(scenario: Scenario) -> dict[str, np.ndarray]:
    """The parts of an observation that never change: goals, obstacles, lights."""
    out = {"goals": np.array(scenario.goals, dtype=np.int64)}
    if scenario.obstacles:
        out["obstacles"] = np.array(scenario.obstacles, dtype=np.int64)
    if scenario.lights:
        out["lights"] = np.array(scenario.lights, dtype=np.int64)
    return out


def observation(world: GridWorld, constant: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The observation of ``world`` now (robot cells, battery levels, the constant parts)."""
    obs = {"robots": np.array(world.positions, dtype=np.int64)}
    obs.update({k: v.copy() for k, v in constant.items()})
    if world.scenario.battery is not None:
        obs["battery"] = np.array(world.battery, dtype=np.int64)
    return obs


class NavigationEnv(gym.Env):
    """Multi-robot energy-harvesting grid navigation as a gymnasium environment.

    Parameters
    ----------
    scenario
        The grid, goals, lights and reward constants.
    use_eh
        Whether the harvest enters the reward.
    max_episode_steps
        Truncate an episode after this many steps (``None``: the scenario's ``max_steps``).
    render_mode
        ``"ansi"`` renders the grid as text, or ``None``.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(
        self,
        scenario: Scenario,
        use_eh: bool = True,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        self.scenario = scenario
        self.world = GridWorld(scenario, use_eh)
        self.max_episode_steps = max_episode_steps or scenario.train.max_steps
        self.render_mode = render_mode
        n, high = scenario.n_robots, scenario.size - 1
        self.action_space = spaces.MultiDiscrete([4] * n)
        boxes: dict[str, spaces.Space] = {
            "robots": spaces.Box(0, high, shape=(n, 2), dtype=np.int64)
        }
        self._constant = constant_observation(scenario)
        for key, value in self._constant.items():
            boxes[key] = spaces.Box(0, high, shape=value.shape, dtype=np.int64)
        if scenario.battery is not None:
            boxes["battery"] = spaces.Box(0, scenario.battery.capacity, shape=(n,), dtype=np.int64)
        self.observation_space = spaces.Dict(boxes)
        self._steps = 0
        self._trail: list[list] = []

    def _obs(self) -> dict[str, np.ndarray]:
        return observation(self.world, self._constant)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        starts = (options or {}).get("starts")
        if starts is None:
            starts = self.world.random_starts(self.np_random)
        self.world.reset(starts)
        self._steps = 0
        self._trail = [[p] for p in self.world.positions]
        return self._obs(), self._info()

    def _info(self) -> dict:
        w = self.world
        return {
            "EH": np.array(w.harvested),
            "battery": np.array(w.battery),
            "flat": np.array(w.flat),
        }

    def step(self, action):
        results, done = self.world.step(np.asarray(action).tolist())
        self._steps += 1
        for trail, pos in zip(self._trail, self.world.positions, strict=True):
            trail.append(pos)
        reward = float(sum(r.reward for r in results if r is not None))
        truncated = (not done) and self._steps >= self.max_episode_steps
        info = {**self._info(), "steps": [r is not None for r in results]}
        return self._obs(), reward, done, truncated, info

    def render(self):
        if self.render_mode == "ansi":
            return render_text(self.scenario, self._trail)
        return None
