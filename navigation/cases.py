"""The study's base cases and the scenarios of Table 10 (SPEC section 11, notes/seed-code.md 2).

Decisions, where the source leaves a gap:

- **Base cases** are the study's ``models.py``: base 1 = 10x10, goal (7,2), obstacles (3,3),
  (5,7), (8,4), lights (2,5), (5,5), (8,5); base 2 adds the goal (1,1); the 5x5 cases have
  goal (4,2) [+ (1,1)], obstacle (3,3), light (2,3). All use ``w = 0.5`` and range 3.
- **Reward constants** are Table 6 (one robot) and Table 7 (two robots); training budgets are
  Tables 8-9 (Q-learning) and 6-7 (PPO), and Table 16 for the 5x5 and 20x20 grids.
- **20x20 grid**: the source does not publish its layout. Its Table 14 paths (6.8 steps from
  the 10x10 start list) show that it kept the base layout and starts in a larger grid; so do we.
- **Light scenarios** use the study's per-test harvest constants (1 light: EH 3 / power 2;
  7 sparse: 2/2 for one robot, 10/2 for two; 7 clustered: 0/0 for one robot, 5/2 for two).
  In the study's file these overrides alias one shared dict, so what its runs really used is
  uncertain; we apply each override to its own scenario only.
- **Evaluation starts** are the first 10 entries of the study's fixed start lists (``util.py``;
  the 5x5 lists for the small grid).
- **Table 14** (the grid sizes run with the base cases' budgets, before the grid parameter test
  of Table 15 chose Table 16's) are the ``t14-*`` scenarios: the grid layouts with the 10x10
  budgets of Tables 6-9.
- **Table 15, PPO** (the "Total Timesteps" column): ``t15-<grid>-t<T>`` is the grid
  scenario with PPO budget ``T`` and Table 16's max steps per episode (the study varied only
  the timesteps for PPO); the budget Table 16 chose is the grid scenario itself
  (:func:`table15_ppo_name`), so Table 17's PPO runs are also that row of Table 15.
- **Energy-aware variants** (issue 18): ``energy-<name>`` is scenario ``<name>`` with a battery
  (:data:`ENERGY_BATTERY`: 12 units, 8 at the start, 1 per step) and the energy objective
  (:class:`navigation.scenario.EnergyReward` defaults). With 8 units a robot reaches a goal up
  to 8 steps away unaided; from farther starts it must charge near a light on the way.
- **Three robots** (beyond the study, which stopped at two): ``r3-grid5`` is the 5x5 case
  with a third goal (0, 4) and a third start list (:data:`SMALL_R3`, chosen by hand: free,
  distinct from the first two robots' starts and from every goal), Q-learning budget 5000
  episodes x 100 steps, PPO 50k; ``energy-r3-grid5`` its battery variant.
"""

from __future__ import annotations

from dataclasses import replace

from navigation.scenario import (
    BatteryParams,
    Cell,
    RewardParams,
    Scenario,
    ScenarioError,
    TrainParams,
)

OBSTACLES: tuple[Cell, ...] = ((3, 3), (5, 7), (8, 4))
LIGHTS: tuple[Cell, ...] = ((2, 5), (5, 5), (8, 5))
LIGHTS_1: tuple[Cell, ...] = ((5, 5),)
LIGHTS_7_SPARSE: tuple[Cell, ...] = LIGHTS + ((1, 2), (9, 2), (3, 9), (7, 9))
LIGHTS_7_CLUSTERED: tuple[Cell, ...] = ((5, 5), (4, 5), (6, 5), (5, 4), (5, 6), (4, 4), (6, 6))
GOALS: tuple[Cell, ...] = ((7, 2), (1, 1))
SMALL_GOALS: tuple[Cell, ...] = ((4, 2), (1, 1))

START_R1: tuple[Cell, ...] = (
    (0, 2),
    (6, 7),
    (0, 7),
    (8, 3),
    (1, 2),
    (9, 7),
    (9, 8),
    (3, 7),
    (3, 1),
    (8, 5),
)
START_R2: tuple[Cell, ...] = (
    (4, 0),
    (9, 9),
    (5, 0),
    (0, 3),
    (9, 6),
    (5, 9),
    (6, 9),
    (4, 9),
    (9, 0),
    (6, 2),
)
SMALL_R1: tuple[Cell, ...] = (
    (2, 2),
    (4, 0),
    (4, 3),
    (1, 4),
    (0, 0),
    (4, 4),
    (0, 2),
    (2, 1),
    (3, 2),
    (2, 3),
)
SMALL_R2: tuple[Cell, ...] = (
    (1, 3),
    (1, 0),
    (0, 3),
    (4, 4),
    (4, 1),
    (3, 0),
    (0, 1),
    (1, 4),
    (2, 1),
    (4, 0),
)

SMALL_R3: tuple[Cell, ...] = (
    (0, 0),
    (0, 2),
    (2, 0),
    (3, 1),
    (2, 4),
    (0, 1),
    (4, 4),
    (4, 3),
    (1, 2),
    (0, 3),
)
THIRD_GOAL_5: Cell = (0, 4)
#: The battery of the energy-aware variants.
ENERGY_BATTERY = BatteryParams(capacity=12, initial=8, move_cost=1, harvest_gain=1.0)

#: Table 6 (one robot) and Table 7 (two robots).
REWARD = {
    1: RewardParams(100.0, -2.0, -5.0, -0.2, 5.0, 2.0),
    2: RewardParams(1000.0, -5.0, -2.0, -0.2, 5.0, 2.0),
}
#: Tables 6-9 (10x10) and Table 16 (5x5, 20x20): (episodes, max steps, PPO timesteps).
TRAIN = {
    (10, 1): TrainParams(1000, 100, 50_000),
    (10, 2): TrainParams(10_000, 200, 100_000),
    (5, 1): TrainParams(2000, 100, 20_000),
    (5, 2): TrainParams(3000, 100, 50_000),
    (20, 1): TrainParams(1000, 100, 20_000),
    (20, 2): TrainParams(5000, 200, 100_000),
}
#: Per-test harvest constants of the light scenarios: (reward_eh, eh_power) per robot count.
LIGHT_EH = {
    "lights1": {1: (3.0, 2.0), 2: (3.0, 2.0)},
    "lights7s": {1: (2.0, 2.0), 2: (10.0, 2.0)},
    "lights7c": {1: (0.0, 0.0), 2: (5.0, 2.0)},
}


def _starts(
    first: tuple[Cell, ...], second: tuple[Cell, ...], robots: int
) -> tuple[tuple[Cell, ...], ...]:
    return tuple(tuple(pair[:robots]) for pair in zip(first, second, strict=True))


def base_case(robots: int, size: int = 10) -> Scenario:
    """Base case 1 (one robot) or 2 (two robots) on the 10x10 grid, or its 5x5 / 20x20 variant."""
    if robots not in (1, 2):
        raise ScenarioError("the base cases have 1 or 2 robots", field="robots")
    goals: tuple[Cell, ...]
    obstacles: tuple[Cell, ...]
    lights: tuple[Cell, ...]
    if size == 5:
        goals, obstacles, lights = SMALL_GOALS[:robots], ((3, 3),), ((2, 3),)
        starts = _starts(SMALL_R1, SMALL_R2, robots)
        name = f"grid5-r{robots}"
    elif size in (10, 20):
        goals, obstacles, lights = GOALS[:robots], OBSTACLES, LIGHTS
        starts = _starts(START_R1, START_R2, robots)
        name = f"base{robots}" if size == 10 else f"grid20-r{robots}"
    else:
        raise ScenarioError(
            f"no base layout for a {size}x{size} grid", field="size", fix="5, 10 or 20"
        )
    return Scenario(
        name=name,
        size=size,
        goals=goals,
        obstacles=obstacles,
        lights=lights,
        reward=REWARD[robots],
        train=TRAIN[(size, robots)],
        starts=starts,
    )


def three_robot_case() -> Scenario:
    """The 5x5 case with a third robot (goal (0, 4), starts :data:`SMALL_R3`)."""
    two = base_case(2, 5)
    starts = tuple((a, b, c) for (a, b), c in zip(two.starts, SMALL_R3, strict=True))
    return replace(
        two,
        name="r3-grid5",
        goals=two.goals + (THIRD_GOAL_5,),
        starts=starts,
        train=TrainParams(5000, 100, 50_000),
    )


def energy_variant(scenario: Scenario, battery: BatteryParams = ENERGY_BATTERY) -> Scenario:
    """``scenario`` with a battery and the energy-aware objective, named ``energy-<name>``."""
    return replace(scenario, name=f"energy-{scenario.name}", battery=battery, objective="energy")


def table10_scenarios() -> dict[str, Scenario]:
    """Every scenario of Table 10, one variable changed per scenario from its base case."""
    out: dict[str, Scenario] = {}
    for robots in (1, 2):
        base = base_case(robots)
        out[base.name] = base
        for size in (5, 20):
            sc = base_case(robots, size)
            out[sc.name] = sc
        for family, lights in (
            ("lights1", LIGHTS_1),
            ("lights7s", LIGHTS_7_SPARSE),
            ("lights7c", LIGHTS_7_CLUSTERED),
        ):
            eh, power = LIGHT_EH[family][robots]
            reward = replace(base.reward, reward_eh=eh, eh_power=power)
            name = f"{family}-r{robots}"
            out[name] = replace(base, name=name, lights=lights, reward=reward)
        for pct in (40, 60, 80):
            name = f"weight{pct}-r{robots}"
            out[name] = replace(base, name=name, reward_weight=pct / 100)
        for rng in (2, 5):
            name = f"range{rng}-r{robots}"
            out[name] = replace(base, name=name, eh_range=rng)
    return out


def table14_scenarios() -> dict[str, Scenario]:
    """The grid-size scenarios with the base cases' budgets (the source's Table 14)."""
    out = {}
    for robots in (1, 2):
        for size in (5, 20):
            sc = base_case(robots, size)
            name = f"t14-{sc.name}"
            out[name] = replace(sc, name=name, train=TRAIN[(10, robots)])
    return out


#: The source's Table 15: the grid parameter test's Q-learning budgets (episodes, max steps).
TABLE15_Q = {
    (5, 1): ((500, 1000, 2000), (50, 100)),
    (5, 2): ((1000, 2000, 3000), (100, 200)),
    (20, 1): ((1000, 5000, 10000), (100, 200)),
    (20, 2): ((5000, 10000, 20000), (200, 400)),
}


def table15_scenarios() -> dict[str, Scenario]:
    """The grid layouts with every Q-learning budget of Table 15 (``t15-grid5-r1-e500-m50``)."""
    out = {}
    for (size, robots), (episodes, steps) in TABLE15_Q.items():
        sc = base_case(robots, size)
        for e in episodes:
            for m in steps:
                name = f"t15-{sc.name}-e{e}-m{m}"
                train = TrainParams(e, m, sc.train.ppo_timesteps)
                out[name] = replace(sc, name=name, train=train)
    return out


#: The source's Table 15: the grid parameter test's PPO budgets ("Total Timesteps").
TABLE15_PPO = {
    (5, 1): (10_000, 20_000, 50_000),
    (5, 2): (20_000, 50_000),
    (20, 1): (20_000, 50_000, 100_000),
    (20, 2): (50_000, 100_000),
}


def table15_ppo_name(size: int, robots: int, timesteps: int) -> str:
    """The scenario of Table 15's PPO budget ``timesteps`` on the ``size`` grid.

    The budget Table 16 chose is the grid scenario itself (``grid5-r1``: the runs of Table 17
    serve both tables); any other is ``t15-grid5-r1-t10000``, the same scenario with that
    PPO budget (the max steps of an episode stay Table 16's).
    """
    base = base_case(robots, size)
    if timesteps == base.train.ppo_timesteps:
        return base.name
    return f"t15-{base.name}-t{timesteps}"


def table15_ppo_scenarios() -> dict[str, Scenario]:
    """The grid layouts with every PPO budget of Table 15 but Table 16's (see above)."""
    out = {}
    for (size, robots), budgets in TABLE15_PPO.items():
        sc = base_case(robots, size)
        for t in budgets:
            name = table15_ppo_name(size, robots, t)
            if name != sc.name:
                train = replace(sc.train, ppo_timesteps=t)
                out[name] = replace(sc, name=name, train=train)
    return out


def all_scenarios() -> dict[str, Scenario]:
    """Every named scenario: Tables 10, 14, 15, three robots, and their energy variants."""
    study = {
        **table10_scenarios(),
        **table14_scenarios(),
        **table15_scenarios(),
        **table15_ppo_scenarios(),
    }
    three = three_robot_case()
    out = {**study, three.name: three}
    for sc in [*table10_scenarios().values(), three]:
        variant = energy_variant(sc)
        out[variant.name] = variant
    return out


#: Which Table of the source each scenario family reproduces.
FAMILY_TABLE = {
    "base": "Table 11 (multi-robot)",
    "t14": "Table 14 (grid size, base-case budgets)",
    "t15": "Table 15 (grid parameter test, Q-learning and PPO)",
    "grid": "Table 17 (grid size, Table 16 budgets)",
    "lights": "Table 18 (light sources)",
    "weight": "Table 19 (reward weight)",
    "range": "Table 20 (EH range)",
    "r3": "Three robots (beyond the study)",
    "energy": "Energy-aware reward with a battery (beyond the study)",
}


def family_of(name: str) -> str:
    """The scenario family (``base``, ``grid``, ``lights``, ``weight``, ``range``) of a name."""
    for family in FAMILY_TABLE:
        if name.startswith(family):
            return family
    return "other"


def get_scenario(name: str) -> Scenario:
    """Look a named scenario up (:func:`all_scenarios`), or load a scenario file (``*.json``,
    :mod:`navigation.scenario_file`); a one-line error names the choices."""
    if name.endswith(".json"):
        from navigation.scenario_file import load_scenario

        return load_scenario(name)
    scenarios = all_scenarios()
    if name not in scenarios:
        raise ScenarioError(
            f"unknown scenario {name!r}", field="scenario", fix="one of " + ", ".join(scenarios)
        )
    return scenarios[name]
