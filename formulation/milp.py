"""MILP of the EASDST open shop (SPEC section 4), registry name ``milp``.

:meth:`MilpModel.add_constraints` lists the SPEC section 4 families with the same names in the
same order as :class:`formulation.cpsat.CpSatModel` (read its docstring first), linearised with
big-M values derived from the data: ``H`` = the horizon (the start plan's makespan, or the latest
deadline, :func:`formulation.common.frame`) for times, ``E`` = the largest e_max plus the largest
absolute net leg drain for energies. Never a generic 1e6.

* ``_assignment`` (Eq 4): ``assign[r, j]``, one robot per task.
* ``_sequence``: per robot an arc flow from a source (its start node, node 0) through its tasks
  (nodes ``1..M``) to a sink (``M + 1``); ``arc[r, 0, M + 1]`` means r is unused.
  ``sequence=fixed`` keeps only forward arcs ``i < j``; ``sequence=free`` adds MTZ positions so
  that no subtour can float free of the source (the time rows would allow one when all its legs
  and tasks took 0 ds). A task's *arrivals* are the arcs into it: from robot r's source, or
  from task i summed over the robots (``use[i, j] = sum_r arc[r, i, j]``, at most 1 since a task
  has one robot). A leg from task i to task j does not depend on the robot, so the time and
  energy rows of ``_travel`` and ``_energy`` are written once per task pair, not once per robot.
* ``_travel``, ``_energy``: time and energy on arrivals. An arrival and a detour choice hold
  together when ``use + charge >= 2``, so their big-M terms carry ``(2 - use - charge)``.
  Energies are equalities (two inequalities), so the model's energies are the true ones.
* ``_reserve`` (Eq 16), ``_deadlines`` (Eq 15): one row per task each.
* ``_charging``: ``direct[j]`` or ``charge[j, c]`` before each task, as in CP-SAT. The duration
  is an integer ``charge_dur[j] >= amount[j] / rate`` (the schedule uses ``ceil(amount / rate)``,
  which is what the minimal integer value is).
* ``_charger_capacity``: a charger of capacity K gets K identical **slots**; each charging visit
  takes one slot (``slot[j, c, k]``), and two visits on the same slot are disjoint, ordered by a
  binary ``before[j, j2]`` (big-M = H). Exact: intervals that never overlap more than K at a time
  can always be split into K disjoint classes (interval graphs are perfect).
* ``_order_sequence`` (Eq 17: ``completion[m]`` is the exact max of its task ends, through a
  binary choosing the latest task), ``_makespan`` (Eq 14, ``makespan >= end_j`` and ``>=`` the
  root bound), then the redundant ``_symmetry`` as in CP-SAT.

**Rows, not Pyomo expressions.** The model is written with :class:`Lin`, a linear expression
over integer column indices, and stored as CSR rows (:class:`Rows`). ``milp`` and
``milp:highs`` pass the arrays to highspy in one call (``passModel``); ``milp:gurobi``,
``milp:cplex``, ``milp:scip`` and ``milp:cbc`` get the same rows as a Pyomo model
(:func:`to_pyomo`, through ``pyomo.environ.SolverFactory``, when installed; a missing one is a
one-line :class:`SolverError`). Decision, measured on Scenario B (``easdst generate --preset
paper-b --robots 10 --seed 0``, N = 10, M = 100, fixed/full/EA, ``easdst solve --solver milp
--time-limit 20``), load = ``uptime`` one-minute average of the shared 2-core machine:

* Pyomo model, rows per robot: 71 s wall for the command at load 2.2-3.6 (12 s to build
  326,430 rows, about 50 s for Pyomo to pass them to HiGHS, then HiGHS's own 20 s).
* Pyomo model, task-pair rows summed over robots: 59,330 rows, but Pyomo still spent 8-10 s
  building them and about 33 s passing them to HiGHS (42.9 s before HiGHS could start, load
  7-9; writing an LP file instead took 12.9 s).
* These rows: built in 2.5-2.9 s, passed to HiGHS in 0.3-0.5 s; the command returns in
  22.1-23.2 s wall (``runtime_s`` 19.3-20.6 s) at load 5.5-11. Objective 12549 (the greedy
  start; HiGHS finds nothing better in the time), bound 10543 (the root bound with its EU
  relaxation; 9967 before).

``options.params`` (:class:`MilpParams`) are the back end's options, set after the model's own
(so the user's word wins): for ``milp:highs`` every HiGHS option, typed, ranged and documented
as HiGHS itself writes them (:func:`highs_params`, read from ``Highs.writeOptions`` once per
process rather than restated here); the Pyomo back ends get theirs as given.
``stats["params"]`` records them.

HiGHS threads are global to a process, so HiGHS always runs with ``threads=1``
(``options.workers`` is ignored for it). ``mip_rel_gap=0`` and ``mip_abs_gap=0.5`` make
"optimal" a proof for the integer makespan.

Time limit: ``options.time_limit`` is wall time from the start of :func:`solve`; the model is
built family by family and checked against the budget after each family and each task, and
HiGHS gets what is left less a reserve (:meth:`formulation.common.Budget.for_solver`). HiGHS
overshoots its own limit by 0.4-0.7 s on Scenario B at load 6-11, so ``runtime_s`` can still
exceed the limit by a fraction of a second on a loaded machine.

The start plan (warm start or greedy, as in CP-SAT) is a MIP start of every integer column
(arcs, times, charges, slots by first-fit colouring, order of slot pairs, latest task per
order); the result (:func:`formulation.common.exact_result`) is never worse than it, and its
bound is the solver's dual bound rounded up, never below the root bound.
"""

from __future__ import annotations

import functools
import math
import re
from collections import Counter
from collections.abc import Iterable
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import ConfigDict, Field, create_model

from easdst.compiled import CompiledInstance
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.params import SolverParams
from easdst.result import Result, Variant
from easdst.stop import StopReason
from formulation.common import (
    Budget,
    Frame,
    Outcome,
    OutOfTime,
    RoutePlan,
    Visit,
    exact_result,
    frame,
    identical_robot_classes,
    nonempty_orders,
)

DEFAULT_TIME_LIMIT = 60.0
BACKENDS = ("highs", "gurobi", "cplex", "scip", "cbc")
INF = math.inf


# ------------------------------------------------------------------ parameters
class MilpParams(SolverParams):
    """The params of ``milp``: the back end's own options (the model has no switches).

    ``milp:highs`` checks them with :func:`highs_params` (every HiGHS option, typed and ranged
    as HiGHS declares it); the Pyomo back ends take their options as given.
    """

    model_config = ConfigDict(extra="allow")

    passthrough: ClassVar[str] = (
        "milp:highs: every HiGHS option passes through with its own type and range "
        "(e.g. mip_heuristic_effort=0.1, presolve=off); milp:gurobi, cplex, scip and cbc "
        "take their own options, as given."
    )

    @classmethod
    def resolve(cls, solver: str) -> type[SolverParams]:
        backend = solver.partition(":")[2].strip().lower() or "highs"
        return highs_params() if cls is MilpParams and backend == "highs" else cls


class _HighsBase(MilpParams):
    model_config = ConfigDict(extra="forbid")


#: One option of HiGHS's ``writeOptions`` file: comment lines, its declaration, its name.
_HIGHS_OPTION = re.compile(
    r"^((?:# (?!\[type).*\n)*)# \[type: (\w+), advanced: \w+, (?:range: ([\[{][^\]}]*[\]}]), )?"
    r"default: (.*)\]\n(\w+) = ",
    re.M,
)


def _highs_field(kind: str, span: str | None, default: str, doc: str) -> tuple[Any, Any]:
    if kind == "bool":
        return bool, Field(default == "true", description=doc)
    bounds: dict[str, Any] = {}
    if span:
        low, high = (float(x) for x in span.strip("[]{}").split(","))
        number = int if kind == "integer" else float
        bounds = {k: number(v) for k, v in (("ge", low), ("le", high)) if math.isfinite(v)}
    if kind == "integer":
        return Annotated[int, Field(**bounds)], Field(int(default), description=doc)
    if kind == "double":
        return Annotated[float, Field(**bounds)], Field(float(default), description=doc)
    return str, Field(default.strip('"'), description=doc)


@functools.cache
def highs_params() -> type[MilpParams]:
    """The params of ``milp:highs``: every HiGHS option with the type, range, default and
    description HiGHS writes for it (``Highs.writeOptions``), generated once per process."""
    import tempfile
    from pathlib import Path

    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, "options.txt")
        h.writeOptions(str(path))
        text = path.read_text(encoding="utf-8")
    fields = {
        name: _highs_field(kind, span, default, " ".join(doc.replace("#", " ").split()))
        for doc, kind, span, default, name in _HIGHS_OPTION.findall(text)
    }
    model = create_model(  # type: ignore[call-overload]
        "HighsParams", __base__=_HighsBase, __module__=__name__, **fields
    )
    model.passthrough_fields = frozenset(fields)
    return model  # type: ignore[no-any-return]


# ------------------------------------------------------------------ linear rows
class Lin:
    """A linear expression ``sum(coef * column) + const`` over the columns of a :class:`Rows`.

    ``+``, ``-`` and multiplication by a number build new expressions; ``<=``, ``>=`` and
    ``==`` build a :class:`Row` for :meth:`Rows.add`.
    """

    __slots__ = ("terms", "const")

    def __init__(self, terms: dict[int, float] | None = None, const: float = 0.0) -> None:
        self.terms = terms if terms is not None else {}
        self.const = const

    def _merge(self, other: Any, sign: float) -> Lin:
        terms = dict(self.terms)
        if isinstance(other, Lin):
            for k, v in other.terms.items():
                terms[k] = terms.get(k, 0.0) + sign * v
            return Lin(terms, self.const + sign * other.const)
        return Lin(terms, self.const + sign * float(other))

    def __add__(self, other: Any) -> Lin:
        return self._merge(other, 1.0)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Lin:
        return self._merge(other, -1.0)

    def __rsub__(self, other: Any) -> Lin:
        return (-self)._merge(other, 1.0)

    def __mul__(self, k: float) -> Lin:
        return Lin({i: k * v for i, v in self.terms.items()}, k * self.const)

    __rmul__ = __mul__

    def __neg__(self) -> Lin:
        return self * -1.0

    def __le__(self, other: Any) -> Row:  # type: ignore[override]
        return Row(self - other, -INF, 0.0)

    def __ge__(self, other: Any) -> Row:  # type: ignore[override]
        return Row(self - other, 0.0, INF)

    def __eq__(self, other: Any) -> Row:  # type: ignore[override]
        return Row(self - other, 0.0, 0.0)

    __hash__ = None  # type: ignore[assignment]

    @staticmethod
    def total(items: Iterable[Any]) -> Lin:
        """``sum(items)`` in linear time (``sum`` copies the growing expression each step)."""
        out = Lin()
        for item in items:
            if isinstance(item, Lin):
                for k, v in item.terms.items():
                    out.terms[k] = out.terms.get(k, 0.0) + v
                out.const += item.const
            else:
                out.const += float(item)
        return out


class Row:
    """``lo <= expr <= hi`` (made by comparing :class:`Lin` expressions)."""

    __slots__ = ("expr", "lo", "hi")

    def __init__(self, expr: Lin, lo: float, hi: float) -> None:
        self.expr, self.lo, self.hi = expr, lo, hi

    def __bool__(self) -> bool:
        raise TypeError("a Row is a constraint, not a truth value: pass it to Rows.add")


class Rows:
    """Columns (bounds, integrality, names) and CSR rows of one MILP, and its objective."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.col_lo: list[float] = []
        self.col_hi: list[float] = []
        self.integer: list[bool] = []
        self.row_lo: list[float] = []
        self.row_hi: list[float] = []
        self.starts: list[int] = [0]
        self.index: list[int] = []
        self.value: list[float] = []
        self.families: Counter[str] = Counter()
        self.objective = Lin()

    def var(self, name: str, lo: float, hi: float, integer: bool = True) -> Lin:
        """A new column with bounds ``[lo, hi]``, as the expression ``1 * column``."""
        self.names.append(name)
        self.col_lo.append(float(lo))
        self.col_hi.append(float(hi))
        self.integer.append(integer)
        return Lin({len(self.names) - 1: 1.0})

    def add(self, family: str, row: Row) -> None:
        """Store ``row`` (its constant moved to the bounds) under ``family``."""
        terms = [(k, v) for k, v in row.expr.terms.items() if v != 0.0]
        self.row_lo.append(row.lo - row.expr.const)
        self.row_hi.append(row.hi - row.expr.const)
        self.index += [k for k, _ in terms]
        self.value += [v for _, v in terms]
        self.starts.append(len(self.index))
        self.families[family] += 1

    @property
    def n_cols(self) -> int:
        return len(self.names)

    @property
    def n_rows(self) -> int:
        return len(self.row_lo)

    def rows(self) -> Iterable[tuple[list[int], list[float], float, float]]:
        """Each row as (columns, coefficients, lo, hi)."""
        for r in range(self.n_rows):
            a, b = self.starts[r], self.starts[r + 1]
            yield self.index[a:b], self.value[a:b], self.row_lo[r], self.row_hi[r]


def value_of(expr: Lin, x: np.ndarray) -> float:
    """The value of ``expr`` at column values ``x``."""
    return expr.const + sum(v * float(x[k]) for k, v in expr.terms.items())


# ------------------------------------------------------------------------ model
class MilpModel:
    """The MILP of one instance and variant (module docstring).

    Parameters
    ----------
    compiled
        The compiled instance (SPEC section 2).
    variant
        Sequence, charging and energy variant (SPEC section 4).
    horizon
        Upper bound on every time and on the makespan (ds); the big-M of time rows.
    bound
        Valid lower bound on the makespan (ds), posted as ``makespan >= bound``.
    budget
        Checked after each constraint family (:class:`formulation.common.Budget`), or None.
    """

    def __init__(
        self,
        compiled: CompiledInstance,
        variant: Variant,
        horizon: int,
        bound: int,
        budget: Budget | None = None,
    ) -> None:
        self.compiled, self.variant, self.H, self.bound = compiled, variant, horizon, bound
        self.budget = budget
        self.top = int(compiled.e_max.max(initial=0))
        self.E = self.top + int(abs(compiled.leg_net()).max(initial=0))
        self.tasks, self.robots = range(compiled.n_tasks), range(compiled.n_robots)
        self.chargers = range(compiled.n_chargers if variant.aware else 0)
        self.sink = compiled.n_tasks + 1
        self.lp = Rows()
        self.arrivals: list[list[tuple[Lin, Any, Any, int]]] = [[] for _ in self.tasks]
        self.start_values: np.ndarray | None = None
        self._variables()
        self.add_constraints()

    def add_constraints(self) -> None:
        """The table of contents: SPEC section 4's families in order, then redundant ones."""
        for family in (
            self._assignment,
            self._sequence,
            self._travel,
            self._energy,
            self._reserve,
            self._charging,
            self._charger_capacity,
            self._deadlines,
            self._order_sequence,
            self._makespan,
            self._symmetry,
        ):
            family()
            self._tick(family.__name__)

    def _tick(self, stage: str) -> None:
        """Stop building when the budget is spent (:meth:`formulation.common.Budget.check`)."""
        if self.budget is not None:
            self.budget.check(f"building {stage.lstrip('_')}")

    # ----------------------------------------------------------------- variables
    def _arcs(self) -> list[tuple[int, int, int]]:
        n, free = self.compiled.n_tasks, self.variant.sequence == "free"
        out = []
        for r in self.robots:
            out.append((r, 0, self.sink))
            for j in range(1, n + 1):
                out += [(r, 0, j), (r, j, self.sink)]
                out += [(r, j, k) for k in range(1, n + 1) if k != j and (free or j < k)]
        return out

    def _variables(self) -> None:
        compiled, lp, H, top = self.compiled, self.lp, self.H, self.top
        J = self.tasks
        self.assign = {(r, j): lp.var(f"assign[{r},{j}]", 0, 1) for r in self.robots for j in J}
        self.arc = {key: lp.var(f"arc[{key}]", 0, 1) for key in self._arcs()}
        p = compiled.task_time
        self.start = [lp.var(f"start[{j}]", 0, max(H - int(p[j]), 0)) for j in J]
        self.makespan = lp.var("makespan", 0, H)
        if not self.variant.aware:
            return
        C = self.chargers
        self.max_dur = min(max((compiled.charge_time(c, top) for c in C), default=0), H)

        def column(name: str, hi: int, integer: bool = True) -> list[Lin]:
            return [lp.var(f"{name}[{j}]", 0, hi, integer) for j in J]

        self.energy_in = column("energy_in", top, integer=False)  # SPEC 4.2: >= 0
        self.arrival_energy = column("arrival_energy", top, integer=False)
        self.direct = column("direct", 1)
        self.charge = {(j, c): lp.var(f"charge[{j},{c}]", 0, 1) for j in J for c in C}
        self.amount = column("amount", top)
        self.charge_start = column("charge_start", H)
        self.charge_dur = column("charge_dur", self.max_dur)

    def end(self, j: int) -> Lin:
        return self.start[j] + int(self.compiled.task_time[j])

    def _held_after(self, i: int) -> Lin:
        """Energy after task i (EA), the expression ``_reserve`` bounds below."""
        return self.energy_in[i] - int(self.compiled.task_net()[i])

    # ------------------------------------------------------------- constraints
    def _assignment(self) -> None:
        # SPEC 4 (Eq 4): every task is done by exactly one robot.
        for j in self.tasks:
            self.lp.add("assignment", Lin.total(self.assign[r, j] for r in self.robots) == 1)

    def _sequence(self) -> None:
        # SPEC 4 (sequence variant): per robot a path source -> its tasks -> sink.
        lp, n = self.lp, self.compiled.n_tasks
        into: dict[tuple[int, int], list[Lin]] = {}
        out: dict[tuple[int, int], list[Lin]] = {}
        for (r, a, b), lit in self.arc.items():
            into.setdefault((r, b), []).append(lit)
            out.setdefault((r, a), []).append(lit)
        for r in self.robots:
            lp.add("sequence", Lin.total(out[r, 0]) == 1)
            for j in self.tasks:
                lp.add("sequence", Lin.total(into[r, j + 1]) == self.assign[r, j])
                lp.add("sequence", Lin.total(out[r, j + 1]) == self.assign[r, j])
        self._collect_arrivals()
        if self.variant.sequence == "free" and n > 1:
            position = [lp.var(f"position[{j}]", 1, n, integer=False) for j in self.tasks]
            for i in self.tasks:
                for j in self.tasks:
                    if i != j:
                        used = Lin.total(self.arc[r, i + 1, j + 1] for r in self.robots)
                        lp.add("sequence", position[j] >= position[i] + 1 - n * (1 - used))

    def _collect_arrivals(self) -> None:
        """Per task the arcs into it: (use, ready, held, node), task pairs summed over robots."""
        compiled, aware = self.compiled, self.variant.aware
        pairs: dict[tuple[int, int], list[Lin]] = {}
        for (r, a, b), lit in self.arc.items():
            if b == self.sink:
                continue
            if a == 0:
                e0, node = int(compiled.e0[r]), int(compiled.start_node[r])
                self.arrivals[b - 1].append((lit, 0, e0, node))
            else:
                pairs.setdefault((a - 1, b - 1), []).append(lit)
        for (i, j), lits in pairs.items():
            held = self._held_after(i) if aware else 0
            use = Lin.total(lits)
            self.arrivals[j].append((use, self.end(i), held, int(compiled.drop_node[i])))

    def _travel(self) -> None:
        # SPEC 4 (Eq 29): legs between tasks are sequence-dependent setups, direct or via a charger.
        compiled, lp, H = self.compiled, self.lp, self.H
        for j in self.tasks:
            self._tick("travel")
            pick = int(compiled.pick_node[j])
            for use, ready, _, node in self.arrivals[j]:
                leg = int(compiled.leg_time[node, pick])
                off = (1 - use) + ((1 - self.direct[j]) if self.variant.aware else 0)
                lp.add("travel", self.start[j] >= ready + leg - (H + leg) * off)
                for c in self.chargers:
                    leg_c = int(compiled.leg_time[node, int(compiled.charger_node[c])])
                    off_c = 2 - use - self.charge[j, c]
                    lp.add("travel", self.charge_start[j] >= ready + leg_c - (H + leg_c) * off_c)
            for c in self.chargers:
                leg = int(compiled.leg_time[int(compiled.charger_node[c]), pick])
                big = H + self.max_dur + leg
                after_charge = self.charge_start[j] + self.charge_dur[j] + leg
                lp.add("travel", self.start[j] >= after_charge - big * (1 - self.charge[j, c]))

    def _energy(self) -> None:
        # SPEC 4.2: exact energy on every leg and charge; >= 0 is every energy's bound.
        if not self.variant.aware:
            return
        compiled, lp, E = self.compiled, self.lp, self.E
        net = compiled.leg_net()

        def equal(lhs: Lin, rhs: Any, off: Any) -> None:
            lp.add("energy", lhs <= rhs + E * off)
            lp.add("energy", lhs >= rhs - E * off)

        for j in self.tasks:
            self._tick("energy")
            pick = int(compiled.pick_node[j])
            for use, _, held, node in self.arrivals[j]:
                equal(self.energy_in[j], held - int(net[node, pick]), 2 - use - self.direct[j])
                for c in self.chargers:
                    drain = int(net[node, int(compiled.charger_node[c])])
                    equal(self.arrival_energy[j], held - drain, 2 - use - self.charge[j, c])
            charged = self.arrival_energy[j] + self.amount[j]
            for c in self.chargers:
                drain = int(net[int(compiled.charger_node[c]), pick])
                equal(self.energy_in[j], charged - drain, 1 - self.charge[j, c])

    def _reserve(self) -> None:
        # SPEC 4.2 (Eq 16): after each task the energy covers the reserve to reach a charger.
        if not self.variant.aware:
            return
        for j in self.tasks:
            self.lp.add("reserve", self._held_after(j) >= int(self.compiled.reserve[j]))

    def _charging(self) -> None:
        # SPEC 4 (Eq 7-9): at most one detour before each task, to one charger.
        if not self.variant.aware:
            return
        compiled, lp, H, top = self.compiled, self.lp, self.H, self.top
        for j in self.tasks:
            detour = 1 - self.direct[j]
            choice = Lin.total(self.charge[j, c] for c in self.chargers)
            lp.add("charging", self.direct[j] + choice == 1)
            lp.add("charging", self.amount[j] <= top * detour)
            lp.add("charging", self.arrival_energy[j] <= top * detour)
            lp.add("charging", self.charge_dur[j] <= self.max_dur * detour)
            lp.add("charging", self.charge_start[j] <= H * detour)
            for c in self.chargers:
                # charge time = ceil(amount / rate) (SPEC section 2): the least integer duration
                rate, off = int(compiled.charge_rate[c]), 1 - self.charge[j, c]
                lp.add("charging", rate * self.charge_dur[j] >= self.amount[j] - top * off)
            charged = self.arrival_energy[j] + self.amount[j]
            e_max = Lin.total(int(compiled.e_max[r]) * self.assign[r, j] for r in self.robots)
            lp.add("charging", charged <= e_max)
            if self.variant.charging == "full":  # Eq 9: a detour charges to E_max
                lp.add("charging", charged >= e_max - top * self.direct[j])

    def _charger_capacity(self) -> None:
        # SPEC 4.3: a charger serves at most capacity[c] robots at once (K slots, docstring).
        compiled, lp, n = self.compiled, self.lp, self.compiled.n_tasks
        bound = [c for c in self.chargers if int(compiled.capacity[c]) < n]
        self.slot: dict[tuple[int, int, int], Lin] = {}
        self.before: dict[tuple[int, int], Lin] = {}
        if not bound:
            return
        big = self.H + self.max_dur
        pairs = [(j, j2) for j in self.tasks for j2 in range(j + 1, n)]
        self.before = {(j, j2): lp.var(f"before[{j},{j2}]", 0, 1) for j, j2 in pairs}
        for c in bound:
            slots = range(int(compiled.capacity[c]))
            for j in self.tasks:
                for k in slots:
                    self.slot[j, c, k] = lp.var(f"slot[{j},{c},{k}]", 0, 1)
                lp.add(
                    "charger capacity",
                    Lin.total(self.slot[j, c, k] for k in slots) == self.charge[j, c],
                )
            for j, j2 in pairs:
                if j2 == j + 1:
                    self._tick("charger capacity")
                end_j = self.charge_start[j] + self.charge_dur[j]
                end_j2 = self.charge_start[j2] + self.charge_dur[j2]
                first = self.before[j, j2]
                for k in slots:
                    both = 2 - self.slot[j, c, k] - self.slot[j2, c, k]
                    lp.add(
                        "charger capacity",
                        self.charge_start[j2] >= end_j - big * (1 - first + both),
                    )
                    lp.add(
                        "charger capacity", self.charge_start[j] >= end_j2 - big * (first + both)
                    )

    def _deadlines(self) -> None:
        # SPEC 4.4 (Eq 15): every task of order m ends by deadline[m].
        compiled = self.compiled
        for j in self.tasks:
            self.lp.add("deadlines", self.end(j) <= int(compiled.deadline[compiled.order_of[j]]))

    def _order_sequence(self) -> None:
        # SPEC 4.5 (Eq 17): completion(m_i) >= completion(m_{i-1}), completion = exact max.
        compiled, lp, H = self.compiled, self.lp, self.H
        orders = nonempty_orders(compiled)
        self.completion: dict[int, Lin] = {}
        self.latest: dict[tuple[int, int], Lin] = {}
        if not compiled.ordered_orders or len(orders) < 2:
            return
        for o in orders:
            self.completion[o] = lp.var(f"completion[{o}]", 0, H, integer=False)
            tasks = [int(j) for j in compiled.tasks_of_order(o)]
            for j in tasks:
                self.latest[o, j] = lp.var(f"latest[{o},{j}]", 0, 1)
            lp.add("order sequence", Lin.total(self.latest[o, j] for j in tasks) == 1)
            for j in tasks:
                lp.add("order sequence", self.completion[o] >= self.end(j))
                off = 1 - self.latest[o, j]
                lp.add("order sequence", self.completion[o] <= self.end(j) + H * off)
        for prev, cur in zip(orders, orders[1:], strict=False):
            lp.add("order sequence", self.completion[cur] >= self.completion[prev])

    def _makespan(self) -> None:
        # SPEC 4.6 (Eq 14): makespan >= every task end, and >= the root bound.
        for j in self.tasks:
            self.lp.add("makespan", self.makespan >= self.end(j))
        self.lp.add("makespan", self.makespan >= self.bound)
        self.lp.objective = self.makespan

    # ------------------------------------------------- redundant (strengthening)
    def _symmetry(self) -> None:
        """Identical robots: the next robot of a class uses task j only if r has a lower one."""
        for group in identical_robot_classes(self.compiled):
            for r, r_next in zip(group, group[1:], strict=False):
                earlier = Lin()
                for j in self.tasks:
                    self.lp.add("symmetry", self.assign[r_next, j] <= earlier)
                    earlier = earlier + self.assign[r, j]

    # -------------------------------------------------------------- warm start
    def warm_start(self, plan: RoutePlan) -> None:
        """Set ``start_values``: every integer column at ``plan``'s value (a MIP start)."""
        compiled = self.compiled
        x = np.zeros(self.lp.n_cols)
        self.start_values = x

        def put(expr: Lin, value: float) -> None:
            (col,) = expr.terms
            x[col] = value

        for r, seq in enumerate(plan.robots):
            nodes = [0] + [v.task + 1 for v in seq] + [self.sink]
            for a, b in zip(nodes, nodes[1:], strict=False):
                if (r, a, b) in self.arc:
                    put(self.arc[r, a, b], 1)
            for v in seq:
                put(self.assign[r, v.task], 1)
                put(self.start[v.task], v.start)
                if self.variant.aware:
                    self._start_visit(v, put)
        put(self.makespan, plan.makespan(compiled))
        ends = {v.task: v.start + int(compiled.task_time[v.task]) for s in plan.robots for v in s}
        for o, completion in self.completion.items():
            last = max((int(j) for j in compiled.tasks_of_order(o)), key=lambda j: ends[j])
            put(completion, ends[last])
            put(self.latest[o, last], 1)
        if self.slot:
            self._start_slots(plan, put)

    def _start_slots(self, plan: RoutePlan, put: Any) -> None:
        """Charger slots by first-fit colouring of the charge intervals, and their order."""
        compiled = self.compiled
        visits = sorted(
            (v for s in plan.robots for v in s if v.charger is not None),
            key=lambda v: v.charge_start,
        )
        free_at: dict[tuple[int, int], int] = {}
        for v in visits:
            c = int(v.charger)  # type: ignore[arg-type]
            end = v.charge_start + compiled.charge_time(c, v.charge_amount)
            for k in range(int(compiled.capacity[c])):
                if (v.task, c, k) in self.slot and free_at.get((c, k), 0) <= v.charge_start:
                    put(self.slot[v.task, c, k], 1)
                    free_at[c, k] = end
                    break
        starts = {v.task: v.charge_start for v in visits}
        for (j, j2), first in self.before.items():
            put(first, int(starts.get(j, 0) <= starts.get(j2, 0)))

    def _start_visit(self, v: Visit, put: Any) -> None:
        compiled, j = self.compiled, v.task
        put(self.direct[j], int(v.charger is None))
        for c in self.chargers:
            put(self.charge[j, c], int(v.charger == c))
        if v.charger is not None:
            put(self.amount[j], v.charge_amount)
            put(self.charge_start[j], v.charge_start)
            put(self.charge_dur[j], compiled.charge_time(v.charger, v.charge_amount))

    # ---------------------------------------------------------------- solution
    def route_plan(self, x: np.ndarray) -> RoutePlan:
        """Read the robots' sequences and times from column values ``x``."""
        succ: dict[int, dict[int, int]] = {r: {} for r in self.robots}
        for (r, a, b), lit in self.arc.items():  # one pass: N * M^2 arcs on Scenario B
            if _on(lit, x):
                succ[r][a] = b
        robots: list[list[Visit]] = []
        for r in self.robots:
            seq, node = [], succ[r].get(0, self.sink)
            while node != self.sink:
                seq.append(self._visit(node - 1, x))
                node = succ[r][node]
            robots.append(seq)
        return RoutePlan(robots)

    def _visit(self, j: int, x: np.ndarray) -> Visit:
        start = int(round(value_of(self.start[j], x)))
        if not self.variant.aware or _on(self.direct[j], x):
            return Visit(j, start)
        c = next(c for c in self.chargers if _on(self.charge[j, c], x))
        return Visit(
            j,
            start,
            c,
            int(round(value_of(self.charge_start[j], x))),
            int(round(value_of(self.amount[j], x))),
        )


def _on(lit: Lin, x: np.ndarray) -> bool:
    """A binary column (``1 * column``) is set in ``x``."""
    ((col, _),) = lit.terms.items()
    return bool(x[col] > 0.5)


def _ceil(value: float | None) -> int | None:
    """Ceiling of a solver's bound, forgiving a float error of 1e-6 (None if not finite)."""
    if value is None or not math.isfinite(value):
        return None
    return int(math.ceil(value - 1e-6))


# ------------------------------------------------------------------- back ends
def highs_model(lp: Rows) -> Any:
    """A ``highspy.Highs`` holding ``lp`` (one ``passModel`` call, no per-row objects)."""
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    model = highspy.HighsLp()
    model.num_col_, model.num_row_ = lp.n_cols, lp.n_rows
    cost = np.zeros(lp.n_cols)
    for k, v in lp.objective.terms.items():
        cost[k] = v
    model.col_cost_ = cost
    model.offset_ = lp.objective.const
    model.col_lower_ = np.array(lp.col_lo)
    model.col_upper_ = np.array(lp.col_hi)
    model.row_lower_ = np.array(lp.row_lo, dtype=float)  # +-inf is HiGHS's own infinity
    model.row_upper_ = np.array(lp.row_hi, dtype=float)
    model.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    model.a_matrix_.start_ = np.array(lp.starts, dtype=np.int32)
    model.a_matrix_.index_ = np.array(lp.index, dtype=np.int32)
    model.a_matrix_.value_ = np.array(lp.value)
    kinds = highspy.HighsVarType
    model.integrality_ = [kinds.kInteger if i else kinds.kContinuous for i in lp.integer]
    h.passModel(model)
    return h


def _run_highs(milp: MilpModel, options: SolveOptions, budget: Budget) -> Outcome:
    import highspy

    h = highs_model(milp.lp)
    budget.check("passing the model to HiGHS")
    limits: dict[str, Any] = {}
    seconds = budget.for_solver()
    if seconds is not None:
        limits["time_limit"] = seconds
    if budget.work is not None:  # SPEC 13: deterministic work = branch-and-bound nodes
        limits["mip_max_nodes"] = max(1, int(budget.work))
    if budget.clock.stop.first_feasible:
        limits["mip_max_improving_sols"] = 1
    for key, value in {
        **limits,
        "mip_rel_gap": 0.0,
        "mip_abs_gap": 0.5,  # integer makespan: a gap below 1 is a proof
        "threads": 1,  # HiGHS threads are process-global: always 1 (module docstring)
        "random_seed": int(options.seed),
        "output_flag": bool(options.log),
        **MilpParams.parse("milp:highs", options.params).given(),  # last: the user's word
    }.items():
        if h.setOptionValue(key, value) != highspy.HighsStatus.kOk:
            raise SolverError(f"HiGHS rejects option {key}={value!r}", field="params")
    if milp.start_values is not None:
        cols = np.flatnonzero(np.array(milp.lp.integer))
        h.setSolution(len(cols), cols.astype(np.int32), milp.start_values[cols])
    h.run()
    status, info = h.getModelStatus(), h.getInfo()
    name = h.modelStatusToString(status)
    if status in (
        highspy.HighsModelStatus.kInfeasible,
        highspy.HighsModelStatus.kUnboundedOrInfeasible,
    ):
        return Outcome(infeasible=True, termination=name)
    plan = None
    if info.primal_solution_status == 2:  # kSolutionStatusFeasible
        plan = milp.route_plan(np.array(h.getSolution().col_value))
    proven = status == highspy.HighsModelStatus.kOptimal
    budget.clock.spend(int(info.mip_node_count))
    stopped = StopReason.WORK
    if status == highspy.HighsModelStatus.kTimeLimit:
        stopped = StopReason.TIME
    elif budget.clock.stop.first_feasible and plan is not None:
        nodes, work = int(info.mip_node_count), budget.clock.stop.work
        if work is None or nodes < work:
            stopped = StopReason.FIRST_FEASIBLE
    return Outcome(plan, _ceil(info.mip_dual_bound), proven, termination=name, stopped_by=stopped)


def to_pyomo(lp: Rows) -> Any:
    """The same MILP as a Pyomo model: column ``k`` is ``x[k]``, rows in ``rows``."""
    import pyomo.environ as pyo
    from pyomo.core.expr.numeric_expr import LinearExpression

    m = pyo.ConcreteModel(name="easdst")
    m.x = pyo.Var(
        range(lp.n_cols),
        domain=lambda _, k: pyo.Integers if lp.integer[k] else pyo.Reals,
        bounds=lambda _, k: (lp.col_lo[k], lp.col_hi[k]),
    )
    m.rows = pyo.ConstraintList()
    for cols, coefs, lo, hi in lp.rows():
        body = LinearExpression(constant=0, linear_coefs=coefs, linear_vars=[m.x[k] for k in cols])
        m.rows.add((None if lo == -INF else lo, body, None if hi == INF else hi))
    obj = lp.objective
    m.objective = pyo.Objective(
        expr=obj.const + sum(v * m.x[k] for k, v in obj.terms.items()), sense=pyo.minimize
    )
    return m


def _run_legacy(milp: MilpModel, backend: str, options: SolveOptions, budget: Budget) -> Outcome:
    import pyomo.environ as pyo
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
    m = to_pyomo(milp.lp)
    budget.check("passing the model to Pyomo")
    if budget.limit is None:
        raise SolverError(
            f"milp:{backend} takes a wall time limit only (a deterministic work budget is "
            "implemented for milp:highs)",
            field="--work",
            fix="use --time-limit, or milp:highs",
        )
    limit = budget.for_solver()
    names = {
        "gurobi": {"TimeLimit": limit, "MIPGap": 0.0, "Threads": options.workers},
        "cplex": {"timelimit": limit, "mipgap": 0.0, "threads": options.workers},
        "cbc": {"sec": limit, "ratio": 0.0, "threads": options.workers},
        "scip": {"limits/time": limit, "limits/gap": 0.0},
    }
    res = opt.solve(m, tee=bool(options.log), options={**names.get(backend, {}), **options.params})
    tc = res.solver.termination_condition
    if tc == TerminationCondition.infeasible:
        return Outcome(infeasible=True, termination=str(tc))
    loaded = res.solver.status in (SolverStatus.ok, SolverStatus.aborted, SolverStatus.warning)
    plan = None
    if loaded and all(m.x[k].value is not None for k in range(milp.lp.n_cols)):
        plan = milp.route_plan(np.array([m.x[k].value for k in range(milp.lp.n_cols)]))
    proven = tc == TerminationCondition.optimal
    return Outcome(plan, _ceil(res.problem.lower_bound), proven, termination=str(tc))


# ---------------------------------------------------------------------- solve
def _run(
    compiled: CompiledInstance, options: SolveOptions, backend: str, fr: Frame, budget: Budget
) -> tuple[Outcome, dict[str, Any]]:
    milp = MilpModel(compiled, options.variant, fr.horizon, fr.bound, budget)
    if fr.plan is not None:
        milp.warm_start(fr.plan)
    stats: dict[str, Any] = {"rows": milp.lp.n_rows, "columns": milp.lp.n_cols}
    given = MilpParams.parse(f"milp:{backend}", options.params).given()
    if given:
        stats["params"] = given  # the back end's options as passed (converted for HiGHS)
    if backend == "highs":
        return _run_highs(milp, options, budget), stats
    return _run_legacy(milp, backend, options, budget), stats


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Solve ``compiled`` exactly for ``options.variant`` with the MILP (module docstring)."""
    budget = Budget.of(options, DEFAULT_TIME_LIMIT)
    backend = options.backend or "highs"
    if backend not in BACKENDS:
        raise SolverError(
            f"unknown MILP back end {backend!r}",
            field="--solver",
            fix="use milp:" + "|milp:".join(BACKENDS),
        )
    name, variant = f"milp:{backend}", options.variant
    fr = frame(compiled, variant, options.warm_start, budget)
    if fr.infeasible:
        result = exact_result(compiled, name, variant, fr, Outcome(infeasible=True), budget, {})
        result.message = fr.infeasible
        return result
    try:
        outcome, stats = _run(compiled, options, backend, fr, budget)
    except OutOfTime as stop:
        outcome = Outcome(termination=f"time limit while {stop.stage}", stopped_by=StopReason.TIME)
        stats = {}
    return exact_result(compiled, name, variant, fr, outcome, budget, stats)
