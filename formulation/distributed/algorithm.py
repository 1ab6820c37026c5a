"""Synchronous local best response over neighbour beliefs (SPEC 9; notes 4.2).

Round 0: every device solves its local model believing its neighbours idle (no messages).
Round ``r = 1..max_rounds``:

1. the observation method updates beliefs (:mod:`.observation`);
2. each device solves its local model (:func:`~.model.build_model` with itself free, the
   beliefs fixed, and the energy reserve of step 5) for the plan maximising Φ; its *gain* is
   Φ(new, beliefs) − Φ(current, beliefs), computed by :func:`~.plan.score`;
3. update rule. **MGM**: devices announce gains in :class:`~.messages.GainMessage` s; a device
   with a positive gain moves if it beats every neighbour's announced gain, ties going to the
   lower device id. With ``full`` exchange every device sends its gain to every neighbour every
   round (so MGM-full sends ``2 × rounds × directed pairs`` messages); with ``periodic`` and
   ``event`` only positive gains are sent (silence means "no gain", which loses nothing since
   a device without a positive gain never moves). MGM needs gain messages, so it is not
   offered with ``sensing`` or ``none``. **DSA**: a device with a positive gain moves with
   probability ``p`` (seeded by ``seed, round, device``);
4. convergence: stop after ``patience`` consecutive rounds in which no device had a positive
   gain (1 round for ``full``, ``event`` and ``none``; ``P`` for ``periodic``; ``delay + 1``
   for ``sensing``), or at ``max_rounds``;
5. energy: overhead (``ceil(bytes · tx_energy_per_kib / 1024)`` for sending plus
   ``obs_energy`` per observation) leaves the store at slot 0. Each local solve reserves the
   worst case still possible, ``spent + remaining rounds × worst per round``, capped by a
   budget that keeps the idle plan feasible; a device never sends or observes beyond its
   budget. The reserve only shrinks, so the final plan stays feasible for the real overhead.

With MGM and exact beliefs no two neighbours move together and each move's gain is exact
(every coupling joins neighbours), so Φ of the true plans never decreases (tested).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from easdst.errors import EasdstError
from formulation.distributed.backends import solve_model
from formulation.distributed.instance import SwarmInstance
from formulation.distributed.messages import (
    GainMessage,
    Mailbox,
    Message,
    encode,
    max_gain_bytes,
    max_plan_bytes,
)
from formulation.distributed.model import build_model, plan_from_values
from formulation.distributed.observation import METHODS, exchange
from formulation.distributed.plan import Plan, battery_levels, draw_per_slot, score

RULES = ("mgm", "dsa")


class ConfigError(EasdstError):
    """A bad method or study configuration."""


@dataclass(frozen=True)
class MethodConfig:
    """One distributed method: observation, update rule and their parameters.

    Parameters
    ----------
    observation
        ``full``, ``periodic``, ``event``, ``sensing`` or ``none``.
    rule
        ``mgm`` or ``dsa``.
    period
        Exchange period ``P`` in rounds (``periodic``).
    dsa_probability
        Probability ``p`` that a DSA device with a positive gain moves.
    max_rounds
        Cap on rounds after round 0.
    sensing_noise, sensing_delay, sensing_range
        Flip probability per observed slot, delay in rounds, range in the unit square.
    obs_budget
        Fraction of a device's idle slack it may spend on observation.
    local_solver, local_time_limit
        Back end (``cpsat`` or ``milp``) and time limit (s) of each local solve.
    seed
        Seed of DSA and of the sensing noise.
    """

    observation: str = "full"
    rule: str = "mgm"
    period: int = 1
    dsa_probability: float = 0.7
    max_rounds: int = 20
    sensing_noise: float = 0.05
    sensing_delay: int = 1
    sensing_range: float = 1.5
    obs_budget: float = 0.25
    local_solver: str = "cpsat"
    local_time_limit: float = 5.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.observation not in METHODS:
            raise ConfigError(
                f"unknown observation method {self.observation!r}",
                field="method",
                fix=f"use one of {', '.join(METHODS)}",
            )
        if self.rule not in RULES:
            raise ConfigError(
                f"unknown update rule {self.rule!r}", field="rule", fix="use mgm or dsa"
            )
        if self.rule == "mgm" and self.observation in ("sensing", "none"):
            raise ConfigError(
                f"MGM needs gain messages, which {self.observation!r} cannot send",
                field="rule",
                fix="use --rule dsa with sensing or none",
            )
        if self.period < 1 or self.max_rounds < 1 or self.sensing_delay < 0:
            raise ConfigError(
                "period and max_rounds must be ≥ 1, sensing_delay ≥ 0",
                field="method",
                fix="raise the value",
            )
        if not (0 <= self.dsa_probability <= 1 and 0 <= self.sensing_noise <= 1):
            raise ConfigError(
                "probabilities must be in [0, 1]", field="method", fix="use a value in [0, 1]"
            )

    @property
    def label(self) -> str:
        extra = f"-P{self.period}" if self.observation == "periodic" else ""
        return f"{self.observation}{extra}/{self.rule}"

    @property
    def patience(self) -> int:
        if self.observation == "periodic":
            return self.period
        if self.observation == "sensing":
            return self.sensing_delay + 1
        return 1


@dataclass
class RunState:
    """Everything the rounds share: true plans, beliefs, mailbox, energy books."""

    inst: SwarmInstance
    config: MethodConfig
    plan: list[int | None]
    beliefs: list[list[int | None]]
    mailbox: Mailbox
    history: list[Plan] = field(default_factory=list)
    last_sent: dict[tuple[int, int], tuple] = field(default_factory=dict)
    refreshed: dict[tuple[int, int], int] = field(default_factory=dict)
    obs_spent: list[int] = field(default_factory=list)
    obs_count: int = 0
    budget: list[int] = field(default_factory=list)
    suppressed: int = 0

    def tx_energy(self, i: int, extra_bytes: int = 0) -> int:
        rate = self.inst.devices[i].tx_energy_per_kib
        return math.ceil((self.mailbox.sent_bytes[i] + extra_bytes) * rate / 1024)

    def overhead(self, i: int) -> int:
        return self.tx_energy(i) + self.obs_spent[i]

    def try_send(self, msg: Message) -> bool:
        """Send unless it would take the sender over its energy budget."""
        size = len(encode(msg))
        i = msg.sender
        if self.tx_energy(i, size) + self.obs_spent[i] > self.budget[i]:
            self.suppressed += 1
            return False
        self.mailbox.send(msg)
        return True

    def try_observe(self, i: int) -> bool:
        cost = self.inst.devices[i].obs_energy
        obs_cap = int(self.config.obs_budget * self.budget[i])
        if self.obs_spent[i] + cost > obs_cap or self.overhead(i) + cost > self.budget[i]:
            return False
        self.obs_spent[i] += cost
        self.obs_count += 1
        return True


def idle_slack(inst: SwarmInstance, i: int) -> int:
    """Largest slot-0 overhead that keeps device ``i``'s idle plan feasible."""
    levels = battery_levels(
        inst,
        i,
        draw_per_slot(inst, i, [None] * len(inst.subtasks)),
        inst.planning_harvest(i),
        inst.devices[i].e0,
    )
    return max(0, min(levels) - inst.devices[i].e_min)


@dataclass
class RunResult:
    """Outcome of one distributed run (before execution)."""

    config: MethodConfig
    plan: Plan
    rounds: int
    converged: bool
    trace: list[dict]
    messages: dict[str, int]
    bytes: dict[str, int]
    overhead: list[int]
    obs_count: int
    staleness: float
    belief_error: float
    solve_times: list[float]
    wall_s: float
    suppressed: int


def _worst_per_round(state: RunState, i: int) -> tuple[int, int]:
    """Worst-case (tx energy units, observation units) device ``i`` can spend in one round."""
    inst, cfg = state.inst, state.config
    nbrs = sorted(inst.neighbour_sets[i])
    bytes_ = 0
    if cfg.observation in ("full", "periodic", "event"):
        max_gain = sum(s.utility for s in inst.subtasks) + sum(sum(c.weight) for c in inst.cells)
        for j in nbrs:
            bytes_ += max_plan_bytes(i, j, cfg.max_rounds, list(inst.subtasks_of[i]), inst.slots)
            if cfg.rule == "mgm":
                bytes_ += max_gain_bytes(i, j, cfg.max_rounds, max_gain)
    obs = len(nbrs) * inst.devices[i].obs_energy if cfg.observation == "sensing" else 0
    return bytes_, obs


def _reserve(state: RunState, i: int, remaining: int) -> int:
    """Energy to set aside at slot 0 for what device ``i`` may still spend (module step 5)."""
    worst_bytes, worst_obs = _worst_per_round(state, i)
    tx = state.tx_energy(i, remaining * worst_bytes)
    obs_cap = int(state.config.obs_budget * state.budget[i])
    obs = min(obs_cap, state.obs_spent[i] + remaining * worst_obs)
    return min(state.budget[i], tx + obs)


def _local_best(state: RunState, i: int, remaining: int) -> tuple[list, float]:
    cfg, inst = state.config, state.inst
    belief = list(state.beliefs[i])
    for k in inst.subtasks_of[i]:
        belief[k] = state.plan[k]
    m = build_model(
        inst, [i], fixed=belief, reserve={i: _reserve(state, i, remaining)}, hint=belief
    )
    out = solve_model(
        m,
        cfg.local_solver,
        time_limit=cfg.local_time_limit,
        deterministic_time=cfg.local_time_limit,
    )
    if out.objective is None:
        return belief, out.runtime_s  # no better plan found: keep the current one
    return plan_from_values(m, out.values, belief), out.runtime_s


def _gain(state: RunState, i: int, candidate: list) -> int:
    belief = list(state.beliefs[i])
    for k in state.inst.subtasks_of[i]:
        belief[k] = state.plan[k]
    return score(state.inst, candidate).objective - score(state.inst, belief).objective


def _movers(state: RunState, r: int, gains: list[int]) -> list[int]:
    cfg, inst = state.config, state.inst
    n = len(inst.devices)
    if cfg.rule == "dsa":
        return [
            i
            for i in range(n)
            if gains[i] > 0
            and np.random.default_rng([cfg.seed, r, i]).random() < cfg.dsa_probability
        ]
    for i in range(n):
        for j in sorted(inst.neighbour_sets[i]):
            if cfg.observation == "full" or gains[i] > 0:
                state.try_send(GainMessage(i, j, r, gains[i]))
    heard: list[dict[int, int]] = [{} for _ in range(n)]
    for j in range(n):
        for msg in state.mailbox.receive(j):
            assert isinstance(msg, GainMessage)
            heard[j][msg.sender] = msg.gain
    return [
        i
        for i in range(n)
        if gains[i] > 0
        and all(
            gains[i] > g or (gains[i] == g and i < j)
            for j in inst.neighbour_sets[i]
            for g in [heard[i].get(j, 0)]
        )
    ]


def run_distributed(inst: SwarmInstance, config: MethodConfig) -> RunResult:
    """Run the rounds of the module docstring; return the true plans and the books."""
    start = time.perf_counter()
    n = len(inst.devices)
    state = RunState(
        inst,
        config,
        plan=[None] * len(inst.subtasks),
        beliefs=[[None] * len(inst.subtasks) for _ in range(n)],
        mailbox=Mailbox(n),
        obs_spent=[0] * n,
        budget=[idle_slack(inst, i) for i in range(n)],
    )
    state.refreshed = {(i, j): -1 for i in range(n) for j in inst.neighbour_sets[i]}
    solve_times: list[float] = []
    for i in range(n):  # round 0: neighbours believed idle
        cand, dt = _local_best(state, i, config.max_rounds + 1)
        solve_times.append(dt)
        for k in inst.subtasks_of[i]:
            state.plan[k] = cand[k]
    state.history.append(tuple(state.plan))
    trace = [_trace_row(state, 0, start)]
    ages: list[int] = []
    errors: list[float] = []
    quiet, rounds, converged = 0, 0, False
    for r in range(1, config.max_rounds + 1):
        rounds = r
        exchange(state, r)
        ages += [r - 1 - v for v in state.refreshed.values()]
        errors.append(_belief_error(state))
        gains = [0] * n
        cands: list[list] = [[] for _ in range(n)]
        for i in range(n):
            cands[i], dt = _local_best(state, i, config.max_rounds - r + 1)
            solve_times.append(dt)
            gains[i] = _gain(state, i, cands[i])
        for i in _movers(state, r, gains):
            for k in inst.subtasks_of[i]:
                state.plan[k] = cands[i][k]
        state.history.append(tuple(state.plan))
        trace.append(_trace_row(state, r, start))
        quiet = quiet + 1 if max(gains) <= 0 else 0
        if quiet >= config.patience:
            converged = True
            break
    return RunResult(
        config=config,
        plan=tuple(state.plan),
        rounds=rounds,
        converged=converged,
        trace=trace,
        messages=dict(state.mailbox.messages),
        bytes=dict(state.mailbox.sizes),
        overhead=[state.overhead(i) for i in range(n)],
        obs_count=state.obs_count,
        staleness=float(np.mean(ages)) if ages else 0.0,
        belief_error=float(np.mean(errors)) if errors else 0.0,
        solve_times=solve_times,
        wall_s=time.perf_counter() - start,
        suppressed=state.suppressed,
    )


def _belief_error(state: RunState) -> float:
    """Share of neighbour subtasks whose believed start differs from the true one."""
    wrong = total = 0
    for i, nbrs in enumerate(state.inst.neighbour_sets):
        for j in nbrs:
            for k in state.inst.subtasks_of[j]:
                total += 1
                wrong += state.beliefs[i][k] != state.plan[k]
    return wrong / total if total else 0.0


def _trace_row(state: RunState, r: int, start: float) -> dict:
    sc = score(state.inst, state.plan)
    return {
        "round": r,
        "time_s": round(time.perf_counter() - start, 4),
        "objective": sc.objective,
        "violations": sc.dropped,
        "messages": state.mailbox.total_messages,
        "bytes": state.mailbox.total_bytes,
    }
