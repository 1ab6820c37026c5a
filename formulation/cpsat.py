"""CP-SAT model of the EASDST open shop (SPEC section 4), registry name ``cpsat``.

Decisions (one per constraint family, each a named function below, in the order they are added):

* ``_assignment`` (Eq 4): ``x[r, j]`` = robot r performs task j; exactly one robot per task.
* ``_robot_circuits``: one ``add_circuit`` per robot over a depot node 0 (its start node) and
  task nodes ``j + 1``; a self-loop on task j means r does not do j, a self-loop on the depot
  means r does nothing. ``sequence=fixed`` keeps only forward arcs ``i -> j`` with ``i < j``
  (tasks numbered in global order, ``easdst/compiled.py``); ``sequence=free`` keeps all arcs.
* ``_charging_visits`` (SPEC section 4, Eq 7-9): before each task j one optional detour, modelled
  per task (the task has one robot): ``charge[j, c]`` chooses charger c, ``direct[j]`` no detour,
  exactly one of them is true. A detour from the previous position p is p -> charger (leg p,c)
  -> charge ``amount[j]`` during ``[charge_start, charge_end)`` -> pick_j (leg c,pick_j). Its
  length is exactly ``ceil(amount / charge_rate[c])`` (``rate * dur >= amount`` and
  ``rate * dur < amount + rate``; a longer charge with the same amount equals a wait).
  ``charging=full`` forces ``arrival + amount == e_max[r]``; ``partial`` only ``<= e_max[r]``.
* ``_setup_times`` and ``_battery``: on every arc literal, the previous task's end plus the leg
  (direct, or to the charger) bounds the next start from below; the energy on arrival equals
  the previous energy minus the net leg drain, exactly (unclamped bookkeeping). Energy on arrival
  at a charger is >= 0 (its domain); energy at the end of each task is >= ``reserve`` (Eq 16),
  which also keeps the level >= 0 everywhere, since every leg and task drains >= 0.
* ``_charger_capacity``: one ``add_cumulative`` per charger over the optional charge intervals
  (waiting robots take no slot; SPEC: capacity counts charging robots).
* ``_deadlines`` (Eq 15), ``_order_sequence`` (Eq 17, if ``ordered_orders``: completion of each
  non-empty order >= completion of the previous non-empty one), ``_makespan`` (Eq 14, the latest
  task end), bounded below by :func:`formulation.bounds.lower_bound` and above by the horizon.
* ``_robot_no_overlap``: a redundant no-overlap of each robot's optional task intervals.
* ``_robot_workload`` (off by default; ``params={"workload": True}``): redundant per-robot
  totals (busy time incl. charging <= makespan; charged energy >= net drain - e0) for the LP.
  Measured: it lifts the bound on charging-heavy instances (one cap-1 case: 4720 -> 9968 in
  the same deterministic time) but slows the proofs of easier ones (one: 3 -> 9 dtime), so it
  is opt-in.
* ``_symmetry`` (``params={"symmetry": False}`` turns it off): among identical robots (same start, e0, e_max), the lowest-index task of robot
  r is lower than that of the next identical robot; unused robots come last.

``energy=unaware`` drops the battery, the charging visits and the charger capacity.

The horizon (upper bound on every time, :func:`formulation.common.frame`) is the makespan of
the warm start when it lies in this variant's space, else of ``greedy`` (tasks in global order,
full charges: in the space of every EA variant), else the latest deadline (every task ends by its
order's deadline). The start plan hints every variable (arcs, times, energies, charges); if
CP-SAT finds nothing better within the limit, the start plan itself is returned, so a
warm-started run is never worse than its hint.

Status: ``optimal`` only when the objective equals the proven bound (relative gap limit 0,
absolute gap below 1 on the integer makespan); ``time_limit`` with the best schedule (or none)
and the best bound otherwise; ``infeasible`` when CP-SAT proves there is no schedule (or
:func:`~formulation.common.frame` sees it before solving). ``stats`` keeps the CP-SAT status,
horizon, start source, root bound, branches and deterministic time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from ortools.sat.python import cp_model

from easdst.compiled import CompiledInstance
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.result import Result, Variant
from formulation.bounds import min_setup, min_setup_drain
from formulation.common import (
    Plan,
    Visit,
    frame,
    identical_robot_classes,
    nonempty_orders,
    plan_to_schedule,
)

DEFAULT_TIME_LIMIT = 60.0
DEPOT = 0
MODEL_PARAMS = ("symmetry", "workload")  # options.params that switch model parts, not CP-SAT


@dataclass
class _Vars:
    """The CP-SAT variables, indexed by robot r, task j (node j + 1) and charger c."""

    assign: dict[tuple[int, int], Any] = field(default_factory=dict)
    arcs: dict[tuple[int, int, int], Any] = field(default_factory=dict)
    idle: dict[int, Any] = field(default_factory=dict)
    start: list[Any] = field(default_factory=list)
    end: list[Any] = field(default_factory=list)
    energy_in: list[Any] = field(default_factory=list)
    direct: list[Any] = field(default_factory=list)
    charge: dict[tuple[int, int], Any] = field(default_factory=dict)
    arrival_energy: list[Any] = field(default_factory=list)
    amount: list[Any] = field(default_factory=list)
    charge_start: list[Any] = field(default_factory=list)
    charge_dur: list[Any] = field(default_factory=list)
    charge_end: list[Any] = field(default_factory=list)
    charge_interval: dict[tuple[int, int], Any] = field(default_factory=dict)
    completion: dict[int, Any] = field(default_factory=dict)
    robot_charged: dict[tuple[int, int], Any] = field(default_factory=dict)
    robot_charging: dict[tuple[int, int], Any] = field(default_factory=dict)
    makespan: Any = None


class EasdstCpModel:
    """The CP-SAT model of one instance and variant, built step by step (module docstring)."""

    def __init__(
        self,
        ci: CompiledInstance,
        variant: Variant,
        horizon: int,
        bound: int,
        symmetry: bool = True,
        workload: bool = False,
    ) -> None:
        self.ci, self.variant = ci, variant
        self.horizon, self.bound = horizon, bound
        self.model = cp_model.CpModel()
        self.v = _Vars()
        self.e_top = int(ci.e_max.max(initial=0))
        self._variables()
        self._assignment()
        self._robot_circuits()
        self._setup_times()
        if variant.aware:
            self._charging_visits()
            self._battery()
            self._charger_capacity()
        self._deadlines()
        self._order_sequence()
        self._makespan()
        self._robot_no_overlap()
        if workload:
            self._robot_workload()
        if symmetry:
            self._symmetry()

    # ----------------------------------------------------------------- variables
    def _arc_pairs(self) -> list[tuple[int, int]]:
        m = self.ci.n_tasks
        pairs = [(DEPOT, j + 1) for j in range(m)] + [(j + 1, DEPOT) for j in range(m)]
        for i in range(m):
            for j in range(m):
                if i != j and (self.variant.sequence == "free" or i < j):
                    pairs.append((i + 1, j + 1))
        return pairs

    def _variables(self) -> None:
        ci, md, v, h = self.ci, self.model, self.v, self.horizon
        for j in range(ci.n_tasks):
            p = int(ci.task_time[j])
            latest_end = min(h, int(ci.deadline[ci.order_of[j]]))
            v.start.append(md.new_int_var(0, max(latest_end - p, -1), f"start[{j}]"))
            v.end.append(v.start[j] + p)
            for r in range(ci.n_robots):
                v.assign[r, j] = md.new_bool_var(f"x[{r},{j}]")
        for r in range(ci.n_robots):
            v.idle[r] = md.new_bool_var(f"idle[{r}]")
            for a, b in self._arc_pairs():
                v.arcs[r, a, b] = md.new_bool_var(f"arc[{r},{a},{b}]")
        v.makespan = md.new_int_var(self.bound, h, "makespan")

    # ------------------------------------------------------------- constraints
    def _assignment(self) -> None:
        """Eq 4: every task is done by exactly one robot."""
        for j in range(self.ci.n_tasks):
            self.model.add_exactly_one(self.v.assign[r, j] for r in range(self.ci.n_robots))

    def _robot_circuits(self) -> None:
        """One circuit per robot through its depot and its tasks (self-loop = not visited)."""
        ci, v = self.ci, self.v
        for r in range(ci.n_robots):
            arcs = [(DEPOT, DEPOT, v.idle[r])]
            for j in range(ci.n_tasks):
                arcs.append((j + 1, j + 1, ~v.assign[r, j]))
                self.model.add_implication(v.assign[r, j], ~v.idle[r])
            arcs += [(a, b, v.arcs[r, a, b]) for a, b in self._arc_pairs()]
            self.model.add_circuit(arcs)

    def _previous(self, r: int, a: int) -> tuple[Any, Any, int]:
        """End time, energy and node of what precedes node ``a`` on robot r's circuit."""
        ci = self.ci
        if a == DEPOT:
            return 0, int(ci.e0[r]), int(ci.start_node[r])
        i = a - 1
        energy = self.v.energy_in[i] - int(ci.task_net()[i]) if self.v.energy_in else 0
        return self.v.end[i], energy, int(ci.drop_node[i])

    def _setup_times(self) -> None:
        """Travel between tasks is a sequence-dependent setup: leg(drop_i, pick_j) on arc i->j.

        Via a charger the setup is leg(p, charger), charging, leg(charger, pick_j)
        (see ``_charging_visits``).
        """
        ci, md, v = self.ci, self.model, self.v
        if self.variant.aware:
            self._charging_variables()
        for (r, a, b), lit in v.arcs.items():
            if b == DEPOT:
                continue
            j = b - 1
            prev_end, _, node = self._previous(r, a)
            pick = int(ci.pick_node[j])
            direct = [lit, v.direct[j]] if self.variant.aware else [lit]
            md.add(v.start[j] >= prev_end + int(ci.leg_time[node, pick])).only_enforce_if(direct)
            for c in range(ci.n_chargers if self.variant.aware else 0):
                leg = int(ci.leg_time[node, int(ci.charger_node[c])])
                md.add(v.charge_start[j] >= prev_end + leg).only_enforce_if(lit, v.charge[j, c])

    def _charging_variables(self) -> None:
        ci, md, v, h, top = self.ci, self.model, self.v, self.horizon, self.e_top
        max_dur = max((ci.charge_time(c, top) for c in range(ci.n_chargers)), default=0)
        for j in range(ci.n_tasks):
            low = int(ci.reserve[j] + ci.task_net()[j])
            v.energy_in.append(md.new_int_var(min(low, top + 1), top, f"energy_in[{j}]"))
            v.direct.append(md.new_bool_var(f"direct[{j}]"))
            v.arrival_energy.append(md.new_int_var(0, top, f"arrival_energy[{j}]"))
            v.amount.append(md.new_int_var(0, top, f"amount[{j}]"))
            v.charge_start.append(md.new_int_var(0, h, f"charge_start[{j}]"))
            v.charge_dur.append(md.new_int_var(0, min(max_dur, h), f"charge_dur[{j}]"))
            v.charge_end.append(md.new_int_var(0, h, f"charge_end[{j}]"))
            for c in range(ci.n_chargers):
                v.charge[j, c] = md.new_bool_var(f"charge[{j},{c}]")
                v.charge_interval[j, c] = md.new_optional_interval_var(
                    v.charge_start[j],
                    v.charge_dur[j],
                    v.charge_end[j],
                    v.charge[j, c],
                    f"charging[{j},{c}]",
                )

    def _charging_visits(self) -> None:
        """SPEC section 4: at most one detour before each task, to one charger (Eq 7-9)."""
        ci, md, v = self.ci, self.model, self.v
        for j in range(ci.n_tasks):
            md.add_exactly_one([v.direct[j]] + [v.charge[j, c] for c in range(ci.n_chargers)])
            for var in (v.amount[j], v.arrival_energy[j], v.charge_start[j], v.charge_dur[j]):
                md.add(var == 0).only_enforce_if(v.direct[j])
            pick = int(ci.pick_node[j])
            charged = v.arrival_energy[j] + v.amount[j]
            for c in range(ci.n_chargers):
                on, node, rate = v.charge[j, c], int(ci.charger_node[c]), int(ci.charge_rate[c])
                # charge time = ceil(amount / rate) (SPEC section 2)
                md.add(rate * v.charge_dur[j] >= v.amount[j]).only_enforce_if(on)
                md.add(rate * v.charge_dur[j] <= v.amount[j] + rate - 1).only_enforce_if(on)
                md.add(
                    v.start[j] >= v.charge_end[j] + int(ci.leg_time[node, pick])
                ).only_enforce_if(on)
                md.add(v.energy_in[j] == charged - int(ci.leg_net()[node, pick])).only_enforce_if(
                    on
                )
            for r in range(ci.n_robots):
                e_max = int(ci.e_max[r])
                md.add(charged <= e_max).only_enforce_if(v.assign[r, j])
                if self.variant.charging == "full":  # Eq 9: a detour charges to E_max
                    md.add(charged == e_max).only_enforce_if(v.assign[r, j], ~v.direct[j])

    def _battery(self) -> None:
        """Exact energy along each arc; >= 0 at a charger, >= reserve after each task (Eq 16).

        The reserve is the lower end of ``energy_in - task_net``'s domain (``_charging_variables``).
        """
        ci, md, v = self.ci, self.model, self.v
        net = ci.leg_net()
        for (r, a, b), lit in v.arcs.items():
            if b == DEPOT:
                continue
            j = b - 1
            _, prev_energy, node = self._previous(r, a)
            pick = int(ci.pick_node[j])
            md.add(v.energy_in[j] == prev_energy - int(net[node, pick])).only_enforce_if(
                lit, v.direct[j]
            )
            for c in range(ci.n_chargers):
                to_charger = int(net[node, int(ci.charger_node[c])])
                md.add(v.arrival_energy[j] == prev_energy - to_charger).only_enforce_if(
                    lit, v.charge[j, c]
                )

    def _charger_capacity(self) -> None:
        """A charger serves at most ``capacity[c]`` robots at once (SPEC section 4.3)."""
        ci = self.ci
        for c in range(ci.n_chargers):
            intervals = [self.v.charge_interval[j, c] for j in range(ci.n_tasks)]
            if int(ci.capacity[c]) < len(intervals):
                self.model.add_cumulative(intervals, [1] * len(intervals), int(ci.capacity[c]))

    def _deadlines(self) -> None:
        """Eq 15: every task of order m ends by ``deadline[m]`` (the domain of ``start``)."""

    def _order_sequence(self) -> None:
        """Eq 17: completion(m_i) >= completion(m_{i-1}) for consecutive non-empty orders."""
        ci, md, v = self.ci, self.model, self.v
        if not ci.ordered_orders:
            return
        orders = nonempty_orders(ci)
        if len(orders) < 2:
            return
        for m in orders:
            v.completion[m] = md.new_int_var(0, self.horizon, f"completion[{m}]")
            md.add_max_equality(v.completion[m], [v.end[j] for j in ci.tasks_of_order(m)])
        for prev, cur in zip(orders, orders[1:], strict=False):
            md.add(v.completion[cur] >= v.completion[prev])

    def _makespan(self) -> None:
        """Eq 14: makespan = the latest task end; bounds.lower_bound <= makespan <= horizon."""
        self.model.add_max_equality(self.v.makespan, self.v.end)
        self.model.minimize(self.v.makespan)

    def _robot_no_overlap(self) -> None:
        """Redundant: a robot performs one task at a time (strengthens propagation)."""
        ci, md, v = self.ci, self.model, self.v
        for r in range(ci.n_robots):
            intervals = [
                md.new_optional_fixed_size_interval_var(
                    v.start[j], int(ci.task_time[j]), v.assign[r, j], f"task[{r},{j}]"
                )
                for j in range(ci.n_tasks)
            ]
            md.add_no_overlap(intervals)

    def _robot_workload(self) -> None:
        """Redundant per-robot totals, for the LP relaxation (validity: formulation.bounds).

        Robot r's last task ends after its tasks, their cheapest possible incoming legs and its
        charging; r charges at least the net drain of its tasks and cheapest incoming legs
        minus e0[r]. ``charged[r, j]`` / ``charging[r, j]`` are task j's amount / duration if r
        does j, else 0.
        """
        ci, md, v = self.ci, self.model, self.v
        m, top = ci.n_tasks, self.e_top
        max_dur = max((ci.charge_time(c, top) for c in range(ci.n_chargers)), default=0)
        for r in range(ci.n_robots):
            cost = ci.task_time + min_setup(ci, self.variant, r)
            busy = sum(int(cost[j]) * v.assign[r, j] for j in range(m))
            if not self.variant.aware or not ci.n_chargers:
                md.add(v.makespan >= busy)
                continue
            drain = ci.task_net() + min_setup_drain(ci, self.variant, r)
            charged, charging = [], []
            for j in range(m):
                amt = md.new_int_var(0, top, f"charged[{r},{j}]")
                dur = md.new_int_var(0, min(max_dur, self.horizon), f"charging[{r},{j}]")
                md.add(amt == v.amount[j]).only_enforce_if(v.assign[r, j])
                md.add(dur == v.charge_dur[j]).only_enforce_if(v.assign[r, j])
                md.add(amt == 0).only_enforce_if(~v.assign[r, j])
                md.add(dur == 0).only_enforce_if(~v.assign[r, j])
                charged.append(amt)
                charging.append(dur)
                v.robot_charged[r, j], v.robot_charging[r, j] = amt, dur
            md.add(v.makespan >= busy + sum(charging))
            need = sum(int(drain[j]) * v.assign[r, j] for j in range(m))
            md.add(int(ci.e0[r]) + sum(charged) >= need)
            rate = int(ci.charge_rate.max())
            md.add(rate * sum(charging) >= sum(charged))

    def _symmetry(self) -> None:
        """Identical robots: robot r' (next in its class) uses a task only if r has a lower one."""
        ci, v = self.ci, self.v
        for group in identical_robot_classes(ci):
            for r, r_next in zip(group, group[1:], strict=False):
                for j in range(ci.n_tasks):
                    earlier = [v.assign[r, i] for i in range(j)]
                    self.model.add(v.assign[r_next, j] <= sum(earlier))

    # ------------------------------------------------------------------- hints
    def hint(self, plan: Plan) -> None:
        """Hint every variable from ``plan`` (canonical robot order, see common)."""
        ci, md, v = self.ci, self.model, self.v
        md.clear_hints()
        used = {key: False for key in v.arcs}
        for r, seq in enumerate(plan.robots):
            md.add_hint(v.idle[r], not seq)
            nodes = [DEPOT] + [vis.task + 1 for vis in seq] + ([DEPOT] if seq else [])
            for a, b in zip(nodes, nodes[1:], strict=False):
                if (r, a, b) in used:
                    used[r, a, b] = True
            for j in range(ci.n_tasks):
                md.add_hint(v.assign[r, j], any(vis.task == j for vis in seq))
            energy = int(ci.e0[r])
            pos = int(ci.start_node[r])
            for vis in seq:
                energy, pos = self._hint_visit(r, vis, energy, pos)
        for key, lit in v.arcs.items():
            md.add_hint(lit, used[key])
        for j in range(ci.n_tasks):
            md.add_hint(v.start[j], next(x.start for s in plan.robots for x in s if x.task == j))
        md.add_hint(v.makespan, plan.makespan(ci))
        visits = {x.task: (r, x) for r, s in enumerate(plan.robots) for x in s}
        for (r, j), var in v.robot_charged.items():
            rr, x = visits[j]
            on = rr == r and x.charger is not None
            md.add_hint(var, x.charge_amount if on else 0)
            dur = ci.charge_time(x.charger, x.charge_amount) if on else 0  # type: ignore[arg-type]
            md.add_hint(v.robot_charging[r, j], dur)
        for m, var in v.completion.items():
            ends = [
                x.start + int(ci.task_time[x.task])
                for s in plan.robots
                for x in s
                if ci.order_of[x.task] == m
            ]
            md.add_hint(var, max(ends))

    def _hint_visit(self, r: int, vis: Visit, energy: int, pos: int) -> tuple[int, int]:
        ci, md, v, j = self.ci, self.model, self.v, vis.task
        if not self.variant.aware:
            return energy, int(ci.drop_node[j])
        net = ci.leg_net()
        md.add_hint(v.direct[j], vis.charger is None)
        for c in range(ci.n_chargers):
            md.add_hint(v.charge[j, c], vis.charger == c)
        if vis.charger is None:
            arrival, amount, cstart, dur = 0, 0, 0, 0
        else:
            node = int(ci.charger_node[vis.charger])
            arrival = energy - int(net[pos, node])
            amount = vis.charge_amount
            cstart, dur = vis.charge_start, ci.charge_time(vis.charger, amount)
            energy, pos = arrival + amount, node
        md.add_hint(v.arrival_energy[j], arrival)
        md.add_hint(v.amount[j], amount)
        md.add_hint(v.charge_start[j], cstart)
        md.add_hint(v.charge_dur[j], dur)
        md.add_hint(v.charge_end[j], cstart + dur)
        energy -= int(net[pos, int(ci.pick_node[j])])
        md.add_hint(v.energy_in[j], energy)
        return energy - int(ci.task_net()[j]), int(ci.drop_node[j])

    # ---------------------------------------------------------------- solution
    def plan(self, solver: cp_model.CpSolver) -> Plan:
        """Read the robots' sequences and times from a solved model."""
        ci, v = self.ci, self.v
        robots: list[list[Visit]] = []
        for r in range(ci.n_robots):
            succ = {a: b for (rr, a, b), lit in v.arcs.items() if rr == r and solver.value(lit)}
            seq: list[Visit] = []
            node = succ.get(DEPOT, DEPOT) if not solver.value(v.idle[r]) else DEPOT
            while node != DEPOT:
                seq.append(self._visit(solver, node - 1))
                node = succ[node]
            robots.append(seq)
        return Plan(robots)

    def _visit(self, solver: cp_model.CpSolver, j: int) -> Visit:
        v, start = self.v, int(solver.value(self.v.start[j]))
        if not self.variant.aware or solver.value(v.direct[j]):
            return Visit(j, start)
        charger = next(c for c in range(self.ci.n_chargers) if solver.value(v.charge[j, c]))
        return Visit(
            j,
            start,
            charger,
            int(solver.value(v.charge_start[j])),
            int(solver.value(v.amount[j])),
        )


# ---------------------------------------------------------------------- solve
class _IncumbentTrace(cp_model.CpSolverSolutionCallback):
    """Records ``[seconds since the solve call began, makespan]`` of every improving solution.

    The benchmark's solver comparison reads it as ``result.trace`` (time to reach 1 % of
    the reference). Observing solutions does not change CP-SAT's search.
    """

    def __init__(self, offset: float) -> None:
        super().__init__()
        self.offset = offset
        self.points: list[list[float]] = []

    def on_solution_callback(self) -> None:
        self.points.append(
            [round(self.offset + self.wall_time, 4), int(round(self.objective_value))]
        )


def _solver(options: SolveOptions) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    prm = solver.parameters
    prm.max_time_in_seconds = float(options.time_limit or DEFAULT_TIME_LIMIT)
    prm.num_workers = max(1, int(options.workers))
    prm.random_seed = int(options.seed)
    prm.relative_gap_limit = 0.0
    prm.absolute_gap_limit = 0.5  # integer objective: a gap below 1 is a proof
    prm.log_search_progress = bool(options.log)
    for key, value in options.params.items():
        if key in MODEL_PARAMS:
            continue
        if not hasattr(prm, key):
            raise SolverError(f"unknown CP-SAT parameter {key!r}", field="params")
        setattr(prm, key, value)
    return solver


def solve(ci: CompiledInstance, options: SolveOptions) -> Result:
    """Solve ``ci`` exactly for ``options.variant`` with CP-SAT (module docstring)."""
    t0 = time.perf_counter()
    variant = options.variant
    fr = frame(ci, variant, options.warm_start)
    if fr.infeasible:
        return Result(
            solver="cpsat",
            variant=variant,
            status="infeasible",
            message=fr.infeasible,
            runtime_s=time.perf_counter() - t0,
        )
    start_plan, start_source, horizon, bound = fr.plan, fr.source, fr.horizon, fr.bound
    flags = {k: bool(options.params[k]) for k in MODEL_PARAMS if k in options.params}
    model = EasdstCpModel(ci, variant, horizon, bound, **flags)
    if start_plan is not None:
        model.hint(start_plan)
    solver = _solver(options)
    trace = _IncumbentTrace(time.perf_counter() - t0)
    status = solver.solve(model.model, trace)
    stats: dict[str, Any] = {
        "cp_status": solver.status_name(status),
        "horizon": horizon,
        "start": start_source,
        "root_bound": bound,
        "branches": solver.num_branches,
        "deterministic_time": round(solver.response_proto.deterministic_time, 2),
    }
    result = Result(solver="cpsat", variant=variant, status="time_limit", stats=stats)
    result.trace = [(float(t), float(v)) for t, v in trace.points]
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        plan = model.plan(solver)
        result.objective = int(round(solver.objective_value))
        result.bound = int(round(solver.best_objective_bound))
        result.schedule = plan_to_schedule(ci, plan)
    elif status == cp_model.INFEASIBLE:
        if start_plan is not None:
            raise RuntimeError(
                f"CP-SAT proves infeasible a model whose start plan ({start_source}) is feasible"
                "; a model bug: report it with the instance",
            )
        result.status = "infeasible"
    elif status == cp_model.MODEL_INVALID:
        raise SolverError(f"invalid CP-SAT model: {model.model.validate()}", field="cpsat")
    else:
        result.bound = int(round(solver.best_objective_bound)) if solver.num_branches else bound
        result.bound = max(result.bound, bound)
    if result.schedule is None and start_plan is not None:
        result.schedule = plan_to_schedule(ci, start_plan)
        result.objective = start_plan.makespan(ci)
        result.trace = [(round(trace.offset, 4), float(result.objective))]
    proven = result.objective is not None and result.bound is not None
    if proven and result.bound >= result.objective:  # type: ignore[operator]
        result.bound = result.objective
        result.status = "optimal"
    result.runtime_s = time.perf_counter() - t0
    return result
