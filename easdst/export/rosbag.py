"""Write a plan as a ROS 2 bag (``--format rosbag2`` or ``mcap``) with the ``rosbags`` package.

``rosbags`` is pure Python (no ROS install needed; extra ``ros``). The bag is a rosbag2
directory (``metadata.yaml`` and one ``.db3`` or ``.mcap`` file) with these topics, message
definitions from the ROS 2 Jazzy typestore (the three types are the same in every ROS 2
distribution):

``/robot_<r>/plan`` (``nav_msgs/msg/Path``)
    One message per robot: the waypoints of :func:`easdst.export.plan.waypoints`, each a
    ``PoseStamped`` in frame ``warehouse`` (metres, z = 0) stamped with its planned time.
``/robot_<r>/battery_state`` (``sensor_msgs/msg/BatteryState``)
    The samples of :func:`easdst.export.plan.battery_samples`, logged at their planned time.
``/easdst/schedule`` (``std_msgs/msg/String``)
    One JSON message: ``{"format": "easdst-plan/1", "frame_id", "t0_ns",
    "battery_voltage_v", "result": <the Result JSON of easdst solve -o>}``.

Decisions:

* Time: planned time ``t`` ds is ``t0_ns + t * 10**8`` ns (header stamps and log times);
  ``t0_ns`` defaults to 0, or the Unix time the fleet starts the plan.
* Battery: the plan counts mJ; ``BatteryState`` counts Ah at a voltage. Charges are converted
  at one nominal voltage (default 11.1 V, the 3S LiPo of the TurtleBot3 burger whose 1.8 Ah
  make the study's 20 Wh); ``voltage`` is that nominal value (the plan has no voltage model),
  ``temperature`` is NaN (unmeasured), ``current`` is the event's mean net power over the
  voltage (negative while discharging, as the message defines it), ``percentage`` is
  energy / E_max in [0, 1]. Status: charging during a charge, discharging during travel and
  tasks, full at E_max otherwise, else not charging.
* The bag is written into a temporary folder beside ``path`` and renamed into place, so an
  interrupted export leaves no half bag; an existing ``path`` is replaced only with
  ``overwrite``.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError
from easdst.export.plan import BatterySample, Waypoint, battery_samples, robot_schedules, waypoints
from easdst.result import Result

FRAME_ID = "warehouse"
PLAN_FORMAT = "easdst-plan/1"
NOMINAL_VOLTAGE_V = 11.1
"""TurtleBot3 burger battery: LiPo 3S, 11.1 V, 1.8 Ah (about the study's 20 Wh)."""
NS_PER_DS = 100_000_000
MJ_PER_AH_AT_1V = 3_600_000.0  # 1 Ah at 1 V = 3600 J = 3.6e6 mJ
STORAGES = ("sqlite3", "mcap")


def plan_topic(robot: int) -> str:
    return f"/robot_{robot}/plan"


def battery_topic(robot: int) -> str:
    return f"/robot_{robot}/battery_state"


SCHEDULE_TOPIC = "/easdst/schedule"


def _rosbags() -> tuple[Any, Any, Any]:
    """The rosbags writer, storage enum and typestore (a clear error without the extra)."""
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise EasdstError(
            "the rosbags package is not installed",
            field="--format",
            fix="pip install 'easdst[ros]' (or use --format queues)",
        ) from None
    return Writer, StoragePlugin, get_typestore(Stores.ROS2_JAZZY)


class _Messages:
    """Builds the three message types from plan data (one typestore, one time base)."""

    def __init__(self, typestore: Any, t0_ns: int, voltage: float) -> None:
        self.types = typestore.types
        self.t0_ns = t0_ns
        self.voltage = voltage

    def stamp_ns(self, time_ds: int) -> int:
        return self.t0_ns + time_ds * NS_PER_DS

    def header(self, time_ds: int, frame_id: str) -> Any:
        sec, nanosec = divmod(self.stamp_ns(time_ds), 1_000_000_000)
        stamp = self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
        return self.types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

    def path(self, points: list[Waypoint]) -> Any:
        t = self.types
        poses = [
            t["geometry_msgs/msg/PoseStamped"](
                header=self.header(p.time, FRAME_ID),
                pose=t["geometry_msgs/msg/Pose"](
                    position=t["geometry_msgs/msg/Point"](x=p.x, y=p.y, z=0.0),
                    orientation=t["geometry_msgs/msg/Quaternion"](
                        x=0.0, y=0.0, z=math.sin(p.yaw / 2), w=math.cos(p.yaw / 2)
                    ),
                ),
            )
            for p in points
        ]
        return t["nav_msgs/msg/Path"](header=self.header(0, FRAME_ID), poses=poses)

    def battery(self, robot: int, sample: BatterySample) -> Any:
        cls = self.types["sensor_msgs/msg/BatteryState"]
        ah = MJ_PER_AH_AT_1V * self.voltage
        return cls(
            header=self.header(sample.time, f"robot_{robot}"),
            voltage=self.voltage,
            temperature=math.nan,
            current=sample.power / 1000.0 / self.voltage,
            charge=sample.energy / ah,
            capacity=sample.e_max / ah,
            design_capacity=sample.e_max / ah,
            percentage=sample.energy / sample.e_max,
            power_supply_status=_status(cls, sample),
            power_supply_health=cls.POWER_SUPPLY_HEALTH_UNKNOWN,
            power_supply_technology=cls.POWER_SUPPLY_TECHNOLOGY_UNKNOWN,
            present=True,
            cell_voltage=np.zeros(0, dtype=np.float32),
            cell_temperature=np.zeros(0, dtype=np.float32),
            location=f"robot_{robot}",
            serial_number="",
        )

    def string(self, text: str) -> Any:
        return self.types["std_msgs/msg/String"](data=text)


def _status(cls: Any, sample: BatterySample) -> int:
    if sample.activity == "charge":
        return int(cls.POWER_SUPPLY_STATUS_CHARGING)
    if sample.activity in ("travel", "task"):
        return int(cls.POWER_SUPPLY_STATUS_DISCHARGING)
    if sample.energy >= sample.e_max:
        return int(cls.POWER_SUPPLY_STATUS_FULL)
    return int(cls.POWER_SUPPLY_STATUS_NOT_CHARGING)


def schedule_message(result: Result, t0_ns: int, voltage: float) -> str:
    """The JSON text of the ``/easdst/schedule`` message."""
    return json.dumps(
        {
            "format": PLAN_FORMAT,
            "frame_id": FRAME_ID,
            "t0_ns": t0_ns,
            "battery_voltage_v": voltage,
            "result": result.to_dict(),
        },
        default=str,
    )


def write_bag(
    compiled: CompiledInstance,
    result: Result,
    path: Path,
    *,
    storage: str = "sqlite3",
    period_ds: int = 100,
    t0_ns: int = 0,
    voltage: float = NOMINAL_VOLTAGE_V,
    overwrite: bool = False,
) -> None:
    """Write the plan of ``result`` as a rosbag2 directory at ``path`` (module docstring).

    Parameters
    ----------
    compiled
        The instance the schedule solves (node positions, batteries).
    result
        A result whose schedule passed :func:`easdst.verify.verify`.
    path
        The bag directory to create.
    storage
        ``sqlite3`` (the classic rosbag2 storage) or ``mcap``.
    period_ds
        Battery sampling period between event boundaries, ds.
    t0_ns
        Unix time of the plan's start, ns (header stamps are ``t0_ns`` + planned time).
    voltage
        Nominal battery voltage used to turn mJ into Ah, V.
    overwrite
        Replace an existing ``path`` (otherwise an existing path is an error).
    """
    if storage not in STORAGES:
        raise EasdstError(f"unknown storage {storage!r}", field="storage", fix="sqlite3 or mcap")
    if path.exists() and not overwrite:
        raise EasdstError(
            "exists already", file=str(path), fix="remove it, pick another -o, or pass --force"
        )
    assert result.schedule is not None
    writer_cls, plugins, typestore = _rosbags()
    messages = _Messages(typestore, t0_ns, voltage)
    plugin = plugins.MCAP if storage == "mcap" else plugins.SQLITE3
    path.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        staged = scratch / path.name
        with writer_cls(staged, version=9, storage_plugin=plugin) as writer:
            _write_topics(writer, typestore, messages, compiled, result, period_ds)
        _move_into_place(staged, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _write_topics(
    writer: Any,
    typestore: Any,
    messages: _Messages,
    compiled: CompiledInstance,
    result: Result,
    period_ds: int,
) -> None:
    assert result.schedule is not None

    def publish(connection: Any, time_ds: int, msg: Any) -> None:
        data = typestore.serialize_cdr(msg, connection.msgtype)
        writer.write(connection, messages.stamp_ns(time_ds), data)

    text = schedule_message(result, messages.t0_ns, messages.voltage)
    schedule_conn = writer.add_connection(
        SCHEDULE_TOPIC, "std_msgs/msg/String", typestore=typestore
    )
    publish(schedule_conn, 0, messages.string(text))
    for rs in robot_schedules(compiled, result.schedule):
        plan = writer.add_connection(plan_topic(rs.robot), "nav_msgs/msg/Path", typestore=typestore)
        publish(plan, 0, messages.path(waypoints(compiled, rs)))
        battery = writer.add_connection(
            battery_topic(rs.robot), "sensor_msgs/msg/BatteryState", typestore=typestore
        )
        for sample in battery_samples(compiled, rs, period_ds):
            publish(battery, sample.time, messages.battery(rs.robot, sample))


def _move_into_place(staged: Path, path: Path) -> None:
    """Rename the finished bag onto ``path``; an old ``path`` is removed only afterwards."""
    old = None
    if path.exists():
        old = path.with_name(f".{path.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        path.rename(old)
    staged.rename(path)
    if old is not None:
        if old.is_dir():
            shutil.rmtree(old)
        else:
            old.unlink()
