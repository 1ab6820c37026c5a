"""``easdst.export``: a bag that ``rosbags`` reads back, every message checked against the schedule.

The expectations are read from the schedule's events directly (not from
:mod:`easdst.export.plan`), so a writer that drops, shifts or invents a waypoint or a battery
sample fails here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from easdst.compile import load_compiled
from easdst.compiled import synthetic
from easdst.errors import EasdstError
from easdst.export import check_exportable, export, queues_document
from easdst.export.rosbag import MJ_PER_AH_AT_1V, NOMINAL_VOLTAGE_V
from easdst.solvers import solve
from tests.paths import ROOT

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
NS_PER_DS = 100_000_000


@pytest.fixture(scope="module", params=["greedy", "cpsat"])
def planned(request):
    """A small shipped instance whose plans charge: greedy's, and CP-SAT's optimum, which also
    waits (so every event kind shows)."""
    compiled = load_compiled(ROOT / "instances" / "small" / "charge-r2-t4-s5.json")
    limits = {"max_deterministic_time": 5.0} if request.param == "cpsat" else {}
    result = solve(compiled, request.param, params=limits)
    kinds = {e.kind for r in result.schedule.robots for e in r.events}
    assert "charge" in kinds and (request.param == "greedy" or "wait" in kinds)
    return compiled, result


def _read(path: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message of the bag, deserialised, by topic: [(log time ns, message)]."""
    out: dict[str, list[tuple[int, object]]] = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (stamp, TYPESTORE.deserialize_cdr(raw, conn.msgtype))
            )
        types = {c.topic: c.msgtype for c in reader.connections}
    out["__types__"] = [(0, types)]
    return out


def _xy(compiled, node: int) -> tuple[float, float]:
    return compiled.nodes[node]["x"], compiled.nodes[node]["y"]


def _expected_boundaries(compiled, rs) -> set[tuple[int, tuple[float, float]]]:
    """(time ds, position) at the start and end of every event, and the start at time 0."""
    points = {(0, _xy(compiled, int(compiled.start_node[rs.robot])))}
    for ev in rs.events:
        if ev.kind == "travel":
            points |= {(ev.start, _xy(compiled, ev.from_node)), (ev.end, _xy(compiled, ev.to_node))}
        elif ev.kind == "task":
            points |= {
                (ev.start, _xy(compiled, int(compiled.pick_node[ev.task]))),
                (ev.end, _xy(compiled, int(compiled.drop_node[ev.task]))),
            }
        elif ev.kind == "charge":
            at = _xy(compiled, int(compiled.charger_node[ev.charger]))
            points |= {(ev.start, at), (ev.end, at)}
    return points


def _ds(stamp) -> int:
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    assert ns % NS_PER_DS == 0
    return ns // NS_PER_DS


@pytest.mark.parametrize("fmt", ["rosbag2", "mcap"])
def test_bag_has_one_path_and_one_battery_topic_per_robot(planned, tmp_path, fmt):
    compiled, result = planned
    out = tmp_path / "plan.bag"
    export(compiled, result, out, fmt)
    suffix = ".mcap" if fmt == "mcap" else ".db3"
    assert any(p.suffix == suffix for p in out.iterdir())
    types = _read(out)["__types__"][0][1]
    paths = sorted(t for t, m in types.items() if m == "nav_msgs/msg/Path")
    batteries = sorted(t for t, m in types.items() if m == "sensor_msgs/msg/BatteryState")
    robots = range(compiled.n_robots)
    assert paths == [f"/robot_{r}/plan" for r in robots]
    assert batteries == [f"/robot_{r}/battery_state" for r in robots]
    assert types["/easdst/schedule"] == "std_msgs/msg/String"


def test_every_path_pose_is_an_event_boundary_of_the_schedule(planned, tmp_path):
    compiled, result = planned
    out = tmp_path / "plan.bag"
    export(compiled, result, out, "rosbag2")
    bag = _read(out)
    for rs in result.schedule.robots:
        [(log_time, path)] = bag[f"/robot_{rs.robot}/plan"]
        assert log_time == 0 and path.header.frame_id == "warehouse"
        got = [(_ds(p.header.stamp), (p.pose.position.x, p.pose.position.y)) for p in path.poses]
        assert all(p.header.frame_id == "warehouse" for p in path.poses)
        assert [t for t, _ in got] == sorted(t for t, _ in got)
        assert set(got) == _expected_boundaries(compiled, rs)
        for p in path.poses:  # unit quaternion about z
            q = p.pose.orientation
            assert q.x == q.y == 0.0 and math.isclose(q.z**2 + q.w**2, 1.0)


def test_battery_states_follow_the_planned_energy(planned, tmp_path):
    compiled, result = planned
    out = tmp_path / "plan.bag"
    period = 50
    export(compiled, result, out, "rosbag2", period_ds=period)
    bag = _read(out)
    ah = MJ_PER_AH_AT_1V * NOMINAL_VOLTAGE_V
    for rs in result.schedule.robots:
        states = bag[f"/robot_{rs.robot}/battery_state"]
        by_time = {_ds(m.header.stamp): m for _, m in states}
        assert [stamp for stamp, _ in states] == [t * NS_PER_DS for t in sorted(by_time)]
        times = sorted(by_time)
        assert max(b - a for a, b in zip(times, times[1:], strict=False)) <= period
        e_max = int(compiled.e_max[rs.robot])
        for ev in rs.events:  # exact at both ends of every event
            for t, energy in ((ev.start, ev.energy_before), (ev.end, ev.energy_after)):
                msg = by_time[t]
                assert math.isclose(msg.charge * ah, energy, rel_tol=1e-6)
                assert math.isclose(msg.percentage, energy / e_max, rel_tol=1e-6)
            inside = [by_time[t] for t in times if ev.start <= t < ev.end]
            low, high = sorted((ev.energy_before, ev.energy_after))
            for msg in inside:
                assert low * (1 - 1e-6) <= msg.charge * ah <= high * (1 + 1e-6)
                status = {"charge": 1, "travel": 2, "task": 2}.get(ev.kind)
                assert status is None or msg.power_supply_status == status
                assert (msg.current > 0) == (ev.energy_after > ev.energy_before)
            assert all(math.isclose(m.capacity * ah, e_max, rel_tol=1e-6) for m in inside)


def test_schedule_topic_carries_the_result_json(planned, tmp_path):
    compiled, result = planned
    out = tmp_path / "plan.bag"
    export(compiled, result, out, "mcap", t0_ns=1_700_000_000 * 10**9)
    [(stamp, msg)] = _read(out)["/easdst/schedule"]
    data = json.loads(msg.data)
    assert stamp == data["t0_ns"] == 1_700_000_000 * 10**9
    assert data["result"] == json.loads(result.to_json())


def test_queues_list_each_robots_tasks_in_order_with_charge_flags(planned):
    compiled, result = planned
    doc = queues_document(compiled, result)
    assert doc["format"] == "easdst-queues/1"
    for rs, entry in zip(result.schedule.robots, doc["robots"], strict=True):
        queue = entry["queue"]
        assert [q["compiled_task"] for q in queue] == rs.tasks()
        charged_since_task = False
        tasks = iter(queue)
        for ev in rs.events:
            charged_since_task |= ev.kind == "charge"
            if ev.kind == "task":
                q = next(tasks)
                assert (q["planned_start_s"], q["planned_end_s"]) == (ev.start / 10, ev.end / 10)
                assert q["charge_before"] is charged_since_task
                pick = int(compiled.pick_node[ev.task])
                assert (q["pick"]["x"], q["pick"]["y"]) == _xy(compiled, pick)
                charged_since_task = False
    assert any(q["charge_before"] for r in doc["robots"] for q in r["queue"])


def test_a_schedule_of_another_instance_is_refused(planned):
    _, result = planned
    other = synthetic(1, robots=2, tasks=4)
    with pytest.raises(EasdstError, match="breaks"):
        check_exportable(other, result, "sol.json")
