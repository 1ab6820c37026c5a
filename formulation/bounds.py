"""Valid lower bounds on the EASDST makespan (SPEC section 4), added to both exact models.

Each bound holds for every feasible schedule of the variant it is computed for, so adding
``makespan >= bound`` never cuts off an optimum:

* :func:`single_task_bound`: some robot must drive to task j's pick point and perform it. Any
  route from a start node to ``pick[j]`` takes at least the shortest-path time in the graph of
  all compiled legs (closed under Floyd-Warshall, so it holds even where ``leg_time`` breaks the
  triangle inequality, e.g. through turning times). Bound: ``max_j min_r dist[start_r, pick_j]
  + task_time[j]``.
* :func:`work_bound`: each task j costs its ``task_time`` plus one leg into ``pick[j]`` from a
  node the robot can be at just before it (a start node, the drop node of another task (an
  earlier one when ``sequence=fixed``), or a charger in EA). A robot's last task end is at least
  the sum of its tasks' costs and its charging time, and ``N * makespan`` is at least the sum of
  the robots' last task ends. For EA, the fleet must charge at least the net energy it
  consumes (task drains plus cheapest incoming leg drains) minus the energy it starts with,
  and charging q mJ takes at least ``q / max(charge_rate)`` ds. Bound: ``ceil((work +
  charge) / N)``.

* :func:`charger_bound` (EA): the same forced charge (at least ``deficit / max(charge_rate)``
  ds in total) must fit on the chargers, at most ``sum(capacity)`` at a time, and every charge
  is followed by at least a leg from a charger to some pick point and that task. Bound:
  ``ceil(charge / sum(capacity)) + min_{c, j} (leg_time[c, pick_j] + task_time[j])``.

Waiting costs time but no energy, so neither bound depends on waiting.
"""

from __future__ import annotations

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.result import Variant


def shortest_times(ci: CompiledInstance) -> np.ndarray:
    """All-pairs shortest travel time (ds) over empty legs and tasks (pick -> drop)."""
    dist = ci.leg_time.astype(np.int64).copy()
    for j in range(ci.n_tasks):
        p, d = int(ci.pick_node[j]), int(ci.drop_node[j])
        dist[p, d] = min(dist[p, d], int(ci.task_time[j]))
    np.fill_diagonal(dist, 0)
    for k in range(ci.n_nodes):
        dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
    return dist


def single_task_bound(ci: CompiledInstance) -> int:
    """Latest over tasks of the earliest possible end of that task (see module docstring)."""
    if ci.n_tasks == 0:
        return 0
    dist = shortest_times(ci)
    reach = dist[np.ix_(ci.start_node, ci.pick_node)].min(axis=0)
    return int((reach + ci.task_time).max())


def _predecessor_nodes(
    ci: CompiledInstance, task: int, variant: Variant, robot: int | None = None
) -> list[int]:
    """Nodes from which a robot (any, or ``robot``) can drive its last leg into ``pick[task]``."""
    starts = ci.start_node if robot is None else ci.start_node[[robot]]
    nodes = [int(s) for s in starts]
    others = range(task) if variant.sequence == "fixed" else range(ci.n_tasks)
    nodes += [int(ci.drop_node[i]) for i in others if i != task]
    if variant.aware:
        nodes += [int(c) for c in ci.charger_node]
    return nodes


def min_setup(ci: CompiledInstance, variant: Variant, robot: int | None = None) -> np.ndarray:
    """Per task, the shortest leg into its pick point from a node that can precede it."""
    pick = ci.pick_node
    return np.array(
        [
            min(
                int(ci.leg_time[p, int(pick[j])]) for p in _predecessor_nodes(ci, j, variant, robot)
            )
            for j in range(ci.n_tasks)
        ],
        dtype=np.int64,
    )


def min_setup_drain(ci: CompiledInstance, variant: Variant, robot: int | None = None) -> np.ndarray:
    """Per task, the smallest net drain of a leg into its pick point (any robot, or ``robot``)."""
    net = ci.leg_net()
    return np.array(
        [
            min(
                int(net[p, int(ci.pick_node[j])]) for p in _predecessor_nodes(ci, j, variant, robot)
            )
            for j in range(ci.n_tasks)
        ],
        dtype=np.int64,
    )


def forced_charge_time(ci: CompiledInstance, variant: Variant) -> int:
    """Least total charging time (ds) of the fleet: its net drain minus its initial energy."""
    if not variant.aware or not ci.n_chargers or not ci.n_tasks:
        return 0
    drain = int((ci.task_net() + min_setup_drain(ci, variant)).sum())
    deficit = drain - int(ci.e0.sum())
    return max(0, -(-deficit // int(ci.charge_rate.max())))


def charger_bound(ci: CompiledInstance, variant: Variant) -> int:
    """Forced charging spread over the chargers' slots, then one leg and task (docstring)."""
    charge = forced_charge_time(ci, variant)
    if charge == 0:
        return 0
    tail = min(
        int(ci.leg_time[int(c), int(ci.pick_node[j])]) + int(ci.task_time[j])
        for c in ci.charger_node
        for j in range(ci.n_tasks)
    )
    return -(-charge // int(ci.capacity.sum())) + tail


def work_bound(ci: CompiledInstance, variant: Variant) -> int:
    """Total work (tasks, cheapest incoming legs, forced charging) spread over all robots."""
    if ci.n_tasks == 0 or ci.n_robots == 0:
        return 0
    work = int((ci.task_time + min_setup(ci, variant)).sum())
    total = work + forced_charge_time(ci, variant)
    return -(-total // ci.n_robots)


def lower_bound(ci: CompiledInstance, variant: Variant) -> int:
    """The best of the valid lower bounds above."""
    return max(single_task_bound(ci), work_bound(ci, variant), charger_bound(ci, variant))
