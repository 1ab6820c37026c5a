"""Exact reference paths: the best cumulative reward within the step limit (SPEC section 11).

The value optimised is exactly what :func:`navigation.evaluate.rollout` accumulates: per
robot, the sum of its step rewards until it stops (reaches its goal, or runs flat with a
battery; then it keeps its cell and earns nothing more) or until ``horizon`` steps have passed;
totalled over robots. Every action of the environment is allowed, including the "bumps" (a
move out of the grid or into an obstacle or a robot leaves the robot in place with its
penalty): with EH on, a bump next to a light can pay, and the optimum may use it. Robots act in
index order inside a step, as in the environment, so robot 1 may follow robot 0 into the cell
it just left but not the reverse.

Solvers:

- :func:`joint_dp`: one dynamic programme over (cell, battery level) per robot, jointly for
  ``n`` robots, times the step (a numba kernel; ``n = 1, 2, 3`` in practice: the state count
  ``(cells * levels) ** n`` is capped by ``max_states``). It simulates the environment's step
  rule in :func:`_joint_step`, which the tests check against :class:`navigation.world.GridWorld`
  and against a separately written numpy DP. :func:`optimal_single` and
  :func:`optimal_joint_dp` are its one- and two-robot faces.
- :func:`bounds`: for joint spaces too large to enumerate (three robots with a battery, two
  robots on 20x20 with a battery): an **upper bound** that sums, per robot, the optimum of that
  robot alone with an extra "stay" action (a collision with a robot is the only thing another
  robot can do to it, and a collision leaves it in place with the collision outcome; the other
  robots only ever remove options), and a **lower bound**, the reward of the robots' separate
  optimal plans replayed together through the environment. ``lb == ub`` proves optimality.
- :func:`navigation.optimal_cpsat.optimal_cpsat`: a time-expanded CP-SAT model for two robots
  (no battery), used to cross-check the DP.

Each returns, per start, the joint action sequence; :func:`optimal_trials` replays them.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numba as nb
import numpy as np

from navigation.evaluate import Trial, replay
from navigation.kernel import _DONE, Tables, cell_moves, tables, transition
from navigation.scenario import Cell, Scenario, ScenarioError
from navigation.world import ACTIONS

SCALE = 1_000_000
#: Largest joint state count the exact DP enumerates (the policy takes one byte per state
#: and step: 4M states x 50 steps = 200 MB).
MAX_STATES = 4_000_000


@nb.njit(cache=True, inline="always")
def _status(k, lc, n, n_cells, n_levels, goal, has_b, cells, levels):
    """Decode state ``(k, lc)`` into ``cells``, ``levels``; return (valid, live, flat mask)."""
    r = k
    for i in range(n - 1, -1, -1):
        cells[i] = r % n_cells
        r //= n_cells
    r = lc
    for i in range(n - 1, -1, -1):
        levels[i] = r % n_levels
        r //= n_levels
    valid = True
    live = False
    m = 0
    for i in range(n):
        for q in range(i):
            if cells[q] == cells[i]:
                valid = False
        if cells[i] == goal[i]:
            continue
        if has_b and levels[i] == 0:
            m |= 1 << i
        else:
            live = True
    return valid, live, m


@nb.njit(cache=True)
def _backward(
    n, n_cells, n_levels, n_actions, horizon, new_cell, kind, goal, harvest, charge, mr, prm, policy
):
    """Backward induction over (joint state) x step; fills ``policy`` and returns V_0.

    A state is ``k * n_levels**n + lc`` (cell tuple ``k``, level tuple ``lc``); states with
    two robots on one cell and states where every robot has stopped are worth 0."""
    n_k = n_cells**n
    n_lc = n_levels**n
    n_states = n_k * n_lc
    n_j = n_actions**n
    has_b = prm[3] > 0.5
    value = np.zeros(n_states)
    new_value = np.zeros(n_states)
    cells = np.empty(n, np.int64)
    levels = np.empty(n, np.int64)
    for t in range(horizon - 1, -1, -1):
        for k in range(n_k):
            for lc in range(n_lc):
                s = k * n_lc + lc
                valid, live, m = _status(k, lc, n, n_cells, n_levels, goal, has_b, cells, levels)
                if not (valid and live):
                    new_value[s] = 0.0
                    policy[t, s] = 0
                    continue
                best = -np.inf
                best_j = 0
                for j in range(n_j):
                    ns, r = transition(
                        k, levels, m, j, n_cells, n_levels, new_cell, kind, harvest, charge, mr, prm
                    )
                    q = r + value[ns]
                    if q > best:
                        best = q
                        best_j = j
                new_value[s] = best
                policy[t, s] = best_j
        value, new_value = new_value, value
    return value


@nb.njit(cache=True)
def _forward(
    s,
    horizon,
    n,
    n_cells,
    n_levels,
    n_actions,
    new_cell,
    kind,
    goal,
    harvest,
    charge,
    mr,
    prm,
    policy,
):
    """The optimal joint actions from state ``s`` (one entry per step until all stop)."""
    n_lc = n_levels**n
    has_b = prm[3] > 0.5
    cells = np.empty(n, np.int64)
    levels = np.empty(n, np.int64)
    out = np.full(horizon, -1, np.int64)
    for t in range(horizon):
        k, lc = s // n_lc, s % n_lc
        _, live, m = _status(k, lc, n, n_cells, n_levels, goal, has_b, cells, levels)
        if not live:
            break
        j = policy[t, s]
        out[t] = j
        s, _ = transition(
            k, levels, m, j, n_cells, n_levels, new_cell, kind, harvest, charge, mr, prm
        )
    return out


def _digits(j: int, n: int, n_actions: int) -> list[int]:
    out = []
    for _ in range(n):
        out.append(j % n_actions)
        j //= n_actions
    return out[::-1]


def joint_dp(
    scenario: Scenario,
    use_eh: bool,
    starts,
    n_actions: int = 4,
    max_states: int = MAX_STATES,
) -> list[tuple[float, list[list[int]]]]:
    """Exact best total reward and joint actions per start, by DP over joint states x step.

    Parameters
    ----------
    scenario
        Any number of robots; with a battery every robot starts at ``battery.initial``.
    use_eh
        Whether the harvest enters the study's reward (ignored by the energy objective).
    starts
        One tuple of cells (one per robot) per start.
    n_actions
        4 (the environment's actions) or 5 (plus "stay as if blocked": the relaxation of
        :func:`bounds`; such plans are not replayable).
    max_states
        Refuse (``ScenarioError``) joint spaces larger than this.
    """
    tb = tables(scenario, use_eh)
    n = scenario.n_robots
    n_states = (len(tb.cells) * tb.levels) ** n
    if n_states > max_states:
        raise ScenarioError(
            f"{n_states:,} joint states exceed the exact DP's limit of {max_states:,}",
            field=f"{scenario.name}.exact",
            fix="use the bounds (exact = 'bounds') or a smaller grid / battery",
        )
    if n_actions**n > 127:
        raise ScenarioError("too many joint actions for the DP", field=f"{scenario.name}.goals")
    has_b = scenario.battery is not None
    new_cell, kind = cell_moves(n, len(tb.cells), n_actions, tb.target, tb.goal, has_b)
    policy = np.zeros((scenario.horizon, n_states), dtype=np.int8)
    args = (new_cell, kind, tb.goal, tb.harvest, tb.charge, tb.move_reward, tb.params)
    value = _backward(n, len(tb.cells), tb.levels, n_actions, scenario.horizon, *args, policy)
    out = []
    n_lc = tb.levels**n
    for start in starts:
        k = 0
        for c in start:
            k = k * len(tb.cells) + tb.index[(int(c[0]), int(c[1]))]
        lc = 0
        for _ in range(n):
            lc = lc * tb.levels + tb.initial
        s0 = k * n_lc + lc
        js = _forward(s0, scenario.horizon, n, len(tb.cells), tb.levels, n_actions, *args, policy)
        actions = [_digits(int(j), n, n_actions) for j in js if j >= 0]
        out.append((float(value[s0]), actions))
    return out


def optimal_single(scenario: Scenario, use_eh: bool, start: Cell) -> tuple[float, list[list[int]]]:
    """Best reward and its action sequence for one robot from ``start`` (DP over cell x step)."""
    if scenario.n_robots != 1:
        raise ScenarioError("optimal_single needs a one-robot scenario", field=scenario.name)
    return joint_dp(scenario, use_eh, [(start,)])[0]


def optimal_joint_dp(
    scenario: Scenario, use_eh: bool, starts
) -> list[tuple[float, list[list[int]]]]:
    """Best total reward and joint actions for two robots, per start (DP over joint states)."""
    if scenario.n_robots != 2:
        raise ScenarioError("optimal_joint_dp needs a two-robot scenario", field=scenario.name)
    return joint_dp(scenario, use_eh, starts)


# ------------------------------------------------------------------------------------ bounds
def _alone(scenario: Scenario, robot: int) -> Scenario:
    return replace(
        scenario, name=f"{scenario.name}#{robot}", goals=(scenario.goals[robot],), starts=()
    )


def _rewards_np(tb: Tables, kind, nc, levels_all):
    """Vectorised :func:`navigation.kernel.robot_reward` for one robot: arrays over (cell,
    level) of the next level, the flat flag and the step reward."""
    prm, mr = tb.params, tb.move_reward
    new = np.broadcast_to(levels_all[None, :], (len(nc), len(levels_all)))
    flat = np.zeros(new.shape, dtype=bool)
    if prm[3] > 0.5:
        new = np.clip(levels_all - int(prm[5]) + tb.charge[nc][:, None], 0, int(prm[4]))
        flat = (new == 0) & (kind != _DONE)[:, None]
    if prm[0] > 0.5:
        r = -prm[7] + prm[8] * (new - levels_all) + np.where(kind == _DONE, prm[9], 0.0)[:, None]
    else:
        r = mr[kind]
        if prm[1] > 0.5:
            r = prm[2] * r + (1.0 - prm[2]) * tb.harvest[nc]
        r = np.broadcast_to(r[:, None], new.shape).astype(float)
    return new, flat, np.where(flat, r + prm[6], r)


def _plan_against(scenario: Scenario, use_eh: bool, robot: int, start, others) -> list | None:
    """Robot ``robot``'s best plan when the robots of ``others`` (cell-index trajectories,
    one entry per time 0..H) are moving obstacles it must never block: at time ``t`` it
    stays off their cells at ``t`` and ``t + 1`` (they move first in a step), so they follow
    their plans unchanged. ``None`` when no such plan exists from ``start``."""
    from navigation.kernel import _COLL, _MOVED, _OOB

    tb = tables(_alone(scenario, robot), use_eh)
    horizon, n_cells, n_levels = scenario.horizon, len(tb.cells), tb.levels
    forbid = np.zeros((horizon + 2, n_cells), dtype=bool)
    occupied = np.zeros((horizon + 2, n_cells), dtype=bool)
    for traj in others:
        for t in range(horizon + 1):
            occupied[t, traj[t]] = True
            forbid[t, traj[t]] = forbid[t, traj[min(t + 1, horizon)]] = True
    goal = tb.goal[0]
    levels_all = np.arange(n_levels)
    value = np.zeros((n_cells, n_levels))
    policy = np.zeros((horizon, n_cells, n_levels), dtype=np.int64)
    cells = np.arange(n_cells)
    for t in range(horizon - 1, -1, -1):
        best = np.full((n_cells, n_levels), -np.inf)
        for a in range(4):
            target = tb.target[:, a]
            nc = np.where(target >= 0, target, cells)
            kind = np.where(target == -1, _OOB, np.where(target == -2, _COLL, _MOVED))
            blocked = (target >= 0) & occupied[t + 1, np.maximum(target, 0)]
            nc = np.where(blocked, cells, nc)
            kind = np.where(blocked, _COLL, kind)
            kind = np.where(nc == goal, _DONE, kind)
            new, flat, r = _rewards_np(tb, kind, nc, levels_all)
            stopped = flat | (kind == _DONE)[:, None]
            cont = np.where(stopped, 0.0, value[nc[:, None], new])
            q = np.where(forbid[t + 1, nc][:, None], -np.inf, r + cont)
            better = q > best
            best = np.where(better, q, best)
            policy[t] = np.where(better, a, policy[t])
        live = np.ones((n_cells, n_levels), dtype=bool)
        live[goal, :] = False
        if scenario.battery is not None:
            live[:, 0] = False
        value = np.where(live, best, 0.0)
    c, lev = tb.index[tuple(start)], tb.initial
    if forbid[0, c] or not np.isfinite(value[c, lev]):
        return None
    plan = []
    for t in range(horizon):
        if c == goal or (scenario.battery is not None and lev == 0):
            break
        a = int(policy[t, c, lev])
        plan.append([a])
        target = tb.target[c, a]
        if target >= 0 and not occupied[t + 1, target]:
            c = int(target)
        lev = (
            max(0, min(tb.levels - 1, lev - int(tb.params[5]) + int(tb.charge[c])))
            if scenario.battery
            else 0
        )
    return plan


def _trajectory(scenario: Scenario, use_eh: bool, robot: int, start, plan) -> list[int]:
    """Cell indices of ``robot`` at times 0..H when it follows ``plan`` alone."""
    alone = _alone(scenario, robot)
    trial = replay(alone, use_eh, [start], plan)
    index = {c: i for i, c in enumerate(scenario.free_cells())}
    path = [index[(int(c[0]), int(c[1]))] for c in trial.paths[0]]
    return path + [path[-1]] * (scenario.horizon + 1 - len(path))


def prioritized_plan(scenario: Scenario, use_eh: bool, start) -> list[list[int]] | None:
    """Joint actions of prioritized planning: robot 0 alone, then each robot against the
    trajectories of those before it (:func:`_plan_against`); ``None`` if one has no plan."""
    plans: list[list[list[int]]] = []
    trajs: list[list[int]] = []
    for i in range(scenario.n_robots):
        plan = _plan_against(scenario, use_eh, i, start[i], trajs)
        if plan is None:
            return None
        plans.append(plan)
        trajs.append(_trajectory(scenario, use_eh, i, start[i], plan))
    steps = max(len(p) for p in plans)
    return [[p[t][0] if t < len(p) else 0 for p in plans] for t in range(steps)]


def bounds(scenario: Scenario, use_eh: bool, starts) -> list[dict]:
    """Lower and upper bounds on the joint optimum per start (see the module docstring).

    Returns per start ``{"lb", "ub", "actions"}``: ``actions`` replay to ``lb``, the better
    of two joint plans (the robots' separate optimal plans executed together, and
    prioritized planning, :func:`prioritized_plan`); ``ub`` sums the relaxed single-robot
    optima.
    """
    n = scenario.n_robots
    alone = [_alone(scenario, i) for i in range(n)]
    out = []
    for start in starts:
        ub, plans = 0.0, []
        for i in range(n):
            ub += joint_dp(alone[i], use_eh, [(start[i],)], n_actions=5)[0][0]
            plans.append(joint_dp(alone[i], use_eh, [(start[i],)])[0][1])
        steps = max(len(p) for p in plans)
        candidates = [[[p[t][0] if t < len(p) else 0 for p in plans] for t in range(steps)]]
        prioritized = prioritized_plan(scenario, use_eh, start)
        if prioritized is not None:
            candidates.append(prioritized)
        scored = [(replay(scenario, use_eh, start, acts).total_reward, acts) for acts in candidates]
        lb, actions = max(scored, key=lambda x: x[0])
        out.append({"lb": lb, "ub": ub, "actions": actions})
    return out


def joint_states(scenario: Scenario) -> int:
    """Number of joint (cell, level) states the exact DP of ``scenario`` enumerates."""
    levels = scenario.battery.levels if scenario.battery else 1
    return (len(scenario.free_cells()) * levels) ** scenario.n_robots


def optimal_trials(
    scenario: Scenario, use_eh: bool, method: str = "auto", time_limit: float = 60.0
):
    """The reference for every start of the scenario, replayed as :class:`Trial` objects.

    ``method``: ``dp`` (the exact joint DP, any number of robots), ``bounds`` (lower and upper
    bounds, :func:`bounds`), ``cpsat`` (two robots without a battery; one robot always uses
    the DP) or ``auto`` (the DP when its joint space fits ``MAX_STATES``, else the bounds).
    Returns ``(trials, info)``: ``info`` holds the solver, the claimed objective per start
    (the replayed one for the bounds), the status per start (``optimal`` or ``bounded``), the
    upper bound per start and the solve time.
    """
    t0 = time.perf_counter()
    starts = scenario.starts
    if method == "auto":
        method = "dp" if joint_states(scenario) <= MAX_STATES else "bounds"
    if scenario.n_robots == 1 and method == "cpsat":
        method = "dp"  # the cell x step DP is exact; CP-SAT is for two robots
    if method == "dp":
        solved = joint_dp(scenario, use_eh, starts)
        statuses = ["optimal"] * len(starts)
        upper = [v for v, _ in solved]
    elif method == "bounds":
        found = bounds(scenario, use_eh, starts)
        solved = [(b["lb"], b["actions"]) for b in found]
        upper = [b["ub"] for b in found]
        statuses = ["optimal" if b["ub"] - b["lb"] <= 1e-9 else "bounded" for b in found]
    elif method == "cpsat":
        from navigation.optimal_cpsat import optimal_cpsat

        results = [optimal_cpsat(scenario, use_eh, s, time_limit=time_limit) for s in starts]
        solved = [(r.objective, r.actions) for r in results]
        statuses = [r.status for r in results]
        upper = [float("nan")] * len(starts)
    else:
        raise ScenarioError(
            f"unknown exact method {method!r}", field="method", fix="auto, dp, bounds or cpsat"
        )
    trials: list[Trial] = [
        replay(scenario, use_eh, s, acts) for s, (_, acts) in zip(starts, solved, strict=True)
    ]
    info = {
        "solver": method,
        "claimed": [v for v, _ in solved],
        "upper": upper,
        "status": statuses,
        "time_s": time.perf_counter() - t0,
    }
    return trials, info


__all__ = [
    "ACTIONS",
    "MAX_STATES",
    "SCALE",
    "bounds",
    "joint_dp",
    "joint_states",
    "optimal_joint_dp",
    "optimal_single",
    "optimal_trials",
]
