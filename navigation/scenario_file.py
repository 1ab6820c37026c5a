"""Scenario files: a user's own grid as JSON (issue 18; ``easdst navigate run --scenario F.json``).

The file format is the pydantic model :class:`ScenarioFile`; its JSON Schema,
``navigation/scenario.schema.json``, is generated from it (``python -m
navigation.scenario_file --write-schema``) and a test checks that the shipped file is up to
date. Cells are ``[row, col]`` pairs, as everywhere in :mod:`navigation`. Every field but
``size``, ``goals`` and ``starts`` has the study's default (base case 1's reward constants
and budgets, ``w = 0.5``, range 3, 50 steps, no battery, the study's objective).

Errors: malformed JSON, a field of the wrong type or range (pydantic), and inconsistencies
between fields (a goal outside the grid or on an obstacle, a start of the wrong length, ...:
:class:`navigation.scenario.Scenario`'s checks) all raise :class:`ScenarioError` naming the
file and the field as a JSON path (``starts[2]``, ``battery.initial``); the CLI prints it on
one line and exits with status 2, as for instance files.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from easdst.result import write_atomic
from navigation.scenario import (
    BatteryParams,
    EnergyReward,
    RewardParams,
    Scenario,
    ScenarioError,
    TrainParams,
)

SCHEMA_PATH = Path(__file__).with_name("scenario.schema.json")

CellPair = tuple[int, int]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RewardFields(_Model):
    """The study's step reward constants (Tables 6-7)."""

    reward_done: float = Field(default=100.0, description="move reward of reaching the goal")
    penalty_invalid_move: float = Field(default=-2.0, description="move reward of leaving the grid")
    penalty_collision: float = Field(
        default=-5.0, description="move reward of hitting an obstacle/robot"
    )
    penalty_move: float = Field(default=-0.2, description="move reward of any other step")
    reward_eh: float = Field(default=5.0, ge=0, description="harvest on a light")
    eh_power: float = Field(
        default=2.0, ge=0, description="harvest at distance d is 1 / d**eh_power"
    )


class TrainFields(_Model):
    """Training budgets."""

    episodes: int = Field(default=1000, ge=1, description="Q-learning episodes")
    max_steps: int = Field(default=100, ge=1, description="steps per training episode")
    ppo_timesteps: int = Field(default=50_000, ge=1, description="PPO total timesteps")


class BatteryFields(_Model):
    """A battery per robot, in integer units (see navigation.scenario.BatteryParams)."""

    capacity: int = Field(default=12, ge=1, description="largest level (units)")
    initial: int = Field(default=8, ge=1, description="level at the start (<= capacity)")
    move_cost: int = Field(default=1, ge=0, description="units per step (moves and bumps)")
    harvest_gain: float = Field(default=1.0, ge=0, description="units per unit of harvest, floored")
    penalty_flat: float = Field(default=-100.0, description="reward added when a robot runs flat")


class EnergyFields(_Model):
    """The energy-aware reward (objective "energy")."""

    reward_done: float = Field(default=100.0, description="reward of reaching the goal")
    step_cost: float = Field(default=1.0, gt=0, description="cost of every step")
    energy_value: float = Field(default=1.0, ge=0, description="reward per battery unit gained")


class ScenarioFile(_Model):
    """A navigation scenario file (schema version 1)."""

    schema_version: Literal[1] = 1
    name: str = Field(default="user", min_length=1, description="name used in outputs")
    size: int = Field(ge=2, le=64, description="the grid is size x size cells")
    goals: list[CellPair] = Field(min_length=1, description="one [row, col] goal per robot")
    obstacles: list[CellPair] = Field(default_factory=list, description="blocked cells")
    lights: list[CellPair] = Field(default_factory=list, description="light source cells")
    starts: list[list[CellPair]] = Field(
        min_length=1, description="evaluation starts: one [row, col] per robot, per start"
    )
    reward_weight: float = Field(default=0.5, ge=0, le=1, description="w in w*move + (1-w)*EH")
    eh_range: int = Field(default=3, ge=0, description="lights farther (Manhattan) give nothing")
    horizon: int = Field(default=50, ge=1, description="step limit of an evaluation episode")
    objective: Literal["study", "energy"] = Field(default="study", description="reward to optimise")
    reward: RewardFields = RewardFields()
    train: TrainFields = TrainFields()
    battery: BatteryFields | None = Field(default=None, description="null: no battery")
    energy: EnergyFields = EnergyFields()


def _path(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + str(part)
    return out or "(root)"


def _field(text: str) -> str:
    """``"user.starts"`` (a Scenario check) -> ``"starts"``; ``battery.x`` stays."""
    head, _, rest = text.partition(".")
    return rest if rest and head not in ("battery", "energy", "train", "reward") else text


def scenario_from_dict(data: object, file: str | None = None) -> Scenario:
    """Validate a parsed scenario file and build the :class:`Scenario`."""
    try:
        f = ScenarioFile.model_validate(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        raise ScenarioError(
            first["msg"], file=file, field=_path(first["loc"]), fix=f"see {SCHEMA_PATH.name}"
        ) from None

    def cells(items) -> tuple:
        return tuple(tuple(c) for c in items)

    try:
        return Scenario(
            name=f.name,
            size=f.size,
            goals=cells(f.goals),
            obstacles=cells(f.obstacles),
            lights=cells(f.lights),
            reward_weight=f.reward_weight,
            eh_range=f.eh_range,
            reward=RewardParams(**f.reward.model_dump()),
            train=TrainParams(**f.train.model_dump()),
            starts=tuple(cells(s) for s in f.starts),
            horizon=f.horizon,
            battery=BatteryParams(**f.battery.model_dump()) if f.battery else None,
            objective=f.objective,
            energy=EnergyReward(**f.energy.model_dump()),
        )
    except ScenarioError as exc:
        raise ScenarioError(
            exc.detail, file=file, field=_field(exc.field or "(root)"), fix=exc.fix
        ) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file; every problem is a :class:`ScenarioError` naming file and field."""
    file = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror}", file=file) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"malformed JSON: {exc.msg}",
            file=file,
            field=f"line {exc.lineno} column {exc.colno}",
            fix="fix the JSON syntax",
        ) from None
    return scenario_from_dict(data, file)


def scenario_json_schema() -> dict:
    """The JSON Schema of scenario files."""
    schema = ScenarioFile.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "easdst navigation scenario"
    return schema


def schema_text() -> str:
    """The shipped JSON Schema file's exact text."""
    return json.dumps(scenario_json_schema(), sort_keys=True, indent=1) + "\n"


def write_schema(path: Path = SCHEMA_PATH) -> None:
    """Regenerate the shipped JSON Schema file."""
    write_atomic(path, schema_text())


if __name__ == "__main__":  # pragma: no cover
    if "--write-schema" in sys.argv:
        write_schema()
