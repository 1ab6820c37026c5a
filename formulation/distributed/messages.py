"""Messages between devices, serialised to bytes with msgpack (SPEC 9: real bytes).

Every message the algorithm sends is one of these objects, packed with :func:`encode`; a
receiver reads only :func:`decode` of those bytes, and the byte count is ``len`` of them (no
abstract units as in pyDCOP's ``msg_size``). A :class:`Mailbox` delivers and counts.

Wire format (a msgpack array): ``[kind, sender, receiver, round, payload]`` where kind 0 is a
plan (payload: flat list ``[subtask, start, ...]`` of the sender's *running* subtasks, so an
idle plan is the empty list) and kind 1 a gain (payload: integer gain of Φ).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import msgpack

PLAN, GAIN = 0, 1


@dataclass(frozen=True)
class PlanMessage:
    """A device's current plan: start slot of each of its running subtasks."""

    sender: int
    receiver: int
    round: int
    starts: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class GainMessage:
    """A device's best local improvement of Φ this round (MGM)."""

    sender: int
    receiver: int
    round: int
    gain: int


Message = PlanMessage | GainMessage


def encode(msg: Message) -> bytes:
    """Serialise ``msg`` to bytes."""
    if isinstance(msg, PlanMessage):
        flat = [v for pair in msg.starts for v in pair]
        return msgpack.packb([PLAN, msg.sender, msg.receiver, msg.round, flat])
    return msgpack.packb([GAIN, msg.sender, msg.receiver, msg.round, msg.gain])


def decode(data: bytes) -> Message:
    """Read a message back from its bytes."""
    kind, sender, receiver, rnd, payload = msgpack.unpackb(data)
    if kind == PLAN:
        starts = tuple((payload[n], payload[n + 1]) for n in range(0, len(payload), 2))
        return PlanMessage(sender, receiver, rnd, starts)
    return GainMessage(sender, receiver, rnd, payload)


@dataclass
class Mailbox:
    """Delivers encoded messages; counts messages and bytes (``sizes``) per kind and sender."""

    devices: int
    messages: dict[str, int] = field(default_factory=lambda: {"plan": 0, "gain": 0})
    sizes: dict[str, int] = field(default_factory=lambda: {"plan": 0, "gain": 0})
    sent_bytes: list[int] = field(default_factory=list)
    inbox: list[list[bytes]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.sent_bytes = [0] * self.devices
        self.inbox = [[] for _ in range(self.devices)]

    def send(self, msg: Message) -> int:
        """Encode and deliver ``msg``; return its size in bytes."""
        data = encode(msg)
        kind = "plan" if isinstance(msg, PlanMessage) else "gain"
        self.messages[kind] += 1
        self.sizes[kind] += len(data)
        self.sent_bytes[msg.sender] += len(data)
        self.inbox[msg.receiver].append(data)
        return len(data)

    def receive(self, device: int) -> list[Message]:
        """Decode and empty ``device``'s inbox."""
        out = [decode(d) for d in self.inbox[device]]
        self.inbox[device] = []
        return out

    @property
    def total_messages(self) -> int:
        return sum(self.messages.values())

    @property
    def total_bytes(self) -> int:
        return sum(self.sizes.values())


def max_plan_bytes(
    sender: int, receiver: int, round_cap: int, subtasks: list[int], slots: int
) -> int:
    """Largest possible plan message of ``sender`` (every subtask running at a late slot)."""
    starts = tuple((k, slots - 1) for k in subtasks)
    return len(encode(PlanMessage(sender, receiver, round_cap, starts)))


def max_gain_bytes(sender: int, receiver: int, round_cap: int, max_gain: int) -> int:
    """Largest possible gain message."""
    return len(encode(GainMessage(sender, receiver, round_cap, max_gain)))
