"""A navigation scenario: the grid, the robots' goals, the lights and the reward (SPEC section 11).

A :class:`Scenario` is one immutable, validated object that every part of the package reads:
the environment logic (:mod:`navigation.world`), both learners, the exact reference
(:mod:`navigation.optimal`) and the evaluation. Cells are ``(row, col)`` tuples, as in the
source's code (action 0 = row - 1, 1 = row + 1, 2 = col - 1, 3 = col + 1).

Beyond the study (issue 18):

- :class:`BatteryParams` (``Scenario.battery``, off when ``None``): every robot carries a
  battery of integer units; a step (a bump too) costs ``move_cost`` units and the robot then
  charges the study's harvest at its cell times ``harvest_gain``, **rounded down to whole
  units** (decision: integer levels make the battery an exact, finite DP state, and the
  environment, the DP and the evaluation all use the same rounded charge). A robot whose level
  reaches 0 anywhere but on its goal is *flat*: it stops where it is (an obstacle for the
  others), earns ``penalty_flat`` once, and its start counts as a failure.
- ``Scenario.objective``: ``"study"`` (Eq 6 reward of the study, with or without EH) or
  ``"energy"``, the well-posed energy-aware reward of :class:`EnergyReward` (needs a battery).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

from easdst.errors import EasdstError

Cell = tuple[int, int]


class ScenarioError(EasdstError):
    """An inconsistent navigation scenario or study configuration."""


@dataclass(frozen=True)
class RewardParams:
    """The step reward constants of Tables 6-7 (SPEC section 11).

    Parameters
    ----------
    reward_done
        Move reward of the step on which a robot reaches its goal.
    penalty_invalid_move
        Move reward of a step that would leave the grid (the robot stays).
    penalty_collision
        Move reward of a step into an obstacle or another robot (the robot stays).
    penalty_move
        Move reward of any other step.
    reward_eh
        Harvest at distance 0 from a light.
    eh_power
        Harvest at distance ``d`` in ``1..range`` is ``1 / d**eh_power``.
    """

    reward_done: float = 100.0
    penalty_invalid_move: float = -2.0
    penalty_collision: float = -5.0
    penalty_move: float = -0.2
    reward_eh: float = 5.0
    eh_power: float = 2.0


@dataclass(frozen=True)
class BatteryParams:
    """A battery per robot, in integer units (issue 18).

    Parameters
    ----------
    capacity
        Largest level (units); charging beyond it is lost.
    initial
        Level of every robot at the start of an episode (``1..capacity``).
    move_cost
        Units a step costs, whether the robot moves or bumps (it tried to move).
    harvest_gain
        Battery units per unit of the study's harvest; the charge of a step is
        ``floor(harvest_gain * harvest(cell))``.
    penalty_flat
        Reward added once on the step on which a robot runs flat.
    """

    capacity: int = 12
    initial: int = 8
    move_cost: int = 1
    harvest_gain: float = 1.0
    penalty_flat: float = -100.0

    def __post_init__(self) -> None:
        if self.capacity < 1:
            raise ScenarioError("capacity must be >= 1", field="battery.capacity")
        if not 1 <= self.initial <= self.capacity:
            raise ScenarioError(f"initial must be in 1..{self.capacity}", field="battery.initial")
        if self.move_cost < 0:
            raise ScenarioError("move_cost must be >= 0", field="battery.move_cost")
        if self.harvest_gain < 0:
            raise ScenarioError("harvest_gain must be >= 0", field="battery.harvest_gain")

    @property
    def levels(self) -> int:
        """Number of battery levels, ``0..capacity``."""
        return self.capacity + 1


@dataclass(frozen=True)
class EnergyReward:
    """The well-posed energy-aware reward (``Scenario.objective == "energy"``, issue 18).

    A robot's step earns ``-step_cost + energy_value * (level' - level)``, plus ``reward_done``
    on the step it reaches its goal (plus the battery's ``penalty_flat`` if it runs flat). The
    energy terms telescope: a robot that reaches its goal after ``L`` steps has earned
    ``reward_done - step_cost * L + energy_value * (B_end - B_0)``, i.e. *reach the goal with
    the most energy left, each step costing* ``step_cost``. Because the battery is capped, the
    loiter that maximises the study's reward stops paying once the battery is full, and a
    detour of ``k`` extra steps is taken only if it leaves at least ``k * step_cost /
    energy_value`` more units at the goal (it pays for itself).

    Parameters
    ----------
    reward_done
        Reward of reaching the goal.
    step_cost
        Cost of every step (time).
    energy_value
        Reward per battery unit gained (negative when spent).
    """

    reward_done: float = 100.0
    step_cost: float = 1.0
    energy_value: float = 1.0

    def __post_init__(self) -> None:
        if self.step_cost <= 0:
            raise ScenarioError("step_cost must be > 0", field="energy.step_cost")
        if self.energy_value < 0:
            raise ScenarioError("energy_value must be >= 0", field="energy.energy_value")


OBJECTIVES = ("study", "energy")


@dataclass(frozen=True)
class TrainParams:
    """Training budgets of Tables 6-9 and 16.

    Parameters
    ----------
    episodes
        Q-learning episodes (Tables 8-9).
    max_steps
        Steps per Q-learning episode, also the truncation of the gymnasium episodes PPO
        trains on.
    ppo_timesteps
        PPO total timesteps (Tables 6-7).
    """

    episodes: int = 1000
    max_steps: int = 100
    ppo_timesteps: int = 50_000

    def __post_init__(self) -> None:
        for name in ("episodes", "max_steps", "ppo_timesteps"):
            if getattr(self, name) < 1:
                raise ScenarioError(f"{name} must be >= 1", field=f"train.{name}")


@dataclass(frozen=True)
class Scenario:
    """One environment instance of the study.

    Parameters
    ----------
    name
        Identifier used on the CLI and in the result store (``base1``, ``grid20-r2``, ...).
    size
        The grid is ``size x size`` cells.
    goals
        One goal cell per robot; the number of robots is ``len(goals)``.
    obstacles
        Blocked cells.
    lights
        Light source cells (robots harvest near them).
    reward_weight
        ``w`` in ``w * move + (1 - w) * EH`` when EH is on.
    eh_range
        Lights farther than this Manhattan distance give nothing.
    reward
        Step reward constants.
    train
        Training budgets.
    starts
        Fixed evaluation start positions: one tuple of cells (one per robot) per trial.
    horizon
        Step limit of an evaluation episode (50 in the study) and of the exact optimum.
    battery
        The robots' battery, or ``None`` (the study: no battery, nobody runs flat).
    objective
        ``"study"`` (the study's reward) or ``"energy"`` (:class:`EnergyReward`, needs a
        battery).
    energy
        Constants of the energy-aware reward.
    """

    name: str
    size: int
    goals: tuple[Cell, ...]
    obstacles: tuple[Cell, ...]
    lights: tuple[Cell, ...]
    reward_weight: float = 0.5
    eh_range: int = 3
    reward: RewardParams = field(default_factory=RewardParams)
    train: TrainParams = field(default_factory=TrainParams)
    starts: tuple[tuple[Cell, ...], ...] = ()
    horizon: int = 50
    battery: BatteryParams | None = None
    objective: str = "study"
    energy: EnergyReward = field(default_factory=EnergyReward)

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ScenarioError(
                f"unknown objective {self.objective!r}",
                field=f"{self.name}.objective",
                fix=" or ".join(OBJECTIVES),
            )
        if self.objective == "energy" and self.battery is None:
            raise ScenarioError(
                "the energy objective needs a battery", field=f"{self.name}.battery"
            )
        if self.horizon < 1:
            raise ScenarioError("horizon must be >= 1", field=f"{self.name}.horizon")
        if self.size < 2:
            raise ScenarioError("grid size must be >= 2", field=f"{self.name}.size")
        if not self.goals:
            raise ScenarioError(
                "need at least one goal (one per robot)", field=f"{self.name}.goals"
            )
        if not 0.0 <= self.reward_weight <= 1.0:
            raise ScenarioError(
                "reward_weight must be in [0, 1]", field=f"{self.name}.reward_weight"
            )
        for what in ("goals", "obstacles", "lights"):
            for cell in getattr(self, what):
                if not self.inside(cell):
                    raise ScenarioError(
                        f"cell {cell} is outside the {self.size}x{self.size} grid",
                        field=f"{self.name}.{what}",
                    )
        if set(self.goals) & set(self.obstacles) or len(set(self.goals)) != len(self.goals):
            raise ScenarioError("goals must be distinct free cells", field=f"{self.name}.goals")
        for k, start in enumerate(self.starts):
            if len(start) != self.n_robots or len(set(start)) != len(start):
                raise ScenarioError(
                    f"start {k} must give {self.n_robots} distinct cells",
                    field=f"{self.name}.starts",
                )
            for cell in start:
                if not self.inside(cell) or cell in self.obstacles:
                    raise ScenarioError(
                        f"start cell {cell} is outside or blocked", field=f"{self.name}.starts"
                    )

    @property
    def n_robots(self) -> int:
        """Number of robots (one per goal)."""
        return len(self.goals)

    def inside(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid."""
        return 0 <= cell[0] < self.size and 0 <= cell[1] < self.size

    def free_cells(self) -> list[Cell]:
        """All cells that are not obstacles, row-major."""
        blocked = set(self.obstacles)
        cells = [(r, c) for r in range(self.size) for c in range(self.size)]
        return [cell for cell in cells if cell not in blocked]

    def to_dict(self) -> dict:
        """A JSON-ready dictionary (tuples become lists)."""
        return json.loads(json.dumps(asdict(self)))

    def key(self) -> str:
        """A short hash of everything that changes training or evaluation (the cache key)."""
        text = json.dumps(self.to_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]
