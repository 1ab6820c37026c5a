"""Random instances of the per-device variant (SPEC section 9), with a researcher's knobs.

Rule (**[ours]**, ``notes/distributed.md`` 4.1):

- Devices sit uniformly in the unit square; two devices are neighbours when closer than
  ``radius``.
- Each device owns ``subtasks_per_device`` subtasks in chains sense → infer → transmit (a
  remainder becomes extra sense subtasks). Chain ``g`` of ``G`` lives in the ``g``-th part of the
  horizon; the transmit carries the chain's utility (it only counts when the chain completes).
- Each device has its own cell, served by its sense subtasks. With probability ``coupling`` per
  neighbour pair, the pair shares a cell (both devices' sense subtasks serve it, so sensing at
  the same time is wasted), and an infer of one takes the other's sense as a second input (a
  cross-device edge with a lag). Each infer gets at most one cross-device input, so every
  effect of a device's plan stays within its neighbourhood (the gains are exact).
- Harvest follows a ``solar`` (half-sine day) or ``lighting`` (office hours) profile over the
  horizon, scaled by ``harvest``; the forecast is the truth times ``1 + U(−error, error)``
  (the noise is drawn for every ``error``, so changing it changes only the forecast and, where
  the idle plan would brown out on the derated forecast, the initial store ``e0``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from easdst.errors import InstanceError
from formulation.distributed.instance import (
    Cell,
    Device,
    Edge,
    Radio,
    Subtask,
    SwarmInstance,
    derate,
    idle_minimum,
)

PROFILES = ("solar", "lighting")


def harvest_profile(kind: str, slots: int) -> np.ndarray:
    """Relative harvest in ``[0, 1]`` per slot; the horizon spans one day."""
    hour = (np.arange(slots) + 0.5) * 24.0 / slots
    if kind == "solar":
        return np.clip(np.sin((hour - 6.0) / 12.0 * math.pi), 0.0, None)
    if kind == "lighting":
        return np.where((hour >= 8) & (hour < 18), 1.0, 0.1)
    raise InstanceError(
        f"unknown harvest profile {kind!r}", field="profile", fix=f"use one of {PROFILES}"
    )


def _kinds(n: int) -> list[list[str]]:
    chains = [["sense", "infer", "transmit"] for _ in range(n // 3)]
    rest = n % 3
    if rest == 2:
        chains.append(["sense", "transmit"])
    elif rest == 1:
        chains.append(["sense"])
    return chains


UNIT = 10  # energy units per "base unit": fine enough that derating a forecast by 10 % is not
# rounded away (with units of 1, floor(1 / 1.1) = 0 erased every small harvest)

_SPECS = {  # kind: (duration range, energy per slot range in base units)
    "sense": ((2, 6), (2, 4)),
    "infer": ((1, 3), (3, 6)),
    "transmit": ((1, 2), (4, 7)),
}


def generate(
    devices: int = 6,
    slots: int = 48,
    subtasks_per_device: int = 3,
    coupling: float = 0.5,
    harvest: float = 1.0,
    forecast_error: float = 0.0,
    seed: int = 0,
    profile: str = "solar",
    radius: float = 0.6,
    obs_energy: int = 5,
    area_m: float = 100.0,
    unit_mj: float = 1.0,
) -> SwarmInstance:
    """Make a random instance.

    Parameters
    ----------
    devices
        Number of devices ``N``.
    slots
        Horizon ``H`` in slots (one day).
    subtasks_per_device
        Subtasks each device owns (chains of sense → infer → transmit).
    coupling
        Probability in ``[0, 1]`` that a neighbour pair shares a cell and a cross-device edge;
        0 gives fully decoupled devices.
    harvest
        Scale of the harvest profile: peak harvest per slot is about ``30 · harvest`` units
        (energies are in units of 1/10 of a sensing slot's base draw; see ``UNIT``).
    forecast_error
        Relative bound of the forecast error (0 = perfect forecast).
    seed
        Random seed; the instance is a pure function of the arguments.
    profile
        ``"solar"`` or ``"lighting"``.
    radius
        Neighbourhood radius in the unit square.
    obs_energy
        Every device's cost of observing one neighbour (energy units; 0 = free).
    area_m, unit_mj
        Radio model (:class:`~.instance.Radio`): side of the square in metres and millijoules
        per energy unit (a smaller unit makes every message dearer).
    """
    if devices < 1 or slots < 4 or subtasks_per_device < 1:
        raise InstanceError(
            "needs devices ≥ 1, slots ≥ 4, subtasks ≥ 1", field="generate", fix="raise the knob"
        )
    if not 0 <= coupling <= 1 or harvest < 0 or forecast_error < 0:
        raise InstanceError(
            "coupling must be in [0, 1], harvest and forecast_error ≥ 0",
            field="generate",
            fix="use valid knob values",
        )
    rng = np.random.default_rng(seed)
    rel = harvest_profile(profile, slots)
    pos = rng.random((devices, 2))
    pairs = [
        (i, j)
        for i in range(devices)
        for j in range(i + 1, devices)
        if np.hypot(*(pos[i] - pos[j])) <= radius
    ]
    devs = [
        replace(_device(i, pos[i], rel, harvest, forecast_error, slots, rng), obs_energy=obs_energy)
        for i in range(devices)
    ]
    subtasks, edges, sense_of, infer_of = _subtasks(devices, slots, subtasks_per_device, rng)
    cells = [_cell(i, sense_of[i], slots, rng) for i in range(devices)]
    for i, j in pairs:
        if rng.random() < coupling:
            cells.append(_cell(len(cells), sense_of[i] + sense_of[j], slots, rng))
        if rng.random() < coupling:
            a, b = (i, j) if rng.random() < 0.5 else (j, i)
            free = infer_of[b]  # infers without a cross-device input yet
            if free and sense_of[a]:
                after = free.pop(0)
                same = [k for k in sense_of[a] if subtasks[k].release == subtasks[after].release]
                before = same[0] if same else int(rng.choice(sense_of[a]))
                edges.append(Edge(before, after, lag=int(rng.integers(0, 3))))
    return SwarmInstance(
        slots=slots,
        devices=tuple(devs),
        subtasks=tuple(subtasks),
        edges=tuple(edges),
        cells=tuple(cells),
        neighbours=tuple(pairs),
        forecast_error=forecast_error,
        radio=Radio(area_m=area_m, unit_mj=unit_mj),
        name=f"swarm-n{devices}-h{slots}-k{subtasks_per_device}-s{seed}",
        meta={
            "generator": {
                "devices": devices,
                "slots": slots,
                "subtasks_per_device": subtasks_per_device,
                "coupling": coupling,
                "harvest": harvest,
                "forecast_error": forecast_error,
                "seed": seed,
                "profile": profile,
                "radius": radius,
                "obs_energy": obs_energy,
                "area_m": area_m,
                "unit_mj": unit_mj,
            }
        },
    )


def _device(
    i: int,
    pos: np.ndarray,
    rel: np.ndarray,
    scale: float,
    error: float,
    slots: int,
    rng: np.random.Generator,
) -> Device:
    peak = 3.0 * UNIT * scale * rng.uniform(0.6, 1.4)
    true = np.floor(rel * peak + rng.random(slots)).astype(int)  # stochastic rounding
    noise = error * rng.uniform(-1.0, 1.0, slots)  # always drawn: error alone changes nothing else
    forecast = np.maximum(0, np.floor(true * (1.0 + noise))).astype(int)
    e_max = UNIT * int(rng.integers(30, 61))
    e_min = UNIT * int(rng.integers(2, 6))
    e0 = int(rng.integers(e_min + (e_max - e_min) // 4, e_min + 3 * (e_max - e_min) // 4 + 1))
    idle = UNIT * int(rng.integers(0, 2))
    planning = derate(tuple(int(v) for v in forecast), error)
    for _ in range(10):  # raise the start level (and capacity) until idling is safe, + headroom
        short = e_min + 4 * UNIT - idle_minimum(e0, e_max, idle, planning)
        if short <= 0:
            break
        e0 += short
        e_max = max(e_max, e0)
    return Device(
        id=i,
        e_min=e_min,
        e_max=e_max,
        e0=e0,
        idle=idle,
        harvest=tuple(int(v) for v in true),
        forecast=tuple(int(v) for v in forecast),
        position=(float(pos[0]), float(pos[1])),
    )


def _subtasks(
    devices: int, slots: int, per_device: int, rng: np.random.Generator
) -> tuple[list[Subtask], list[Edge], list[list[int]], list[list[int]]]:
    subtasks: list[Subtask] = []
    edges: list[Edge] = []
    sense_of: list[list[int]] = [[] for _ in range(devices)]
    infer_of: list[list[int]] = [[] for _ in range(devices)]
    for i in range(devices):
        chains = _kinds(per_device)
        part = slots // len(chains)
        for g, chain in enumerate(chains):
            lo, hi = g * part, (g + 1) * part - 1 if g < len(chains) - 1 else slots - 1
            prev = None
            for kind in chain:
                (d_lo, d_hi), (e_lo, e_hi) = _SPECS[kind]
                dur = int(rng.integers(d_lo, d_hi + 1))
                dur = min(dur, max(1, (hi - lo + 1) // 3))
                k = len(subtasks)
                utility = int(rng.integers(5, 16)) if kind == "transmit" else 0
                subtasks.append(
                    Subtask(
                        id=k,
                        device=i,
                        kind=kind,
                        duration=dur,
                        energy=UNIT * int(rng.integers(e_lo, e_hi + 1)),
                        release=lo,
                        deadline=hi,
                        utility=utility,
                    )
                )
                if prev is not None:
                    edges.append(Edge(prev, k, lag=int(rng.integers(0, 2))))
                prev = k
                if kind == "sense":
                    sense_of[i].append(k)
                elif kind == "infer":
                    infer_of[i].append(k)
    return subtasks, edges, sense_of, infer_of


def _cell(c: int, sensors: list[int], slots: int, rng: np.random.Generator) -> Cell:
    base = rng.integers(0, 3, slots) + (rng.random(slots) < 0.3)
    return Cell(id=c, sensors=tuple(sensors), weight=tuple(int(v) for v in base))
