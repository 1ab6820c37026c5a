"""The time-indexed model of SPEC section 9, built once and handed to CP-SAT or Pyomo.

Each constraint family has its own function with the SPEC 9 / ``notes/distributed.md`` 4.1
number. The builder writes an algebraic :class:`LinearModel` (integer coefficients); the two
back ends in :mod:`formulation.distributed.backends` translate it literally, so CP-SAT and the
MILP optimise the very same model and must report the same optimum.

The same builder makes the **centralised** model (every device free) and a device's **local**
model (one device free, every other subtask fixed at its believed start). In the local model a
fixed subtask downstream of the free device gets a completion variable ``z`` (it completes only
if its inputs do), so the local objective is exactly the part of Φ (:mod:`.plan`) the free
device can change: its marginal contribution.

**Receding horizon.** With ``start_slot = t0`` the model plans slots ``t0..H−1`` from the
device's true ``store`` at the start of ``t0``: a free device's subtasks that started before
``t0`` are *committed* (their draw and occupancy are constants), the others may start only at
``t ≥ t0``. ``reserve`` sets energy aside per slot (overhead still to be spent).

Variables: ``x[k,t]`` binary, k starts in t; ``a[k,t] = Σ_{τ=t−d_k+1..t} x[k,τ]`` (an
expression); ``b[i,t]`` store at the start of slot t; ``s[i,t] ≥ 0`` spilled harvest;
``y[c,t]`` binary, cell c covered in t; ``z[g]`` binary, fixed subtask g completes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from formulation.distributed.instance import SwarmInstance
from formulation.distributed.plan import completed

Row = tuple[dict[int, int], str, int]  # coefficients, sense ("<=", "==", ">="), right-hand side


@dataclass
class LinearModel:
    """A small algebraic model: variables with bounds, linear rows, a linear objective."""

    names: list[str] = field(default_factory=list)
    lb: list[int] = field(default_factory=list)
    ub: list[int] = field(default_factory=list)
    integer: list[bool] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)
    families: dict[str, int] = field(default_factory=dict)
    objective: dict[int, int] = field(default_factory=dict)
    x: dict[tuple[int, int], int] = field(default_factory=dict)
    hint: dict[int, int] = field(default_factory=dict)
    free: frozenset[int] = frozenset()

    def var(self, name: str, lb: int, ub: int, integer: bool = True) -> int:
        self.names.append(name)
        self.lb.append(lb)
        self.ub.append(ub)
        self.integer.append(integer)
        return len(self.names) - 1

    def add(self, family: str, coeffs: dict[int, int], sense: str, rhs: int) -> None:
        self.rows.append((coeffs, sense, rhs))
        self.families[family] = self.families.get(family, 0) + 1


@dataclass
class _Scope:
    inst: SwarmInstance
    free_devices: frozenset[int]
    fixed: Sequence[int | None]
    free: set[int]
    downstream: set[int]
    const_done: list[bool]
    start_slot: int = 0
    committed: frozenset[int] = frozenset()

    def starts(self, k: int) -> range:
        """Start slots of free subtask ``k`` from ``start_slot`` on."""
        sub = self.inst.subtasks[k]
        return range(max(sub.release, self.start_slot), sub.deadline - sub.duration + 2)


def reserve_per_slot(reserve: int | Sequence[int] | None, start_slot: int, slots: int) -> list[int]:
    """Reserve as a per-slot list (an integer is set aside in ``start_slot``)."""
    if reserve is None:
        return [0] * slots
    if isinstance(reserve, int):
        out = [0] * slots
        out[start_slot] = reserve
        return out
    return list(reserve)


def build_model(
    inst: SwarmInstance,
    free_devices: Sequence[int] | None = None,
    fixed: Sequence[int | None] | None = None,
    reserve: Mapping[int, int | Sequence[int]] | None = None,
    hint: Sequence[int | None] | None = None,
    start_slot: int = 0,
    store: Mapping[int, int] | None = None,
    known_done: frozenset[int] = frozenset(),
) -> LinearModel:
    """Build the centralised model (``free_devices=None``) or a local one.

    Parameters
    ----------
    free_devices
        Devices whose starts are decided; ``None`` means all (the centralised reference).
    fixed
        Believed start (or ``None``) of every subtask; used for subtasks of other devices.
    reserve
        Energy set aside per device (communication, observation): an integer in
        ``start_slot``, or one value per slot; default 0.
    hint
        A plan to warm-start from (only its free subtasks are used).
    start_slot
        First slot planned (receding horizon); own subtasks fixed to a start before it are
        committed.
    store
        Store per free device at the start of ``start_slot`` (default ``e0``).
    known_done
        Subtasks known to have completed whatever the beliefs say (a device's own past).
    """
    free_devs = frozenset(range(len(inst.devices)) if free_devices is None else free_devices)
    fixed_plan = list(fixed) if fixed is not None else [None] * len(inst.subtasks)
    own = {k for i in free_devs for k in inst.subtasks_of[i]}
    committed = frozenset(k for k in own if (s := fixed_plan[k]) is not None and s < start_slot)
    free = own - committed
    for k in free:
        fixed_plan[k] = None
    scope = _Scope(
        inst,
        free_devs,
        fixed_plan,
        free,
        _downstream(inst, free),
        [
            d or (k in known_done and fixed_plan[k] is not None)
            for k, d in enumerate(completed(inst, fixed_plan))
        ],
        start_slot,
        committed,
    )
    m = LinearModel(free=frozenset(free))
    _start_variables(m, scope)
    _at_most_once(m, scope)
    _one_at_a_time(m, scope)
    _battery_balance(m, scope, reserve or {}, store or {})
    z = _fixed_completion(m, scope)
    _precedence_with_lag(m, scope, z)
    _coverage(m, scope, z)
    _utility(m, scope, z)
    if hint is not None:
        for k in free:
            for t in scope.starts(k):
                m.hint[m.x[k, t]] = int(hint[k] == t)
    return m


def _downstream(inst: SwarmInstance, free: set[int]) -> set[int]:
    """Non-free subtasks reachable from a free one along dependency edges."""
    seen: set[int] = set()
    stack = list(free)
    while stack:
        for e in inst.successors[stack.pop()]:
            if e.after not in free and e.after not in seen:
                seen.add(e.after)
                stack.append(e.after)
    return seen


def _active(m: LinearModel, inst: SwarmInstance, k: int, t: int) -> dict[int, int]:
    """``a[k,t]`` as coefficients over ``x``."""
    d = inst.subtasks[k].duration
    return {m.x[k, tau]: 1 for tau in range(t - d + 1, t + 1) if (k, tau) in m.x}


def _started_by(m: LinearModel, k: int, t: int, starts: range) -> dict[int, int]:
    """``Σ_{τ ≤ t} x[k,τ]``."""
    return {m.x[k, tau]: 1 for tau in starts if tau <= t}


def _start_variables(m: LinearModel, sc: _Scope) -> None:
    """``x[k,t]`` for each free subtask and each start slot of its window (constraint 1)."""
    for k in sorted(sc.free):
        for t in sc.starts(k):
            m.x[k, t] = m.var(f"x[{k},{t}]", 0, 1)


def _at_most_once(m: LinearModel, sc: _Scope) -> None:
    """Constraint 1: ``Σ_t x[k,t] ≤ 1``."""
    for k in sorted(sc.free):
        if sc.starts(k):
            m.add("at_most_once", {m.x[k, t]: 1 for t in sc.starts(k)}, "<=", 1)


def _committed_draw(sc: _Scope, i: int, t: int) -> tuple[int, int]:
    """(subtasks, energy) of device ``i``'s committed subtasks active in slot ``t``."""
    busy = energy = 0
    for k in sc.inst.subtasks_of[i]:
        s = sc.fixed[k]
        if k in sc.committed and s is not None and s <= t < s + sc.inst.subtasks[k].duration:
            busy += 1
            energy += sc.inst.subtasks[k].energy
    return busy, energy


def _one_at_a_time(m: LinearModel, sc: _Scope) -> None:
    """Constraint 3: ``Σ_{k∈K_i} a[k,t] ≤ 1`` (one MCU / radio per device)."""
    for i in sorted(sc.free_devices):
        for t in range(sc.start_slot, sc.inst.slots):
            coeffs: dict[int, int] = {}
            for k in sc.inst.subtasks_of[i]:
                coeffs.update(_active(m, sc.inst, k, t))
            busy, _ = _committed_draw(sc, i, t)
            if len(coeffs) > 1 or (busy and coeffs):
                m.add("one_at_a_time", coeffs, "<=", max(0, 1 - busy))


def _battery_balance(
    m: LinearModel,
    sc: _Scope,
    reserve: Mapping[int, int | Sequence[int]],
    store: Mapping[int, int],
) -> None:
    """Constraint 2 with brown-out bounds (``instance`` module docstring).

    ``b[i,t] − r[i,t] − draw[i,t] ≥ e_min``,
    ``b[i,t+1] = b[i,t] − r[i,t] − draw[i,t] + h[i,t] − s[i,t] ≤ e_max``,
    ``draw[i,t] = idle_i + Σ_k e_k a[k,t]`` (committed subtasks as constants),
    ``b[i,t0] = store_i``, r the reserve per slot, h the derated forecast.
    """
    inst, t0 = sc.inst, sc.start_slot
    for i in sorted(sc.free_devices):
        dev = inst.devices[i]
        h = inst.planning_harvest(i)
        r = reserve_per_slot(reserve.get(i), t0, inst.slots)
        b = {
            t: m.var(f"b[{i},{t}]", dev.e_min, dev.e_max, False) for t in range(t0, inst.slots + 1)
        }
        m.add("battery_start", {b[t0]: 1}, "==", store.get(i, dev.e0))
        for t in range(t0, inst.slots):
            draw: dict[int, int] = {}
            for k in inst.subtasks_of[i]:
                e = inst.subtasks[k].energy
                for v in _active(m, inst, k, t):
                    draw[v] = e
            fixed_draw = dev.idle + r[t] + _committed_draw(sc, i, t)[1]
            # b[t] − Σ e·a ≥ e_min + idle + reserve + committed draw
            m.add(
                "no_brown_out",
                {b[t]: 1, **{v: -c for v, c in draw.items()}},
                ">=",
                dev.e_min + fixed_draw,
            )
            spill = m.var(f"s[{i},{t}]", 0, max(h[t], 0), False)
            # b[t+1] − b[t] + Σ e·a + s = h − idle − reserve − committed draw
            row = {b[t + 1]: 1, b[t]: -1, spill: 1, **draw}
            m.add("battery_balance", row, "==", h[t] - fixed_draw)


def _fixed_completion(m: LinearModel, sc: _Scope) -> dict[int, int]:
    """``z[g]`` for believed-running subtasks downstream of a free one (marginal utility)."""
    return {g: m.var(f"z[{g}]", 0, 1) for g in sorted(sc.downstream) if sc.fixed[g] is not None}


def _precedence_with_lag(m: LinearModel, sc: _Scope, z: dict[int, int]) -> None:
    """Constraint 4: ``Σ_{τ≤t} x[k',τ] ≤ Σ_{τ≤t−d_k−L} x[k,τ]`` for every edge ``k → k'``.

    A fixed predecessor contributes its believed start (and completion); a fixed successor
    ``g`` gets ``z[g] ≤ [its input completes in time]`` instead of a hard row.
    """
    inst = sc.inst
    for e in inst.edges:
        p, k, lag = e.before, e.after, e.lag
        d_p = inst.subtasks[p].duration
        if k in sc.free:
            starts = sc.starts(k)
            for t in starts:
                lhs = _started_by(m, k, t, starts)
                rhs = _input_ready(m, sc, z, p, t - d_p - lag)
                m.add("precedence", {**lhs, **{v: -c for v, c in rhs[0].items()}}, "<=", rhs[1])
        elif k in z:
            s_k = sc.fixed[k]
            assert s_k is not None
            ready, const = _input_ready(m, sc, z, p, s_k - d_p - lag)
            m.add("fixed_precedence", {z[k]: 1, **{v: -c for v, c in ready.items()}}, "<=", const)


def _input_ready(
    m: LinearModel, sc: _Scope, z: dict[int, int], p: int, latest_start: int
) -> tuple[dict[int, int], int]:
    """``[p completed and started by latest_start]`` as (coefficients, constant)."""
    if p in sc.free:
        return _started_by(m, p, latest_start, sc.starts(p)), 0
    s_p = sc.fixed[p]
    if s_p is None or s_p > latest_start:
        return {}, 0
    if p in z:
        return {z[p]: 1}, 0
    return {}, int(sc.const_done[p])


def _coverage(m: LinearModel, sc: _Scope, z: dict[int, int]) -> None:
    """Constraint 5: ``y[c,t] ≤ Σ_{k∈S_c} a[k,t]`` over cells a free sensing subtask serves.

    A fixed sensor counts through ``z`` or its constant completion; a slot that a fixed,
    completed sensor already covers is constant and gets no ``y``.
    """
    inst = sc.inst
    for cell in inst.cells:
        if not any(k in sc.free or k in z for k in cell.sensors):
            continue
        for t in range(inst.slots):
            if cell.weight[t] == 0:
                continue
            cover: dict[int, int] = {}
            const = False
            for k in cell.sensors:
                if k in sc.free:
                    cover.update(_active(m, inst, k, t))
                    continue
                s = sc.fixed[k]
                if s is not None and s <= t < s + inst.subtasks[k].duration:
                    if k in z:
                        cover[z[k]] = 1
                    elif sc.const_done[k]:
                        const = True
            if const or not cover:
                continue
            y = m.var(f"y[{cell.id},{t}]", 0, 1)
            m.add("coverage", {y: 1, **{v: -1 for v in cover}}, "<=", 0)
            m.objective[y] = m.objective.get(y, 0) + cell.weight[t]


def _utility(m: LinearModel, sc: _Scope, z: dict[int, int]) -> None:
    """Objective, second term: ``Σ_k u_k Σ_t x[k,t]`` plus ``u_g z[g]`` for fixed successors."""
    inst = sc.inst
    for k in sorted(sc.free):
        u = inst.subtasks[k].utility
        if u:
            for t in sc.starts(k):
                m.objective[m.x[k, t]] = m.objective.get(m.x[k, t], 0) + u
    for g, v in z.items():
        if inst.subtasks[g].utility:
            m.objective[v] = m.objective.get(v, 0) + inst.subtasks[g].utility


def plan_from_values(m: LinearModel, values: Sequence[float], base: Sequence[int | None]) -> list:
    """Read starts of the free subtasks from solver ``values`` onto a copy of ``base``."""
    plan = list(base)
    for k in m.free:
        plan[k] = None
    for (k, t), v in m.x.items():
        if values[v] > 0.5:
            plan[k] = t
    return plan
