"""Why the energy-aware optimum is a path, not a loiter: its detours pay for themselves (issue 18).

Under the energy objective a robot that reaches its goal after ``L`` steps with ``B`` units
left has earned ``R = reward_done - c L + v (B - B_0)`` (``c = step_cost``, ``v =
energy_value``; :class:`navigation.scenario.EnergyReward`). Let ``S`` be the shortest path to
the goal that never runs flat (length ``L_S``, and among those the one that leaves the most,
``B_S``). Since the optimum's reward is at least ``S``'s,

    c (L - L_S) <= v (B - B_S),

i.e. every step beyond ``L_S`` buys at least ``c / v`` units. The battery is capped, so
``L - L_S <= v * capacity / c``: a loiter cannot go on. :func:`detour_rows` computes, per start
and robot, the plain shortest path ``L_0`` (BFS, no battery), ``L_S`` and ``B_S`` (the exact DP
with a lexicographic objective: fewest steps, then most energy), and the optimum's ``L`` and
``B``, and whether the inequality holds (it must; a ``False`` is a bug). For several robots
the per-robot numbers use each robot alone; the total inequality then holds whenever the
robots' separate ``S`` paths do not meet (``meet`` column), which the report shows.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

from navigation.evaluate import Trial, replay
from navigation.optimal import joint_dp
from navigation.scenario import Cell, EnergyReward, Scenario, ScenarioError
from navigation.world import ACTIONS


def bfs_length(scenario: Scenario, start: Cell, goal: Cell) -> int | None:
    """Fewest moves from ``start`` to ``goal`` around obstacles (no battery), or ``None``."""
    seen = {start: 0}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal:
            return seen[cell]
        for dr, dc in ACTIONS:
            nxt = (cell[0] + dr, cell[1] + dc)
            if scenario.inside(nxt) and nxt not in scenario.obstacles and nxt not in seen:
                seen[nxt] = seen[cell] + 1
                queue.append(nxt)
    return None


def _shortest_feasible(scenario: Scenario, robot: int, start: Cell) -> list[list[int]]:
    """Plan of robot ``robot`` alone: fewest steps without running flat, then most energy."""
    b = scenario.battery
    assert b is not None
    lexi = EnergyReward(
        reward_done=10.0 * scenario.horizon, step_cost=1.0, energy_value=1.0 / (b.capacity + 2)
    )
    alone = replace(
        scenario,
        name=f"{scenario.name}#S{robot}",
        goals=(scenario.goals[robot],),
        starts=(),
        energy=lexi,
        battery=replace(b, penalty_flat=-10.0 * scenario.horizon),
    )
    return joint_dp(alone, True, [(start,)])[0][1]


def detour_rows(scenario: Scenario, optimum: list[Trial]) -> list[dict]:
    """Per start and robot: ``L_0, L_S, B_S, L, B`` and whether ``c (L - L_S) <= v (B - B_S)``."""
    if scenario.objective != "energy" or scenario.battery is None:
        raise ScenarioError("detours need the energy objective", field=scenario.name)
    c, v = scenario.energy.step_cost, scenario.energy.energy_value
    rows = []
    for k, trial in enumerate(optimum):
        plans = [_shortest_feasible(scenario, i, trial.start[i]) for i in range(len(trial.start))]
        steps = max(len(p) for p in plans)
        joint = [[p[t][0] if t < len(p) else 0 for p in plans] for t in range(steps)]
        together = replay(scenario, True, trial.start, joint)
        for i, start in enumerate(trial.start):
            alone = replace(scenario, goals=(scenario.goals[i],), starts=())
            s = replay(alone, True, [start], plans[i])
            reached = s.reached[0]
            rows.append(
                {
                    "start": k,
                    "robot": i,
                    "L0": bfs_length(scenario, (int(start[0]), int(start[1])), scenario.goals[i]),
                    "LS": s.steps[0] if reached else None,
                    "BS": s.battery[0] if reached else None,
                    "L": trial.steps[i],
                    "B": trial.battery[i],
                    "reached": trial.reached[i],
                    "pays": (
                        c * (trial.steps[i] - s.steps[0])
                        <= v * (trial.battery[i] - s.battery[0]) + 1e-9
                        if reached and trial.reached[i]
                        else None
                    ),
                    "meet": together.steps != [len(p) for p in plans]
                    or together.reached != [True] * len(plans),
                }
            )
    return rows
