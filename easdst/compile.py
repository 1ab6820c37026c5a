"""Compile a physical instance into integer arrays (SPEC section 2; :mod:`easdst.compiled`).

Steps (each a function below):

1. :func:`_index` numbers everything: orders by increasing id (the sequence of Eq 17), tasks in
   global order (order, then task id), nodes as robot starts, pick points, drop points,
   chargers (one node per robot / task end / charger, positions may repeat).
2. :func:`_legs` finds the shortest path between every pair of distinct positions
   (:class:`easdst.warehouse.PathPlanner`) and turns each into time, energy and harvest in
   floating point (Eq 29-31); :func:`_tasks` does the same for the loaded pick -> drop drive
   plus T_pick and T_drop.
3. Everything is rounded **once** with ``np.rint`` into deciseconds and millijoules;
   ``reserve`` and the feasibility check then use the rounded integers only, so every solver,
   the decoder and the verifier see exactly the same numbers.

Charge rate: ``charge_rate[c] = rint(power_w * 1000 / 10)`` mJ per ds. The paper's charger
(20 Wh in 1350 s, 53.33 W) gives 5333 mJ/ds, so a full 72,000,000 mJ charge takes
``ceil(72e6 / 5333) = 13501`` ds: 0.1 s longer than the paper, the cost of one rounding.

Harvest uses the lighting profile's mean over the planning horizon (the latest deadline; see
:mod:`easdst.harvest`). Compilation fails with :class:`easdst.errors.InstanceError` if a leg
harvests more than it consumes (net drain must be >= 0: lower ``lighting.scale``) or if a task
cannot be done by any robot even from a full battery at the best charger.

Caching: :func:`compile_instance` keeps the last 32 results in memory, keyed by the SHA-256 of
the instance's canonical JSON plus a hash of the physics source files, and also stores each
result as JSON under ``compiled/`` of the one cache folder (:func:`easdst.paths.cache_dir`:
``$EASDST_CACHE_DIR``, default the user cache dir), so worker processes of a benchmark compile
each instance once. ``EASDST_NO_DISK_CACHE=1`` disables the disk cache. A cache file records its
key and the SHA-256 of its content; one whose key or hash does not match (corrupt or edited) is
ignored and rewritten, never trusted. ``easdst check`` bypasses the disk cache altogether
(``use_cache=False``).

Refusals before any work (issue 16): an instance whose compiled arrays would not fit in memory
(:func:`easdst.instance.check_size`, from the counts alone, before validation), and, before a solver runs,
an instance no schedule can satisfy (:func:`check_possible`: an order deadline below a lower
bound on its completion, or no robot able to reach a charger or do a task from its initial
charge).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections import OrderedDict
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from easdst import constants as K
from easdst.compiled import CompiledInstance
from easdst.energy import handling_cost, leg_cost
from easdst.errors import InfeasibleInstanceError, InstanceError
from easdst.harvest import mean_profile_factor, path_harvest_j, paths_harvest_j, point_harvest_j
from easdst.instance import (
    InfeasibleTaskError,
    check_instance,
    dump_instance,
    load_instance,
)
from easdst.schema import Instance
from easdst.warehouse import PathPlanner

__all__ = ["compile_instance", "load_compiled", "cache_key"]

_MEMORY: OrderedDict[str, CompiledInstance] = OrderedDict()
_MEMORY_SIZE = 32
_PHYSICS_FILES = (
    "compile.py",
    "warehouse.py",
    "energy.py",
    "harvest.py",
    "schema.py",
    "compiled.py",
)


# --------------------------------------------------------------------- caching
@cache
def _code_hash() -> str:
    h = hashlib.sha256()
    here = Path(__file__).parent
    for name in _PHYSICS_FILES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def cache_key(inst: Instance) -> str:
    """Key of an instance's compiled data: its canonical JSON plus the physics code."""
    h = hashlib.sha256(dump_instance(inst).encode())
    h.update(_code_hash().encode())
    return h.hexdigest()[:32]


def _cache_dir() -> Path | None:
    if os.environ.get("EASDST_NO_DISK_CACHE"):
        return None
    from easdst.paths import cache_dir

    return cache_dir("compiled")


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def _disk_get(key: str) -> CompiledInstance | None:
    """The cached compilation of ``key``, or None when absent, corrupt or tampered with."""
    d = _cache_dir()
    if d is None:
        return None
    try:
        wrapper = json.loads((d / f"{key}.json").read_text(encoding="utf-8"))
        body = wrapper["compiled"]
        if wrapper.get("key") != key or wrapper.get("sha256") != _sha(body):
            return None  # edited or copied from another key: recompile
        return CompiledInstance.from_dict(json.loads(body))
    except (OSError, ValueError, KeyError, TypeError, AttributeError, InstanceError):
        return None


def _disk_put(key: str, compiled: CompiledInstance) -> None:
    d = _cache_dir()
    if d is None:
        return
    body = compiled.to_json()
    try:
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / f".{key}.{os.getpid()}.tmp"
        tmp.write_text(json.dumps({"key": key, "sha256": _sha(body), "compiled": body}))
        os.replace(tmp, d / f"{key}.json")
    except OSError:
        pass


# --------------------------------------------------------------------- impossible instances
def check_possible(compiled: CompiledInstance, variant: object, *, file: str | None = None) -> None:
    """Refuse, before any solver runs (SPEC section 10), an instance no schedule can satisfy.

    * Deadlines (every variant): order m cannot end before any of its tasks can, and a task o
      cannot end before ``min_r (leg_time[start_r, pick_o]) + task_time[o]`` (Eq 15).
    * Energy (EA only): some robot must be able to move at all from its initial charge, either
      to a charger or through a task with its reserve (Eq 16); otherwise nothing can be done.
    """
    c = compiled
    first = c.leg_time[np.ix_(c.start_node, c.pick_node)].min(axis=0) + c.task_time
    for m in range(c.n_orders):
        tasks = c.tasks_of_order(m)
        if len(tasks) == 0:
            continue
        earliest = int(first[tasks].max())
        if earliest > int(c.deadline[m]):
            raise InfeasibleInstanceError(
                f"order {m}'s deadline {c.deadline[m] / 10:.1f} s is below the earliest time its "
                f"tasks can end ({earliest / 10:.1f} s: the nearest robot drives straight to the "
                "pick and does the task), so no schedule exists",
                file=file,
                field=f"orders[{m}].deadline_s",
                fix="raise the deadline (or generate with a larger --deadline-slack)",
            )
    if not getattr(variant, "aware", True):
        return
    net = c.leg_energy - c.leg_harvest
    to_charger = net[np.ix_(c.start_node, c.charger_node)].min(axis=1)
    task_net = c.task_energy - c.task_harvest
    to_task = (net[np.ix_(c.start_node, c.pick_node)] + task_net + c.reserve).min(axis=1)
    if (c.e0 < np.minimum(to_charger, to_task)).all():
        raise InfeasibleInstanceError(
            "no robot can reach a charger or complete a task from its initial charge "
            f"(largest e0 {int(c.e0.max())} mJ, the cheapest move needs "
            f"{int(np.minimum(to_charger, to_task).min())} mJ)",
            file=file,
            field="robots[*].initial_charge",
            fix="raise an initial_charge, or solve with --energy unaware",
        )


# --------------------------------------------------------------------- entry points
def compile_instance(
    instance: Instance, *, file: str | None = None, use_cache: bool = True
) -> CompiledInstance:
    """Compile (or fetch from the cache) the integer data of ``instance``.

    ``use_cache=False`` compiles afresh (the memory cache is neither read nor written, the disk
    cache neither read nor written): what a verifier does.
    """
    if not use_cache:
        check_instance(instance, file)
        return _compile(instance, file)
    key = cache_key(instance)
    hit = _MEMORY.get(key)
    if hit is None:
        hit = _disk_get(key)
        if hit is None:
            check_instance(instance, file)
            hit = _compile(instance, file)
            _disk_put(key, hit)
    _MEMORY[key] = hit
    _MEMORY.move_to_end(key)
    while len(_MEMORY) > _MEMORY_SIZE:
        _MEMORY.popitem(last=False)
    return hit


def load_feasible_instance(path: str | os.PathLike[str]) -> Instance:
    """Read, validate and compile (cached) an instance file: every task doable from a full
    battery, every point reachable; raise :class:`InstanceError` naming what is wrong."""
    inst = load_instance(path)
    compile_instance(inst, file=str(path))
    return inst


def load_compiled(path: str | os.PathLike[str], *, use_cache: bool = True) -> CompiledInstance:
    """Load an instance file and compile it (cached unless ``use_cache=False``).

    Also accepts the output of ``easdst compile FILE --json`` (a compiled instance).
    """
    from easdst.files import read_json_object
    from easdst.instance import instance_from_dict

    file = str(path)
    data = read_json_object(path, InstanceError, what="instance file")
    if "leg_time" in data and "units" in data:
        try:
            return CompiledInstance.from_dict(data)
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise InstanceError(f"bad compiled instance ({exc})", file=file) from None
        except InstanceError as exc:
            raise InstanceError(exc.detail, file=file, field=exc.field, fix=exc.fix) from None
    inst = instance_from_dict(data, file)
    return compile_instance(inst, file=file, use_cache=use_cache)


# --------------------------------------------------------------------- compilation
@dataclass(frozen=True)
class _Index:
    order_ids: list[int]
    tasks: list[int]  # file index of each compiled task
    xy: np.ndarray  # (n_nodes, 2)
    kinds: list[str]
    refs: list[int]
    start_node: np.ndarray
    pick_node: np.ndarray
    drop_node: np.ndarray
    charger_node: np.ndarray


def _index(inst: Instance) -> _Index:
    order_ids = sorted(o.id for o in inst.orders)
    rank = {oid: k for k, oid in enumerate(order_ids)}
    tasks = sorted(
        range(len(inst.tasks)), key=lambda i: (rank[inst.tasks[i].order], inst.tasks[i].id)
    )
    n_r, n_t = len(inst.robots), len(tasks)
    xy = [(r.start.x, r.start.y) for r in inst.robots]
    xy += [(inst.tasks[i].pick.x, inst.tasks[i].pick.y) for i in tasks]
    xy += [(inst.tasks[i].drop.x, inst.tasks[i].drop.y) for i in tasks]
    xy += [(c.position.x, c.position.y) for c in inst.chargers]
    kinds = ["start"] * n_r + ["pick"] * n_t + ["drop"] * n_t + ["charger"] * len(inst.chargers)
    refs = [r.id for r in inst.robots] + [inst.tasks[i].id for i in tasks] * 2
    refs += [c.id for c in inst.chargers]
    return _Index(
        order_ids=order_ids,
        tasks=tasks,
        xy=np.array(xy, float),
        kinds=kinds,
        refs=refs,
        start_node=np.arange(n_r),
        pick_node=n_r + np.arange(n_t),
        drop_node=n_r + n_t + np.arange(n_t),
        charger_node=n_r + 2 * n_t + np.arange(len(inst.chargers)),
    )


@dataclass(frozen=True)
class _Geometry:
    """Paths between distinct positions and their empty legs (float matrices over them)."""

    paths: list
    time_s: np.ndarray
    energy_j: np.ndarray
    harvest_j: np.ndarray


_GEOMETRY: OrderedDict[str, _Geometry] = OrderedDict()


def _geometry_key(inst: Instance, uniq: np.ndarray, factor: float) -> str:
    h = hashlib.sha256()
    for part in (inst.map, inst.platform, inst.lighting):
        h.update(part.model_dump_json().encode())
    h.update(np.ascontiguousarray(uniq).tobytes())
    h.update(repr(factor).encode())
    return h.hexdigest()


def _geometry(
    inst: Instance, idx: _Index, factor: float, file: str | None
) -> tuple[_Geometry, np.ndarray]:
    """Paths and empty legs between distinct positions (memoised: the generator compiles an
    instance, changes only its deadlines, and compiles again)."""
    uniq, pos_of = np.unique(np.round(idx.xy, 9), axis=0, return_inverse=True)
    pos_of = np.asarray(pos_of).ravel()
    key = _geometry_key(inst, uniq, factor)
    hit = _GEOMETRY.get(key)
    if hit is not None:
        return hit, pos_of
    try:
        paths = PathPlanner(inst.map).all_paths(uniq)
    except ValueError as exc:
        raise InstanceError(
            f"{exc}: a point of interest is walled in",
            file=file,
            field="map",
            fix="open an aisle to it or move it",
        ) from None
    t, e, h = _legs(inst, paths, factor)
    geo = _Geometry(paths=paths, time_s=t, energy_j=e, harvest_j=h)
    _GEOMETRY[key] = geo
    while len(_GEOMETRY) > 8:
        _GEOMETRY.popitem(last=False)
    return geo, pos_of


def _legs(inst: Instance, paths: list, factor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Float seconds, joules, joules harvested of every empty leg (Eq 29-31).

    A reversed path has the same length, turns and light, so legs are symmetric.
    """
    p = len(paths)
    t, e, h = np.zeros((p, p)), np.zeros((p, p)), np.zeros((p, p))
    iu, ju = np.triu_indices(p, 1)
    upper = [paths[i][j] for i, j in zip(iu, ju, strict=True)]
    for k, path in enumerate(upper):
        cost = leg_cost(inst.platform, path.length, path.turn)
        t[iu[k], ju[k]], e[iu[k], ju[k]] = cost.time_s, cost.energy_j
    h[iu, ju] = paths_harvest_j(upper, inst.lighting, inst.platform, factor)
    return t + t.T, e + e.T, h + h.T


def _tasks(
    inst: Instance, idx: _Index, paths: list, pos_of: np.ndarray, factor: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Float seconds, joules, joules harvested of each compiled task (pick, loaded drive, drop)."""
    pf = inst.platform
    hand = handling_cost(pf)
    n = len(idx.tasks)
    t, e, h = np.zeros(n), np.zeros(n), np.zeros(n)
    for o, i in enumerate(idx.tasks):
        task = inst.tasks[i]
        path = paths[pos_of[idx.pick_node[o]]][pos_of[idx.drop_node[o]]]
        drive = leg_cost(pf, path.length, path.turn, task.payload_kg)
        t[o] = hand.time_s + drive.time_s
        e[o] = hand.energy_j + drive.energy_j
        h[o] = (
            point_harvest_j(task.pick.x, task.pick.y, pf.t_pick_s, inst.lighting, pf, factor)
            + path_harvest_j(path, inst.lighting, pf, factor)
            + point_harvest_j(task.drop.x, task.drop.y, pf.t_drop_s, inst.lighting, pf, factor)
        )
    return t, e, h


def _ds(seconds: np.ndarray | float) -> np.ndarray:
    return np.rint(np.asarray(seconds, float) * K.DS_PER_S).astype(np.int64)


def _mj(joules: np.ndarray | float) -> np.ndarray:
    return np.rint(np.asarray(joules, float) * K.MJ_PER_J).astype(np.int64)


def _check_net_drain(leg_e, leg_h, task_e, task_h, file: str | None) -> None:
    if (leg_h > leg_e).any() or (task_h > task_e).any():
        raise InstanceError(
            "light harvest exceeds consumption while driving; the EASDST model assumes a net "
            "drain >= 0 on every leg and task",
            file=file,
            field="lighting.scale",
            fix="lower lighting.scale or lighting.ambient_w_m2",
        )


def _check_tasks_feasible(inst: Instance, idx: _Index, c: dict, file: str | None) -> None:
    """Every task must fit a full battery: best charger -> pick, task, reserve (Eq 16)."""
    net = c["leg_energy"] - c["leg_harvest"]
    task_net = c["task_energy"] - c["task_harvest"]
    best_battery = int(c["e_max"].max())
    for o, i in enumerate(idx.tasks):
        need = (
            int(net[c["charger_node"], idx.pick_node[o]].min())
            + int(task_net[o])
            + int(c["reserve"][o])
        )
        if need > best_battery:
            raise InfeasibleTaskError(
                f"task {inst.tasks[i].id} needs {need / 3.6e6:.3f} Wh from the charger (drive, "
                f"task, reserve to the nearest charger) but the largest battery holds "
                f"{best_battery / 3.6e6:.3f} Wh",
                file=file,
                field=f"tasks[{i}]",
                fix="give the robots larger batteries, or move the pick/drop nearer a charger",
            )


def _compile(inst: Instance, file: str | None) -> CompiledInstance:
    idx = _index(inst)
    horizon = max(o.deadline_s for o in inst.orders)
    factor = mean_profile_factor(inst.lighting, horizon)
    geo, pos_of = _geometry(inst, idx, factor, file)
    grid = np.ix_(pos_of, pos_of)
    leg_time = _ds(geo.time_s)[grid]
    leg_energy = _mj(geo.energy_j)[grid]
    leg_harvest = _mj(geo.harvest_j)[grid]
    tt, te, th = _tasks(inst, idx, geo.paths, pos_of, factor)
    task_time, task_energy, task_harvest = _ds(tt), _mj(te), _mj(th)
    _check_net_drain(leg_energy, leg_harvest, task_energy, task_harvest, file)

    net = leg_energy - leg_harvest
    reserve = net[np.ix_(idx.drop_node, idx.charger_node)].min(axis=1)  # Eq 16
    e_max_j = np.array([r.battery_wh * K.J_PER_WH for r in inst.robots])
    e_max = _mj(e_max_j)
    e0 = np.minimum(_mj(e_max_j * np.array([r.initial_charge for r in inst.robots])), e_max)
    charge_rate = np.maximum(
        np.rint([c.power_w * K.MJ_PER_J / K.DS_PER_S for c in inst.chargers]), 1
    )
    rank = {oid: k for k, oid in enumerate(idx.order_ids)}
    deadline_of = {o.id: o.deadline_s for o in inst.orders}
    arrays = {
        "leg_time": leg_time,
        "leg_energy": leg_energy,
        "leg_harvest": leg_harvest,
        "task_time": task_time,
        "task_energy": task_energy,
        "task_harvest": task_harvest,
        "reserve": reserve,
        "charge_rate": charge_rate.astype(np.int64),
        "capacity": np.array([c.capacity for c in inst.chargers], dtype=np.int64),
        "e_max": e_max,
        "e0": e0,
        "order_of": np.array([rank[inst.tasks[i].order] for i in idx.tasks], dtype=np.int64),
        "deadline": _ds(np.array([deadline_of[oid] for oid in idx.order_ids])),
        "task_id": np.array([inst.tasks[i].id for i in idx.tasks], dtype=np.int64),
        "start_node": idx.start_node,
        "pick_node": idx.pick_node,
        "drop_node": idx.drop_node,
        "charger_node": idx.charger_node,
    }
    _check_tasks_feasible(inst, idx, arrays, file)
    nodes = tuple(
        {"kind": k, "x": float(x), "y": float(y), "ref": int(ref)}
        for k, (x, y), ref in zip(idx.kinds, idx.xy, idx.refs, strict=True)
    )
    return CompiledInstance(
        name=inst.name, nodes=nodes, ordered_orders=inst.ordered_orders, **arrays
    )
