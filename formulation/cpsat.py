"""CP-SAT model of the EASDST open shop (SPEC section 4), registry name ``cpsat``.

:meth:`CpSatModel.add_constraints` is the table of contents: one method per SPEC section 4
family, with the same names in the same order as :class:`formulation.milp.MilpModel`, then
the redundant families under their own names. Decisions, family by family:

* ``_assignment`` (Eq 4): ``assign[r, j]`` = robot r performs task j; exactly one per task.
* ``_sequence``: who precedes each task on its robot. Tasks are numbered in global order
  (``easdst/compiled.py``).

  - ``sequence=free``: one ``add_circuit`` per robot over a depot node 0 (its start node) and
    task nodes ``j + 1``; a self-loop on task j means r does not do j, on the depot that r does
    nothing. The arc literal ``arc[r, a, b]`` says that b directly follows a on r.
  - ``sequence=fixed``: no arc literal at all. A robot's tasks are a subsequence of the global
    order, so its state just before task j follows from the assignment of tasks ``< j``: a
    chain per robot of ``node[r, j]`` (where r is: its start node or the drop node of its last
    task before j, a variable whose domain is only those nodes), ``ready[r, j]`` (when r is
    free) and ``held[r, j]`` (its energy), each equal to the previous task's value if r does
    that task, else passed on unchanged. A leg out of ``node[r, j]`` is an ``add_element`` on
    the compiled leg table (a constant when the domain has one node).

  Both give, per task j, its possible *arrivals*: literals under which j's robot comes from a
  known node, free at a known time with a known energy. ``_travel`` and ``_energy`` read only
  those, so they are the same code for both sequences.
* ``_travel`` (Eq 29, legs as sequence-dependent setups): on an arrival, the task starts after
  the leg from the robot's node to its pick point (direct), or the detour starts after the leg to
  the charger; a detour's second leg runs from the charge's end to the pick point.
* ``_energy``: the energy on arrival at a charger or pick point equals the held energy minus the
  net leg drain, exactly (unclamped bookkeeping); a charge adds ``amount``. SPEC 4.2's
  ``energy >= 0`` is the lower end of every energy variable's domain.
* ``_reserve`` (Eq 16): after each task the energy covers ``reserve[o]``.
* ``_charging`` (Eq 7-9): before each task one optional detour (``direct[j]`` or exactly one
  ``charge[j, c]``), charging ``amount[j]`` during ``[charge_start, charge_end)``, of length
  exactly ``ceil(amount / charge_rate[c])`` (``rate * dur >= amount`` and
  ``rate * dur < amount + rate``; a longer charge with the same amount equals a wait).
  ``charging=full`` forces ``arrival + amount == e_max[r]`` (Eq 9); ``partial`` only ``<=``.
* ``_charger_capacity`` (SPEC 4.3): one ``add_cumulative`` per charger over the optional charge
  intervals (waiting robots take no slot; capacity counts charging robots).
* ``_deadlines`` (Eq 15): every task of order m ends by ``deadline[m]``.
* ``_order_sequence`` (Eq 17, if ``ordered_orders``): completion of each non-empty order >= that
  of the previous non-empty one.
* ``_makespan`` (Eq 14): the latest task end, ``>=`` the root bound
  (:func:`formulation.common.root_bound`) and ``<=`` the horizon.
* Redundant: ``_robot_no_overlap`` (a robot does one task at a time), ``_robot_workload`` (off
  by default; ``params={"workload": True}``: busy time incl. charging <= makespan, charged
  energy >= net drain - e0; measured: it lifts the bound on charging-heavy instances, one
  cap-1 case 4720 -> 9968 in the same deterministic time, but slows easier proofs, one 3 -> 9
  dtime), ``_symmetry`` (``params={"symmetry": False}`` turns it off: among identical robots
  the lowest task of robot r is below that of the next one; unused robots come last).

``energy=unaware`` leaves ``_energy``, ``_reserve``, ``_charging`` and ``_charger_capacity``
empty.

Fixed sequence, measured (``/tmp`` script, not committed: build the model, hint the greedy
plan, solve with one worker for 30 s) before (forward arc literals and a circuit per robot) and
after (the chain over places, ``_places``), fixed/full/EA; "presolve" is the time of the first
search line in the log; load = ``uptime`` one-minute average of the shared 2-core machine:

==================  =======  ====  ===============  ============  =====================  =====
instance            model    load  vars / cons      presolve (s)  hint; best (at s)      bound
==================  =======  ====  ===============  ============  =====================  =====
Scenario A, M = 40  arcs     1.4   5,771 / 21,101   5.5           8494; 8494             6428
Scenario A, M = 40  arcs     9.0   5,771 / 21,101   not done      none (UNKNOWN)         -
Scenario A, M = 40  chain    8.1   2,243 / 4,556    3.4           8494; 8494             6934
Scenario A, M = 40  chain    10.6  2,243 / 4,556    3.0           8494; 8494             6934
frontier N=4 M=12   arcs     1.4   523 / 1,585      0.08          9173; 7642 (26.0)      4299
frontier N=4 M=12   arcs     9.0   523 / 1,585      1.3           9173; 7733 (23.6)      4299
frontier N=4 M=12   chain    10.6  467 / 942        0.4           9173; 7635 (5.8)       4299
==================  =======  ====  ===============  ============  =====================  =====

(Scenario A: ``easdst generate --preset paper-a --tasks 40 --seed 0``; frontier: ``--preset
random --robots 4 --tasks 12 --battery-wh 1 --full-charge-s 300 --deadline-slack 5 --seed 0``.)
The arc model at load 9 hit its limit inside presolve and lost even the hint. Tracking nodes
instead of places gave the same model size but a presolve of 7.2 s at load 3.4: every task
has its own drop node, so the node domains grew to M values. Neither model improves on the
greedy hint at M = 40 in 30 s with one worker; the bound 6934 is the root bound (its EU
relaxation), CP-SAT's search does not raise it. Kept: the chain.

The horizon and start plan come from :func:`formulation.common.frame`; the start plan hints
every variable; the result (:func:`formulation.common.exact_result`) is never worse than it.
``options.time_limit`` is wall time from the start of :func:`solve` (building the model
included). ``stats`` keeps the CP-SAT status, horizon, start source, root bound, branches,
deterministic time and the incumbent trace.

Parameters (:data:`CpsatParams`, issue 32): the model's switches ``symmetry`` and ``workload``
(:class:`CpsatModelParams`) and every scalar field of OR-Tools ``SatParameters`` with its
protobuf type, generated from the descriptor (so a new OR-Tools field needs no edit; an enum by
name or number; repeated and message fields refused). The given SatParameters fields are set
last, through the protobuf's text format, so they override the defaults above (``--workers``,
the seed, the gaps); ``stats["params"]`` holds the given keys as the solve used them, read back
from the model and from the solver's own parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

from ortools.sat.python import cp_model
from pydantic import BeforeValidator, Field, create_model, model_validator

from easdst.compiled import CompiledInstance
from easdst.errors import SolverError
from easdst.options import SolveOptions
from easdst.params import ParamError, SolverParams
from easdst.result import IncumbentLog, Result, Variant
from easdst.stop import StopReason
from formulation.bounds import min_setup, min_setup_drain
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
DEPOT = 0


# ---------------------------------------------------------------------- parameters
class CpsatModelParams(SolverParams):
    """The switches of the redundant families (module docstring): model parts, not CP-SAT's."""

    symmetry: bool = True
    """Order identical robots (``_symmetry``)."""
    workload: bool = False
    """Per-robot busy-time and energy totals (``_robot_workload``)."""

    passthrough: ClassVar[str] = (
        "Every field of OR-Tools SatParameters passes through with its own type "
        "(e.g. num_workers=2, max_deterministic_time=5, search_branching=FIXED_SEARCH; "
        "an enum by name or number); repeated and message fields are refused."
    )

    @model_validator(mode="before")
    @classmethod
    def _no_lists(cls, data: Any) -> Any:
        for key in data if isinstance(data, Mapping) else ():
            if key in _SAT_LISTS:
                raise ParamError(key, "cannot be set: a repeated or message field of SatParameters")
        return data


def _sat_descriptor() -> Any:
    from ortools.sat import sat_parameters_pb2

    return sat_parameters_pb2.SatParameters.DESCRIPTOR


def _is_list(f: Any) -> bool:
    repeated = f.is_repeated if hasattr(f, "is_repeated") else f.label == f.LABEL_REPEATED
    return bool(repeated) or f.type == f.TYPE_MESSAGE


_SAT_LISTS = frozenset(f.name for f in _sat_descriptor().fields if _is_list(f))


def _enum_name(numbers: dict[int, str]) -> Callable[[Any], Any]:
    """A SatParameters enum value by name (any case) or number, as its name."""

    def convert(value: Any) -> Any:
        if isinstance(value, str) and value.strip().lstrip("-").isdigit():
            value = int(value)
        if isinstance(value, int) and not isinstance(value, bool):
            return numbers.get(value, value)
        return value.strip().upper() if isinstance(value, str) else value

    return convert


def _sat_field(f: Any) -> tuple[Any, Any]:
    """The pydantic type and default of one scalar SatParameters field."""
    if f.type == f.TYPE_ENUM:
        numbers = {v.number: v.name for v in f.enum_type.values}
        kind: Any = Annotated[
            Literal[tuple(numbers.values())],  # type: ignore[valid-type]
            BeforeValidator(_enum_name(numbers)),
        ]
        return kind, numbers.get(f.default_value, f.default_value)
    widths = {f.TYPE_INT32: 31, f.TYPE_INT64: 63}
    if f.type in widths:
        bits = widths[f.type]
        return Annotated[int, Field(ge=-(2**bits), le=2**bits - 1)], f.default_value
    kinds = {f.TYPE_BOOL: bool, f.TYPE_DOUBLE: float, f.TYPE_FLOAT: float, f.TYPE_STRING: str}
    return kinds[f.type], f.default_value


def _cpsat_params() -> type[CpsatModelParams]:
    """:class:`CpsatModelParams` plus every scalar field of OR-Tools ``SatParameters``, each
    with its protobuf type and default (generated from the descriptor, so a new OR-Tools
    field needs no edit here)."""
    fields = {f.name: _sat_field(f) for f in _sat_descriptor().fields if not _is_list(f)}
    model = create_model(  # type: ignore[call-overload]
        "CpsatParams", __base__=CpsatModelParams, __module__=__name__, **fields
    )
    model.passthrough_fields = frozenset(fields)
    return model  # type: ignore[no-any-return]


#: The params of ``cpsat``: the model switches, then SatParameters passed through.
CpsatParams = _cpsat_params()


def _pass_through(prm: Any, params: CpsatModelParams) -> None:
    """Set the SatParameters fields given in ``params`` on the solver's ``prm`` (through the
    protobuf's own text format, which takes every field type, enums by name)."""
    from google.protobuf import text_format
    from ortools.sat import sat_parameters_pb2

    given = {k: v for k, v in params.given().items() if k in type(params).passthrough_fields}
    if not given:
        return
    text = text_format.MessageToString(sat_parameters_pb2.SatParameters(**given))
    if not prm.merge_text_format(text):
        raise SolverError(f"CP-SAT refuses the parameters {text!r}", field="params")


def _applied(params: CpsatModelParams, model: CpSatModel, solver: Any) -> dict[str, Any]:
    """The given params as the solve used them (``stats["params"]``): each switch read back
    from the model, each SatParameters field from the solver (an enum as its name)."""
    out: dict[str, Any] = {}
    for key in params.given():
        if key in type(params).passthrough_fields:
            value = getattr(solver.parameters, key)
            out[key] = value if isinstance(value, bool | int | float | str) else value.name
        else:
            out[key] = getattr(model, key)
    return out


@dataclass
class _Arrival:
    """One way task j's robot can reach it (see ``_sequence`` in the module docstring).

    Under ``when`` (all true) the robot is free at ``ready`` holding ``held`` mJ, and
    ``leg_time(b)`` / ``leg_net(b)`` are the time and net drain of its leg to node b.
    """

    when: list[Any]
    ready: Any
    held: Any
    leg_time: Callable[[int], Any]
    leg_net: Callable[[int], Any]


class CpSatModel:
    """The CP-SAT model of one instance and variant (module docstring).

    Parameters
    ----------
    compiled
        The compiled instance (SPEC section 2).
    variant
        Sequence, charging and energy variant (SPEC section 4).
    horizon
        Upper bound on every time and on the makespan (ds).
    bound
        Valid lower bound on the makespan (ds), posted as ``makespan >= bound``.
    symmetry, workload
        Switch the redundant families ``_symmetry`` and ``_robot_workload``.
    """

    def __init__(
        self,
        compiled: CompiledInstance,
        variant: Variant,
        horizon: int,
        bound: int,
        symmetry: bool = True,
        workload: bool = False,
        budget: Budget | None = None,
    ) -> None:
        self.compiled, self.variant, self.budget = compiled, variant, budget
        self.horizon, self.bound = horizon, bound
        self.symmetry, self.workload = symmetry, workload
        self.model = cp_model.CpModel()
        self.top = int(compiled.e_max.max(initial=0))
        self.tasks, self.robots = range(compiled.n_tasks), range(compiled.n_robots)
        self.chargers = range(compiled.n_chargers if variant.aware else 0)
        self.arrivals: list[list[_Arrival]] = [[] for _ in self.tasks]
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
            self._robot_no_overlap,
            *([self._robot_workload] if self.workload else []),
            *([self._symmetry] if self.symmetry else []),
        ):
            family()
            self._tick(family.__name__)

    def _tick(self, stage: str) -> None:
        """Stop building when the budget is spent (:meth:`formulation.common.Budget.check`)."""
        if self.budget is not None:
            self.budget.check(f"building {stage.lstrip('_')}")

    # ----------------------------------------------------------------- variables
    def _variables(self) -> None:
        """Task times and assignment; for EA the detour and energy of each task."""
        compiled, md, h = self.compiled, self.model, self.horizon
        self.assign = {
            (r, j): md.new_bool_var(f"assign[{r},{j}]") for r in self.robots for j in self.tasks
        }
        self.start = [
            md.new_int_var(0, max(h - int(compiled.task_time[j]), 0), f"start[{j}]")
            for j in self.tasks
        ]
        self.end = [self.start[j] + int(compiled.task_time[j]) for j in self.tasks]
        self.makespan = md.new_int_var(0, h, "makespan")
        if not self.variant.aware:
            return
        top = self.top
        max_dur = min(self._max_charge_time(), h)

        def ints(name: str, hi: int) -> list[Any]:
            return [md.new_int_var(0, hi, f"{name}[{j}]") for j in self.tasks]

        self.energy_in = ints("energy_in", top)  # energy at the pick point, SPEC 4.2: >= 0
        self.arrival_energy = ints("arrival_energy", top)  # at the charger, >= 0
        self.amount = ints("amount", top)
        self.charge_start = ints("charge_start", h)
        self.charge_dur = ints("charge_dur", max_dur)
        self.charge_end = ints("charge_end", h)
        self.direct = [md.new_bool_var(f"direct[{j}]") for j in self.tasks]
        self.charge = {
            (j, c): md.new_bool_var(f"charge[{j},{c}]") for j in self.tasks for c in self.chargers
        }
        self.charge_interval = {
            (j, c): md.new_optional_interval_var(
                self.charge_start[j],
                self.charge_dur[j],
                self.charge_end[j],
                self.charge[j, c],
                f"charging[{j},{c}]",
            )
            for j, c in self.charge
        }

    def _max_charge_time(self) -> int:
        charge_time = self.compiled.charge_time
        return max((charge_time(c, self.top) for c in self.chargers), default=0)

    def _held_after(self, j: int) -> Any:
        """Energy after task j (EA), the expression ``_reserve`` bounds below."""
        return self.energy_in[j] - int(self.compiled.task_net()[j])

    # ------------------------------------------------------------- constraints
    def _assignment(self) -> None:
        # SPEC 4 (Eq 4): every task is done by exactly one robot.
        for j in self.tasks:
            self.model.add_exactly_one(self.assign[r, j] for r in self.robots)

    def _sequence(self) -> None:
        # SPEC 4 (sequence variant): who directly precedes each task on its robot.
        if self.variant.sequence == "fixed":
            self._robot_chains()
        else:
            self._robot_circuits()

    def _robot_circuits(self) -> None:
        """``sequence=free``: one circuit per robot through its depot and its tasks."""
        md = self.model
        self.arc: dict[tuple[int, int, int], Any] = {}
        self.idle = {r: md.new_bool_var(f"idle[{r}]") for r in self.robots}
        for r in self.robots:
            self._tick("sequence")
            arcs: list[tuple[int, int, Any]] = [(DEPOT, DEPOT, self.idle[r])]
            for j in self.tasks:
                arcs.append((j + 1, j + 1, ~self.assign[r, j]))
                md.add_implication(self.assign[r, j], ~self.idle[r])
            for a in [DEPOT] + [i + 1 for i in self.tasks]:
                for b in [DEPOT] + [j + 1 for j in self.tasks]:
                    if a == b:
                        continue
                    lit = self.arc[r, a, b] = md.new_bool_var(f"arc[{r},{a},{b}]")
                    arcs.append((a, b, lit))
                    if b != DEPOT:
                        self.arrivals[b - 1].append(self._arc_arrival(r, a, lit))
            md.add_circuit(arcs)

    def _arc_arrival(self, r: int, a: int, lit: Any) -> _Arrival:
        compiled = self.compiled
        ready: Any
        held: Any
        if a == DEPOT:
            node, ready, held = int(compiled.start_node[r]), 0, int(compiled.e0[r])
        else:
            i = a - 1
            node, ready = int(compiled.drop_node[i]), self.end[i]
            held = self._held_after(i) if self.variant.aware else 0
        return _Arrival(
            [lit],
            ready,
            held,
            lambda b: int(compiled.leg_time[node, b]),
            lambda b: int(compiled.leg_net()[node, b]),
        )

    def _robot_chains(self) -> None:
        """``sequence=fixed``: per robot the chain of its state before each task (docstring)."""
        compiled, h = self.compiled, self.horizon
        aware, top = self.variant.aware, self.top
        self.node: dict[tuple[int, int], Any] = {}
        self.ready: dict[tuple[int, int], Any] = {}
        self.held: dict[tuple[int, int], Any] = {}
        self.legs: dict[tuple[str, int, int, int], Any] = {}
        self.place = self._places()
        for r in self.robots:
            nodes = [self.place[int(compiled.start_node[r])]]
            node: Any = nodes[0]
            ready: Any = 0
            held: Any = int(compiled.e0[r])
            for j in self.tasks:
                self.node[r, j], self.ready[r, j], self.held[r, j] = node, ready, held
                self.arrivals[j].append(self._chain_arrival(r, j, sorted(set(nodes))))
                if j + 1 == compiled.n_tasks:
                    break
                on, drop = self.assign[r, j], self.place[int(compiled.drop_node[j])]
                nodes.append(drop)
                node = self._pass_on(on, node, drop, sorted(set(nodes)), f"node[{r},{j + 1}]")
                ready = self._pass_on(on, ready, self.end[j], (0, h), f"ready[{r},{j + 1}]")
                if aware:
                    hi = max(top, int(compiled.e0[r]))
                    name = f"held[{r},{j + 1}]"
                    held = self._pass_on(on, held, self._held_after(j), (0, hi), name)

    def _places(self) -> dict[int, int]:
        """Each start and drop node mapped to the first node with the same outgoing legs.

        Legs out of two such nodes cost the same time and energy to everywhere (one sorting
        station is the drop node of many tasks), so the chain tracks the class, not the node:
        Scenario A at M = 40 has 10 classes for 46 nodes.
        """
        compiled, net = self.compiled, self.compiled.leg_net()
        first: dict[tuple[bytes, bytes], int] = {}
        place: dict[int, int] = {}
        for p in sorted({int(p) for p in (*compiled.start_node, *compiled.drop_node)}):
            key = (compiled.leg_time[p].tobytes(), net[p].tobytes())
            place[p] = first.setdefault(key, p)
        return place

    def _pass_on(self, on: Any, before: Any, done: Any, domain: Any, name: str) -> Any:
        """A chain variable: ``done`` if the robot does the task (``on``), else ``before``."""
        md = self.model
        if isinstance(domain, tuple):
            var = md.new_int_var(domain[0], domain[1], name)
        else:
            var = md.new_int_var_from_domain(cp_model.Domain.from_values(domain), name)
        md.add(var == done).only_enforce_if(on)
        md.add(var == before).only_enforce_if(~on)
        return var

    def _chain_arrival(self, r: int, j: int, nodes: list[int]) -> _Arrival:
        return _Arrival(
            [self.assign[r, j]],
            self.ready[r, j],
            self.held[r, j],
            lambda b: self._chain_leg("time", r, j, nodes, b),
            lambda b: self._chain_leg("net", r, j, nodes, b),
        )

    def _chain_leg(self, kind: str, r: int, j: int, nodes: list[int], b: int) -> Any:
        """Time or net drain of the leg from ``node[r, j]`` to node b (an element, or constant)."""
        compiled = self.compiled
        table = compiled.leg_time if kind == "time" else compiled.leg_net()
        values = [int(table[p, b]) for p in nodes]
        if len(set(values)) == 1:
            return values[0]
        key = (kind, r, j, b)
        if key not in self.legs:
            var = self.model.new_int_var(min(values), max(values), f"leg_{kind}[{r},{j},{b}]")
            column = [int(table[p, b]) for p in range(compiled.n_nodes)]
            self.model.add_element(self.node[r, j], column, var)
            self.legs[key] = var
        return self.legs[key]

    def _travel(self) -> None:
        # SPEC 4 (Eq 29): legs between tasks are sequence-dependent setups, direct or via a charger.
        compiled, md = self.compiled, self.model
        for j in self.tasks:
            self._tick("travel")
            pick = int(compiled.pick_node[j])
            for arr in self.arrivals[j]:
                direct = arr.when + ([self.direct[j]] if self.variant.aware else [])
                md.add(self.start[j] >= arr.ready + arr.leg_time(pick)).only_enforce_if(direct)
                for c in self.chargers:
                    leg = arr.leg_time(int(compiled.charger_node[c]))
                    md.add(self.charge_start[j] >= arr.ready + leg).only_enforce_if(
                        arr.when + [self.charge[j, c]]
                    )
            for c in self.chargers:
                leg_c = int(compiled.leg_time[int(compiled.charger_node[c]), pick])
                md.add(self.start[j] >= self.charge_end[j] + leg_c).only_enforce_if(
                    self.charge[j, c]
                )

    def _energy(self) -> None:
        # SPEC 4.2: exact energy on every leg and charge; >= 0 is every energy's domain.
        if not self.variant.aware:
            return
        compiled, md = self.compiled, self.model
        net = compiled.leg_net()
        for j in self.tasks:
            self._tick("energy")
            pick = int(compiled.pick_node[j])
            for arr in self.arrivals[j]:
                md.add(self.energy_in[j] == arr.held - arr.leg_net(pick)).only_enforce_if(
                    arr.when + [self.direct[j]]
                )
                for c in self.chargers:
                    leg = arr.leg_net(int(compiled.charger_node[c]))
                    md.add(self.arrival_energy[j] == arr.held - leg).only_enforce_if(
                        arr.when + [self.charge[j, c]]
                    )
            charged = self.arrival_energy[j] + self.amount[j]
            for c in self.chargers:
                leg_c = int(net[int(compiled.charger_node[c]), pick])
                md.add(self.energy_in[j] == charged - leg_c).only_enforce_if(self.charge[j, c])

    def _reserve(self) -> None:
        # SPEC 4.2 (Eq 16): after each task the energy covers the reserve to reach a charger.
        if not self.variant.aware:
            return
        for j in self.tasks:
            self.model.add(self._held_after(j) >= int(self.compiled.reserve[j]))

    def _charging(self) -> None:
        # SPEC 4 (Eq 7-9): at most one detour before each task, to one charger.
        if not self.variant.aware:
            return
        compiled, md = self.compiled, self.model
        for j in self.tasks:
            choice = [self.charge[j, c] for c in self.chargers]
            md.add_exactly_one([self.direct[j], *choice])
            for var in (self.amount, self.arrival_energy, self.charge_start, self.charge_dur):
                md.add(var[j] == 0).only_enforce_if(self.direct[j])
            for c in self.chargers:
                rate, on = int(compiled.charge_rate[c]), self.charge[j, c]
                # charge time = ceil(amount / rate) (SPEC section 2)
                md.add(rate * self.charge_dur[j] >= self.amount[j]).only_enforce_if(on)
                md.add(rate * self.charge_dur[j] <= self.amount[j] + rate - 1).only_enforce_if(on)
            charged = self.arrival_energy[j] + self.amount[j]
            for r in self.robots:
                e_max = int(compiled.e_max[r])
                md.add(charged <= e_max).only_enforce_if(self.assign[r, j])
                if self.variant.charging == "full":  # Eq 9: a detour charges to E_max
                    md.add(charged == e_max).only_enforce_if(self.assign[r, j], ~self.direct[j])

    def _charger_capacity(self) -> None:
        # SPEC 4.3: a charger serves at most capacity[c] robots at once.
        compiled = self.compiled
        for c in self.chargers:
            intervals = [self.charge_interval[j, c] for j in self.tasks]
            if int(compiled.capacity[c]) < len(intervals):
                self.model.add_cumulative(
                    intervals, [1] * len(intervals), int(compiled.capacity[c])
                )

    def _deadlines(self) -> None:
        # SPEC 4.4 (Eq 15): every task of order m ends by deadline[m].
        compiled = self.compiled
        for j in self.tasks:
            self.model.add(self.end[j] <= int(compiled.deadline[compiled.order_of[j]]))

    def _order_sequence(self) -> None:
        # SPEC 4.5 (Eq 17): completion(m_i) >= completion(m_{i-1}), non-empty orders.
        compiled, md = self.compiled, self.model
        orders = nonempty_orders(compiled)
        self.completion: dict[int, Any] = {}
        if not compiled.ordered_orders or len(orders) < 2:
            return
        for m in orders:
            self.completion[m] = md.new_int_var(0, self.horizon, f"completion[{m}]")
            md.add_max_equality(
                self.completion[m], [self.end[j] for j in compiled.tasks_of_order(m)]
            )
        for prev, cur in zip(orders, orders[1:], strict=False):
            md.add(self.completion[cur] >= self.completion[prev])

    def _makespan(self) -> None:
        # SPEC 4.6 (Eq 14): makespan = the latest task end, at least the root bound.
        md = self.model
        md.add_max_equality(self.makespan, self.end)
        md.add(self.makespan >= self.bound)
        md.minimize(self.makespan)

    # ------------------------------------------------- redundant (strengthening)
    def _robot_no_overlap(self) -> None:
        """A robot performs one task at a time (implied by the sequence; helps propagation)."""
        compiled, md = self.compiled, self.model
        for r in self.robots:
            intervals = [
                md.new_optional_fixed_size_interval_var(
                    self.start[j], int(compiled.task_time[j]), self.assign[r, j], f"task[{r},{j}]"
                )
                for j in self.tasks
            ]
            md.add_no_overlap(intervals)

    def _robot_workload(self) -> None:
        """Per-robot totals for the LP relaxation (validity as in ``formulation.bounds``).

        Robot r's last task ends after its tasks, their cheapest possible incoming legs and its
        charging; r charges at least the net drain of its tasks and cheapest incoming legs minus
        e0[r]. ``charged[r, j]`` / ``charging[r, j]`` are task j's amount / duration if r does
        j, else 0.
        """
        compiled, md, variant = self.compiled, self.model, self.variant
        self.robot_charged: dict[tuple[int, int], Any] = {}
        self.robot_charging: dict[tuple[int, int], Any] = {}
        max_dur = min(self._max_charge_time(), self.horizon)
        for r in self.robots:
            cost = compiled.task_time + min_setup(compiled, variant, r)
            busy = sum(int(cost[j]) * self.assign[r, j] for j in self.tasks)
            if not variant.aware or not compiled.n_chargers:
                md.add(self.makespan >= busy)
                continue
            drain = compiled.task_net() + min_setup_drain(compiled, variant, r)
            for j in self.tasks:
                on = self.assign[r, j]
                amt = md.new_int_var(0, self.top, f"charged[{r},{j}]")
                dur = md.new_int_var(0, max_dur, f"charging[{r},{j}]")
                md.add(amt == self.amount[j]).only_enforce_if(on)
                md.add(dur == self.charge_dur[j]).only_enforce_if(on)
                md.add(amt == 0).only_enforce_if(~on)
                md.add(dur == 0).only_enforce_if(~on)
                self.robot_charged[r, j], self.robot_charging[r, j] = amt, dur
            charged = [self.robot_charged[r, j] for j in self.tasks]
            charging = [self.robot_charging[r, j] for j in self.tasks]
            md.add(self.makespan >= busy + sum(charging))
            need = sum(int(drain[j]) * self.assign[r, j] for j in self.tasks)
            md.add(int(compiled.e0[r]) + sum(charged) >= need)
            md.add(int(compiled.charge_rate.max()) * sum(charging) >= sum(charged))

    def _symmetry(self) -> None:
        """Identical robots: the next robot of a class uses task j only if r has a lower one."""
        for group in identical_robot_classes(self.compiled):
            for r, r_next in zip(group, group[1:], strict=False):
                for j in self.tasks:
                    earlier = [self.assign[r, i] for i in range(j)]
                    self.model.add(self.assign[r_next, j] <= sum(earlier))

    # -------------------------------------------------------------- warm start
    def warm_start(self, plan: RoutePlan) -> None:
        """Hint every variable from ``plan`` (canonical robot order, see common)."""
        compiled, md = self.compiled, self.model
        md.clear_hints()
        state = _PlanState(compiled, plan)
        for (r, j), lit in self.assign.items():
            md.add_hint(lit, state.robot[j] == r)
        for j in self.tasks:
            md.add_hint(self.start[j], state.visit[j].start)
        md.add_hint(self.makespan, plan.makespan(compiled))
        for m, var in self.completion.items():
            md.add_hint(var, max(state.end(j) for j in compiled.tasks_of_order(m)))
        if self.variant.sequence == "fixed":
            self._hint_chains(state)
        else:
            self._hint_circuits(plan)
        if self.variant.aware:
            self._hint_detours(state)
        for (r, j), var in getattr(self, "robot_charged", {}).items():
            on = state.robot[j] == r and state.visit[j].charger is not None
            md.add_hint(var, state.visit[j].charge_amount if on else 0)
            md.add_hint(self.robot_charging[r, j], state.charge_dur(j) if on else 0)

    def _hint_circuits(self, plan: RoutePlan) -> None:
        used = set()
        for r, seq in enumerate(plan.robots):
            self.model.add_hint(self.idle[r], not seq)
            nodes = [DEPOT] + [vis.task + 1 for vis in seq] + ([DEPOT] if seq else [])
            used |= {(r, a, b) for a, b in zip(nodes, nodes[1:], strict=False)}
        for key, lit in self.arc.items():
            self.model.add_hint(lit, key in used)

    def _hint_chains(self, state: _PlanState) -> None:
        compiled, md = self.compiled, self.model
        for r in self.robots:
            node, ready, held = self.place[int(compiled.start_node[r])], 0, int(compiled.e0[r])
            for j in self.tasks:
                for chain, value in ((self.node, node), (self.ready, ready), (self.held, held)):
                    if not isinstance(chain[r, j], int):
                        md.add_hint(chain[r, j], value)
                for b_kind in ("time", "net"):
                    table = compiled.leg_time if b_kind == "time" else compiled.leg_net()
                    for b in range(compiled.n_nodes):
                        leg = self.legs.get((b_kind, r, j, b))
                        if leg is not None:
                            md.add_hint(leg, int(table[node, b]))
                if state.robot[j] == r:
                    node, ready = self.place[int(compiled.drop_node[j])], state.end(j)
                    held = state.held_after[j] if self.variant.aware else held

    def _hint_detours(self, state: _PlanState) -> None:
        md = self.model
        for j in self.tasks:
            vis = state.visit[j]
            md.add_hint(self.direct[j], vis.charger is None)
            for c in self.chargers:
                md.add_hint(self.charge[j, c], vis.charger == c)
            detour = vis.charger is not None
            md.add_hint(self.arrival_energy[j], state.arrival[j] if detour else 0)
            md.add_hint(self.amount[j], vis.charge_amount if detour else 0)
            md.add_hint(self.charge_start[j], vis.charge_start if detour else 0)
            md.add_hint(self.charge_dur[j], state.charge_dur(j))
            md.add_hint(self.charge_end[j], vis.charge_start + state.charge_dur(j) if detour else 0)
            md.add_hint(self.energy_in[j], state.energy_in[j])

    # ---------------------------------------------------------------- solution
    def route_plan(self, solver: cp_model.CpSolver) -> RoutePlan:
        """Read the robots' sequences and times from a solved model."""
        robots: list[list[Visit]] = []
        for r in self.robots:
            if self.variant.sequence == "fixed":
                order = [j for j in self.tasks if solver.value(self.assign[r, j])]
            else:
                order = self._circuit_order(solver, r)
            robots.append([self._visit(solver, j) for j in order])
        return RoutePlan(robots)

    def _circuit_order(self, solver: cp_model.CpSolver, r: int) -> list[int]:
        succ = {a: b for (rr, a, b), lit in self.arc.items() if rr == r and solver.value(lit)}
        order, node = [], succ.get(DEPOT, DEPOT) if not solver.value(self.idle[r]) else DEPOT
        while node != DEPOT:
            order.append(node - 1)
            node = succ[node]
        return order

    def _visit(self, solver: cp_model.CpSolver, j: int) -> Visit:
        start = int(solver.value(self.start[j]))
        if not self.variant.aware or solver.value(self.direct[j]):
            return Visit(j, start)
        charger = next(c for c in self.chargers if solver.value(self.charge[j, c]))
        return Visit(
            j,
            start,
            charger,
            int(solver.value(self.charge_start[j])),
            int(solver.value(self.amount[j])),
        )


class _PlanState:
    """A plan's value of every model quantity (robot, times, energies), for the hints."""

    def __init__(self, compiled: CompiledInstance, plan: RoutePlan) -> None:
        self.compiled = compiled
        net = compiled.leg_net()
        self.robot: dict[int, int] = {}
        self.visit: dict[int, Visit] = {}
        self.arrival: dict[int, int] = {}
        self.energy_in: dict[int, int] = {}
        self.held_after: dict[int, int] = {}
        for r, seq in enumerate(plan.robots):
            energy, pos = int(compiled.e0[r]), int(compiled.start_node[r])
            for vis in seq:
                j = vis.task
                self.robot[j], self.visit[j] = r, vis
                if vis.charger is not None:
                    node = int(compiled.charger_node[vis.charger])
                    self.arrival[j] = energy - int(net[pos, node])
                    energy, pos = self.arrival[j] + vis.charge_amount, node
                energy -= int(net[pos, int(compiled.pick_node[j])])
                self.energy_in[j] = energy
                energy -= int(compiled.task_net()[j])
                self.held_after[j], pos = energy, int(compiled.drop_node[j])

    def end(self, j: int) -> int:
        return self.visit[j].start + int(self.compiled.task_time[j])

    def charge_dur(self, j: int) -> int:
        vis = self.visit[j]
        if vis.charger is None:
            return 0
        return self.compiled.charge_time(vis.charger, vis.charge_amount)


# ---------------------------------------------------------------------- solve
class _IncumbentTrace(cp_model.CpSolverSolutionCallback):
    """Writes every improving solution into the solve's :class:`easdst.result.IncumbentLog`
    (seconds since the solve began, makespan). Observing solutions does not change CP-SAT's
    search."""

    def __init__(self, log: IncumbentLog) -> None:
        super().__init__()
        self.log = log

    def on_solution_callback(self) -> None:
        self.log.record(int(round(self.objective_value)))


def _solver(options: SolveOptions, budget: Budget, params: CpsatModelParams) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    prm = solver.parameters
    seconds, work = budget.for_solver(), budget.work
    if seconds is not None:
        prm.max_time_in_seconds = seconds
    if work is not None:  # SPEC 13: deterministic work, bit-identical on any machine
        prm.max_deterministic_time = max(1e-3, work)
    prm.num_workers = max(1, int(options.workers))
    if work is not None and seconds is None and prm.num_workers > 1:
        prm.interleave_search = True  # CP-SAT's deterministic parallel mode (SPEC 13)
    if budget.clock.stop.first_feasible:
        prm.stop_after_first_solution = True
    prm.random_seed = int(options.seed)
    prm.relative_gap_limit = 0.0
    prm.absolute_gap_limit = 0.5  # integer objective: a gap below 1 is a proof
    prm.log_search_progress = bool(options.log)
    _pass_through(prm, params)  # last: the user's word
    return solver


def _outcome(model: CpSatModel, solver: cp_model.CpSolver, status: Any) -> Outcome:
    """The status mapping, in one place: CP-SAT's answer as plain values."""
    name = solver.status_name(status)
    if status == cp_model.MODEL_INVALID:
        raise SolverError(f"invalid CP-SAT model: {model.model.validate()}", field="cpsat")
    if status == cp_model.INFEASIBLE:
        return Outcome(infeasible=True, termination=name)
    value = solver.best_objective_bound
    bound = int(math.ceil(value - 1e-6)) if math.isfinite(value) else None
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return Outcome(bound=bound, termination=name)
    plan = model.route_plan(solver)
    return Outcome(plan, bound, optimal=status == cp_model.OPTIMAL, termination=name)


def _run(
    compiled: CompiledInstance,
    options: SolveOptions,
    fr: Frame,
    budget: Budget,
    log: IncumbentLog,
) -> tuple[Outcome, dict[str, Any]]:
    params = CpsatParams.parse("cpsat", options.params)
    flags = {"symmetry": params.symmetry, "workload": params.workload}
    model = CpSatModel(compiled, options.variant, fr.horizon, fr.bound, **flags, budget=budget)
    if fr.plan is not None:
        model.warm_start(fr.plan)
    budget.check("building the model")
    solver = _solver(options, budget, params)
    status = solver.solve(model.model, _IncumbentTrace(log))
    dtime = solver.response_proto.deterministic_time
    budget.clock.spend(dtime)
    stats: dict[str, Any] = {
        "cp_status": solver.status_name(status),
        "branches": solver.num_branches,
        "deterministic_time": round(dtime, 2),
    }
    if params.given():
        stats["params"] = _applied(params, model, solver)
    outcome = _outcome(model, solver, status)
    if not outcome.optimal and not outcome.infeasible:
        limit = solver.parameters.max_deterministic_time
        if budget.clock.stop.first_feasible and outcome.plan is not None:
            outcome.stopped_by = StopReason.FIRST_FEASIBLE
        else:
            outcome.stopped_by = StopReason.WORK if dtime >= 0.999 * limit else StopReason.TIME
    return outcome, stats


def solve(compiled: CompiledInstance, options: SolveOptions) -> Result:
    """Solve ``compiled`` exactly for ``options.variant`` with CP-SAT (module docstring)."""
    budget = Budget.of(options, DEFAULT_TIME_LIMIT)
    log = IncumbentLog(options.t0)
    variant = options.variant
    fr = frame(compiled, variant, options.warm_start, budget)
    if fr.infeasible:
        result = exact_result(compiled, "cpsat", variant, fr, Outcome(infeasible=True), budget, {})
        result.message = fr.infeasible
        return result
    try:
        outcome, stats = _run(compiled, options, fr, budget, log)
    except OutOfTime as stop:
        outcome = Outcome(termination=f"time limit while {stop.stage}", stopped_by=StopReason.TIME)
        stats = {}
    return exact_result(compiled, "cpsat", variant, fr, outcome, budget, stats, log)
