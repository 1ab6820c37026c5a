"""What a robot fleet needs from a schedule: waypoints, battery samples and task queues.

Plain dataclasses computed from a verified :class:`~easdst.result.Schedule` and the
:class:`~easdst.compiled.CompiledInstance` it solves. Nothing here knows about ROS; the bag
writer (:mod:`easdst.export.rosbag`) and the queue file (:mod:`easdst.export.queues`) both read
these, so a bag and a queue file of the same plan always agree.

Decisions:

* **Waypoints** are the robot's position at every event boundary, where the plan fixes it: a
  travel leaves ``from_node`` at its start and reaches ``to_node`` at its end; a task is at
  its pick node when it starts and at its drop node when it ends (the pick, the loaded drive
  and the drop are one event, SPEC section 6); a charge or a wait stays where the robot stands.
  A boundary that repeats the previous waypoint (same node, same time) is dropped, so a robot
  that arrives at a charger and starts charging at once gives one waypoint, and one that
  charges for 290 s gives two (arrival, departure). Between waypoints a replay interpolates
  linearly; the grid path of a leg is not part of the compiled instance (SPEC 2: physics is
  computed once), so the path is drawn as straight lines between points of interest.
* **Heading**: a waypoint faces along the leg that reaches it; the start faces the first leg
  that moves; a robot that never moves faces +x.
* **Battery samples** are taken at every event boundary (where the plan's energy is exact)
  and every ``period_ds`` in between, with the energy interpolated linearly inside an event
  (the plan's model: constant power while driving, constant rate while charging).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from easdst.compiled import CompiledInstance
from easdst.result import Event, RobotSchedule, Schedule


@dataclass(frozen=True)
class Waypoint:
    """Where a robot is at a planned time.

    Parameters
    ----------
    time
        Planned time, ds from the start of the plan.
    node
        Compiled node index (:attr:`CompiledInstance.nodes`).
    kind
        The node's kind: ``start``, ``pick``, ``drop`` or ``charger``.
    x, y
        Position in the warehouse frame, metres.
    yaw
        Heading in radians (counter-clockwise from +x).
    """

    time: int
    node: int
    kind: str
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class BatterySample:
    """A robot's planned battery level at one instant.

    Parameters
    ----------
    time
        Planned time, ds from the start of the plan.
    energy
        Planned energy in mJ (exact at event boundaries, interpolated inside an event).
    e_max
        Battery capacity of the robot, mJ.
    power
        Net power of the event running from ``time`` on, mW (negative while driving, positive
        while charging, 0 when waiting or done).
    activity
        The kind of that event (``travel``, ``task``, ``charge``, ``wait``) or ``idle`` after
        the robot's last event.
    """

    time: int
    energy: float
    e_max: int
    power: float
    activity: str


def _node_xy(compiled: CompiledInstance, node: int) -> tuple[float, float]:
    data = compiled.nodes[node]
    return float(data["x"]), float(data["y"])


def _boundaries(compiled: CompiledInstance, rs: RobotSchedule) -> list[tuple[int, int]]:
    """(time, node) at the start and end of every event, the start node at time 0 first."""
    node = int(compiled.start_node[rs.robot])
    points = [(0, node)]
    for ev in rs.events:
        begin, finish = _event_nodes(compiled, ev, node)
        points.append((ev.start, begin))
        points.append((ev.end, finish))
        node = finish
    unique = [points[0]]
    for point in points[1:]:
        if point != unique[-1]:
            unique.append(point)
    return unique


def _event_nodes(compiled: CompiledInstance, ev: Event, node: int) -> tuple[int, int]:
    """Node where an event starts and where it ends (``node``: where the robot stands)."""
    if ev.kind == "travel":
        return int(ev.from_node), int(ev.to_node)  # type: ignore[arg-type]
    if ev.kind == "task":
        task = int(ev.task)  # type: ignore[arg-type]
        return int(compiled.pick_node[task]), int(compiled.drop_node[task])
    if ev.kind == "charge":
        at = int(compiled.charger_node[int(ev.charger)])  # type: ignore[arg-type]
        return at, at
    return node, node  # a wait stays where the robot stands


def waypoints(compiled: CompiledInstance, rs: RobotSchedule) -> list[Waypoint]:
    """The planned waypoints of one robot, in time order (see the module docstring)."""
    points = _boundaries(compiled, rs)
    xy = [_node_xy(compiled, node) for _, node in points]
    headings = _headings(xy)
    return [
        Waypoint(t, node, str(compiled.nodes[node]["kind"]), x, y, yaw)
        for (t, node), (x, y), yaw in zip(points, xy, headings, strict=True)
    ]


def _headings(xy: list[tuple[float, float]]) -> list[float]:
    """Heading of each point: along the leg that reaches it; the first along the first move."""
    out: list[float] = []
    current: float | None = None
    for i, (x, y) in enumerate(xy):
        if i and (x, y) != xy[i - 1]:
            current = math.atan2(y - xy[i - 1][1], x - xy[i - 1][0])
        out.append(current if current is not None else math.nan)
    first = next((h for h in out if not math.isnan(h)), 0.0)
    return [first if math.isnan(h) else h for h in out]


def battery_samples(
    compiled: CompiledInstance, rs: RobotSchedule, period_ds: int = 100
) -> list[BatterySample]:
    """The planned battery level of one robot at every event boundary and every ``period_ds``.

    Parameters
    ----------
    compiled
        The instance the schedule solves (for ``e0`` and ``e_max``).
    rs
        The robot's events (contiguous, as :func:`easdst.verify.verify` checks).
    period_ds
        Sampling period between boundaries, ds (100 ds = 10 s); 0 samples boundaries only.
    """
    e_max = int(compiled.e_max[rs.robot])
    if not rs.events:
        return [BatterySample(0, float(compiled.e0[rs.robot]), e_max, 0.0, "idle")]
    end = rs.events[-1].end
    times = {0, end} | {t for ev in rs.events for t in (ev.start, ev.end)}
    if period_ds > 0:
        times |= set(range(0, end, period_ds))
    samples = []
    index = 0
    for t in sorted(times):
        while index < len(rs.events) - 1 and rs.events[index].end <= t:
            index += 1
        ev = rs.events[index]
        running = ev.start <= t < ev.end
        samples.append(
            BatterySample(
                time=t,
                energy=_energy_at(ev, t),
                e_max=e_max,
                power=_power(ev) if running else 0.0,
                activity=ev.kind if running else "idle",
            )
        )
    return samples


def _energy_at(ev: Event, t: int) -> float:
    """Energy at time t inside (or at the ends of) event ev, linear in between."""
    if t <= ev.start or ev.end == ev.start:
        return float(ev.energy_before if t <= ev.start else ev.energy_after)
    if t >= ev.end:
        return float(ev.energy_after)
    share = (t - ev.start) / (ev.end - ev.start)
    return ev.energy_before + share * (ev.energy_after - ev.energy_before)


def _power(ev: Event) -> float:
    """Mean net power of an event in mW (mJ per ds is 10 mW)."""
    if ev.end == ev.start:
        return 0.0
    return 10.0 * (ev.energy_after - ev.energy_before) / (ev.end - ev.start)


def robot_schedules(compiled: CompiledInstance, schedule: Schedule) -> list[RobotSchedule]:
    """One :class:`RobotSchedule` per robot of the instance, in robot order (empty if idle)."""
    by_robot = {rs.robot: rs for rs in schedule.robots}
    return [by_robot.get(r, RobotSchedule(r, [])) for r in range(compiled.n_robots)]
