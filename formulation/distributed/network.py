"""The radio between devices: first-order energy, loss, latency, and the energy books.

One :class:`Network` carries every message of every algorithm, so messages, payload bytes,
frame bytes and energy are counted the same way for MGM, MGM-2, DSA and Max-Sum.

Decisions
---------
- **Energy** (:class:`~.instance.Radio`, issue 17): a frame of ``b = 8 · (payload + header)``
  bits costs the sender ``E_tx(b, d)`` and the receiver ``E_rx(b)``; the receiver answers with
  an acknowledgement of ``8 · ack_bytes`` bits (``E_tx`` at the receiver, ``E_rx`` at the
  sender), ``d`` the distance of the two devices in metres. Energy is accumulated in mJ per
  device and charged in whole units, rounded up, in the slot it is spent (:class:`Ledger`).
  The sender's acknowledgement reception is charged with its transmission.
- **Budget**: a device never spends beyond its *slack*, the energy its current plan leaves
  free in this slot (set by the algorithm). A frame the sender cannot afford is *suppressed*
  (not sent, counted); a frame the receiver cannot afford to receive is dropped by it (counted
  as ``suppressed_rx``). So overhead can never brown a device out.
- **Loss**: each frame is lost with probability ``loss`` (one seeded stream in call order, so
  a run is a pure function of its seed). A lost frame costs its sender the transmission only;
  it is not retried, and the receiver keeps its old belief.
- **Latency**: online, a frame sent in slot ``t`` is delivered from slot ``t + latency`` on
  (``latency = 0``: within the same round); offline (no slot clock) latency counts rounds.
"""

from __future__ import annotations

import math
import random
from collections import defaultdict
from dataclasses import dataclass, field

from formulation.distributed.instance import SwarmInstance
from formulation.distributed.messages import KINDS, Message, decode, encode, kind_of

EPS = 1e-9


@dataclass
class Ledger:
    """Overhead energy per device and slot (units), and what each device may still spend.

    ``charged[i][t]`` is the overhead device ``i`` paid in slot ``t`` (radio plus
    observation); ``slack[i]`` is the energy it can still spend in the current slot without
    breaking its plan (kept by the algorithm).
    """

    inst: SwarmInstance
    charged: list[list[int]] = field(default_factory=list)
    radio_mj: list[float] = field(default_factory=list)
    radio_units: list[int] = field(default_factory=list)
    obs_units: list[int] = field(default_factory=list)
    slack: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        n, H = len(self.inst.devices), self.inst.slots
        self.charged = [[0] * H for _ in range(n)]
        self.radio_mj = [0.0] * n
        self.radio_units = [0] * n
        self.obs_units = [0] * n
        self.slack = [0] * n

    def radio_cost(self, i: int, mj: float) -> int:
        """Units device ``i`` would be charged for ``mj`` more radio energy."""
        unit = self.inst.radio.unit_mj
        return math.ceil((self.radio_mj[i] + mj) / unit - EPS) - self.radio_units[i]

    def can_spend(self, i: int, units: int) -> bool:
        return units <= self.slack[i]

    def charge_radio(self, i: int, mj: float, slot: int) -> None:
        units = self.radio_cost(i, mj)
        self.radio_mj[i] += mj
        self.radio_units[i] += units
        self._charge(i, units, slot)

    def charge_observation(self, i: int, units: int, slot: int) -> None:
        self.obs_units[i] += units
        self._charge(i, units, slot)

    def _charge(self, i: int, units: int, slot: int) -> None:
        self.charged[i][slot] += units
        self.slack[i] -= units

    def total(self, i: int) -> int:
        return sum(self.charged[i])


def tx_mj(inst: SwarmInstance, bits: int, d_m: float) -> float:
    """``E_tx(b, d) = e_elec · b + e_amp · b · d²`` in mJ."""
    r = inst.radio
    return (r.e_elec_nj * 1e-6 + r.e_amp_pj * 1e-9 * d_m * d_m) * bits


def rx_mj(inst: SwarmInstance, bits: int) -> float:
    """``E_rx(b) = e_elec · b`` in mJ."""
    return inst.radio.e_elec_nj * 1e-6 * bits


def frame_energy(inst: SwarmInstance, payload: int, i: int, j: int) -> tuple[float, float, float]:
    """(sender mJ if delivered, sender mJ if lost, receiver mJ) of one frame ``i → j``."""
    d = inst.distance_m(i, j)
    frame = 8 * (payload + inst.radio.header_bytes)
    ack = 8 * inst.radio.ack_bytes
    send_lost = tx_mj(inst, frame, d)
    return send_lost + rx_mj(inst, ack), send_lost, rx_mj(inst, frame) + tx_mj(inst, ack, d)


@dataclass
class _InFlight:
    due: tuple[int, int]
    receiver: int
    data: bytes


class Network:
    """Sends, loses, delays, delivers and counts messages; charges their energy.

    Parameters
    ----------
    inst
        The instance (positions and radio model).
    ledger
        Energy books the frames are charged to.
    loss
        Probability that a frame is lost.
    latency
        Delay in slots (online) or rounds (offline).
    seed
        Seed of the loss stream.
    online
        Whether latency counts slots (online) or rounds (offline).
    """

    def __init__(
        self,
        inst: SwarmInstance,
        ledger: Ledger,
        loss: float = 0.0,
        latency: int = 0,
        seed: int = 0,
        online: bool = True,
    ) -> None:
        self.inst, self.ledger = inst, ledger
        self.loss, self.latency, self.online = loss, latency, online
        self.rng = random.Random(f"loss-{seed}")
        self.messages: dict[str, int] = dict.fromkeys(KINDS, 0)
        self.sizes: dict[str, int] = dict.fromkeys(KINDS, 0)
        self.frame_bytes = 0
        self.lost = self.delivered = self.suppressed = self.suppressed_rx = 0
        self.suppressed_by_kind: dict[str, int] = defaultdict(int)
        self.sent_bytes = [0] * len(inst.devices)
        self._queue: list[list[_InFlight]] = [[] for _ in inst.devices]

    def send(self, msg: Message, slot: int, rnd: int) -> bool:
        """Transmit ``msg`` in slot ``slot``, round ``rnd``; ``False`` if the sender cannot pay."""
        data = encode(msg)
        i, j = msg.sender, msg.receiver
        paid, paid_lost, _ = frame_energy(self.inst, len(data), i, j)
        kind = kind_of(msg)
        if not self.ledger.can_spend(i, self.ledger.radio_cost(i, paid)):
            self.suppressed += 1
            self.suppressed_by_kind[kind] += 1
            return False
        self.messages[kind] += 1
        self.sizes[kind] += len(data)
        self.sent_bytes[i] += len(data)
        self.frame_bytes += len(data) + self.inst.radio.header_bytes
        if self.loss > 0 and self.rng.random() < self.loss:
            self.lost += 1
            self.ledger.charge_radio(i, paid_lost, slot)
            return True
        self.ledger.charge_radio(i, paid, slot)
        self._queue[j].append(_InFlight(self._due(slot, rnd), j, data))
        return True

    def _due(self, slot: int, rnd: int) -> tuple[int, int]:
        if self.online:
            return (slot, rnd) if self.latency == 0 else (slot + self.latency, -1)
        return (0, rnd + self.latency)

    def receive(self, device: int, slot: int, rnd: int) -> list[Message]:
        """Deliver ``device``'s frames that are due by (``slot``, ``rnd``), charging reception."""
        now = (slot, rnd) if self.online else (0, rnd)
        out: list[Message] = []
        keep: list[_InFlight] = []
        for f in self._queue[device]:
            if f.due > now:
                keep.append(f)
                continue
            msg = decode(f.data)
            _, _, cost = frame_energy(self.inst, len(f.data), msg.sender, device)
            if not self.ledger.can_spend(device, self.ledger.radio_cost(device, cost)):
                self.suppressed_rx += 1
                continue
            self.ledger.charge_radio(device, cost, slot)
            self.delivered += 1
            self.frame_bytes += self.inst.radio.ack_bytes
            out.append(msg)
        self._queue[device] = keep
        return out

    @property
    def total_messages(self) -> int:
        return sum(self.messages.values())

    @property
    def total_bytes(self) -> int:
        return sum(self.sizes.values())
