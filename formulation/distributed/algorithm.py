"""Distributed local search over neighbour beliefs, offline or online (SPEC 9; issue 17).

**Epochs.** *Offline*: one negotiation before slot 0, then the simulator executes the plans.
*Online* (receding horizon, the default): execution advances slot by slot and every
``replan_every`` slots the devices negotiate again over the rest of the horizon, from their
true stores (the harvest that actually arrived: forecast error is revealed over time) with the
past fixed as it ran.

**A negotiation** at slot ``t0``: in the first epoch, round 0 gives every device its best
response believing its neighbours idle (no messages). Then rounds ``1..max_rounds``: a device
takes part in a round with probability ``activation`` (asynchrony, seeded); the observation
method updates beliefs (:mod:`.observation`); the update rule moves devices (:mod:`.rules`:
MGM, DSA, MGM-2, Max-Sum). The negotiation stops after ``patience`` consecutive quiet rounds
(no active device had a positive gain, or no Max-Sum move), or at ``max_rounds``.

**Who talks to whom.** Only *coupled* neighbours (sharing a cell or an edge:
``SwarmInstance.coupled_sets``) exchange or observe: an uncoupled neighbour cannot change a
device's part of Φ.

**Energy.** Overhead is charged to a device's store in the slot it is spent (:mod:`.network`).
Each local solve sets aside ``reserve`` per slot: in ``t0``, the overhead already spent there
plus the device's worst case for each round still possible (or ``reserve_rounds`` of them); in each later re-planning slot, an estimate of
one negotiation's overhead (at first the worst case of a whole negotiation, then the most a
negotiation of this device has cost so far). A device never spends
beyond the slack its plan leaves (messages are *suppressed* and counted instead). When a
negotiation ends, the unspent reserve is *released*: each device re-solves with the energy it
actually spent; a device without coupled neighbours takes that best response, a coupled device
only adds subtasks to its plan (adding a run never lowers Φ, whatever the neighbours do, so
this keeps MGM's monotonicity).

With MGM (or MGM-2) and exact beliefs no two neighbours move together and each gain is exact
(every coupling joins neighbours), so Φ of the true plans never decreases (tested).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from easdst.errors import EasdstError
from formulation.distributed import rules
from formulation.distributed.backends import solve_model
from formulation.distributed.instance import SwarmInstance
from formulation.distributed.local import (
    DevicePlans,
    apply_row,
    best_row,
    device_plans,
    evaluate,
    list_plans,
    row_of,
)
from formulation.distributed.messages import (
    GainMessage,
    PlanMessage,
    UtilityMessage,
    encode,
    max_plan_bytes,
)
from formulation.distributed.model import build_model, plan_from_values
from formulation.distributed.network import Ledger, Network, frame_energy
from formulation.distributed.observation import METHODS, exchange
from formulation.distributed.plan import Plan, levels_from, score
from formulation.distributed.simulator import Execution, Executor

RULES = ("mgm", "dsa", "mgm2", "maxsum")
MODES = ("online", "offline")


class ConfigError(EasdstError):
    """A bad method or study configuration."""


@dataclass(frozen=True)
class MethodConfig:
    """One distributed method: observation, update rule, mode, network and their parameters.

    Parameters
    ----------
    observation
        ``full``, ``periodic``, ``event``, ``sensing`` or ``none``.
    rule
        ``mgm``, ``dsa``, ``mgm2`` or ``maxsum``.
    mode
        ``online`` (receding horizon) or ``offline`` (everything negotiated before slot 0).
    replan_every
        ``K``: slots between two online negotiations.
    period
        Exchange period ``P`` in rounds (``periodic``).
    event_threshold
        ``event`` sends when more than this many of the device's subtasks changed start.
    dsa_probability
        Probability ``p`` that a DSA device with a positive gain moves.
    max_rounds
        Cap on rounds per negotiation (after round 0).
    reserve_rounds
        Rounds of worst-case overhead a local solve sets aside for what is still to come
        (``None``: every round left in the negotiation; released when it ends).
    sensing_noise, sensing_delay, sensing_range
        Flip probability per observed slot, delay in slots, range in the unit square.
    latency, loss, activation
        Message delay (slots online, rounds offline), loss probability per frame, and the
        probability that a device takes part in a round (1 = synchronous).
    offer_probability, pair_candidates
        MGM-2: probability of being an offerer; plans per partner searched for a pair move.
    damping
        Max-Sum: weight of the previous r message (0 = none).
    local_solver, local_time_limit, plan_limit
        ``enum`` (exact enumeration, CP-SAT above ``plan_limit`` plans) or ``cpsat``, and the
        CP-SAT time limit (s).
    seed
        Seed of DSA, MGM-2 offers, asynchrony, loss and sensing noise.
    """

    observation: str = "full"
    rule: str = "mgm"
    mode: str = "online"
    replan_every: int = 6
    period: int = 1
    event_threshold: int = 0
    dsa_probability: float = 0.7
    max_rounds: int = 10
    reserve_rounds: int | None = None
    sensing_noise: float = 0.05
    sensing_delay: int = 1
    sensing_range: float = 1.5
    latency: int = 0
    loss: float = 0.0
    activation: float = 1.0
    offer_probability: float = 0.5
    pair_candidates: int = 8
    damping: float = 0.5
    local_solver: str = "enum"
    local_time_limit: float = 5.0
    plan_limit: int = 200_000
    seed: int = 0

    def __post_init__(self) -> None:
        self._check_names()
        if min(self.period, self.max_rounds, self.replan_every, self.pair_candidates) < 1:
            raise ConfigError(
                "period, max_rounds, replan_every and pair_candidates must be ≥ 1",
                field="method",
                fix="raise the value",
            )
        if (
            min(self.sensing_delay, self.latency, self.event_threshold, self.reserve_rounds or 0)
            < 0
        ):
            raise ConfigError(
                "sensing_delay, latency, event_threshold, reserve_rounds must be ≥ 0",
                field="method",
                fix="use a value ≥ 0",
            )
        probs = (
            self.dsa_probability,
            self.sensing_noise,
            self.loss,
            self.activation,
            self.offer_probability,
            self.damping,
        )
        if not all(0 <= p <= 1 for p in probs) or self.activation == 0:
            raise ConfigError(
                "probabilities must be in [0, 1] (activation > 0)",
                field="method",
                fix="use a value in [0, 1]",
            )

    def _check_names(self) -> None:
        for name, value, allowed in (
            ("observation", self.observation, METHODS),
            ("rule", self.rule, RULES),
            ("mode", self.mode, MODES),
            ("local_solver", self.local_solver, ("enum", "cpsat")),
        ):
            if value not in allowed:
                raise ConfigError(
                    f"unknown {name} {value!r}", field=name, fix=f"use one of {', '.join(allowed)}"
                )
        if self.mode == "offline" and self.observation == "sensing":
            raise ConfigError(
                "offline, nothing has run yet, so sensing has nothing to observe",
                field="observation",
                fix="use mode online with sensing",
            )

    @classmethod
    def keys(cls) -> set[str]:
        return {f.name for f in fields(cls)}

    @property
    def label(self) -> str:
        extra = f"-P{self.period}" if self.observation == "periodic" else ""
        return f"{self.observation}{extra}/{self.rule}"

    @property
    def patience(self) -> int:
        return self.period if self.observation == "periodic" else 1


@dataclass
class RunState:
    """Everything the rounds share: true plans, beliefs, network, energy books, clock."""

    inst: SwarmInstance
    config: MethodConfig
    plan: list[int | None]
    beliefs: list[list[int | None]]
    ledger: Ledger
    net: Network
    world: Executor
    slot: int = 0
    round: int = 0
    refreshed: dict[tuple[int, int], int] = field(default_factory=dict)
    last_sent: dict[tuple[int, int], tuple] = field(default_factory=dict)
    future_reserve: list[int] = field(default_factory=list)
    obs_count: int = 0
    observed: list[tuple[int, int, int]] = field(default_factory=list)
    solve_times: list[float] = field(default_factory=list)
    plan_cache: dict[tuple, DevicePlans | None] = field(default_factory=dict)
    listings: dict[tuple, tuple | None] = field(default_factory=dict)
    memory: dict = field(default_factory=dict)
    inbox: list[list] = field(default_factory=list)

    @property
    def online(self) -> bool:
        return self.config.mode == "online"

    def rng(self, *key: int) -> np.random.Generator:
        """A generator seeded by the config seed and ``key`` (order-free determinism)."""
        return np.random.default_rng([self.config.seed, *key])

    # ------------------------------------------------------------------ energy
    def epoch_slots(self) -> list[int]:
        """Slots of the later re-planning epochs (online)."""
        K = self.config.replan_every
        return list(range(self.slot + K, self.inst.slots, K)) if self.online else []

    def reserve(self, i: int, lookahead: int = 0) -> list[int]:
        """Overhead set aside per slot: spent now + ``lookahead``, and later negotiations."""
        r = [0] * self.inst.slots
        r[self.slot] = self.ledger.charged[i][self.slot] + lookahead
        for t in self.epoch_slots():
            r[t] = self.future_reserve[i]
        return r

    def lookahead(self, i: int, rounds_left: int) -> int:
        cap = self.config.reserve_rounds
        return min(rounds_left, cap if cap is not None else rounds_left) * worst_round(self, i)

    def negotiation_cost(self, i: int) -> int:
        """Worst-case overhead of one whole negotiation (observation plus every round)."""
        return observation_cost(self, i) + self.lookahead(i, self.config.max_rounds)

    def update_slack(self, i: int) -> None:
        """What device ``i`` may still spend now without breaking its plan (the budget)."""
        levels = levels_from(
            self.inst, i, self.plan, self.slot, self.world.store[i], self.reserve(i)
        )
        self.ledger.slack[i] = max(0, min(levels) - self.inst.devices[i].e_min)

    def send(self, msg) -> bool:
        return self.net.send(msg, self.slot, self.round)

    def receive(self, i: int, kind: type) -> list:
        """Messages of type ``kind`` delivered to ``i`` by now (others wait in its inbox)."""
        if not self.inbox:
            self.inbox = [[] for _ in self.inst.devices]
        self.inbox[i] += self.net.receive(i, self.slot, self.round)
        out = [m for m in self.inbox[i] if isinstance(m, kind)]
        self.inbox[i] = [m for m in self.inbox[i] if not isinstance(m, kind)]
        return out

    def known_done(self, i: int) -> frozenset[int]:
        """Device ``i``'s subtasks that ran (so completed): it knows its own past."""
        return frozenset(k for k in self.inst.subtasks_of[i] if self.world.ran[k] is not None)

    # ---------------------------------------------------------- local solves
    def view(self, i: int) -> list[int | None]:
        """Device ``i``'s belief with its own current plan in place."""
        belief = list(self.beliefs[i])
        for k in self.inst.subtasks_of[i]:
            belief[k] = self.plan[k]
        return belief

    def plans_of(self, i: int, lookahead: int) -> DevicePlans | None:
        """Feasible plans of device ``i`` now (cached: they depend on energy, not beliefs)."""
        own = tuple(self.world.ran[k] for k in self.inst.subtasks_of[i])
        reserve = tuple(self.reserve(i, lookahead))
        key = (i, self.slot, self.world.store[i], reserve, own)
        if key not in self.plan_cache:
            fixed: list[int | None] = [None] * len(self.inst.subtasks)
            for k in self.inst.subtasks_of[i]:
                fixed[k] = self.world.ran[k]
            list_key = (i, self.slot, own)
            if list_key not in self.listings:
                self.listings[list_key] = list_plans(
                    self.inst, i, fixed, self.slot, self.config.plan_limit
                )
            listing = self.listings[list_key]
            self.plan_cache[key] = (
                None
                if listing is None
                else device_plans(
                    self.inst, i, fixed, self.slot, self.world.store[i], reserve, listing=listing
                )
            )
        return self.plan_cache[key]

    def respond(self, i: int, rounds_left: int) -> tuple[list[int | None], int]:
        """Best response of device ``i`` to its beliefs, and its gain in Φ."""
        t = time.perf_counter()
        view = self.view(i)
        lookahead = self.lookahead(i, rounds_left)
        dp = self.plans_of(i, lookahead) if self.config.local_solver == "enum" else None
        if dp is not None and len(dp.plans) == 0:  # the reserve leaves no plan: keep this one
            self.solve_times.append(time.perf_counter() - t)
            return view, 0
        if dp is None:
            cand = self._respond_cpsat(i, view, lookahead)
            gain = score(self.inst, cand).objective - score(self.inst, view).objective
        else:
            values = evaluate(self.inst, dp.free, dp.plans, view, self.known_done(i))
            current = row_of(dp, view)
            best = best_row(values, current)
            now = values[current] if current is not None else self.value_of(i, dp, view)
            cand, gain = apply_row(dp, best, view), int(values[best] - now)
        self.solve_times.append(time.perf_counter() - t)
        return cand, gain

    def value_of(self, i: int, dp: DevicePlans, view: list[int | None]) -> int:
        row = np.array([[-1 if view[k] is None else view[k] for k in dp.free]], dtype=np.int64)
        return int(evaluate(self.inst, dp.free, row, view, self.known_done(i))[0])

    def _respond_cpsat(self, i: int, view: list[int | None], lookahead: int) -> list[int | None]:
        fixed = list(view)
        for k in self.inst.subtasks_of[i]:
            fixed[k] = self.world.ran[k]
        m = build_model(
            self.inst,
            [i],
            fixed=fixed,
            reserve={i: self.reserve(i, lookahead)},
            hint=view,
            start_slot=self.slot,
            store={i: self.world.store[i]},
            known_done=self.known_done(i),
        )
        cfg = self.config
        out = solve_model(m, "cpsat", cfg.local_time_limit, deterministic_time=cfg.local_time_limit)
        if out.objective is None:
            return view
        cand = plan_from_values(m, out.values, view)
        return cand if score(self.inst, cand).objective > score(self.inst, view).objective else view

    def adopt(self, i: int, cand: list[int | None]) -> None:
        for k in self.inst.subtasks_of[i]:
            self.plan[k] = cand[k]
        self.update_slack(i)


def worst_round(state: RunState, i: int) -> int:
    """Upper bound on the overhead units device ``i`` spends in one round (sending and receiving)."""
    key = ("worst", i)
    if key in state.memory:
        return state.memory[key]
    inst, cfg = state.inst, state.config
    mj = 0.0
    per_neighbour = 0
    big = 10 * (sum(s.utility for s in inst.subtasks) + sum(sum(c.weight) for c in inst.cells))
    for j in sorted(inst.coupled_sets[i]):
        sizes = []
        if cfg.observation in ("full", "periodic", "event"):
            own = list(inst.subtasks_of[i])
            sizes.append(max_plan_bytes(i, j, 10**6, own, inst.slots))
        if cfg.rule in ("mgm", "mgm2"):
            sizes.append(len(encode(GainMessage(i, j, 10**6, big))))
        if cfg.rule == "mgm2":
            # an offer carries the offerer's plan and its beliefs about its neighbourhood
            ctx = [k for n in inst.coupled_sets[i] for k in inst.subtasks_of[n]]
            sizes.append(4 * max_plan_bytes(i, j, 10**6, own_plus(inst, i, ctx), inst.slots))
        if cfg.rule == "maxsum":
            sizes.append(3 * max_plan_bytes(i, j, 10**6, list(inst.subtasks_of[i]), inst.slots))
            sizes.append(2 * len(encode(UtilityMessage(i, j, 10**6, 10**6, 10**6, (big,) * 3))))
        for b in sizes:
            send, _, _ = frame_energy(inst, b, i, j)
            _, _, recv = frame_energy(inst, b, j, i)
            mj += send + recv
            per_neighbour += 2
    # charges are cumulative and rounded up once, so one unit covers all rounding
    units = math.ceil(mj / inst.radio.unit_mj) + (1 if per_neighbour else 0)
    state.memory[key] = units
    return units


def observation_cost(state: RunState, i: int) -> int:
    """Energy of one sensing sweep: every coupled neighbour within range, once."""
    inst, cfg = state.inst, state.config
    if cfg.observation != "sensing":
        return 0
    (x, y) = inst.devices[i].position
    near = [
        j
        for j in inst.coupled_sets[i]
        if math.hypot(x - inst.devices[j].position[0], y - inst.devices[j].position[1])
        <= cfg.sensing_range
    ]
    return len(near) * inst.devices[i].obs_energy


def own_plus(inst: SwarmInstance, i: int, others: list[int]) -> list[int]:
    return list(inst.subtasks_of[i]) + others


@dataclass
class RunResult:
    """Outcome of one distributed run, executed.

    Parameters
    ----------
    plan
        The final plans (what the devices intended at the end).
    execution
        What ran (:class:`~.simulator.Execution`, with the per-device battery trace).
    rounds, epochs, converged
        Rounds in total, negotiations, and whether every negotiation converged.
    trace
        One row per round: ``slot, round, objective, messages, bytes, suppressed, lost``.
    messages, bytes
        Messages and payload bytes per kind; ``frame_bytes`` adds headers and acks.
    suppressed, suppressed_rx, lost
        Frames not sent for energy, dropped by a receiver for energy, lost in the air.
    overhead, overhead_per_slot
        Overhead energy (units) per device, and per device and slot.
    """

    config: MethodConfig
    plan: Plan
    execution: Execution
    rounds: int
    epochs: int
    converged: bool
    trace: list[dict]
    messages: dict[str, int]
    bytes: dict[str, int]
    frame_bytes: int
    suppressed: int
    suppressed_rx: int
    suppressed_by_kind: dict[str, int]
    lost: int
    overhead: list[int]
    overhead_per_slot: list[list[int]]
    obs_count: int
    staleness: float
    belief_error: float
    solve_times: list[float]
    round_times: list[float]
    wall_s: float
    observed: list[tuple[int, int, int]]


def new_state(inst: SwarmInstance, config: MethodConfig) -> RunState:
    """A fresh run: nothing planned, nothing believed, nothing spent, the world at slot 0."""
    n = len(inst.devices)
    if config.rule == "maxsum" and (bad := rules.maxsum_unreachable(inst)):
        raise ConfigError(
            f"Max-Sum factor over devices {bad[0]} has a host that cannot reach them all",
            field="rule",
            fix="use mgm, mgm2 or dsa on this instance",
        )
    ledger = Ledger(inst)
    state = RunState(
        inst,
        config,
        plan=[None] * len(inst.subtasks),
        beliefs=[[None] * len(inst.subtasks) for _ in range(n)],
        ledger=ledger,
        net=Network(
            inst, ledger, config.loss, config.latency, config.seed, config.mode == "online"
        ),
        world=Executor(inst),
    )
    state.refreshed = {(i, j): 0 for i in range(n) for j in inst.coupled_sets[i]}
    state.future_reserve = [state.negotiation_cost(i) for i in range(n)]
    return state


def run_distributed(inst: SwarmInstance, config: MethodConfig) -> RunResult:
    """Negotiate and execute (module docstring); return the books and what ran."""
    start = time.perf_counter()
    n = len(inst.devices)
    state = new_state(inst, config)
    ledger = state.ledger
    spent_most = [0] * n
    books = _Books()
    epochs = range(0, inst.slots, config.replan_every) if state.online else [0]
    converged = True
    for t in range(inst.slots):
        if t in epochs:
            converged &= _negotiate(state, rules.STEPS[config.rule], books, start, spent_most)
        state.world.step(state.plan, [ledger.charged[i][t] for i in range(n)])
        state.slot = min(t + 1, inst.slots - 1)
    ex = state.world.result()
    net = state.net
    return RunResult(
        config=config,
        plan=tuple(state.plan),
        execution=ex,
        rounds=state.round,
        epochs=len(epochs),
        converged=converged,
        trace=books.trace,
        messages=dict(net.messages),
        bytes=dict(net.sizes),
        frame_bytes=net.frame_bytes,
        suppressed=net.suppressed,
        suppressed_rx=net.suppressed_rx,
        suppressed_by_kind=dict(net.suppressed_by_kind),
        lost=net.lost,
        overhead=[ledger.total(i) for i in range(n)],
        overhead_per_slot=[list(r) for r in ledger.charged],
        obs_count=state.obs_count,
        staleness=float(np.mean(books.ages)) if books.ages else 0.0,
        belief_error=float(np.mean(books.errors)) if books.errors else 0.0,
        solve_times=state.solve_times,
        round_times=books.round_times,
        wall_s=time.perf_counter() - start,
        observed=state.observed,
    )


@dataclass
class _Books:
    trace: list[dict] = field(default_factory=list)
    ages: list[int] = field(default_factory=list)
    errors: list[float] = field(default_factory=list)
    round_times: list[float] = field(default_factory=list)


def _start_epoch(state: RunState) -> None:
    """Past fixed as it ran: a planned start that did not happen is open again."""
    for k, s in enumerate(state.plan):
        if s is not None and s < state.slot and state.world.ran[k] != s:
            state.plan[k] = None
        if state.world.ran[k] is not None:
            state.plan[k] = state.world.ran[k]
    for i in range(len(state.inst.devices)):
        state.update_slack(i)


def _negotiate(state: RunState, step, books: _Books, start: float, spent_most: list[int]) -> bool:
    """One negotiation at ``state.slot``; ``True`` if it converged before ``max_rounds``."""
    cfg, inst = state.config, state.inst
    n = len(inst.devices)
    _start_epoch(state)
    if state.slot == 0:  # round 0: neighbours believed idle, no messages
        for i in range(n):
            cand, gain = state.respond(i, cfg.max_rounds + 1)
            if gain > 0:
                state.adopt(i, cand)
        books.trace.append(_trace_row(state, start))
    quiet, converged = 0, False
    for r in range(1, cfg.max_rounds + 1):
        t_round = time.perf_counter()
        state.round += 1
        active = [
            cfg.activation >= 1 or state.rng(1, state.round, i).random() < cfg.activation
            for i in range(n)
        ]
        exchange(state, r, active)
        books.ages += [state.round - 1 - v for v in state.refreshed.values()]
        books.errors.append(_belief_error(state))
        moved_or_gain = step(state, active, cfg.max_rounds - r + 1)
        books.round_times.append(time.perf_counter() - t_round)
        books.trace.append(_trace_row(state, start))
        quiet = 0 if moved_or_gain else quiet + 1
        if quiet >= cfg.patience:
            converged = True
            break
    _release(state, spent_most)
    return converged


def _release(state: RunState, spent_most: list[int]) -> None:
    """Re-solve with the energy actually spent (module docstring, "released").

    Later negotiations are then expected to cost what the dearest one so far did.
    """
    for i in range(len(state.inst.devices)):
        spent_most[i] = max(spent_most[i], state.ledger.charged[i][state.slot])
        state.future_reserve[i] = spent_most[i]
    for i in range(len(state.inst.devices)):
        dp = state.plans_of(i, 0) if state.config.local_solver == "enum" else None
        if dp is None or len(dp.plans) == 0:
            state.update_slack(i)
            continue
        view = state.view(i)
        rows = np.ones(len(dp.plans), dtype=bool)
        if state.inst.coupled_sets[i]:
            for c, k in enumerate(dp.free):  # only add: keep every planned start
                if view[k] is not None:
                    rows &= dp.plans[:, c] == view[k]
        idx = np.flatnonzero(rows)
        if len(idx) == 0:
            state.update_slack(i)
            continue
        values = evaluate(state.inst, dp.free, dp.plans[idx], view, state.known_done(i))
        now = state.value_of(i, dp, view)
        best = int(np.argmax(values))
        if values[best] > now:
            state.adopt(i, apply_row(dp, int(idx[best]), view))
        else:
            state.update_slack(i)


def _belief_error(state: RunState) -> float:
    """Share of coupled neighbours' subtasks whose believed start differs from the true one."""
    wrong = total = 0
    for i, nbrs in enumerate(state.inst.coupled_sets):
        for j in nbrs:
            for k in state.inst.subtasks_of[j]:
                total += 1
                wrong += state.beliefs[i][k] != state.plan[k]
    return wrong / total if total else 0.0


def _trace_row(state: RunState, start: float) -> dict:
    net = state.net
    return {
        "slot": state.slot,
        "round": state.round,
        "time_s": round(time.perf_counter() - start, 4),
        "objective": score(state.inst, state.plan).objective,
        "violations": score(state.inst, state.plan).dropped,
        "messages": net.total_messages,
        "bytes": net.total_bytes,
        "suppressed": net.suppressed + net.suppressed_rx,
        "lost": net.lost,
    }


__all__ = ["ConfigError", "MethodConfig", "PlanMessage", "RunResult", "run_distributed"]
