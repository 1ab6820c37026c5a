"""Instance generator: the paper's experiments and random instances (SPEC section 8).

``generate(preset, robots=, tasks=, orders=, seed=, **knobs)`` returns an
:class:`easdst.schema.Instance`; the same arguments give the same instance, and
:func:`easdst.instance.save_instance` then writes the same bytes.

Presets (all on the paper warehouse of :func:`easdst.warehouse.paper_map`, six bulbs on a 3 x 2
grid, one charger of capacity 2 at (0.5, 8.0), 20 Wh batteries, a full charge in 1350 s):

``paper-validation`` (Fig 13)
    4 robots, 50 tasks in 4 orders (tasks 0-12, 13-20, 21-35, 36-49), initial charges 25, 26,
    11, 18 %, deadlines 550, 850, 1200, 1700 s. The source does not give the task positions:
    picks are drawn uniformly from the 96 shelf-face points, drops from the four stations, and
    payloads uniformly in [0.5, 1.5] kg (0.1 kg steps), all from ``seed``. The deadlines are
    kept as published; ``deadline_scale`` multiplies them if our physics makes them too tight.
    At seed 0 they are not: the greedy heuristic finds a schedule ending at 1594 s (the tasks
    take 27-115 s each, 3485 s in all, and need 6.9 Wh against the fleet's 16 Wh of e0).
``paper-a`` (Scenario A, Tables 2-3)
    N = 6 robots with initial charges 42.9, 27.6, 16.7, 48.1, 57.3, 16.9 % of 20 Wh; M = ``tasks``
    (the paper sweeps 10..80 in steps of 5; default 20); ``round(M / 10)`` orders of about ten
    tasks (consecutive tasks, sizes differ by at most one); deadlines by the rule below.
``paper-b`` (Scenario B)
    M = 100, N = ``robots`` (the paper sweeps 6..20; default 6); initial charges cycle through
    Scenario A's six values (the paper gives none for N > 6); ten orders; deadlines by the rule.
``paper-c`` (Scenario C, charging binds; issue 15)
    The paper warehouse, N = ``robots`` (default 4, at least 2), M = ``tasks`` (default 10),
    ``orders`` (default ``round(M / 10)``, at least 1; consecutive tasks as in paper-a), robots at
    the first parking slots. Defaults (:data:`PAPER_C_KNOBS`): 1 Wh batteries, initial charges
    uniform in [0.1, 0.3] of it, a full charge in 150 s, ``chargers`` = 1 for N <= 4 and 2
    above (:func:`paper_c_chargers`) of capacity 2, deadlines by the charging-aware rule below
    with slack 2.0. Every knob of ``random`` except the sizes may be overridden, but the preset
    refuses ``chargers x capacity >= N`` (its chargers serve fewer robots than the fleet) and
    N < 2. A task takes 0.14 Wh on average and the reserve (Eq 16) another 0.14 Wh, so no robot
    starts with enough for two tasks. Chosen by measurement (``benchmarks/scenario_c.py``,
    ``results/scenario-c/knobs.md``): see "Scenario C's knobs" below.
``random``
    Every knob free: ``robots`` (3), ``tasks`` (8), ``orders`` (2), ``chargers`` (1) with
    ``capacity`` (2), ``deadline_slack`` (2.0), ``payload_min``/``payload_max`` (0.5/1.5 kg),
    ``harvest_scale`` (1.0), ``battery_wh`` (20), ``full_charge_s`` (1350), ``charge_min``/
    ``charge_max`` (initial charge fractions, 0.2/0.9), ``ordered_orders`` (True). Robots start
    at random parking slots of the bottom corridor; chargers take the first ``chargers`` slots
    of :data:`CHARGER_SLOTS`.

Deadline rule (paper-a, paper-b, random)
----------------------------------------
The source does not say how its deadlines were set. Ours: let ``work(o)`` be task o's time
(T_pick + loaded drive + T_drop) plus the shortest empty drive into its pick point from any
robot start or drop point. A lower bound on the completion of order m (all orders <= m done)
is ``LB(m) = max(sum of work over orders <= m / N, max over those tasks of (shortest start ->
pick + task time))``: the work spread perfectly over all robots, ignoring charging. The
deadline is ``ceil(slack * LB(m))`` seconds (``deadline_slack``, default 2.0), times
``deadline_scale``. The bound ignores charging and the order sequence, and the perfect
spread is rarely reachable: with slack 1.5 the greedy heuristic and APSO found no feasible
schedule for paper-a (M = 40, 80) or paper-b (N = 6, 20) at seed 0, with 2.0 both always did
(their makespans then sit at 0.6-0.9 of the last deadline, so the earlier deadlines bind). A
slack near 1 makes instances infeasible; ``instances/small/tight-*`` uses the smallest slack
(1.4) at which CP-SAT proves it feasible.

Charging-aware deadline rule (paper-c)
--------------------------------------
With 1 Wh batteries the rule above ignores the charging that dominates the schedule. paper-c's
deadline of order m is ``ceil(slack * B(m))`` seconds (times ``deadline_scale``), where
``B(m)`` (:func:`charging_deadline_base`) adds to the work the charging time the fleet cannot
avoid: the larger of its energy deficit at the charger's rate and a full charge for every robot
that cannot do its cheapest task and keep its reserve; the charging is spread over the robots
and over the chargers' slots. Slack 1.5 gave deadlines that ig and lbbd could not meet at
N = 6, M = 16 (seed 0); 2.0 is feasible for greedy at every size measured.

Scenario C's knobs (measured 2026-12-17, ``results/scenario-c/``)
-----------------------------------------------------------------
With the defaults above, every robot charges at least once in every best known schedule: 350
of 350 robots over N = 4, 6 x M = 10..40 x seeds 0-4 (1 to 4 charges each, 1.41 on average,
3.05 per robot at N = 4, M = 40; charger utilisation 0.34-0.51), so the 80 % target holds
with margin. The proofs do not: ig 3 s, then lbbd and CP-SAT (hinted) 40 s each, at load 4-11,
prove 2 of the 40 instances with M <= 16 (N = 4, M = 10); certified gaps are up to 14 % (N = 4)
and 24 % (N = 6). Tried first, N = 4, seed 0, one lbbd or CP-SAT run of 40-60 s each, with
an earlier rule that counted only the energy deficit: capacity 1 (300 s full charge) needs
slack 3 to be feasible and leaves lbbd at 36 % at M = 10; capacity 2 with a 300 s full
charge (slack 3) proves M = 10 (35 s) but leaves lbbd at 15 % and CP-SAT at 27 % at M = 16,
and makes N = 6 infeasible at slack 2.5; a 150 s full charge brings lbbd to 5.4 % at
M = 16. With the rule above: slack 1.5 leaves N = 6, M = 16 without a schedule; 2 Wh
batteries at 5-15 % charge leave lbbd at 10.6 % at N = 4, M = 16. Capacity N - 1 (one
charger of capacity 3 for N = 4, of 5 for N = 6) proves all four M = 10 instances measured
(36-57 s) but not M = 16 (gaps 1.0-3.4 % after 40 s; 1.7 % after 120 s each, lbbd's bound
6843 as after 40 s). Decision: keep capacity 2, where the chargers bind (the point of the
scenario); pass ``chargers=1, capacity=N-1`` when proven references matter more than
charger contention.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from easdst import constants as K
from easdst.errors import EasdstError
from easdst.harvest import paper_bulbs
from easdst.schema import Bulb, Charger, Instance, Lighting, MapSpec, Order, Point, Robot, Task
from easdst.warehouse import START_Y, drop_points, paper_map, shelf_pick_points

PRESETS = ("paper-validation", "paper-a", "paper-b", "paper-c", "random")

VALIDATION_ORDERS = ((0, 12), (13, 20), (21, 35), (36, 49))
VALIDATION_CHARGES = (0.25, 0.26, 0.11, 0.18)
VALIDATION_DEADLINES_S = (550.0, 850.0, 1200.0, 1700.0)
SCENARIO_A_CHARGES = (0.429, 0.276, 0.167, 0.481, 0.573, 0.169)
CHARGER_SLOTS = ((0.5, 8.0), (19.5, 8.0), (10.0, 8.0), (0.5, 13.5), (19.5, 13.5), (19.5, 2.0))
TASKS_PER_ORDER = 10
#: Scenario C's defaults (module docstring, "paper-c"): every other knob as in :data:`_KNOBS`.
#: ``chargers`` defaults to :func:`paper_c_chargers` of the fleet size.
PAPER_C_KNOBS: dict[str, Any] = {
    "capacity": 2,
    "battery_wh": 1.0,
    "full_charge_s": 150.0,
    "charge_min": 0.1,
    "charge_max": 0.3,
    "deadline_slack": 2.0,
}

_KNOBS = {
    "chargers": 1,
    "capacity": K.CHARGER_CAPACITY,
    "deadline_slack": 2.0,
    "deadline_scale": 1.0,
    "payload_min": 0.5,
    "payload_max": 1.5,
    "harvest_scale": 1.0,
    "battery_wh": K.BATTERY_WH,
    "full_charge_s": K.FULL_CHARGE_S,
    "charge_min": 0.2,
    "charge_max": 0.9,
    "ordered_orders": True,
    "name": None,
}


class GeneratorError(EasdstError):
    """A generator request that makes no sense (unknown preset or knob, bad sizes)."""


#: Allowed range of each numeric knob: (low, high, low is exclusive). Checked before any use,
#: so a zero capacity or a NaN scale is one error naming the knob, never a ZeroDivisionError.
KNOB_RANGES: dict[str, tuple[float, float, bool]] = {
    "chargers": (1, len(CHARGER_SLOTS), False),
    "capacity": (1, 1000, False),
    "deadline_slack": (0, 1e3, True),
    "deadline_scale": (0, 1e3, True),
    "payload_min": (0, 1e4, False),
    "payload_max": (0, 1e4, False),
    "harvest_scale": (0, 1e9, False),
    "battery_wh": (0, 1e5, True),
    "full_charge_s": (0, 1e7, True),
    "charge_min": (0, 1, False),
    "charge_max": (0, 1, False),
}
_INT_KNOBS = ("chargers", "capacity")
#: Upper bounds of the sizes (the compiled legs are a nodes x nodes matrix; see
#: :func:`easdst.instance.check_size`, which refuses what would not fit in memory).
SIZE_MAX = {"robots": 10_000, "tasks": 100_000, "orders": 100_000}


def check_request(
    preset: str,
    robots: int | None = None,
    tasks: int | None = None,
    orders: int | None = None,
    seed: int = 0,
    knobs: dict[str, Any] | None = None,
) -> None:
    """Refuse a generator request that makes no sense, naming the knob: an unknown preset or
    knob, a size below 1, a knob out of :data:`KNOB_RANGES`, or an instance too large to
    compile on this machine."""
    import math

    knobs = dict(knobs or {})
    if preset not in PRESETS:
        raise GeneratorError(
            f"unknown preset {preset!r}", field="preset", fix=f"use one of {', '.join(PRESETS)}"
        )
    unknown = set(knobs) - set(_KNOBS)
    if unknown:
        raise GeneratorError(
            f"unknown knob(s) {sorted(unknown)}; known: {sorted(_KNOBS)}", field="knobs"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise GeneratorError(f"seed must be an integer in [0, 2^32), got {seed!r}", field="seed")
    for key, value in (("robots", robots), ("tasks", tasks), ("orders", orders)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise GeneratorError(f"{key} must be an integer >= 1, got {value!r}", field=key)
        if value > SIZE_MAX[key]:
            raise GeneratorError(f"{key} must be at most {SIZE_MAX[key]:,}", field=key)
    for key, value in knobs.items():
        if value is None or key not in KNOB_RANGES:
            continue
        low, high, open_low = KNOB_RANGES[key]
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if key in _INT_KNOBS and not (number and float(value).is_integer()):
            raise GeneratorError(f"{key} must be an integer, got {value!r}", field=key)
        if not number or not math.isfinite(value):
            raise GeneratorError(f"{key} must be a finite number, got {value!r}", field=key)
        if (value <= low if open_low else value < low) or value > high:
            bracket = "(" if open_low else "["
            raise GeneratorError(
                f"{key} = {value} is outside {bracket}{low:g}, {high:g}]", field=key
            )
    defaults = {**_KNOBS, **PAPER_C_KNOBS} if preset == "paper-c" else _KNOBS
    full = {**defaults, **{k: v for k, v in knobs.items() if v is not None}}
    if full["payload_min"] > full["payload_max"]:
        raise GeneratorError("need payload_min <= payload_max", field="payload_min")
    if full["charge_min"] > full["charge_max"]:
        raise GeneratorError("need charge_min <= charge_max", field="charge_min")
    if full["name"] is not None:
        from easdst.files import checked_text

        checked_text(str(full["name"]), "name", GeneratorError)
        if not str(full["name"]).strip() or any(c in str(full["name"]) for c in "/\\\0"):
            raise GeneratorError(
                f"name {full['name']!r} must be non-empty, without path separators", field="name"
            )
    if preset == "paper-c":
        n_c = robots or 4
        m_c = tasks or 10
        check_paper_c(
            n_c,
            m_c,
            orders or max(1, round(m_c / TASKS_PER_ORDER)),
            int(knobs.get("chargers") or paper_c_chargers(n_c)),
            int(full["capacity"]),
        )
    from easdst.instance import check_size

    n_robots = robots or (len(VALIDATION_CHARGES) if preset == "paper-validation" else 20)
    n_tasks = tasks or 100
    try:
        check_size(n_robots, n_tasks, int(full["chargers"]), field="tasks")
    except EasdstError as exc:
        raise GeneratorError(exc.detail, field="tasks", fix=exc.fix) from None


def start_slots(spec: MapSpec, count: int) -> list[Point]:
    """Parking slots along the bottom corridor, 0.9 m apart, in rows 0.4 m apart."""
    per_row = max(1, int((spec.width - 2 * 1.0) // 0.9) + 1)
    return [
        Point(x=round(1.0 + 0.9 * (i % per_row), 3), y=round(START_Y - 0.4 * (i // per_row), 3))
        for i in range(count)
    ]


def _base(knobs: dict[str, Any]) -> tuple[MapSpec, Lighting, list[Charger]]:
    spec = paper_map()
    lighting = Lighting(
        bulbs=[Bulb(x=round(x, 4), y=round(y, 4)) for x, y in paper_bulbs(spec.width, spec.height)],
        scale=float(knobs["harvest_scale"]),
    )
    n_chargers = int(knobs["chargers"])
    if not 1 <= n_chargers <= len(CHARGER_SLOTS):
        raise GeneratorError(f"chargers must be 1..{len(CHARGER_SLOTS)}", field="chargers")
    power = float(knobs["battery_wh"]) * K.J_PER_WH / float(knobs["full_charge_s"])
    chargers = [
        Charger(id=c, position=Point(x=x, y=y), capacity=int(knobs["capacity"]), power_w=power)
        for c, (x, y) in enumerate(CHARGER_SLOTS[:n_chargers])
    ]
    return spec, lighting, chargers


def _draw_tasks(
    rng: np.random.Generator, spec: MapSpec, order_of: Sequence[int], knobs: dict[str, Any]
) -> list[Task]:
    picks = shelf_pick_points(spec)
    drops = drop_points(spec)
    lo, hi = float(knobs["payload_min"]), float(knobs["payload_max"])
    if lo < 0 or hi < lo:
        raise GeneratorError("need 0 <= payload_min <= payload_max", field="payload_min")
    tasks = []
    for i, order in enumerate(order_of):
        p = picks[int(rng.integers(len(picks)))]
        d = drops[int(rng.integers(len(drops)))]
        w = round(float(rng.uniform(lo, hi)), 1)
        tasks.append(Task(id=i, order=int(order), pick=p, drop=d, payload_kg=w))
    return tasks


def _split_orders(n_tasks: int, n_orders: int) -> list[int]:
    """Consecutive, nearly equal orders: the order id of each task."""
    return [
        int(k) for k, part in enumerate(np.array_split(np.arange(n_tasks), n_orders)) for _ in part
    ]


def deadlines_by_rule(inst: Instance, slack: float) -> list[float]:
    """Deadlines (s) of the rule in the module docstring, one per order in increasing id."""
    from easdst.compile import _compile  # uncached: the deadlines below are placeholders

    c = _compile(inst, None)
    approach_from = np.concatenate([c.start_node, c.drop_node])
    approach = c.leg_time[np.ix_(approach_from, c.pick_node)].min(axis=0)
    first = c.leg_time[np.ix_(c.start_node, c.pick_node)].min(axis=0)
    work = (c.task_time + approach) / K.DS_PER_S
    single = (c.task_time + first) / K.DS_PER_S
    out = []
    for m in range(c.n_orders):
        mask = c.order_of <= m
        lb = max(float(work[mask].sum()) / c.n_robots, float(single[mask].max()))
        out.append(float(math.ceil(slack * lb)))
    return out


def _with_deadlines(inst: Instance, deadlines: Sequence[float], scale: float) -> Instance:
    ids = sorted(o.id for o in inst.orders)
    orders = [
        Order(id=i, deadline_s=round(d * scale, 3)) for i, d in zip(ids, deadlines, strict=True)
    ]
    return inst.model_copy(update={"orders": orders})


def _assemble(
    name: str,
    description: str,
    seed: int,
    charges: Sequence[float],
    order_of: Sequence[int],
    knobs: dict[str, Any],
    rng: np.random.Generator,
    starts: Sequence[Point] | None = None,
) -> Instance:
    spec, lighting, chargers = _base(knobs)
    starts = list(starts) if starts is not None else start_slots(spec, len(charges))
    robots = [
        Robot(
            id=r,
            start=starts[r],
            battery_wh=float(knobs["battery_wh"]),
            initial_charge=round(float(q), 4),
        )
        for r, q in enumerate(charges)
    ]
    tasks = _draw_tasks(rng, spec, order_of, knobs)
    n_orders = max(order_of) + 1
    orders = [Order(id=k, deadline_s=1e9) for k in range(n_orders)]
    return Instance(
        name=name,
        description=description,
        seed=seed,
        map=spec,
        lighting=lighting,
        robots=robots,
        tasks=tasks,
        orders=orders,
        chargers=chargers,
        ordered_orders=bool(knobs["ordered_orders"]),
    )


def _validation(seed: int, knobs: dict[str, Any]) -> Instance:
    rng = np.random.default_rng(seed)
    order_of = [k for k, (a, b) in enumerate(VALIDATION_ORDERS) for _ in range(a, b + 1)]
    inst = _assemble(
        knobs["name"] or f"paper-validation-s{seed}",
        "Validation case of the source (Fig 13): 4 robots, 50 tasks, 4 orders, published "
        "deadlines and initial charges; task positions and payloads drawn from the seed.",
        seed,
        VALIDATION_CHARGES,
        order_of,
        knobs,
        rng,
    )
    return _with_deadlines(inst, VALIDATION_DEADLINES_S, float(knobs["deadline_scale"]))


def _by_rule(inst: Instance, knobs: dict[str, Any]) -> Instance:
    deadlines = deadlines_by_rule(inst, float(knobs["deadline_slack"]))
    return _with_deadlines(inst, deadlines, float(knobs["deadline_scale"]))


def _paper_a(tasks: int | None, seed: int, knobs: dict[str, Any]) -> Instance:
    m = 20 if tasks is None else tasks
    orders = max(1, round(m / TASKS_PER_ORDER))
    rng = np.random.default_rng(seed)
    inst = _assemble(
        knobs["name"] or f"paper-a-m{m}-s{seed}",
        f"Scenario A of the source: N = 6, M = {m}; orders of about ten tasks; deadlines by "
        f"the lower-bound rule times slack {knobs['deadline_slack']}.",
        seed,
        SCENARIO_A_CHARGES,
        _split_orders(m, orders),
        knobs,
        rng,
    )
    return _by_rule(inst, knobs)


def _paper_b(robots: int | None, seed: int, knobs: dict[str, Any]) -> Instance:
    n = 6 if robots is None else robots
    rng = np.random.default_rng(seed)
    charges = [SCENARIO_A_CHARGES[r % len(SCENARIO_A_CHARGES)] for r in range(n)]
    inst = _assemble(
        knobs["name"] or f"paper-b-n{n}-s{seed}",
        f"Scenario B of the source: M = 100, N = {n}; initial charges cycle through "
        f"Scenario A's; deadlines by the lower-bound rule times slack {knobs['deadline_slack']}.",
        seed,
        charges,
        _split_orders(100, 10),
        knobs,
        rng,
    )
    return _by_rule(inst, knobs)


def _random(
    robots: int | None, tasks: int | None, orders: int | None, seed: int, knobs: dict[str, Any]
) -> Instance:
    n = 3 if robots is None else robots
    m = 8 if tasks is None else tasks
    k = 2 if orders is None else orders
    if k > m:
        raise GeneratorError(f"{k} orders cannot all get a task out of {m}", field="orders")
    rng = np.random.default_rng(seed)
    lo, hi = float(knobs["charge_min"]), float(knobs["charge_max"])
    if not 0 <= lo <= hi <= 1:
        raise GeneratorError("need 0 <= charge_min <= charge_max <= 1", field="charge_min")
    charges = [round(float(q), 3) for q in rng.uniform(lo, hi, size=n)]
    slots = start_slots(paper_map(), max(n, 20))
    pick = rng.choice(len(slots), size=n, replace=False)
    starts = [slots[int(i)] for i in pick]
    inst = _assemble(
        knobs["name"] or f"random-n{n}-m{m}-s{seed}",
        f"Random instance: N = {n}, M = {m}, {k} orders; deadlines by the lower-bound rule "
        f"times slack {knobs['deadline_slack']}.",
        seed,
        charges,
        _split_orders(m, k),
        knobs,
        rng,
        starts=starts,
    )
    return _by_rule(inst, knobs)


def paper_c_chargers(robots: int) -> int:
    """Scenario C's default number of chargers: one for N <= 4, two above."""
    return 1 if robots <= 4 else 2


def charging_deadline_base(inst: Instance) -> list[float]:
    """Per order prefix, the completion estimate (s) that Scenario C's deadlines scale.

    ``B(m) = max((W(m) + C(m)) / N, C(m) / sum capacity, single(m))``: ``W(m)`` and
    ``single(m)`` are the work and the longest single task of the deadline rule (tasks of orders
    <= m, each with its cheapest approach); ``C(m)`` is the charging time, the larger of (a) the
    fleet's energy deficit (those tasks and approaches, net of harvest, less the fleet's initial
    energy) at the fastest charger's rate, and (b) a full charge from e0 for every robot that
    cannot do even its cheapest task of orders <= m from its start and still hold the reserve
    (Eq 16). Robot time is spent working or charging; at most ``sum capacity`` robots charge at
    once. (a) is a valid lower bound; (b) assumes every robot works (true of every best known
    schedule in ``results/scenario-c``), so ``B`` is an estimate, not a bound.
    """
    from easdst.compile import _compile  # uncached: the deadlines are placeholders

    c = _compile(inst, None)
    approach_from = np.concatenate([c.start_node, c.drop_node])
    legs = np.ix_(approach_from, c.pick_node)
    approach_t = c.leg_time[legs].min(axis=0)
    approach_e = (c.leg_energy[legs] - c.leg_harvest[legs]).min(axis=0)
    starts = np.ix_(c.start_node, c.pick_node)
    first = c.leg_time[starts].min(axis=0)
    # per robot and task: the energy to drive there from the start, do it and keep the reserve
    first_need = c.leg_energy[starts] - c.leg_harvest[starts] + c.task_energy - c.task_harvest
    first_need = first_need + c.reserve
    work = (c.task_time + approach_t).astype(float)
    need = np.maximum(0, c.task_energy - c.task_harvest + approach_e).astype(float)
    single = (c.task_time + first).astype(float)
    rate, slots = float(c.charge_rate.max()), float(c.capacity.sum())
    out = []
    for m in range(c.n_orders):
        mask = c.order_of <= m
        deficit = max(0.0, float(need[mask].sum()) - float(c.e0.sum())) / rate
        forced = c.e0 < first_need[:, mask].min(axis=1)
        full = float((c.e_max - c.e0)[forced].sum()) / rate
        charging = max(deficit, full)
        base = max(
            (float(work[mask].sum()) + charging) / c.n_robots,
            charging / slots,
            float(single[mask].max()),
        )
        out.append(base / K.DS_PER_S)
    return out


def check_paper_c(robots: int, tasks: int, orders: int, chargers: int, capacity: int) -> None:
    """Refuse a paper-c request that breaks the preset's promise (fewer charger slots than
    robots) or cannot be built (more orders than tasks)."""
    if robots < 2:
        raise GeneratorError(
            "paper-c needs at least 2 robots (its chargers serve fewer than the fleet)",
            field="robots",
        )
    if orders > tasks:
        raise GeneratorError(
            f"{orders} orders cannot all get a task out of {tasks}", field="orders"
        )
    if chargers * capacity >= robots:
        raise GeneratorError(
            f"paper-c's chargers serve fewer robots than the fleet: chargers x capacity = "
            f"{chargers * capacity} >= {robots} robots",
            field="capacity",
            fix="use a smaller --capacity or --chargers, or --preset random",
        )


def _paper_c(
    robots: int | None, tasks: int | None, orders: int | None, seed: int, knobs: dict[str, Any]
) -> Instance:
    n = 4 if robots is None else robots
    m = 10 if tasks is None else tasks
    k = max(1, round(m / TASKS_PER_ORDER)) if orders is None else orders
    check_paper_c(n, m, k, int(knobs["chargers"]), int(knobs["capacity"]))
    rng = np.random.default_rng(seed)
    lo, hi = float(knobs["charge_min"]), float(knobs["charge_max"])
    charges = [round(float(q), 3) for q in rng.uniform(lo, hi, size=n)]
    inst = _assemble(
        knobs["name"] or f"paper-c-n{n}-m{m}-s{seed}",
        f"Scenario C (charging binds): N = {n}, M = {m}, {k} orders; {knobs['battery_wh']} Wh "
        f"batteries at {lo:g}-{hi:g} of charge, {knobs['chargers']} charger(s) of capacity "
        f"{knobs['capacity']}; deadlines by the charging-aware rule times slack "
        f"{knobs['deadline_slack']}.",
        seed,
        charges,
        _split_orders(m, k),
        knobs,
        rng,
    )
    slack = float(knobs["deadline_slack"])
    deadlines = [float(math.ceil(slack * lb)) for lb in charging_deadline_base(inst)]
    return _with_deadlines(inst, deadlines, float(knobs["deadline_scale"]))


def generate(
    preset: str,
    *,
    robots: int | None = None,
    tasks: int | None = None,
    orders: int | None = None,
    seed: int = 0,
    **knobs: Any,
) -> Instance:
    """Generate an instance of ``preset`` (see the module docstring for presets and knobs)."""
    check_request(preset, robots, tasks, orders, seed, knobs)
    full = {**_KNOBS, **{k: v for k, v in knobs.items() if v is not None}}
    if preset == "paper-validation":
        _refuse(preset, robots=robots, tasks=tasks, orders=orders)
        return _validation(seed, full)
    if preset == "paper-a":
        _refuse(preset, robots=robots, orders=orders)
        return _paper_a(tasks, seed, full)
    if preset == "paper-b":
        _refuse(preset, tasks=tasks, orders=orders)
        return _paper_b(robots, seed, full)
    if preset == "paper-c":
        given = {k: v for k, v in knobs.items() if v is not None}
        n_c = paper_c_chargers(4 if robots is None else robots)
        full = {**_KNOBS, **PAPER_C_KNOBS, "chargers": n_c, **given}
        return _paper_c(robots, tasks, orders, seed, full)
    if preset == "random":
        return _random(robots, tasks, orders, seed, full)
    raise GeneratorError(
        f"unknown preset {preset!r}", field="preset", fix=f"use one of {', '.join(PRESETS)}"
    )


def _refuse(preset: str, **fixed: int | None) -> None:
    for key, value in fixed.items():
        if value is not None:
            raise GeneratorError(
                f"preset {preset} fixes {key}",
                field=key,
                fix=f"drop --{key} or use --preset random",
            )
