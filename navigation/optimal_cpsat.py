"""Time-expanded CP-SAT model of the two-robot optimum (SPEC section 11; see navigation.optimal).

Nodes are (robot, step, cell); arcs are what one robot can do in one step from a cell:

- a *move* arc to a free neighbour (its reward: ``reward_done`` at the robot's goal, else
  ``penalty_move``; plus the weighted harvest at the neighbour when EH is on);
- a *bump* arc back to the same cell (out of the grid or into an obstacle: the best of the two
  penalties the cell offers), only at cells next to a wall or an obstacle;
- a *robot-bump* arc back to the same cell with ``penalty_collision``, only while the other
  robot stands next to it;
- at its goal a robot is done: one zero-reward arc keeps it there.

Constraints, each in its own function: flow conservation from the start (``_flow``); vertex
conflicts (``_vertex_conflicts``); swap conflicts (``_swap_conflicts``); the move order of the
environment, robot 0 before robot 1 within a step (``_move_order``: robot 0 may not enter the
cell robot 1 holds before the step, robot 1 may not enter the cell robot 0 holds after it); and
robot-bumps need a neighbour robot (``_robot_bumps``). Vertex and swap conflicts are implied by
the move order; they are stated for the reader. Cells farther from a robot's start than the
step index are left out. Objective: maximise the summed scaled arc rewards.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from ortools.sat.python import cp_model

from navigation.scenario import Cell, Scenario, ScenarioError
from navigation.world import ACTIONS, COLLISION, DONE, harvest_map, move_outcome, step_reward

SCALE = 1_000_000


@dataclass
class CpsatResult:
    """Outcome of one CP-SAT solve: status, objective (float, from the scaled one), actions."""

    status: str
    objective: float
    bound: float
    actions: list[list[int]]
    time_s: float


def _distances(scenario: Scenario, start: Cell) -> dict[Cell, int]:
    dist, queue = {start: 0}, deque([start])
    while queue:
        cell = queue.popleft()
        for dr, dc in ACTIONS:
            nb = (cell[0] + dr, cell[1] + dc)
            if scenario.inside(nb) and nb not in scenario.obstacles and nb not in dist:
                dist[nb] = dist[cell] + 1
                queue.append(nb)
    return dist


class _Model:
    def __init__(self, scenario: Scenario, use_eh: bool, start) -> None:
        self.sc, self.use_eh, self.T = scenario, use_eh, scenario.horizon
        self.m = cp_model.CpModel()
        self.harvest = harvest_map(scenario)
        self.start = [tuple(s) for s in start]
        self.dist = [_distances(scenario, s) for s in self.start]
        self.x: dict[tuple[int, int, Cell], cp_model.IntVar] = {}
        # arcs[(i, t)] = list of (from, to, action, kind, var, scaled reward)
        self.arcs: dict[tuple[int, int], list] = {}
        self._nodes()
        self._arcs()

    def reachable(self, i: int, t: int) -> list[Cell]:
        return [c for c, d in self.dist[i].items() if d <= t]

    def _nodes(self) -> None:
        for i in range(2):
            for t in range(self.T + 1):
                for c in self.reachable(i, t):
                    self.x[i, t, c] = self.m.new_bool_var(f"x{i}_{t}_{c[0]}_{c[1]}")

    def _reward(self, kind: str, cell: Cell) -> int:
        return round(SCALE * step_reward(self.sc, kind, float(self.harvest[cell]), self.use_eh))

    def _cell_arcs(self, i: int, c: Cell) -> list[tuple[Cell, int, str, int]]:
        goal = self.sc.goals[i]
        if c == goal:
            return [(c, 0, DONE, 0)]
        out, bumps = [], []
        for a in range(4):
            nxt, kind = move_outcome(self.sc, c, a, set())
            if nxt != c:
                out.append((nxt, a, kind, self._reward(DONE if nxt == goal else kind, nxt)))
            else:
                bumps.append((c, a, kind, self._reward(kind, c)))
        if bumps:
            out.append(max(bumps, key=lambda arc: arc[3]))
        out.append((c, -1, "robot_bump", self._reward(COLLISION, c)))
        return out

    def _arcs(self) -> None:
        for i in range(2):
            for t in range(self.T):
                arcs = []
                for c in self.reachable(i, t):
                    for to, a, kind, r in self._cell_arcs(i, c):
                        var = self.m.new_bool_var(f"y{i}_{t}_{c}_{a}")
                        arcs.append((c, to, a, kind, var, r))
                self.arcs[i, t] = arcs

    def build(self) -> None:
        self._flow()
        self._vertex_conflicts()
        self._swap_conflicts()
        self._move_order()
        self._robot_bumps()
        self.m.maximize(sum(r * var for arcs in self.arcs.values() for *_, var, r in arcs))

    def _flow(self) -> None:
        """Each robot starts at its start cell; arcs out of and into a node equal its x."""
        for i in range(2):
            self.m.add(self.x[i, 0, self.start[i]] == 1)
            for t in range(self.T):
                out: dict[Cell, list] = {}
                into: dict[Cell, list] = {}
                for c, to, _a, _k, var, _r in self.arcs[i, t]:
                    out.setdefault(c, []).append(var)
                    into.setdefault(to, []).append(var)
                for c in self.reachable(i, t):
                    self.m.add(sum(out[c]) == self.x[i, t, c])
                for c in self.reachable(i, t + 1):
                    self.m.add(sum(into.get(c, [])) == self.x[i, t + 1, c])

    def _vertex_conflicts(self) -> None:
        """Never two robots in one cell at one step."""
        for t in range(self.T + 1):
            for c in self.reachable(0, t):
                if (1, t, c) in self.x:
                    self.m.add(self.x[0, t, c] + self.x[1, t, c] <= 1)

    def _swap_conflicts(self) -> None:
        """Never two robots exchanging cells in one step."""
        for t in range(self.T):
            moves1 = {(c, to): var for c, to, _a, _k, var, _r in self.arcs[1, t] if c != to}
            for c, to, _a, _k, var, _r in self.arcs[0, t]:
                if c != to and (to, c) in moves1:
                    self.m.add(var + moves1[to, c] <= 1)

    def _move_order(self) -> None:
        """Robot 0 moves first: it cannot enter robot 1's old cell; robot 1 not robot 0's new one."""
        for t in range(self.T):
            for i, other, when in ((0, 1, t), (1, 0, t + 1)):
                for c, to, _a, _k, var, _r in self.arcs[i, t]:
                    if c != to and (other, when, to) in self.x:
                        self.m.add(var + self.x[other, when, to] <= 1)

    def _robot_bumps(self) -> None:
        """A robot-bump arc needs the other robot next to the cell (before or after its move)."""
        for t in range(self.T):
            for i, other, when in ((0, 1, t), (1, 0, t + 1)):
                for c, _to, _a, kind, var, _r in self.arcs[i, t]:
                    if kind != "robot_bump":
                        continue
                    near = [
                        self.x[other, when, nb]
                        for dr, dc in ACTIONS
                        if (other, when, nb := (c[0] + dr, c[1] + dc)) in self.x
                    ]
                    self.m.add(var <= sum(near)) if near else self.m.add(var == 0)

    def actions(self, solver: cp_model.CpSolver) -> list[list[int]]:
        """Joint actions per step, read from the chosen arcs (robot-bumps aim at the robot)."""
        pos = list(self.start)
        out: list[list[int]] = []
        for t in range(self.T):
            if all(pos[i] == self.sc.goals[i] for i in range(2)):
                break
            step = []
            for i in range(2):
                chosen = next(
                    arc for arc in self.arcs[i, t] if arc[0] == pos[i] and solver.value(arc[4])
                )
                c, to, a, kind, _v, _r = chosen
                if kind == "robot_bump":
                    other = pos[1 - i]
                    a = next(
                        k for k, (dr, dc) in enumerate(ACTIONS) if (c[0] + dr, c[1] + dc) == other
                    )
                step.append(max(a, 0))
                pos[i] = to
            out.append(step)
        return out


def optimal_cpsat(scenario: Scenario, use_eh: bool, start, time_limit: float = 60.0) -> CpsatResult:
    """Solve the two-robot optimum from ``start`` with CP-SAT (one worker, a time limit)."""
    if scenario.n_robots != 2:
        raise ScenarioError("the CP-SAT model is for two robots", field=scenario.name)
    model = _Model(scenario, use_eh, start)
    model.build()
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = time_limit
    code = solver.solve(model.m)
    status = {cp_model.OPTIMAL: "optimal", cp_model.FEASIBLE: "time_limit"}.get(code, "error")
    if status == "error":
        return CpsatResult(status, float("nan"), float("nan"), [], solver.wall_time)
    return CpsatResult(
        status,
        solver.objective_value / SCALE,
        solver.best_objective_bound / SCALE,
        model.actions(solver),
        solver.wall_time,
    )
