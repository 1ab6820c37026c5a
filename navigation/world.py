"""The one implementation of the grid logic (SPEC section 11).

:class:`GridWorld` holds robot positions and does everything the study's two environments did
twice: bounds, obstacles, robot collisions, goals, the harvest within range and the step
reward. The Q-learning agents call :meth:`GridWorld.step_robot` per robot; the gymnasium face
(:mod:`navigation.gym_env`) calls :meth:`GridWorld.step`, which is the same per-robot step for
every robot in index order. The exact reference (:mod:`navigation.optimal`) reads the same
per-cell tables (:func:`harvest_map`, :func:`move_outcome`).

Rules (the study's ``MultiRobotEnv.step`` and ``get_move_reward``):

- Robots act in index order; a robot already at its goal is done, skipped, and keeps its cell
  (others collide with it).
- A move out of the grid, into an obstacle or into the cell another robot holds *at that
  moment* leaves the robot in place; move reward ``penalty_invalid_move`` (out of bounds) or
  ``penalty_collision``. Reaching the goal gives ``reward_done``; any other step
  ``penalty_move``.
- After its move the robot harvests at its (possibly unchanged) cell: the sum over lights at
  Manhattan distance ``d <= eh_range`` of ``reward_eh`` if ``d == 0`` else ``1 / d**eh_power``.
  Harvest is tracked whether or not EH is in the reward.
- Step reward: ``move`` without EH; ``w * move + (1 - w) * harvest`` with EH.
- The episode is done when every robot is at its goal.

Battery (``scenario.battery``, issue 18; :class:`navigation.scenario.BatteryParams`): after its
move (or bump) a robot's level becomes ``min(capacity, level - move_cost + charge(cell))``
with ``charge`` the harvest rounded down to units (:func:`charge_map`); at ``<= 0`` off its goal
it is *flat* (level 0): it stops, keeps its cell, and the step earns ``penalty_flat`` on top.
A robot is *stopped* when it is at its goal or flat; stopped robots are skipped. With the
``energy`` objective the step reward is :func:`energy_step_reward` instead of the study's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navigation.scenario import Cell, Scenario

#: (d_row, d_col) of actions 0..3: up (row-1), down (row+1), left (col-1), right (col+1).
ACTIONS: tuple[Cell, ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))

MOVED, OUT_OF_BOUNDS, COLLISION, DONE = "moved", "out_of_bounds", "collision", "done"


def harvest_map(scenario: Scenario) -> np.ndarray:
    """Harvest at every cell (``size x size`` floats), Eq 6 of the source with its range."""
    size = scenario.size
    out = np.zeros((size, size))
    p = scenario.reward
    for r in range(size):
        for c in range(size):
            total = 0.0
            for lr, lc in scenario.lights:
                d = abs(r - lr) + abs(c - lc)
                if d == 0:
                    total += p.reward_eh
                elif d <= scenario.eh_range:
                    total += 1.0 / d**p.eh_power
            out[r, c] = total
    return out


def charge_map(scenario: Scenario) -> np.ndarray:
    """Battery units charged at every cell (``size x size`` ints; zeros without a battery)."""
    if scenario.battery is None:
        return np.zeros((scenario.size, scenario.size), dtype=np.int64)
    gain = scenario.battery.harvest_gain
    # the small epsilon keeps exact products such as 5 * 1.0 from rounding down to 4
    return np.floor(gain * harvest_map(scenario) + 1e-9).astype(np.int64)


def battery_after(scenario: Scenario, level: int, charge: int) -> int:
    """Level after one step that charged ``charge`` units (clipped to ``0..capacity``)."""
    b = scenario.battery
    assert b is not None
    return max(0, min(b.capacity, level - b.move_cost + charge))


def energy_step_reward(scenario: Scenario, kind: str, level: int, new_level: int) -> float:
    """Step reward of the energy objective (:class:`navigation.scenario.EnergyReward`)."""
    e = scenario.energy
    r = -e.step_cost + e.energy_value * (new_level - level)
    return r + e.reward_done if kind == DONE else r


def move_outcome(
    scenario: Scenario, cell: Cell, action: int, others: set[Cell]
) -> tuple[Cell, str]:
    """Where ``action`` from ``cell`` takes a robot and why (others = cells held by other robots)."""
    dr, dc = ACTIONS[action]
    target = (cell[0] + dr, cell[1] + dc)
    if not scenario.inside(target):
        return cell, OUT_OF_BOUNDS
    if target in scenario.obstacles or target in others:
        return cell, COLLISION
    return target, MOVED


def move_reward(scenario: Scenario, kind: str) -> float:
    """The move part of the step reward for an outcome kind."""
    p = scenario.reward
    return {
        DONE: p.reward_done,
        OUT_OF_BOUNDS: p.penalty_invalid_move,
        COLLISION: p.penalty_collision,
        MOVED: p.penalty_move,
    }[kind]


def step_reward(scenario: Scenario, kind: str, harvest: float, use_eh: bool) -> float:
    """Total step reward: the move reward, weighted with the harvest when EH is on."""
    move = move_reward(scenario, kind)
    if use_eh:
        w = scenario.reward_weight
        return w * move + (1.0 - w) * harvest
    return move


@dataclass(frozen=True)
class StepResult:
    """What one robot's step did: its new cell, the outcome kind, harvest and reward."""

    cell: Cell
    kind: str
    harvest: float
    reward: float
    battery: int = 0
    flat: bool = False


class GridWorld:
    """Robot positions on a scenario's grid and the step logic.

    Parameters
    ----------
    scenario
        The grid, goals, lights and reward constants.
    use_eh
        Whether the harvest enters the reward (the study's ``use_EH``).
    """

    def __init__(self, scenario: Scenario, use_eh: bool) -> None:
        self.scenario = scenario
        self.use_eh = use_eh
        self.harvest = harvest_map(scenario)
        self.charge = charge_map(scenario)
        self.positions: list[Cell] = []
        self.harvested = [0.0] * scenario.n_robots
        self.battery = [0] * scenario.n_robots
        self.flat = [False] * scenario.n_robots

    def reset(self, starts: tuple[Cell, ...] | list[Cell]) -> None:
        """Place the robots at ``starts``, zero their harvest and fill their batteries to
        the initial level."""
        self.positions = [tuple(map(int, s)) for s in starts]  # type: ignore[misc]
        n = self.scenario.n_robots
        self.harvested = [0.0] * n
        b = self.scenario.battery
        self.battery = [b.initial if b else 0] * n
        self.flat = [False] * n

    def random_starts(self, rng) -> list[Cell]:
        """Distinct random free cells that are not goals (``rng`` has ``integers`` or ``randrange``)."""
        size = self.scenario.size
        chosen: list[Cell] = []
        blocked = set(self.scenario.obstacles) | set(self.scenario.goals)
        draw = rng.randrange if hasattr(rng, "randrange") else rng.integers
        while len(chosen) < self.scenario.n_robots:
            cell = (int(draw(size)), int(draw(size)))
            if cell not in blocked and cell not in chosen:
                chosen.append(cell)
        return chosen

    def is_done(self, robot: int) -> bool:
        """Whether robot ``robot`` is at its goal."""
        return self.positions[robot] == self.scenario.goals[robot]

    def all_done(self) -> bool:
        """Whether every robot is at its goal (a success)."""
        return all(self.is_done(i) for i in range(self.scenario.n_robots))

    def is_stopped(self, robot: int) -> bool:
        """Whether robot ``robot`` is at its goal or flat (it takes no more steps)."""
        return self.flat[robot] or self.is_done(robot)

    def all_stopped(self) -> bool:
        """Whether no robot can move any more (the episode's end)."""
        return all(self.is_stopped(i) for i in range(self.scenario.n_robots))

    def others(self, robot: int) -> set[Cell]:
        """Cells held by the robots other than ``robot``."""
        return {p for i, p in enumerate(self.positions) if i != robot}

    def would_collide(self, robot: int, action: int) -> bool:
        """Whether ``action`` runs robot ``robot`` into an obstacle or another robot now."""
        return (
            move_outcome(self.scenario, self.positions[robot], action, self.others(robot))[1]
            == COLLISION
        )

    def step_robot(self, robot: int, action: int) -> StepResult:
        """Move one robot (it must not be stopped), harvest, charge, and return the reward."""
        sc = self.scenario
        cell, kind = move_outcome(sc, self.positions[robot], int(action), self.others(robot))
        self.positions[robot] = cell
        if cell == sc.goals[robot]:
            kind = DONE
        harvest = float(self.harvest[cell])
        self.harvested[robot] += harvest
        level, flat = self.battery[robot], False
        new_level = level
        if sc.battery is not None:
            new_level = battery_after(sc, level, int(self.charge[cell]))
            flat = new_level == 0 and kind != DONE
        if sc.objective == "energy":
            reward = energy_step_reward(sc, kind, level, new_level)
        else:
            reward = step_reward(sc, kind, harvest, self.use_eh)
        if sc.battery is not None:
            self.battery[robot] = new_level
            self.flat[robot] = flat
            if flat:
                reward += sc.battery.penalty_flat
        return StepResult(cell, kind, harvest, reward, self.battery[robot], flat)

    def step(self, actions) -> tuple[list[StepResult | None], bool]:
        """One joint step (robots in index order; stopped robots skipped, ``None`` for them).

        Returns the per-robot results and whether the episode is over (every robot stopped).
        """
        results: list[StepResult | None] = []
        for robot, action in enumerate(actions):
            stopped = self.is_stopped(robot)
            results.append(None if stopped else self.step_robot(robot, int(action)))
        return results, self.all_stopped()
