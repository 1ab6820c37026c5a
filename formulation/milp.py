"""Pyomo MILP of the EASDST open shop (SPEC section 4), registry name ``milp``.

The same decisions as :mod:`formulation.cpsat` (read its docstring first), linearised with
big-M values derived from the data: ``H`` = the horizon (the start plan's makespan, or the
latest deadline, :func:`formulation.common.frame`) for times, ``E`` = the largest e_max plus the largest net leg drain for
energies. Never a generic 1e6.

* ``_assignment`` (Eq 4): ``assign[r, j]``, one robot per task.
* ``_robot_routes``: per robot an arc flow from a source (its start node, node 0) through its
  tasks (nodes ``1..M``) to a sink (``M + 1``); ``arc[r, 0, M + 1]`` means r is unused.
  ``sequence=fixed`` keeps only forward arcs ``i < j``; ``sequence=free`` adds MTZ positions
  so that no subtour can float free of the source (the time constraints would allow one when
  all its legs and tasks took 0 ds).
* ``_charging_visits``: ``direct[j]`` or ``charge[j, c]`` before each task, as in CP-SAT. The
  duration is an integer ``charge_dur[j] >= amount[j] / rate`` (the schedule uses
  ``ceil(amount / rate)``, which is what the minimal integer value is).
* ``_setup_times``, ``_battery``: time and energy on arcs. An arc and a charger choice hold
  together when ``arc + charge >= 2``, so their big-M terms carry ``(2 - arc - charge)``. Energies
  are equalities (two inequalities), so the model's energies are the true ones.
* ``_charger_capacity``: a charger of capacity K gets K identical **slots**; each charging visit
  takes one slot (``slot[j, c, k]``), and two visits on the same slot are disjoint, ordered by a
  binary ``before[j, j2]`` (big-M = H). Exact: intervals that never overlap more than K at a time
  can always be split into K disjoint classes (interval graphs are perfect).
* ``_deadlines`` (Eq 15, variable bounds), ``_order_sequence`` (Eq 17: ``completion[m]`` is the
  exact max of its task ends, through a binary choosing the latest task), ``_makespan`` (Eq 14,
  ``makespan >= end_j``, ``>= bounds.lower_bound``), ``_symmetry`` as in CP-SAT.

Back ends: ``milp`` and ``milp:highs`` use Pyomo's HiGHS interface
(``pyomo.contrib.solver``), which reports the dual bound and takes a MIP start of the integer
variables (``warmstart_discrete_vars``). HiGHS threads are global to a process, so HiGHS always
runs with ``threads=1`` (``options.workers`` is ignored for it). ``mip_rel_gap=0`` and
``mip_abs_gap=0.5`` make "optimal" a proof for the integer makespan. ``milp:gurobi``,
``milp:cplex``, ``milp:scip``, ``milp:cbc`` go through ``pyomo.environ.SolverFactory`` when
installed; a missing one is a one-line :class:`SolverError`.

The start plan (warm start or greedy, as in CP-SAT) is a MIP start of every integer variable
(arcs, times, charges, slots by first-fit colouring, order of slot pairs, latest task per
order) and the result is never worse than it. Status as in CP-SAT; the bound is the solver's
dual bound rounded up (integer makespan), never below :func:`formulation.bounds.lower_bound`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import pyomo.environ as pyo

from easdst.compiled import CompiledInstance
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.result import Result, Variant
from formulation.common import (
    Plan,
    Visit,
    frame,
    identical_robot_classes,
    nonempty_orders,
    plan_to_schedule,
)

DEFAULT_TIME_LIMIT = 60.0
BACKENDS = ("highs", "gurobi", "cplex", "scip", "cbc")


class EasdstMilp:
    """The Pyomo model of one instance and variant, built step by step (module docstring)."""

    def __init__(self, ci: CompiledInstance, variant: Variant, horizon: int, bound: int) -> None:
        self.ci, self.variant, self.H, self.bound = ci, variant, horizon, bound
        self.E = int(ci.e_max.max(initial=0)) + int(ci.leg_net().max(initial=0))
        self.m = pyo.ConcreteModel(name=f"easdst-{ci.name}")
        self._variables()
        self._assignment()
        self._robot_routes()
        self._setup_times()
        if variant.aware:
            self._charging_visits()
            self._battery()
            self._charger_capacity()
        self._order_sequence()
        self._makespan()
        self._symmetry()

    # ----------------------------------------------------------------- variables
    def _arcs(self) -> list[tuple[int, int, int]]:
        ci, n = self.ci, self.ci.n_tasks
        sink = n + 1
        out = []
        for r in range(ci.n_robots):
            out.append((r, 0, sink))
            for j in range(1, n + 1):
                out += [(r, 0, j), (r, j, sink)]
                for k in range(1, n + 1):
                    if k != j and (self.variant.sequence == "free" or j < k):
                        out.append((r, j, k))
        return out

    def _variables(self) -> None:
        ci, m, H, top = self.ci, self.m, self.H, int(self.ci.e_max.max(initial=0))
        R, J, C = range(ci.n_robots), range(ci.n_tasks), range(ci.n_chargers)
        m.assign = pyo.Var(R, J, domain=pyo.Binary)
        m.arc = pyo.Var(self._arcs(), domain=pyo.Binary)

        def start_bounds(_: Any, j: int) -> tuple[int, int]:
            latest = min(H, int(ci.deadline[ci.order_of[j]])) - int(ci.task_time[j])
            return 0, max(latest, 0)

        m.start = pyo.Var(J, domain=pyo.NonNegativeIntegers, bounds=start_bounds)
        m.makespan = pyo.Var(domain=pyo.NonNegativeIntegers, bounds=(self.bound, H))
        if not self.variant.aware:
            return
        net_task = ci.task_net()

        def energy_bounds(_: Any, j: int) -> tuple[int, int]:
            return min(int(ci.reserve[j] + net_task[j]), top), top

        max_dur = max((ci.charge_time(c, top) for c in C), default=0)
        m.energy_in = pyo.Var(J, domain=pyo.Reals, bounds=energy_bounds)
        m.direct = pyo.Var(J, domain=pyo.Binary)
        m.charge = pyo.Var(J, C, domain=pyo.Binary)
        m.arrival_energy = pyo.Var(J, domain=pyo.Reals, bounds=(0, top))
        m.amount = pyo.Var(J, domain=pyo.NonNegativeIntegers, bounds=(0, top))
        m.charge_start = pyo.Var(J, domain=pyo.NonNegativeIntegers, bounds=(0, H))
        m.charge_dur = pyo.Var(J, domain=pyo.NonNegativeIntegers, bounds=(0, min(max_dur, H)))

    def end(self, j: int) -> Any:
        return self.m.start[j] + int(self.ci.task_time[j])

    def _previous(self, r: int, a: int) -> tuple[Any, Any, int]:
        """End time, energy and node of what precedes node ``a`` on robot r's route."""
        ci = self.ci
        if a == 0:
            return 0, int(ci.e0[r]), int(ci.start_node[r])
        i = a - 1
        energy = self.m.energy_in[i] - int(ci.task_net()[i]) if self.variant.aware else 0
        return self.end(i), energy, int(ci.drop_node[i])

    # ------------------------------------------------------------- constraints
    def _assignment(self) -> None:
        """Eq 4: every task is done by exactly one robot."""
        ci, m = self.ci, self.m
        m.one_robot = pyo.Constraint(
            range(ci.n_tasks),
            rule=lambda _, j: sum(m.assign[r, j] for r in range(ci.n_robots)) == 1,
        )

    def _robot_routes(self) -> None:
        """Per robot a path source -> its tasks -> sink (arc flow), MTZ against subtours."""
        ci, m, n = self.ci, self.m, self.ci.n_tasks
        R, J = range(ci.n_robots), range(n)
        arcs = list(m.arc.keys())
        into = {
            (r, b): [(rr, a, bb) for (rr, a, bb) in arcs if rr == r and bb == b]
            for r in R
            for b in range(n + 2)
        }
        out = {
            (r, a): [(rr, aa, b) for (rr, aa, b) in arcs if rr == r and aa == a]
            for r in R
            for a in range(n + 2)
        }
        m.leave_source = pyo.Constraint(R, rule=lambda _, r: sum(m.arc[k] for k in out[r, 0]) == 1)
        m.flow_in = pyo.Constraint(
            R, J, rule=lambda _, r, j: sum(m.arc[k] for k in into[r, j + 1]) == m.assign[r, j]
        )
        m.flow_out = pyo.Constraint(
            R, J, rule=lambda _, r, j: sum(m.arc[k] for k in out[r, j + 1]) == m.assign[r, j]
        )
        if self.variant.sequence == "free" and n > 1:
            m.position = pyo.Var(J, bounds=(1, n))
            m.mtz = pyo.ConstraintList()
            for i in J:
                for j in J:
                    if i != j:
                        used = sum(m.arc[r, i + 1, j + 1] for r in R)
                        m.mtz.add(m.position[j] >= m.position[i] + 1 - n * (1 - used))

    def _setup_times(self) -> None:
        """Leg(drop_i, pick_j) on arc i->j; via a charger leg(p, c) before charging."""
        ci, m, H = self.ci, self.m, self.H
        m.setup = pyo.ConstraintList()
        for r, a, b in m.arc:
            if b == ci.n_tasks + 1:
                continue
            j = b - 1
            prev_end, _, node = self._previous(r, a)
            pick = int(ci.pick_node[j])
            leg = int(ci.leg_time[node, pick])
            off = (1 - m.arc[r, a, b]) + ((1 - m.direct[j]) if self.variant.aware else 0)
            m.setup.add(m.start[j] >= prev_end + leg - (H + leg) * off)
            for c in range(ci.n_chargers if self.variant.aware else 0):
                leg_c = int(ci.leg_time[node, int(ci.charger_node[c])])
                off_c = 2 - m.arc[r, a, b] - m.charge[j, c]
                m.setup.add(m.charge_start[j] >= prev_end + leg_c - (H + leg_c) * off_c)

    def _charging_visits(self) -> None:
        """At most one detour before each task, to one charger (SPEC section 4, Eq 7-9)."""
        ci, m, H, top = self.ci, self.m, self.H, int(self.ci.e_max.max(initial=0))
        J, C = range(ci.n_tasks), range(ci.n_chargers)
        m.visits = pyo.ConstraintList()
        net = ci.leg_net()
        max_dur = int(m.charge_dur[0].ub) if ci.n_tasks else 0
        for j in J:
            pick = int(ci.pick_node[j])
            m.visits.add(m.direct[j] + sum(m.charge[j, c] for c in C) == 1)
            m.visits.add(m.amount[j] <= top * (1 - m.direct[j]))
            m.visits.add(m.arrival_energy[j] <= top * (1 - m.direct[j]))
            m.visits.add(m.charge_dur[j] <= max_dur * (1 - m.direct[j]))
            m.visits.add(m.charge_start[j] <= H * (1 - m.direct[j]))
            charged = m.arrival_energy[j] + m.amount[j]
            for c in C:
                node, rate, off = (
                    int(ci.charger_node[c]),
                    int(ci.charge_rate[c]),
                    1 - m.charge[j, c],
                )
                m.visits.add(rate * m.charge_dur[j] >= m.amount[j] - top * off)
                leg = int(ci.leg_time[node, pick])
                m.visits.add(
                    m.start[j]
                    >= m.charge_start[j] + m.charge_dur[j] + leg - (H + max_dur + leg) * off
                )
                e = charged - int(net[node, pick])
                m.visits.add(m.energy_in[j] <= e + self.E * off)
                m.visits.add(m.energy_in[j] >= e - self.E * off)
            e_max = sum(int(ci.e_max[r]) * m.assign[r, j] for r in range(ci.n_robots))
            m.visits.add(charged <= e_max)
            if self.variant.charging == "full":  # Eq 9
                m.visits.add(charged >= e_max - top * m.direct[j])

    def _battery(self) -> None:
        """Exact energy along arcs; >= 0 at chargers, >= reserve after tasks (variable bounds)."""
        ci, m, E = self.ci, self.m, self.E
        m.battery = pyo.ConstraintList()
        net = ci.leg_net()
        for r, a, b in m.arc:
            if b == ci.n_tasks + 1:
                continue
            j = b - 1
            _, prev_e, node = self._previous(r, a)
            e = prev_e - int(net[node, int(ci.pick_node[j])])
            off = 2 - m.arc[r, a, b] - m.direct[j]
            m.battery.add(m.energy_in[j] <= e + E * off)
            m.battery.add(m.energy_in[j] >= e - E * off)
            for c in range(ci.n_chargers):
                e_c = prev_e - int(net[node, int(ci.charger_node[c])])
                off_c = 2 - m.arc[r, a, b] - m.charge[j, c]
                m.battery.add(m.arrival_energy[j] <= e_c + E * off_c)
                m.battery.add(m.arrival_energy[j] >= e_c - E * off_c)

    def _charger_capacity(self) -> None:
        """Capacity K as K identical slots with pairwise disjunctions (module docstring)."""
        ci, m = self.ci, self.m
        H = self.H + int(m.charge_dur[0].ub) if ci.n_tasks else self.H
        keys = [
            (j, c, k)
            for c in range(ci.n_chargers)
            if int(ci.capacity[c]) < ci.n_tasks
            for j in range(ci.n_tasks)
            for k in range(int(ci.capacity[c]))
        ]
        if not keys:
            return
        m.slot = pyo.Var(keys, domain=pyo.Binary)
        pairs = [(j, j2) for j in range(ci.n_tasks) for j2 in range(j + 1, ci.n_tasks)]
        m.before = pyo.Var(pairs, domain=pyo.Binary)
        m.capacity = pyo.ConstraintList()
        for c in {c for _, c, _ in keys}:
            slots = range(int(ci.capacity[c]))
            for j in range(ci.n_tasks):
                m.capacity.add(sum(m.slot[j, c, k] for k in slots) == m.charge[j, c])
            for j, j2 in pairs:
                for k in slots:
                    both = 2 - m.slot[j, c, k] - m.slot[j2, c, k]
                    end_j = m.charge_start[j] + m.charge_dur[j]
                    end_j2 = m.charge_start[j2] + m.charge_dur[j2]
                    m.capacity.add(m.charge_start[j2] >= end_j - H * (1 - m.before[j, j2] + both))
                    m.capacity.add(m.charge_start[j] >= end_j2 - H * (m.before[j, j2] + both))

    def _order_sequence(self) -> None:
        """Eq 17: completion(m_i) >= completion(m_{i-1}), completion = exact max of ends."""
        ci, m, H = self.ci, self.m, self.H
        orders = nonempty_orders(ci)
        if not ci.ordered_orders or len(orders) < 2:
            return
        members = [(o, int(j)) for o in orders for j in ci.tasks_of_order(o)]
        m.completion = pyo.Var(orders, bounds=(0, H))
        m.latest = pyo.Var(members, domain=pyo.Binary)
        m.order_seq = pyo.ConstraintList()
        for o in orders:
            tasks = [j for oo, j in members if oo == o]
            m.order_seq.add(sum(m.latest[o, j] for j in tasks) == 1)
            for j in tasks:
                m.order_seq.add(m.completion[o] >= self.end(j))
                m.order_seq.add(m.completion[o] <= self.end(j) + H * (1 - m.latest[o, j]))
        for prev, cur in zip(orders, orders[1:], strict=False):
            m.order_seq.add(m.completion[cur] >= m.completion[prev])

    def _makespan(self) -> None:
        """Eq 14: makespan >= every task end (its bounds: lower_bound and the horizon)."""
        ci, m = self.ci, self.m
        m.latest_end = pyo.Constraint(
            range(ci.n_tasks), rule=lambda _, j: m.makespan >= self.end(j)
        )
        m.objective = pyo.Objective(expr=m.makespan, sense=pyo.minimize)

    def _symmetry(self) -> None:
        """Identical robots: the next robot of a class uses task j only if r has a lower one."""
        ci, m = self.ci, self.m
        m.symmetry = pyo.ConstraintList()
        for group in identical_robot_classes(ci):
            for r, r_next in zip(group, group[1:], strict=False):
                for j in range(ci.n_tasks):
                    m.symmetry.add(m.assign[r_next, j] <= sum(m.assign[r, i] for i in range(j)))

    # --------------------------------------------------------------- warm start
    def warm_start(self, plan: Plan) -> None:
        """Set every integer variable to ``plan``'s value (a MIP start)."""
        ci, m = self.ci, self.m
        for var in m.component_data_objects(pyo.Var):
            var.set_value(0, skip_validation=True)
        for r, seq in enumerate(plan.robots):
            nodes = [0] + [v.task + 1 for v in seq] + [ci.n_tasks + 1]
            for a, b in zip(nodes, nodes[1:], strict=False):
                if (r, a, b) in m.arc:
                    m.arc[r, a, b].set_value(1)
            for v in seq:
                m.assign[r, v.task].set_value(1)
                m.start[v.task].set_value(v.start)
                if self.variant.aware:
                    self._start_visit(v)
        m.makespan.set_value(plan.makespan(ci))
        self._start_orders(plan)
        if self.variant.aware and hasattr(m, "slot"):
            self._start_slots(plan)

    def _start_orders(self, plan: Plan) -> None:
        """``completion`` and ``latest`` of Eq 17 from the plan's task ends."""
        ci, m = self.ci, self.m
        if not hasattr(m, "completion"):
            return
        ends = {v.task: v.start + int(ci.task_time[v.task]) for s in plan.robots for v in s}
        for o in m.completion:
            tasks = [int(j) for j in ci.tasks_of_order(o)]
            last = max(tasks, key=lambda j: ends[j])
            m.completion[o].set_value(ends[last])
            m.latest[o, last].set_value(1)

    def _start_slots(self, plan: Plan) -> None:
        """Charger slots by first-fit colouring of the charge intervals, and their order."""
        ci, m = self.ci, self.m
        visits = sorted(
            (v for s in plan.robots for v in s if v.charger is not None),
            key=lambda v: v.charge_start,
        )
        free_at: dict[tuple[int, int], int] = {}
        for v in visits:
            c = int(v.charger)  # type: ignore[arg-type]
            end = v.charge_start + ci.charge_time(c, v.charge_amount)
            for k in range(int(ci.capacity[c])):
                if (v.task, c, k) in m.slot and free_at.get((c, k), 0) <= v.charge_start:
                    m.slot[v.task, c, k].set_value(1)
                    free_at[c, k] = end
                    break
        starts = {v.task: v.charge_start for v in visits}
        for j, j2 in m.before:
            m.before[j, j2].set_value(int(starts.get(j, 0) <= starts.get(j2, 0)))

    def _start_visit(self, v: Visit) -> None:
        ci, m, j = self.ci, self.m, v.task
        m.direct[j].set_value(int(v.charger is None))
        for c in range(ci.n_chargers):
            m.charge[j, c].set_value(int(v.charger == c))
        if v.charger is not None:
            m.amount[j].set_value(v.charge_amount)
            m.charge_start[j].set_value(v.charge_start)
            m.charge_dur[j].set_value(ci.charge_time(v.charger, v.charge_amount))

    # ---------------------------------------------------------------- solution
    def plan(self) -> Plan:
        ci, m = self.ci, self.m
        robots: list[list[Visit]] = []
        for r in range(ci.n_robots):
            succ = {a: b for (rr, a, b) in m.arc if rr == r and _on(m.arc[rr, a, b])}
            seq, node = [], succ.get(0, ci.n_tasks + 1)
            while node != ci.n_tasks + 1:
                seq.append(self._visit(node - 1))
                node = succ[node]
            robots.append(seq)
        return Plan(robots)

    def _visit(self, j: int) -> Visit:
        ci, m = self.ci, self.m
        start = int(round(pyo.value(m.start[j])))
        if not self.variant.aware or _on(m.direct[j]):
            return Visit(j, start)
        c = next(c for c in range(ci.n_chargers) if _on(m.charge[j, c]))
        return Visit(
            j,
            start,
            c,
            int(round(pyo.value(m.charge_start[j]))),
            int(round(pyo.value(m.amount[j]))),
        )


def _on(var: Any) -> bool:
    return var.value is not None and var.value > 0.5


# ---------------------------------------------------------------------- solve
def _run_highs(milp: EasdstMilp, options: SolveOptions, warm: bool) -> dict[str, Any]:
    from pyomo.contrib.solver.common.factory import SolverFactory
    from pyomo.contrib.solver.common.results import SolutionStatus, TerminationCondition

    opt = SolverFactory("highs")
    if not opt.available():
        raise SolverError("HiGHS is not installed", field="--solver", fix="pip install highspy")
    res = opt.solve(
        milp.m,
        time_limit=float(options.time_limit or DEFAULT_TIME_LIMIT),
        rel_gap=0.0,
        abs_gap=0.5,  # integer makespan: a gap below 1 is a proof
        threads=1,  # HiGHS threads are process-global: always 1 (module docstring)
        tee=bool(options.log),
        load_solutions=False,
        raise_exception_on_nonoptimal_result=False,
        warmstart_discrete_vars=warm,
        solver_options={"random_seed": int(options.seed), **options.params},
    )
    has_solution = res.solution_status in (SolutionStatus.optimal, SolutionStatus.feasible)
    if has_solution:
        res.solution_loader.load_vars()
    tc = res.termination_condition
    return {
        "solution": has_solution,
        "infeasible": tc
        in (TerminationCondition.provenInfeasible, TerminationCondition.infeasibleOrUnbounded),
        "proven": tc == TerminationCondition.convergenceCriteriaSatisfied,
        "bound": res.objective_bound,
        "termination": str(tc.name),
    }


def _run_legacy(milp: EasdstMilp, backend: str, options: SolveOptions) -> dict[str, Any]:
    from pyomo.opt import SolverStatus, TerminationCondition

    opt = pyo.SolverFactory(backend)
    try:
        available = bool(opt.available(exception_flag=False))
    except Exception:  # noqa: BLE001 - Pyomo plugins raise many kinds when a solver is absent
        available = False
    if not available:
        raise SolverError(
            f"MIP solver {backend!r} is not installed or not licensed",
            field="--solver",
            fix="install it, or use milp:highs",
        )
    limit = float(options.time_limit or DEFAULT_TIME_LIMIT)
    names = {
        "gurobi": {"TimeLimit": limit, "MIPGap": 0.0, "Threads": options.workers},
        "cplex": {"timelimit": limit, "mipgap": 0.0, "threads": options.workers},
        "cbc": {"sec": limit, "ratio": 0.0, "threads": options.workers},
        "scip": {"limits/time": limit, "limits/gap": 0.0},
    }
    res = opt.solve(
        milp.m, tee=bool(options.log), options={**names.get(backend, {}), **options.params}
    )
    tc = res.solver.termination_condition
    has_solution = res.solver.status in (
        SolverStatus.ok,
        SolverStatus.aborted,
        SolverStatus.warning,
    ) and all(v.value is not None for v in milp.m.assign.values())
    bound = res.problem.lower_bound
    return {
        "solution": has_solution and tc != TerminationCondition.infeasible,
        "infeasible": tc == TerminationCondition.infeasible,
        "proven": tc == TerminationCondition.optimal,
        "bound": None if bound is None or abs(bound) == float("inf") else bound,
        "termination": str(tc),
    }


def solve(ci: CompiledInstance, options: SolveOptions) -> Result:
    """Solve ``ci`` exactly for ``options.variant`` with the MILP (module docstring)."""
    t0 = time.perf_counter()
    backend = options.backend or "highs"
    if backend not in BACKENDS:
        raise SolverError(
            f"unknown MILP back end {backend!r}",
            field="--solver",
            fix="use milp:" + "|milp:".join(BACKENDS),
        )
    variant = options.variant
    fr = frame(ci, variant, options.warm_start)
    if fr.infeasible:
        return Result(
            solver=f"milp:{backend}",
            variant=variant,
            status="infeasible",
            message=fr.infeasible,
            runtime_s=time.perf_counter() - t0,
        )
    start_plan, source, horizon, bound = fr.plan, fr.source, fr.horizon, fr.bound
    milp = EasdstMilp(ci, variant, horizon, bound)
    if start_plan is not None:
        milp.warm_start(start_plan)
    if backend == "highs":
        run = _run_highs(milp, options, warm=start_plan is not None)
    else:
        run = _run_legacy(milp, backend, options)
    stats = {
        "termination": run["termination"],
        "horizon": horizon,
        "start": source,
        "root_bound": bound,
    }
    result = Result(solver=f"milp:{backend}", variant=variant, status="time_limit", stats=stats)
    if run["bound"] is not None and math.isfinite(run["bound"]):
        # an integer makespan is at least the ceiling of a fractional dual bound
        result.bound = max(bound, _ceil(run["bound"]))
    else:
        result.bound = bound
    if run["solution"]:
        plan = milp.plan()
        result.schedule = plan_to_schedule(ci, plan)
        result.objective = plan.makespan(ci)
    elif run["infeasible"]:
        if start_plan is not None:
            raise RuntimeError(
                f"the MILP proves infeasible a model whose start plan ({source}) is feasible"
                "; a model bug: report it with the instance",
            )
        result.status, result.bound = "infeasible", None
    if start_plan is not None and (
        result.objective is None or start_plan.makespan(ci) < result.objective
    ):
        result.schedule = plan_to_schedule(ci, start_plan)
        result.objective = start_plan.makespan(ci)
    known = result.objective is not None and result.bound is not None
    if known and (run["proven"] or result.bound >= result.objective):  # type: ignore[operator]
        result.bound = result.objective
        result.status = "optimal"
    result.runtime_s = time.perf_counter() - t0
    return result


def _ceil(value: float) -> int:
    """Ceiling of a solver's bound, forgiving a float error of 1e-6."""
    return int(math.ceil(value - 1e-6))
