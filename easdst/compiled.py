"""The compiled instance: the one truth every solver, the decoder and the verifier read.

SPEC section 2. Integer arrays in deciseconds (ds) and millijoules (mJ), computed once from the
physical instance (:mod:`easdst.compile`) and rounded once. Nothing downstream recomputes physics.

Conventions fixed here (and relied on by every solver):

* **Tasks are numbered in global order** (order, then task id of the instance file), so
  ``sequence=fixed`` means "a robot performs its tasks in increasing compiled index".
  ``task_id[o]`` keeps the id of the instance file.
* Energy bookkeeping is exact and unclamped: a travel leg a->b changes the battery by
  ``- leg_energy[a, b] + leg_harvest[a, b]``, a task by ``- task_energy[o] + task_harvest[o]``.
  Compilation guarantees ``harvest <= energy`` on every leg and task (net drain >= 0), so the
  battery can never rise above ``e_max`` except by charging. Waiting and charging robots harvest
  nothing and drain nothing (SPEC: 26 uW sleep mode, counted as zero).
* Charging at charger c from e to e' takes ``ceil((e' - e) / charge_rate[c])`` ds.
* ``reserve[o]`` is the net energy to reach the nearest charger from task o's drop node
  (Eq 16): ``min_c leg_energy[drop, charger_c] - leg_harvest[drop, charger_c]``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from easdst.errors import InstanceError

NODE_KINDS = ("start", "pick", "drop", "charger")

_INT_ARRAYS_2D = ("leg_time", "leg_energy", "leg_harvest")
_INT_ARRAYS_1D = (
    "start_node",
    "pick_node",
    "drop_node",
    "charger_node",
    "task_time",
    "task_energy",
    "task_harvest",
    "reserve",
    "charge_rate",
    "capacity",
    "e_max",
    "e0",
    "order_of",
    "deadline",
    "task_id",
)


@dataclass(frozen=True, eq=False)
class CompiledInstance:
    """Integer data of one EASDST instance (SPEC section 2).

    Parameters
    ----------
    name
        Instance name (from the file).
    nodes
        One dict per node: ``{"kind": "start"|"pick"|"drop"|"charger", "x": m, "y": m, "ref": id}``.
    start_node, pick_node, drop_node, charger_node
        Node index of each robot's start, each task's pick and drop point, each charger.
    leg_time, leg_energy, leg_harvest
        ``[n_nodes, n_nodes]``: driving empty from node a to node b, in ds, mJ consumed, mJ
        harvested along the path (Eq 29-31).
    task_time, task_energy, task_harvest
        Per task: T_pick + loaded drive pick->drop + T_drop, with the payload in the power model.
    reserve
        Per task: net energy from its drop node to the nearest charger (Eq 16).
    charge_rate, capacity
        Per charger: mJ per ds, and how many robots it serves at once.
    e_max, e0
        Per robot: battery capacity and initial energy, mJ.
    order_of, deadline
        Order of each task; deadline of each order in ds.
    ordered_orders
        Whether orders must complete in sequence (Eq 17).
    task_id
        Id of each compiled task in the instance file.
    """

    name: str
    nodes: tuple[dict[str, Any], ...]
    start_node: np.ndarray
    pick_node: np.ndarray
    drop_node: np.ndarray
    charger_node: np.ndarray
    leg_time: np.ndarray
    leg_energy: np.ndarray
    leg_harvest: np.ndarray
    task_time: np.ndarray
    task_energy: np.ndarray
    task_harvest: np.ndarray
    reserve: np.ndarray
    charge_rate: np.ndarray
    capacity: np.ndarray
    e_max: np.ndarray
    e0: np.ndarray
    order_of: np.ndarray
    deadline: np.ndarray
    ordered_orders: bool = True
    task_id: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        for key in _INT_ARRAYS_2D + _INT_ARRAYS_1D:
            value = getattr(self, key)
            if key == "task_id" and len(value) == 0:
                value = np.arange(len(self.pick_node))
            arr = np.ascontiguousarray(np.asarray(value, dtype=np.int64))
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "nodes", tuple(dict(n) for n in self.nodes))
        self._validate()

    # ------------------------------------------------------------------ sizes
    @property
    def n_robots(self) -> int:
        return int(len(self.start_node))

    @property
    def n_tasks(self) -> int:
        return int(len(self.pick_node))

    @property
    def n_orders(self) -> int:
        return int(len(self.deadline))

    @property
    def n_chargers(self) -> int:
        return int(len(self.charger_node))

    @property
    def n_nodes(self) -> int:
        return int(self.leg_time.shape[0])

    # ------------------------------------------------------------- derived
    def leg_net(self) -> np.ndarray:
        """Net energy drained on each empty leg (mJ, >= 0); computed once, read-only."""
        return self._derived("leg_net", lambda: self.leg_energy - self.leg_harvest)

    def task_net(self) -> np.ndarray:
        """Net energy drained by each task (mJ, >= 0); computed once, read-only."""
        return self._derived("task_net", lambda: self.task_energy - self.task_harvest)

    def _derived(self, key: str, make: Any) -> np.ndarray:
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            arr = np.ascontiguousarray(make(), dtype=np.int64)
            arr.setflags(write=False)
            cache[key] = arr
        return cache[key]

    def charge_time(self, charger: int, amount: int) -> int:
        """Deciseconds to charge ``amount`` mJ at ``charger`` (SPEC section 2)."""
        if amount <= 0:
            return 0
        rate = int(self.charge_rate[charger])
        return -(-int(amount) // rate)

    def tasks_of_order(self, order: int) -> np.ndarray:
        return np.flatnonzero(self.order_of == order)

    def horizon(self) -> int:
        """A safe upper bound on any event time of a sensible schedule (for big-M and domains).

        Every task done by one robot with a full charge before each task, sequentially.
        """
        n = self.n_tasks
        if n == 0:
            return 1
        max_leg = int(self.leg_time.max())
        full = int(self.e_max.max())
        max_charge = (
            max(self.charge_time(c, full) for c in range(self.n_chargers)) if self.n_chargers else 0
        )
        per_task = 3 * max_leg + int(self.task_time.max()) + max_charge
        return int(n * per_task + max(int(self.deadline.max(initial=0)), 0) + 1)

    def digest(self) -> str:
        """A stable hash of the compiled data (identifies the instance in result stores)."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    # ------------------------------------------------------------ checking
    def _validate(self) -> None:
        n = self.leg_time.shape[0]
        r, m = self.n_robots, self.n_tasks
        problems: list[str] = []
        for key in _INT_ARRAYS_2D:
            if getattr(self, key).shape != (n, n):
                problems.append(f"{key} must be {n}x{n}")
        for key in (
            "pick_node",
            "drop_node",
            "task_time",
            "task_energy",
            "task_harvest",
            "reserve",
            "order_of",
            "task_id",
        ):
            if len(getattr(self, key)) != m:
                problems.append(f"{key} must have one entry per task ({m})")
        for key in ("e_max", "e0"):
            if len(getattr(self, key)) != r:
                problems.append(f"{key} must have one entry per robot ({r})")
        if len(self.charge_rate) != self.n_chargers or len(self.capacity) != self.n_chargers:
            problems.append("charge_rate and capacity need one entry per charger")
        if len(self.nodes) != n:
            problems.append(f"nodes must list {n} nodes")
        if problems:
            raise InstanceError("; ".join(problems), field="compiled")
        for key in _INT_ARRAYS_2D + ("task_time", "task_energy", "task_harvest", "reserve"):
            if (getattr(self, key) < 0).any():
                raise InstanceError(f"{key} has negative entries", field=f"compiled.{key}")
        if (self.leg_harvest > self.leg_energy).any() or (
            self.task_harvest > self.task_energy
        ).any():
            raise InstanceError(
                "harvest exceeds consumption on some leg or task; the EASDST model assumes a "
                "net drain >= 0 while driving",
                field="compiled.leg_harvest",
                fix="lower lighting.scale",
            )
        if (self.charge_rate <= 0).any() or (self.capacity < 1).any():
            raise InstanceError(
                "charge_rate and capacity must be positive", field="compiled.chargers"
            )
        if ((self.e0 < 0) | (self.e0 > self.e_max)).any():
            raise InstanceError("e0 must lie in [0, e_max]", field="compiled.e0")
        if m and ((self.order_of < 0).any() or (self.order_of >= self.n_orders).any()):
            raise InstanceError(
                "order_of names an order that does not exist", field="compiled.order_of"
            )
        if m and (np.diff(self.order_of) < 0).any():
            raise InstanceError(
                "tasks must be numbered in global order (order, then id)", field="compiled.order_of"
            )
        for idx_key in ("start_node", "pick_node", "drop_node", "charger_node"):
            arr = getattr(self, idx_key)
            if len(arr) and (arr.min() < 0 or arr.max() >= n):
                raise InstanceError(f"{idx_key} out of range", field=f"compiled.{idx_key}")

    # ------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "units": {"time": "ds", "energy": "mJ"},
            "n_robots": self.n_robots,
            "n_tasks": self.n_tasks,
            "n_orders": self.n_orders,
            "n_chargers": self.n_chargers,
            "ordered_orders": bool(self.ordered_orders),
            "nodes": [dict(n) for n in self.nodes],
        }
        for key in _INT_ARRAYS_1D + _INT_ARRAYS_2D:
            out[key] = getattr(self, key).tolist()
        return out

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent, sort_keys=False)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CompiledInstance:
        kwargs = {k: data[k] for k in _INT_ARRAYS_1D + _INT_ARRAYS_2D if k in data}
        return cls(
            name=data.get("name", "compiled"),
            nodes=tuple(data["nodes"]),
            ordered_orders=bool(data.get("ordered_orders", True)),
            **kwargs,
        )

    def replace(self, **changes: Any) -> CompiledInstance:
        data = {
            k: getattr(self, k)
            for k in ("name", "nodes", "ordered_orders") + _INT_ARRAYS_1D + _INT_ARRAYS_2D
        }
        data.update(changes)
        return CompiledInstance(**data)


def synthetic(
    seed: int = 0,
    robots: int = 2,
    tasks: int = 5,
    orders: int = 2,
    chargers: int = 1,
    capacity: int = 1,
    battery: float = 1.0,
    deadline_slack: float = 4.0,
    ordered_orders: bool = True,
    harvest: bool = True,
) -> CompiledInstance:
    """A random compiled instance drawn directly in integer units, for tests and property checks.

    Nodes are random points in a 100 x 100 (dm) square; times are Manhattan distances, energies
    proportional to times. ``battery`` scales e_max relative to the energy of all tasks, so small
    values force charging. This bypasses the physics on purpose: it exercises the decoder, the
    verifier and the exact models on instances the warehouse generator would rarely produce.
    """
    rng = np.random.default_rng(seed)
    n_nodes = robots + 2 * tasks + chargers
    xy = rng.integers(0, 100, size=(n_nodes, 2))
    dist = np.abs(xy[:, None, :] - xy[None, :, :]).sum(axis=2)
    leg_time = dist * 2 + (dist > 0) * 3
    leg_energy = leg_time * 7
    leg_harvest = (leg_time * (1 if harvest else 0)) // 2
    start_node = np.arange(robots)
    pick_node = robots + 2 * np.arange(tasks)
    drop_node = pick_node + 1
    charger_node = robots + 2 * tasks + np.arange(chargers)
    task_time = leg_time[pick_node, drop_node] + 10
    task_energy = task_time * 9
    task_harvest = (task_time * (1 if harvest else 0)) // 2
    net_leg = leg_energy - leg_harvest
    reserve = net_leg[drop_node][:, charger_node].min(axis=1) if chargers else np.zeros(tasks, int)
    need = int((task_energy - task_harvest).sum() + net_leg.max() * tasks)
    worst_single = int(
        (task_energy - task_harvest).max() + 2 * net_leg.max() + reserve.max(initial=0)
    )
    e_max_val = max(int(need * battery / max(robots, 1)), worst_single + 1)
    e_max = np.full(robots, e_max_val)
    e0 = (e_max * rng.uniform(0.3, 1.0, size=robots)).astype(np.int64)
    charge_rate = np.full(chargers, max(e_max_val // 300, 1))
    order_of = np.sort(rng.integers(0, orders, size=tasks))
    order_of[: min(orders, tasks)] = np.arange(min(orders, tasks))
    order_of = np.sort(order_of)
    work = int(task_time.sum() + leg_time.max() * tasks) // max(robots, 1)
    deadline = np.array([int(deadline_slack * work * (k + 1) / orders) + 1 for k in range(orders)])
    kinds = ["start"] * robots + ["pick", "drop"] * tasks + ["charger"] * chargers
    nodes = tuple(
        {"kind": k, "x": float(x) / 10, "y": float(y) / 10, "ref": i}
        for i, (k, (x, y)) in enumerate(zip(kinds, xy, strict=True))
    )
    return CompiledInstance(
        name=f"synthetic-s{seed}-r{robots}-t{tasks}",
        nodes=nodes,
        start_node=start_node,
        pick_node=pick_node,
        drop_node=drop_node,
        charger_node=charger_node,
        leg_time=leg_time,
        leg_energy=leg_energy,
        leg_harvest=leg_harvest,
        task_time=task_time,
        task_energy=task_energy,
        task_harvest=task_harvest,
        reserve=reserve,
        charge_rate=charge_rate,
        capacity=np.full(chargers, capacity),
        e_max=e_max,
        e0=e0,
        order_of=order_of,
        deadline=deadline,
        ordered_orders=ordered_orders,
    )
