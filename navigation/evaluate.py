"""Evaluation of a navigation policy from fixed starts (SPEC section 11, Tables 11-20).

Protocol (the study's ``navigate_env``): from each fixed start, greedy actions for at most
``scenario.horizon`` (50) steps; robots act in index order; a robot whose best action would
collide (obstacle or robot) takes its next best, and so on (if every action collides it takes
its best). A robot stops at its goal. The reward of a robot is the sum of its step rewards
until it reaches its goal or the step limit; the exact optimum (:mod:`navigation.optimal`)
maximises exactly this sum, totalled over robots, so every learner's total is ``<=`` it.

Per-run metrics (the study's ``generate_ratio_results`` and test reports): failures and
successes (a start succeeds when every robot reaches its goal), and over successful starts the
mean over robots of path length (steps to the goal), reward and harvest. With a battery a
robot that runs flat stops (its start fails); ``flat`` counts such robots over all starts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

from navigation.scenario import Cell, Scenario
from navigation.world import GridWorld

#: A policy maps the world (before a joint step) to one action ranking per robot.
RankingPolicy = Callable[[GridWorld], list[list[int]]]


@dataclass
class Trial:
    """One evaluation episode from one start."""

    start: list[Cell]
    paths: list[list[Cell]]
    actions: list[list[int]]
    reached: list[bool]
    steps: list[int]
    reward: list[float]
    eh: list[float]
    battery: list[int] = field(default_factory=list)
    flat: list[bool] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """Whether every robot reached its goal."""
        return all(self.reached)

    @property
    def total_reward(self) -> float:
        """Reward summed over robots (the quantity the exact optimum maximises)."""
        return sum(self.reward)

    def to_dict(self) -> dict:
        """JSON-ready form, with ``success`` and ``total_reward``."""
        out = asdict(self)
        out.update(success=self.success, total_reward=self.total_reward)
        return out


def _new_trial(world: GridWorld, start) -> Trial:
    n = world.scenario.n_robots
    world.reset(start)
    return Trial(
        start=list(world.positions),
        paths=[[p] for p in world.positions],
        actions=[[] for _ in range(n)],
        reached=[world.is_done(i) for i in range(n)],
        steps=[0] * n,
        reward=[0.0] * n,
        eh=[0.0] * n,
        battery=list(world.battery),
        flat=[False] * n,
    )


def _record(trial: Trial, world: GridWorld, robot: int, action: int) -> None:
    result = world.step_robot(robot, action)
    trial.actions[robot].append(action)
    trial.paths[robot].append(result.cell)
    trial.steps[robot] += 1
    trial.reward[robot] += result.reward
    trial.eh[robot] += result.harvest
    trial.reached[robot] = world.is_done(robot)
    trial.battery[robot] = result.battery
    trial.flat[robot] = result.flat


def rollout(
    scenario: Scenario, use_eh: bool, start: Sequence[Cell], policy: RankingPolicy
) -> Trial:
    """Run the greedy evaluation episode of ``policy`` from ``start``."""
    world = GridWorld(scenario, use_eh)
    trial = _new_trial(world, start)
    for _ in range(scenario.horizon):
        if world.all_stopped():
            break
        rankings = policy(world)
        for robot in range(scenario.n_robots):
            if world.is_stopped(robot):
                continue
            ranking = rankings[robot]
            action = next((a for a in ranking if not world.would_collide(robot, a)), ranking[0])
            _record(trial, world, robot, action)
    return trial


def replay(scenario: Scenario, use_eh: bool, start: Sequence[Cell], joint_actions) -> Trial:
    """Replay joint actions (one list per step; entries of done robots are ignored)."""
    world = GridWorld(scenario, use_eh)
    trial = _new_trial(world, start)
    for actions in joint_actions[: scenario.horizon]:
        if world.all_stopped():
            break
        for robot, action in enumerate(actions):
            if not world.is_stopped(robot):
                _record(trial, world, robot, int(action))
    return trial


def summarise(trials: list[Trial]) -> dict:
    """Failures, successes and the averages over successful starts (Tables 11-20)."""
    good = [t for t in trials if t.success]

    def mean_of(attr: str) -> float:
        if not good:
            return 0.0
        return sum(sum(getattr(t, attr)) / len(getattr(t, attr)) for t in good) / len(good)

    return {
        "failures": len(trials) - len(good),
        "successes": len(good),
        "avg_path_length": mean_of("steps"),
        "avg_reward": mean_of("reward"),
        "avg_eh": mean_of("eh"),
        "mean_total_reward": sum(t.total_reward for t in trials) / max(1, len(trials)),
        "flat": sum(sum(t.flat) for t in trials),
    }


def ratio_results(no_eh: dict, eh: dict) -> dict:
    """Anomaly, EH ratio, path ratio and trade-off of an EH run against its no-EH run (in %).

    As in the study: anomaly when the EH run harvests no more than the no-EH run; a ratio
    with a zero denominator is ``nan``.
    """

    def pct(a: float, b: float) -> float:
        return a / b * 100 if b else float("nan")

    eh_ratio = pct(eh["avg_eh"], no_eh["avg_eh"])
    path_ratio = pct(eh["avg_path_length"], no_eh["avg_path_length"])
    return {
        "anomaly": eh["avg_eh"] <= no_eh["avg_eh"],
        "eh_ratio": eh_ratio,
        "path_ratio": path_ratio,
        "trade_off": pct(eh_ratio, path_ratio),
    }
