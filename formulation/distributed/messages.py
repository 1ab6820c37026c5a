"""Messages between devices, serialised to bytes with msgpack (SPEC 9: real bytes).

Every message any algorithm sends is one of these objects, packed with :func:`encode`; a
receiver reads only :func:`decode` of those bytes, and the payload size is ``len`` of them (no
abstract units as in pyDCOP's ``msg_size``). The radio adds its frame header and the
acknowledgement on top (:mod:`.network`), so every algorithm's bytes are counted the same way.

Wire format (a msgpack array): ``[kind, sender, receiver, round, payload]`` with

| kind | class | payload |
|---|---|---|
| 0 | :class:`PlanMessage` | flat ``[subtask, start, ...]`` of the sender's running subtasks |
| 1 | :class:`GainMessage` | integer gain of Φ (MGM, MGM-2) |
| 2 | :class:`OfferMessage` | ``[own starts flat, believed starts of the offerer's other neighbours flat]`` (MGM-2) |
| 3 | :class:`AcceptMessage` | ``[joint gain, offerer's new starts flat]`` (MGM-2) |
| 4 | :class:`ConfirmMessage` | ``1`` go / ``0`` no-go (MGM-2) |
| 5 | :class:`DomainMessage` | ``[version, candidate plans as flat start lists]`` (Max-Sum) |
| 6 | :class:`UtilityMessage` | ``[version, factor, values...]`` (Max-Sum q or r) |
"""

from __future__ import annotations

from dataclasses import dataclass

import msgpack

Starts = tuple[tuple[int, int], ...]


def _flat(starts: Starts) -> list[int]:
    return [v for pair in starts for v in pair]


def _pairs(flat: list[int]) -> Starts:
    return tuple((flat[n], flat[n + 1]) for n in range(0, len(flat), 2))


@dataclass(frozen=True)
class PlanMessage:
    """A device's current plan: start slot of each of its running subtasks."""

    sender: int
    receiver: int
    round: int
    starts: Starts


@dataclass(frozen=True)
class GainMessage:
    """A device's best improvement of Φ this round (MGM; the pair's joint gain in MGM-2)."""

    sender: int
    receiver: int
    round: int
    gain: int


@dataclass(frozen=True)
class OfferMessage:
    """MGM-2: the offerer's plan and its beliefs about its other neighbours' plans."""

    sender: int
    receiver: int
    round: int
    starts: Starts
    context: Starts


@dataclass(frozen=True)
class AcceptMessage:
    """MGM-2: the receiver accepts an offer with this joint gain and the offerer's new plan."""

    sender: int
    receiver: int
    round: int
    gain: int
    starts: Starts


@dataclass(frozen=True)
class ConfirmMessage:
    """MGM-2: a committed partner says whether its neighbourhood lets the pair move."""

    sender: int
    receiver: int
    round: int
    go: bool


@dataclass(frozen=True)
class DomainMessage:
    """Max-Sum: the sender's candidate plans (its variable's domain), with a version number."""

    sender: int
    receiver: int
    round: int
    version: int
    candidates: tuple[Starts, ...]


@dataclass(frozen=True)
class UtilityMessage:
    """Max-Sum: q (variable → factor) or r (factor → variable) values over a domain."""

    sender: int
    receiver: int
    round: int
    version: int
    factor: int
    values: tuple[int, ...]


Message = (
    PlanMessage
    | GainMessage
    | OfferMessage
    | AcceptMessage
    | ConfirmMessage
    | DomainMessage
    | UtilityMessage
)
KINDS = ("plan", "gain", "offer", "accept", "confirm", "domain", "utility")
_CODE = {
    PlanMessage: 0,
    GainMessage: 1,
    OfferMessage: 2,
    AcceptMessage: 3,
    ConfirmMessage: 4,
    DomainMessage: 5,
    UtilityMessage: 6,
}


def kind_of(msg: Message) -> str:
    """Name of the message kind (the key of the message and byte counters)."""
    return KINDS[_CODE[type(msg)]]


def _payload(msg: Message) -> object:
    if isinstance(msg, PlanMessage):
        return _flat(msg.starts)
    if isinstance(msg, GainMessage):
        return msg.gain
    if isinstance(msg, OfferMessage):
        return [_flat(msg.starts), _flat(msg.context)]
    if isinstance(msg, AcceptMessage):
        return [msg.gain, _flat(msg.starts)]
    if isinstance(msg, ConfirmMessage):
        return int(msg.go)
    if isinstance(msg, DomainMessage):
        return [msg.version, [_flat(c) for c in msg.candidates]]
    return [msg.version, msg.factor, list(msg.values)]


def encode(msg: Message) -> bytes:
    """Serialise ``msg`` to bytes."""
    return msgpack.packb([_CODE[type(msg)], msg.sender, msg.receiver, msg.round, _payload(msg)])


def decode(data: bytes) -> Message:
    """Read a message back from its bytes."""
    code, s, r, rnd, p = msgpack.unpackb(data)
    if code == 0:
        return PlanMessage(s, r, rnd, _pairs(p))
    if code == 1:
        return GainMessage(s, r, rnd, p)
    if code == 2:
        return OfferMessage(s, r, rnd, _pairs(p[0]), _pairs(p[1]))
    if code == 3:
        return AcceptMessage(s, r, rnd, p[0], _pairs(p[1]))
    if code == 4:
        return ConfirmMessage(s, r, rnd, bool(p))
    if code == 5:
        return DomainMessage(s, r, rnd, p[0], tuple(_pairs(c) for c in p[1]))
    return UtilityMessage(s, r, rnd, p[0], p[1], tuple(p[2]))


def max_plan_bytes(
    sender: int, receiver: int, round_cap: int, subtasks: list[int], slots: int
) -> int:
    """Largest possible plan message of ``sender`` (every subtask running at a late slot)."""
    starts = tuple((k, slots - 1) for k in subtasks)
    return len(encode(PlanMessage(sender, receiver, round_cap, starts)))


def max_gain_bytes(sender: int, receiver: int, round_cap: int, max_gain: int) -> int:
    """Largest possible gain message."""
    return len(encode(GainMessage(sender, receiver, round_cap, max_gain)))
