"""Update rules: DSA, MGM, MGM-2 and Max-Sum, all through the same message layer.

Each rule is one function ``step(state, active, rounds_left) -> bool`` run once per round
after the observation method; it returns whether anything could still change (a positive gain
or a move), which drives convergence. Only *active* devices (asynchrony) solve and send; every
message goes through :class:`~.network.Network`, so all rules' messages and bytes are counted
the same way, and a message that is lost, late or suppressed is simply missing.

- **DSA** (variant B): a device with a positive gain moves with probability ``p``. No
  messages.
- **MGM**: every active device sends its gain to each coupled neighbour; it moves if its gain
  is positive and beats every neighbour's gain *received this round* (ties to the lower id). A
  missing gain means "do not move" (issue 17: reading it as 0 let two neighbours move at
  once).
- **MGM-2** (Maheswaran et al. 2004, coordinated pairs): an active device becomes an
  *offerer* with probability ``offer_probability`` and sends an offer (its plan and its
  beliefs about its other neighbours) to one random coupled neighbour. A non-offerer evaluates
  its offers: the best *pair move* over the two devices' ``pair_candidates`` best plans each
  (best responses to the partner's current plan and to the partner idle, so a restricted
  2-opt, exact on the pairs it scores), and accepts the best offer whose joint gain beats its
  own unilateral gain. Gains (joint for committed pairs) go to all coupled neighbours; a
  committed pair moves only if both partners' neighbourhoods let it (each confirms to the
  other), an uncommitted device follows MGM.
- **Max-Sum** on the factor graph of Φ (:mod:`.factors`): each device's domain is three
  candidate plans (idle, current, best response to its beliefs), sent to factor hosts in a
  :class:`~.messages.DomainMessage` when they change. Each round is one cycle: q messages
  (variable → factor) then r messages (factor → variable, damped), then every device takes
  the candidate maximising its unary utility plus the r messages. Anytime, not monotone.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from formulation.distributed.factors import Factor, factor_graph, unreachable_scopes
from formulation.distributed.instance import SwarmInstance
from formulation.distributed.local import IDLE, apply_row, evaluate, row_of
from formulation.distributed.messages import (
    AcceptMessage,
    ConfirmMessage,
    DomainMessage,
    GainMessage,
    OfferMessage,
    UtilityMessage,
)

if TYPE_CHECKING:
    from formulation.distributed.algorithm import RunState


def _beats(g_i: int, i: int, g_j: int, j: int) -> bool:
    return g_i > g_j or (g_i == g_j and i < j)


# --------------------------------------------------------------------------- DSA
def dsa_step(state: RunState, active: Sequence[bool], rounds_left: int) -> bool:
    any_gain = False
    for i in range(len(state.inst.devices)):
        if not active[i]:
            continue
        cand, gain = state.respond(i, rounds_left)
        any_gain |= gain > 0
        if gain > 0 and state.rng(3, state.round, i).random() < state.config.dsa_probability:
            state.adopt(i, cand)
    return any_gain


# --------------------------------------------------------------------------- MGM
def _announce(state: RunState, active: Sequence[bool], gains: Sequence[int]) -> list[dict]:
    """Send every active device's gain to its coupled neighbours; return what each heard."""
    n = len(state.inst.devices)
    for i in range(n):
        if active[i]:
            for j in sorted(state.inst.coupled_sets[i]):
                state.send(GainMessage(i, j, state.round, gains[i]))
    heard: list[dict[int, int]] = [{} for _ in range(n)]
    for j in range(n):
        for msg in state.receive(j, GainMessage):
            if msg.round == state.round:
                heard[j][msg.sender] = msg.gain
    return heard


def _wins(state: RunState, i: int, gain: int, heard: dict[int, int], skip: int = -1) -> bool:
    """Gain beats every coupled neighbour's gain heard this round; missing = do not move."""
    return all(
        j in heard and _beats(gain, i, heard[j], j) for j in state.inst.coupled_sets[i] if j != skip
    )


def mgm_step(state: RunState, active: Sequence[bool], rounds_left: int) -> bool:
    n = len(state.inst.devices)
    cands: list[list | None] = [None] * n
    gains = [0] * n
    for i in range(n):
        if active[i]:
            cands[i], gains[i] = state.respond(i, rounds_left)
    heard = _announce(state, active, gains)
    movers = [
        i for i in range(n) if active[i] and gains[i] > 0 and _wins(state, i, gains[i], heard[i])
    ]
    for i in movers:
        cand = cands[i]
        assert cand is not None
        state.adopt(i, cand)
    return max(gains) > 0


# ------------------------------------------------------------------------- MGM-2
def _top_rows(state: RunState, i: int, view: list, rounds_left: int, m: int) -> np.ndarray | None:
    dp = state.plans_of(i, state.lookahead(i, rounds_left))
    if dp is None or len(dp.plans) == 0:
        return None
    values = evaluate(state.inst, dp.free, dp.plans, view, state.known_done(i))
    order = np.argsort(-values, kind="stable")[:m]
    current = row_of(dp, view)
    return np.unique(np.append(order, [current] if current is not None else []).astype(int))


def pair_move(
    state: RunState, i: int, j: int, context: list, rounds_left: int
) -> tuple[list, int] | None:
    """Best joint move of ``i`` and ``j`` over their best plans each (module docstring)."""
    inst, m = state.inst, state.config.pair_candidates
    li, lj = state.lookahead(i, rounds_left), state.lookahead(j, rounds_left)
    dpi, dpj = state.plans_of(i, li), state.plans_of(j, lj)
    if dpi is None or dpj is None or not len(dpi.plans) or not len(dpj.plans):
        return None
    idle_j, idle_i = list(context), list(context)
    for k in inst.subtasks_of[j]:
        idle_j[k] = state.world.ran[k]
    for k in inst.subtasks_of[i]:
        idle_i[k] = state.world.ran[k]
    rows_i = _union(
        _top_rows(state, i, context, rounds_left, m), _top_rows(state, i, idle_j, rounds_left, m)
    )
    rows_j = _union(
        _top_rows(state, j, context, rounds_left, m), _top_rows(state, j, idle_i, rounds_left, m)
    )
    if rows_i is None or rows_j is None:
        return None
    pairs = list(itertools.product(rows_i, rows_j))
    joint = np.array([np.concatenate([dpi.plans[a], dpj.plans[b]]) for a, b in pairs])
    free = dpi.free + dpj.free
    known = state.known_done(i) | state.known_done(j)
    values = evaluate(inst, free, joint, context, known)
    now_row = np.array([[IDLE if context[k] is None else context[k] for k in free]], dtype=np.int64)
    now = int(evaluate(inst, free, now_row, context, known)[0])
    best = int(np.argmax(values))
    a, b = pairs[best]
    plan = apply_row(dpj, int(b), apply_row(dpi, int(a), context))
    return plan, int(values[best]) - now


def _union(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    if a is None or b is None:
        return None
    return np.unique(np.concatenate([a, b]))


def _starts(inst: SwarmInstance, plan: Sequence[int | None], devices: Sequence[int]) -> tuple:
    return tuple((k, s) for d in devices for k in inst.subtasks_of[d] if (s := plan[k]) is not None)


def mgm2_step(state: RunState, active: Sequence[bool], rounds_left: int) -> bool:
    inst = state.inst
    n = len(inst.devices)
    cands: list[list | None] = [None] * n
    gains = [0] * n
    for i in range(n):
        if active[i]:
            cands[i], gains[i] = state.respond(i, rounds_left)
    offerer = _send_offers(state, active)
    partner, joint = _answer_offers(state, active, offerer, cands, gains, rounds_left)
    heard = _announce(state, active, gains)
    go = [
        active[i] and gains[i] > 0 and _wins(state, i, gains[i], heard[i], skip=partner.get(i, -1))
        for i in range(n)
    ]
    for i, j in partner.items():
        state.send(ConfirmMessage(i, j, state.round, go[i]))
    confirmed = {
        j: msg.go
        for j in range(n)
        for msg in state.receive(j, ConfirmMessage)
        if msg.round == state.round and partner.get(j) == msg.sender
    }
    moved = False
    for i in range(n):
        if i in partner:
            if go[i] and confirmed.get(i, False):
                state.adopt(i, joint[i])
                moved = True
        elif go[i]:
            cand = cands[i]
            assert cand is not None
            state.adopt(i, cand)
            moved = True
    return max(gains) > 0 or moved


def _send_offers(state: RunState, active: Sequence[bool]) -> dict[int, int]:
    inst, cfg = state.inst, state.config
    offerer: dict[int, int] = {}
    for i in range(len(inst.devices)):
        nbrs = sorted(inst.coupled_sets[i])
        rng = state.rng(4, state.round, i)
        if active[i] and nbrs and rng.random() < cfg.offer_probability:
            j = nbrs[int(rng.integers(len(nbrs)))]
            view = state.view(i)
            ctx = _starts(inst, view, [d for d in nbrs if d != j])
            if state.send(OfferMessage(i, j, state.round, _starts(inst, view, [i]), ctx)):
                offerer[i] = j
    return offerer


def _answer_offers(
    state: RunState,
    active: Sequence[bool],
    offerer: dict[int, int],
    cands: list,
    gains: list[int],
    rounds_left: int,
) -> tuple[dict[int, int], dict[int, list]]:
    """Receivers pick their best offer; committed partners get the joint plan and gain."""
    inst = state.inst
    n = len(inst.devices)
    offers: list[list[OfferMessage]] = [[] for _ in range(n)]
    for j in range(n):
        for msg in state.receive(j, OfferMessage):
            if msg.round == state.round:
                offers[j].append(msg)
    partner: dict[int, int] = {}
    joint: dict[int, list] = {}
    for j in range(n):
        if not active[j] or j in offerer or not offers[j]:
            continue
        best: tuple[int, OfferMessage, list] | None = None
        for off in offers[j]:
            ctx = state.view(j)
            for k in inst.subtasks_of[off.sender]:
                ctx[k] = None
            for k, s in (*off.starts, *off.context):
                if inst.subtasks[k].device != j:
                    ctx[k] = s
            found = pair_move(state, off.sender, j, ctx, rounds_left)
            if found and found[1] > gains[j] and (best is None or found[1] > best[0]):
                best = (found[1], off, found[0])
        if best is None:
            continue
        gain, off, plan = best
        i = off.sender
        if state.send(AcceptMessage(j, i, state.round, gain, _starts(inst, plan, [i]))):
            partner[j], joint[j], gains[j] = i, plan, gain
    for i in list(offerer):
        for msg in state.receive(i, AcceptMessage):
            if msg.round == state.round and partner.get(i) is None:
                plan = state.view(i)
                for k in inst.subtasks_of[i]:
                    plan[k] = state.world.ran[k]
                for k, s in msg.starts:
                    plan[k] = s
                partner[i], joint[i], gains[i] = msg.sender, plan, msg.gain
    return partner, joint


# ----------------------------------------------------------------------- Max-Sum
def maxsum_unreachable(inst: SwarmInstance) -> list[tuple[int, ...]]:
    """Factor scopes Max-Sum cannot serve (a host not a neighbour of its whole scope)."""
    return unreachable_scopes(inst, factor_graph(inst))


def _graph(state: RunState) -> tuple[list[Factor], list[list[Factor]]]:
    if "factors" not in state.memory:
        factors = factor_graph(state.inst)
        of: list[list[Factor]] = [[] for _ in state.inst.devices]
        for f in factors:
            for d in f.scope:
                of[d].append(f)
        state.memory["factors"] = (factors, of)
    return state.memory["factors"]


def _domain(state: RunState, i: int, rounds_left: int) -> tuple[tuple, ...]:
    inst = state.inst
    cand, _ = state.respond(i, rounds_left)
    idle = [
        state.world.ran[k] if k in inst.subtasks_of[i] else None for k in range(len(inst.subtasks))
    ]
    out: list[tuple] = []
    for plan in (idle, state.plan, cand):
        starts = _starts(inst, plan, [i])
        if starts not in out:
            out.append(starts)
    return tuple(out)


def _table(state: RunState, f: Factor, domains: Sequence[tuple[tuple, ...]]) -> dict[tuple, int]:
    key = ("table", f.id, tuple(domains))
    if key not in state.memory:
        table = {}
        for combo in itertools.product(*(range(len(d)) for d in domains)):
            plan: list[int | None] = [None] * len(state.inst.subtasks)
            for dom, c in zip(domains, combo, strict=True):
                for k, s in dom[c]:
                    plan[k] = s
            table[combo] = f.value(state.inst, plan)
        state.memory[key] = table
    return state.memory[key]


def maxsum_step(state: RunState, active: Sequence[bool], rounds_left: int) -> bool:
    inst, mem = state.inst, state.memory
    n = len(inst.devices)
    factors, of = _graph(state)
    ms = mem.setdefault("maxsum", {"dom": {}, "ver": {}, "known": {}, "q": {}, "r": {}})
    for i in range(n):  # domains, sent to the hosts of i's factors when they change
        if not active[i]:
            continue
        dom = _domain(state, i, rounds_left)
        if ms["dom"].get(i) != dom:
            ms["dom"][i], ms["ver"][i] = dom, ms["ver"].get(i, -1) + 1
            for h in sorted({f.host for f in of[i] if f.host != i}):
                state.send(DomainMessage(i, h, state.round, ms["ver"][i], dom))
    for h in range(n):
        for msg in state.receive(h, DomainMessage):
            ms["known"][(h, msg.sender)] = (msg.version, msg.candidates)
    _q_messages(state, active, factors, of, ms)
    _r_messages(state, active, factors, ms)
    moved = False
    for i in range(n):
        if not active[i] or i not in ms["dom"]:
            continue
        dom = ms["dom"][i]
        total = [_unary(state, i, of[i], dom, c) for c in range(len(dom))]
        for f in of[i]:
            if len(f.scope) > 1:
                r = ms["r"].get((f.id, i))
                if r is not None and r[0] == ms["ver"][i]:
                    total = [a + b for a, b in zip(total, r[1], strict=True)]
        choice = dom[int(np.argmax(total))]
        if choice != _starts(inst, state.plan, [i]):
            plan = list(state.plan)
            for k in inst.subtasks_of[i]:
                plan[k] = state.world.ran[k] if state.world.ran[k] is not None else None
            for k, s in choice:
                plan[k] = s
            state.adopt(i, plan)
            moved = True
    return moved


def _unary(state: RunState, i: int, mine: list[Factor], dom: tuple, c: int) -> int:
    plan: list[int | None] = [None] * len(state.inst.subtasks)
    for k, s in dom[c]:
        plan[k] = s
    return sum(f.value(state.inst, plan) for f in mine if f.scope == (i,))


def _q_messages(state: RunState, active, factors, of, ms) -> None:
    """Variable → factor: unary plus the other factors' r, normalised to a maximum of 0."""
    for i in range(len(state.inst.devices)):
        if not active[i] or i not in ms["dom"]:
            continue
        dom = ms["dom"][i]
        base = [_unary(state, i, of[i], dom, c) for c in range(len(dom))]
        for f in of[i]:
            if len(f.scope) == 1:
                continue
            q = list(base)
            for g in of[i]:
                r = ms["r"].get((g.id, i))
                if g.id != f.id and len(g.scope) > 1 and r is not None and r[0] == ms["ver"][i]:
                    q = [a + b for a, b in zip(q, r[1], strict=True)]
            top = max(q)
            q = [v - top for v in q]
            if f.host == i:
                ms["q"][(f.id, i)] = (ms["ver"][i], q)
            else:
                state.send(UtilityMessage(i, f.host, state.round, ms["ver"][i], f.id, tuple(q)))
    _file_utilities(state, factors, ms)


def _r_messages(state: RunState, active, factors: list[Factor], ms) -> None:
    """Factor → variable: max over the others' domains of table + their q (damped)."""
    damping = state.config.damping
    for f in factors:
        h = f.host
        if len(f.scope) == 1 or not active[h] or h not in ms["dom"]:
            continue
        domains, versions = [], []
        for d in f.scope:
            if d == h:
                domains.append(ms["dom"][h])
                versions.append(ms["ver"][h])
            elif (h, d) in ms["known"]:
                versions.append(ms["known"][(h, d)][0])
                domains.append(ms["known"][(h, d)][1])
            else:
                domains = []
                break
        if not domains:
            continue
        table = _table(state, f, domains)
        for pos, v in enumerate(f.scope):
            r = [-(10**9)] * len(domains[pos])
            for combo, value in table.items():
                total = value
                for p2, u in enumerate(f.scope):
                    if p2 != pos:
                        q = ms["q"].get((f.id, u))
                        if q is not None and q[0] == versions[p2]:
                            total += q[1][combo[p2]]
                r[combo[pos]] = max(r[combo[pos]], total)
            old = ms["r"].get((f.id, v))
            if old is not None and old[0] == versions[pos] and damping > 0:
                r = [round(damping * a + (1 - damping) * b) for a, b in zip(old[1], r, strict=True)]
            if v == h:
                ms["r"][(f.id, v)] = (versions[pos], r)
            else:
                state.send(UtilityMessage(h, v, state.round, versions[pos], f.id, tuple(r)))
    _file_utilities(state, factors, ms)


def _file_utilities(state: RunState, factors: list[Factor], ms) -> None:
    """A utility message to a factor's host is a q, to a scope member an r."""
    for d in range(len(state.inst.devices)):
        for msg in state.receive(d, UtilityMessage):
            if factors[msg.factor].host == d:
                ms["q"][(msg.factor, msg.sender)] = (msg.version, list(msg.values))
            else:
                ms["r"][(msg.factor, d)] = (msg.version, list(msg.values))


STEPS: dict[str, Callable[..., bool]] = {
    "dsa": dsa_step,
    "mgm": mgm_step,
    "mgm2": mgm2_step,
    "maxsum": maxsum_step,
}
