"""The per-device instance of SPEC section 9 (``notes/distributed.md`` section 4.1).

A :class:`SwarmInstance` is one immutable object with integer data only: slots
``t = 0..H-1`` and energy in integer units (draw per slot, harvest per slot, storage), so that
the MILP and CP-SAT optima are the same integer. The generator uses units of a tenth of a
sensing slot's base draw (``generator.UNIT``), fine enough that derating a forecast by a few
percent is not rounded away.

Decisions
---------
- **Battery within a slot.** A slot draws ``idle + Σ energy·active`` *before* its harvest
  arrives, and the store must stay ≥ ``e_min`` after the draw; then harvest is added and
  anything above ``e_max`` spills. This is the conservative reading of "no brown-out": the store
  never dips below its bound even if the harvest comes at the end of the slot.
- **Forecast error.** ``harvest[i][t]`` is the true harvest, ``forecast[i][t]`` what planners
  see, and ``forecast_error`` (a relative bound, ``|forecast − true| ≤ error·true``) is part of
  the data. Planners use the derated forecast ``floor(forecast / (1 + error)) ≤ true``, so a
  plan that is feasible for them can never brown out when the true harvest arrives.
- **Completion.** A subtask is *completed* when it runs and each predecessor was completed and
  finished at least ``lag`` slots before it starts. Only completed subtasks earn utility, and
  only completed sensing subtasks cover cells (SPEC 9: coverage counts what ran).
- **Locality.** The algorithm's gains are exact when every coupling (a shared cell, an edge)
  joins neighbours: :func:`validate_instance` checks that, and that devices serving one cell are
  pairwise neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from easdst.errors import InstanceError

KINDS = ("sense", "infer", "transmit")


@dataclass(frozen=True)
class Device:
    """One harvesting device (robot or sensor node).

    Parameters
    ----------
    id
        Index of the device, ``0..N-1``.
    e_min, e_max
        Storage bounds in energy units; the store must stay within them in every slot.
    e0
        Initial store at the start of slot 0.
    idle
        Draw per slot when no subtask runs (and in addition to a running subtask's draw).
    harvest
        True harvest per slot (units), length ``H``.
    forecast
        Harvest forecast per slot the planners see, length ``H``.
    position
        ``(x, y)`` in the unit square (scaled to metres by :attr:`Radio.area_m`); radio
        distances and the sensing range are measured from it.
    obs_energy
        Energy units charged per observation of one neighbour (the sensing method).
    """

    id: int
    e_min: int
    e_max: int
    e0: int
    idle: int
    harvest: tuple[int, ...]
    forecast: tuple[int, ...]
    position: tuple[float, float] = (0.0, 0.0)
    obs_energy: int = 1


@dataclass(frozen=True)
class Radio:
    """First-order radio energy model (Heinzelman et al.; the study's code, issue 17).

    ``E_tx(b, d) = e_elec · b + e_amp · b · d²`` and ``E_rx(b) = e_elec · b`` for ``b`` bits over
    ``d`` metres. Every frame carries ``header_bytes`` on top of its payload and is answered by
    an acknowledgement of ``ack_bytes`` (both counted in ``b``).

    Parameters
    ----------
    e_elec_nj
        Electronics energy per bit, nJ (50).
    e_amp_pj
        Amplifier energy per bit and square metre, pJ (100).
    header_bytes
        Bytes added to every frame: IEEE 802.15.4 PHY (6) plus MAC header and FCS (11).
    ack_bytes
        Size of an acknowledgement frame including its PHY header (802.15.4: 11).
    area_m
        Side of the unit square in metres (positions are scaled by it).
    unit_mj
        Millijoules per energy unit of the instance (charges are rounded up to whole units).
    """

    e_elec_nj: float = 50.0
    e_amp_pj: float = 100.0
    header_bytes: int = 17
    ack_bytes: int = 11
    area_m: float = 100.0
    unit_mj: float = 1.0


@dataclass(frozen=True)
class Subtask:
    """An atomic subtask (sense, infer or transmit) of one device.

    Parameters
    ----------
    id
        Global index of the subtask, ``0..K-1``.
    device
        Owner device.
    kind
        ``"sense"``, ``"infer"`` or ``"transmit"``.
    duration
        Slots it runs once started (≥ 1).
    energy
        Units drawn per active slot.
    release, deadline
        It may start at ``t ≥ release`` and must end by ``deadline``: ``start + duration − 1 ≤
        deadline``.
    utility
        Integer utility earned when it completes (usually only on a chain's last subtask).
    """

    id: int
    device: int
    kind: str
    duration: int
    energy: int
    release: int
    deadline: int
    utility: int = 0

    def starts(self) -> range:
        """Slots in which this subtask may start."""
        return range(self.release, self.deadline - self.duration + 2)


@dataclass(frozen=True)
class Edge:
    """Dependency ``before → after``: ``after`` may start only ``lag`` slots after ``before`` ends."""

    before: int
    after: int
    lag: int = 0


@dataclass(frozen=True)
class Cell:
    """A coverage cell: covered in slot ``t`` when one of its serving sensing subtasks is active.

    Parameters
    ----------
    id
        Index of the cell.
    sensors
        Sensing subtasks that serve it.
    weight
        Integer weight per slot, length ``H``.
    """

    id: int
    sensors: tuple[int, ...]
    weight: tuple[int, ...]


@dataclass(frozen=True)
class SwarmInstance:
    """All data of one distributed scheduling instance (SPEC section 9).

    Parameters
    ----------
    slots
        Horizon ``H`` in slots.
    devices, subtasks, edges, cells
        The data; ids equal list positions.
    neighbours
        Undirected neighbourhood graph as pairs ``(i, j)`` with ``i < j``.
    forecast_error
        Relative bound on the forecast error (see the module docstring).
    radio
        The radio energy model every device uses.
    name
        Free-form label.
    """

    slots: int
    devices: tuple[Device, ...]
    subtasks: tuple[Subtask, ...]
    edges: tuple[Edge, ...] = ()
    cells: tuple[Cell, ...] = ()
    neighbours: tuple[tuple[int, int], ...] = ()
    forecast_error: float = 0.0
    radio: Radio = Radio()
    name: str = "swarm"
    meta: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        validate_instance(self)

    @cached_property
    def neighbour_sets(self) -> tuple[frozenset[int], ...]:
        """``N(i)`` for every device."""
        sets: list[set[int]] = [set() for _ in self.devices]
        for i, j in self.neighbours:
            sets[i].add(j)
            sets[j].add(i)
        return tuple(frozenset(s) for s in sets)

    @cached_property
    def coupled_sets(self) -> tuple[frozenset[int], ...]:
        """Coupled neighbours of every device: those sharing a cell or an edge with it.

        Only these can change a device's part of Φ, so they are the only devices worth
        talking to or observing (issue 17: nobody pays to learn about an uncoupled neighbour).
        """
        sets: list[set[int]] = [set() for _ in self.devices]
        for i, j in self.coupled_pairs():
            sets[i].add(j)
            sets[j].add(i)
        return tuple(frozenset(s) for s in sets)

    def distance_m(self, i: int, j: int) -> float:
        """Distance between devices ``i`` and ``j`` in metres (positions × ``radio.area_m``)."""
        (xi, yi), (xj, yj) = self.devices[i].position, self.devices[j].position
        return self.radio.area_m * ((xi - xj) ** 2 + (yi - yj) ** 2) ** 0.5

    @cached_property
    def subtasks_of(self) -> tuple[tuple[int, ...], ...]:
        """Subtask ids of every device."""
        own: list[list[int]] = [[] for _ in self.devices]
        for k in self.subtasks:
            own[k.device].append(k.id)
        return tuple(tuple(ks) for ks in own)

    @cached_property
    def predecessors(self) -> tuple[tuple[Edge, ...], ...]:
        """Incoming edges of every subtask."""
        preds: list[list[Edge]] = [[] for _ in self.subtasks]
        for e in self.edges:
            preds[e.after].append(e)
        return tuple(tuple(p) for p in preds)

    @cached_property
    def successors(self) -> tuple[tuple[Edge, ...], ...]:
        """Outgoing edges of every subtask."""
        succ: list[list[Edge]] = [[] for _ in self.subtasks]
        for e in self.edges:
            succ[e.before].append(e)
        return tuple(tuple(s) for s in succ)

    @cached_property
    def cells_of(self) -> tuple[tuple[int, ...], ...]:
        """Cells each subtask serves."""
        served: list[list[int]] = [[] for _ in self.subtasks]
        for c in self.cells:
            for k in c.sensors:
                served[k].append(c.id)
        return tuple(tuple(s) for s in served)

    @cached_property
    def topological_order(self) -> tuple[int, ...]:
        """Subtasks ordered so that every edge points forward."""
        indeg = [len(p) for p in self.predecessors]
        ready = [k for k, d in enumerate(indeg) if d == 0]
        order: list[int] = []
        while ready:
            k = ready.pop()
            order.append(k)
            for e in self.successors[k]:
                indeg[e.after] -= 1
                if indeg[e.after] == 0:
                    ready.append(e.after)
        return tuple(order)

    def planning_harvest(self, device: int) -> tuple[int, ...]:
        """Derated forecast ``floor(forecast / (1 + forecast_error))`` that planners use."""
        return self._planning[device]

    @cached_property
    def _planning(self) -> tuple[tuple[int, ...], ...]:
        return tuple(derate(d.forecast, self.forecast_error) for d in self.devices)

    def coupled_pairs(self) -> set[tuple[int, int]]:
        """Device pairs joined by an edge or a shared cell (each as ``(min, max)``)."""
        pairs: set[tuple[int, int]] = set()
        for e in self.edges:
            a, b = self.subtasks[e.before].device, self.subtasks[e.after].device
            if a != b:
                pairs.add((min(a, b), max(a, b)))
        for c in self.cells:
            devs = sorted({self.subtasks[k].device for k in c.sensors})
            for x in range(len(devs)):
                for y in range(x + 1, len(devs)):
                    pairs.add((devs[x], devs[y]))
        return pairs


def derate(forecast: tuple[int, ...], error: float) -> tuple[int, ...]:
    """``floor(forecast / (1 + error))`` per slot, in integer arithmetic."""
    if error == 0:
        return tuple(forecast)
    # A rational bound, so rounding can never exceed the true harvest.
    num, den = _as_fraction(1.0 + error)
    return tuple((v * den) // num for v in forecast)


def idle_minimum(e0: int, e_max: int, idle: int, harvest: tuple[int, ...]) -> int:
    """Lowest store after a slot's draw when the device stays idle all horizon."""
    b, lowest = e0, e0
    for h in harvest:
        b -= idle
        lowest = min(lowest, b)
        b = min(e_max, b + h)
    return lowest


def _as_fraction(value: float) -> tuple[int, int]:
    from fractions import Fraction

    frac = Fraction(value).limit_denominator(10_000)
    return frac.numerator, frac.denominator


def _fail(field_path: str, message: str, fix: str) -> None:
    raise InstanceError(message, field=field_path, fix=fix)


def validate_instance(inst: SwarmInstance) -> None:
    """Check consistency; raise :class:`InstanceError` naming the field path and the fix."""
    H = inst.slots
    if H < 1:
        _fail("slots", f"horizon must be ≥ 1 slot, got {H}", "set slots to a positive integer")
    for i, d in enumerate(inst.devices):
        _validate_device(i, d, H)
    for k, s in enumerate(inst.subtasks):
        _validate_subtask(k, s, inst)
    for n, e in enumerate(inst.edges):
        for end in ("before", "after"):
            if not 0 <= getattr(e, end) < len(inst.subtasks):
                _fail(f"edges[{n}].{end}", "unknown subtask", "use a subtask id")
        if e.lag < 0 or e.before == e.after:
            _fail(f"edges[{n}]", "lag must be ≥ 0 and an edge joins two subtasks", "fix the edge")
    if len(inst.topological_order) != len(inst.subtasks):
        _fail("edges", "dependency edges contain a cycle", "remove an edge of the cycle")
    for c, cell in enumerate(inst.cells):
        _validate_cell(c, cell, inst)
    for n, (i, j) in enumerate(inst.neighbours):
        if not (0 <= i < j < len(inst.devices)):
            _fail(f"neighbours[{n}]", f"pair ({i}, {j}) is not i < j of known devices", "fix it")
    if not 0 <= inst.forecast_error < 10:
        _fail("forecast_error", "must be in [0, 10)", "give a relative bound such as 0.1")
    _validate_idle_survival(inst)
    _validate_radio(inst.radio)
    known = set(inst.neighbours)
    missing = sorted(inst.coupled_pairs() - known)
    if missing:
        _fail(
            "neighbours",
            f"devices {missing[0]} share a cell or an edge but are not neighbours",
            "add every coupled pair to neighbours",
        )


def _validate_device(i: int, d: Device, H: int) -> None:
    path = f"devices[{i}]"
    if d.id != i:
        _fail(f"{path}.id", f"id {d.id} differs from its position {i}", "number devices 0..N-1")
    if not (0 <= d.e_min <= d.e0 <= d.e_max):
        _fail(path, "needs 0 ≤ e_min ≤ e0 ≤ e_max", "fix the storage bounds or initial level")
    if d.idle < 0 or d.obs_energy < 0:
        _fail(path, "idle and obs_energy must be ≥ 0", "use integers ≥ 0")
    for name in ("harvest", "forecast"):
        series = getattr(d, name)
        if len(series) != H or any(v < 0 for v in series):
            _fail(f"{path}.{name}", f"needs {H} values ≥ 0, got {len(series)}", "one per slot")


def _validate_subtask(k: int, s: Subtask, inst: SwarmInstance) -> None:
    path = f"subtasks[{k}]"
    if s.id != k:
        _fail(f"{path}.id", f"id {s.id} differs from its position {k}", "number subtasks 0..K-1")
    if not 0 <= s.device < len(inst.devices):
        _fail(f"{path}.device", f"unknown device {s.device}", "use a device id")
    if s.kind not in KINDS:
        _fail(f"{path}.kind", f"unknown kind {s.kind!r}", f"use one of {', '.join(KINDS)}")
    if s.duration < 1 or s.energy < 0 or s.utility < 0:
        _fail(path, "duration ≥ 1, energy ≥ 0 and utility ≥ 0 are needed", "fix the values")
    if not (s.release >= 0 and s.release + s.duration - 1 <= s.deadline < inst.slots):
        _fail(
            f"{path}.deadline",
            f"window [{s.release}, {s.deadline}] cannot hold {s.duration} slots within H",
            "widen the window or shorten the subtask",
        )


def _validate_cell(c: int, cell: Cell, inst: SwarmInstance) -> None:
    path = f"cells[{c}]"
    if cell.id != c:
        _fail(f"{path}.id", f"id {cell.id} differs from its position {c}", "number cells 0..C-1")
    if len(cell.weight) != inst.slots or any(w < 0 for w in cell.weight):
        _fail(f"{path}.weight", f"needs {inst.slots} weights ≥ 0", "one integer per slot")
    for n, k in enumerate(cell.sensors):
        if not 0 <= k < len(inst.subtasks) or inst.subtasks[k].kind != "sense":
            _fail(f"{path}.sensors[{n}]", f"{k} is not a sensing subtask", "list sense subtasks")


def _validate_radio(radio: Radio) -> None:
    values = (radio.e_elec_nj, radio.e_amp_pj, radio.header_bytes, radio.ack_bytes)
    if min(values) < 0 or radio.area_m <= 0 or radio.unit_mj <= 0:
        _fail("radio", "energies and sizes must be ≥ 0, area_m and unit_mj > 0", "fix the radio")


def _validate_idle_survival(inst: SwarmInstance) -> None:
    """Every device must survive the horizon while idle under the derated forecast."""
    for i, dev in enumerate(inst.devices):
        lowest = idle_minimum(dev.e0, dev.e_max, dev.idle, inst.planning_harvest(i))
        if lowest < dev.e_min:
            _fail(
                f"devices[{i}].e0",
                f"the device browns out even when idle (store falls to {lowest} < e_min)",
                "raise e0 or e_max, or lower idle",
            )
