"""The compiled instance contract (SPEC section 2)."""

import numpy as np
import pytest

from easdst.compiled import CompiledInstance, synthetic
from easdst.errors import InstanceError
from easdst.result import Event, Result, RobotSchedule, Schedule, Variant


def test_compiled_json_round_trip_is_lossless():
    ci = synthetic(3, robots=3, tasks=7, orders=3, chargers=2, capacity=2)
    back = CompiledInstance.from_dict(ci.to_dict())
    assert back.digest() == ci.digest()
    for key in ("leg_time", "reserve", "deadline", "e0"):
        assert np.array_equal(getattr(back, key), getattr(ci, key))


def test_compiled_arrays_are_read_only_integers():
    ci = synthetic(0)
    assert ci.leg_time.dtype == np.int64
    with pytest.raises(ValueError):
        ci.leg_time[0, 0] = 1


def test_compiled_rejects_harvest_above_consumption():
    ci = synthetic(0)
    with pytest.raises(InstanceError, match="harvest exceeds"):
        ci.replace(leg_harvest=ci.leg_energy + 1)


def test_charge_time_rounds_up():
    ci = synthetic(0)
    rate = int(ci.charge_rate[0])
    assert ci.charge_time(0, rate) == 1
    assert ci.charge_time(0, rate + 1) == 2
    assert ci.charge_time(0, 0) == 0


def test_result_json_round_trip_keeps_every_key():
    sched = Schedule([RobotSchedule(0, [Event("travel", 0, 5, 100, 90, from_node=0, to_node=1)])])
    res = Result("greedy", Variant(), "feasible", objective=5, bound=3, schedule=sched, seed=1)
    data = Result.from_dict(res.to_dict()).to_dict()
    for key in (
        "solver",
        "variant",
        "status",
        "objective",
        "bound",
        "runtime_s",
        "seed",
        "schedule",
    ):
        assert key in data
    assert data == res.to_dict()
    assert res.gap == pytest.approx(0.4)
